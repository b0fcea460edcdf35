"""Events inside a step: stopper impacts, lift-off and the largest feathering angle.

An impact on a stop (Lambda = 0 moving down, or the optional upper stop) is located on the
step's cubic Hermite interpolant (:func:`hermite_cross`) and the step is redone up to it; a
held fin's lift-off (the net moment at the stop crossing ``HOLD_TOL``, the hold test of
:func:`labriform.joint.held`) is located by bisection (:func:`liftoff_time`). Local maxima of
Lambda are taken from the Hermite interpolant (:func:`hermite_max`).
"""

from __future__ import annotations

import math

from .jit import held, kernel
from .layout import N_BODY, T_YI
from .loads import stop_moment, store_fin_kin

__all__ = ["hermite", "hermite_cross", "hermite_max", "hermite_state", "liftoff_time"]


@kernel(_nrt=False)
def hermite(y0, d0, y1, d1, h, th):
    t2 = th * th
    t3 = t2 * th
    return ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + th) * h * d0 + (-2 * t3 + 3 * t2) * y1
            + (t3 - t2) * h * d1)


@kernel(_nrt=False)
def hermite_state(y0, d0, y1, d1, h, th):
    """The cubic Hermite interpolant at ``th`` (a fraction of the step ``h``) and its rate."""
    t2 = th * th
    y = hermite(y0, d0, y1, d1, h, th)
    dy = ((6 * t2 - 6 * th) * (y0 - y1) / h + (3 * t2 - 4 * th + 1) * d0
          + (3 * t2 - 2 * th) * d1)
    return y, dy


@kernel(_nrt=False)
def hermite_cross(y0, d0, y1, d1, h, level, sgn):
    """First theta in (0, 1] where the Hermite cubic passes ``level``.

    ``sgn = +1``: going below it (impact on the stopper); ``-1``: going above it (upper stop).
    The cubic is at or on the near side of ``level`` at 0 and past it at 1.
    """
    lo = 0.0
    hi = 1.0
    for k in range(1, 9):        # the first of possibly several crossings
        th = k / 8.0
        if sgn * (hermite(y0, d0, y1, d1, h, th) - level) < 0.0:
            hi = th
            lo = (k - 1) / 8.0
            break
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if sgn * (hermite(y0, d0, y1, d1, h, mid) - level) < 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


@kernel(_nrt=False)
def hermite_max(y0, d0, y1, d1, h):
    """Largest value of the Hermite cubic on [0, 1] where its slope turns from + to -."""
    # derivative (per unit theta): a th^2 + b th + c
    a = 6 * y0 + 3 * h * d0 - 6 * y1 + 3 * h * d1
    b = -6 * y0 - 4 * h * d0 + 6 * y1 - 2 * h * d1
    c = h * d0
    best = max(y0, y1)
    if a == 0.0:
        if b != 0.0:
            th = -c / b
            if 0.0 < th < 1.0:
                best = max(best, hermite(y0, d0, y1, d1, h, th))
        return best
    disc = b * b - 4 * a * c
    if disc < 0.0:
        return best
    sq = math.sqrt(disc)
    for th in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
        if 0.0 < th < 1.0:
            best = max(best, hermite(y0, d0, y1, d1, h, th))
    return best


@kernel(_nrt=False)
def liftoff_time(ctx, opts, prm, Q, strokes, tau, h, i, mode, Y0, Y1, fy0, fy1,
                  modes, coupled, tmp):
    """Fraction of the step at which held fin ``i``'s net moment crosses ``HOLD_TOL`` (bisection).

    The body state inside the step is interpolated linearly (it enters only in the relative
    flow); the other fins are frozen at the step start.
    """
    Yi = tmp[T_YI:T_YI + N_BODY]
    lo = 0.0
    hi = 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        for k in range(N_BODY):
            Yi[k] = (1.0 - mid) * Y0[k] + mid * Y1[k]
        store_fin_kin(prm, strokes, tau + mid * h, fy0, modes, int(ctx[0]), tmp)
        m = stop_moment(ctx, opts, prm, Q, strokes[i], tau + mid * h, i, mode, Yi,
                         coupled, tmp)
        if held(mode, m):
            lo = mid
        else:
            hi = mid
        if (hi - lo) * h < 1e-15:
            break
    return hi
