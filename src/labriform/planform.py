"""Fin planforms: the chord c(s) along the span, the blade-element quadrature over the fin, and
the planform's integrals (DESIGN §7 items 1-3).

The chord at span position ``s`` in ``[0, S]`` runs from the span (feathering) axis, ``p = 0``,
to the free edge at ``c(s)`` (:class:`labriform.params.Fin`):

* ``rectangle``: ``c = C`` (the paper);
* ``trapezoid``: ``c = C_root + (C_tip - C_root) s / S``;
* ``ellipse``: ``c = C_root sqrt(1 - (s / S)^2)`` (a quarter ellipse, largest at the root);
* ``table``: piecewise linear through the ``(s, c)`` points of ``chord_table``.

Blade-element sums (eqs 4-7, 11-15) take the local chord: the recovery-stroke integral over
``c in [0, c(s)]`` uses chord nodes mapped to ``c / c(s)`` in ``[0, 1]``
(:func:`quadrature`). Along the span the rule is Gauss-Legendre on ``[0, S]`` for the
rectangle and the trapezoid, composite (``n_span`` points per piece) for a table, whose chord
has a kink at every point, and Gauss-Legendre in ``theta`` with ``s = S sin(theta)`` for the
ellipse, whose chord has a square-root zero at the tip that would slow a rule in ``s`` to
algebraic convergence (in ``theta`` the integrands are smooth; ``ds = S cos(theta) dtheta``).

The planform integrals (:class:`Integrals`) are computed once per fin with a 32-point rule per
piece: exact to round-off for the rectangle, the trapezoid and the table (polynomial
integrands of degree < 64 on each piece) and spectrally accurate for the ellipse.

Units: SI (m, m^2, kg, kg m^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .hydro import Quadrature
from .hydro import quadrature as rectangle_quadrature
from .params import Fin, ParameterError

__all__ = [
    "Integrals",
    "check_fin_options",
    "chord",
    "effective_mass",
    "fin_centre",
    "integrals",
    "locked_terms_of",
    "pieces",
    "plate_distribution",
    "quadrature",
    "solid_mass",
    "span_integral",
    "span_rule",
]

#: points per piece of the rule behind :func:`span_integral` and :class:`Integrals`
N_EXACT = 32


def chord(fin: Fin, s):
    """The chord ``c(s)`` [m] at span positions ``s`` [m] (array or float), ``0 <= s <= S``."""
    s = np.asarray(s, dtype=float)
    if fin.planform == "rectangle":
        return np.full(s.shape, fin.C) if s.ndim else fin.C
    if fin.planform == "trapezoid":
        out = fin.C_root + (fin.C_tip - fin.C_root) * (s / fin.S)
    elif fin.planform == "ellipse":
        x = np.clip(s / fin.S, 0.0, 1.0)
        out = fin.C_root * np.sqrt(1.0 - x * x)
    else:
        pts = np.asarray(fin.chord_table, dtype=float)
        out = np.interp(s, pts[:, 0], pts[:, 1])
    return out if np.ndim(out) else float(out)


def pieces(fin: Fin) -> tuple[tuple[float, float], ...]:
    """The span intervals ``(a, b)`` [m] on which ``c(s)`` is smooth: the table's pieces, else
    ``((0, S),)``."""
    if fin.planform == "table":
        s = [p[0] for p in fin.chord_table]
        return tuple((s[k], s[k + 1]) for k in range(len(s) - 1))
    return ((0.0, float(fin.S)),)


@lru_cache(maxsize=256)
def span_rule(fin: Fin, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Span nodes ``s`` [m] and weights [m] of the planform's rule with ``n`` points per piece
    (see the module docstring): ``sum w f(s) ~ int_0^S f(s) ds``."""
    x, w = np.polynomial.legendre.leggauss(n)
    if fin.planform == "ellipse":
        # s = S sin(theta), theta in [0, pi/2]: ds = S cos(theta) dtheta
        th = 0.25 * math.pi * (x + 1.0)
        s = fin.S * np.sin(th)
        ws = 0.25 * math.pi * w * fin.S * np.cos(th)
    else:
        s = np.concatenate([0.5 * (b - a) * (x + 1.0) + a for a, b in pieces(fin)])
        ws = np.concatenate([0.5 * (b - a) * w for a, b in pieces(fin)])
    for a in (s, ws):
        a.setflags(write=False)
    return s, ws


