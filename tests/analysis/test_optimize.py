"""Design optimisation (issue 12): variables through eq 33, the budget, determinism, feasibility,
fronts against a dense grid, picking, outputs.

The front-vs-grid checks compare the optimiser with an independent path: the full grid
evaluated by :func:`labriform.sweep.evaluate`, its non-dominated set and hypervolume. The
issue's full-size check (200 x 200, both stopper readings) is the ``slow`` test at the end.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

pytest.importorskip("pymoo")

from labriform import flexure
from labriform.cli import main
from labriform.io import load_config
from labriform.optimize import (
    Constraint,
    check_pick,
    optimize,
    parse_constraint,
    parse_objective,
    parse_variable,
)
from labriform.optimize.front import hypervolume, non_dominated
from labriform.optimize.problem import DesignSpace
from labriform.params import ModelOptions, ParameterError, paper_fish
from labriform.sweep import evaluate, evaluate_points

KS_FREQ = ["K_S=1e-6:1e-3:log", "freq=0.5:3"]
SPEED_COT = ["max:speed_m_s", "min:cost_of_transport"]


# ---------------------------------------------------------------- specifications
def test_parsing_reads_each_form():
    v = parse_variable("K_S=1e-6:1e-3:log")
    assert (v.name, v.lo, v.hi, v.log) == ("K_S", 1e-6, 1e-3, True)
    assert parse_variable("freq_hz=0.5:3").name == "freq"
    assert parse_variable("material=DM9850,FLX980").choices == ("DM9850", "FLX980")
    o = parse_objective("max:speed_m_s@q05", "forward")
    assert (o.sense, o.metric, o.quantile, o.name) == ("max", "speed_m_s", 0.05, "speed_m_s@q05")
    c = parse_constraint("max_feathering_deg <= 45", "forward")
    assert (c.metric, c.op, c.value) == ("max_feathering_deg", "<=", 45.0)
    assert np.allclose(c.violation([40.0, 45.0, 54.0, np.nan]), [0.0, 0.0, 0.2, 1.0])
    ge = Constraint("speed_m_s", ">=", 0.01)
    assert np.allclose(ge.violation([0.02, 0.005]), [0.0, 0.5])


@pytest.mark.parametrize("spec", ["K_Z=1:2", "freq=3:1", "freq=1:1", "K_D=0:1:log", "freq=0.01:3",
                                  "freq", "freq=1:2:lin", "material=wood", "n_span=1:4"])
def test_bad_variables_are_refused(spec):
    with pytest.raises(ParameterError):
        parse_variable(spec)


def test_metric_names_follow_the_experiment():
    assert parse_objective("min:turning_radius_m", "turn").metric == "turning_radius_m"
    with pytest.raises(ParameterError, match="turning_radius_m"):
        parse_objective("max:speed_m_s", "turn")
    with pytest.raises(ParameterError, match="knee"):
        check_pick("max:nothing", KS_FREQ, SPEED_COT)


# ---------------------------------------------------------------- eq 33 through the variables
def test_flexure_variables_reproduce_the_paper_joints():
    """depth_mm with FLX980 gives JF1-JF3 (eq 33); material DM9850 at 0.5 mm gives JF4's K_S
    and its kappa; a kappa variable sets K_D = kappa K_S."""
    space = DesignSpace([parse_variable("depth_mm=0.2:3")], paper_fish("JF1"))
    cols = space.columns(np.array([[0.5], [1.0], [1.5]]))
    for i, name in enumerate(("JF1", "JF2", "JF3")):
        j = paper_fish(name).joint
        assert cols["K_S"][i] == pytest.approx(j.K_S, rel=1e-12)
        assert cols["K_D"][i] == pytest.approx(j.K_D, rel=1e-12)
    space = DesignSpace([parse_variable("material=FLX980,DM9850"),
                         parse_variable("kappa=0.01:1")], paper_fish("JF1"))
    X = space.encode({"material": ["DM9850", "FLX980"], "kappa": [0.2, 0.5]})
    cols = space.columns(X)
    assert cols["K_S"][0] == pytest.approx(0.0018, rel=1e-12)     # JF4 as printed
    assert cols["K_S"][1] == pytest.approx(1.31e-4, rel=1e-12)    # JF1
    assert np.allclose(cols["K_D"] / cols["K_S"], [0.2, 0.5], rtol=1e-12)
    space = DesignSpace([parse_variable("material=FLX980,DM9850")], paper_fish("JF1"))
    cols = space.columns(space.encode({"material": ["DM9850"]}))
    assert cols["K_D"][0] / cols["K_S"][0] == pytest.approx(flexure.DM9850.kappa, rel=1e-12)
    # width and thickness: K_S ~ d h^3 (eq 33)
    space = DesignSpace([parse_variable("width_mm=2:8"), parse_variable("thickness_mm=0.5:2")],
                        paper_fish("JF1"))
    cols = space.columns(np.array([[8.0, 1.0], [4.0, 2.0]]))
    assert np.allclose(cols["K_S"] / 1.31e-4, [2.0, 8.0], rtol=1e-12)


def test_conflicting_variables_are_refused():
    with pytest.raises(ParameterError, match="one of them"):
        DesignSpace([parse_variable("K_S=1e-5:1e-4"), parse_variable("depth_mm=0.2:2")],
                    paper_fish("JF1"))
    with pytest.raises(ParameterError, match="feathering joint"):
        DesignSpace([parse_variable("depth_mm=0.2:2")], paper_fish("rigid"))


# ---------------------------------------------------------------- budget, determinism, feasibility
@pytest.mark.parametrize("budget,pop", [(1, 100), (57, 20), (250, 100), (333, 50)])
def test_the_budget_is_never_exceeded(budget, pop):
    r = optimize(KS_FREQ, SPEED_COT, budget=budget, pop_size=pop, seed=3)
    assert r.n_evaluations == budget          # spent whole, never exceeded
    assert r.front.n_evaluations == r.n_evaluations


def test_same_seed_same_front_other_seed_other_designs():
    a = optimize(KS_FREQ, SPEED_COT, budget=400, seed=5)
    b = optimize(KS_FREQ, SPEED_COT, budget=400, seed=5)
    c = optimize(KS_FREQ, SPEED_COT, budget=400, seed=6)
    assert np.array_equal(a.front.X, b.front.X)
    assert a.front.hypervolume == b.front.hypervolume
    assert not np.array_equal(a.front.X, c.front.X)


def test_no_returned_design_violates_a_constraint_and_the_front_is_non_dominated():
    r = optimize(KS_FREQ, SPEED_COT, ["max_feathering_deg<=30", "speed_m_s>=0.01"],
                 budget=600, seed=2)
    f = r.front
    assert f.size >= 2
    assert np.all(f.metrics["max_feathering_deg"] <= 30.0)
    assert np.all(f.metrics["speed_m_s"] >= 0.01)
    assert np.all(f.status == 0)
    # re-evaluated independently, the designs give the same metrics
    ds = evaluate_points(f.columns)
    assert np.allclose(ds.speed_m_s.values, f.metrics["speed_m_s"], rtol=1e-12)
    F = np.column_stack([-f.metrics["speed_m_s"], f.metrics["cost_of_transport"]])
    assert non_dominated(F).size == f.size


def test_an_infeasible_problem_says_so_and_gives_the_least_violating_design(capsys):
    r = optimize(KS_FREQ, ["max:speed_m_s"], ["speed_m_s>=1"], budget=150, seed=0)
    assert not r.feasible and r.front.size == 0
    lv = r.front.least_violating
    assert lv["violation"] > 0 and {"K_S", "freq", "speed_m_s"} <= set(lv)
    rc = main(["optimize", "--var", "freq=0.5:3", "--objective", "max:speed_m_s",
               "--constraint", "speed_m_s>=1", "--budget", "100"])
    err = capsys.readouterr().err.splitlines()
    assert rc == 1 and len(err) == 1 and "infeasible" in err[0] and "least violating" in err[0]


def test_servo_rate_limit_is_always_on():
    # 200 deg/s: gamma_A = 25 deg at f Hz peaks at pi * 25 * 2 f deg/s -> f <= 1.27 Hz
    opts = ModelOptions(servo_rate_limit=math.radians(200.0))
    r = optimize(["freq=0.5:3"], ["max:speed_m_s"], options=opts, budget=300, seed=1)
    f_max = 200.0 / (math.pi * 25.0 * 2.0)
    assert r.front.values["freq"][0] <= f_max * (1 + 1e-9)
    assert r.front.values["freq"][0] == pytest.approx(f_max, rel=0.02)


# ---------------------------------------------------------------- against a grid (default reading)
@functools.lru_cache(maxsize=4)
def _grid(n, options):
    """The K_S x freq grid (kept for the cases that share it: a contact grid takes minutes)."""
    return evaluate({"K_S": np.geomspace(1e-6, 1e-3, n), "freq": np.linspace(0.5, 3, n)},
                    options=options)


def _grid_front(n, constraint=None, options=None):
    ds = _grid(n, options or ModelOptions())
    sp, cot = ds.speed_m_s.values.ravel(), ds.cost_of_transport.values.ravel()
    ok = ds.status.values.ravel() == 0
    if constraint is not None:
        ok &= ds.max_feathering_deg.values.ravel() <= constraint
    F = np.column_stack([-sp[ok], cot[ok]])
    ref = np.array([0.0, 1.05 * cot[ok].max()])
    return ds, hypervolume(F[non_dominated(F)], ref), ref


@pytest.mark.parametrize("constraint", [None, 30.0])
def test_front_reaches_the_dense_grid_hypervolume_with_a_tenth_of_its_evaluations(constraint):
    """Must show 1 under the default (reset) reading: >= 99 % of the hypervolume of a dense
    200 x 200 grid's non-dominated set, reference (speed 0, 1.05 x the grid's largest
    feasible cost of transport), with 10 % of the grid's evaluations, for seeds 0-4."""
    n = 200
    _, hv_grid, ref = _grid_front(n, constraint)
    cons = [f"max_feathering_deg<={constraint:g}"] if constraint else []
    for seed in range(5):
        r = optimize(KS_FREQ, SPEED_COT, cons, budget=n * n // 10, seed=seed,
                     reference={"speed_m_s": 0.0, "cost_of_transport": float(ref[1])})
        assert r.n_evaluations <= n * n // 10
        assert r.front.hypervolume >= 0.99 * hv_grid, (seed, r.front.hypervolume / hv_grid)
        if constraint:
            assert np.all(r.front.metrics["max_feathering_deg"] <= constraint)


