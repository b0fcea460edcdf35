"""Running the controllers: one episode recorded, a batch of seeds in one vector environment,
the heading controller's step response (the measured results of the README, issue 11 must
show 3). Needs the ``control`` extra (gymnasium) for the environments."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .actions import to_commands
from .batch import CONTROL_PERIOD_S, task_model
from .tasks import HeadingTask, wrap_angle

__all__ = ["Episode", "run_episode", "SeedResults", "run_seeds", "StepResponse",
           "heading_step_response", "make_env", "make_vector_env"]


def make_env(task: str, **kw):
    """The single environment of a task (``gym.make("labriform/<Task>-v0", **kw)``)."""
    import gymnasium as gym

    from . import envs  # noqa: F401  (registers the ids)
    return gym.make(f"labriform/{task.capitalize()}-v0", **kw)


def make_vector_env(task: str, num_envs: int, **kw):
    """The native vector environment of a task with ``num_envs`` fish."""
    import gymnasium as gym

    from . import envs  # noqa: F401
    return gym.make_vec(f"labriform/{task.capitalize()}-v0", num_envs=num_envs,
                        vectorization_mode="vector_entry_point", **kw)


@dataclass(frozen=True)
class Episode:
    """One episode, recorded step by step (m steps; arrays over steps, SI).

    ``t`` (m+1,) [s], ``pose`` (m+1, 3) X, Y [m], psi [rad], ``frequency``, ``amplitude``
    (m, 2) [Hz, rad] and ``rest`` (m, 2) as commanded (after the rate-limit cut),
    ``heading_error`` (m+1,) [rad], ``distance`` (m+1,) [m] (nan: Heading), ``reward`` (m,),
    ``energy_j`` servo work on both fins over the episode [J], ``path_length_m`` [m],
    ``success``, ``terminated``, ``left_tank``, ``waypoints_reached`` / ``waypoints_total``
    (0 outside Waypoint), ``targets``: the task's (waypoints (4, 2), station (2,), or target
    headings (5,)) and ``tank`` (length, width) [m]."""

    task: str
    seed: int | None
    t: np.ndarray
    pose: np.ndarray
    frequency: np.ndarray
    amplitude: np.ndarray
    rest: np.ndarray
    heading_error: np.ndarray
    distance: np.ndarray
    reward: np.ndarray
    energy_j: float
    path_length_m: float
    success: bool
    terminated: bool
    left_tank: bool
    waypoints_reached: int
    waypoints_total: int
    targets: np.ndarray
    tank: tuple[float, float]
    extras: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The CLI's JSON: task, success, time_s, waypoints_reached, waypoints_total,
        path_length_m, energy_j (plus, for Heading and Station, the error figures)."""
        out = {"task": self.task, "success": bool(self.success), "time_s": float(self.t[-1]),
               "waypoints_reached": int(self.waypoints_reached),
               "waypoints_total": int(self.waypoints_total),
               "path_length_m": float(self.path_length_m), "energy_j": float(self.energy_j)}
        if self.task == "heading":
            out["mean_abs_heading_error_deg"] = float(np.degrees(np.mean(
                np.abs(self.heading_error[1:]))))
        if self.task == "station":
            half = self.distance[len(self.distance) // 2:]
            out["max_distance_m"] = float(np.max(self.distance))
            out["distance_p95_second_half_m"] = float(np.percentile(half, 95))
        out["left_tank"] = bool(self.left_tank)
        return out

    def plot(self):
        """The episode's figure: track in the tank, heading and commands over time."""
        from ..plots import plot_episode
        return plot_episode(self)


def run_episode(env, controller, seed: int | None = None) -> Episode:
    """Run one episode of ``env`` (a single environment) under ``controller`` (obs -> action)."""
    obs, info = env.reset(seed=seed)
    base = env.unwrapped
    task = base.task
    if task.name == "waypoint":
        targets = task.waypoints[0].copy()
    elif task.name == "station":
        targets = task.station[0].copy()
    else:
        targets = task.targets[0].copy()
    t, pose = [info["t"]], [[info["x"], info["y"], info["psi"]]]
    err, dist = [info["heading_error"]], [info.get("distance", np.nan)]
    f, a, r, rew = [], [], [], []
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(controller(obs))
        t.append(info["t"])
        pose.append([info["x"], info["y"], info["psi"]])
        err.append(info["heading_error"])
        dist.append(info.get("distance", np.nan))
        f.append(info["frequency"])
        a.append(info["amplitude"])
        r.append(info["rest"])
        rew.append(reward)
    reached = int(info.get("waypoints_reached", 0))
    return Episode(task=task.name, seed=seed, t=np.array(t, float), pose=np.array(pose, float),
                   frequency=np.array(f), amplitude=np.array(a), rest=np.array(r, bool),
                   heading_error=np.array(err, float), distance=np.array(dist, float),
                   reward=np.array(rew, float), energy_j=float(info["energy"]),
                   path_length_m=float(info["path_length"]), success=bool(info["is_success"]),
                   terminated=bool(terminated), left_tank=bool(info["left_tank"]),
                   waypoints_reached=reached,
                   waypoints_total=getattr(task, "n_waypoints", 0) if task.name == "waypoint"
                   else 0, targets=targets, tank=(task.tank.length, task.tank.width))


@dataclass(frozen=True)
class SeedResults:
    """First episodes of seeds ``seed0 .. seed0 + n - 1`` run side by side (arrays (n,)):
    success, time_s [s] at the episode's end, waypoints_reached, energy_j [J], path_length_m
    [m], left_tank, max_distance_m / p95_distance_m [m] (the largest and the 95th percentile of
    the distance to the target over the second half of the episode: Station)."""

    seeds: np.ndarray
    success: np.ndarray
    time_s: np.ndarray
    waypoints_reached: np.ndarray
    energy_j: np.ndarray
    path_length_m: np.ndarray
    left_tank: np.ndarray
    max_distance_m: np.ndarray
    p95_distance_m: np.ndarray


def run_seeds(task: str, controller_for, seed0: int, n: int, **env_kw) -> SeedResults:
    """Run the first episode of seeds seed0 .. seed0 + n - 1 in ONE vector environment of n
    fish, ``controller_for(env)`` giving the controller (obs (n, d) -> actions (n, 4))."""
    env = make_vector_env(task, n, **env_kw)
    obs, info = env.reset(seed=seed0)
    ctrl = controller_for(env)
    done = np.zeros(n, dtype=bool)
    keys = ("t", "waypoints_reached", "energy", "path_length", "left_tank", "is_success")
    final = {k: np.zeros(n) for k in keys}
    dists: list[np.ndarray] = []
    while not done.all():
        obs, _, term, trunc, info = env.step(ctrl(obs))
        now = ~done
        for k in keys:
            if k in info:
                final[k][now] = info[k][now]
        if "distance" in info:
            dists.append(np.where(now, info["distance"], np.nan))
        done |= term | trunc
    env.close()
    D = np.array(dists) if dists else np.full((1, n), np.nan)
    p95, dmax = np.full(n, np.nan), np.full(n, np.nan)
    for i in range(n):   # each fish over the second half of its own episode
        d = D[np.isfinite(D[:, i]), i]
        if len(d):
            dmax[i] = d.max()
            p95[i] = np.percentile(d[len(d) // 2:], 95)
    return SeedResults(seeds=np.arange(seed0, seed0 + n), success=final["is_success"] > 0,
                       time_s=final["t"], waypoints_reached=final["waypoints_reached"].astype(int),
                       energy_j=final["energy"], path_length_m=final["path_length"],
                       left_tank=final["left_tank"] > 0, max_distance_m=dmax,
                       p95_distance_m=p95)


@dataclass(frozen=True)
class StepResponse:
    """A heading step's response: ``t`` [s] since the step, ``psi`` [rad] (unwrapped),
    ``step`` [rad]; ``overshoot`` (fraction of the step), ``settling_time_s`` (last time
    outside the +-``band`` fraction of the step; nan if it never settles), ``rise_time_s``
    (10 % to 90 %)."""

    t: np.ndarray
    psi: np.ndarray
    step: float
    band: float
    overshoot: float
    settling_time_s: float
    rise_time_s: float


def heading_step_response(controller, step_deg: float = 90.0, *, lead_s: float = 30.0,
                          duration_s: float = 120.0, band: float = 0.05, fish=None,
                          options=None) -> StepResponse:
    """The heading controller's response to a heading step of ``step_deg``: the fish swims
    straight (target 0) for ``lead_s`` [s] from rest, then the target steps to ``step_deg``;
    ``controller`` is a :class:`~.controllers.HeadingPD` (its :meth:`command` is used). The
    model is Heading-v0's (the paper's fish, 200 deg/s servo limit), the control period 0.5 s."""
    from . import Simulation
    fish, options = task_model(HeadingTask, fish, options)
    sim = Simulation(fish, n=1, options=options, control_period=CONTROL_PERIOD_S)
    sim.reset()
    step = math.radians(step_deg)
    n_lead = round(lead_s / CONTROL_PERIOD_S)
    n = n_lead + round(duration_s / CONTROL_PERIOD_S)
    psi_unwrapped, ts = [], []
    omega_mean = np.zeros(1)   # the environments' omega_mean_rad_s: the last step's turn / 0.5 s
    for k in range(n):
        target = step if k >= n_lead else 0.0
        pose = sim.pose
        e = wrap_angle(target - pose[:, 2])
        cmd = to_commands(np.atleast_2d(controller.command(e, omega_mean)), options)
        sim.command(cmd.frequency, cmd.amplitude, pr=1.0, rest=cmd.rest)
        sim.advance()
        omega_mean = (sim.pose[:, 2] - pose[:, 2]) / CONTROL_PERIOD_S
        if k + 1 >= n_lead:
            ts.append((k + 1 - n_lead) * CONTROL_PERIOD_S)
            psi_unwrapped.append(float(sim.pose[0, 2]))
    t = np.array(ts)
    psi = np.unwrap(np.array(psi_unwrapped))   # the fish starts at psi = 0: no offset
    y = psi / step
    over = max(0.0, float(y.max() - 1.0))
    outside = np.flatnonzero(np.abs(y - 1.0) > band)
    if len(outside) == 0:
        settle = 0.0
    elif outside[-1] == len(y) - 1:
        settle = math.nan
    else:
        settle = float(t[outside[-1] + 1])
    i10 = np.flatnonzero(y >= 0.1)
    i90 = np.flatnonzero(y >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if len(i10) and len(i90) else math.nan
    return StepResponse(t=t, psi=psi, step=step, band=band, overshoot=over,
                        settling_time_s=settle, rise_time_s=rise)
