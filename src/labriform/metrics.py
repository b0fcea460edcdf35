"""Performance metrics: steady speed, turning, efficiency (eqs 34–37), Strouhal number (eq 38).

Pure functions of floats (SI). The measurement window follows section 4.1 and DESIGN §3
item 15: N = 10 cycles starting at ``t1 = ceil(settle / T0) T0`` with ``settle = 30 s``.
"""

from __future__ import annotations

import math

__all__ = [
    "SETTLE_TIME",
    "N_CYCLES",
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
G = 9.80665  # m s^-2


def measurement_window(period: float, settle: float = SETTLE_TIME, n_cycles: int = N_CYCLES
                       ) -> tuple[float, float]:
    """``(t1, t2)`` [s]: ``t1 = ceil(settle / T0) T0``, ``t2 = t1 + N T0`` (DESIGN §3 item 15)."""
    k = math.ceil(settle / period - 1e-9)
    t1 = k * period
    return t1, t1 + n_cycles * period


def mean_speed(dX: float, dY: float, mean_heading: float, duration: float) -> float:
    """Signed mean speed [m/s]: displacement along the mean heading over ``duration``."""
    return (dX * math.cos(mean_heading) + dY * math.sin(mean_heading)) / duration


def strouhal(frequency: float, amplitude: float, span: float, speed: float) -> float:
    """Strouhal number, eq 38: ``St = f A / V`` with ``A = 2 S sin(gamma_A)``.

    frequency [Hz] (the effective fin-beat frequency), amplitude gamma_A [rad], span S [m],
    speed V_mean [m/s]. Infinite when the fish does not move forward.
    """
    if speed <= 0.0:
        return math.inf
    return frequency * 2.0 * span * math.sin(amplitude) / speed


def useful_work(speed: float, rho: float, S_A: float, C_D: float, period: float) -> float:
    """``W_b = 1/2 rho V_mean^3 S_A C_D T0`` [J], eqs 35–36 (0 for V_mean <= 0)."""
    if speed <= 0.0:
        return 0.0
    return 0.5 * rho * speed**3 * S_A * C_D * period


def mechanical_efficiency(speed: float, fin_work_per_cycle: float, rho: float, S_A: float,
                          C_D: float, period: float) -> float:
    """``eta = W_b / W_T``, eq 34, as a fraction.

    ``fin_work_per_cycle`` is W_T of eq 37 [J]: the positive part of the power the fins deliver
    to the water, integrated over one cycle and summed over both fins (DESIGN §3 item 11).
    """
    if fin_work_per_cycle <= 0.0:
        return 0.0
    return useful_work(speed, rho, S_A, C_D, period) / fin_work_per_cycle


def froude_efficiency(mean_thrust: float, speed: float, mean_power: float) -> float:
    """Froude-type efficiency ``T_mean V_mean / P_mean`` (fraction; 0 if not moving forward).

    ``mean_thrust`` [N] is the mean forward hydrodynamic force of the fins, ``mean_power`` [W]
    the mean (positive-part) power they deliver to the water, ``W_T / T0``.
    """
    if mean_power <= 0.0 or speed <= 0.0:
        return 0.0
    return mean_thrust * speed / mean_power


def cost_of_transport(mean_power: float, mass: float, speed: float) -> float:
    """Mechanical cost of transport ``P_mean / (m_b V_mean)`` [J kg^-1 m^-1] (inf if not moving)."""
    if speed <= 0.0:
        return math.inf
    return mean_power / (mass * speed)


def turning_radius(arc_length: float, heading_change: float) -> float:
    """Turning radius [m] = arc length / |heading change| (DESIGN §3 item 15)."""
    if heading_change == 0.0:
        return math.inf
    return arc_length / abs(heading_change)


def turning_period(heading_change: float, duration: float) -> float:
    """Turning period [s] = 2 pi / |mean yaw rate| (DESIGN §3 item 15)."""
    if heading_change == 0.0:
        return math.inf
    return 2.0 * math.pi * duration / abs(heading_change)
