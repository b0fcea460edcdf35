"""Both engines agree on the rigid fin's options of issue 10 (must-show 5, DESIGN §7 items 1-3).

The fast engine (:mod:`labriform.engine.fast`: planform columns, the servo axis's moments and the
strip water's momentum of :mod:`.loads`, derived there) against the reference path
(:mod:`labriform.fin`'s Lagrangian fin in :mod:`labriform.model`, derived independently), on
every planform, ``fin_added_mass`` none / strip, both rigid-fin inertias, rigid and feathering
joints, both stoppers, both flows and the three experiments. Tolerances are the fast engine's
stated ones (:mod:`labriform.engine.fast`, as ``test_fast_engine.py``): speed and Strouhal
number 0.2 %, efficiencies 0.5 %, max feathering 0.2 deg, turning radius and period 0.5 %;
measured agreement is ~1e-7 .. 1e-5 on forward and anchored runs and up to ~2e-4 on turning and
contact-stopper runs (the report of issue 10 lists it).

The default suite runs the anchored experiment (the fin subsystem alone, seconds on the
reference) for each option and a few shortened forward / turning runs (settle 5 s, 3 window
cycles: the same computation as the 30-s protocol at a fraction of the reference's cost); the
other combinations are ``-m slow``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from labriform import designspace
from labriform import experiments as ex
from labriform.engine import fast
from labriform.params import Gait, ModelOptions, paper_fish

# the fast engine's stated tolerances (engine/fast/__init__.py; test_fast_engine.py)
REL_TOL = {"speed_m_s": 2e-3, "speed_bl_s": 2e-3, "strouhal": 2e-3, "efficiency": 5e-3,
           "froude_efficiency": 5e-3, "cost_of_transport": 5e-3, "turning_radius_m": 5e-3,
           "turning_period_s": 5e-3, "mean_thrust_n": 2e-3}
ABS_FLOOR = {"speed_m_s": 1e-6, "speed_bl_s": 1e-5, "efficiency": 1e-9,
             "froude_efficiency": 1e-7, "mean_thrust_n": 1e-9}
MAX_FEATHERING_TOL_DEG = 0.2
SHORT = {"settle": 5.0, "n_cycles": 3}

PLANFORMS = {
    "rectangle": {},
    "trapezoid": dict(planform="trapezoid", C_root=0.026, C_tip=0.012),
    "ellipse": dict(planform="ellipse", C_root=0.025),
    "table": dict(planform="table", chord_table=((0.0, 0.018), (0.02, 0.024), (0.035, 0.01))),
    "sigma": dict(planform="trapezoid", C_root=0.026, C_tip=0.012, areal_density=1.0),
}


def _fish(joint, shape):
    f = paper_fish(joint)
    return dataclasses.replace(f, fin=dataclasses.replace(f.fin, **PLANFORMS[shape]))


def _fast(fish, values, options, experiment, proto):
    cols = {k: np.array([v], dtype=float) for k, v in values.items()}
    out = fast.evaluate_points(cols, 1, fish=fish, gait=Gait(), options=options,
                               experiment=experiment, **proto)
    assert out["status"][0] == 0
    return {k: float(v[0]) for k, v in out.items() if k != "status"}


def _reference(fish, values, options, experiment, proto):
    fish, gait = designspace.design_fish_gait(fish, Gait(), values)
    r = ex.run(experiment, fish, gait, options, keep_series=False, **proto)  # the registry
    return {k: float(getattr(r, k)) for k in designspace.METRICS[experiment]}


def _assert_agree(fast_m, ref_m, label):
    assert set(fast_m) == set(ref_m)
    for k, r in ref_m.items():
        f = fast_m[k]
        if k == "max_feathering_deg":
            assert abs(f - r) <= MAX_FEATHERING_TOL_DEG, (label, k, f, r)
        elif math.isnan(r):
            assert math.isnan(f), (label, k, f, r)
        elif not math.isfinite(r):
            assert f == r, (label, k, f, r)
        else:
            tol = REL_TOL[k] * abs(r) + ABS_FLOOR.get(k, 0.0)
            assert abs(f - r) <= tol, (label, k, f, r, (f - r) / r if r else f - r)


def _opt(**kw):
    return ModelOptions(**kw)


STRIP, FULL, BOTH = (_opt(fin_added_mass="strip"), _opt(fin_inertia="full"),
                     _opt(fin_added_mass="strip", fin_inertia="full"))

# (experiment, joint, planform, design values, options)
CASES = [
    ("anchored", "JF1", "trapezoid", {"freq": 2.0}, _opt()),
    ("anchored", "JF1", "ellipse", {"freq": 2.0}, _opt()),
    ("anchored", "JF1", "table", {"freq": 2.0}, _opt()),
    ("anchored", "JF1", "sigma", {"freq": 2.0}, _opt()),
    ("anchored", "JF1", "rectangle", {"freq": 2.0}, STRIP),
    ("anchored", "JF1", "rectangle", {"freq": 2.0}, FULL),
    ("anchored", "JF1", "rectangle", {"freq": 2.0}, BOTH),
    ("anchored", "JF1", "trapezoid", {"freq": 1.5}, BOTH),
    ("anchored", "JF1", "ellipse", {"freq": 2.0}, _opt(stopper="contact", fin_added_mass="strip",
                                                      fin_inertia="full")),
    ("forward", "JF1", "trapezoid", {"freq": 2.0}, BOTH),
    ("forward", "rigid", "trapezoid", {"freq": 1.0, "pr": 3.0}, STRIP),
    # the full inertia's plate spins about its centre: under body_moment = "full" its angular
    # momentum about z enters the yaw (loads.plate_spin; without it the radius was 2.4 % off)
    ("turn", "JF1", "trapezoid", {"freq": 2.0}, _opt(fin_inertia="full", body_moment="full")),
]

SLOW_CASES = [
    (exp, joint, shape, {"freq": f}, opt)
    for exp in ("forward", "turn", "anchored")
    for joint, shape, f, opt in [
        ("JF1", "trapezoid", 2.0, _opt()),
        ("JF1", "ellipse", 1.5, _opt(stopper="contact")),
        ("JF1", "table", 2.0, _opt(flow="relative")),
        ("JF1", "sigma", 2.0, _opt(stopper="contact")),
        ("JF1", "rectangle", 2.0, STRIP),
        ("JF1", "rectangle", 2.0, FULL),
        ("JF1", "rectangle", 2.0, BOTH),
        ("JF1", "trapezoid", 2.0, _opt(stopper="contact", fin_added_mass="strip")),
        ("JF1", "trapezoid", 1.5, _opt(stopper="contact", fin_added_mass="strip",
                                       fin_inertia="full")),
        ("JF1", "rectangle", 2.0, _opt(flow="relative", fin_added_mass="strip",
                                       fin_inertia="full")),
        ("JF1", "ellipse", 2.0, _opt(flow="relative", fin_added_mass="strip",
                                     body_moment="full")),
        ("JF2", "table", 1.0, _opt(fin_inertia="full", stopper="contact")),
        ("rigid", "trapezoid", 1.0, _opt(fin_added_mass="strip")),
        ("rigid", "ellipse", 1.0, _opt(fin_added_mass="strip", flow="relative",
                                       body_moment="full")),
    ]
    if not (joint == "rigid" and exp == "anchored")
] + [
    # the upper feathering limit (its impacts: the strip water's jump, the axis moments at
    # rest on the limit) and the aoa readings
    ("forward", "JF1", "trapezoid", {"freq": 2.0, "max_feathering": 0.3}, BOTH),
    ("anchored", "JF1", "ellipse", {"freq": 2.5, "max_feathering": 0.25}, BOTH),
    ("forward", "JF1", "table", {"freq": 2.0}, _opt(aoa="3d", fin_added_mass="strip",
                                                   fin_inertia="full")),
]


def _id(case):
    exp, joint, shape, values, opt = case
    d = ModelOptions()
    o = ",".join(f"{k}={getattr(opt, k)}" for k in ("stopper", "flow", "body_moment",
                                                    "fin_added_mass", "fin_inertia")
                 if getattr(opt, k) != getattr(d, k))
    v = ",".join(f"{k}={x:g}" for k, x in values.items())
    return f"{exp}-{joint}-{shape}-{v}" + (f"-{o}" if o else "")


def _run(case):
    exp, joint, shape, values, opt = case
    fish = _fish(joint, shape)
    proto = {} if exp == "anchored" else SHORT
    _assert_agree(_fast(fish, values, opt, exp, proto),
                  _reference(fish, values, opt, exp, proto), _id(case))


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_engines_agree_on_the_fin_options(case):
    _run(case)


@pytest.mark.slow
@pytest.mark.parametrize("case", SLOW_CASES, ids=[_id(c) for c in SLOW_CASES])
def test_engines_agree_on_the_fin_options_everywhere(case):
    _run(case)


@pytest.mark.slow
@pytest.mark.parametrize("options", [_opt(), BOTH], ids=["paper", "strip+full"])
def test_engines_agree_on_the_full_protocol(options):
    """The 30-s protocol (no shortening) on a trapezoid."""
    fish = _fish("JF1", "trapezoid")
    _assert_agree(_fast(fish, {"freq": 2.0}, options, "forward", {}),
                  _reference(fish, {"freq": 2.0}, options, "forward", {}), "full-protocol")


def test_a_sweep_of_a_segmented_fin_in_a_current_takes_the_fast_path():
    """A segmented fin under the relative flow in a current (both fins' chains, the held body
    in the water: once refused by the fast engine, so the sweep took the reference path) now
    takes the fast path: the default engine says so in the dataset and the numbers are the
    reference path's within the engine's tolerance (measured 6.9e-8, 3.2e-7)."""
    import labriform as lf
    opt = ModelOptions(fin_segments=1, flow="relative")
    f = paper_fish("JF1")
    fish = dataclasses.replace(f, fluid=dataclasses.replace(f.fluid, current_x=0.002))
    ds = lf.evaluate_points({"freq": [2.0]}, fish=fish, options=opt, experiment="anchored")
    assert ds.attrs["engine"] == "fast"
    ref = _reference(fish, {"freq": 2.0}, opt, "anchored", {})
    for k in ("max_feathering_deg", "mean_thrust_n"):
        assert float(ds[k][0]) == pytest.approx(ref[k], rel=1e-4), k


def test_a_sweep_marks_a_fin_too_light_for_its_strip_water_invalid():
    import labriform as lf
    ds = lf.evaluate_points({"m_p": [0.0166, 1e-4], "freq": [2.0, 2.0]}, fish=paper_fish("JF1"),
                            options=STRIP, experiment="anchored")
    assert ds.attrs["engine"] == "fast"
    assert list(ds["status"].values) == [0, designspace.STATUS_CODES["invalid_parameter"]]
    assert math.isfinite(float(ds["max_feathering_deg"][0]))
    assert math.isnan(float(ds["max_feathering_deg"][1]))
