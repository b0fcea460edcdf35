"""Servo kinematics and the fin frames.

All angles in rad, times in s. The servo angle gamma of the *left* fin is measured from the
body's x axis ``i`` toward ``j``; the power stroke is gamma increasing (DESIGN §2). The right fin
is the mirror image and is handled by the model by mirroring (see :mod:`labriform.model`).

Servo trajectory (DESIGN §3 item 14): each stroke is a half-cosine sweep between
``90 deg - gamma_A`` and ``90 deg + gamma_A``; the power stroke lasts ``T_p`` and the recovery
``T_R = (P/R) T_p``. With ``P/R = 1`` this is exactly eq 32, ``gamma = gamma_A sin(w t) + 90 deg``.
Time 0 is the middle of a power stroke (gamma = 90 deg, rising), so power strokes start at
``t = k T0 - T_p / 2`` and recovery strokes at ``t = k T0 + T_p / 2``.

The scalar functions here (:func:`stroke_servo`, :func:`fin_frame`, :func:`frame_derivatives`,
:func:`velocity_coefficients`, :func:`point_position`, :func:`point_velocity`,
:func:`fin_centre`) take and return plain floats (:func:`point_position` and
:func:`point_velocity` broadcast over numpy arrays too); the fast engine compiles them from
this source (:mod:`labriform.engine.fast.jit`), so the physics is written once. Eq 12 keeps
three orders of summation (:func:`point_velocity`, :func:`velocity_coefficients`,
:func:`fin_centre`), because each path's numbers are pinned bitwise; a twin test holds them
equal.
"""

from __future__ import annotations

import math

import numpy as np

from .params import Gait
from .servo import ServoSchedule

__all__ = [
    "POWER",
    "RECOVERY",
    "IDLE",
    "stroke_servo",
    "fin_frame",
    "frame_derivatives",
    "velocity_coefficients",
    "point_position",
    "point_velocity",
    "fin_centre",
    "servo_angle",
    "phase",
    "in_power_stroke",
    "stroke_boundaries",
    "frames",
    "fin_point_kinematics",
]

HALF_PI = 0.5 * math.pi

# stroke codes of :func:`stroke_servo` (integers, so compiled kernels can use them)
POWER = 0  #: power stroke: gamma rises from 90 deg - gamma_A to 90 deg + gamma_A
RECOVERY = 1  #: recovery stroke: gamma falls back
IDLE = 2  #: a fin resting at 90 deg (the idle fin of the turning experiment)


def stroke_servo(stroke: int, tau: float, A: float, T_p: float, T_R: float
                 ) -> tuple[float, float, float]:
    """``(gamma, gamma_dot, gamma_ddot)`` at time ``tau`` [s] into a stroke (DESIGN §3 item 14).

    Half-cosine sweeps: the power stroke (``stroke = POWER``, duration ``T_p`` [s]) takes gamma
    from ``90 deg - A`` to ``90 deg + A``, the recovery (``RECOVERY``, ``T_R`` [s]) back;
    ``IDLE`` rests at 90 deg. With ``T_p = T_R`` this is eq 32. Amplitude ``A`` [rad]; returns
    rad, rad/s, rad/s^2.
    """
    if stroke == POWER:
        w = math.pi / T_p
        c = math.cos(w * tau)
        s = math.sin(w * tau)
        return HALF_PI - A * c, A * w * s, A * w * w * c
    if stroke == RECOVERY:
        w = math.pi / T_R
        c = math.cos(w * tau)
        s = math.sin(w * tau)
        return HALF_PI + A * c, -A * w * s, -A * w * w * c
    return HALF_PI, 0.0, 0.0


def fin_frame(cg: float, sg: float, cL: float, sL: float):
    """Components of the fin unit vectors, eqs 8–10 (left fin), from the cosines and sines of
    gamma and Lambda: ``(m_x, m_y, n_x, n_y, n_z, p_x, p_y, p_z)`` (``m_z = 0``).

    See :func:`frames` for the conventions (DESIGN §3 item 5).
    """
    return cg, sg, sg * cL, -cg * cL, -sL, -sg * sL, cg * sL, -cL


def frame_derivatives(cg: float, sg: float, cL: float, sL: float):
    """``(dm/dgamma)_{x,y}, (dp/dgamma)_{x,y}, (dp/dLambda)_{x,y,z}`` of eqs 8–10 (left fin).

    ``dm/dgamma = (-sin g, cos g, 0)``, ``dp/dgamma = (-cos g sin L, -sin g sin L, 0)`` and
    ``dp/dLambda = -n = (-sin g cos L, cos g cos L, sin L)`` (DESIGN §3 items 4, 5).
    """
    return -sg, cg, -cg * sL, -sg * sL, -sg * cL, cg * cL, sL


