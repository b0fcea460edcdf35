"""The Gymnasium environments (issue 11 must show 1 and 4): Gymnasium's checker, the action's
mapping, clipping and refusals, seeding, leaving the tank, rendering, the info's physics."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from labriform.control import actions as A  # noqa: E402
from labriform.control.envs import StationEnv, WaypointEnv  # noqa: E402
from labriform.control.registration import ENV_IDS  # noqa: E402
from labriform.control.tasks import WaypointTask  # noqa: E402
from labriform.designspace import bound  # noqa: E402
from labriform.params import ModelOptions, ParameterError  # noqa: E402

LIMIT = math.radians(200.0)


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_check_env_passes_for_every_registered_env(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    gym_warnings = [str(w.message) for w in seen if "gymnasium" in str(w.filename)
                    or "WARN" in str(w.message)]
    assert gym_warnings == []
    env.close()


def test_every_id_is_registered_with_its_vector_entry_point():
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.vector_entry_point.startswith("labriform.control.vector:")
        assert spec.max_episode_steps * 0.5 == {"Heading": 300, "Waypoint": 600,
                                                "Station": 300}[ENV_IDS[env_id][0]]


def test_action_ranges_lie_in_the_bounds_table():
    assert bound("freq").mask(A.FREQ_RANGE_HZ).all()
    assert bound("amplitude").mask(A.AMPLITUDE_RANGE_DEG).all()


def test_action_mapping_rest_and_rate_limit_cut():
    opts = ModelOptions(servo_rate_limit=LIMIT)
    a = np.array([[-1.0, 0.5, 1.0, 1.0],      # left: frequency at its lower end -> rests
                  [0.0, -1.0, -0.5, -0.5]])   # left: amplitude at its lower end -> rests
    c = A.to_commands(a, opts)
    assert c.rest.tolist() == [[True, False], [True, False]]
    # right fin of fish 0: 2.5 Hz at 40 deg is 628 deg/s: cut to the limit, frequency kept
    assert c.amplitude_cut[0, 1] and c.frequency[0, 1] == A.FREQ_RANGE_HZ[1]
    assert 2 * math.pi * c.frequency[0, 1] * c.amplitude[0, 1] == pytest.approx(LIMIT, rel=1e-12)
    assert not c.amplitude_cut[1, 1]
    # without the limit nothing is cut; and from_commands inverts the map where nothing is cut
    c0 = A.to_commands(a, ModelOptions())
    assert not c0.amplitude_cut.any()
    back = A.from_commands(c0.frequency, c0.amplitude, c0.rest)
    np.testing.assert_allclose(back[:, [2, 3]], a[:, [2, 3]], atol=1e-12)


def test_nan_and_wrong_shape_actions_raise_naming_the_field():
    env = WaypointEnv()
    env.reset(seed=1)
    with pytest.raises(ParameterError, match=r"action\[2\] = nan"):
        env.step(np.array([0.0, 0.0, np.nan, 0.0]))
    with pytest.raises(ParameterError, match=r"action has shape \(3,\), must be \(4,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ParameterError, match="action"):
        env.step("fast")


def test_out_of_range_finite_actions_are_clipped():
    a = np.array([3.0, -7.0, 0.4, 1e9])
    e1, e2 = WaypointEnv(), WaypointEnv()
    e1.reset(seed=5)
    e2.reset(seed=5)
    for _ in range(3):
        o1, r1, *_, i1 = e1.step(a)
        o2, r2, *_, i2 = e2.step(np.clip(a, -1, 1))
    assert np.array_equal(o1, o2) and r1 == r2
    assert i1["action_clipped"] and not i2["action_clipped"]
    assert i1["rest"].tolist() == [True, False]   # -7 -> -1: the left fin's amplitude rests it


def test_reset_seed_reproducible_and_distinct():
    env = WaypointEnv()
    o1, _ = env.reset(seed=11)
    w1 = env.task.waypoints[0].copy()
    o2, _ = env.reset(seed=11)
    assert np.array_equal(o1, o2) and np.array_equal(w1, env.task.waypoints[0])
    o3, _ = env.reset(seed=12)
    assert not np.array_equal(o1, o3)


def test_waypoint_layout_is_the_documented_one():
    task = WaypointTask(1)
    rng = np.random.default_rng(0)
    for _ in range(300):
        start = task.draw(rng, 0)
        pts = np.vstack([start[:2], task.waypoints[0]])
        d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
        assert d[np.triu_indices(5, 1)].min() >= 0.3
        assert (pts >= 0.15).all() and (pts[:, 0] <= 1.85).all() and (pts[:, 1] <= 0.85).all()
    assert task.tank.length == 2.0 and task.tank.width == 1.0 and task.reach_radius == 0.05


def test_leaving_the_tank_terminates_without_nan():
    # fins resting, the 1 cm/s current carries the fish out of the flume
    env = StationEnv()
    env.reset(seed=3)
    rest = -np.ones(4)
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(rest)
        assert np.isfinite(obs).all() and np.isfinite(reward)
        if terminated or truncated:
            break
    assert terminated and not truncated and info["left_tank"]
    assert info["x"] < 0.0 and 0.0 < info["t"] < 300.0
    assert env.observation_space.contains(obs)


def test_info_carries_physics_and_the_rate_limit_reports():
    env = WaypointEnv()
    env.reset(seed=2)
    slow_big = A.from_commands(1.0, math.radians(31.0))      # 195 deg/s: feasible
    fast_big = np.ones(4)                                        # 2.5 Hz, 40 deg: cut
    for _ in range(4):
        *_, info = env.step(slow_big)
    assert not info["amplitude_cut"].any() and (info["servo_work"] > 0).all()
    assert info["speed"] > 0 and info["energy"] > info["servo_work"].sum() > 0
    lengthened, extra = 0, 0.0
    for _ in range(4):
        *_, info = env.step(fast_big)
        assert info["amplitude_cut"].all()
        lengthened += info["lengthened"].sum()
        extra += info["extra_time"].sum()
    # from a 31-deg extreme to a 12.7-deg one in 0.2 s is 350 deg/s: the servo takes longer
    assert lengthened >= 1 and extra > 0
    for key in ("heading_error", "distance", "feathering", "surge", "yaw_rate", "path_length"):
        assert key in info


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_render_is_an_rgb_array_of_the_tank(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(4):
        env.step(np.zeros(4, dtype=np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape == first.shape and 100 <= frame.shape[1] <= 640
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 2   # water, walls, fish at least
    plain = gym.make(env_id)
    plain.reset(seed=0)
    assert plain.render() is None                              # no render mode: nothing
