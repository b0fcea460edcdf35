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


def test_status_in_the_file_summary_and_table(tmp_path, capsys):
    out = tmp_path / "st.nc"
    argv = ["--grid", "freq=1,3", "--grid", "K_S=1e-4,1e-1", "--option",
            "servo_rate_limit_deg_s=200"]
    rc, stdout, stderr = _run(capsys, *argv, "--out", str(out), "--json")
    assert rc == 0, stderr
    s = json.loads(stdout)
    assert s["status"]["infeasible_servo"] == 2 and sum(s["status"].values()) == 4
    assert s["metrics"]["speed_m_s"]["nan_status"] == {"infeasible_servo": 2}
    ds = xr.open_dataset(out, engine="scipy")
    st = ds["status"].values
    assert st.dtype == np.int8 and ds["status"].dims == ("freq", "K_S")
    assert (st[1] == designspace.STATUS_CODES["infeasible_servo"]).all()
    assert ds["status"].attrs["flag_meanings"].split()[:2] == ["ok", "pending"]
    assert list(ds["status"].attrs["flag_values"]) == sorted(designspace.STATUS)
    for k in ds.data_vars:             # every NaN has a non-ok status
        assert not (np.isnan(ds[k].values) & (st == 0)).any()
    ds.close()
    rc, stdout, _ = _run(capsys, *argv)
    assert "status" in stdout and "2 infeasible_servo" in stdout
    assert "(n/a: 2 infeasible_servo)" in stdout and "inf " not in stdout


def test_store_on_the_command_line_matches_the_file(tmp_path, capsys):
    pytest.importorskip("zarr")
    argv = ["--grid", "K_S=1e-5:1e-3:3:log", "--grid", "freq=0.5,1.5", "--json"]
    rc, a, err = _run(capsys, *argv, "--out", str(tmp_path / "a.nc"))
    assert rc == 0, err
    rc, b, err = _run(capsys, *argv, "--store", str(tmp_path / "m.zarr"), "--chunk-size", "1x2",
                      "--out", str(tmp_path / "b.nc"))
    assert rc == 0, err
    sa, sb = json.loads(a), json.loads(b)
    assert sa["metrics"] == sb["metrics"] and sa["status"] == sb["status"]
    assert sb["store"] == str(tmp_path / "m.zarr")
    fa = xr.open_dataset(tmp_path / "a.nc", engine="scipy")
    fb = xr.open_dataset(tmp_path / "b.nc", engine="scipy")
    for k in list(fa.data_vars) + ["status"]:
        np.testing.assert_array_equal(fa[k].values, fb[k].values)
    fa.close(), fb.close()
    z = xr.open_zarr(tmp_path / "m.zarr")
    assert z.attrs["grid_K_S"] == "1e-5:1e-3:3:log" and z["speed_m_s"].chunks == ((1,) * 3, (2,))
    # --chunk-size is checked
    for bad in ("0", "x", "2x0", "1.5"):
        rc, _, err = _run(capsys, *argv, "--store", str(tmp_path / "n.zarr"), "--chunk-size", bad)
        assert rc == 2 and "--chunk-size" in err and err.count("\n") == 1
    rc, _, err = _run(capsys, *argv, "--store", str(tmp_path / "n.zarr"), "--chunk-size", "1x1x1")
    assert rc == 2 and "one block length per --grid axis" in err
    rc, _, err = _run(capsys, "--grid", "freq=1", "--scheduler", "tcp://x:1")
    assert rc == 2 and "--scheduler needs --store" in err


def test_progress_bar_ends_its_line_before_a_message_and_rates_this_run_only():
    import io

    from labriform.cli.sweep import ProgressBar
    buf = io.StringIO()
    bar = ProgressBar(stream=buf)
    bar(900, 1000)              # a resumed sweep: 900 done before
    bar(950, 1000)
    bar.message("labriform: a message")
    bar(1000, 1000)
    text = buf.getvalue()
    assert "\nlabriform: a message\n" in text           # on its own line
    assert "(900 done before)" in text and text.endswith("\n")
    bar.t0 -= 10.0              # 50 designs in 10 s this run: 50 left -> ~10 s, not ~1 s
    buf.truncate(0)
    bar._last = -1
    bar(950, 1000)
    assert "~10 s left" in buf.getvalue()
