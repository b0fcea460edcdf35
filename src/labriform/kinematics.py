"""Servo kinematics and the fin frames.

All angles in rad, times in s. The servo angle gamma of the *left* fin is measured from the
body's x axis ``i`` toward ``j``; the power stroke is gamma increasing (DESIGN §2). The right fin
is the mirror image and is handled by the model by mirroring (see :mod:`labriform.model`).

Servo trajectory (DESIGN §3 item 14): each stroke is a half-cosine sweep between
``90 deg - gamma_A`` and ``90 deg + gamma_A``; the power stroke lasts ``T_p`` and the recovery
``T_R = (P/R) T_p``. With ``P/R = 1`` this is exactly eq 32, ``gamma = gamma_A sin(w t) + 90 deg``.
Time 0 is the middle of a power stroke (gamma = 90 deg, rising), so power strokes start at
``t = k T0 - T_p / 2`` and recovery strokes at ``t = k T0 + T_p / 2``.
"""

from __future__ import annotations

import math

import numpy as np

from .params import Gait

__all__ = [
    "servo_angle",
    "phase",
    "in_power_stroke",
    "stroke_boundaries",
    "frames",
    "fin_point_kinematics",
]

HALF_PI = 0.5 * math.pi


def phase(t: float, gait: Gait) -> float:
    """Time since the start of the current power stroke, in ``[0, T0)`` [s]."""
    T0 = gait.period
    return (t + 0.5 * gait.T_p) % T0


def in_power_stroke(t: float, gait: Gait | None) -> bool:
    """True while the servo sweeps the fin backward (gamma increasing). A resting fin never is."""
    if gait is None:
        return False
    return phase(t, gait) < gait.T_p


def servo_angle(t: float, gait: Gait | None) -> tuple[float, float, float]:
    """Servo angle, rate and acceleration ``(gamma, gamma_dot, gamma_ddot)`` at time t.

    Eq 32 for ``P/R = 1``; half-cosine strokes otherwise (DESIGN §3 item 14). ``gait=None``
    is a fin resting at 90 deg (the idle fin of the turning experiment, section 4.2).

    Returns rad, rad/s, rad/s^2.
    """
    if gait is None:
        return HALF_PI, 0.0, 0.0
    A = gait.amplitude
    T_p, T_R = gait.T_p, gait.T_R
    tau = phase(t, gait)
    if tau < T_p:
        w = math.pi / T_p
        c, s = math.cos(w * tau), math.sin(w * tau)
        return HALF_PI - A * c, A * w * s, A * w * w * c
    w = math.pi / T_R
    tau -= T_p
    c, s = math.cos(w * tau), math.sin(w * tau)
    return HALF_PI + A * c, -A * w * s, -A * w * w * c


def stroke_boundaries(gait: Gait | None, t0: float, t1: float) -> list[tuple[float, str]]:
    """Stroke changes in ``(t0, t1]`` as ``(time, "power" | "recovery")``, in time order."""
    if gait is None:
        return []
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
    cg, sg = math.cos(gamma), math.sin(gamma)
    cL, sL = math.cos(Lam), math.sin(Lam)
    m = np.array([cg, sg, 0.0])
    n = np.array([sg * cL, -cg * cL, -sL])
    p = np.array([-sg * sL, cg * sL, -cL])
    return m, n, p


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
    m_g = np.array([-sg, cg, 0.0])                 # dm/dgamma
    p = np.array([-sg * sL, cg * sL, -cL])
    p_g = np.array([-cg * sL, -sg * sL, 0.0])      # dp/dgamma
    p_L = np.array([-sg * cL, cg * cL, sL])        # dp/dLambda = -n
    p_gg = np.array([sg * sL, -cg * sL, 0.0])
    p_gL = np.array([-cg * cL, -sg * cL, 0.0])
    p_LL = np.array([sg * sL, -cg * sL, cL])
    r = R * m + c * p
    v = R * (gdot * m_g) + c * (gdot * p_g + Ldot * p_L)
    a = (R * (gddot * m_g - gdot * gdot * m)
         + c * (gddot * p_g + gdot * gdot * p_gg + 2.0 * gdot * Ldot * p_gL
                + Lddot * p_L + Ldot * Ldot * p_LL))
    return r, v, a