def test_single_objective_finds_the_grid_optimum_within_its_resolution():
    n = 100
    ds, _, _ = _grid_front(n, 30.0)
    speed = ds.speed_m_s.where((ds.status == 0) & (ds.max_feathering_deg <= 30))
    best = speed.max().item()
    i, j = np.unravel_index(int(np.nanargmax(speed.values)), speed.shape)
    r = optimize(KS_FREQ, ["max:speed_m_s"], ["max_feathering_deg<=30"], budget=n * n // 10,
                 seed=0)
    assert r.front.size == 1
    # the optimum lies on the feathering bound at the top frequency: within the grid's
    # resolution in position (below), and so within a fraction of a percent in speed
    assert r.front.metrics["speed_m_s"][0] >= best * (1 - 5e-3)
    step_ks = math.log10(ds.K_S.values[1] / ds.K_S.values[0])
    step_f = ds.freq.values[1] - ds.freq.values[0]
    assert abs(math.log10(r.front.values["K_S"][0] / ds.K_S.values[i])) <= 2 * step_ks
    assert abs(r.front.values["freq"][0] - ds.freq.values[j]) <= 2 * step_f


# ---------------------------------------------------------------- picking and outputs
def test_knee_and_extremes_are_designs_of_the_front():
    r = optimize(KS_FREQ, SPEED_COT, budget=400, seed=1)
    f = r.front
    knee = r.pick("knee")
    assert any(np.isclose(knee["K_S"], f.values["K_S"]))
    fastest = r.pick("max:speed_m_s")
    assert fastest["speed_m_s"] == pytest.approx(f.metrics["speed_m_s"].max(), rel=0)
    assert r.pick("min:cost_of_transport")["cost_of_transport"] == f.metrics[
        "cost_of_transport"].min()


