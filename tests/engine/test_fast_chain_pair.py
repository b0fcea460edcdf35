"""Both fins' chains marched with the body (engine/fast/chainpair.py; issue 10, must-show 5).

Under ``flow = "relative"`` in a turn or a current the two fins see different flows, so both
chains are marched with the planar body (the right fin as the mirror image of a left fin that
sees the body's sway and yaw negated). Checked here by invariants and by a second code path:
where the fins do mirror each other (a straight run in still water) the two chains marched
equal the one chain counted twice (:func:`chainmarch.relative_march`), and a current along
the heading keeps the run exactly straight; the time step's refinement; swept currents. The
reference path's agreement is in ``test_fast_chain_reference.py``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from labriform.engine.fast import flexfin as ff
from labriform.engine.fast import layout as K
from labriform.engine.fast.table import design_table
from labriform.params import Fish, Gait, ModelOptions, ParameterError

SHORT = {"settle": 3.0, "n_cycles": 2}


def _raw(cols, exp, opt, fish=None, method=K.METHOD_AUTO, steps=None, **proto):
    """Raw rows of the designs ``cols`` marched with ``method``."""
    fish = fish or Fish()
    n = np.size(next(iter(cols.values())))
    raw: list = []
    ff.evaluate_points(cols, n, fish=fish, gait=Gait(), options=opt, experiment=exp,
                       raw_out=raw, steps=steps, **proto)
    P, G, out = raw
    if method == K.METHOD_AUTO:
        return out
    rigid = replace(opt, fin_segments=0, fin_inertia="auto")
    st = dict(ff.step_settings(exp, opt.stopper, opt.flow), **(steps or {}))
    _, opts = design_table(cols, n, fish=fish, gait=Gait(), options=rigid, experiment=exp,
                           steps=st, **proto)
    opts[K.O_METHOD] = method
    again = np.full_like(out, np.nan)
    ff.run_pair_rows(P, G, opts, again)
    return again


_COLS = {"forward": [K.R_SPEED, K.R_ARC, K.R_WORK, K.R_THRUST, K.R_LMAX, ff.R_TIP],
         "anchored": [K.R_WORK, K.R_THRUST, K.R_LMAX, ff.R_TIP]}


@pytest.mark.parametrize("exp,stopper", [("forward", "reset"), ("forward", "contact"),
                                         ("anchored", "reset")])
def test_both_chains_marched_equal_the_mirrored_pair(exp, stopper):
    # a straight run in still water: the two chains and the planar body (chainpair.pair_march,
    # METHOD_INTEGRATE) against one chain counted twice with the surge alone (relative_march;
    # the anchored experiment's mirrored pair) -- two code paths for the same motion; the body
    # never turns nor sways
    freq = np.array([1.0, 2.0])
    opt = ModelOptions(fin_segments=2, stopper=stopper, flow="relative")
    proto = {} if exp == "anchored" else SHORT
    mirrored = _raw({"freq": freq}, exp, opt, **proto)
    both = _raw({"freq": freq}, exp, opt, method=K.METHOD_INTEGRATE, **proto)
    cols = _COLS[exp]
    # to 1e-12 of each metric's scale over the designs (the engines' convention): round-off
    # apart, which the contact stopper's impacts amplify (2e-17 m/s on a 1.8e-5 m/s speed,
    # 1.1e-12 of it, once both paths were compiled into the relative flow's entry point)
    got, want = both[:, cols], mirrored[:, cols]
    scale = np.abs(want).max(axis=0)
    assert np.all(scale > 0.0)
    err = np.abs(got - want) / scale
    assert err.max() <= 1e-12, err.max(axis=0)
    if exp == "forward":
        assert np.all(both[:, K.R_DPSI] == 0.0)


def test_a_current_along_the_heading_keeps_the_run_straight():
    # the two fins still mirror each other exactly (no sway, no yaw: both chains see the same
    # flow bitwise); a current across the heading yaws the body (by 5e-6 rad over the window)
    base = Fish()
    along = replace(base, fluid=replace(base.fluid, current_x=0.003))
    across = replace(base, fluid=replace(base.fluid, current_y=0.003))
    opt = ModelOptions(fin_segments=2, flow="relative")
    freq = {"freq": np.array([1.5])}
    a = _raw(freq, "forward", opt, along, **SHORT)
    b = _raw(freq, "forward", opt, across, **SHORT)
    assert a[0, K.R_DPSI] == 0.0 and np.isfinite(a[0, K.R_SPEED])
    assert b[0, K.R_DPSI] != 0.0


def test_the_relative_turn_steps_are_converged():
    # RELATIVE_TURN_REFINE: the turn's default steps within 1e-4 of twice as many (the still
    # water's slow turn, the resting fin pushed on and off its stopper; measured 5.8e-5 (N = 1)
    # against a run with 8x the steps)
    freq = {"freq": np.array([1.5, 2.0])}
    opt = ModelOptions(fin_segments=1, flow="relative")
    base = ff.step_settings("turn", "reset", "relative")
    assert base["n_power"] == ff.STEP_SETTINGS["n_power"] * ff.RELATIVE_TURN_REFINE
    fine = {k: (v * 2 if k != "max_step" else v / 2) for k, v in base.items()}
    a = ff.evaluate_points(freq, 2, fish=Fish(), gait=Gait(), options=opt, experiment="turn",
                           **SHORT)
    b = ff.evaluate_points(freq, 2, fish=Fish(), gait=Gait(), options=opt, experiment="turn",
                           steps=fine, **SHORT)
    for k in ("turning_radius_m", "turning_period_s", "max_feathering_deg"):
        assert np.max(np.abs(a[k] - b[k]) / np.abs(b[k])) < 1e-4, k


def test_swept_currents_under_the_relative_flow_equal_the_fishs_own():
    # a current as a design column (once refused with a segmented fin): each design equals
    # the run of the fish in that water, bitwise
    opt = ModelOptions(fin_segments=1, flow="relative")
    cols = {"current_x": np.array([0.0, 0.004]), "current_y": np.array([0.002, 0.0])}
    for exp in ("forward", "anchored"):
        proto = {} if exp == "anchored" else SHORT
        swept = ff.evaluate_points(cols, 2, fish=Fish(), gait=Gait(), options=opt,
                                   experiment=exp, **proto)
        for i in range(2):
            base = Fish()
            fish = replace(base, fluid=replace(base.fluid, current_x=cols["current_x"][i],
                                               current_y=cols["current_y"][i]))
            own = ff.evaluate_points({}, 1, fish=fish, gait=Gait(), options=opt,
                                     experiment=exp, **proto)
            for k in own:
                assert swept[k][i] == own[k][0], (exp, k)


def test_every_flow_and_experiment_is_covered():
    fish = Fish()
    current = replace(fish, fluid=replace(fish.fluid, current_y=0.01))
    for f in (fish, current):
        for flow in ("anchored", "relative"):
            for exp in ("forward", "turn", "anchored"):
                assert ff.supports(f, ModelOptions(fin_segments=4, flow=flow), exp)
    assert not ff.supports(fish, ModelOptions(fin_segments=0), "forward")
    with pytest.raises(ParameterError, match="fin_segments = 0"):
        ff.evaluate_points({"freq": np.array([1.0])}, 1, fish=fish, gait=Gait(),
                           options=ModelOptions(fin_segments=0), experiment="forward")
