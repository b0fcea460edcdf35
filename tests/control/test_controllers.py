"""The baseline controllers (issue 11 must show 3): the fin mixing's signs, a turn toward the
target on the real model, the heading step settling, and (slow) the waypoint follower on the
20 seeds 0..19 of Waypoint-v0 in one vector environment."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from labriform.control.actions import to_commands  # noqa: E402
from labriform.control.controllers import FinMixer, HeadingPD, make_controller  # noqa: E402
from labriform.control.envs import HeadingEnv  # noqa: E402
from labriform.control.evaluate import heading_step_response, run_seeds  # noqa: E402
from labriform.params import ModelOptions  # noqa: E402

OPTS = ModelOptions(servo_rate_limit=math.radians(200))


def test_mixer_turns_with_one_fin_and_swims_with_both():
    c = to_commands(np.atleast_2d(FinMixer().actions(np.array([0.0, 1.0, -1.0, 0.5]))), OPTS)
    # u = 0: both fins at the nominal 21 deg, 1.5 Hz, within the rate limit (nothing cut)
    assert not c.rest[0].any() and np.allclose(np.degrees(c.amplitude[0]), 21.0)
    assert np.allclose(c.frequency[~c.rest], 1.5) and not c.amplitude_cut.any()
    # u = +1 (turn left, psi increasing): the left fin rests, the right one beats (the paper's
    # turn with one fin, mirrored); u = -1 the other way; u = 0.5 halves the left amplitude
    assert c.rest[1].tolist() == [True, False] and c.rest[2].tolist() == [False, True]
    assert np.degrees(c.amplitude[3]) == pytest.approx([10.5, 21.0])


def test_heading_controller_turns_the_fish_toward_the_target():
    env = HeadingEnv()
    obs, info = env.reset(seed=4)
    ctrl = make_controller(env)
    e0 = abs(info["heading_error"])
    for _ in range(120):   # 60 s
        obs, *_, info = env.step(ctrl(obs))
        if info["t"] >= 59.5:
            break
    assert e0 > math.radians(30) and abs(info["heading_error"]) < 0.2 * e0


def test_heading_step_of_90_deg_settles():
    r = heading_step_response(HeadingPD(), 90.0, duration_s=90.0)
    assert math.isfinite(r.settling_time_s) and r.settling_time_s < 90.0
    assert abs(r.psi[-1] - r.step) < 0.05 * r.step


def test_waypoint_follower_reaches_all_waypoints_for_19_of_seeds_0_to_19():
    """The README's requirement (issue 11 must show 3): all four waypoints within 600 s for at
    least 19 of the 20 seeds 0..19 (the gains were tuned on seeds 100..139). ~12 s."""
    r = run_seeds("waypoint", make_controller, 0, 20)
    assert r.success.sum() >= 19, (r.success, r.time_s, r.waypoints_reached)
    assert (r.time_s[r.success] <= 600.0).all() and not r.left_tank.any()


def _example(name):
    import runpy
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "examples" / name
    if not path.is_file():
        pytest.skip("examples/ not shipped")
    return runpy.run_path(str(path))["main"]


def test_examples_run(tmp_path, capsys):
    plot, frame = tmp_path / "ep.png", tmp_path / "frame.png"
    assert _example("closed_loop_episode.py")(["--task", "station", "--seed", "2", "--plot",
                                               str(plot), "--frame", str(frame)]) == 0
    assert plot.stat().st_size > 10_000 and frame.stat().st_size > 1_000
    assert _example("tune_gains.py")(["--seeds", "2", "--kp", "1,2", "--kd", "5",
                                      "--max-steps", "40"]) == 0
    out = capsys.readouterr().out
    assert "4 fish in one vector environment" in out and "best: kp =" in out
