"""Measurement files for identification: tidy CSV, validated, every problem with row and column."""

from __future__ import annotations

import math
from importlib import resources

import pytest

from labriform.measurements import (COLUMNS, Measurement, MeasurementError, MeasurementSet,
                                    format_measurements, load_measurements, parse_measurements)
from labriform.params import ParameterError

HEADER = ",".join(COLUMNS)
GOOD = f"""# synthetic example
{HEADER}
forward,JF1,1.0,25,1,speed_m_s,0.0074,0.0004

forward,JF1,1.5,25,1,speed_m_s,0.0139,
turning,rigid,1.111,25,2,turning_period_s,27.7,1.2
anchored,JF1,1.5,25,1,max_feathering_deg,41.0,2.5
"""


def test_good_file_parses_with_rows_as_line_numbers():
    data = parse_measurements(GOOD, "good.csv")
    assert len(data) == 4
    m = data[0]
    assert (m.experiment, m.joint, m.freq_hz, m.amplitude_deg, m.pr, m.quantity) == \
        ("forward", "JF1", 1.0, 25.0, 1.0, "speed_m_s")
    assert m.value == 0.0074 and m.std == 0.0004 and m.row == 3
    assert data[1].row == 5 and not data[1].has_std and math.isnan(data[1].std)
    assert data[2].sweep_experiment == "turn"
    assert data.joints == ("JF1", "rigid")
    assert len(data.select(joint="jf1")) == 3
    assert len(data.select(experiment="turning")) == 1


def test_std_column_is_optional_and_columns_may_be_reordered():
    text = "value,quantity,pr,amplitude_deg,freq_hz,joint,experiment\n" \
           "0.01,speed_m_s,1,25,1,JF1,forward\n"
    data = parse_measurements(text)
    assert data[0].value == 0.01 and not data[0].has_std


def test_round_trip(tmp_path):
    data = parse_measurements(GOOD)
    path = tmp_path / "m.csv"
    path.write_text(format_measurements(data, header="made in a test\ntrue K_S = 1"))
    back = load_measurements(path)
    assert [(m.experiment, m.value, m.std if m.has_std else None) for m in back] == \
        [(m.experiment, m.value, m.std if m.has_std else None) for m in data]
    assert path.read_text().startswith("# made in a test\n# true K_S = 1\n")


def _problems(text):
    with pytest.raises(MeasurementError) as e:
        parse_measurements(text, "bad.csv")
    return e.value


def test_missing_and_unknown_columns():
    err = _problems("experiment,joint,freq_hz,amplitude_deg,pr,quantity,valeu,std\n"
                    "forward,JF1,1,25,1,speed_m_s,0.01,\n")
    assert "row 1: unknown column 'valeu'" in str(err)
    assert "row 1: missing column 'value'" in str(err)
    assert str(err).startswith("bad.csv: 2 problems: ")
    assert "\n" not in str(err)
    err = _problems("experiment,joint,freq_hz,freq_hz,amplitude_deg,pr,quantity,value\n")
    assert "column 'freq_hz' appears twice" in str(err)


def test_every_row_problem_is_reported_with_row_and_column():
    text = f"""{HEADER}
forward,JF1,1,25,1,speed_m_s,abc,
forward,JF1,-1,25,1,speed_m_s,0.01,
swimming,JF1,1,25,1,speed_m_s,0.01,
forward,JF1,1,25,1,speed_cm_s,0.01,
forward,JF1,1,25,1,turning_radius_m,0.01,
turning,JF1,1,25,1,turning_radius_m,-0.1,
forward,JF1,1,95,0,speed_m_s,nan,-0.001
forward,JF1,1,25,1,speed_m_s,0.01,0
forward,,1,25,1,speed_m_s,0.01,
forward,JF1,1,25,1,speed_m_s
forward,JF1,,25,1,speed_m_s,inf,
"""
    err = _problems(text)
    msg = str(err)
    expected = [
        "row 2, column 'value': 'abc' is not a number",
        "row 3, column 'freq_hz': -1 is invalid: must be > 0 (Hz)",
        "row 4, column 'experiment': unknown experiment 'swimming'",
        "row 5, column 'quantity': unknown quantity 'speed_cm_s'",
        "row 6, column 'quantity': 'turning_radius_m' is not measured in a 'forward' experiment",
        "row 7, column 'value': -0.1 is invalid: a turning_radius_m must be > 0",
        "row 8, column 'amplitude_deg': 95 is invalid: must be in (0, 90) (deg)",
        "row 8, column 'pr': 0 is invalid: must be > 0",
        "row 8, column 'value': 'nan' is not finite",
        "row 8, column 'std': -0.001 is invalid",
        "row 9, column 'std': 0 is invalid",
        "row 10, column 'joint': empty",
        "row 11: 6 fields, expected 8",
        "row 12, column 'freq_hz': empty, expected a number",
        "row 12, column 'value': 'inf' is not finite",
    ]
    for e in expected:
        assert e in msg, e
    assert len(err.problems) == len(expected)
    assert isinstance(err, ParameterError)


def test_long_problem_lists_are_truncated_in_the_message():
    text = HEADER + "\n" + "forward,JF1,1,25,1,speed_m_s,x,\n" * 40
    err = _problems(text)
    assert len(err.problems) == 40
    assert "... and 15 more" in str(err)


def test_empty_files():
    assert "no header" in str(_problems("# only a comment\n\n"))
    assert "no measurements" in str(_problems(HEADER + "\n"))


def test_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="not found"):
        load_measurements(tmp_path / "nope.csv")


def test_set_helpers():
    data = parse_measurements(GOOD)
    d2 = data.with_values([1, 2, 3, 4])
    assert list(d2.values) == [1, 2, 3, 4] and d2[0].row == data[0].row
    with pytest.raises(ParameterError):
        data.with_values([1])
    recs = data.to_records()
    assert recs[1]["std"] is None and set(recs[0]) == set(COLUMNS)
    assert isinstance(data[1:], MeasurementSet)
    assert Measurement("forward", "JF1", 1, 25, 1, "speed_m_s", 0.1).label() == \
        "forward JF1 1 Hz 25 deg P/R 1 speed_m_s"


def test_bundled_synthetic_data_is_valid():
    path = resources.files("labriform") / "data" / "paper_synthetic.csv"
    if not path.is_file():
        pytest.skip("bundled data not generated yet")
    data = load_measurements(path)
    assert {"rigid", "JF1"} <= set(data.joints)
    assert all(m.has_std for m in data)
