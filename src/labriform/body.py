"""Body hydrodynamics and planar rigid-body dynamics (eqs 20–31).

Body-frame velocities ``(V_x, V_y)`` [m/s] and yaw rate ``omega`` [rad/s]; world pose
``(X, Y, psi)`` [m, m, rad].

:func:`drag_loads`, :func:`inertial_rates` and :func:`world_velocity` take plain floats; the
fast engine compiles them from this source (:mod:`labriform.engine.fast.jit`) and assembles
its momentum-form body equations (eqs 23–31) from them.
"""

from __future__ import annotations

import math

from .params import Body, Fluid

__all__ = ["body_loads", "drag_loads", "inertial_rates", "body_acceleration", "world_velocity",
           "kinetic_energy"]


def body_loads(Vx: float, Vy: float, omega: float, body: Body, fluid: Fluid
               ) -> tuple[float, float, float]:
    """Drag, lift and yaw damping on the body, as body-frame ``(f_x, f_y, tau_z)`` [N, N, N m].

    Eqs 20–22 resolved into the body frame by eqs 26–28 (without the fin terms)::

        F_D = 1/2 rho V^2 S_A C_D,   F_L = 1/2 rho V^2 S_A C_L beta,   M_D = -C_M omega^2 sgn(omega)
        f_x = -F_D cos(beta) + F_L sin(beta),   f_y = -F_D sin(beta) - F_L cos(beta)

    with ``beta = atan(V_y / V_x)`` in (-pi/2, pi/2) (DESIGN §3 item 10): the lift is normal to
    the velocity and opposes the lateral velocity. Notes: for ``V_x < 0`` (only in start-up
    transients or gaits with no net thrust) eqs 26–27 as printed would make drag *propel* the
    body; we multiply both body terms by ``sgn(V_x)``, which keeps the drag along ``-V`` and
    the lift opposing ``V_y`` — identical to the printed equations whenever ``V_x >= 0``.
    """
    return drag_loads(Vx, Vy, omega, fluid.rho, body.S_A, body.C_D, body.C_L, body.C_M)


def drag_loads(Vx: float, Vy: float, omega: float, rho: float, S_A: float, C_D: float,
               C_L: float, C_M: float) -> tuple[float, float, float]:
    """:func:`body_loads` on plain floats: ``(f_x, f_y, M_D)`` [N, N, N m] (eqs 20–22, 26–28).

    ``rho`` [kg/m^3], ``S_A`` [m^2], ``C_D`` [1], ``C_L`` [1/rad], ``C_M`` [kg m^2]. With
    ``V_y = 0`` (every straight swim) ``beta = 0`` and the lift vanishes: ``f_x = -sgn(V_x)
    F_D``, ``f_y = 0`` (the trigonometry is skipped; the same numbers up to the sign of zero).
    """
    V2 = Vx * Vx + Vy * Vy
    q = 0.5 * rho * V2 * S_A
    MD = -C_M * omega * abs(omega)
    sgn = -1.0 if Vx < 0.0 else 1.0
    if Vy == 0.0:
        return sgn * (-q * C_D), 0.0, MD
    if Vx == 0.0:
        beta = math.copysign(0.5 * math.pi, Vy)
    else:
        beta = math.atan(Vy / Vx)
    FD = q * C_D
    FL = q * C_L * beta
    cb = math.cos(beta)
    sb = math.sin(beta)
    return sgn * (-FD * cb + FL * sb), sgn * (-FD * sb - FL * cb), MD


def inertial_rates(Vx: float, Vy: float, omega: float, fx: float, fy: float, tau: float,
                   m_x: float, m_y: float) -> tuple[float, float, float]:
    """Right-hand sides of eqs 23–25 before division by the inertias [N, N, N m]:
    ``(m_y V_y omega + f_x, -m_x V_x omega + f_y, tau)``.

    These are the rates of the body's momenta ``(m_x V_x, m_y V_y, J_z omega)``; ``m_x, m_y``
    [kg] include the added masses (DESIGN §3 item 9). The fast engine adds the fins' momenta
    to them (its momentum form) and passes the fins' hydrodynamic loads alone as ``f``.
    """
    return m_y * Vy * omega + fx, -m_x * Vx * omega + fy, tau


def body_acceleration(Vx: float, Vy: float, omega: float, fx: float, fy: float, tau: float,
                      body: Body) -> tuple[float, float, float]:
    """``(dV_x/dt, dV_y/dt, domega/dt)`` from eqs 23–25 [m/s^2, m/s^2, rad/s^2].

    ``fx, fy, tau`` are the total external loads of eqs 26–28 (fins + body hydrodynamics);
    the effective inertias include Table 1's added masses (DESIGN §3 item 9).
    """
    mx, my = body.m_x, body.m_y
    dPx, dPy, dH = inertial_rates(Vx, Vy, omega, fx, fy, tau, mx, my)
    return dPx / mx, dPy / my, dH / body.J_z


def world_velocity(Vx: float, Vy: float, omega: float, psi: float) -> tuple[float, float, float]:
    """``(dX/dt, dY/dt, dpsi/dt)`` [m/s, m/s, rad/s], eqs 29–31 (plain floats)."""
    if psi == 0.0:
        c, s = 1.0, 0.0          # cos(0), sin(0) exactly, without the calls
    else:
        c = math.cos(psi)
        s = math.sin(psi)
    return Vx * c - Vy * s, Vy * c + Vx * s, omega


def kinetic_energy(Vx: float, Vy: float, omega: float, body: Body) -> float:
    """Body kinetic energy with added masses, ``1/2 (m_x V_x^2 + m_y V_y^2 + J_z omega^2)`` [J]."""
    return 0.5 * (body.m_x * Vx * Vx + body.m_y * Vy * Vy + body.J_z * omega * omega)
