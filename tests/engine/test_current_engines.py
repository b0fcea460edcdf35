"""The ambient current on the fast engine, and the two engines against each other with it.

Galilean invariance of the fast engine's kernels (the relative flow: a current only shifts the
ground track), both engines' metrics with a current within the fast engine's stated tolerances
(:mod:`labriform.engine.fast`: 0.2 % on speed, 0.5 % on turning radius and period, 0.2 deg),
the routing (a design with a current is marched; still water keeps its shortcuts, bit for bit),
and the invariants the anchored flow implies (the fins and the yaw do not see the current).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from labriform import experiments as ex
from labriform.engine import fast
from labriform.engine.fast import layout as L
from labriform.engine.fast.step import advance, new_state, reset_fin, segment, start_momenta
from labriform.joint import AT_STOP
from labriform.params import Fluid, Gait, ModelOptions, paper_fish

U = (0.004, -0.006)          # m/s, world frame: a current across and along the heading
GAIT = Gait.from_deg(1.5, 30.0, 1.0)
SHORT = {"settle": 5.0, "n_cycles": 3}   # a short protocol: the engines' agreement, not the paper's


def _current(fish, u=U):
    return replace(fish, fluid=Fluid(current_x=u[0], current_y=u[1]))


def _fast(fish, options, experiment, **kw):
    out = fast.evaluate_points({}, 1, fish=fish, gait=GAIT, options=options,
                               experiment=experiment, **{**SHORT, **kw})
    return {k: float(v[0]) for k, v in out.items()}


def _raw(fish, options, experiment, cols=None, n=1):
    P, opts = fast.design_table(cols or {}, n, fish=fish, gait=GAIT, options=options,
                                experiment=experiment, **SHORT)
    return P, opts, fast.run_table(P, opts)


# ----------------------------------------------------------------------------------------------
# Galilean invariance of the kernels (relative flow)

def _march_cycles(prm, opts, n_cycles, drift):
    """The turning march of :func:`labriform.engine.fast.march.march` (relative flow: both fins,
    the right one resting), from a body that starts at rest relative to the water when
    ``drift`` (P += m U), for ``n_cycles`` cycles; the body state at every cycle end."""
    Q, coef_p, coef_r = fast.table.kernel_inputs(prm, opts)
    ctx = np.array([2.0, 1.0, 1.0])
    w, fy, modes, Y, strokes, forced = new_state()
    track = np.array([0.0, 0.0])
    notab, ntab = np.zeros((0, L.N_TAB)), np.zeros(1, dtype=np.int64)
    strokes[0], strokes[1] = L.POWER, L.IDLE
    start_momenta(ctx, opts, prm, Q, strokes, Y, w)
    if drift:
        Y[L.B_PX] += prm[L.P_MX] * prm[L.P_UX]
        Y[L.B_PY] += prm[L.P_MY] * prm[L.P_UY]
    out = []
    for _ in range(n_cycles):
        for seg in range(3):
            stroke, tau0, dur, nst, _ = segment(prm, seg)
            strokes[0], forced[0] = stroke, stroke == L.POWER
            strokes[1], forced[1] = L.IDLE, False
            if seg == 2 and stroke == L.POWER and modes[0] != AT_STOP:
                reset_fin(fy, modes, 0)
            H = dur / nst
            cf = coef_p if stroke == L.POWER else coef_r
            for j in range(nst):
                advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes, Y,
                        True, track, w, notab, ntab)
        out.append(Y.copy())
    return np.array(out)


@pytest.mark.parametrize("joint", ["JF1", "rigid"])
def test_fast_kernels_are_galilean_invariant(joint):
    """Relative flow, turning: a fish drifting with the water in a current U moves relative to
    it as the still-water fish: the same momenta (relative to the water, :mod:`.layout`), heading
    and fin work, and X_U = X_0 + U t. The kernels integrate the relative momenta themselves,
    so only the kinematics' ``+ U`` differs: measured <= 6e-16 of each quantity's scale (round-
    off), held to 1e-13 (the reference path meets 1e-8: ``tests/core/test_current.py``)."""
    opt = ModelOptions(flow="relative", body_lift="crossflow")
    fish = paper_fish(joint)
    P0, opts, _ = _raw(fish, opt, "turn")
    PU, _, _ = _raw(_current(fish), opt, "turn")
    n = 3
    a = _march_cycles(P0[0], opts, n, False)
    b = _march_cycles(PU[0], opts, n, True)
    t = GAIT.period * np.arange(1, n + 1)
    scale = np.abs(a).max(axis=0) + 1e-300
    for k in (L.B_PX, L.B_PY, L.B_H, L.B_PSI, L.B_WORK, L.B_THRUST, L.B_PSIINT):
        assert np.abs(b[:, k] - a[:, k]).max() <= 1e-13 * scale[k], k
    assert abs(a[-1, L.B_PSI]) > 0.02                         # it turns
    track = np.abs(a[:, [L.B_X, L.B_Y]]).max() + np.abs(U).max() * t[-1]
    np.testing.assert_allclose(b[:, L.B_X], a[:, L.B_X] + U[0] * t, rtol=0, atol=1e-13 * track)
    np.testing.assert_allclose(b[:, L.B_Y], a[:, L.B_Y] + U[1] * t, rtol=0, atol=1e-13 * track)


# ----------------------------------------------------------------------------------------------
# the two engines with a current

def _close(fast_m, ref_m, tol_rel=2e-3, tol_deg=0.2, rel_keys=None):
    for k, v in ref_m.items():
        f = fast_m[k]
        if k.endswith("_deg"):
            assert abs(f - v) <= tol_deg, (k, f, v)
        else:
            tol = (rel_keys or {}).get(k, tol_rel)
            assert abs(f - v) <= tol * abs(v), (k, f, v, (f - v) / v)


@pytest.mark.parametrize("flow", ["anchored", "relative"])
def test_engines_agree_on_forward_swimming_in_a_current(flow):
    """Measured (1.5 Hz, JF1, 5-s protocol): speed within 1e-6 (anchored flow) and 1.4e-5
    (relative) relative, efficiencies within 4e-5, max feathering within 1e-3 deg; held to the
    engine's stated 0.2 % (0.5 % for the efficiencies, 0.2 deg)."""
    fish, opt = _current(paper_fish("JF1")), ModelOptions(flow=flow)
    f = _fast(fish, opt, "forward")
    r = ex.forward(fish, GAIT, opt, keep_series=False, **SHORT)
    assert f.pop("status") == 0
    _close(f, r.metrics(), rel_keys={"efficiency": 5e-3, "froude_efficiency": 5e-3,
                                     "cost_of_transport": 5e-3, "strouhal": 2e-3})
    assert r.speed_m_s != pytest.approx(r.water_speed_m_s)    # over ground vs through water