def test_cli_writes_front_json_and_a_picked_config_that_reproduces_its_metrics(tmp_path, capsys):
    out, pick, fig = tmp_path / "front.nc", tmp_path / "best.toml", tmp_path / "front.png"
    rc = main(["optimize", "--var", "K_S=1e-6:1e-3:log", "--var", "freq=0.5:3",
               "--objective", "max:speed_m_s", "--objective", "min:cost_of_transport",
               "--constraint", "max_feathering_deg<=45", "--budget", "300", "--seed", "4",
               "--json", "--out", str(out), "--pick-out", str(pick), "--plot", str(fig)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    d = json.loads(cap.out)
    assert {"n_evaluations", "pareto", "hypervolume", "reference_point", "picked"} <= set(d)
    assert d["n_evaluations"] <= 300 and len(d["pareto"]) >= 1
    assert all({"K_S", "freq", "speed_m_s", "cost_of_transport", "max_feathering_deg"} <= set(p)
               for p in d["pareto"])
    assert all(p["max_feathering_deg"] <= 45 for p in d["pareto"])
    import xarray as xr
    with xr.open_dataset(out) as ds:
        assert ds.sizes["design"] == len(d["pareto"])
        assert np.allclose(ds.speed_m_s.values, [p["speed_m_s"] for p in d["pareto"]])
        assert ds.attrs["seed"] == 4 and "max_feathering_deg<=45" in ds.attrs[
            "design_constraints"]
    assert fig.stat().st_size > 1000
    cfg = load_config(pick)
    ds = evaluate_points({}, fish=cfg.fish, gait=cfg.gait, options=cfg.options)
    assert ds.speed_m_s.values[0] == pytest.approx(d["picked"]["speed_m_s"], rel=1e-9)


def test_fronts_across_readings_and_their_agreement():
    r = optimize(KS_FREQ, SPEED_COT, budget=300, seed=0, across="stopper=reset,contact")
    assert [f.reading for f in r.fronts] == ["stopper=reset", "stopper=contact"]
    assert r.fronts[1].options.stopper == "contact"
    for i, f in enumerate(r.fronts):
        assert f.robust is not None and f.robust.shape == (f.size,)
        other = r.fronts[1 - i]
        # re-check one design by hand: run it under the other reading, compare with that front
        k = int(np.flatnonzero(f.robust)[0]) if f.robust.any() else 0
        ds = evaluate_points({n: v[k:k + 1] for n, v in f.columns.items()},
                             options=other.options)
        a = np.array([-ds.speed_m_s.values[0], ds.cost_of_transport.values[0]])
        theirs = np.column_stack([-other.metrics["speed_m_s"],
                                  other.metrics["cost_of_transport"]])
        dominated = bool(np.any(np.all(theirs <= a, axis=1) & np.any(theirs < a, axis=1)))
        assert (not dominated and ds.status.values[0] == 0) == bool(f.robust[k])


# ---------------------------------------------------------------- the check, full size
@pytest.mark.slow
@pytest.mark.parametrize("stopper,constraint", [
    ("contact", None),
    # The hard case: under the contact reading the feasible designs with max_feathering_deg
    # <= 30 above ~2 Hz form a band of K_S only ~0.06 decades wide (softer: the feathering
    # exceeds 30 deg; stiffer: the fish swims backward), and the front's fast end lies in it,
    # at the 3-Hz bound. Without the local search around the front (optimize/polish.py) 18 of
    # seeds 0-19 reached 0.99 (seed 8: 0.979, seed 12: 0.958); with it all 20 (lowest 0.993).
    ("contact", 30.0)])
def test_front_vs_dense_200x200_grid(stopper, constraint):
    """Must show 1 under the contact reading (the reset reading: the default-suite test
    above): >= 99 % of the 200 x 200 grid's hypervolume with <= 10 % of its evaluations, for
    seeds 0-4 (0-19 with the constraint); the single-objective optimum within the grid's
    resolution."""
    opts = ModelOptions(stopper=stopper)
    n = 200
    ds, hv_grid, ref = _grid_front(n, constraint, opts)
    cons = [f"max_feathering_deg<={constraint:g}"] if constraint else []
    for seed in range(20 if constraint else 5):
        r = optimize(KS_FREQ, SPEED_COT, cons, options=opts, budget=n * n // 10, seed=seed,
                     reference={"speed_m_s": 0.0, "cost_of_transport": float(ref[1])})
        assert r.n_evaluations <= n * n // 10
        assert r.front.hypervolume >= 0.99 * hv_grid, (seed, r.front.hypervolume / hv_grid)
    ok = ds.status == 0
    if constraint:
        ok &= ds.max_feathering_deg <= constraint
    best = ds.speed_m_s.where(ok).max().item()
    r = optimize(KS_FREQ, ["max:speed_m_s"], cons, options=opts, budget=n * n // 10, seed=0)
    assert r.front.metrics["speed_m_s"][0] >= best * (1 - 2e-3)


# ---------------------------------------------------------------- robust to the data
def _joint_fit(seed, freqs=(0.5, 1.0, 1.5, 2.0, 2.5, 3.0), rel_std=0.02):
    """K_S, K_D fitted to synthetic JF1 speeds made by the model at known values (+ noise)."""
    from labriform import identify as idf
    from labriform.measurements import Measurement, MeasurementSet
    from labriform.params import FeatheringJoint
    from labriform.uncertainty import ParameterUncertainty
    truth = paper_fish(FeatheringJoint(K_S=1.8e-4, K_D=3.5e-5, name="JF1"))
    empty = MeasurementSet(tuple(Measurement("forward", "JF1", f, 25.0, 1.0, "speed_m_s", 1.0,
                                             1.0) for f in freqs), "synthetic")
    exact = idf.MeasurementModel(empty, ["C_D"], fish=truth)([[truth.body.C_D]])[0]
    std = rel_std * np.abs(exact)
    noise = np.random.default_rng(seed).standard_normal(exact.size)
    res = idf.identify(empty.with_values(exact + std * noise).with_stds(std), "K_S,K_D",
                       fish=paper_fish("JF1"))
    return truth, res, ParameterUncertainty.from_fit(res.fit)


GAIT_VARS = ["freq=0.5:3", "amplitude=10:40"]


def test_uncertainty_is_propagated_with_the_same_draws_for_every_design():
    _, res, unc = _joint_fit(0)
    r = optimize(GAIT_VARS, ["max:speed_m_s", "max:speed_m_s@q05"], fish=res.fish,
                 uncertainty=unc, samples=64, budget=200, seed=3)
    f = r.front
    p = f.propagated["speed_m_s"]
    assert np.all(p["q05"] <= p["mean"]) and np.all(p["mean"] <= p["q95"])
    assert np.all(p["q95"] > p["q05"])
    # two code paths: the optimised quantile and the quantile propagated afterwards use the
    # same draws, so they agree exactly
    assert np.array_equal(f.objectives["speed_m_s@q05"], p["q05"])
    # and by hand: the draws of the same seed, one design
    draws = unc.sample(64, 3)
    k = 0
    ds = evaluate_points({**{n: np.repeat(v[k], 64) for n, v in f.columns.items()}, **draws},
                         fish=res.fish)
    assert np.quantile(ds.speed_m_s.values, 0.05) == pytest.approx(p["q05"][k], rel=1e-12)
    assert r.to_dict()["pareto"][0]["speed_m_s@q95"] == p["q95"][0]


def test_an_undetermined_parameter_is_refused_not_drawn():
    from labriform.uncertainty import ParameterUncertainty
    unc = ParameterUncertainty(("C_L",), np.array([4.2]), (True,), np.array([[1e9]]))
    with pytest.raises(ParameterError, match="undetermined"):
        optimize(["freq=0.5:3"], ["max:speed_m_s"], uncertainty=unc, budget=10)


def test_identify_out_feeds_optimize_uncertainty(tmp_path, capsys):
    from labriform.measurements import bundled_path
    fitted = tmp_path / "fitted.toml"
    assert main(["identify", str(bundled_path()), "--joint", "JF1", "--select",
                 "experiment=forward", "--fit", "K_S,K_D", "--out", str(fitted)]) == 0
    capsys.readouterr()
    rc = main(["optimize", "--var", "freq=0.5:3", "--objective", "max:speed_m_s",
               "--objective", "min:cost_of_transport", "--uncertainty", str(fitted),
               "--samples", "32", "--budget", "150", "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    d = json.loads(cap.out)
    assert all(p["speed_m_s@q05"] <= p["speed_m_s@q95"] for p in d["pareto"])


@pytest.mark.slow
def test_the_band_covers_the_true_speed_for_most_but_not_all_pareto_designs():
    """Must show 3: synthetic speeds from known K_S, K_D (2 % noise, six frequencies), 20 noise
    seeds; the 5-95 % band of every Pareto design's speed against the true model's speed.

    Measured: pooled coverage 0.802 over seeds 0-19 (0.800 after a rebuild of the kernels:
    roundoff moves a fit, and 20 seeds sit at the requirement's edge), median relative band
    width 2.4 %. Per
    seed the coverage is nearly all or nothing (one fit moves every design's band together),
    so 20 seeds resolve it only to ~0.07; over seeds 0-99 it is 0.845 (the misses are
    the fits whose ln K_D lands beyond ~1.7 standard errors, 16 % of them against the 10 % a
    Gaussian estimator would give: the linearised covariance is slightly narrow)."""
    covered, widths = [], []
    for seed in range(20):
        truth, res, unc = _joint_fit(seed)
        r = optimize(GAIT_VARS, ["max:speed_m_s", "min:cost_of_transport"], fish=res.fish,
                     uncertainty=unc, samples=200, budget=300, seed=seed)
        f = r.front
        true_speed = evaluate_points(f.columns, fish=truth).speed_m_s.values
        lo, hi = f.propagated["speed_m_s"]["q05"], f.propagated["speed_m_s"]["q95"]
        covered.append((true_speed >= lo) & (true_speed <= hi))
        widths.append((hi - lo) / f.metrics["speed_m_s"])
    rate = float(np.concatenate(covered).mean())
    print(f"pooled coverage {rate:.3f}, median relative band width "
          f"{np.median(np.concatenate(widths)):.4f}")
    assert 0.80 <= rate <= 0.98
