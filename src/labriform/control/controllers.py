"""Baseline controllers of the environments (numpy; no learning library).

Each controller maps a batch of observations (n, d) (or one, (d,)) to normalised actions
(n, 4) of the environments (:mod:`.actions`), reading only what the observation holds, so it
runs on a single environment and on a vector environment alike; its gains may be arrays (n,),
one per sub-environment (how ``examples/tune_gains.py`` tries a batch of gains in one vector
environment).

How the fish is steered: the paper's robot turns by beating one fin (section 4.4: the left fin
alone turns it to the right, about 6.6 deg/s at 1.27 Hz, 25 deg). :class:`FinMixer` turns a
turn command u in [-1, 1] (positive: turn left, psi increasing) and a thrust fraction s into
the two fins' amplitudes at one beat frequency: the inner fin's amplitude falls as u grows and
the fin rests at |u| = 1 (one-fin turning); both fins beat at the full amplitude at u = 0.
Amplitude rather than frequency carries the command because a command takes effect at the
fin's next stroke reversal (DESIGN §7 item 6): at a constant 1.5 Hz that is within 1/3 s.
The nominal gait, 1.5 Hz at 21 deg, is the fastest the paper's 200 deg/s servo allows (about
1.1 cm/s; 2 pi f gamma_A = 198 deg/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .actions import AMPLITUDE_RANGE_DEG, from_commands

__all__ = ["FinMixer", "HeadingPD", "WaypointFollower", "StationKeeper", "CONTROLLERS",
           "make_controller"]


def _cols(obs, names: tuple[str, ...], *wanted: str):
    o = np.asarray(obs, dtype=float)
    o2 = o.reshape(-1, o.shape[-1])
    return o.ndim == 1, [o2[:, names.index(w)] for w in wanted]


def _out(single: bool, a: np.ndarray) -> np.ndarray:
    a = a.astype(np.float32)
    return a[0] if single else a


@dataclass
class FinMixer:
    """Turn command u [-1, 1] and thrust fraction s [0, 1] -> actions (n, 4).

    Both fins beat at ``frequency_hz``; fin amplitude = s * amplitude * (1 -+ u) clipped to
    [0, amplitude] (left: 1 - u, right: 1 + u), and a fin whose amplitude falls under the
    action range's lower end (5 deg) rests."""

    frequency_hz: float | np.ndarray = 1.5
    amplitude_deg: float | np.ndarray = 21.0

    def actions(self, u, s=1.0) -> np.ndarray:
        u = np.clip(np.asarray(u, dtype=float), -1.0, 1.0)
        s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
        frac = np.stack([np.clip(1.0 - u, 0.0, 1.0), np.clip(1.0 + u, 0.0, 1.0)], axis=-1)
        amp = np.radians(np.asarray(self.amplitude_deg, dtype=float))[..., None] * frac \
            * s[..., None]
        rest = amp < math.radians(AMPLITUDE_RANGE_DEG[0])
        f = np.asarray(self.frequency_hz, dtype=float)[..., None]
        return from_commands(f, amp, rest)


@dataclass
class HeadingPD:
    """PD on the heading error e (target - psi) [rad]: u = kp e - kd omega, saturated.

    ``kp`` [1/rad], ``kd`` [s/rad] (floats or arrays (n,)). On ``labriform/Heading-v0`` it
    reads sin/cos of the error and omega from the observation; :meth:`command` serves the
    controllers built on it."""

    kp: float | np.ndarray = 2.0
    kd: float | np.ndarray = 5.0
    mixer: FinMixer = field(default_factory=FinMixer)
    obs_names: tuple[str, ...] = ()

    def command(self, e, omega, s=1.0) -> np.ndarray:
        """Actions (n, 4) for heading errors e [rad] and yaw rates omega [rad/s] (n,)."""
        u = np.asarray(self.kp) * e - np.asarray(self.kd) * omega
        return self.mixer.actions(u, s)

    def __call__(self, obs) -> np.ndarray:
        single, (se, ce, om) = _cols(obs, self.obs_names, "sin_heading_error",
                                     "cos_heading_error", "omega_mean_rad_s")
        return _out(single, self.command(np.arctan2(se, ce), om))


