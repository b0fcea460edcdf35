"""The environments' engine room: n fish of one task in one Simulation (numpy; no gymnasium).

:class:`TaskBatch` is what both the single environment (n = 1) and the native vector
environment (n = N) run, so the two are the same code and, since the Simulation and the tasks
evaluate each fish on its own, bitwise the same per fish. One :meth:`TaskBatch.step` is one
control period (:data:`CONTROL_PERIOD_S` = 0.5 s) for all n fish in one ``Simulation.advance``
(one kernel call).

The model of every task (unless the caller passes its own ``fish`` / ``options``): the paper's
fish (``Fish()``: JF1 joints) and model, with the paper's servo rate limit of 200 deg/s
(section 4.3, ``ModelOptions(servo_rate_limit=...)``); Station-v0 adds its 1 cm/s current
(``Fluid.current``) and ``body_lift = "crossflow"`` (DESIGN §7 item 5: what runs with a current
uses it).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..params import Fish, ModelOptions, ParameterError
from .actions import FinCommands, to_commands
from .tasks import ENERGY_WEIGHT, LEAVE_PENALTY, FishState, Task, task_class

__all__ = ["CONTROL_PERIOD_S", "SERVO_RATE_LIMIT_DEG_S", "TaskBatch", "task_model"]

#: the environments' control period [s]: one step
CONTROL_PERIOD_S = 0.5
#: the paper's servo (Traxxas 2065) rate limit [deg/s], section 4.3
SERVO_RATE_LIMIT_DEG_S = 200.0


def task_model(task: type[Task], fish: Fish | None = None,
               options: ModelOptions | None = None) -> tuple[Fish, ModelOptions]:
    """The (fish, options) a task runs: see the module docstring. A task with a current puts
    it on ``fish.fluid`` (``current_x``, ``current_y``; the caller's fish too)."""
    fish = Fish() if fish is None else fish
    current = tuple(float(c) for c in task.current)
    if options is None:
        kw = {"servo_rate_limit": math.radians(SERVO_RATE_LIMIT_DEG_S)}
        if any(current):
            kw["body_lift"] = "crossflow"
        options = _options(**kw)
    if any(current):
        fluid = dataclasses.replace(fish.fluid, current_x=current[0], current_y=current[1])
        fish = dataclasses.replace(fish, fluid=fluid)
    return fish, options


def _options(**kw) -> ModelOptions:
    names = {f.name for f in dataclasses.fields(ModelOptions)}
    missing = set(kw) - names
    if missing:
        raise ParameterError(f"ModelOptions has no {', '.join(sorted(missing))} in this "
                             "labriform (needed by the task)")
    return ModelOptions(**kw)


class TaskBatch:
    """n fish of one task: the Simulation, each fish's targets and bookkeeping.

    Parameters
    ----------
    task : "heading", "waypoint" or "station"
    n : number of fish
    fish, options : the model (default: :func:`task_model`)
    engine : the Simulation's engine, "fast" (default) or "reference"
    record : keep each fish's trajectory since its reset (for rendering)
    max_episode_steps : steps before truncation (default: the task's episode time / 0.5 s)
    """

    def __init__(self, task: str, n: int, *, fish: Fish | None = None,
                 options: ModelOptions | None = None, engine: str = "fast",
                 record: bool = False, max_episode_steps: int | None = None):
        from . import Simulation
        cls = task_class(task)
        self.fish, self.options = task_model(cls, fish, options)
        self.sim = Simulation(self.fish, n=n, options=self.options, engine=engine,
                              control_period=CONTROL_PERIOD_S)
        self.n = n
        self.task = cls(n)
        steps = round(cls.episode_s / CONTROL_PERIOD_S)
        if max_episode_steps is not None:
            if (isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, int)
                    or max_episode_steps < 1):
                raise ParameterError(f"max_episode_steps = {max_episode_steps!r} is invalid: "
                                     "must be an integer >= 1")
            steps = max_episode_steps
        self.max_steps = steps
        self.steps = np.zeros(n, dtype=np.int64)
        self.left = np.zeros(n, dtype=bool)
        self.last = to_commands(np.full((n, 4), -1.0), self.options)   # all fins resting
        self.record = record
        self.tracks: list[list[np.ndarray]] = [[] for _ in range(n)]
        self._state: FishState | None = None

    # ------------------------------------------------------------------ state
    def _read(self, step_work: np.ndarray, omega_mean: np.ndarray) -> FishState:
        s = self.sim
        return FishState(t=s.t, pose=s.pose, velocity=s.velocity, gamma=s.gamma,
                         gamma_dot=s.gamma_dot, feathering=s.feathering, step_work=step_work,
                         omega_mean=omega_mean)

    @property
    def state(self) -> FishState:
        """The fish's state after the last step or reset."""
        return self._state

    # ------------------------------------------------------------------ reset
    def reset(self, index: np.ndarray, rngs) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Put the fish in ``index`` (int array) at new starts drawn from ``rngs[i]`` (one
        ``numpy.random.Generator`` per fish, indexed by fish): (observations (k, d), info
        arrays (k, ...)) of those fish."""
        index = np.asarray(index, dtype=np.int64)
        poses = np.array([self.task.draw(rngs[i], int(i)) for i in index]).reshape(-1, 3)
        self.sim.reset(pose=poses, index=index)
        self.steps[index] = 0
        self.left[index] = False
        rest = to_commands(np.full((len(index), 4), -1.0), self.options)
        self._set_last(index, rest)
        if self._state is None:
            st = self._read(np.zeros((self.n, 2)), np.zeros(self.n))
        else:  # the other fish keep their last step's figures
            om = self._state.omega_mean.copy()
            om[index] = 0.0
            work = self._state.step_work.copy()
            work[index] = 0.0
            st = self._read(work, om)
        self.task.begin(st, index)
        self._state = st
        for i in index:
            self.tracks[i] = [st.pose[i, :2].copy()] if self.record else []
        obs = self.task.observe(st)[index]
        info = self._info(st, self.task.measure(st), np.zeros((self.n, 2), dtype=np.int64),
                          np.zeros((self.n, 2)), np.zeros(self.n, dtype=bool))
        return obs, {k: v[index] for k, v in info.items()}

    def _set_last(self, index, cmd: FinCommands) -> None:
        last = self.last
        for name in ("frequency", "amplitude", "rest", "amplitude_cut", "clipped"):
            getattr(last, name)[index] = getattr(cmd, name)

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray, active: np.ndarray | None = None):
        """One control period for all n fish; ``action`` (n, 4) checked, ``active`` (n,)
        bool: the fish commanded (the others keep their commands: the caller resets them
        after this step). Returns (obs (n, d), reward (n,), terminated (n,), truncated (n,),
        info dict of (n, ...) arrays), valid for the active fish."""
        cmd = to_commands(action, self.options)
        if active is None or active.all():
            index = None
            self._set_last(slice(None), cmd)
            f, a, r = cmd.frequency, cmd.amplitude, cmd.rest
        else:
            index = np.flatnonzero(active)
            sub = FinCommands(*(getattr(cmd, k)[index] for k in
                                ("frequency", "amplitude", "rest", "amplitude_cut", "clipped")))
            self._set_last(index, sub)
            f, a, r = sub.frequency, sub.amplitude, sub.rest
        if index is None or len(index):
            self.sim.command(f, a, pr=1.0, rest=r, index=index)
        before = self._state.pose
        step = self.sim.advance()
        pose = self.sim.pose   # psi is not wrapped: its change is the turn made in the step
        st = self._read(np.asarray(step.servo_work, dtype=float),
                        (pose[:, 2] - before[:, 2]) / CONTROL_PERIOD_S)
        self._state = st
        self.steps += 1
        task_reward, complete, tinfo = self.task.update(st)
        inside = self.task.tank.inside(st.pose[:, :2]) & np.isfinite(st.pose).all(axis=1)
        left_now = ~inside & ~self.left
        self.left |= ~inside
        reward = (task_reward - ENERGY_WEIGHT * st.step_work.sum(axis=1)
                  - LEAVE_PENALTY * left_now)
        terminated = complete | ~inside
        truncated = (self.steps >= self.max_steps) & ~terminated
        if self.record:
            for i in range(self.n):
                self.tracks[i].append(st.pose[i, :2].copy())
        obs = self.task.observe(st)
        # a fish that left the tank is observed where it is (finite); its episode is over
        info = self._info(st, tinfo, np.asarray(step.lengthened), np.asarray(step.extra_time),
                          complete)
        return obs, reward, terminated, truncated, info

    def _info(self, st: FishState, tinfo, lengthened, extra_time, success):
        v = st.velocity
        info = {
            "t": st.t, "x": st.pose[:, 0], "y": st.pose[:, 1], "psi": st.pose[:, 2],
            "speed": np.hypot(v[:, 0], v[:, 1]), "surge": v[:, 0], "sway": v[:, 1],
            "yaw_rate": v[:, 2],
            **tinfo,
            "servo_work": st.step_work, "energy": self.sim.servo_work.sum(axis=1),
            "feathering": st.feathering,
            "frequency": self.last.frequency.copy(), "amplitude": self.last.amplitude.copy(),
            "rest": self.last.rest.copy(), "amplitude_cut": self.last.amplitude_cut.copy(),
            "action_clipped": self.last.clipped.copy(),
            "lengthened": lengthened.astype(np.int64), "extra_time": extra_time.astype(float),
            "left_tank": self.left.copy(), "path_length": self.sim.path_length,
            "is_success": np.asarray(success, dtype=bool),
        }
        return info
