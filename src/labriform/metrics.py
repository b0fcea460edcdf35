"""Performance metrics: steady speed, turning, efficiency (eqs 34–37), Strouhal number (eq 38).

Pure functions (SI) of floats or numpy arrays (elementwise; the fast engine calls them on a
whole batch). The measurement window follows section 4.1 and DESIGN §3 item 15: N = 10 cycles
starting at ``t1 = ceil(settle / T0) T0`` with ``settle = 30 s``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = [
    "SETTLE_TIME",
    "N_CYCLES",
    "settle_cycles",
    "measurement_window",
    "mean_speed",
    "strouhal",
    "useful_work",
    "mechanical_efficiency",
    "froude_efficiency",
    "cost_of_transport",
    "turning_radius",
    "turning_period",
]

SETTLE_TIME = 30.0  # s — "approximately 30 s after the robot initiated swimming", section 4.1
N_CYCLES = 10  # cycles averaged, section 6 ("for example, N = 10")


def _out(x):
    """A float for scalar inputs, the array otherwise."""
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


def _quiet(fn):
    """Silence numpy's floating-point warnings inside ``fn``.

    The undefined branches (no forward motion, no heading change) are selected away by
    :func:`_where`, so the divide-by-zero warnings raised while computing them are noise. A new
    ``errstate`` per call, since one shared instance is not safe to nest.
    """
    @functools.wraps(fn)
    def quiet(*args, **kwargs):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return fn(*args, **kwargs)
    return quiet


def _where(cond, a, b):
    with np.errstate(all="ignore"):
        return _out(np.where(cond, a, b))


def settle_cycles(period, settle: float = SETTLE_TIME):
    """Whole cycles before the window, ``ceil(settle / T0)`` (DESIGN §3 item 15)."""
    return _out(np.ceil(np.asarray(settle, dtype=float) / np.asarray(period, dtype=float) - 1e-9))


def measurement_window(period: float, settle: float = SETTLE_TIME, n_cycles: int = N_CYCLES
                       ) -> tuple[float, float]:
    """``(t1, t2)`` [s]: ``t1 = ceil(settle / T0) T0``, ``t2 = t1 + N T0`` (DESIGN §3 item 15)."""
    t1 = settle_cycles(period, settle) * period
    return t1, t1 + n_cycles * period


def mean_speed(dX: float, dY: float, mean_heading: float, duration: float) -> float:
    """Signed mean speed [m/s]: displacement along the mean heading over ``duration``."""
    return (dX * math.cos(mean_heading) + dY * math.sin(mean_heading)) / duration


@_quiet
def strouhal(frequency: float, amplitude: float, span: float, speed: float) -> float:
    """Strouhal number, eq 38: ``St = f A / V`` with ``A = 2 S sin(gamma_A)``.

    frequency [Hz] (the effective fin-beat frequency), amplitude gamma_A [rad], span S [m],
    speed V_mean [m/s]. Undefined (NaN) when the fish does not move forward.
    """
    return _where(np.asarray(speed) > 0.0,
                  frequency * 2.0 * span * np.sin(amplitude) / np.asarray(speed, dtype=float), np.nan)


@_quiet
def useful_work(speed: float, rho: float, S_A: float, C_D: float, period: float) -> float:
    """``W_b = 1/2 rho V_mean^3 S_A C_D T0`` [J], eqs 35–36 (0 for V_mean <= 0)."""
    return _where(np.asarray(speed) > 0.0,
                  0.5 * rho * np.asarray(speed, dtype=float) ** 3 * S_A * C_D * period, 0.0)


@_quiet
def mechanical_efficiency(speed: float, fin_work_per_cycle: float, rho: float, S_A: float,
                          C_D: float, period: float) -> float:
    """``eta = W_b / W_T``, eq 34, as a fraction.

    ``fin_work_per_cycle`` is W_T of eq 37 [J]: the positive part of the power the fins deliver
    to the water, integrated over one cycle and summed over both fins (DESIGN §3 item 11).
    """
    W_T = np.asarray(fin_work_per_cycle, dtype=float)
    return _where(W_T > 0.0, useful_work(speed, rho, S_A, C_D, period) / W_T, 0.0)


@_quiet
def froude_efficiency(mean_thrust: float, speed: float, mean_power: float) -> float:
    """Froude-type efficiency ``T_mean V_mean / P_mean`` (fraction; 0 if not moving forward).

    ``mean_thrust`` [N] is the mean forward hydrodynamic force of the fins, ``mean_power`` [W]
    the mean (positive-part) power they deliver to the water, ``W_T / T0``.
    """
    P, V = np.asarray(mean_power, dtype=float), np.asarray(speed, dtype=float)
    return _where((P > 0.0) & (V > 0.0), mean_thrust * V / P, 0.0)


@_quiet
def cost_of_transport(mean_power: float, mass: float, speed: float) -> float:
    """Mechanical cost of transport ``P_mean / (m_b V_mean)`` [J kg^-1 m^-1] (NaN if not moving
    forward: undefined, never inf)."""
    V = np.asarray(speed, dtype=float)
    return _where(V > 0.0, mean_power / (mass * V), np.nan)


@_quiet
def turning_radius(arc_length: float, heading_change: float) -> float:
    """Turning radius [m] = arc length / |heading change| (DESIGN §3 item 15); NaN (undefined)
    without a heading change."""
    d = np.abs(np.asarray(heading_change, dtype=float))
    return _where(d > 0.0, arc_length / d, np.nan)


@_quiet
def turning_period(heading_change: float, duration: float) -> float:
    """Turning period [s] = 2 pi / |mean yaw rate| (DESIGN §3 item 15); NaN (undefined) without
    a heading change."""
    d = np.abs(np.asarray(heading_change, dtype=float))
    return _where(d > 0.0, 2.0 * math.pi * duration / d, np.nan)
