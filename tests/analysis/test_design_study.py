"""The design study (labriform.studies.design): the speed–efficiency Pareto fronts of the joint
under both stopper readings, JF1–JF3 beside them, and the statements checked on them.

The study runs once, on the real fast engine, at a small budget; the tests re-evaluate its
designs independently (``labriform.sweep.evaluate_points``, a brute-force dominance test) rather
than trusting the optimiser's own bookkeeping.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from labriform.io import load_config, write_netcdf
from labriform.params import JOINTS, Gait, ModelOptions, paper_fish
from labriform.studies import QUICK, design, design_checks
from labriform.studies.design import (MARK_FREQS, TRADE_OFF, design_study, front_gap,
                                      non_dominated_mask)
from labriform.sweep import evaluate_points

pytest.importorskip("pymoo")

#: a small budget: the fronts are rough, but every property below holds at any budget
SMALL = replace(QUICK, name="small", design_budget=60, geometry_budget=60, design_pop=12)
GAIT = Gait.from_deg(1.0, 25.0, 1.0)


@pytest.fixture(scope="module")
def study():
    return design_study(SMALL)


def _front(ds, problem, reading):
    sel = (ds["problem"].values == problem) & (ds["reading"].values == reading)
    return ds.isel(design=np.flatnonzero(sel))


def _readings(ds):
    return [str(r) for r in ds["mark_reading"].values]


def _dominated_by(p, F):
    """Whether some row of F (both objectives maximised) dominates the point p."""
    return bool(np.any(np.all(F >= p, axis=1) & np.any(F > p, axis=1)))


# ---------------------------------------------------------------------------- the fronts

def test_both_problems_under_both_readings(study):
    ds = study.data
    assert _readings(study.data) == ["stopper=reset", "stopper=contact"]
    for problem in design.PROBLEMS:
        for reading in _readings(ds):
            f = _front(ds, problem, reading)
            assert f.sizes["design"] >= 1, (problem, reading)
            assert np.all(np.isfinite(f["speed_m_s"])) and np.all(np.isfinite(f["efficiency"]))
            assert int(f["knee"].sum()) == 1
    depth = ds.isel(design=np.flatnonzero(ds["problem"].values == "depth"))
    # the depth problem holds the paper's width, thickness and material
    assert set(depth["width_mm"].values) == {4.0} and set(depth["thickness_mm"].values) == {1.0}
    assert set(depth["material"].values) == {"FLX980"}
    assert float(depth["depth_mm"].min()) >= 0.3 and float(depth["depth_mm"].max()) <= 3.0
    assert float(ds["freq"].min()) >= 0.5 and float(ds["freq"].max()) <= 3.0


def test_front_designs_are_non_dominated_among_themselves(study):
    ds = study.data
    for problem in design.PROBLEMS:
        for reading in _readings(ds):
            f = _front(ds, problem, reading)
            F = np.column_stack([f["speed_m_s"].values, f["efficiency"].values])
            for i in range(F.shape[0]):
                assert not _dominated_by(F[i], np.delete(F, i, axis=0)), (problem, reading, i)
            assert non_dominated_mask(F[:, 0], F[:, 1]).all()


def test_eq33_resolves_the_geometry(study):
    """K_S = E d h^3 / (12 l) from each design's material and geometry; K_D = kappa K_S."""
    from labriform import flexure
    ds = study.data
    for i in range(ds.sizes["design"]):
        d = ds.isel(design=i)
        m = flexure.MATERIALS[str(d["material"].values)]
        ks = m.E * float(d["width_mm"]) * float(d["thickness_mm"]) ** 3 * 1e-9 / (
            12.0 * float(d["depth_mm"]))
        assert float(d["K_S"]) == pytest.approx(ks, rel=1e-9)
        assert float(d["K_D"]) == pytest.approx(m.kappa * ks, rel=1e-9)


def test_front_values_are_the_engine_values(study):
    """A few front designs re-run through evaluate_points give the front's metrics."""
    ds = study.data
    for reading in _readings(ds):
        f = _front(ds, "geometry", reading)
        idx = np.unique(np.linspace(0, f.sizes["design"] - 1, 3).round().astype(int))
        sub = f.isel(design=idx)
        opts = ModelOptions(stopper=reading.partition("=")[2])
        got = evaluate_points({"K_S": sub["K_S"].values, "K_D": sub["K_D"].values,
                               "freq": sub["freq"].values}, fish=paper_fish("JF1"), gait=GAIT,
                              options=opts)
        for m in ("speed_m_s", "efficiency"):
            np.testing.assert_allclose(got[m].values, sub[m].values, rtol=1e-12)


