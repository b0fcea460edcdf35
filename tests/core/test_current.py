"""The ambient current and the body-lift reading (DESIGN §7 item 5), on the reference path.

Analytic limits of the crossflow lift (first-order agreement with eq 21, zero in pure
cross-flow, no work done by the lift), the fish at rest in a cross current, Galilean invariance
of the relative flow (a current only shifts the ground track), and the parameter/option rules
(validation, the ``auto`` resolution, still water untouched).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from labriform import body, experiments
from labriform.engine.reference import simulate
from labriform.io import dump_config, parse_config
from labriform.model import Model, rhs, terms, water_velocity
from labriform.params import Fluid, Gait, ModelOptions, ParameterError, paper_fish

RNG = np.random.default_rng(20261215)
B, FL = paper_fish().body, Fluid()
ARGS = (FL.rho, B.S_A, B.C_D, B.C_L, B.C_M)


def _q(V):
    return 0.5 * FL.rho * V * V * B.S_A


# ----------------------------------------------------------------------------------------------
# the crossflow lift: analytic limits

@pytest.mark.parametrize("beta", [1e-1, 1e-2, 1e-3, -1e-2])
def test_crossflow_lift_equals_the_paper_to_first_order(beta):
    """C_L sin(beta) cos(beta) - C_L beta = O(beta^3): the two readings' loads differ by at
    most q C_L |beta|^3 (the leading term is 2/3 q C_L beta^3 in f_y, beta^4 in f_x)."""
    V = 0.02
    for sgn in (1.0, -1.0):          # forward and backward (the sgn(V_x) resolution)
        Vx, Vy = sgn * V * math.cos(beta), V * math.sin(beta)
        paper = body.drag_loads(Vx, Vy, 0.1, *ARGS)
        cross = body.drag_loads(Vx, Vy, 0.1, *ARGS, True)
        d = np.abs(np.subtract(paper, cross))
        assert d[0] <= _q(V) * B.C_L * beta ** 4 and d[2] == 0.0, (paper, cross)
        assert 0.5 * _q(V) * B.C_L * abs(beta) ** 3 <= d[1] <= _q(V) * B.C_L * abs(beta) ** 3


@pytest.mark.parametrize("Vy", [0.01, -0.01, 1e-6])
def test_crossflow_lift_is_zero_in_pure_cross_flow(Vy):
    """beta = +-pi/2 (V_x = 0): no lift at all with crossflow, pure drag along -v; the paper's
    eq 21 is largest there: ~12 mN along the heading at 1 cm/s (DESIGN §7 item 5)."""
    fx, fy, _ = body.drag_loads(0.0, Vy, 0.0, *ARGS, True)
    assert fx == 0.0 and fy == pytest.approx(-math.copysign(_q(Vy) * B.C_D, Vy), rel=1e-15)
    px, _, _ = body.drag_loads(0.0, Vy, 0.0, *ARGS)
    assert abs(px) == pytest.approx(_q(Vy) * B.C_L * math.pi / 2, rel=1e-12)
    if abs(Vy) == 0.01:
        assert abs(px) == pytest.approx(0.0124, rel=0.01)   # the DESIGN's "about 12 mN"


def test_crossflow_lift_does_no_work_and_opposes_the_lateral_velocity():
    """For any relative velocity (either sign of V_x) the crossflow reading's force is drag
    along -v plus a lift normal to v that opposes V_y: f . v = -q C_D |v|."""
    for _ in range(500):
        Vx, Vy = RNG.normal(scale=0.05, size=2)
        V = math.hypot(Vx, Vy)
        fx, fy, _ = body.drag_loads(Vx, Vy, 0.0, *ARGS, True)
        assert fx * Vx + fy * Vy == pytest.approx(-_q(V) * B.C_D * V, rel=1e-12)
        lift = np.array([fx, fy]) + _q(V) * B.C_D * np.array([Vx, Vy]) / V
        assert abs(lift @ [Vx, Vy]) <= 1e-12 * _q(V) * (B.C_D + B.C_L) * V
        assert lift[1] * Vy * (1 if Vx != 0 else 0) <= 0.0


def test_body_loads_finite_at_rest_relative_to_the_water():
    """V_r = 0, pure cross-flow and the smallest velocities: finite, no division by zero."""
    for crossflow in (False, True):
        for v in ((0.0, 0.0), (0.0, 5e-324), (5e-324, 5e-324), (-1e-300, 1e-300), (0.0, -0.3)):
            out = body.drag_loads(*v, 0.0, *ARGS, crossflow)
            assert all(math.isfinite(x) for x in out), (v, crossflow, out)
        assert body.drag_loads(0.0, 0.0, 0.0, *ARGS, crossflow)[:2] == (0.0, 0.0)


def test_fish_at_rest_in_a_cross_current_gets_no_lift_along_its_heading():
    """Heading along X, the water moving along Y at 1 cm/s: with ``auto`` (crossflow, since
    there is a current) the body feels drag across its heading only; the paper's lift would
    push it along the heading by ~12 mN."""
    fish = replace(paper_fish(), fluid=Fluid(current_y=0.01))
    y = np.zeros(10)
    m = Model(fish, (Gait(), Gait()), ModelOptions())
    assert m.body_lift == "crossflow"
    assert water_velocity(y, m) == (0.0, -0.01)
    tm = terms(0.0, y, m)
    assert tm.drag[0] == 0.0 and tm.drag[1] == pytest.approx(_q(0.01) * B.C_D, rel=1e-15)
    paper = terms(0.0, y, replace(m, options=ModelOptions(body_lift="paper")))
    assert paper.drag[0] == pytest.approx(0.0124, rel=0.01)


# ----------------------------------------------------------------------------------------------
# Galilean invariance (relative flow): a current only shifts the ground track

@pytest.mark.parametrize("joint", ["JF1", "rigid"])
def test_relative_flow_is_galilean_invariant_on_the_reference_path(joint):
    """Turning (one fin: the heading sweeps, so R(psi)^T U turns in the body frame), flow
    relative, same body_lift: a fish that starts drifting with the water in a current U moves
    relative to the water exactly as the still-water fish, so X_U(t) = X_0(t) + U t, the same
    heading, feathering and velocity relative to the water.

    Exact in the equations; the two runs integrate different coordinates (the state holds the
    velocity over ground), so they agree to the integration error: at rtol 1e-12 (the floor of
    DOP853 on this non-smooth rhs: the same run at rtol 1e-12 and 1e-13 differs by 4e-9 of the
    velocity scale) measured 2e-9 (JF1) and 5e-9 (rigid) of the velocity scale, 1e-11 of the
    track's on the machine the test was written on; on another CPU (the same scipy and numpy)
    the rigid joint's track differs by 1.1e-9 of its scale, the velocity's floor carried into
    its integral (a step-size choice that flips on round-off). Held to 1e-8 of each scale:
    the velocity's floor, for the velocity and for its integrals (track, heading). The fast
    engine, which integrates the relative momenta themselves, meets 1e-12
    (``tests/engine/test_current_engines.py``)."""
    U = np.array([0.013, -0.021])                  # m/s, world frame
    fish = paper_fish(joint)
    opt = ModelOptions(flow="relative", body_lift="crossflow")
    gait = Gait.from_deg(1.5, 30.0, 1.0)
    tol = {"rtol": 1e-12, "atol": 1e-15, "samples_per_second": 40}
    a = simulate(Model(fish, (gait, None), opt), 1.2, **tol)
    fu = replace(fish, fluid=Fluid(current_x=U[0], current_y=U[1]))
    y0 = np.zeros(10)
    y0[3:5] = U                                    # at rest relative to the water (psi = 0)
    b = simulate(Model(fu, (gait, None), opt), 1.2, y0=y0, **tol)
    np.testing.assert_array_equal(a.t, b.t)
    t = a.t
    scale_x = np.abs(U).max() * t[-1] + np.abs(a.y[:, :2]).max()
    np.testing.assert_allclose(b.y[:, 0], a.y[:, 0] + U[0] * t, rtol=0, atol=1e-8 * scale_x)
    np.testing.assert_allclose(b.y[:, 1], a.y[:, 1] + U[1] * t, rtol=0, atol=1e-8 * scale_x)
    assert np.abs(a.y[:, 2]).max() > 0.01                        # it does turn
    np.testing.assert_allclose(b.y[:, 2], a.y[:, 2], rtol=0, atol=1e-8 * np.abs(a.y[:, 2]).max())
    c, s = np.cos(b.y[:, 2]), np.sin(b.y[:, 2])
    vr = np.stack([b.y[:, 3] - (U[0] * c + U[1] * s), b.y[:, 4] - (-U[0] * s + U[1] * c)], 1)
    scale_v = np.abs(a.y[:, 3:5]).max()
    np.testing.assert_allclose(vr, a.y[:, 3:5], rtol=0, atol=1e-8 * scale_v)
    np.testing.assert_allclose(b.y[:, 5:], a.y[:, 5:], rtol=0,
                               atol=1e-8 * max(1.0, np.abs(a.y[:, 5:]).max()))
    # the energy integrals are in the water's frame: unchanged too (arc length is over ground)
    for k in (0, 1, 2, 3, 4, 5, 6, 8):
        np.testing.assert_allclose(b.acc[-1, k], a.acc[-1, k], rtol=1e-8,
                                   atol=1e-12 * np.abs(a.acc[-1]).max())


def test_current_terms_equal_still_water_terms_at_the_relative_velocity():
    """The derivative with a current is the still-water one at ``v_r`` plus the transport term
    d(R^T U)/dt, and eqs 29-31 plus U (relative flow: the fins see v_r too)."""
    U = (0.02, -0.01)
    opt = ModelOptions(flow="relative", body_lift="crossflow")
    gaits = (Gait.from_deg(1.2, 25.0, 1.0), Gait.from_deg(0.8, 35.0, 2.0))
    m0 = Model(paper_fish("rigid"), gaits, opt)
    mu = Model(replace(m0.fish, fluid=Fluid(current_x=U[0], current_y=U[1])), gaits, opt)
    for _ in range(50):
        y = np.zeros(10)
        y[:6] = RNG.normal(scale=0.05, size=6)
        y[2] = RNG.uniform(-3, 3)
        t = RNG.uniform(0, 2)
        Ub = body.current_in_body(y[2], *U)
        yr = y.copy()
        yr[3:5] -= Ub
        d0, du = rhs(t, yr, m0), rhs(t, y, mu)
        np.testing.assert_allclose(du[0:2], d0[0:2] + U, rtol=1e-13, atol=1e-16)
        tr = body.current_transport(y[5], *Ub)
        np.testing.assert_allclose(du[3:5], d0[3:5] + tr, rtol=1e-12, atol=1e-15)
        assert du[5] == pytest.approx(d0[5], rel=1e-12, abs=1e-15)


# ----------------------------------------------------------------------------------------------
# parameters, options, results

def test_current_and_body_lift_validation():
    for bad in (math.nan, math.inf, "x", None):
        with pytest.raises(ParameterError, match="Fluid.current_x"):
            Fluid(current_x=bad)
    with pytest.raises(ParameterError, match="body_lift.*auto, paper, crossflow"):
        ModelOptions(body_lift="sideways")
    assert Fluid(current_x=-0.5).current == (-0.5, 0.0)


def test_auto_body_lift_resolves_by_the_current():
    still, moving = Fluid(), Fluid(current_x=1e-3)
    assert not still.has_current and moving.has_current
    assert ModelOptions().resolved_body_lift(still) == "paper"
    assert ModelOptions().resolved_body_lift(moving) == "crossflow"
    assert ModelOptions(body_lift="paper").resolved_body_lift(moving) == "paper"
    assert ModelOptions(body_lift="crossflow").resolved_body_lift(still) == "crossflow"


def test_still_water_is_untouched():
    """Without a current, ``auto`` and ``paper`` give the same derivative bit for bit, and the
    current code paths are not taken (v_r is the state's V itself)."""
    fish = paper_fish("JF2")
    gaits = (Gait.from_deg(1.3, 30.0, 1.0), None)
    for flow in ("anchored", "relative"):
        a = Model(fish, gaits, ModelOptions(flow=flow))
        b = Model(fish, gaits, ModelOptions(flow=flow, body_lift="paper"))
        for _ in range(20):
            y = np.zeros(10)
            y[:6] = RNG.normal(scale=0.05, size=6)
            t = RNG.uniform(0, 2)
            assert np.array_equal(rhs(t, y, a), rhs(t, y, b))
            assert water_velocity(y, a) == (y[3], y[4])


def test_config_round_trip_with_a_current():
    cfg = parse_config({"fluid": {"current": [0.01, -0.002]},
                        "options": {"body_lift": "paper"}})
    assert cfg.fish.fluid.current == (0.01, -0.002) and cfg.options.body_lift == "paper"
    import tomllib
    back = parse_config(tomllib.loads(dump_config(cfg.fish, cfg.gait, cfg.options)))
    assert back.fish == cfg.fish and back.options == cfg.options


def test_anchored_experiment_records_current_caveat_and_resolved_lift():
    """Results carry the current, the resolved body_lift reading and, under the anchored flow,
    the caveat that the fins do not see the current; a held body in the anchored flow then
    feels nothing of it."""
    fish = replace(paper_fish(), fluid=Fluid(current_x=0.01))
    gait = Gait.from_deg(1.0, 25.0, 1.0)
    r = experiments.anchored(fish, gait, n_cycles=1)
    attrs = r.to_xarray().attrs
    assert attrs["body_lift"] == "crossflow" and attrs["current_x"] == 0.01
    assert "do not see the ambient current" in attrs["caveat"]
    still = experiments.anchored(paper_fish(), gait, n_cycles=1)
    assert r.metrics() == still.metrics()
    assert "caveat" not in still.to_xarray().attrs
    assert still.to_xarray().attrs["body_lift"] == "paper"
    rel = experiments.anchored(fish, gait, ModelOptions(flow="relative"), n_cycles=1)
    assert "caveat" not in rel.to_xarray().attrs
    assert rel.mean_thrust_n != still.mean_thrust_n     # the held fins see the current


@pytest.mark.parametrize("flow", ["anchored", "relative"])
def test_body_energy_audit_closes_in_the_water_frame(flow):
    """With a current the running integrals are in the water's frame: fin work + impulse work +
    Coriolis exchange = drag dissipation + change of the kinetic energy relative to the water
    (eqs 23-25 in v_r conserve it as in still water; the fish starts at rest over ground, i.e.
    at v_r = -U)."""
    from labriform.engine.reference import ACCUMULATORS as A
    fish = replace(paper_fish("JF1"), fluid=Fluid(current_x=0.004, current_y=-0.006))
    r = experiments.turn(fish, Gait.from_deg(1.5, 25.0), ModelOptions(flow=flow), settle=3.0,
                         n_cycles=2)
    m, run = r.model, r.run
    acc = {k: float(run.acc[-1, A.index(k)]) for k in A}
    vr0 = water_velocity(run.y[0], m)
    vr1 = water_velocity(run.y[-1], m)
    dKE = (body.kinetic_energy(*vr1, run.y[-1, 5], fish.body)
           - body.kinetic_energy(*vr0, run.y[0, 5], fish.body))
    work = acc["fin_body_work"] + sum(j.body_work for j in run.jumps)
    resid = work + acc["coriolis_work"] - acc["drag_dissipation"] - dKE
    assert abs(resid) < 1e-7 * (abs(work) + acc["drag_dissipation"])
    assert acc["drag_dissipation"] > 0.0