def quadrature(fin: Fin, n_span: int, n_chord: int) -> Quadrature:
    """Blade-element rule over the planform: ``(s, c, w)`` of shape ``(n_s, n_chord)``.

    The rectangle's is :func:`labriform.hydro.quadrature` itself (so the paper's fin is
    unchanged, bitwise); otherwise chord nodes ``c = c(s) (x + 1) / 2`` and area weights
    ``w_s c(s) w_c / 2`` [m^2] on the span rule of :func:`span_rule` (``n_s = n_span`` points,
    times the number of pieces for a table). ``sum w`` is the fin's area.
    """
    if fin.planform == "rectangle":
        return rectangle_quadrature(fin.S, fin.C, n_span, n_chord)
    return _planform_quadrature(fin, n_span, n_chord)


@lru_cache(maxsize=64)
def _planform_quadrature(fin: Fin, n_span: int, n_chord: int) -> Quadrature:
    s, ws = span_rule(fin, n_span)
    xc, wc = np.polynomial.legendre.leggauss(n_chord)
    cs = np.asarray(chord(fin, s), dtype=float)
    ss = np.repeat(s[:, None], n_chord, axis=1)
    cc = 0.5 * cs[:, None] * (xc[None, :] + 1.0)
    w = (ws * 0.5 * cs)[:, None] * wc[None, :]
    for a in (ss, cc, w):
        a.setflags(write=False)
    return Quadrature(ss, cc, w)


def span_integral(fin: Fin, f) -> float:
    """``int_0^S f(s, c(s)) ds`` with the planform's :data:`N_EXACT`-point rule per piece
    (``f`` takes and returns arrays)."""
    s, w = span_rule(fin, N_EXACT)
    return float(np.sum(w * f(s, np.asarray(chord(fin, s), dtype=float))))


@dataclass(frozen=True)
class Integrals:
    """The planform's integrals (DESIGN §7 items 1-3), SI.

    area : ``A = int c ds`` [m^2]
    s_c, c_c : the area centroid, ``int s c ds / A`` and ``int c^2/2 ds / A`` [m]
    Q2, Q3 : ``int c (l1 + s)^2 ds``, ``int c (l1 + s)^3 ds`` [m^4, m^5] (the power stroke's
        force and work, eqs 4-7)
    Q2cc : ``int (l1 + s)^2 c^2 / 2 ds`` [m^5] (the power stroke's feathering moment, eq 15)
    J3 : ``int c^3 / 3 ds`` [m^4], a unit-density plate's inertia about the span axis
    K2, K4 : ``int c^2 ds``, ``int c^4 ds`` [m^3, m^5] (strip added mass ``rho pi K2 / 4``,
        added inertia about the edge ``9 rho pi K4 / 128``)
    """

    area: float
    s_c: float
    c_c: float
    Q2: float
    Q3: float
    Q2cc: float
    J3: float
    K2: float
    K4: float

    def added_mass(self, rho: float) -> tuple[float, float]:
        """``(m_a, I_a)`` [kg, kg m^2]: the strip-theory added mass ``int rho pi c^2/4 ds`` and
        added inertia about the span axis ``int 9 rho pi c^4/128 ds`` (DESIGN §7 item 2)."""
        return rho * math.pi * self.K2 / 4.0, 9.0 * rho * math.pi * self.K4 / 128.0