def test_robust_flags_agree_with_a_direct_re_evaluation(study):
    """A design is robust when, run under the other reading, no design of that reading's front
    dominates it (and it still swims: status ok)."""
    ds = study.data
    own, other = _readings(ds)
    for problem in design.PROBLEMS:
        for mine, theirs in ((own, other), (other, own)):
            f = _front(ds, problem, mine)
            g = _front(ds, problem, theirs)
            idx = np.unique(np.linspace(0, f.sizes["design"] - 1, 4).round().astype(int))
            sub = f.isel(design=idx)
            opts = ModelOptions(stopper=theirs.partition("=")[2])
            run = evaluate_points({"K_S": sub["K_S"].values, "K_D": sub["K_D"].values,
                                   "freq": sub["freq"].values}, fish=paper_fish("JF1"),
                                  gait=GAIT, options=opts)
            G = np.column_stack([g["speed_m_s"].values, g["efficiency"].values])
            for k in range(idx.size):
                p = np.array([run["speed_m_s"].values[k], run["efficiency"].values[k]])
                ok = int(run["status"].values[k]) == 0
                # a tolerance as the optimiser's (1e-12 relative): a design re-evaluated as
                # itself must not count as dominating itself
                want = ok and not _dominated_by(p * (1 + 1e-12 * np.sign(p)), G)
                assert bool(sub["robust"].values[k]) == want, (problem, mine, k, p)


# ---------------------------------------------------------------------------- JF1–JF3

def test_marks_are_the_paper_joints_re_evaluated(study):
    ds = study.data
    assert list(ds["joint"].values) == ["JF1", "JF2", "JF3"]
    np.testing.assert_array_equal(ds["mark_freq"].values, MARK_FREQS)
    for reading in _readings(ds):
        opts = ModelOptions(stopper=reading.partition("=")[2])
        for joint in ("JF1", "JF3"):
            # the preset fish itself, not the study's (K_S, K_D) columns
            ref = evaluate_points({"freq": [2.0, 3.0]}, fish=paper_fish(joint), gait=GAIT,
                                  options=opts)
            d = ds.sel(mark_reading=reading, joint=joint, mark_freq=[2.0, 3.0])
            np.testing.assert_allclose(d["mark_speed_m_s"].values, ref["speed_m_s"].values,
                                       rtol=1e-12)
            np.testing.assert_allclose(d["mark_efficiency"].values, ref["efficiency"].values,
                                       rtol=1e-12)
        assert float(ds["joint_K_S"].sel(joint="JF2")) == JOINTS["JF2"].K_S


def test_mark_gaps_by_brute_force(study):
    ds = study.data
    for reading in _readings(ds):
        f = _front(ds, "depth", reading)
        for joint in ds["joint"].values:
            d = ds.sel(mark_reading=reading, joint=joint)
            for k in range(d.sizes["mark_freq"]):
                v, e = float(d["mark_speed_m_s"][k]), float(d["mark_efficiency"][k])
                g = float(d["mark_gap"][k])
                if v <= 0 or e <= 0:
                    assert math.isnan(g)
                    continue
                # the smallest factor that lifts the point clear of every front design
                want = max(min(fv / v, fe / e) for fv, fe in
                           zip(f["speed_m_s"].values, f["efficiency"].values)) - 1
                assert g == pytest.approx(want, rel=1e-12, abs=1e-15)
                scaled = np.array([v, e]) * (1 + g) * (1 + 1e-9)
                F = np.column_stack([f["speed_m_s"].values, f["efficiency"].values])
                assert not _dominated_by(scaled, F)