@dataclass
class WaypointFollower:
    """Steers for the current waypoint with :class:`HeadingPD` on the bearing error.

    The error's rate is the line of sight's rate minus omega (the target moves across the
    fish's view as it swims: a damping term on omega alone fights the turn that pursuit needs;
    with the mean yaw rate over the step as omega the difference is small); the line of
    sight's rate
    ``(t_y V_x - t_x V_y) / d^2`` [rad/s] comes from the observation (target (t_x, t_y) at
    distance d in the body frame, velocity over ground), clipped to the fish's turning rate.
    A waypoint inside the fish's tightest turning circle (radius ``turn_radius`` [m], about
    the one-fin turning radius, 7.3 cm at 1.5 Hz, 21 deg) cannot be reached by turning toward
    it: then the follower swims straight on until the waypoint falls outside the circle."""

    heading: HeadingPD = field(default_factory=HeadingPD)
    turn_radius: float | np.ndarray = 0.09
    max_los_rate: float = 0.2   # rad/s, about twice the one-fin turning rate
    obs_names: tuple[str, ...] = ()

    def __call__(self, obs) -> np.ndarray:
        single, (tx, ty, vx, vy, om) = _cols(obs, self.obs_names, "target_x_body_m",
                                             "target_y_body_m", "v_x_m_s", "v_y_m_s",
                                             "omega_mean_rad_s")
        e = np.arctan2(ty, tx)
        d2 = np.maximum(tx * tx + ty * ty, 1e-6)
        los_rate = np.clip((ty * vx - tx * vy) / d2, -self.max_los_rate, self.max_los_rate)
        # the turning circle on the waypoint's side has its centre at (0, +-R) in the body
        # frame: the waypoint is inside it when |t - (0, sign R)| < R
        R = np.asarray(self.turn_radius, dtype=float)
        inside = np.hypot(tx, np.abs(ty) - R) < R
        e = np.where(inside, 0.0, e)
        los_rate = np.where(inside, 0.0, los_rate)
        return _out(single, self.heading.command(e, om - los_rate))


@dataclass
class StationKeeper:
    """Holds a station against a current from ``upstream`` [rad] (the heading into it).

    The heading aims upstream, bent toward the station by ``k_lateral`` [rad/m] times its
    cross-stream offset (at most 45 deg); the thrust fraction is ``s0`` plus ``k_along``
    [1/m] times the station's upstream offset, minus ``k_speed`` [s/m] times the fish's
    upstream velocity over ground, in [0, 1]."""

    heading: HeadingPD = field(default_factory=HeadingPD)
    upstream: float = 0.0
    s0: float | np.ndarray = 0.9
    k_along: float | np.ndarray = 40.0
    k_speed: float | np.ndarray = 20.0
    k_lateral: float | np.ndarray = 20.0
    obs_names: tuple[str, ...] = ()

    def __call__(self, obs) -> np.ndarray:
        single, (c, s, vx, vy, om, sx, sy) = _cols(
            obs, self.obs_names, "cos_psi", "sin_psi", "v_x_m_s", "v_y_m_s", "omega_mean_rad_s",
            "station_x_body_m", "station_y_body_m")
        # station offset and ground velocity in the world frame, then along / across the
        # current (axis a points upstream, b 90 deg to its left)
        wx, wy = c * sx - s * sy, s * sx + c * sy
        gx, gy = c * vx - s * vy, s * vx + c * vy
        ca, sa = math.cos(self.upstream), math.sin(self.upstream)
        along, across = ca * wx + sa * wy, -sa * wx + ca * wy
        v_along = ca * gx + sa * gy
        bend = np.clip(np.asarray(self.k_lateral) * across, -math.pi / 4, math.pi / 4)
        psi = np.arctan2(s, c)
        e = np.mod(self.upstream + bend - psi + math.pi, 2 * math.pi) - math.pi
        thrust = (np.asarray(self.s0) + np.asarray(self.k_along) * along
                  - np.asarray(self.k_speed) * v_along)
        return _out(single, self.heading.command(e, om, np.clip(thrust, 0.0, 1.0)))


#: task -> the baseline controller's class
CONTROLLERS = {"heading": HeadingPD, "waypoint": WaypointFollower, "station": StationKeeper}


def make_controller(env, **gains):
    """The baseline (PD) controller of an environment (single or vector; unwrapped or not),
    with ``gains`` overriding its defaults (``kp``, ``kd`` go to the heading loop)."""
    base = env.unwrapped
    task = base.task
    names = tuple(base.obs_names)
    hkw = {k: gains.pop(k) for k in ("kp", "kd") if k in gains}
    heading = HeadingPD(obs_names=names, **hkw)
    if task.name == "heading":
        return heading
    if task.name == "waypoint":
        return WaypointFollower(heading=heading, obs_names=names, **gains)
    return StationKeeper(heading=heading, upstream=task.upstream, obs_names=names, **gains)
