"""The native batched vector environments: N fish of one task in one Simulation.

``gymnasium.make_vec("labriform/Waypoint-v0", num_envs=N)`` (``vectorization_mode`` left out or
``"vector_entry_point"``) returns a :class:`WaypointVectorEnv`: every ``step`` advances all N
fish by one control period in ONE call of the Simulation's batched kernel, instead of N
environments stepped in turn. It follows Gymnasium's default **next-step autoreset**
(``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``): a sub-environment that terminated
or was truncated at step k is reset at step k + 1, whose action it ignores, and that step
returns its first observation with reward 0 and neither flag set. ``reset(seed=s)`` seeds
sub-environment i with ``s + i`` (a list of N seeds is accepted too), so sub-environment i is
bitwise the single environment ``gym.make(id)`` reset with seed ``s + i`` and stepped alone
with the same actions (tested). ``info`` holds each key of the single environment as an (N,
...) array, with Gymnasium's ``_key`` masks (all True: every sub-environment reports every key).
``render()`` returns one RGB frame per sub-environment.
"""

from __future__ import annotations

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..params import ParameterError
from .actions import check_actions
from .batch import TaskBatch
from .envs import RENDER_MODES, BatchViews, check_render_mode, render_fish, spaces_of
from .registration import register_envs

__all__ = ["LabriformVectorEnv", "HeadingVectorEnv", "WaypointVectorEnv", "StationVectorEnv"]


class LabriformVectorEnv(BatchViews, VectorEnv):
    """``num_envs`` fish of a task (``task_name``) stepped together; see the module docstring.

    The keyword parameters are the single environment's (:class:`.envs.LabriformEnv`)."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 2,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    task_name = ""

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, *, fish=None,
                 options=None, engine: str = "fast", max_episode_steps: int | None = None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise ParameterError(f"num_envs = {num_envs!r} is invalid: must be an integer >= 1")
        check_render_mode(render_mode)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._batch = TaskBatch(self.task_name, self.num_envs, fish=fish, options=options,
                                engine=engine, record=render_mode is not None,
                                max_episode_steps=max_episode_steps)
        self.single_observation_space, self.single_action_space = spaces_of(self._batch)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.obs_names = self._batch.task.obs_names
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._prev_done = np.zeros(self.num_envs, dtype=bool)
        self._needs_reset = True

    def _seeds(self, seed) -> list:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        seeds = list(seed)
        if len(seeds) != n:
            raise ParameterError(f"seed has {len(seeds)} values, must be one int or {n} (one "
                                 "per sub-environment)")
        return seeds

    def reset(self, *, seed=None, options: dict | None = None):
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        for i, s in enumerate(self._seeds(seed)):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        obs, info = self._batch.reset(np.arange(self.num_envs), self._rngs)
        self._prev_done[:] = False
        self._needs_reset = False
        return obs.astype(np.float32), _with_masks(info)

    def step(self, actions):
        if self._needs_reset:
            raise ResetNeeded("call reset() before step()")
        a = check_actions(actions, self.num_envs, single=False)
        done = self._prev_done
        obs, reward, terminated, truncated, info = self._batch.step(a, ~done)
        info = {k: np.array(v) for k, v in info.items()}
        if done.any():  # next-step autoreset: these ignore their action and start afresh
            idx = np.flatnonzero(done)
            o, first = self._batch.reset(idx, self._rngs)
            obs[idx] = o
            reward[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
            for k, v in first.items():
                info[k][idx] = v
        self._prev_done = terminated | truncated
        return (obs.astype(np.float32), reward.astype(np.float64), terminated, truncated,
                _with_masks(info))

    def render(self):
        if self.render_mode is None or self._batch.state is None:
            return None
        return tuple(render_fish(self._batch, i) for i in range(self.num_envs))


def _with_masks(info: dict) -> dict:
    n = len(next(iter(info.values())))
    out = dict(info)
    for k in info:
        out[f"_{k}"] = np.ones(n, dtype=bool)
    return out


class HeadingVectorEnv(LabriformVectorEnv):
    """``labriform/Heading-v0``, batched."""
    task_name = "heading"


class WaypointVectorEnv(LabriformVectorEnv):
    """``labriform/Waypoint-v0``, batched."""
    task_name = "waypoint"


class StationVectorEnv(LabriformVectorEnv):
    """``labriform/Station-v0``, batched."""
    task_name = "station"


register_envs()