def test_front_gap():
    fv, fe = np.array([1.0, 2.0]), np.array([2.0, 1.0])
    g = front_gap([1.0, 0.5, 4.0, -1.0, 1.0], [2.0, 1.0, 4.0, 1.0, 0.0], fv, fe)
    assert g[0] == pytest.approx(0.0)        # a front design itself
    assert g[1] == pytest.approx(1.0)        # half of (1, 2) in both: needs twice
    assert g[2] < 0                          # beyond the front
    assert math.isnan(g[3]) and math.isnan(g[4])   # does not swim forward
    assert np.isnan(front_gap([1.0], [1.0], [], [])).all()


# ---------------------------------------------------------------------------- the statements

def test_statements_follow_the_data(study):
    ds = study.data
    got = {c.key: c.evaluate({"design": study}) for c in design_checks.CLAIMS}
    assert list(got) == ["D1", "D2", "D3", "D4", "D5"]
    own = _readings(ds)[0]
    f = _front(ds, "depth", own)

    def spread(m):
        v = f[m].values
        return np.ptp(v) / np.max(np.abs(v))
    trade = f.sizes["design"] > 1 and min(spread("speed_m_s"), spread("efficiency")) > TRADE_OFF
    assert got["D1"].reproduced is bool(trade)
    if not trade:
        assert got["D3"].reproduced is None and "peak at the same design" in got["D1"].reason
    assert got["D4"].reproduced is bool(f["robust"].values.any())
    g = ds["mark_gap"].sel(mark_reading=own, joint="JF1").values
    assert got["D5"].reproduced is bool(np.nanmin(g) <= design_checks.NEAR_FRONT)
    for x in got.values():
        assert x.model and (x.reproduced is not False or x.reason), x.key


def test_no_trade_off_front_is_one_design_in_effect():
    """A front whose objectives spread by under 1 % (the optimiser's near-duplicates at one
    optimum) offers no trade-off; one that spreads offers one."""
    def fake(speeds, effs):
        n = len(speeds)
        return xr.Dataset({"speed_m_s": ("design", speeds), "efficiency": ("design", effs)},
                          coords={"freq": ("design", np.linspace(1, 2, n)),
                                  "K_S": ("design", np.linspace(1e-5, 1e-4, n))})
    assert design_checks._single_point(fake([0.04, 0.03999, 0.039995], [0.03, 0.0301, 0.03005]))
    assert design_checks._single_point(fake([0.04], [0.03]))
    assert not design_checks._single_point(fake([0.04, 0.02], [0.01, 0.03]))


# ---------------------------------------------------------------------------- outputs

def test_knee_config_round_trips(study, tmp_path):
    """The knee's config file reads back as the knee design: swimming it gives its speed."""
    ds = study.data
    for reading, text in study.extra["knee_toml"].items():
        path = tmp_path / "knee.toml"
        path.write_text(text)
        cfg = load_config(path)
        knee = _front(ds, "geometry", reading)
        knee = knee.isel(design=int(np.argmax(knee["knee"].values)))
        assert cfg.fish.joint.K_S == pytest.approx(float(knee["K_S"]), rel=1e-12)
        assert cfg.fish.joint.K_D == pytest.approx(float(knee["K_D"]), rel=1e-12)
        assert cfg.gait.frequency == pytest.approx(float(knee["freq"]), rel=1e-12)
        assert cfg.options.stopper == reading.partition("=")[2]
        run = evaluate_points({"freq": [cfg.gait.frequency]}, fish=cfg.fish, gait=cfg.gait,
                              options=cfg.options)
        assert float(run["speed_m_s"][0]) == pytest.approx(float(knee["speed_m_s"]), rel=1e-12)


def test_dataset_writes_to_netcdf(study, tmp_path):
    write_netcdf(study.data, tmp_path / "design.nc")
    with xr.open_dataset(tmp_path / "design.nc") as back:
        np.testing.assert_array_equal(back["material"].values, study.data["material"].values)
        np.testing.assert_array_equal(back["reading"].values, study.data["reading"].values)
        np.testing.assert_allclose(back["mark_gap"].values, study.data["mark_gap"].values)
    assert study.figure is not None and "seed 0" in study.caption


def test_seed_determinism(study):
    again = design_study(SMALL)
    xr.testing.assert_identical(again.data, study.data)
    assert again.extra["knee_toml"] == study.extra["knee_toml"]
    other = design_study(SMALL, seed=1)
    assert other.data.attrs["seed"] == 1
    assert not other.data["speed_m_s"].equals(study.data["speed_m_s"])
