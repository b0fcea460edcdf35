"""Body hydrodynamics and planar rigid-body dynamics (eqs 20–31).

Body-frame velocities ``(V_x, V_y)`` [m/s] and yaw rate ``omega`` [rad/s]; world pose
``(X, Y, psi)`` [m, m, rad].

:func:`drag_loads`, :func:`inertial_rates` and :func:`world_velocity` take plain floats; the
fast engine compiles them from this source (:mod:`labriform.engine.fast.jit`) and assembles
its momentum-form body equations (eqs 23–31) from them.

Ambient current (DESIGN §7 item 5): the hydrodynamic terms (drag, lift, yaw damping, the
added-mass terms of eqs 23-25) take the velocity relative to the water ``v_r = V - R(psi)^T U``
(:func:`current_in_body`); the derivation, and which mass multiplies which velocity, is in
:func:`current_transport`.
"""

from __future__ import annotations

import math

from .params import Body, Fluid

__all__ = ["body_loads", "drag_loads", "inertial_rates", "body_acceleration", "world_velocity",
           "kinetic_energy", "current_in_body", "current_transport"]


def body_loads(Vx: float, Vy: float, omega: float, body: Body, fluid: Fluid,
               crossflow: bool = False) -> tuple[float, float, float]:
    """Drag, lift and yaw damping on the body, as body-frame ``(f_x, f_y, tau_z)`` [N, N, N m].

    Eqs 20–22 resolved into the body frame by eqs 26–28 (without the fin terms)::

        F_D = 1/2 rho V^2 S_A C_D,   F_L = 1/2 rho V^2 S_A C_L beta,   M_D = -C_M omega^2 sgn(omega)
        f_x = -F_D cos(beta) + F_L sin(beta),   f_y = -F_D sin(beta) - F_L cos(beta)

    with ``beta = atan(V_y / V_x)`` in (-pi/2, pi/2) (DESIGN §3 item 10): the lift is normal to
    the velocity and opposes the lateral velocity. Notes: for ``V_x < 0`` (only in start-up
    transients or gaits with no net thrust) eqs 26–27 as printed would make drag *propel* the
    body; we multiply both body terms by ``sgn(V_x)``, which keeps the drag along ``-V`` and
    the lift opposing ``V_y`` — identical to the printed equations whenever ``V_x >= 0``.

    ``(V_x, V_y)`` is the velocity relative to the water (with an ambient current, ``v_r`` of
    :func:`current_in_body`; DESIGN §7 item 5); ``crossflow`` selects the ``body_lift =
    "crossflow"`` reading of eq 21 (see :func:`drag_loads`).
    """
    return drag_loads(Vx, Vy, omega, fluid.rho, body.S_A, body.C_D, body.C_L, body.C_M,
                      crossflow)


def drag_loads(Vx: float, Vy: float, omega: float, rho: float, S_A: float, C_D: float,
               C_L: float, C_M: float, crossflow: bool = False) -> tuple[float, float, float]:
    """:func:`body_loads` on plain floats: ``(f_x, f_y, M_D)`` [N, N, N m] (eqs 20–22, 26–28).

    ``rho`` [kg/m^3], ``S_A`` [m^2], ``C_D`` [1], ``C_L`` [1/rad], ``C_M`` [kg m^2]. With
    ``V_y = 0`` (every straight swim) ``beta = 0`` and the lift vanishes: ``f_x = -sgn(V_x)
    F_D``, ``f_y = 0`` (the trigonometry is skipped; the same numbers up to the sign of zero).

    ``crossflow`` (option ``body_lift = "crossflow"``, DESIGN §7 item 5): eq 21's ``C_L beta``
    becomes ``C_L sin(beta) cos(beta)``, equal to first order in beta and zero in pure
    cross-flow (``V_x = 0``, beta = +-pi/2, where the paper's lift is largest: a fish at rest in
    a 1 cm/s cross current would get ~12 mN along its heading). With ``beta = atan(V_y / V_x)``,
    ``sin(beta) cos(beta) = V_x V_y / V^2`` for either sign of ``V_x``, ``cos(beta) = |V_x| /
    V`` and ``sin(beta) = sgn(V_x) V_y / V`` (``V = |v| > 0`` here since ``V_y != 0``), so::

        f_x = -q C_D V_x / V + q C_L V_x V_y^2 / V^3,   f_y = -q C_D V_y / V - q C_L V_x^2 V_y / V^3

    with ``q = 1/2 rho V^2 S_A`` (computed as ``q / V = rho S_A V / 2``, ``V = hypot(V_x, V_y)``,
    so nothing underflows into a division by zero): no trigonometry (``V_x = 0`` gives
    exactly ``f_x = 0``, pure drag along ``-v``), and the drag still along ``-v`` for ``V_x < 0``
    (the ``sgn(V_x)`` resolution above). The paper's branch is unchanged, bit for bit.
    """
    V2 = Vx * Vx + Vy * Vy
    q = 0.5 * rho * V2 * S_A
    MD = -C_M * omega * abs(omega)
    sgn = -1.0 if Vx < 0.0 else 1.0
    if Vy == 0.0:
        return sgn * (-q * C_D), 0.0, MD
    if crossflow:
        # q / V^2 = rho S_A / 2; hypot never underflows to 0 for V_y != 0, and |V_y| / V <= 1
        k = 0.5 * rho * S_A
        V = math.hypot(Vx, Vy)
        cd = k * C_D * V
        cl = k * C_L * Vx * (Vy / V)
        return -cd * Vx + cl * Vy, -cd * Vy - cl * Vx, MD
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


