"""The environments' action: four numbers in [-1, 1] -> per-fin commands of the servo (numpy).

An action is ``[freq_left, amp_left, freq_right, amp_right]``, each normalised to [-1, 1]
(column 0 of the Simulation's commands is the left fin, 1 the right fin). After clipping to
[-1, 1] (like any Box action), each value maps linearly onto the servo's range:

- frequency (the effective fin-beat frequency 1/(T_p + T_R), DESIGN §3 item 14):
  :data:`FREQ_RANGE_HZ` = 0.2 .. 2.5 Hz (the paper's robot beats 0.5-3 Hz, section 4; the
  bounds table ``labriform.designspace.bounds`` allows 0.05-20 Hz);
- amplitude gamma_A: :data:`AMPLITUDE_RANGE_DEG` = 5 .. 40 deg (the paper runs 25 deg; the
  bounds table allows 0.5-85 deg).

A frequency or an amplitude at its lower end (-1 after clipping) means the fin rests (it
sweeps back to 90 deg over one half-stroke and stays there, DESIGN §7 item 6). P/R is 1 (eq 32,
the fastest a rate-limited servo can beat at a given amplitude).

The servo rate limit (the paper's Traxxas 2065: 200 deg/s, section 4.3) caps the steady peak
rate pi gamma_A / min(T_p, T_R) = 2 pi f gamma_A at P/R = 1 (``Gait.peak_rate_of``): a pair
(f, gamma_A) beyond it is cut to the feasible set by keeping the frequency and lowering the
amplitude to ``limit / (2 pi f)`` (at 2.5 Hz: 12.7 deg, still inside the range), and the
environment says so in ``info["amplitude_cut"]``. Transition half-strokes that the servo
cannot make at the new half-period are lengthened by the Simulation (``info["lengthened"]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import ModelOptions, ParameterError

__all__ = ["FREQ_RANGE_HZ", "AMPLITUDE_RANGE_DEG", "ACTION_SIZE", "PR", "FinCommands",
           "check_actions", "to_commands", "from_commands"]

#: the servo's frequency range the action maps onto [Hz]
FREQ_RANGE_HZ = (0.2, 2.5)
#: the servo's amplitude range the action maps onto [deg]
AMPLITUDE_RANGE_DEG = (5.0, 40.0)
#: numbers in one action: frequency and amplitude of the left fin, then of the right fin
ACTION_SIZE = 4
#: power/recovery stroke speed ratio of every command (eq 32)
PR = 1.0



@dataclass(frozen=True)
class FinCommands:
    """Per-fin commands of ``k`` fish, each array (k, 2) (column 0 left fin, 1 right fin).

    frequency [Hz], amplitude [rad] (after the rate-limit cut), rest (bool), amplitude_cut (bool:
    the pair exceeded the servo rate limit in steady state and its amplitude was lowered),
    clipped (bool (k,): some action value lay outside [-1, 1] and was clipped)."""

    frequency: np.ndarray
    amplitude: np.ndarray
    rest: np.ndarray
    amplitude_cut: np.ndarray
    clipped: np.ndarray


def check_actions(action, k: int, *, single: bool) -> np.ndarray:
    """``action`` as a float64 array (k, 4); ParameterError naming ``action`` if its shape is
    wrong or a value is not finite (a finite value outside [-1, 1] is accepted: it is clipped).
    ``single``: the action of one environment, shape (4,); else (k, 4) for k environments."""
    want = (ACTION_SIZE,) if single else (k, ACTION_SIZE)
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"action = {action!r:.60} is invalid: must be an array of shape "
                             f"{want} of finite numbers in [-1, 1]") from None
    if a.shape != want:
        raise ParameterError(f"action has shape {a.shape}, must be {want}: [freq_left, "
                             "amp_left, freq_right, amp_right] in [-1, 1]"
                             + ("" if single else " per environment"))
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a.reshape(-1, ACTION_SIZE)))[0]
        where = f"action[{bad[1]}]" if single else f"action[{bad[0]}, {bad[1]}]"
        raise ParameterError(f"{where} = {float(a.reshape(-1, ACTION_SIZE)[tuple(bad)])!r} is "
                             "invalid: must be a finite number (values outside [-1, 1] are "
                             "clipped)")
    return a.reshape(k, ACTION_SIZE)


def _map(x, lo, hi):
    return lo + 0.5 * (x + 1.0) * (hi - lo)


def to_commands(action: np.ndarray, options: ModelOptions) -> FinCommands:
    """Normalised actions (k, 4) (checked by :func:`check_actions`) -> :class:`FinCommands`.

    A value at -1 after clipping rests the fin; a resting fin is commanded the range's lower
    end (valid values, never used). Under ``options.servo_rate_limit`` [rad/s] an infeasible
    (frequency, amplitude) pair keeps its frequency and takes the largest feasible amplitude.
    """
    clipped_mask = (action < -1.0) | (action > 1.0)
    x = np.clip(action, -1.0, 1.0).reshape(-1, 2, 2)      # (k, fin, [freq, amp])
    f = _map(x[:, :, 0], *FREQ_RANGE_HZ)
    amp = np.radians(_map(x[:, :, 1], *AMPLITUDE_RANGE_DEG))
    rest = (x[:, :, 0] <= -1.0) | (x[:, :, 1] <= -1.0)
    cut = np.zeros_like(rest)
    if options.servo_rate_limit is not None:
        # steady peak rate at P/R = 1: pi gamma_A / (T0 / 2) = 2 pi f gamma_A (Gait.peak_rate_of)
        peak = 2.0 * math.pi * f * amp
        cut = ModelOptions.exceeds_rate_limit(peak, options.servo_rate_limit) & ~rest
        amp = np.where(cut, options.servo_rate_limit / (2.0 * math.pi * f), amp)
    f = np.where(rest, FREQ_RANGE_HZ[0], f)
    amp = np.where(rest, math.radians(AMPLITUDE_RANGE_DEG[0]), amp)
    return FinCommands(f, amp, rest, cut, clipped_mask.any(axis=1))


def from_commands(frequency, amplitude, rest=False) -> np.ndarray:
    """The normalised action (k, 4) that commands ``frequency`` [Hz] and ``amplitude`` [rad]
    per fin (arrays broadcastable to (k, 2); scalars give one action (4,)), or rest where
    ``rest``: the inverse of
    :func:`to_commands` (values outside the ranges come out outside [-1, 1] and get clipped).
    What the controllers use to speak the environments' language."""
    shape = np.broadcast_shapes(np.shape(frequency), np.shape(amplitude), np.shape(rest), (2,))
    f, a, r = (np.broadcast_to(np.asarray(v, dtype=d), shape) for v, d in
               ((frequency, float), (amplitude, float), (rest, bool)))
    lo, hi = FREQ_RANGE_HZ
    xf = 2.0 * (f - lo) / (hi - lo) - 1.0
    lo, hi = AMPLITUDE_RANGE_DEG
    xa = 2.0 * (np.degrees(a) - lo) / (hi - lo) - 1.0
    xf = np.where(r, -1.0, xf)
    out = np.stack([xf, xa], axis=-1)                      # (k, fin, [freq, amp])
    return out.reshape(*out.shape[:-2], ACTION_SIZE)