def velocity_coefficients(cg: float, sg: float, cL: float, sL: float, gdot: float, Ldot: float):
    """Eq 12 (with DESIGN §3 item 4) as ``v(s, c) = (l1 + s) A + c B`` [m/s]: ``(A_x, A_y,
    B_x, B_y, B_z)``.

    The point ``r = (l1 + s) m + c p`` moves with ``v = (l1 + s) gdot dm/dgamma + c (gdot
    dp/dgamma + Ldot dp/dLambda)``: ``A = gdot dm/dgamma`` [rad/s], ``B = gdot dp/dgamma + Ldot
    dp/dLambda`` [rad/s]; ``v_z = + c Ldot sin(Lambda)`` (item 4: the paper prints minus). In
    the relative flow the kernels pass ``gdot + omega`` for ``gdot`` (the yaw rate turns the
    fin with the body) and add the body point's velocity. ``gdot, Ldot`` [rad/s].
    """
    mgx, mgy, pgx, pgy, plx, ply, plz = frame_derivatives(cg, sg, cL, sL)
    return gdot * mgx, gdot * mgy, gdot * pgx + Ldot * plx, gdot * pgy + Ldot * ply, Ldot * plz


def point_position(R, c, cg: float, sg: float, cL: float, sL: float):
    """``r = R m + c p`` [m] of the fin point at ``R = l1 + s`` and chord ``c`` [m] (fig 5,
    eqs 8–10): ``(r_x, r_y, r_z)`` relative to the servo base, body frame."""
    return R * cg - c * sg * sL, R * sg + c * cg * sL, -c * cL


def point_velocity(R, c, cg: float, sg: float, cL: float, sL: float, gdot: float, Ldot: float):
    """Eq 12 (with DESIGN §3 item 4) written out: ``(v_x, v_y, v_z)`` [m/s] of the fin point at
    ``R = l1 + s``, chord ``c`` [m] (floats or arrays), body held fixed; ``gdot, Ldot`` [rad/s].

    The blade-element form of :func:`labriform.hydro.fin_loads`. The same velocity as
    ``R A + c B`` of :func:`velocity_coefficients` and as :func:`fin_centre` at the fin centre,
    each summed in its own order (each path's numbers are pinned by the regression corpus, and
    the reference path's adaptive steps amplify a change of round-off):
    ``tests/core/test_physics_twins.py`` holds the three equal.
    """
    vx = -R * gdot * sg - c * gdot * cg * sL - c * Ldot * sg * cL
    vy = R * gdot * cg - c * gdot * sg * sL + c * Ldot * cg * cL
    return vx, vy, c * Ldot * sL


def fin_centre(cg: float, sg: float, gdot: float, cL: float, sL: float, Ldot: float, l1: float,
               S: float, C: float) -> tuple[float, float, float, float]:
    """Planar velocity and position ``(v_cx, v_cy, r_cx, r_cy)`` [m/s, m] of the fin centre.

    The centre ``s = S/2, c = C/2`` (arm ``l1``, span ``S``, chord ``C`` [m]) carries the fin's
    momentum ``m_p v_c`` (DESIGN §3 item 7). Eq 12 at that point in the fast engine's order of
    terms; see :func:`point_velocity` for its twins.
    ``gdot, Ldot`` [rad/s].
    """
    Rc = l1 + 0.5 * S
    cc = 0.5 * C
    vcx = -Rc * gdot * sg + cc * (-gdot * cg * sL - Ldot * sg * cL)
    vcy = Rc * gdot * cg + cc * (-gdot * sg * sL + Ldot * cg * cL)
    rcx, rcy, _ = point_position(Rc, cc, cg, sg, cL, sL)
    return vcx, vcy, rcx, rcy


def phase(t: float, gait: Gait) -> float:
    """Time since the start of the current power stroke, in ``[0, T0)`` [s]."""
    T0 = gait.period
    return (t + 0.5 * gait.T_p) % T0


def in_power_stroke(t: float, gait: Gait | None) -> bool:
    """True while the servo sweeps the fin backward (gamma increasing). A resting fin never is."""
    if gait is None:
        return False
    if isinstance(gait, ServoSchedule):   # a commanded fin (DESIGN §7 item 6)
        return gait.in_power_stroke(t)
    return phase(t, gait) < gait.T_p


def servo_angle(t: float, gait: Gait | None) -> tuple[float, float, float]:
    """Servo angle, rate and acceleration ``(gamma, gamma_dot, gamma_ddot)`` at time t.

    Eq 32 for ``P/R = 1``; half-cosine strokes otherwise (DESIGN §3 item 14). ``gait=None``
    is a fin resting at 90 deg (the idle fin of the turning experiment, section 4.2); a
    :class:`labriform.servo.ServoSchedule` is a commanded fin (DESIGN §7 item 6).

    Returns rad, rad/s, rad/s^2.
    """
    if gait is None:
        return HALF_PI, 0.0, 0.0
    if isinstance(gait, ServoSchedule):   # a commanded fin (DESIGN §7 item 6)
        return gait.servo_angle(t)
    T_p, T_R = gait.T_p, gait.T_R
    tau = phase(t, gait)
    if tau < T_p:
        return stroke_servo(POWER, tau, gait.amplitude, T_p, T_R)
    return stroke_servo(RECOVERY, tau - T_p, gait.amplitude, T_p, T_R)


