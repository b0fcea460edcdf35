"""Body hydrodynamics and planar rigid-body dynamics (eqs 20–31).

Body-frame velocities ``(V_x, V_y)`` [m/s] and yaw rate ``omega`` [rad/s]; world pose
``(X, Y, psi)`` [m, m, rad].
"""

from __future__ import annotations

import math

from .params import Body, Fluid

__all__ = ["body_loads", "body_acceleration", "world_velocity", "kinetic_energy"]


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
    V2 = Vx * Vx + Vy * Vy
    q = 0.5 * fluid.rho * V2 * body.S_A
    if Vx == 0.0:
        beta = 0.0 if Vy == 0.0 else math.copysign(0.5 * math.pi, Vy)
    else:
        beta = math.atan(Vy / Vx)
    sgn = -1.0 if Vx < 0.0 else 1.0
    FD = q * body.C_D
    FL = q * body.C_L * beta
    cb, sb = math.cos(beta), math.sin(beta)
    fx = sgn * (-FD * cb + FL * sb)
    fy = sgn * (-FD * sb - FL * cb)
    MD = -body.C_M * omega * abs(omega)
    return fx, fy, MD


def body_acceleration(Vx: float, Vy: float, omega: float, fx: float, fy: float, tau: float,
                      body: Body) -> tuple[float, float, float]:
    """``(dV_x/dt, dV_y/dt, domega/dt)`` from eqs 23–25 [m/s^2, m/s^2, rad/s^2].

    ``fx, fy, tau`` are the total external loads of eqs 26–28 (fins + body hydrodynamics);
    the effective inertias include Table 1's added masses (DESIGN §3 item 9).
    """
    mx, my = body.m_x, body.m_y
    return ((my * Vy * omega + fx) / mx,
            (-mx * Vx * omega + fy) / my,
            tau / body.J_z)


def world_velocity(Vx: float, Vy: float, omega: float, psi: float) -> tuple[float, float, float]:
    """``(dX/dt, dY/dt, dpsi/dt)``, eqs 29–31."""
    c, s = math.cos(psi), math.sin(psi)
    return Vx * c - Vy * s, Vy * c + Vx * s, omega


def kinetic_energy(Vx: float, Vy: float, omega: float, body: Body) -> float:
    """Body kinetic energy with added masses, ``1/2 (m_x V_x^2 + m_y V_y^2 + J_z omega^2)`` [J]."""
    return 0.5 * (body.m_x * Vx * Vx + body.m_y * Vy * Vy + body.J_z * omega * omega)
