"""Gymnasium environments of the fish (``pip install 'labriform[control]'``).

Importing this module registers ``labriform/Heading-v0``, ``labriform/Waypoint-v0`` and
``labriform/Station-v0`` (:mod:`.registration`), each with its native batched vector
environment (:mod:`.vector`) as ``vector_entry_point``::

    import gymnasium as gym
    import labriform.control.envs  # noqa: F401  (registers the ids)
    env = gym.make("labriform/Waypoint-v0", render_mode="rgb_array")
    envs = gym.make_vec("labriform/Waypoint-v0", num_envs=256,
                        vectorization_mode="vector_entry_point")

(``gym.make("labriform.control.envs:labriform/Waypoint-v0")`` imports it for you; Gymnasium
1.x has no plugin entry points, so an import is needed.)

**Step**: one control period, :data:`~.batch.CONTROL_PERIOD_S` = 0.5 s of simulated time, on the
Simulation's fast engine. **Action** (Box [-1, 1]^4, float32): ``[freq_left, amp_left,
freq_right, amp_right]`` normalised (:mod:`.actions`: 0.2-2.5 Hz, 5-40 deg; -1 rests the fin;
values outside [-1, 1] are clipped; a NaN or a wrong shape raises ParameterError naming
``action``; pairs beyond the servo's 200 deg/s cut to it). **Observation** (Box float32, SI):
per task, see :mod:`.tasks` (``env.unwrapped.obs_names`` lists them). **Reward, termination,
truncation**: :mod:`.tasks`. **info** (every step and reset): ``t`` [s], ``x``, ``y`` [m],
``psi`` [rad], ``speed``, ``surge``, ``sway`` [m/s], ``yaw_rate`` [rad/s], ``heading_error``
[rad], ``distance`` [m] (Waypoint, Station), ``servo_work`` (2,) [J] during the step, ``energy``
[J] since reset, ``feathering`` (2,) [rad], the commands as run ``frequency`` (2,) [Hz],
``amplitude`` (2,) [rad], ``rest`` (2,), ``amplitude_cut`` (2,) (the pair exceeded the rate
limit and its amplitude was lowered), ``action_clipped``, from the Simulation ``lengthened``
(2,) (transition half-strokes lengthened by the rate limit during the step) and ``extra_time``
(2,) [s] (how much longer they took), ``left_tank``, ``path_length`` [m] (over ground since the
reset, the Simulation's int |V| dt), ``is_success``
(Waypoint: all four reached; the other tasks have no success state: False); Waypoint adds
``waypoint_reached`` and ``waypoints_reached``.
"""

from __future__ import annotations

import numpy as np
from gymnasium import Env, spaces
from gymnasium.error import ResetNeeded

from ..params import ParameterError
from .actions import ACTION_SIZE, check_actions
from .batch import TaskBatch
from .registration import register_envs
from .render import frame
from .tasks import HeadingTask, StationTask, WaypointTask

__all__ = ["LabriformEnv", "HeadingEnv", "WaypointEnv", "StationEnv", "spaces_of", "render_fish"]

RENDER_MODES = ["rgb_array"]


def spaces_of(batch: TaskBatch) -> tuple[spaces.Box, spaces.Box]:
    """(observation space, action space) of one environment of the batch's task."""
    lo, hi = batch.task.obs_bounds()
    return (spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32),
            spaces.Box(-1.0, 1.0, (ACTION_SIZE,), np.float32))


def check_render_mode(render_mode) -> None:
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ParameterError(f"render_mode = {render_mode!r} is invalid: valid modes are None, "
                             f"{', '.join(map(repr, RENDER_MODES))}")


def render_fish(batch: TaskBatch, i: int) -> np.ndarray:
    """The RGB frame (H, W, 3) uint8 of fish ``i``: its tank, trajectory since reset, targets."""
    task, st = batch.task, batch.state
    kw = {}
    if task.name == "waypoint":
        kw = dict(waypoints=task.waypoints[i], reached=int(task.index[i]),
                  reach_radius=task.reach_radius)
    elif task.name == "station":
        kw = dict(station=task.station[i], current=task.current)
    elif task.name == "heading":
        kw = dict(target_heading=float(task.target_heading(st.t)[i]))
    track = np.array(batch.tracks[i]) if batch.tracks[i] else np.zeros((0, 2))
    return frame(task.tank.length, task.tank.width, track, st.pose[i],
                 body_length=batch.fish.body.length, **kw)


class BatchViews:
    """What a single and a vector environment show of their :class:`TaskBatch` (``_batch``)."""

    @property
    def task(self):
        """The task object: every fish's targets (e.g. ``task.waypoints[i]``, ``i = 0`` for a
        single environment)."""
        return self._batch.task

    @property
    def simulation(self):
        """The underlying :class:`labriform.control.Simulation` (one fish per environment)."""
        return self._batch.sim


class LabriformEnv(BatchViews, Env):
    """One fish of a task (``task_name``); see the module docstring for the spaces and info.

    Parameters: ``render_mode`` (None or "rgb_array"), ``fish`` / ``options`` (the model;
    default the paper's fish under the 200 deg/s servo limit, :func:`.batch.task_model`),
    ``engine`` ("fast" or "reference"), ``max_episode_steps`` (default the task's)."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 2}
    task_name = ""

    def __init__(self, render_mode: str | None = None, *, fish=None, options=None,
                 engine: str = "fast", max_episode_steps: int | None = None):
        check_render_mode(render_mode)
        self.render_mode = render_mode
        self._batch = TaskBatch(self.task_name, 1, fish=fish, options=options, engine=engine,
                                record=render_mode is not None,
                                max_episode_steps=max_episode_steps)
        self.observation_space, self.action_space = spaces_of(self._batch)
        self.obs_names = self._batch.task.obs_names
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, info = self._batch.reset(np.array([0]), [self.np_random])
        self._needs_reset = False
        return obs[0].astype(np.float32), {k: v[0] for k, v in info.items()}

    def step(self, action):
        if self._needs_reset:
            raise ResetNeeded("call reset() before step()")
        a = check_actions(action, 1, single=True)
        obs, reward, terminated, truncated, info = self._batch.step(a)
        return (obs[0].astype(np.float32), float(reward[0]), bool(terminated[0]),
                bool(truncated[0]), {k: v[0] for k, v in info.items()})

    def render(self):
        if self.render_mode is None or self._batch.state is None:
            return None
        return render_fish(self._batch, 0)


class HeadingEnv(LabriformEnv):
    __doc__ = "``labriform/Heading-v0``. " + (HeadingTask.__doc__ or "")
    task_name = "heading"


class WaypointEnv(LabriformEnv):
    __doc__ = "``labriform/Waypoint-v0``. " + (WaypointTask.__doc__ or "")
    task_name = "waypoint"


class StationEnv(LabriformEnv):
    __doc__ = "``labriform/Station-v0``. " + (StationTask.__doc__ or "")
    task_name = "station"


register_envs()