@pytest.mark.parametrize("flow", ["anchored", "relative"])
def test_engines_agree_on_turning_in_a_current(flow):
    """Measured (1.5 Hz, JF1, 5-s protocol): radius and period within 1e-5 relative, max
    feathering within 1e-3 deg; held to the engine's stated 0.5 % and 0.2 deg."""
    fish, opt = _current(paper_fish("JF1")), ModelOptions(flow=flow)
    f = _fast(fish, opt, "turn")
    r = ex.turn(fish, GAIT, opt, keep_series=False, **SHORT)
    assert f.pop("status") == 0
    _close(f, r.metrics(), tol_rel=5e-3)


def test_engines_agree_on_a_held_body_in_a_current_under_the_relative_flow():
    """The anchored experiment under the relative flow: the held fins see the current (both
    engines), which changes the thrust; under the anchored flow nothing changes at all."""
    fish, opt = _current(paper_fish("JF1"), (0.01, 0.004)), ModelOptions(flow="relative")
    f = _fast(fish, opt, "anchored", n_cycles=2, settle=30.0)
    r = ex.anchored(fish, GAIT, opt, n_cycles=2, keep_series=False)
    _close(f, r.metrics())
    still = _fast(paper_fish("JF1"), opt, "anchored", n_cycles=2, settle=30.0)
    assert abs(f["mean_thrust_n"] - still["mean_thrust_n"]) > 1e-3 * abs(still["mean_thrust_n"])
    blind = _fast(fish, ModelOptions(), "anchored", n_cycles=2, settle=30.0)
    assert blind == _fast(paper_fish("JF1"), ModelOptions(), "anchored", n_cycles=2, settle=30.0)