def stroke_boundaries(gait: Gait | None, t0: float, t1: float) -> list[tuple[float, str]]:
    """Stroke changes in ``(t0, t1]`` as ``(time, "power" | "recovery")``, in time order."""
    if gait is None:
        return []
    if isinstance(gait, ServoSchedule):   # a commanded fin: its piece starts
        return gait.stroke_boundaries(t0, t1)
    T0 = gait.period
    out = []
    k0 = math.floor(t0 / T0) - 1
    k = k0
    while True:
        tp = k * T0 - 0.5 * gait.T_p  # power starts
        tr = k * T0 + 0.5 * gait.T_p  # recovery starts
        if tp > t1 and tr > t1:
            break
        if t0 < tp <= t1:
            out.append((tp, "power"))
        if t0 < tr <= t1:
            out.append((tr, "recovery"))
        k += 1
    out.sort()
    return out


def frames(gamma: float, Lam: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fin unit vectors ``(m, n, p)`` in the body frame, eqs 8–10 (left fin).

    ``m`` is the span axis, ``p`` points from the feathering axis toward the fin's free edge
    (``-k`` when Lambda = 0) and ``n`` is the fin normal; ``(m, n, p)`` is right-handed and
    ``dp/dLambda = -n``: Lambda is a right-hand rotation about ``+m`` (DESIGN §3 item 5).
    At Lambda = 0 these are eqs 1–3 up to a rotation by pi about ``m`` (``n, p -> -n, -p``),
    which changes no force.
    """
    mx, my, nx, ny, nz, px, py, pz = fin_frame(math.cos(gamma), math.sin(gamma), math.cos(Lam),
                                               math.sin(Lam))
    return np.array([mx, my, 0.0]), np.array([nx, ny, nz]), np.array([px, py, pz])


def fin_point_kinematics(s, c, gamma: float, gdot: float, Lam: float, Ldot: float,
                         l1: float, gddot: float = 0.0, Lddot: float = 0.0):
    """Position, velocity and acceleration of the fin point ``(s, c)`` relative to the servo base.

    The point is ``r = (l1 + s) m + c p`` (fig 5). Its velocity is eq 12 with the z component
    corrected (DESIGN §3 item 4): differentiating ``c p`` with p of eq 10 gives
    ``v_z = + c Lambda_dot sin(Lambda)``, not minus. The acceleration (needed for the fin's
    inertial load, eq 14) is the time derivative of that velocity.

    Parameters
    ----------
    s, c : float or ndarray
        Span and chord coordinates [m] (broadcast together).
    gamma, gdot, gddot : float
        Servo angle [rad], rate [rad/s], acceleration [rad/s^2].
    Lam, Ldot, Lddot : float
        Feathering angle [rad], rate [rad/s], acceleration [rad/s^2].
    l1 : float
        Servo arm length [m].

    Returns
    -------
    r, v, a : ndarray, shape ``broadcast(s, c).shape + (3,)``
        Body-frame position [m], velocity [m/s], acceleration [m/s^2] (body held fixed).
    """
    s = np.asarray(s, dtype=float)
    c = np.asarray(c, dtype=float)
    R = (l1 + s)[..., None]
    c = c[..., None]
    cg, sg = math.cos(gamma), math.sin(gamma)
    cL, sL = math.cos(Lam), math.sin(Lam)
    m = np.array([cg, sg, 0.0])
    mgx, mgy, pgx, pgy, plx, ply, plz = frame_derivatives(cg, sg, cL, sL)
    m_g = np.array([mgx, mgy, 0.0])                # dm/dgamma
    p_g = np.array([pgx, pgy, 0.0])                # dp/dgamma
    p_L = np.array([plx, ply, plz])                # dp/dLambda = -n
    p_gg = np.array([sg * sL, -cg * sL, 0.0])
    p_gL = np.array([-cg * cL, -sg * cL, 0.0])
    p_LL = np.array([sg * sL, -cg * sL, cL])
    _, _, _, _, _, px, py, pz = fin_frame(cg, sg, cL, sL)
    p = np.array([px, py, pz])
    r = R * m + c * p
    Ax, Ay, Bx, By, Bz = velocity_coefficients(cg, sg, cL, sL, gdot, Ldot)   # eq 12
    v = R * np.array([Ax, Ay, 0.0]) + c * np.array([Bx, By, Bz])
    a = (R * (gddot * m_g - gdot * gdot * m)
         + c * (gddot * p_g + gdot * gdot * p_gg + 2.0 * gdot * Ldot * p_gL
                + Lddot * p_L + Ldot * Ldot * p_LL))
    return r, v, a
