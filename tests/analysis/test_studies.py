"""The paper's studies (labriform.studies): assembly of every study's Dataset, the findings
checks, and a few cells against the reference path.

Most tests replace the engine behind ``labriform.evaluate_points`` by an analytic stand-in whose
metrics are distinct functions of each design (joint K_S, K_D, frequency, P/R): a study that
puts a design in the wrong cell, converts T_p to frequency wrongly or mixes joints up fails.
The real engine is checked on a few cells against the reference path (DESIGN §4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

import labriform as lf
from labriform import designspace, report, sweep
from labriform.params import FeatheringJoint, Gait, ModelOptions, joint_preset, paper_fish
from labriform.studies import common, design, findings, rigid
from labriform.studies import fin as fin_study
from labriform.studies.common import QUICK, Resolution, forward_by_joint
from labriform.studies.efficiency import efficiency_map_summary

TINY = Resolution(name="tiny", freqs=(1.0, 2.0, 3.0), validation_freqs=(1.0, 2.0),
                  tp=(0.3, 0.6), prs=(1.0, 2.0), map_freqs=(1.0, 2.0),
                  map_ks=(1e-5, 1e-4, 1e-3), option_freqs=(1.0, 2.0), table_freqs=(1.0, 2.0))


# ---------------------------------------------------------------------------- stand-in engine

def fake_metrics(fish, gait, experiment) -> dict[str, float]:
    """Analytic metrics, distinct for each (joint, K_S, K_D, frequency, P/R)."""
    f, pr = gait.frequency, gait.pr
    j = fish.joint
    if isinstance(j, FeatheringJoint):
        h = 1.0 / (1.0 + 1e4 * j.K_S) + 1e3 * j.K_D
        lam = 10.0 * f / (1.0 + 1e4 * j.K_S)
    else:
        h, lam = pr - 1.0, 0.0
    v = 0.01 * f * h * (1.0 + 0.1 * pr)
    if experiment == "forward":
        return {"speed_m_s": v, "speed_bl_s": v / fish.body.length,
                "strouhal": f / (v if v else math.nan), "efficiency": 0.01 * h + 1e-3 * f,
                "froude_efficiency": 0.02 * h, "cost_of_transport": 1.0 + f,
                "max_feathering_deg": lam}
    if experiment == "turn":
        return {"turning_radius_m": 0.05 + 0.01 * f * h, "turning_period_s": 60.0 / f,
                "max_feathering_deg": lam}
    return {"max_feathering_deg": lam, "mean_thrust_n": 1e-3 * f * f * h}


def fake_evaluate_points(points, *, fish=None, gait=None, options=None, experiment="forward",
                         engine="fast", progress=None):
    fish = fish or paper_fish("JF1")
    gait = gait or Gait()
    options = options or ModelOptions()
    cols = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in points.items()}
    n = next(iter(cols.values())).size if cols else 1
    out = {k: np.full(n, np.nan) for k in designspace.METRICS[experiment]}
    for i in range(n):
        f, g = designspace.design_fish_gait(fish, gait, {k: v[i] for k, v in cols.items()})
        for k, v in fake_metrics(f, g, experiment).items():
            out[k][i] = v
        if progress:
            progress(i + 1, n)
    ds = xr.Dataset({k: ("design", v, {"units": designspace.UNITS[k]}) for k, v in out.items()},
                    coords={"design": np.arange(n), **{k: ("design", v) for k, v in cols.items()},
                            "status": ("design", np.zeros(n, dtype=np.int8))})
    ds.attrs.update({"engine": "stand-in", **common.options_attrs(options)})
    return ds


@pytest.fixture
def fake_engine(monkeypatch):
    for mod in (sweep, common, rigid, design):
        monkeypatch.setattr(mod, "evaluate_points", fake_evaluate_points)
    return fake_metrics


def _fg(joint, freq, pr=1.0):
    return paper_fish(joint) if isinstance(joint, str) else lf.Fish(joint=joint), \
        Gait.from_deg(freq, 25.0, pr)


# ---------------------------------------------------------------------------- assembly

def test_forward_by_joint_puts_each_design_in_its_cell(fake_engine):
    calls = []
    ds = forward_by_joint(["JF1", "JF3", common.JF4_ALT], [0.5, 1.5, 3.0],
                          progress=lambda i, n: calls.append((i, n)))
    assert ds["speed_m_s"].dims == ("joint", "freq")
    assert list(ds["joint"].values) == ["JF1", "JF3", common.JF4_ALT.name]
    for j, obj in (("JF1", joint_preset("JF1")), ("JF3", joint_preset("JF3")),
                   (common.JF4_ALT.name, common.JF4_ALT)):
        assert float(ds["K_S"].sel(joint=j)) == obj.K_S
        assert float(ds["K_D"].sel(joint=j)) == obj.K_D
        for f in (0.5, 1.5, 3.0):
            want = fake_metrics(*_fg(obj, f), "forward")
            got = ds.sel(joint=j, freq=f)
            assert float(got["speed_m_s"]) == pytest.approx(want["speed_m_s"], rel=1e-12)
            assert float(got["max_feathering_deg"]) == pytest.approx(want["max_feathering_deg"])
    assert calls[-1] == (9, 9)


def test_forward_by_joint_rejects_the_rigid_joint(fake_engine):
    with pytest.raises(ValueError, match="feathering"):
        forward_by_joint(["rigid"], [1.0])


def test_fig08_cases_power_stroke_time_and_servo_limit(fake_engine):
    r = lf.studies.fig08(TINY)
    ds = r.data
    assert list(ds["case"].values) == ["rigid P/R=1", "rigid P/R=2", "JF1"]
    assert ds["speed_m_s"].dims == ("case", "T_p")
    for case, joint, pr in (("rigid P/R=2", "rigid", 2.0), ("rigid P/R=1", "rigid", 1.0),
                            ("JF1", "JF1", 1.0)):
        for tp in TINY.tp:
            f = 1.0 / (tp * (1.0 + pr))  # T0 = T_p + T_R = T_p (1 + P/R)
            assert float(ds["freq"].sel(case=case, T_p=tp)) == pytest.approx(f)
            want = fake_metrics(*_fg(joint, f, pr), "forward")["speed_m_s"]
            assert float(ds["speed_m_s"].sel(case=case, T_p=tp)) == pytest.approx(want)
    # 200 deg/s with a 25 deg half-cosine stroke: T_p >= pi * 25 / 200 s
    assert rigid.servo_limited_tp() == pytest.approx(math.pi * 25 / 200)
    feas = ds["servo_feasible"].sel(case="JF1").values
    assert list(feas) == [int(tp >= math.pi * 25 / 200) for tp in TINY.tp]
    g = Gait.from_deg(1 / (2 * 0.6), 25.0, 1.0)
    assert float(ds["peak_rate_deg_s"].sel(case="JF1", T_p=0.6)) == \
        pytest.approx(math.degrees(g.peak_rate))
    assert r.figure is not None and "200 deg/s" in r.caption


def test_validation_studies(fake_engine):
    r9 = lf.studies.fig09(TINY)
    assert r9.data["max_feathering_deg"].dims == ("freq",)
    for f in TINY.validation_freqs:
        want = fake_metrics(*_fg("JF1", f), "anchored")["max_feathering_deg"]
        assert float(r9.data["max_feathering_deg"].sel(freq=f)) == pytest.approx(want)
    r10 = lf.studies.fig10(TINY)
    assert list(r10.data["freq"].values) == list(TINY.validation_freqs)
    turn = lf.studies.turn_sweep(TINY)
    r11 = lf.studies.fig11(TINY, data=turn)
    r12 = lf.studies.fig12(TINY, data=turn)
    for f in TINY.validation_freqs:
        want = fake_metrics(*_fg("JF1", f), "turn")
        assert float(r11.data["turning_period_s"].sel(freq=f)) == pytest.approx(
            want["turning_period_s"])
        assert float(r12.data["turning_radius_m"].sel(freq=f)) == pytest.approx(
            want["turning_radius_m"])
    assert {r.key for r in (r9, r10, r11, r12)} == {"fig09", "fig10", "fig11", "fig12"}
    assert all("JF1" in r.caption and "stopper = reset" in r.caption
               for r in (r9, r10, r11, r12))


def test_joint_and_efficiency_studies_share_one_sweep(fake_engine):
    data = forward_by_joint(["JF1", "JF2", "JF3", "JF4", common.JF4_ALT], TINY.joint_freqs())
    r13 = lf.studies.fig13(TINY, data=data)
    r14 = lf.studies.fig14(TINY, data=data)
    r15 = lf.studies.fig15(TINY, data=data)
    t2 = lf.studies.table2(TINY, data=data)
    assert list(r13.data["joint"].values) == ["JF1", "JF2", "JF3"]
    assert list(r14.data["joint"].values) == ["JF1", "JF4", common.JF4_ALT.name]
    assert list(r15.data["joint"].values) == ["JF1", "JF2", "JF3"]
    assert list(t2.data["freq"].values) == list(TINY.table_freqs)
    assert len(t2.extra["rows"]) == 3 * len(TINY.table_freqs)
    for joint, f, eff, st, v in t2.extra["rows"]:
        want = fake_metrics(*_fg(joint, f), "forward")
        assert (eff, st, v) == pytest.approx((want["efficiency"], want["strouhal"],
                                              want["speed_m_s"]))
    # computed on their own, the studies give the same numbers
    alone = lf.studies.fig13(TINY)
    xr.testing.assert_allclose(alone.data["speed_m_s"], r13.data["speed_m_s"])


def test_fig16_map_and_summaries(fake_engine):
    r = lf.studies.fig16(TINY)
    ds = r.data
    assert ds["efficiency"].dims == ("K_S", "freq")
    kappa = joint_preset("JF1").kappa
    for ks in TINY.map_ks:
        for f in TINY.map_freqs:
            j = FeatheringJoint(K_S=ks, K_D=kappa * ks)   # K_S varied at JF1's kappa
            want = fake_metrics(*_fg(j, f), "forward")["efficiency"]
            assert float(ds["efficiency"].sel(K_S=ks, freq=f)) == pytest.approx(want)
    eff = ds["efficiency"].values
    assert np.allclose(ds["max_efficiency"].values, eff.max(axis=1))
    assert np.allclose(ds["K_S_opt"].values, ds["K_S"].values[eff.argmax(axis=0)])


def test_options_study_varies_stopper_and_flow(fake_engine, monkeypatch):
    seen = []

    def spy(points, **kw):
        seen.append((kw["options"].stopper, kw["options"].flow))
        return fake_evaluate_points(points, **kw)

    monkeypatch.setattr(common, "evaluate_points", spy)
    r = lf.studies.options_study(TINY)
    assert sorted(seen) == sorted([("reset", "anchored"), ("contact", "anchored"),
                                   ("reset", "relative"), ("contact", "relative")])
    assert r.data["speed_m_s"].dims == ("option", "joint", "freq")
    assert list(r.data["stopper"].values) == [s for s, _ in seen]


def test_run_all_and_outputs(fake_engine, tmp_path):
    stages = []
    run = lf.studies.run_all(TINY, progress=lambda s, i, n: stages.append(s))
    assert list(run.results) == ["fig08", "fig09", "fig10", "fig11", "fig12", "fig13", "fig14",
                                 "fig15", "fig16", "table2", "options", "design", "fin_flex",
                                 "fin_taper", "fin_readings"]
    assert [f.key for f in run.fin_findings] == [c.key for c in fin_study.FIN_CLAIMS]
    assert run.results["fin_flex"].extra["animation_gif"][:6] == b"GIF89a"
    assert set(stages) == set(lf.studies.reproduce.STAGES)
    assert len(run.findings) == len(findings.ORDER)
    assert [f.key for f in run.design_findings] == [c.key for c in findings.DESIGN_CLAIMS]
    assert set(run.option_findings) == set(lf.studies.options.OPTION_SETS)
    written = lf.studies.write_outputs(run, tmp_path)
    for k in range(8, 17):
        for ext in ("png", "svg", "nc"):
            assert (tmp_path / f"fig{k:02d}.{ext}").stat().st_size > 0
    assert "fig16.png" in written.files["fig16"]
    assert written.pngs["fig16"] == (tmp_path / "fig16.png").read_bytes()
    assert (tmp_path / "findings.json").stat().st_size > 0
    assert not (tmp_path / "index.html").exists()   # the report is the shell's to write
    back = xr.open_dataset(tmp_path / "fig13.nc")
    xr.testing.assert_allclose(back["speed_m_s"].load(), run.results["fig13"].data["speed_m_s"])
    back.close()
    lines = (tmp_path / "table2.csv").read_text().splitlines()
    assert lines[0] == "joint,freq_hz,efficiency,strouhal,speed_m_s"
    assert len(lines) == 1 + 3 * len(TINY.table_freqs)
    joint, f, eff, st, v = lines[1].split(",")
    want = fake_metrics(*_fg(joint, float(f)), "forward")
    assert float(eff) == pytest.approx(want["efficiency"])
    report.write_report(run, tmp_path / "index.html", files=written.files, pngs=written.pngs)
    page = (tmp_path / "index.html").read_text()
    assert page.count("data:image/png;base64,") == 15   # 12 of the paper's + 3 of the fin study
    # the fin section: its findings, the animation embedded and written beside
    assert 'id="your-fin"' in page and "F5" in page and "data:image/gif;base64," in page
    assert (tmp_path / "fin_flex_animation.gif").read_bytes()[:6] == b"GIF89a"
    # the design section: its findings, the knee designs as config files (also written beside)
    assert 'id="design-question"' in page and "D5" in page and "[joint]" in page
    assert {"design_knee_reset.toml", "design_knee_contact.toml"} <= set(written.files["design"])
    assert "K_S = " in (tmp_path / "design_knee_reset.toml").read_text()


def test_results_written_as_their_stages_end(fake_engine, tmp_path):
    """``run_all(on_result=ResultWriter)`` writes each study's files when its stage ends (before
    the next stage starts), and ``write_outputs`` then writes no study twice: the same files,
    the same PNG bytes, as writing everything at the end."""
    seen_at_stage = {}
    writer = lf.studies.ResultWriter(tmp_path / "streamed")

    def progress(stage, i, n):
        if n < 0:       # a stage starts: what is on disk by now
            seen_at_stage[stage] = set(p.name for p in writer.out.iterdir())

    calls = []

    def on_result(key, r):
        calls.append(key)
        writer(key, r)

    run = lf.studies.run_all(TINY, progress=progress, on_result=on_result)
    assert sorted(calls) == sorted(run.results)         # each result once
    # the paper's figures are on disk before the fin stage starts, the fin's are not
    assert {"fig08.png", "fig16.svg", "design.nc", "table2.csv"} <= seen_at_stage["fin"]
    assert "fin_flex.png" not in seen_at_stage["fin"]
    assert "fig08.png" not in seen_at_stage["fig08"]
    n_before = len(calls)
    streamed = lf.studies.write_outputs(run, tmp_path / "streamed", writer=writer)
    assert len(calls) == n_before
    whole = lf.studies.write_outputs(run, tmp_path / "whole")
    assert streamed.files == whole.files
    assert set(streamed.pngs) == set(whole.pngs)
    for key, files in whole.files.items():
        for name in files:
            assert (tmp_path / "streamed" / name).is_file(), name
    assert sorted(p.name for p in (tmp_path / "streamed").iterdir()) == sorted(
        p.name for p in (tmp_path / "whole").iterdir())
    with pytest.raises(ValueError, match="writes into"):
        lf.studies.write_outputs(run, tmp_path / "elsewhere", writer=writer)
    # the same folder spelt another way is the writer's
    again = lf.studies.write_outputs(run, tmp_path / "whole" / ".." / "streamed", writer=writer)
    assert again.files == streamed.files and len(calls) == n_before


def test_design_stage_without_the_optimiser_is_skipped_not_fatal(fake_engine, monkeypatch):
    """pymoo is an optional extra: without it reproduce still runs, and says why the design
    section is missing."""
    import importlib.util
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "pymoo" else real(name, *a))
    run = lf.studies.run_all(TINY, stages=("fig09", "design"))
    assert "design" not in run.results and run.design_findings == []
    assert "labriform[optimize]" in run.skipped["design"]
    page = report.render_report(run)
    assert "(not run: needs pymoo" in page


# ---------------------------------------------------------------------------- findings

def _joint_ds(speeds: dict[str, list[float]], freqs, eff=None, stopper="reset"):
    joints = list(speeds)
    ks = {"JF1": 1.31e-4, "JF2": 6.55e-5, "JF3": 4.37e-5}
    v = np.array([speeds[j] for j in joints], dtype=float)
    e = np.array([eff[j] for j in joints], dtype=float) if eff else v / 10
    return xr.Dataset({"speed_m_s": (("joint", "freq"), v),
                       "efficiency": (("joint", "freq"), e),
                       "max_feathering_deg": (("joint", "freq"), 10 * np.ones_like(v))},
                      coords={"joint": joints, "freq": np.asarray(freqs, float),
                              "K_S": ("joint", [ks[j] for j in joints])},
                      attrs={"option_stopper": stopper, "option_flow": "anchored"})


def _by_key(fs):
    return {f.key: f for f in fs}


def test_joint_findings_follow_the_curves():
    freqs = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    # the paper's picture: JF3 best at low frequency, JF1 above 1.75 Hz, each with a peak
    paper = _joint_ds({"JF1": [1, 2, 3, 5, 6, 5.5], "JF2": [1.5, 2.5, 3.2, 4.5, 5, 4],
                       "JF3": [2, 3, 3.5, 4, 4.2, 3]}, freqs)
    got = _by_key(findings.evaluate_joint_findings(paper))
    assert all(got[k].reproduced for k in ("13a", "13b", "13c")), [got[k].model for k in got]
    # the softest joint fastest everywhere, speed rising to the end: none of the three
    soft = _joint_ds({"JF1": [1, 2, 3, 4, 5, 6], "JF2": [2, 3, 4, 5, 6, 7],
                      "JF3": [3, 4, 5, 6, 7, 8]}, freqs)
    got = _by_key(findings.evaluate_joint_findings(soft))
    assert got["13a"].reproduced is False and "reset" in got["13a"].reason
    assert got["13b"].reproduced is True
    assert got["13c"].reproduced is False and got["13c"].reason
    assert got["15b"].reproduced is False


def test_findings_registry_is_one_ordered_list_of_claims():
    keys = [c.key for c in findings.CLAIMS]
    assert len(set(keys)) == len(keys) == 23
    assert tuple(keys) == findings.ORDER
    assert keys[:3] == ["8a", "8b", "8c"] and keys[-3:] == ["T2a", "T2b", "T2c"]
    assert [c.key for c in findings.JOINT_CLAIMS] == ["13a", "13b", "13c", "15a", "15b", "15c"]
    # each figure's checks sit beside the study that makes the data they read
    home = {"fig08": "rigid", "fig09": "validation", "fig10": "validation",
            "fig11": "validation", "fig12": "validation", "fig13": "joints", "fig14": "joints",
            "fig15": "efficiency", "fig16": "efficiency", "table2": "efficiency"}
    for c in findings.CLAIMS:
        mod = getattr(lf.studies, home[c.source])
        assert c in mod.CLAIMS, (c.key, c.source)
    with pytest.raises(ValueError, match="8a"):
        findings.CLAIMS[0].evaluate_dataset(xr.Dataset())


def test_studies_do_not_import_the_shell():
    """DESIGN §1: the studies (analysis) never import report, cli or plots (shell), not even
    inside a function."""
    import ast
    from pathlib import Path
    shell = {"report", "cli", "plots"}
    for path in Path(lf.studies.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                names = [(node.module or "")] + [a.name for a in node.names]
                rel = node.level > 0
            elif isinstance(node, ast.Import):
                names, rel = [a.name for a in node.names], False
            else:
                continue
            for n in names:
                parts = n.split(".")
                hit = (shell & set(parts[:1])) if rel else \
                    (parts[0] == "labriform" and shell & set(parts[1:2]))
                assert not hit, f"{path.name} imports {n}"


def test_findings_missing_studies_are_not_evaluated():
    fs = findings.evaluate_findings({})
    assert len(fs) == len(findings.ORDER)
    assert all(f.reproduced is None and f.status == "not evaluated" for f in fs)


def test_efficiency_map_optimum_trend_and_interior_peak():
    ks = np.geomspace(1e-5, 1e-2, 13)
    fr = np.linspace(0.5, 3.0, 6)
    logk = np.log10(ks)[:, None]
    # optimum K_S moving up with frequency, peak efficiency highest in the middle of the grid
    eff = np.exp(-(logk - (-4.5 + 0.5 * fr[None, :]))**2) * (1 - 0.1 * (fr[None, :] - 1.75)**2)
    ds = efficiency_map_summary(xr.Dataset({"efficiency": (("K_S", "freq"), eff)},
                                           coords={"K_S": ks, "freq": fr}))
    res = {"fig16": common.StudyResult("fig16", "", ds, None, "")}
    got = _by_key(findings.evaluate_findings(res))
    assert got["16a"].reproduced and got["16b"].reproduced and got["16c"].reproduced
    # monotone in K_S: the softest joint best everywhere
    ds2 = efficiency_map_summary(xr.Dataset({"efficiency": (("K_S", "freq"),
                                                            -logk + 0 * fr[None, :])},
                                            coords={"K_S": ks, "freq": fr}))
    got = _by_key(findings.evaluate_findings({"fig16": common.StudyResult("fig16", "", ds2,
                                                                           None, "")}))
    assert not got["16a"].reproduced and not got["16b"].reproduced
    assert not got["16c"].reproduced and "end of the K_S grid" in got["16c"].reason


def test_table2_findings():
    fr = [1.0, 2.0, 3.0]
    st = np.array([[3.0, 2.0, 2.5], [4.0, 3.0, 2.0], [5.0, 1.0, 2.0]])
    eff = 1.0 / st**3
    ds = xr.Dataset({"strouhal": (("joint", "freq"), st), "efficiency": (("joint", "freq"), eff),
                     "speed_m_s": (("joint", "freq"), 0.01 * np.ones_like(st))},
                    coords={"joint": ["JF1", "JF2", "JF3"], "freq": fr})
    got = _by_key(findings.evaluate_findings({"table2": common.StudyResult("table2", "", ds,
                                                                           None, "")}))
    assert got["T2a"].reproduced and got["T2b"].reproduced and got["T2c"].reproduced
    ds["strouhal"] = ds["strouhal"] * 0.1   # into the biological range
    got = _by_key(findings.evaluate_findings({"table2": common.StudyResult("table2", "", ds,
                                                                           None, "")}))
    assert got["T2c"].reproduced is False


# ---------------------------------------------------------------------------- real engine

def test_table2_cells_match_the_swim_reference_path():
    """Table 2 comes from the engine of ``labriform swim``: a cell vs. the reference path (the
    CLI test checks another cell, and the fast engine's own tests many more)."""
    res = Resolution(name="cells", freqs=(1.0,), validation_freqs=(1.0,), tp=(0.5,),
                     prs=(2.0,), map_freqs=(1.0,), map_ks=(1e-4,), option_freqs=(1.0,),
                     table_freqs=(1.0, 2.0))
    data = forward_by_joint(["JF2", "JF3"], [1.0, 2.0])
    t2 = lf.studies.table2(res, data=data.reindex(joint=["JF1", "JF2", "JF3"]))
    assert np.isnan(t2.data["efficiency"].sel(joint="JF1")).all()   # not computed: NaN
    for joint, f in (("JF2", 1.0),):
        ref = lf.forward(paper_fish(joint), Gait.from_deg(f, 25.0, 1.0))
        cell = t2.data.sel(joint=joint, freq=f)
        assert float(cell["speed_m_s"]) == pytest.approx(ref.speed_m_s, rel=2e-3)
        assert float(cell["efficiency"]) == pytest.approx(ref.efficiency, rel=5e-3)
        assert float(cell["strouhal"]) == pytest.approx(ref.strouhal, rel=2e-3)


def test_quick_resolution_covers_table2_and_validation_frequencies():
    assert set(QUICK.table_freqs) <= set(QUICK.joint_freqs())
    assert set(QUICK.validation_freqs) <= set(QUICK.joint_freqs())
    full = lf.studies.FULL
    assert set(common.TABLE2_FREQS) <= set(full.joint_freqs())
    assert full.table_freqs == tuple(0.75 + 0.25 * k for k in range(10))
    assert max(full.freqs) == 3.0 and len(full.map_ks) * len(full.map_freqs) >= 400
