"""``labriform identify``: the command line around the fit. The model runs are replaced by a
cheap analytic stand-in (the statistics are tested in test_identify.py, the real model's
recovery there too), so these tests exercise parsing, selection, output and files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from labriform import cli, sweep
from labriform.io import load_config
from labriform.measurements import COLUMNS, Measurement, format_measurements

#: parameter values of the stand-in's "tank" (away from the presets)
TRUE = {"C_D": 0.5, "C_L": 4.0, "C_M": 9e-4, "K_S": 1.8e-4, "K_D": 3.5e-5}


def fake_metrics(cols, fish, experiment):
    """Smooth stand-in for the model: each metric a power law in the parameters."""
    n = len(cols["freq"])

    def col(name, default):
        return np.asarray(cols.get(name, np.full(n, default)), dtype=float)
    j = fish.joint
    f, pr = col("freq", 1.0), col("pr", 1.0)
    C_D, C_L, C_M = col("C_D", fish.body.C_D), col("C_L", fish.body.C_L), col("C_M", fish.body.C_M)
    K_S = col("K_S", getattr(j, "K_S", 1.0))
    K_D = col("K_D", getattr(j, "K_D", 1.0) if "K_S" not in cols else
              getattr(j, "kappa", 1.0) * K_S)
    flex = getattr(j, "flexible", False)
    thrust = (1.0 / (1 + (K_S / 1.3e-4) / f) / (1 + (K_D / 4.6e-5) * f / 3)) if flex else \
        (pr - 1) / (pr + 1) * np.ones(n)
    speed = 0.02 * f * np.sqrt(0.42 / C_D) * thrust
    out = {"speed_m_s": speed, "max_feathering_deg": 40 * np.sqrt(f) * (1.3e-4 / K_S) ** 0.3}
    if experiment == "turn":
        out = {"turning_radius_m": 0.07 * (C_L / 4.86) ** -0.5 * (C_D / 0.42) ** 0.2 * f ** 0.3,
               "turning_period_s": 30 / f * (C_M / 7.6e-4) ** 0.5 * (C_L / 4.86) ** 0.1,
               "max_feathering_deg": out["max_feathering_deg"]}
    elif experiment == "anchored":
        out = {"max_feathering_deg": out["max_feathering_deg"], "mean_thrust_n": 0.01 * thrust}
    return out


@pytest.fixture
def fake_model(monkeypatch):
    calls = []

    def fake(points, *, fish=None, gait=None, options=None, experiment="forward",
             engine="fast", progress=None):
        calls.append((experiment, len(points["freq"])))
        out = fake_metrics(points, fish, experiment)
        return xr.Dataset({k: ("design", v) for k, v in out.items()})
    monkeypatch.setattr(sweep, "evaluate_points", fake)
    return calls


def _truth_fish(joint):
    from labriform.params import paper_fish
    f = paper_fish(joint).replace(C_D=TRUE["C_D"], C_L=TRUE["C_L"], C_M=TRUE["C_M"])
    return f.replace(K_S=TRUE["K_S"], K_D=TRUE["K_D"]) if joint != "rigid" else f


def make_data(tmp_path, noise=0.0, seed=0, rel_std=0.03, rows=None):
    rows = rows or ([("forward", "rigid", f, 25, 2, "speed_m_s") for f in (2 / 3, 10 / 9)]
                    + [("turning", "rigid", f, 25, 2, q) for f in (2 / 3, 10 / 9)
                       for q in ("turning_radius_m", "turning_period_s")]
                    + [("forward", "JF1", f, 25, 1, "speed_m_s") for f in (1.0, 1.5, 2.0)])
    rng = np.random.default_rng(seed)
    ms = []
    for exp, joint, f, a, pr, q in rows:
        v = fake_metrics({"freq": [f], "pr": [pr]}, _truth_fish(joint),
                         {"turning": "turn"}.get(exp, exp))[q][0]
        s = rel_std * abs(v)
        ms.append(Measurement(exp, joint, f, a, pr, q, v + noise * s * rng.standard_normal(), s))
    path = tmp_path / "data.csv"
    path.write_text(format_measurements(ms, header="test data"))
    return path


def run(capsys, *argv):
    rc = cli.main(["identify", *map(str, argv)])
    out, err = capsys.readouterr()
    return rc, out, err


def test_joint_fit_json(tmp_path, capsys, fake_model):
    data = make_data(tmp_path, noise=1.0, seed=3)
    cfg = tmp_path / "body.toml"
    cfg.write_text(f"[body]\nC_D = {TRUE['C_D']}\n")
    rc, out, err = run(capsys, data, "--joint", "JF1", "--fit", "K_S,K_D", "--config", cfg,
                       "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert set(d["parameters"]) == {"K_S", "K_D"}
    for n in ("K_S", "K_D"):
        p = d["parameters"][n]
        assert abs(p["value"] - TRUE[n]) < 3.5 * p["std"], (n, p)
        assert p["identified"]
    assert len(d["correlation"]) == 2 and len(d["residuals"]) == 3
    assert d["residuals"][0]["row"] > 0 and d["residuals"][0]["quantity"] == "speed_m_s"
    assert d["chi2_reduced"] is not None and d["dof"] == 1
    assert fake_model == [("forward", 3)] + [("forward", k) for _, k in fake_model[1:]]
    assert {k for _, k in fake_model} <= {3, 12}   # 1 vector x 3 gaits, or 4 vectors x 3


def test_body_fit_table_out_and_plot(tmp_path, capsys, fake_model):
    data = make_data(tmp_path)
    out_toml, png = tmp_path / "fitted.toml", tmp_path / "fit.png"
    rc, out, err = run(capsys, data, "--joint", "rigid", "--fit", "C_D,C_L,C_M", "--out",
                       out_toml, "--plot", png)
    assert rc == 0, err
    assert "parameters" in out and "correlation" in out and "residuals" in out
    assert "chi2_reduced" in out and "all parameters identified" in out
    cfg = load_config(out_toml)
    for n in ("C_D", "C_L", "C_M"):
        assert math.isclose(getattr(cfg.fish.body, n), TRUE[n], rel_tol=1e-5)
    assert cfg.fish.joint.name == "rigid"
    assert "C_D = 0.5" in out_toml.read_text().split("[body]")[0]   # header comment
    assert png.stat().st_size > 10_000
    # stage 2 on the fitted body; the fitted joint keeps its label, so a rerun starts there
    out2 = tmp_path / "fitted2.toml"
    rc, out, err = run(capsys, data, "--joint", "JF1", "--fit", "K_S,K_D", "--config", out_toml,
                       "--out", out2)
    assert rc == 0, err
    cfg2 = load_config(out2)
    assert cfg2.fish.joint.name == "JF1"
    assert math.isclose(cfg2.fish.joint.K_S, TRUE["K_S"], rel_tol=1e-4)
    assert math.isclose(cfg2.fish.body.C_D, TRUE["C_D"], rel_tol=1e-5)


def test_single_frequency_is_reported_unidentifiable(tmp_path, capsys, fake_model):
    rows = [("forward", "JF1", 1.5, 25, 1, "speed_m_s")] * 3
    data = make_data(tmp_path, noise=1.0, rows=rows)
    rc, out, err = run(capsys, data, "--joint", "JF1", "--fit", "K_S,K_D")
    assert rc == 0
    assert "NOT IDENTIFIED" in out and "WARNING: the data cannot identify" in out
    assert "only 1 distinct measured condition(s) for 2 parameters" in out
    rc, out, err = run(capsys, data, "--joint", "JF1", "--fit", "K_S,K_D", "--json")
    d = json.loads(out)
    assert d["parameters"]["K_S"]["std"] is None         # infinite -> null
    assert not d["identifiable"] and d["warnings"]
    assert "warning: the data cannot identify" in err


def test_bootstrap_option(tmp_path, capsys, fake_model):
    data = make_data(tmp_path, noise=1.0, seed=1)
    rc, out, err = run(capsys, data, "--joint", "rigid", "--fit", "C_D", "--bootstrap", "30",
                       "--json")
    assert rc == 0, err
    b = json.loads(out)["bootstrap"]
    assert b["n"] == 30 and b["method"] == "parametric"
    lo, hi = b["parameters"]["C_D"]["ci95"]
    assert lo < TRUE["C_D"] < hi


def test_select_rows(tmp_path, capsys, fake_model):
    data = make_data(tmp_path)
    rc, out, err = run(capsys, data, "--select", "experiment=turning", "--select", "pr=2",
                       "--fit", "C_M", "--json")
    assert rc == 0, err
    res = json.loads(out)["residuals"]
    assert len(res) == 4 and {r["experiment"] for r in res} == {"turning"}
    rc, out, err = run(capsys, data, "--select", "freq_hz=1.5,2", "--fit", "K_S", "--json")
    assert rc == 0, err
    assert [r["freq_hz"] for r in json.loads(out)["residuals"]] == [1.5, 2.0]
    for bad, msg in (("pr", "expected COLUMN="), ("value=1", "expected COLUMN="),
                     ("pr=x", "must be numbers"), ("pr=7", "no rows left")):
        rc, out, err = run(capsys, data, "--select", bad, "--fit", "C_D")
        assert rc == 2 and msg in err, (bad, err)


def test_start_and_bounds(tmp_path, capsys, fake_model):
    data = make_data(tmp_path)
    rc, out, err = run(capsys, data, "--joint", "rigid", "--fit", "C_D", "--start", "C_D=0.3",
                       "--bounds", "C_D=0.1:0.45", "--json")
    assert rc == 0
    p = json.loads(out)["parameters"]["C_D"]
    assert p["start"] == 0.3 and p["at_bound"] and not p["identified"]
    assert p["value"] == pytest.approx(0.45, rel=1e-3)


@pytest.mark.parametrize("argv, message", [
    (["--fit", "K_X"], "unknown parameter 'K_X'"),
    (["--fit", "freq"], "the gait"),
    (["--joint", "rigid", "--fit", "K_S"], "do not apply to the rigid joint"),
    (["--joint", "JF9", "--fit", "K_S"], "no rows of joint 'JF9'"),
    (["--joint", "JF1", "--fit", "K_S", "--start", "K_S=abc"], "--start"),
    (["--joint", "JF1", "--fit", "K_S", "--bounds", "K_S=1"], "--bounds"),
    (["--joint", "JF1", "--fit", "K_S", "--start", "K_D=1e-4"], "not fitted"),
    (["--joint", "JF1", "--fit", "K_S", "--start", "K_S=-1"], "positive (fitted in log space)"),
    (["--joint", "JF1", "--fit", "K_S", "--bootstrap", "-1"], "--bootstrap"),
    (["--joint", "JF1", "--fit", "max_feathering"], "give a start value (--start"),
    (["--joint", "JF1", "--fit", "C_D", "--select", "joint=rigid"], "no rows left"),
])
def test_user_errors_exit_2(tmp_path, capsys, fake_model, argv, message):
    data = make_data(tmp_path)
    rc, out, err = run(capsys, data, *argv)
    assert rc == 2
    assert message in err and err.startswith("labriform: error:") and err.count("\n") == 1


def test_joint_parameters_of_two_flexible_joints_exit_2(tmp_path, capsys, fake_model):
    rows = [("forward", j, f, 25, 1, "speed_m_s") for j in ("JF1", "JF2") for f in (1.0, 2.0)]
    data = make_data(tmp_path, rows=rows)
    rc, out, err = run(capsys, data, "--fit", "K_S")
    assert rc == 2 and "belong to one joint but the data hold several (JF1, JF2)" in err
    rc, out, err = run(capsys, data, "--fit", "C_D", "--json")   # a body parameter: fine
    assert rc == 0, err


def test_bad_file_exit_2_with_row_and_column(tmp_path, capsys, fake_model):
    path = tmp_path / "bad.csv"
    path.write_text(",".join(COLUMNS) + "\nforward,JF1,1,25,1,speed_m_s,abc,\n"
                    "forward,JF1,1,25,1,speed_cm_s,0.01,-1\n")
    rc, out, err = run(capsys, path, "--fit", "K_S")
    assert rc == 2
    assert "row 2, column 'value': 'abc' is not a number" in err
    assert "row 3, column 'quantity': unknown quantity 'speed_cm_s'" in err
    assert "row 3, column 'std': -1 is invalid" in err
    assert err.count("\n") == 1
    rc, out, err = run(capsys, tmp_path / "missing.csv", "--fit", "K_S")
    assert rc == 2 and "not found" in err


def test_help_lists_identify(capsys):
    with pytest.raises(SystemExit):
        cli.main(["identify", "--help"])
    out = capsys.readouterr().out
    assert "--fit" in out and "--bootstrap" in out and "stage 1" in out
