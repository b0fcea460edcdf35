"""The native batched vector environment (issue 11 must show 1): what make_vec returns, its
spaces, next-step autoreset, seeding (seed + i) and bitwise equality with single environments
stepped alone."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.vector import AutoresetMode  # noqa: E402
from gymnasium.vector.utils import batch_space  # noqa: E402

from labriform.control.envs import HeadingEnv, StationEnv, WaypointEnv  # noqa: E402
from labriform.control.registration import ENV_IDS  # noqa: E402
from labriform.control.vector import (  # noqa: E402
    HeadingVectorEnv,
    StationVectorEnv,
    WaypointVectorEnv,
)
from labriform.params import ParameterError  # noqa: E402

PAIRS = {"Heading": (HeadingEnv, HeadingVectorEnv), "Waypoint": (WaypointEnv, WaypointVectorEnv),
         "Station": (StationEnv, StationVectorEnv)}


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_make_vec_returns_the_native_vector_env(env_id):
    name = ENV_IDS[env_id][0]
    for mode in ("vector_entry_point", None):
        envs = gym.make_vec(env_id, num_envs=5, vectorization_mode=mode)
        assert type(envs) is PAIRS[name][1] and envs.num_envs == 5
        assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        single = gym.make(env_id)
        assert envs.single_observation_space == single.observation_space
        assert envs.single_action_space == single.action_space
        assert envs.observation_space == batch_space(single.observation_space, 5)
        assert envs.action_space == batch_space(single.action_space, 5)
        obs, info = envs.reset(seed=0)
        assert envs.observation_space.contains(obs)
        assert all(v.shape[0] == 5 for v in info.values()) and info["_t"].all()
        envs.close()


def test_make_vec_passes_the_spec_time_limit():
    envs = gym.make_vec("labriform/Waypoint-v0", num_envs=2)
    assert envs.unwrapped._batch.max_steps == 1200
    envs = gym.make_vec("labriform/Waypoint-v0", num_envs=2, max_episode_steps=7)
    assert envs.unwrapped._batch.max_steps == 7


def _same(a, b):
    assert np.array_equal(np.asarray(a), np.asarray(b)), (a, b)


@pytest.mark.parametrize("name", ["Waypoint", "Heading", "Station"])
def test_vector_env_is_bitwise_n_single_envs_with_next_step_autoreset(name):
    """Sub-environment i, seeded seed + i, equals a single environment reset with seed + i and
    stepped alone; an episode truncated at step 6 restarts at step 7 (its action ignored, reward
    0, no flag) and goes on from the single environment's next reset()."""
    single_cls, vector_cls = PAIRS[name]
    n, seed, steps, horizon = 3, 40, 15, 6
    venv = vector_cls(num_envs=n, max_episode_steps=horizon)
    singles = [single_cls(max_episode_steps=horizon) for _ in range(n)]
    vobs, vinfo = venv.reset(seed=seed)
    sobs = []
    for i, e in enumerate(singles):
        o, inf = e.reset(seed=seed + i)
        sobs.append(o)
        _same(vobs[i], o)
        for k in ("t", "x", "y", "psi", "heading_error"):
            _same(vinfo[k][i], inf[k])
    rng = np.random.default_rng(7)
    done = np.zeros(n, dtype=bool)
    autoresets = 0
    for _ in range(steps):
        actions = rng.uniform(-1.2, 1.2, size=(n, 4)).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
        for i, e in enumerate(singles):
            if done[i]:  # the vector env reset this one now; the single env resets too
                o, inf = e.reset()
                r, term, trunc = 0.0, False, False
                autoresets += 1
                assert vinfo["t"][i] == 0.0
            else:
                o, r, term, trunc, inf = e.step(actions[i])
            _same(vobs[i], o)
            assert vrew[i] == r and vterm[i] == term and vtrunc[i] == trunc
            for k, v in inf.items():
                _same(vinfo[k][i], v)
        done = vterm | vtrunc
    assert autoresets >= n   # every sub-environment went through one autoreset


def test_seed_list_and_unseeded_reset():
    venv = WaypointVectorEnv(num_envs=3)
    a, _ = venv.reset(seed=[5, 6, 7])
    b, _ = venv.reset(seed=5)
    _same(a, b)
    c, _ = venv.reset()   # no seed: the generators go on, so new starts
    assert not np.array_equal(b, c)
    with pytest.raises(ParameterError, match="seed has 2 values"):
        venv.reset(seed=[1, 2])


def test_vector_actions_nan_or_wrong_shape_raise_naming_the_field():
    venv = WaypointVectorEnv(num_envs=2)
    venv.reset(seed=0)
    bad = np.zeros((2, 4))
    bad[1, 3] = np.nan
    with pytest.raises(ParameterError, match=r"action\[1, 3\] = nan"):
        venv.step(bad)
    with pytest.raises(ParameterError, match=r"action has shape \(4,\), must be \(2, 4\)"):
        venv.step(np.zeros(4))
    with pytest.raises(ParameterError, match="num_envs"):
        WaypointVectorEnv(num_envs=0)


def test_vector_render_gives_one_frame_per_fish():
    venv = StationVectorEnv(num_envs=2, render_mode="rgb_array")
    venv.reset(seed=0)
    venv.step(np.zeros((2, 4)))
    frames = venv.render()
    assert len(frames) == 2 and all(f.dtype == np.uint8 and f.shape[2] == 3 for f in frames)
    assert not np.array_equal(frames[0], frames[1])


def test_gymnasium_wrappers_work():
    env = gym.wrappers.RecordEpisodeStatistics(gym.make("labriform/Heading-v0",
                                                        max_episode_steps=5))
    env = gym.wrappers.NormalizeObservation(env)
    env.reset(seed=0)
    for _ in range(5):
        *_, info = env.step(env.action_space.sample())
    assert info["episode"]["l"] == 5
    venv = gym.wrappers.vector.RecordEpisodeStatistics(
        gym.make_vec("labriform/Heading-v0", num_envs=2, max_episode_steps=3))
    venv.reset(seed=0)
    for _ in range(3):
        *_, info = venv.step(venv.action_space.sample())
    assert info["_episode"].all() and (info["episode"]["l"] == 3).all()


def test_a_parallel_batch_equals_single_envs():
    """Above the Simulation's serial batch size the kernel runs fish in parallel threads: the
    numbers must not move (20 fish, 6 steps, against 20 single environments)."""
    from labriform.control.fast import SERIAL_MAX
    n = max(20, 2 * SERIAL_MAX)
    venv = WaypointVectorEnv(num_envs=n)
    vobs, _ = venv.reset(seed=300)
    singles = [WaypointEnv() for _ in range(n)]
    for i, e in enumerate(singles):
        _same(vobs[i], e.reset(seed=300 + i)[0])
    actions = np.random.default_rng(1).uniform(-1, 1, size=(6, n, 4))
    for a in actions:
        vobs, vrew, *_ = venv.step(a)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(a[i])
            _same(vobs[i], o)
            assert vrew[i] == r
