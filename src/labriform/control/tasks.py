"""The environments' tasks: tank, start and targets, observation, reward, termination (numpy).

Each task is batched over ``n`` fish and evaluated elementwise (fish i never reads fish j), so
one fish in a batch of N gives bitwise what it gives alone: the vector environment relies on
it. A task never runs physics; :class:`labriform.control.envs.batch.TaskBatch` hands it the
Simulation's state after each control period. Coordinates: the tank's world frame, origin at a
corner, X along its length, Y across, psi from +X toward +Y [rad]; SI throughout.

Shared by every task (README "Closed loop" table):

- reward terms in **reward units**: the task's own term, minus :data:`ENERGY_WEIGHT` per joule
  of servo work on the fins during the step, minus :data:`LEAVE_PENALTY` once if the fish
  leaves the tank;
- terminated: the fish's centre leaves the tank (or the task is complete: Waypoint);
- truncated: the episode's simulated time (``episode_s``) is over;
- the motion block of the observation, 4 numbers: V_x, V_y [m/s] (body frame, over ground),
  omega [rad/s] (at the step's end), and the mean yaw rate over the last step [rad/s] (the
  heading change / 0.5 s: what a rate gyro integrated over the control period reads; omega
  itself oscillates with each fin stroke);
- the fin block of the observation, 4 numbers: gamma - 90 deg of the left and right servo
  [rad], their rates gamma_dot [rad/s] (which stroke each fin is in: commands take effect at
  the next reversal, DESIGN §7 item 6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import ParameterError

__all__ = ["Tank", "FishState", "Task", "HeadingTask", "WaypointTask", "StationTask", "TASKS",
           "ENERGY_WEIGHT", "LEAVE_PENALTY", "wrap_angle"]

#: reward units per joule of servo work during a step (both fins at 1.5 Hz, 21 deg: ~0.5 mJ a
#: step, 0.05 reward units, a tenth of the progress reward at full speed on Waypoint)
ENERGY_WEIGHT = 100.0
#: reward units lost once when the fish leaves the tank
LEAVE_PENALTY = 10.0

_FIN_OBS = ("gamma_left_rad", "gamma_right_rad", "gamma_dot_left_rad_s", "gamma_dot_right_rad_s")
_MOTION_OBS = ("v_x_m_s", "v_y_m_s", "omega_rad_s", "omega_mean_rad_s")


def wrap_angle(a):
    """An angle [rad] (array) wrapped into [-pi, pi)."""
    return np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Tank:
    """A rectangular tank: X in [0, length], Y in [0, width] [m]."""

    length: float
    width: float

    def inside(self, xy: np.ndarray) -> np.ndarray:
        """Bool (n,): the points (n, 2) [m] lie in the tank (its walls included)."""
        return ((xy[:, 0] >= 0.0) & (xy[:, 0] <= self.length)
                & (xy[:, 1] >= 0.0) & (xy[:, 1] <= self.width))


@dataclass(frozen=True)
class FishState:
    """The Simulation's state of n fish after a control period (SI, arrays (n, ...)):
    ``t`` (n,) s, ``pose`` (n, 3) X, Y [m], psi [rad], ``velocity`` (n, 3) V_x, V_y [m/s] body
    frame, omega [rad/s], ``gamma``, ``gamma_dot`` (n, 2) [rad, rad/s], ``feathering`` (n, 2)
    [rad], ``step_work`` (n, 2) [J] servo work during the step, ``omega_mean`` (n,) [rad/s] the
    heading change over the step / its duration (0 at a reset)."""

    t: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    gamma: np.ndarray
    gamma_dot: np.ndarray
    feathering: np.ndarray
    step_work: np.ndarray
    omega_mean: np.ndarray


def _to_body(pose: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """World points (n, 2) [m] in each fish's body frame (x forward, y to its left)."""
    d = xy - pose[:, :2]
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def _fin_block(st: FishState) -> np.ndarray:
    return np.concatenate([st.gamma - 0.5 * math.pi, st.gamma_dot], axis=1)


def _motion_block(st: FishState) -> np.ndarray:
    return np.concatenate([st.velocity, st.omega_mean[:, None]], axis=1)


