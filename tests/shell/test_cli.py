"""The labriform command line: outputs, exit codes, one-line errors (issue 2 item 4)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from labriform.cli import main

EXAMPLE = "examples/fish.toml"


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "labriform", *args], capture_output=True,
                          text=True, timeout=300)


def test_swim_json_has_the_metrics():
    r = run_cli("swim", "--joint", "JF1", "--freq", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"speed_m_s", "speed_bl_s", "strouhal", "efficiency",
                        "froude_efficiency", "cost_of_transport", "max_feathering_deg", "status"}
    assert out["speed_m_s"] > 0 and 0 < out["efficiency"] < 1
    assert out["speed_bl_s"] == pytest.approx(out["speed_m_s"] / 0.15)


def test_table_output_has_units(capsys):
    assert main(["anchored", "--joint", "JF2", "--freq", "1"]) == 0
    out = capsys.readouterr().out
    assert "max feathering angle" in out and "deg" in out and "mN" in out


def test_turn_json(capsys):
    assert main(["turn", "--freq", "1.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["turning_radius_m"] > 0 and out["turning_period_s"] > 0


def test_config_file_and_option(capsys, tmp_path):
    assert main(["anchored", "--config", EXAMPLE, "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    assert main(["anchored", "--config", EXAMPLE, "--option", "aoa=3d", "--json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert a["max_feathering_deg"] != b["max_feathering_deg"]


@pytest.mark.parametrize("args, needle", [
    (["swim", "--freq", "-1"], "--freq -1 is invalid: must be a number in [0.05, 20] Hz"),
    (["swim", "--freq", "nan"], "--freq nan is invalid"),
    (["swim", "--amplitude", "95"], "in [0.5, 85] deg"),
    (["swim", "--amplitude", "0"], "in [0.5, 85] deg"),
    (["swim", "--joint", "JF9"], "valid choices are JF1, JF2, JF3, JF4, rigid"),
    (["swim", "--option", "stopper=glue"], "valid choices are reset, contact"),
    (["swim", "--option", "colour=red"], "unknown option 'colour'"),
    (["swim", "--option", "flow"], "expected KEY=VALUE"),
    (["swim", "--config", "nonexistent.toml"], "not found"),
    (["swim", "--pr", "-2"], "--pr -2 is invalid: must be a number in [0.1, 10]"),
    (["swim", "--bogus"], "unrecognized arguments"),
    (["fly"], "invalid choice"),
])
def test_bad_input_one_line_exit_2(args, needle, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_config_key_names_file_and_key(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[body]\nmas = 0.3\n")
    assert main(["swim", "--config", str(p)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "'mas'" in err and "mass" in err


def test_console_script_entry_point_error_exit_code():
    r = run_cli("swim", "--freq", "inf")
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1


@pytest.mark.parametrize("text, needle", [
    ("options = 3\n", "must be a [options] table"),
    ("gait = 5\n", "must be a [gait] table"),
    ("joint = 5\n", "joint = 5 is invalid"),
    ('[joint]\ntype = "rigid"\nK_S = 1e-4\n', 'has no K_S'),
    ('[joint]\ntype = "springy"\n', "valid choices are rigid, feathering"),
])
def test_malformed_config_is_one_line_exit_2(tmp_path, capsys, text, needle):
    p = tmp_path / "c.toml"
    p.write_text(text)
    assert main(["anchored", "--config", str(p)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_plot_path_checked_before_the_run(capsys, tmp_path):
    # --plot works with either engine (issue 9 item 1); a bad path is refused before any work
    assert main(["swim", "--engine", "fast", "--plot", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_reference_sweep_marks_invalid_designs_nan():
    import labriform as lf
    ds = lf.evaluate_points({"freq": [0.0, 1.0]}, experiment="anchored", engine="reference")
    assert np.isnan(ds.max_feathering_deg.values[0]) and ds.max_feathering_deg.values[1] > 0
