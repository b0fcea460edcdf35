"""Blade-element hydrodynamic loads on one (left) pectoral fin.

Power stroke: eqs 4–7; recovery stroke: eqs 11–13; moment about the feathering axis: eq 15.
One formula covers both strokes: eq 11 over 2-D elements ``dc ds``. When the fin sits on its
stopper (Lambda = Lambda_dot = 0) in the anchored flow, every element moves along ``n``, the
angle of attack is 90 deg and eq 11 integrated over the chord is eq 4 with ``|v|^2``
(DESIGN §3 item 1); :func:`locked_loads` gives that case in closed form.

Readings of the paper (DESIGN §3):

* item 1 — eq 4's ``|v_p|`` is ``|v|^2``: ``dF = -1/2 rho C_n |v| v C ds``;
* item 2 — ``C_n = C_n_max |sin(alpha)|`` with ``tan(alpha) = (v.n)/(v.m)`` as printed
  (option ``aoa``: ``"signed"`` keeps the sign of sin(alpha), ``alpha = atan2(v.n', v.m)`` with
  the stroke's own normal ``n'``, eq 2's in the power stroke and eq 9's in the recovery, so that
  C_n < 0 where the water strikes the fin's rear face; ``"3d"`` uses ``|v.n| / |v|``);
* item 3 — the element area is ``dc ds``;
* item 5 — the feathering moment is ``m . int c p x dF``.

Units: SI. Vectors are in the body frame (x forward, y left, z up).

:func:`gauss_node`, :func:`gauss_weight`, :func:`span_moments_of` and :func:`locked_terms` take
plain floats (the first two broadcast over arrays); the fast engine compiles them from this
source (:mod:`labriform.engine.fast.jit`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .kinematics import fin_frame, point_position, point_velocity
from .params import Fin, Fluid

__all__ = ["Quadrature", "quadrature", "gauss_node", "gauss_weight", "FinLoads", "fin_loads",
           "locked_loads", "locked_terms", "span_moments", "span_moments_of"]


@dataclass(frozen=True)
class Quadrature:
    """Gauss–Legendre nodes and weights on the fin rectangle ``[0, S] x [0, C]``.

    ``s, c`` have shape ``(n_span, n_chord)``; ``w`` are the area weights [m^2] summing to S C.
    """

    s: np.ndarray
    c: np.ndarray
    w: np.ndarray


def gauss_node(x, L: float):
    """A Gauss–Legendre node ``x`` on ``[-1, 1]`` mapped onto ``[0, L]`` [m]: ``L (x + 1) / 2``."""
    return 0.5 * L * (x + 1.0)


def gauss_weight(w, L: float):
    """A Gauss–Legendre weight on ``[-1, 1]`` scaled to ``[0, L]`` [m]: ``L w / 2``."""
    return 0.5 * L * w


@lru_cache(maxsize=64)
def quadrature(S: float, C: float, n_span: int, n_chord: int) -> Quadrature:
    """Tensor Gauss–Legendre rule with ``n_span x n_chord`` points on ``[0, S] x [0, C]``."""
    xs, ws = np.polynomial.legendre.leggauss(n_span)
    xc, wc = np.polynomial.legendre.leggauss(n_chord)
    s = gauss_node(xs, S)
    c = gauss_node(xc, C)
    w = np.outer(gauss_weight(ws, S), gauss_weight(wc, C))
    ss, cc = np.meshgrid(s, c, indexing="ij")
    for a in (ss, cc, w):
        a.setflags(write=False)
    return Quadrature(ss, cc, w)


@dataclass(frozen=True)
class FinLoads:
    """Hydrodynamic loads on one fin, broken into the terms the model uses.

    Attributes
    ----------
    force : ndarray (3,)
        ``F_hp``, total hydrodynamic force on the fin [N] (eqs 7, 13).
    feather_moment : float
        ``m . M_hp``, hydrodynamic moment about the feathering axis [N m] (eq 15, item 5).
    water_power : float
        Power the fin delivers to the water, ``-int dF . v`` [W] (the integrand of eq 37 with
        DESIGN §3 item 11's sign).
    servo_power : float
        Power the servo delivers against the water, ``gamma_dot * tau_servo`` with
        ``tau_servo = -k . int r x dF`` about the servo axis [W].
    moment_cm : float
        ``k . int (r_A0 + r) x dF``, z moment of the hydrodynamic force about the body's centre
        of mass with the true lever arms [N m] (option ``body_moment="full"``).
    """

    force: np.ndarray
    feather_moment: float
    water_power: float
    servo_power: float
    moment_cm: float


def _sin_alpha(vn, vm, vabs, aoa: str, stroke_sign: float):
    """|sin(alpha)| (or signed) per DESIGN §3 item 2; 0 where the element does not move."""
    if aoa == "3d":
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(vabs > 0.0, np.abs(vn) / np.where(vabs > 0, vabs, 1.0), 0.0)
        return out
    h = np.hypot(vn, vm)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(h > 0.0, vn / np.where(h > 0, h, 1.0), 0.0)
    if aoa == "paper":
        return np.abs(ratio)
    # signed: sin(alpha) = v.n' / |v_mn| with the stroke's own normal n' = stroke_sign * n, i.e.
    # alpha = atan2(v.n', v.m): of the two branches of eq 11's tan(alpha) the one continuous in
    # the element velocity. (The atan branch flips C_n wherever v.m changes sign — at every
    # gamma = 90 deg in the relative flow — which makes the loads discontinuous in the state.)
    return stroke_sign * ratio


def fin_loads(gamma: float, gdot: float, Lam: float, Ldot: float, fin: Fin, fluid: Fluid,
              quad: Quadrature, *, aoa: str = "paper", stroke_sign: float = 1.0,
              base_velocity: tuple[float, float] = (0.0, 0.0), yaw_rate: float = 0.0,
              c_p: float = 0.0) -> FinLoads:
    """Blade-element loads on the left fin (eqs 11–13, 15; eqs 4–7 as the Lambda = 0 case).

    Parameters
    ----------
    gamma, gdot : float
        Servo angle [rad] and rate [rad/s].
    Lam, Ldot : float
        Feathering angle [rad] and rate [rad/s].
    fin, fluid : Fin, Fluid
        Geometry and water.
    quad : Quadrature
        Quadrature over the fin (see :func:`quadrature`).
    aoa : {"paper", "signed", "3d"}
        Angle-of-attack reading (DESIGN §3 item 2).
    stroke_sign : float
        +1 in the recovery stroke, -1 in the power stroke; used only by ``aoa="signed"``.
    base_velocity, yaw_rate : float
        Body velocity ``(V_x, V_y)`` [m/s] and yaw rate [rad/s] for ``flow="relative"``; zero
        (default) is the anchored-body assumption of section 3.1.
    c_p : float
        Distance from the centre of mass to the servo base [m] (lever arm; relative flow).

    Returns
    -------
    FinLoads
    """
    cg, sg = math.cos(gamma), math.sin(gamma)
    cL, sL = math.cos(Lam), math.sin(Lam)
    s, c, w = quad.s, quad.c, quad.w
    R = fin.l1 + s
    # element position relative to the servo base, r = (l1 + s) m + c p (fig 5, eqs 8-10);
    # only its x, y components enter the z moments and the relative flow
    rx, ry, _ = point_position(R, c, cg, sg, cL, sL)
    # eq 12, with v_z = + c Ldot sin(Lambda) (DESIGN §3 item 4)
    vx, vy, vz = point_velocity(R, c, cg, sg, cL, sL, gdot, Ldot)
    if base_velocity[0] != 0.0 or base_velocity[1] != 0.0 or yaw_rate != 0.0:
        # flow="relative": add the velocity of the body point, V + omega k x (c_p j + r)
        vx = vx + base_velocity[0] - yaw_rate * (c_p + ry)
        vy = vy + base_velocity[1] + yaw_rate * rx
    mx, my, nx, ny, nz, _, _, _ = fin_frame(cg, sg, cL, sL)  # eqs 8-10
    n = (nx, ny, nz)
    vn = vx * nx + vy * ny + vz * nz
    vm = vx * mx + vy * my
    vabs = np.sqrt(vx * vx + vy * vy + vz * vz)
    Cn = fin.C_n_max * _sin_alpha(vn, vm, vabs, aoa, stroke_sign)
    # eq 11: dF = -1/2 C_n rho |v|^2 e_v dc ds = -1/2 C_n rho |v| v dA
    k = -0.5 * fluid.rho * Cn * vabs * w
    dFx, dFy, dFz = k * vx, k * vy, k * vz
    F = np.array([dFx.sum(), dFy.sum(), dFz.sum()])
    # eq 15 with DESIGN item 5: m . (c p x dF) = c dF . (m x p) = -c dF . n
    feather = -float(np.sum(c * (dFx * n[0] + dFy * n[1] + dFz * n[2])))
    water = -float(np.sum(dFx * vx + dFy * vy + dFz * vz))
    torque_z = float(np.sum(rx * dFy - ry * dFx))  # k . int r x dF about the servo axis
    servo = -gdot * torque_z
    moment_cm = torque_z - c_p * float(F[0])  # k . int (c_p j + r) x dF
    return FinLoads(F, feather, water, servo, moment_cm)


def span_moments(fin: Fin) -> tuple[float, float, float]:
    """``(Q2, Q3, Q4)``: ``int_0^S (l1 + s)^k ds`` for k = 2, 3, 4 [m^3, m^4, m^5]."""
    a, b = fin.l1, fin.l1 + fin.S
    return (b**3 - a**3) / 3.0, (b**4 - a**4) / 4.0, (b**5 - a**5) / 5.0


def span_moments_of(l1: float, S: float) -> tuple[float, float]:
    """``(Q2, Q3)`` of :func:`span_moments` from plain floats (arm ``l1``, span ``S`` [m]),
    with products for the powers (the fast engine's form; ``**`` is the reference's, and the
    two differ in round-off only -- ``tests/core/test_physics_twins.py``)."""
    a = l1
    b = a + S
    return (b * b * b - a * a * a) / 3.0, (b * b * b * b - a * a * a * a) / 4.0


def locked_terms(cg: float, sg: float, gdot: float, rho: float, C_n_max: float, C: float,
                 Q2: float, Q3: float, c_p: float) -> tuple[float, float, float, float, float]:
    """Closed-form loads of a fin held on its stopper in the anchored flow (eqs 4–7), as floats.

    ``(F_x, F_y, m.M_hp, P_water, moment_cm)`` [N, N, N m, W, N m] for servo angle cosine and
    sine ``cg, sg``, rate ``gdot`` [rad/s], water density ``rho`` [kg/m^3], ``C_n_max`` [1],
    chord ``C`` [m], span moments ``Q2, Q3`` [m^3, m^4] (:func:`span_moments`) and lever arm
    ``c_p`` [m]; see :func:`locked_loads` for the formulas. (``F_z = 0``; the servo power
    equals the water power here.)
    """
    k = 0.5 * rho * C_n_max * C * gdot * abs(gdot)
    Fx = k * Q2 * sg
    torque_z = -k * Q3
    return Fx, -k * Q2 * cg, -0.5 * C * k * Q2, -gdot * torque_z, torque_z - c_p * Fx


def locked_loads(gamma: float, gdot: float, fin: Fin, fluid: Fluid, c_p: float = 0.0) -> FinLoads:
    """Closed-form loads of a fin held on its stopper in the anchored flow (eqs 4–7).

    With Lambda = Lambda_dot = 0 the element velocity is ``v = (l1 + s) gdot dm/dgamma``,
    normal to the fin, so alpha = 90 deg and ``C_n = C_n_max``. With DESIGN §3 item 1,
    ``dF = -1/2 rho C_n_max |v| v C ds`` and, writing ``Q_k = int_0^S (l1 + s)^k ds``::

        F_hp   = -1/2 rho C_n_max C gdot |gdot| Q_2 (-sin g, cos g, 0)          (eq 7)
        P_w    =  1/2 rho C_n_max C |gdot|^3 Q_3                                 (eq 37 integrand)
        m.M_hp = -1/4 rho C_n_max C^2 gdot |gdot| Q_2                            (eq 15)
        tau_z  = -1/2 rho C_n_max C gdot |gdot| Q_3   (moment about the servo axis)
    """
    Q2, Q3, _ = span_moments(fin)
    Fx, Fy, feather, water, moment_cm = locked_terms(
        math.cos(gamma), math.sin(gamma), gdot, fluid.rho, fin.C_n_max, fin.C, Q2, Q3, c_p)
    return FinLoads(np.array([Fx, Fy, 0.0]), feather, water, water, moment_cm)