class Task:
    """Base of the tasks: per-fish targets, drawn by :meth:`draw`, judged by :meth:`update`.

    Subclasses set ``name``, ``tank``, ``episode_s`` and ``obs_names`` and implement
    :meth:`draw`, :meth:`observe` and :meth:`update`."""

    name = ""
    tank: Tank
    episode_s: float
    obs_names: tuple[str, ...] = ()
    #: the current the task runs in, world frame [m/s] (Station only)
    current = (0.0, 0.0)

    def __init__(self, n: int):
        self.n = n

    def draw(self, rng: np.random.Generator, i: int) -> np.ndarray:
        """Draw fish ``i``'s start and targets from ``rng``; return its start pose (3,)."""
        raise NotImplementedError

    def begin(self, st: FishState, index: np.ndarray) -> None:
        """After the fish in ``index`` were put at their start: set what :meth:`update`
        compares against (distances at the start)."""

    def observe(self, st: FishState) -> np.ndarray:
        """Observations (n, len(obs_names)), float64."""
        raise NotImplementedError

    def obs_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of each observation: wide physical limits (positions up to 1 m beyond
        the walls, where no episode goes on; speeds 1 m/s, rates 100 rad/s), so that the
        observation space is finite, as Gymnasium's checker wants."""
        L, W = self.tank.length, self.tank.width
        reach = math.hypot(L, W) + 1.0
        table = {"x_m": (-1.0, L + 1.0), "y_m": (-1.0, W + 1.0), "time_to_change_s": (0.0, 1e3),
                 "waypoints_left_frac": (0.0, 1.0)}
        lo, hi = [], []
        for name in self.obs_names:
            if name in table:
                a, b = table[name]
            elif name.startswith(("sin_", "cos_")):
                a, b = -1.0, 1.0
            elif name.endswith("_body_m"):
                a, b = -reach, reach
            elif name.endswith("_m_s"):
                a, b = -1.0, 1.0
            elif name.endswith("_rad_s"):
                a, b = -100.0, 100.0
            elif name.endswith("_rad"):
                a, b = -math.pi, math.pi
            else:  # pragma: no cover - every name is covered above
                raise KeyError(name)
            lo.append(a)
            hi.append(b)
        return np.array(lo), np.array(hi)

    def measure(self, st: FishState) -> dict[str, np.ndarray]:
        """The task's info arrays (n,) for the state, without changing the task: at least
        ``heading_error`` [rad], and ``distance`` [m] to the target where it has one."""
        raise NotImplementedError

    def update(self, st: FishState) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """After a step: (task reward (n,), task complete (n,) bool, the info of
        :meth:`measure`, taken against the targets that held during the step)."""
        raise NotImplementedError


def _uniform_in(rng, lo: tuple[float, float], hi: tuple[float, float]) -> np.ndarray:
    return np.array([rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1])])


class HeadingTask(Task):
    """``labriform/Heading-v0``: track a heading that steps to a new value every 60 s.

    Open water, modelled as an 8 m x 8 m tank with the fish starting at its centre (at most
    ~3.3 m of travel in 300 s: it cannot reach a wall at full speed). Start heading uniform in
    [-pi, pi); five targets, each the previous one (the start heading for the first) turned by
    30-180 deg either way. Reward per step: -|heading error| / pi in [-1, 0], the error taken
    against the target that held during the step. 300 s (600 steps).
    Observation (11): sin and cos of the heading error (target - psi) [1], the motion block,
    the time to the next target change [s], the fin block.
    """

    name = "heading"
    tank = Tank(8.0, 8.0)
    episode_s = 300.0
    hold_s = 60.0
    n_targets = 5
    obs_names = ("sin_heading_error", "cos_heading_error") + _MOTION_OBS + (
        "time_to_change_s",) + _FIN_OBS

    def __init__(self, n: int):
        super().__init__(n)
        self.targets = np.zeros((n, self.n_targets))

    def draw(self, rng, i):
        psi0 = rng.uniform(-math.pi, math.pi)
        prev = psi0
        for k in range(self.n_targets):
            step = rng.uniform(math.pi / 6, math.pi) * (1.0 if rng.random() < 0.5 else -1.0)
            prev = float(wrap_angle(prev + step))
            self.targets[i, k] = prev
        return np.array([0.5 * self.tank.length, 0.5 * self.tank.width, psi0])

    def _target(self, t: np.ndarray) -> np.ndarray:
        k = np.minimum(np.floor(t / self.hold_s).astype(np.int64), self.n_targets - 1)
        k = np.maximum(k, 0)
        return self.targets[np.arange(self.n), k]

    def target_heading(self, t) -> np.ndarray:
        """The target heading (n,) [rad] at times ``t`` (n,) [s]."""
        return self._target(np.asarray(t, dtype=float))

    def observe(self, st):
        e = wrap_angle(self._target(st.t) - st.pose[:, 2])
        to_change = self.hold_s - np.mod(st.t, self.hold_s)
        return np.concatenate([np.sin(e)[:, None], np.cos(e)[:, None], _motion_block(st),
                               to_change[:, None], _fin_block(st)], axis=1)

    def measure(self, st, t=None):
        e = wrap_angle(self._target(st.t if t is None else t) - st.pose[:, 2])
        return {"heading_error": e}

    def update(self, st):
        # the target that held during the step just ended (it may change at st.t)
        info = self.measure(st, st.t - 1e-9)
        return -np.abs(info["heading_error"]) / math.pi, np.zeros(self.n, dtype=bool), info