def current_in_body(psi: float, Ux: float, Uy: float) -> tuple[float, float]:
    """The ambient current ``U`` (world frame) in the body frame, ``R(psi)^T U`` [m/s].

    DESIGN §7 item 5: the body's velocity relative to the water is ``v_r = V - R(psi)^T U``,
    with ``V`` the body-frame velocity over ground (eqs 29-31 rotate ``V`` by ``R(psi)``).
    """
    c = math.cos(psi)
    s = math.sin(psi)
    return Ux * c + Uy * s, -Ux * s + Uy * c


def current_transport(omega: float, Ubx: float, Uby: float) -> tuple[float, float]:
    """``d(R^T U)/dt = (omega U_by, -omega U_bx)`` [m/s^2]: the rate at which a constant world
    current turns in the body frame as the body yaws (``U_b = R(psi)^T U``,
    :func:`current_in_body`).

    Notes
    -----
    Fossen's relative-velocity formulation for a constant irrotational current (DESIGN §7 item
    5). Write eqs 23-25 as the rigid body's Newton-Euler equations at the centre of mass plus
    the water's added-mass (Kirchhoff) reaction on the *relative* velocity ``v_r = V - U_b``
    (``a_x, a_y, a_z`` the added masses of Table 1, ``m_b`` the body mass, ``F`` every other
    load, itself a function of ``v_r``)::

        m_b (dV_x/dt - omega V_y) = -(a_x dv_rx/dt - a_y omega v_ry) + F_x
        m_b (dV_y/dt + omega V_x) = -(a_y dv_ry/dt + a_x omega v_rx) + F_y

    Since ``dU_b/dt = (omega U_by, -omega U_bx)``, ``dV_x/dt - omega V_y = dv_rx/dt - omega
    v_ry`` and ``dV_y/dt + omega V_x = dv_ry/dt + omega v_rx``: the rigid body's terms are the
    same in ``V`` and in ``v_r``, so both combine into the paper's equations with the effective
    masses ``m_x = m_b + a_x``, ``m_y = m_b + a_y`` multiplying the RELATIVE velocity
    throughout::

        m_x dv_rx/dt = m_y v_ry omega + F_x(v_r),   m_y dv_ry/dt = -m_x v_rx omega + F_y(v_r),
        J_z domega/dt = tau

    (:func:`inertial_rates` on ``v_r``; eq 25 has no Munk moment, as printed). Over ground,
    ``dV/dt = dv_r/dt + dU_b/dt`` -- i.e. ``m_x dV_x/dt = m_b V_y omega + a_y v_ry omega + a_x
    U_by omega + F_x``: the body's own mass turns with the ground velocity, the added masses
    with the relative one, and the water's momentum ``a_x U_bx`` turns with the body. The
    kinematics (eqs 29-31) integrate the velocity over ground, ``R(psi) V = R(psi) v_r + U``.
    """
    return omega * Uby, -omega * Ubx


def kinetic_energy(Vx: float, Vy: float, omega: float, body: Body) -> float:
    """Body kinetic energy with added masses, ``1/2 (m_x V_x^2 + m_y V_y^2 + J_z omega^2)`` [J]."""
    return 0.5 * (body.m_x * Vx * Vx + body.m_y * Vy * Vy + body.J_z * omega * omega)
