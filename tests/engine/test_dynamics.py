"""Joint and body dynamics against closed-form solutions (eqs 17, 20-25)."""
import math

import numpy as np
import pytest

from labriform.engine.reference import simulate
from labriform.model import Model, initial_state
from labriform.params import FeatheringJoint, Fish, Fluid, ModelOptions, paper_fish

STILL = Fluid(rho=1e-12)  # kg/m^3 — water so thin that the fin feels no load


def _decay(joint, t_end, lam0=0.5):
    fish = Fish(joint=joint, fluid=STILL)
    model = Model(fish, (None, None), ModelOptions(stopper="contact"), hold_body=True)
    y0 = initial_state()
    y0[6] = lam0
    return simulate(model, t_end, y0=y0, samples_per_second=2000, rtol=1e-10, atol=1e-13)


def test_underdamped_free_decay_then_inelastic_stop():
    j = FeatheringJoint(K_S=1.31e-4, K_D=1.0e-5)
    I_p = Fish().fin.I_p
    wn = math.sqrt(j.K_S / I_p)
    z = j.K_D / (2 * math.sqrt(j.K_S * I_p))
    wd = wn * math.sqrt(1 - z * z)
    t0 = (math.pi - math.atan(math.sqrt(1 - z * z) / z)) / wd  # first return to Lambda = 0
    run = _decay(j, 2 * t0)
    lam = 0.5 * np.exp(-z * wn * run.t) * (np.cos(wd * run.t) + z / math.sqrt(1 - z * z) * np.sin(wd * run.t))
    before = run.t < t0
    np.testing.assert_allclose(run.y[before, 6], lam[before], atol=1e-8)
    impacts = [jp for jp in run.jumps if jp.kind == "impact"]
    assert len(impacts) == 1 and impacts[0].time == pytest.approx(t0, rel=1e-8)
    # perfectly inelastic: the fin stays on the stopper, its kinetic energy is gone
    assert np.all(run.y[run.t > t0, 6] == 0.0) and np.all(run.y[run.t > t0, 7] == 0.0)
    ldot = -0.5 * wn / math.sqrt(1 - z * z) * math.exp(-z * wn * t0) * math.sin(wd * t0)
    assert impacts[0].energy_removed == pytest.approx(0.5 * I_p * ldot ** 2, rel=1e-6)


def test_overdamped_stiff_decay_jf4():
    """JF4 as printed (I_p/K_D ~ 0.5 ms): the stiff path (Radau) follows the exact solution."""
    j = FeatheringJoint(K_S=0.0018, K_D=0.0064)
    I_p = Fish().fin.I_p
    a, b, c = I_p, j.K_D, j.K_S
    r1 = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    r2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    run = _decay(j, 1.0)
    lam = 0.5 * (r2 * np.exp(r1 * run.t) - r1 * np.exp(r2 * run.t)) / (r2 - r1)
    np.testing.assert_allclose(run.y[:, 6], lam, rtol=1e-6, atol=1e-10)


def test_body_coast_down_with_quadratic_drag():
    fish = paper_fish("rigid")
    b = fish.body
    k = 0.5 * fish.fluid.rho * b.S_A * b.C_D  # eq 20
    V0 = 0.08
    y0 = initial_state()
    y0[3] = V0
    run = simulate(Model(fish, (None, None)), 5.0, y0=y0, rtol=1e-10, atol=1e-13)
    # m_x dV/dt = -k V^2  =>  V = V0 / (1 + k V0 t / m_x),  X = m_x/k ln(1 + k V0 t / m_x)
    u = 1 + k * V0 * run.t / b.m_x
    np.testing.assert_allclose(run.y[:, 3], V0 / u, rtol=1e-7)
    np.testing.assert_allclose(run.y[:, 0], b.m_x / k * np.log(u), rtol=1e-7, atol=1e-12)
    assert np.all(run.y[:, [1, 2, 4, 5]] == 0.0)


def test_yaw_decay_and_backward_coast_is_dissipative():
    fish = paper_fish("rigid")
    b = fish.body
    y0 = initial_state()
    y0[5] = 1.5
    y0[3] = -0.05  # moving backward: drag must still oppose the motion (body.py notes)
    run = simulate(Model(fish, (None, None)), 3.0, y0=y0, rtol=1e-10, atol=1e-13)
    # J dw/dt = -C_M w|w| (eq 22) when the body yaws in place; here V couples only via eqs 23-24
    assert np.all(np.diff(np.abs(run.y[:, 5])) <= 0)
    KE = 0.5 * (b.m_x * run.y[:, 3] ** 2 + b.m_y * run.y[:, 4] ** 2 + b.J_z * run.y[:, 5] ** 2)
    assert np.all(np.diff(KE) <= 1e-15)


def test_pure_yaw_decay_closed_form():
    fish = paper_fish("rigid")
    b = fish.body
    y0 = initial_state()
    y0[5] = 2.0
    run = simulate(Model(fish, (None, None)), 3.0, y0=y0, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(run.y[:, 5], 2.0 / (1 + b.C_M * 2.0 * run.t / b.J_z), rtol=1e-7)


def test_zero_input_stays_at_rest():
    for joint in ("JF1", "rigid"):
        run = simulate(Model(paper_fish(joint), (None, None)), 2.0)
        assert np.all(run.y == 0.0)


# ----------------------------------------------------------------------------------------------
# the right fin as the left's computation mirrored (model._mirror_pair)

def _two_fin_terms(t, y, p):
    from labriform import model as md
    return md.fin_terms(t, y, p, 0), md.fin_terms(t, y, p, 1)


@pytest.mark.parametrize("options", [ModelOptions(), ModelOptions(flow="relative"),
                                     ModelOptions(body_moment="full", aoa="3d")],
                         ids=["paper", "relative", "full-3d"])
def test_mirrored_right_fin_is_its_own_computation(options):
    from labriform import model as md
    from labriform.joint import FREE
    from labriform.params import Gait
    fish = paper_fish("JF1")
    g = Gait(frequency=1.7)
    p = Model(fish, (g, g), options, modes=(FREE, FREE))
    rng = np.random.default_rng(1)
    for t in rng.uniform(0.0, 3.0, 12):
        y = initial_state()
        y[3] = rng.uniform(0.0, 0.05)                 # surging straight: no sway, no yaw
        y[6] = y[8] = rng.uniform(0.0, 0.8)
        y[7] = y[9] = rng.uniform(-5.0, 5.0)
        assert md._mirror_pair(y, p)
        tm = md.terms(t, y, p)
        for a, b in zip(tm.fins, _two_fin_terms(t, y, p)):
            np.testing.assert_array_equal(a.transmitted, b.transmitted)
            np.testing.assert_array_equal(a.loads.force, b.loads.force)
            assert (a.moment, a.joint_moment, a.loads.moment_cm, a.loads.feather_moment) == (
                b.moment, b.joint_moment, b.loads.moment_cm, b.loads.feather_moment)
        assert tm.force[1] == 0.0 and tm.torque == 0.0
        # any asymmetry: the right fin is computed on its own
        for k, v in ((8, y[6] + 1e-3), (9, y[7] + 1.0), (4, 1e-3), (5, 0.1)):
            z = y.copy()
            z[k] = v
            moves = k in (8, 9) or options.flow == "relative"
            assert md._mirror_pair(z, p) is not moves
    assert not md._mirror_pair(initial_state(), Model(fish, (g, None), options))
    assert not md._mirror_pair(initial_state(), Model(fish, (g, Gait(frequency=1.0)), options))
    assert not md._mirror_pair(initial_state(), Model(fish, (g, g), options, modes=(FREE, 1)))