class WaypointTask(Task):
    """``labriform/Waypoint-v0``: visit four waypoints in order in a 2 m x 1 m tank.

    Fixed (issue 11): waypoints drawn uniformly at least 0.15 m from the walls and at least
    0.3 m from each other and from the start; one counts as reached when the fish's centre comes
    within 0.05 m; 600 s of simulated time (1200 steps). The start is drawn like a waypoint,
    with a heading uniform in [-pi, pi). Reward per step: 100 per metre of progress toward the
    current waypoint, +10 per waypoint reached. Terminated when all four are reached (success)
    or the fish leaves the tank.
    Observation (15): X, Y [m], cos psi, sin psi, the motion block, the current waypoint in the
    body frame (x ahead, y to the left) [m], waypoints left / 4, the fin block.
    """

    name = "waypoint"
    tank = Tank(2.0, 1.0)
    episode_s = 600.0
    n_waypoints = 4
    wall_margin = 0.15
    min_separation = 0.3
    reach_radius = 0.05
    progress_reward = 100.0   # per metre
    reach_reward = 10.0
    obs_names = ("x_m", "y_m", "cos_psi", "sin_psi") + _MOTION_OBS + (
        "target_x_body_m", "target_y_body_m", "waypoints_left_frac") + _FIN_OBS

    def __init__(self, n: int):
        super().__init__(n)
        self.waypoints = np.zeros((n, self.n_waypoints, 2))
        self.index = np.zeros(n, dtype=np.int64)      # the current waypoint
        self.dist = np.zeros(n)                       # distance to it after the last step [m]

    def _box(self):
        m = self.wall_margin
        return (m, m), (self.tank.length - m, self.tank.width - m)

    def draw(self, rng, i):
        lo, hi = self._box()
        start = _uniform_in(rng, lo, hi)
        placed = [start]
        for k in range(self.n_waypoints):
            for _ in range(10_000):  # rejection sampling; the box holds them easily
                p = _uniform_in(rng, lo, hi)
                if all(math.hypot(*(p - q)) >= self.min_separation for q in placed):
                    break
            else:  # pragma: no cover - the box is 1.7 m x 0.7 m for 5 points 0.3 m apart
                raise RuntimeError("could not place the waypoints")
            placed.append(p)
            self.waypoints[i, k] = p
        self.index[i] = 0
        return np.array([start[0], start[1], rng.uniform(-math.pi, math.pi)])

    def begin(self, st, index):
        w = self.waypoints[index, self.index[index]]
        self.dist[index] = np.hypot(*(w - st.pose[index, :2]).T)

    def current_target(self) -> np.ndarray:
        """The waypoint (n, 2) [m] each fish steers for (the last one once all are reached)."""
        k = np.minimum(self.index, self.n_waypoints - 1)
        return self.waypoints[np.arange(self.n), k]

    def observe(self, st):
        tb = _to_body(st.pose, self.current_target())
        left = (self.n_waypoints - self.index) / self.n_waypoints
        return np.concatenate([st.pose[:, :2], np.cos(st.pose[:, 2:3]), np.sin(st.pose[:, 2:3]),
                               _motion_block(st), tb, left[:, None], _fin_block(st)], axis=1)

    def measure(self, st):
        target = self.current_target()
        bearing = np.arctan2(target[:, 1] - st.pose[:, 1], target[:, 0] - st.pose[:, 0])
        return {"heading_error": wrap_angle(bearing - st.pose[:, 2]),
                "distance": np.hypot(*(target - st.pose[:, :2]).T),
                "waypoint_reached": np.zeros(self.n, dtype=bool),
                "waypoints_reached": self.index.copy()}

    def update(self, st):
        info = self.measure(st)
        d = info["distance"]
        reward = self.progress_reward * (self.dist - d)
        reached = (d <= self.reach_radius) & (self.index < self.n_waypoints)
        reward = reward + self.reach_reward * reached
        info["waypoint_reached"] = reached
        self.index = self.index + reached
        # the distance the next step's progress counts from: to the new waypoint if one was
        # reached
        self.dist = np.hypot(*(self.current_target() - st.pose[:, :2]).T)
        info["waypoints_reached"] = self.index.copy()
        return reward, self.index >= self.n_waypoints, info


