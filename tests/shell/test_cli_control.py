"""``labriform control``: the JSON of one episode, the figure, one-line errors and exit 2."""

from __future__ import annotations

import json
import sys

import pytest

pytest.importorskip("gymnasium")

from labriform.cli import main  # noqa: E402

KEYS = {"task", "success", "time_s", "waypoints_reached", "waypoints_total", "path_length_m",
        "energy_j"}


def test_waypoint_episode_json_and_plot(capsys, tmp_path):
    out = tmp_path / "track.png"
    assert main(["control", "--task", "waypoint", "--controller", "pd", "--seed", "0",
                 "--plot", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert KEYS <= set(s) and s["task"] == "waypoint" and s["waypoints_total"] == 4
    assert 0 < s["time_s"] <= 600.0 and s["energy_j"] > 0 and s["path_length_m"] > 0
    assert s["success"] == (s["waypoints_reached"] == 4)
    assert out.stat().st_size > 10_000


def test_station_rest_table(capsys):
    # both fins resting: the current carries the fish out of the flume
    assert main(["control", "--task", "station", "--controller", "rest", "--seed", "1"]) == 0
    text = capsys.readouterr().out
    assert "left the tank" in text and "servo work (fins)   0.000 J" in text


@pytest.mark.parametrize("args, needle", [
    (["--task", "maze"], "invalid choice: 'maze'"),
    (["--controller", "ppo"], "invalid choice: 'ppo'"),
    (["--seed", "-1"], "--seed -1 is invalid"),
    (["--seed", "x"], "invalid int value"),
    (["--plot", "/nonexistent/dir/t.png"], "--plot"),
    (["--plot", "t.xyz"], "--plot"),
])
def test_bad_flags_one_line_exit_2(args, needle, capsys):
    assert main(["control", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_without_gymnasium_says_how_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "gymnasium", None)   # import gymnasium -> ImportError
    assert main(["control", "--task", "waypoint"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'labriform[control]'" in err and err.count("\n") == 1
