"""``labriform sweep``: grids in, a netCDF Dataset and a summary out, errors as exit 2."""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from labriform import __version__, designspace, sweep
from labriform.cli import main
from labriform.params import Gait, ModelOptions, paper_fish


def _run(capsys, *argv):
    rc = main(["sweep", *argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_sweep_writes_the_dataset_and_a_json_summary(tmp_path, capsys):
    out = tmp_path / "map.nc"
    rc, stdout, stderr = _run(capsys, "--joint", "JF2", "--grid", "K_S=1e-5:1e-3:3:log",
                              "--grid", "freq=0.5,1.5", "--out", str(out), "--json")
    assert rc == 0, stderr
    assert stderr == ""      # no progress bar unless asked for or on a terminal
    s = json.loads(stdout)
    assert s["designs"] == 6 and s["dims"] == {"K_S": 3, "freq": 2} and s["out"] == str(out)
    ds = xr.open_dataset(out, engine="scipy")
    for name in ("speed_m_s", "strouhal", "efficiency", "froude_efficiency",
                 "max_feathering_deg"):
        assert ds[name].dims == ("K_S", "freq")
    np.testing.assert_allclose(ds["K_S"].values, np.geomspace(1e-5, 1e-3, 3))
    np.testing.assert_array_equal(ds["freq"].values, [0.5, 1.5])
    assert ds.attrs["labriform_version"] == __version__
    assert ds.attrs["joint"] == "JF2" and ds.attrs["experiment"] == "forward"
    assert ds.attrs["grid_K_S"] == "1e-5:1e-3:3:log"
    assert ds.attrs["option_stopper"] == "reset"
    # the same numbers as the Python API (and the summary's extremes come from them)
    api = sweep.evaluate({"K_S": np.geomspace(1e-5, 1e-3, 3), "freq": [0.5, 1.5]},
                         fish=paper_fish("JF2"), gait=Gait(), options=ModelOptions())
    np.testing.assert_array_equal(ds["speed_m_s"].values, api["speed_m_s"].values)
    assert s["metrics"]["speed_m_s"]["max"] == float(np.nanmax(api["speed_m_s"].values))
    # K_S swept at the joint's kappa (paper section 5)
    assert ds.attrs["K_D"] / ds.attrs["K_S"] == pytest.approx(paper_fish("JF2").joint.kappa)
    ds.close()


def test_turn_experiment_and_options(tmp_path, capsys):
    out = tmp_path / "turn.nc"
    rc, stdout, stderr = _run(capsys, "--grid", "pr=1,2", "--experiment", "turn",
                              "--option", "stopper=contact", "--out", str(out))
    assert rc == 0, stderr
    ds = xr.open_dataset(out, engine="scipy")
    assert set(ds.data_vars) == set(designspace.METRICS["turn"])
    assert ds["turning_radius_m"].dims == ("pr",)
    assert ds.attrs["option_stopper"] == "contact" and ds.attrs["experiment"] == "turn"
    assert np.all(np.isfinite(ds["turning_period_s"].values))
    assert "turning_radius_m" in stdout and "written to" in stdout
    ds.close()


def test_progress_bar_on_request(capsys):
    rc, stdout, stderr = _run(capsys, "--grid", "freq=1,1.5,2", "--progress")
    assert rc == 0
    assert "3/3 designs" in stderr and "100.0%" in stderr and stderr.endswith("\n")


@pytest.mark.parametrize("argv, words", [
    (["--grid", "freq=1:2"], "grid"),                       # missing num
    (["--grid", "K_S=0:1e-3:5:log"], "log"),                # log needs positive ends
    (["--grid", "wingspan=1,2"], "unknown parameter"),
    (["--grid", "freq=1,2", "--grid", "freq_hz=3"], "already gridded"),
    (["--grid", "freq=1,2", "--joint", "JF9"], "unknown joint"),
])
def test_user_errors_exit_2_with_one_line(capsys, argv, words):
    rc, stdout, stderr = _run(capsys, *argv)
    assert rc == 2
    assert words in stderr and stderr.count("\n") == 1 and "Traceback" not in stderr


def test_invalid_designs_are_nan_in_the_file(tmp_path, capsys):
    out = tmp_path / "nan.nc"
    rc, stdout, stderr = _run(capsys, "--grid", "freq=1,3", "--option",
                              "servo_rate_limit_deg_s=200", "--out", str(out), "--json")
    assert rc == 0, stderr
    ds = xr.open_dataset(out, engine="scipy")
    v = ds["speed_m_s"].values
    assert np.isfinite(v[0]) and np.isnan(v[1])      # 3 Hz needs 471 deg/s
    assert json.loads(stdout)["metrics"]["speed_m_s"]["nan"] == 1
    ds.close()