# ----------------------------------------------------------------------------------------------
# routing, still water, the anchored flow's invariants

def test_a_current_routes_to_the_march_and_still_water_keeps_its_shortcuts():
    fish = paper_fish("JF1")
    for exp in ("forward", "turn", "anchored"):
        _, _, raw0 = _raw(fish, ModelOptions(), exp)
        _, _, rawu = _raw(_current(fish), ModelOptions(flow="relative"), exp)
        assert raw0[0, L.R_PATH] in (L.PATH_STEADY, L.PATH_TRANSIENT)   # the shortcut
        assert rawu[0, L.R_PATH] == L.PATH_MARCH
    # a held body with blind fins (anchored experiment, anchored flow) keeps its shortcut: the
    # current changes nothing there
    _, _, rawa = _raw(_current(fish), ModelOptions(), "anchored")
    assert rawa[0, L.R_PATH] == L.PATH_STEADY
    # the crossflow lift in still water: forward keeps the shortcut (V_y = 0: no lift, the
    # same numbers bit for bit), turning is marched (its replay writes the paper's lift)
    _, _, a = _raw(fish, ModelOptions(), "forward")
    _, _, b = _raw(fish, ModelOptions(body_lift="crossflow"), "forward")
    assert np.array_equal(a, b, equal_nan=True)
    _, _, c = _raw(fish, ModelOptions(body_lift="crossflow"), "turn")
    assert c[0, L.R_PATH] == L.PATH_MARCH


def test_design_columns_of_the_current_and_the_resolved_lift_per_design():
    """``current_x``/``current_y`` are design columns like any flat parameter; ``auto`` is the
    crossflow lift exactly where a design has a current; a batch gives each design's own run."""
    fish = paper_fish("JF1")
    cols = {"current_x": np.array([0.0, 0.005, 0.0]), "current_y": np.array([0.0, 0.0, -0.003])}
    P, opts, raw = _raw(fish, ModelOptions(), "forward", cols, 3)
    np.testing.assert_array_equal(P[:, L.P_LIFT], [0.0, 1.0, 1.0])
    np.testing.assert_array_equal(P[:, L.P_UX], cols["current_x"])
    P2, _, _ = _raw(fish, ModelOptions(body_lift="paper"), "forward", cols, 3)
    np.testing.assert_array_equal(P2[:, L.P_LIFT], 0.0)
    for i in range(3):
        one = fast.run_table(P[i:i + 1], opts)
        assert np.array_equal(one[0], raw[i], equal_nan=True)
    # a current along the heading (anchored flow): the same fins (to roundoff: the shortcut's
    # table against the march), a faster ground speed
    assert raw[1, L.R_SPEED] > raw[0, L.R_SPEED]
    assert raw[1, L.R_WORK] == pytest.approx(raw[0, L.R_WORK], rel=1e-12)
    assert raw[1, L.R_LMAX] == pytest.approx(raw[0, L.R_LMAX], rel=1e-12)


def test_anchored_flow_yaw_does_not_see_the_current():
    """Under the anchored flow the fins do not see the current and eq 25 has no Munk moment, so
    the yaw -- the turning period -- is the still water's; the radius (over ground) is not."""
    fish = paper_fish("JF1")
    a = _fast(fish, ModelOptions(), "turn")
    b = _fast(_current(fish), ModelOptions(), "turn")
    assert b["turning_period_s"] == pytest.approx(a["turning_period_s"], rel=1e-9)
    assert b["max_feathering_deg"] == a["max_feathering_deg"]
    assert abs(b["turning_radius_m"] / a["turning_radius_m"] - 1) > 1e-3


def test_compiled_crossflow_lift_is_the_physics_function():
    """The kernels' drag_loads with the crossflow reading is body.drag_loads, bitwise (one
    source, two callers: :mod:`labriform.engine.fast.jit`)."""
    from labriform import body
    from labriform.engine.fast import jit as J
    rng = np.random.default_rng(7)
    for _ in range(300):
        V = rng.normal(scale=0.05, size=3)
        if rng.random() < 0.2:
            V[0] = 0.0
        args = (*V, 1000.0, 0.0325, 0.42, 4.86, 7.6e-4)
        for cf in (False, True):
            assert J.drag_loads(*args, cf) == body.drag_loads(*args, cf)