@lru_cache(maxsize=256)
def integrals(fin: Fin) -> Integrals:
    """The :class:`Integrals` of ``fin``'s planform."""
    l1 = fin.l1
    A = span_integral(fin, lambda s, c: c)
    return Integrals(
        area=A,
        s_c=span_integral(fin, lambda s, c: s * c) / A,
        c_c=span_integral(fin, lambda s, c: 0.5 * c * c) / A,
        Q2=span_integral(fin, lambda s, c: c * (l1 + s) ** 2),
        Q3=span_integral(fin, lambda s, c: c * (l1 + s) ** 3),
        Q2cc=span_integral(fin, lambda s, c: 0.5 * c * c * (l1 + s) ** 2),
        J3=span_integral(fin, lambda s, c: c ** 3 / 3.0),
        K2=span_integral(fin, lambda s, c: c * c),
        K4=span_integral(fin, lambda s, c: c ** 4),
    )


def effective_mass(fin: Fin, rho: float) -> tuple[float, float]:
    """The fin's effective ``(m_p, I_p)`` [kg, kg m^2], water included (DESIGN §7 item 1).

    ``fin.m_p, fin.I_p`` as given, unless ``fin.areal_density = sigma > 0``: then the solid
    plate plus the strip-theory added mass, ``m_p = sigma A + m_a`` and
    ``I_p = sigma int c^3/3 ds + I_a``.
    """
    if fin.areal_density <= 0.0:
        return fin.m_p, fin.I_p
    ig = integrals(fin)
    m_a, I_a = ig.added_mass(rho)
    return fin.areal_density * ig.area + m_a, fin.areal_density * ig.J3 + I_a


def solid_mass(fin: Fin, rho: float, fin_added_mass: str = "none") -> tuple[float, float]:
    """The mass and feathering inertia ``(m, I)`` [kg, kg m^2] the fin's own dynamics carry.

    ``fin_added_mass = "none"``: the effective values (:func:`effective_mass`, the paper's
    lumped reading). ``"strip"``: the solid fin, ``m_p - m_a`` and ``I_p - I_a``, the strip
    added mass being applied distributed instead (DESIGN §7 item 2); refused with a
    :class:`ParameterError` where either would be <= 0.
    """
    m_p, I_p = effective_mass(fin, rho)
    if fin_added_mass != "strip":
        return m_p, I_p
    m_a, I_a = integrals(fin).added_mass(rho)
    if m_p - m_a <= 0.0:
        raise ParameterError(f"m_p = {m_p!r} kg in [fin] is invalid with fin_added_mass=strip: "
                             f"must be > the strip added mass m_a = {m_a:.4g} kg it contains")
    if I_p - I_a <= 0.0:
        raise ParameterError(f"I_p = {I_p!r} kg m^2 in [fin] is invalid with "
                             f"fin_added_mass=strip: must be > the strip added inertia "
                             f"I_a = {I_a:.4g} kg m^2 it contains")
    return m_p - m_a, I_p - I_a