class StationTask(Task):
    """``labriform/Station-v0``: hold a station in a flume against a 1 cm/s current.

    A 2 m x 1 m flume whose current runs at 1 cm/s along -X (upstream is +X, psi = 0); the
    station is drawn uniformly in [0.6, 1.4] m x [0.35, 0.65] m, the start within 5 cm of it
    with a heading upstream +-30 deg, at rest over ground (released there). The fish's fastest
    swimming under the paper's servo limit is about 1.1 cm/s (1.5 Hz, 21 deg on both fins),
    barely above the current. Reward per
    step: -(distance to the station) / 0.1 m. 300 s (600 steps). The current acts on the body
    in Fossen's relative-velocity form (DESIGN §7 item 5) with ``body_lift = crossflow``.
    Observation (14): X, Y [m], cos psi, sin psi, the motion block (over ground), the station
    in the body frame [m], the fin block. The current is not observed.
    """

    name = "station"
    tank = Tank(2.0, 1.0)
    episode_s = 300.0
    current = (-0.01, 0.0)
    start_radius = 0.05
    distance_scale = 0.1
    obs_names = ("x_m", "y_m", "cos_psi", "sin_psi") + _MOTION_OBS + (
        "station_x_body_m", "station_y_body_m") + _FIN_OBS

    def __init__(self, n: int):
        super().__init__(n)
        self.station = np.zeros((n, 2))

    @property
    def upstream(self) -> float:
        """The heading into the current [rad]."""
        return math.atan2(-self.current[1], -self.current[0])

    def draw(self, rng, i):
        self.station[i] = _uniform_in(rng, (0.6, 0.35), (1.4, 0.65))
        r = self.start_radius * math.sqrt(rng.random())
        a = rng.uniform(-math.pi, math.pi)
        psi = self.upstream + rng.uniform(-math.pi / 6, math.pi / 6)
        return np.array([self.station[i, 0] + r * math.cos(a),
                         self.station[i, 1] + r * math.sin(a), float(wrap_angle(psi))])

    def observe(self, st):
        sb = _to_body(st.pose, self.station)
        return np.concatenate([st.pose[:, :2], np.cos(st.pose[:, 2:3]), np.sin(st.pose[:, 2:3]),
                               _motion_block(st), sb, _fin_block(st)], axis=1)

    def measure(self, st):
        return {"heading_error": wrap_angle(self.upstream - st.pose[:, 2]),
                "distance": np.hypot(*(self.station - st.pose[:, :2]).T)}

    def update(self, st):
        info = self.measure(st)
        return (-info["distance"] / self.distance_scale, np.zeros(self.n, dtype=bool), info)


#: task name -> class
TASKS = {t.name: t for t in (HeadingTask, WaypointTask, StationTask)}


def task_class(name: str) -> type[Task]:
    """The task class of a name (heading, waypoint, station); ParameterError otherwise."""
    try:
        return TASKS[name]
    except KeyError:
        raise ParameterError(f"task = {name!r} is invalid: valid tasks are "
                             f"{', '.join(TASKS)}") from None
