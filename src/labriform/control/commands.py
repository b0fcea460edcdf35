"""Per-fin gait commands, validated (DESIGN §7 item 6; issue 11, must show 4).

A command gives each fin a frequency [Hz] (the effective fin-beat frequency
``1 / (T_p + T_R)``, DESIGN §3 item 14), an amplitude gamma_A [rad], a P/R ratio [1] and a rest
flag. It is checked against the bounds table (:mod:`labriform.designspace.bounds`: ``freq``
in Hz, ``amplitude`` in deg, ``pr``) and, with ``ModelOptions.servo_rate_limit`` set, against
the rate limit in steady state (peak rate ``pi gamma_A / min(T_p, T_R)``, as
:class:`labriform.params.Gait`); a refusal is a :class:`~labriform.params.ParameterError`
naming the field (``frequency``, ``amplitude``, ``pr``, ``rest``), the fish and fin, the value in
the user's units (Hz, deg) and the valid range. NaN is refused everywhere, also where a fin
is told to rest (its frequency, amplitude and P/R are then not used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..designspace.bounds import bound
from ..params import Gait, ModelOptions, ParameterError

__all__ = ["FIN_NAMES", "Commands"]

FIN_NAMES = ("left", "right")


def _where(idx: np.ndarray, k: tuple[int, int]) -> str:
    fish, fin = k
    return f"(fish {int(idx[fish])}, {FIN_NAMES[fin]} fin)"


def _first_bad(ok: np.ndarray) -> tuple[int, int]:
    bad = np.argwhere(~ok)
    return int(bad[0, 0]), int(bad[0, 1])


@dataclass(frozen=True)
class Commands:
    """A validated command for ``k`` fish, per fin (column 0 the left fin, 1 the right).

    frequency [Hz], amplitude [rad], pr [1], rest (bool): ``(k, 2)`` arrays as given;
    ``T_p``, ``T_R`` [s]: the strokes' durations (:meth:`labriform.params.Gait.durations`).
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    pr: np.ndarray
    rest: np.ndarray
    T_p: np.ndarray
    T_R: np.ndarray

    @classmethod
    def of(cls, frequency, amplitude, pr=1.0, rest=False, *, k: int = 1,
           options: ModelOptions | None = None, index=None) -> Commands:
        """Validate a command for ``k`` fish (arrays broadcastable to ``(k, 2)``).

        ``index`` (the fish's indices in their simulation, for the messages) defaults to
        ``0..k-1``. Raises ParameterError (module notes).
        """
        idx = np.arange(k) if index is None else np.asarray(index).reshape(-1)
        arrs = {}
        for name, v in (("frequency", frequency), ("amplitude", amplitude), ("pr", pr)):
            try:
                a = np.asarray(v, dtype=float)
                a = np.broadcast_to(a, (k, 2))
            except (TypeError, ValueError):
                raise ParameterError(f"{name} = {v!r} is invalid: must be numbers broadcastable "
                                     f"to ({k}, 2) (fish, fin)") from None
            arrs[name] = np.array(a)
        try:
            r = np.asarray(rest)
            if (r.dtype != bool and not np.issubdtype(r.dtype, np.integer)
                    and not np.all(np.isin(r, (0.0, 1.0)))):
                raise ValueError
            r = np.array(np.broadcast_to(r.astype(bool), (k, 2)))
        except (TypeError, ValueError):
            raise ParameterError(f"rest = {rest!r} is invalid: must be booleans broadcastable "
                                 f"to ({k}, 2) (fish, fin)") from None
        f, a, p = arrs["frequency"], arrs["amplitude"], arrs["pr"]
        beat = ~r
        checks = (("frequency", "freq", f, 1.0, "Hz"),
                  ("amplitude", "amplitude", np.degrees(a), 1.0, "deg"),
                  ("pr", "pr", p, 1.0, ""))
        for name, key, vals, _, unit in checks:
            nan = np.isnan(vals)
            if nan.any():
                i = _first_bad(~nan)
                raise ParameterError(f"{name} = nan {_where(idx, i)} is invalid: must be a "
                                     f"number {bound(key).range_text()}")
            ok = bound(key).mask(vals) | ~beat
            if not ok.all():
                i = _first_bad(ok)
                shown = (f"{float(a[i])!r} rad ({vals[i]:.6g} deg)" if name == "amplitude"
                         else f"{float(vals[i])!r}" + (f" {unit}" if unit else ""))
                raise ParameterError(f"{name} = {shown} {_where(idx, i)} is invalid: must be "
                                     f"a number {bound(key).range_text()}")
        with np.errstate(all="ignore"):
            _, Tp, TR = Gait.durations(f, p)
        lim = None if options is None else options.servo_rate_limit
        if lim is not None:
            peak = Gait.peak_rate_of(a, Tp, TR)
            ok = ~ModelOptions.exceeds_rate_limit(peak, lim) | ~beat
            if not ok.all():
                i = _first_bad(ok)
                raise ParameterError(
                    f"frequency = {float(f[i])!r} Hz, amplitude = {math.degrees(a[i]):.6g} deg, pr = "
                    f"{float(p[i])!r} {_where(idx, i)} is infeasible: its peak servo rate "
                    f"{math.degrees(peak[i]):.6g} deg/s exceeds servo_rate_limit "
                    f"{math.degrees(lim):.6g} deg/s (must be <= the limit: lower the frequency, "
                    "amplitude or P/R)")
        return cls(f, a, p, r, Tp, TR)
