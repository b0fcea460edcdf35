"""The stepped simulation against the reference path driven by the same commands (issue 11,
must show 2): the fast kernel and ``Simulation(engine="reference")`` (solve_ivp with the
schedules of :mod:`labriform.servo`) replay one timeline of 20 s with 12 commands, amplitude,
frequency and P/R changes, rests and restarts of either fin, both at once, a restart during a
sweep to rest and the turning gait; they agree within the engines' stated agreement: positions
to 1e-4 of the distance travelled, heading to 1e-4 rad, feathering to 1e-3 rad (measured on the
paper's model: 1.7e-6, 1.3e-6 rad, 6e-8 rad).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from labriform.control import Simulation, replay
from labriform.params import Fish, ModelOptions

D = math.radians

TIMELINE = [(0.0, None, 2.0, D(25), 1.0, False),
            (1.3, 0, 2.0, D(35), 1.0, False),      # amplitude up, left
            (2.6, 1, 1.5, D(20), 1.5, False),      # right: slower, asymmetric strokes
            (4.1, 0, 1.0, D(25), 1.0, True),       # left rests
            (5.7, None, 2.5, D(15), 1.0, False),   # both: the left restarts
            (7.2, 1, 2.5, D(15), 1.0, True),       # right rests ...
            (8.0, 1, 1.0, D(30), 1.0, False),      # ... and restarts during its sweep to rest
            (9.9, 0, 3.0, D(10), 0.7, False),
            (11.4, None, 1.0, D(25), 1.0, True),   # both rest
            (13.05, 0, 2.0, D(30), 1.0, False),    # the left restarts alone (turning)
            (15.5, 1, 2.0, D(30), 1.0, False),     # the right restarts
            (17.3, 0, 1.2, D(40), 2.0, False)]

#: a timeline feasible under a 200 deg/s servo, with transitions that it lengthens
TIMELINE_LIMITED = [(0.0, None, 0.5, D(40), 1.0, False),
                    (0.6, None, 2.5, D(10), 1.0, False),   # 50 deg in 0.2 s: lengthened
                    (2.3, 0, 0.6, D(45), 1.0, False),
                    (4.4, 0, 1.0, D(20), 1.0, True),
                    (5.5, None, 2.0, D(12), 1.0, False)]


def _compare(opt, timeline, t_end, fish=None, min_dist=0.05):
    a = replay(fish, opt, timeline, t_end, engine="fast")
    b = replay(fish, opt, timeline, t_end, engine="reference")
    assert np.array_equal(a.times, b.times)
    dist = float(np.sum(np.hypot(*np.diff(a.pose[:, :2], axis=0).T)))
    assert dist > min_dist
    assert np.abs(a.pose[:, :2] - b.pose[:, :2]).max() <= 1e-4 * dist
    assert np.abs(a.pose[:, 2] - b.pose[:, 2]).max() <= 1e-4
    assert np.abs(a.feathering - b.feathering).max() <= 1e-3
    assert np.abs(a.gamma - b.gamma).max() <= 1e-12          # the same schedules
    # each servo's work (the reference's by the trapezoid rule on 400 samples/s, whose error
    # at the stopper's jumps is ~1e-4: measured 3e-6 on the paper's model, 1.2e-4 on contact)
    assert np.allclose(a.servo_work[-1], b.servo_work[-1], rtol=1e-3)
    assert np.array_equal(a.lengthened, b.lengthened)
    return a, b


def test_stepped_equals_reference_paper_model():
    a, _ = _compare(ModelOptions(), TIMELINE, 20.0)
    # the timeline did what it says: both fins rested at some sample and beat at others
    g = a.gamma
    assert np.any(np.all(g == math.pi / 2, axis=1))
    assert np.ptp(g[-10:, 0]) > 0 and np.ptp(g[-10:, 1]) > 0


def _options(**kw):
    """Options with the crossflow body lift (DESIGN §7 item 5). The paper's eq 21, C_L beta with
    beta = atan(V_y / V_x), jumps by C_L pi q where V_x changes sign with V_y != 0 (a fish
    backing up in a turn); the fast kernel's fixed steps cross that jump with an error of
    order h (no event there), the reference resolves it: on the contact stopper's and the
    rate-limited timelines below, 1.8e-4 of the distance. The crossflow reading is continuous."""
    return ModelOptions(body_lift="crossflow", **kw)


@pytest.mark.slow
@pytest.mark.parametrize("opt", [{"flow": "relative"}, {"stopper": "contact"},
                                 {"body_moment": "full", "aoa": "3d"}],
                         ids=["relative", "contact", "full-3d"])
def test_stepped_equals_reference_other_readings(opt):
    if opt == {"stopper": "contact"}:
        opt = _options(**opt)
    else:
        opt = ModelOptions(**opt)
    _compare(opt, TIMELINE, 20.0)


def _trapezoid():
    from dataclasses import replace

    from labriform.params import paper_fish
    f = paper_fish("JF1")
    return replace(f, fin=replace(f.fin, planform="trapezoid", C_root=0.026, C_tip=0.012))


def test_stepped_equals_reference_full_inertia_and_body_moment():
    """The full inertia under the full body moment, through a restart of the left fin: the
    reference's restart impulse is minus the jump of labriform.fin.momenta (with the plate's
    spin; measured: positions 7e-5 of the distance, heading 2e-7 rad; with the paper's point
    mass before: 1.5e-2 of the distance and 3.2e-2 rad)."""
    timeline = [(0.0, None, 2.0, D(25), 1.0, False), (0.5, 0, 2.0, D(25), 1.0, True),
                (1.5, 0, 2.0, D(25), 1.0, False)]
    _compare(ModelOptions(fin_inertia="full", body_moment="full"), timeline, 4.0,
             min_dist=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("opt", [{"fin_added_mass": "strip", "body_moment": "full"},
                                 {"body_moment": "full"},
                                 {"fin_added_mass": "strip", "fin_inertia": "full",
                                  "flow": "relative", "body_moment": "full"}],
                         ids=["strip-full-moment", "planform", "strip-full-relative"])
def test_stepped_equals_reference_fin_options(opt):
    """A trapezoid (its centroid, not the rectangle's centre, at the restarts) with the strip
    water and the full inertia (measured, 12 s: positions 1e-6 .. 1e-4 of the distance,
    heading <= 9e-6 rad)."""
    _compare(ModelOptions(**opt), [c for c in TIMELINE if c[0] <= 12.0], 12.0,
             fish=_trapezoid())


@pytest.mark.slow
@pytest.mark.parametrize("joint", ["rigid", "JF4"])
def test_stepped_equals_reference_other_joints(joint):
    """A rigid joint (the fins never feather) and JF4 (stiff: Radau on the reference path)."""
    from labriform.params import RigidJoint, paper_fish
    fish = Fish(joint=RigidJoint()) if joint == "rigid" else paper_fish("JF4")
    _compare(ModelOptions(), [c for c in TIMELINE if c[0] <= 12.0], 12.0, fish=fish,
             min_dist=0.02)


@pytest.mark.slow
def test_stepped_equals_reference_rate_limited():
    a, _ = _compare(_options(servo_rate_limit=D(200)), TIMELINE_LIMITED, 8.0, min_dist=0.02)
    assert a.lengthened.sum() >= 2


@pytest.mark.slow
def test_reference_current_shifts_ground_trajectory_by_U_t(monkeypatch):
    """Galilean invariance on the reference path (DESIGN §7 item 5): under flow="relative" with
    the same body_lift, a fish at rest in the water moves by U t more over ground, to 1e-9.
    The two runs differ by the integrator's error (solve_ivp's error control sees the shifted
    X, Y and picks other steps: 2e-8 rad of heading after 1 s at the default rtol 1e-8), so
    the runs here take rtol 1e-11 (over 1 s: 5 s of CPU)."""
    from labriform.control import reference
    from labriform.params import Fluid
    if not hasattr(Fluid(), "current_x"):
        pytest.skip("no ambient current in this tree")
    monkeypatch.setattr(reference, "SOLVER", {"rtol": 1e-11, "atol": 1e-14})
    U = (0.01, -0.004)
    opt = ModelOptions(flow="relative", body_lift="crossflow")
    sims = [Simulation(n=1, options=opt, engine="reference"),
            Simulation(Fish(fluid=Fluid(current_x=U[0], current_y=U[1])), 1, opt,
                       engine="reference")]
    for s in sims:
        s.reset(pose=[[0.0, 0.0, 0.4]], at_rest="water")
        s.command([[2.0, 1.0]], D(25), 1.0)
    for k in range(2):
        for s in sims:
            s.advance()
        still, moving = sims
        t = moving.t[0]
        assert np.allclose(moving.pose[0, :2] - still.pose[0, :2], np.multiply(U, t),
                           rtol=0, atol=1e-9)
        assert moving.pose[0, 2] == pytest.approx(still.pose[0, 2], abs=1e-9)
        vr = moving.velocity[0, :2] - np.array([U[0] * math.cos(moving.pose[0, 2])
                                                + U[1] * math.sin(moving.pose[0, 2]),
                                                -U[0] * math.sin(moving.pose[0, 2])
                                                + U[1] * math.cos(moving.pose[0, 2])])
        assert np.allclose(vr, still.velocity[0, :2], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_constant_command_reproduces_reference_forward():
    """A constant command from a reset over the experiments' protocol reproduces the reference
    path's forward experiment (DESIGN §3 item 15) within the fast engine's 0.2 %."""
    from labriform import metrics as mt
    from labriform.experiments import forward
    from labriform.params import Gait
    ref = forward(Fish(), Gait(2.0), keep_series=False).metrics()["speed_m_s"]
    sim = Simulation(n=1)
    sim.command(2.0, D(25), 1.0)
    t1, t2 = mt.measurement_window(0.5)
    sim.advance(t1)
    x1 = sim.pose[0, 0]
    sim.advance(t2 - t1)
    assert (sim.pose[0, 0] - x1) / (t2 - t1) == pytest.approx(ref, rel=2e-3)


@pytest.mark.slow
def test_constant_command_reproduces_reference_turn():
    """The left fin beating, the right resting, from a reset over the experiments' protocol
    reproduces the reference path's turning experiment (section 4.2): radius and period within
    the fast engine's 0.5 %."""
    from labriform import metrics as mt
    from labriform.experiments import turn
    from labriform.params import Gait
    ref = turn(Fish(), Gait(2.0), keep_series=False).metrics()
    sim = Simulation(n=1)
    sim.command(2.0, D(25), 1.0, rest=[[False, True]])
    t1, t2 = mt.measurement_window(0.5)
    sim.advance(t1)
    psi1, a1 = sim.pose[0, 2], sim.path_length[0]
    sim.advance(t2 - t1)
    dpsi, arc = sim.pose[0, 2] - psi1, sim.path_length[0] - a1
    assert float(mt.turning_radius(arc, dpsi)) == pytest.approx(ref["turning_radius_m"],
                                                                rel=5e-3)
    assert float(mt.turning_period(dpsi, t2 - t1)) == pytest.approx(ref["turning_period_s"],
                                                                    rel=5e-3)
