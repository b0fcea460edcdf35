"""Servo schedules under commands (DESIGN §7 item 6): half-strokes that change at reversals.

A commanded fin's servo angle is a chain of *pieces*, each a half-cosine (DESIGN §3 item 14)::

    gamma(t) = mid - amp cos(pi (t - t0 + ph) / T),        t0 <= t < t0 + dur,

so a half-stroke from ``g0`` to ``g1`` over ``T`` [s] is ``mid = (g0 + g1) / 2``,
``amp = (g1 - g0) / 2``, ``ph = 0``, ``dur = T``: the rate is zero at both ends and peaks at
``pi |g1 - g0| / (2 T)``. A steady stroke of a :class:`~labriform.params.Gait` is exactly
:func:`labriform.kinematics.stroke_servo`'s (power: ``90 deg -+ gamma_A`` over ``T_p``; recovery
back over ``T_R``). A half-stroke with gamma increasing is a power stroke (DESIGN §2; the reset
stopper resets Lambda at its start, DESIGN §3 item 6). A fin at rest is the piece
``mid = 90 deg, amp = 0`` of infinite duration.

The rules of DESIGN §7 item 6, as functions of a fin's *servo state* (a float vector, offsets
``SV_*`` below) so that the fast kernel (:mod:`labriform.engine.fast.stepping`, which compiles
this source through :mod:`labriform.engine.fast.jit`) and the reference twin
(:mod:`labriform.control.reference`) run the same rules:

* a command is *pending* until the fin's next stroke reversal (:func:`reversal`), whichever
  stroke it starts; the half-stroke that starts at the current extreme ends at the new extreme
  ``90 deg +- amplitude`` with the new half-period, so the servo never jumps;
* a fin told to rest finishes by sweeping to 90 deg over one half-stroke of the gait it was
  following (from the top extreme over ``T_R``, from the bottom over ``T_p``), then rests;
* a resting fin told to beat starts at once as at t = 0 (DESIGN §2: at 90 deg, rising, in the
  middle of a power stroke; :func:`wake`); a fin sweeping to rest starts so at the sweep's end;
* with a servo rate limit, a transition half-stroke whose peak rate exceeds it is lengthened
  to respect it (:func:`half_stroke`; the state counts them); the steady strokes of an
  accepted command never exceed it (the command is refused otherwise, in
  :mod:`labriform.control.commands`).

:class:`ServoSchedule` is a fin's piece list for the reference path: it stands in for a
``Gait`` in :func:`labriform.kinematics.servo_angle`, ``in_power_stroke`` and
``stroke_boundaries``, so ``engine.reference.simulate`` runs a command sequence unchanged.
All angles in rad, times in s.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

__all__ = ["IDLE", "N_SV", "POWER", "RECOVERY", "SV_NAMES", "Piece", "ServoSchedule",
           "half_stroke", "piece_end", "piece_servo", "rest_state", "reversal", "wake"]

HALF_PI = 0.5 * math.pi
# stroke codes, as labriform.kinematics (repeated here: kinematics imports this module)
POWER = 0     #: gamma rising
RECOVERY = 1  #: gamma falling
IDLE = 2      #: at rest at 90 deg

#: a fin's servo state, one float vector: the current piece (start t0 [s], duration dur [s],
#: mid, amp [rad], T [s], ph [s], kind POWER | RECOVERY | IDLE, end angle g1 [rad]); the gait
#: it follows (beat 1 | 0 = resting or sweeping to rest, amplitude A [rad], T_p, T_R [s]);
#: the pending command (pend 1 | 0, rest 1 | 0, A, T_p, T_R); the rate-limit record
#: (half-strokes lengthened, the time they added [s]; cumulative)
SV_NAMES = ("t0", "dur", "mid", "amp", "T", "ph", "kind", "g1",
            "beat", "A", "T_p", "T_R",
            "pend", "p_rest", "p_A", "p_T_p", "p_T_R",
            "n_lengthened", "extra_time")
(SV_T0, SV_DUR, SV_MID, SV_AMP, SV_T, SV_PH, SV_KIND, SV_G1, SV_BEAT, SV_A, SV_TP, SV_TR,
 SV_PEND, SV_PREST, SV_PA, SV_PTP, SV_PTR, SV_NLEN, SV_XTIME) = range(len(SV_NAMES))
N_SV = len(SV_NAMES)


def piece_servo(tau: float, mid: float, amp: float, T: float, ph: float
                ) -> tuple[float, float, float]:
    """``(gamma, gamma_dot, gamma_ddot)`` [rad, rad/s, rad/s^2] at ``tau`` [s] into a piece
    ``gamma = mid - amp cos(pi (tau + ph) / T)`` (module notes; DESIGN §3 item 14, §7 item 6)."""
    w = math.pi / T
    x = w * (tau + ph)
    c = math.cos(x)
    s = math.sin(x)
    return mid - amp * c, amp * w * s, amp * w * w * c


def half_stroke(g0: float, g1: float, T: float, limit: float) -> tuple[float, float, float]:
    """``(mid, amp, T_eff)`` of the half-stroke from ``g0`` to ``g1`` [rad] over ``T`` [s].

    Its peak rate is ``pi |g1 - g0| / (2 T)``; where that exceeds ``limit`` [rad/s] (> 0; 0 is
    no limit) the half-stroke is lengthened to ``T_eff = pi |g1 - g0| / (2 limit)`` (DESIGN §7
    item 6; the relative 1e-12 allowance of ``ModelOptions.exceeds_rate_limit``).
    """
    d = abs(g1 - g0)
    Te = T
    if limit > 0.0 and math.pi * d / (2.0 * T) > limit * (1.0 + 1e-12):
        Te = math.pi * d / (2.0 * limit)
    return 0.5 * (g0 + g1), 0.5 * (g1 - g0), Te


def _set_piece(s, t0: float, dur: float, mid: float, amp: float, T: float, ph: float,
               kind: float, g1: float) -> None:
    s[SV_T0] = t0
    s[SV_DUR] = dur
    s[SV_MID] = mid
    s[SV_AMP] = amp
    s[SV_T] = T
    s[SV_PH] = ph
    s[SV_KIND] = kind
    s[SV_G1] = g1


def rest_state(s, t: float) -> None:
    """The fin at rest at 90 deg from ``t`` [s] (an infinite ``IDLE`` piece), not beating."""
    _set_piece(s, t, math.inf, HALF_PI, 0.0, 1.0, 0.0, IDLE, HALF_PI)
    s[SV_BEAT] = 0.0


def _take_pending(s) -> None:
    """The pending command becomes the fin's gait (a rest command keeps the old durations:
    the sweep to rest takes one of its half-strokes)."""
    if s[SV_PEND] == 0.0:
        return
    s[SV_PEND] = 0.0
    if s[SV_PREST] != 0.0:
        s[SV_BEAT] = 0.0
        return
    s[SV_BEAT] = 1.0
    s[SV_A] = s[SV_PA]
    s[SV_TP] = s[SV_PTP]
    s[SV_TR] = s[SV_PTR]


def _start_beat(s, t: float) -> None:
    """The gait's first piece, as at t = 0 (DESIGN §2): from 90 deg rising, the second half of
    a power stroke (``gamma = 90 deg + A sin(pi tau / T_p)``)."""
    A = s[SV_A]
    Tp = s[SV_TP]
    _set_piece(s, t, 0.5 * Tp, HALF_PI, A, Tp, 0.5 * Tp, POWER, HALF_PI + A)


def wake(s, t: float) -> bool:
    """A resting fin with a pending beat command starts at ``t`` [s] (:func:`_start_beat`);
    a pending rest command of a resting fin is dropped. True if the fin started."""
    if s[SV_KIND] != IDLE or s[SV_PEND] == 0.0:
        return False
    _take_pending(s)
    if s[SV_BEAT] == 0.0:
        return False
    _start_beat(s, t)
    return True


def piece_end(s) -> float:
    """End time [s] of the current piece (``inf`` at rest)."""
    return s[SV_T0] + s[SV_DUR]


def reversal(s, limit: float) -> bool:
    """The fin's current piece ends (a stroke reversal, at :func:`piece_end`): the next piece.

    The pending command takes effect here (module notes). Returns True if the new piece is a
    restart (:func:`_start_beat`: the servo rate jumps there, the body takes the impulse of
    DESIGN §3 item 7). ``limit`` [rad/s]: the servo rate limit, 0 for none.
    """
    t = piece_end(s)
    g0 = s[SV_G1]
    if s[SV_BEAT] == 0.0:
        # the sweep to rest ended at 90 deg
        _take_pending(s)
        if s[SV_BEAT] != 0.0:
            _start_beat(s, t)
            return True
        rest_state(s, t)
        return False
    rising = s[SV_KIND] == POWER
    _take_pending(s)
    if s[SV_BEAT] == 0.0:
        g1 = HALF_PI
        T = s[SV_TR] if rising else s[SV_TP]
    elif rising:
        g1 = HALF_PI - s[SV_A]
        T = s[SV_TR]
    else:
        g1 = HALF_PI + s[SV_A]
        T = s[SV_TP]
    mid, amp, Te = half_stroke(g0, g1, T, limit)
    if Te > T:
        s[SV_NLEN] += 1.0
        s[SV_XTIME] += Te - T
    _set_piece(s, t, Te, mid, amp, Te, 0.0, POWER if g1 > g0 else RECOVERY, g1)
    return False


# ----------------------------------------------------------------------------------------------
# the reference path's schedule object

@dataclass(frozen=True)
class Piece:
    """One piece of a servo schedule (module notes): start ``t0`` and duration ``dur`` [s]
    (``inf`` for the last), ``mid``, ``amp`` [rad], ``T``, ``ph`` [s], ``kind``."""

    t0: float
    dur: float
    mid: float
    amp: float
    T: float
    ph: float
    kind: int

    @classmethod
    def of_state(cls, s, shift: float = 0.0) -> Piece:
        """The current piece of servo state ``s``, its start moved by ``-shift`` [s]."""
        return cls(float(s[SV_T0]) - shift, float(s[SV_DUR]), float(s[SV_MID]),
                   float(s[SV_AMP]), float(s[SV_T]), float(s[SV_PH]), int(s[SV_KIND]))


_KIND_NAMES = {POWER: "power", RECOVERY: "recovery", IDLE: "rest"}


class ServoSchedule:
    """A fin's servo trajectory as contiguous pieces (module notes), for the reference path.

    Stands in for a :class:`~labriform.params.Gait` in :mod:`labriform.kinematics`
    (``servo_angle``, ``in_power_stroke``, ``stroke_boundaries``) and in
    :class:`labriform.model.Model` (``peak_rate``, ``period``). Before the first piece's start
    the first piece is extended back, after the last piece's end the last is extended on.
    """

    def __init__(self, pieces):
        self.pieces = tuple(pieces)
        if not self.pieces:
            raise ValueError("a servo schedule needs at least one piece")
        self._t0 = [p.t0 for p in self.pieces]

    def _piece(self, t: float) -> Piece:
        # right-continuous: at a boundary the later piece holds (as Gait's phase)
        k = bisect.bisect_right(self._t0, t) - 1
        return self.pieces[max(k, 0)]

    def servo_angle(self, t: float) -> tuple[float, float, float]:
        """``(gamma, gamma_dot, gamma_ddot)`` at ``t`` [s] (:func:`piece_servo`)."""
        p = self._piece(t)
        return piece_servo(t - p.t0, p.mid, p.amp, p.T, p.ph)

    def in_power_stroke(self, t: float) -> bool:
        """True on a rising piece (DESIGN §2)."""
        return self._piece(t).kind == POWER

    def stroke_boundaries(self, t0: float, t1: float) -> list[tuple[float, str]]:
        """Piece starts in ``(t0, t1]`` as ``(time, "power" | "recovery" | "rest")``."""
        return [(p.t0, _KIND_NAMES[p.kind]) for p in self.pieces[1:] if t0 < p.t0 <= t1]

    @property
    def peak_rate(self) -> float:
        """Largest servo rate of the schedule [rad/s] (``pi |amp| / T`` per piece)."""
        return max(math.pi * abs(p.amp) / p.T for p in self.pieces)

    @property
    def period(self) -> float:
        """A beat period for the reference path's step bound: twice the shortest half-stroke
        [s] (1 s for a schedule at rest throughout)."""
        beats = [2.0 * p.T for p in self.pieces if p.kind != IDLE]
        return min(beats) if beats else 1.0