def plate_distribution(fin: Fin, rho: float, fin_added_mass: str = "none", *,
                       segments: int = 0) -> tuple[float, float]:
    """``(sigma, I_axis)``: the areal density [kg/m^2] of the uniform plate carrying the fin's
    mass and the inertia [kg m^2] left on the feathering axis (DESIGN §7 items 3-4).

    The mass :func:`solid_mass` is spread uniformly over the planform, ``sigma = m / A``, and
    the excess of the inertia over that plate's, ``I - sigma int c^3/3 ds``, sits on the
    feathering axis, so the inertia about the axis is still ``I``. The excess may be negative
    for the rigid fin (its feathering inertia is still ``I > 0``): e.g. an effective mass
    from ``areal_density`` with the lumped added mass, whose water spread like solid plate
    holds more inertia about the axis than the strip's ``I_a``. A segmented fin
    (``segments >= 1``) needs it >= 0 (a negative inertia on the root could make the chain's
    mass matrix indefinite): refused with a :class:`ParameterError` otherwise.
    """
    m, I = solid_mass(fin, rho, fin_added_mass)
    ig = integrals(fin)
    sigma = m / ig.area
    excess = I - sigma * ig.J3
    if segments > 0 and excess < -1e-12 * I:
        if fin.areal_density > 0 and fin_added_mass != "strip":
            raise ParameterError(
                f"areal_density = {fin.areal_density!r} kg/m^2 in [fin] is invalid with "
                f"fin_segments = {segments} and fin_added_mass=none: the lumped added mass "
                "spread over the plate exceeds the fin's inertia about its span axis; use "
                "fin_added_mass=strip (the water distributed by strip theory)")
        raise ParameterError(f"I_p = {fin.I_p!r} kg m^2 in [fin] is invalid with "
                             f"fin_segments = {segments}: must be >= {sigma * ig.J3:.4g} kg m^2, "
                             f"the inertia about the span axis of the fin's mass spread over "
                             f"its planform (raise I_p or lower m_p)")
    return sigma, excess if segments == 0 else max(excess, 0.0)


def check_fin_options(fin: Fin, rho: float, options) -> None:
    """Refuse, with a :class:`ParameterError` naming the field, a fin whose mass cannot carry
    the chosen readings: ``fin_added_mass="strip"`` needs ``m_p > m_a`` and ``I_p > I_a``
    (:func:`solid_mass`); the full inertia (``fin_inertia="full"`` or a segmented fin) needs
    the fin's inertia to hold at least its plate's (:func:`plate_distribution`). ``options``
    is a :class:`labriform.params.ModelOptions`."""
    if options.fin_added_mass == "strip":
        solid_mass(fin, rho, "strip")
    if options.resolved_fin_inertia() == "full":
        plate_distribution(fin, rho, options.fin_added_mass, segments=options.fin_segments)


def fin_centre(fin: Fin) -> tuple[float, float]:
    """``(s, c)`` [m] of the point where the paper-inertia reading applies the fin's inertial
    load: the area centroid (the rectangle's ``(S/2, C/2)`` exactly, as eq 14)."""
    if fin.planform == "rectangle":
        return 0.5 * fin.S, 0.5 * fin.C
    ig = integrals(fin)
    return ig.s_c, ig.c_c


def locked_terms_of(cg: float, sg: float, gdot: float, rho: float, C_n_max: float, Q2: float,
                    Q3: float, Q2cc: float, c_p: float) -> tuple[float, float, float, float, float]:
    """Closed-form loads of a fin of any planform held on its stopper in the anchored flow
    (eqs 4-7 with the local chord, DESIGN §7 item 1), as plain floats.

    ``(F_x, F_y, m.M_hp, P_water, moment_cm)`` [N, N, N m, W, N m] for servo angle cosine and
    sine ``cg, sg``, rate ``gdot`` [rad/s], ``rho`` [kg/m^3], ``C_n_max`` [1], the planform
    integrals ``Q2, Q3, Q2cc`` of :class:`Integrals` and the lever arm ``c_p`` [m]. With
    ``k = 1/2 rho C_n_max gdot |gdot|`` the element load is ``-k (l1 + s)^2 dm/dgamma dc ds``::

        F_hp   = -k Q2 (-sin g, cos g, 0),   tau_z = -k Q3,
        m.M_hp = -k Q2cc,                    P_w = -gdot tau_z.

    For the rectangle ``Q2 = C Q_2``, ``Q3 = C Q_3``, ``Q2cc = C^2 Q_2 / 2``: the values of
    :func:`labriform.hydro.locked_terms`.
    """
    k = 0.5 * rho * C_n_max * gdot * abs(gdot)
    Fx = k * Q2 * sg
    torque_z = -k * Q3
    return Fx, -k * Q2 * cg, -k * Q2cc, -gdot * torque_z, torque_z - c_p * Fx
