"""The fin columns of the fast engine's design rows (DESIGN §7 items 1-3), from the physics layer.

:func:`fin_columns` fills the columns of :mod:`.layout` that describe the fin beyond the
paper's rectangle: the planform (its code, ``C_root``, ``C_tip``, a table's points), the power
stroke's closed-form integrals, the area centroid, the masses (:func:`labriform.planform.
effective_mass`, :func:`~labriform.planform.solid_mass`, :func:`~labriform.planform.
plate_distribution`) and the coefficients of the servo axis's moments and of the strip water's
momentum (:func:`.loads.axis_moment`, :func:`.loads.strip_momentum`): :func:`fin_rows`, the
formulas of :mod:`labriform.planform` on its own span rule vectorised over the designs (a sweep
over ``C_tip`` gives every design its own fin), held equal to the per-fin
:func:`fin_row_values` -- :mod:`labriform.planform`'s functions themselves -- by
``tests/engine/test_fast_fin.py``; the base fish goes through :func:`fin_row_values`, so a fin
that cannot carry the options is refused with the physics layer's message.

The paper's fin (rectangle, given ``m_p, I_p``, no strip added mass, eq 17's inertia) keeps
exactly the paper's columns: ``planform = 0``, ``s_cen2 = S``, ``c_cen2 = C``, the rest 0; the
kernels then take the paper's branches, bitwise.

Units: SI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ... import planform as pf
from ...params import Fish, ModelOptions
from . import layout as K

__all__ = ["PLAN_CODES", "fin_columns", "fin_row_values", "fin_rows"]

#: kernel code of each planform name (:data:`labriform.params.PLANFORMS`)
PLAN_CODES = {"rectangle": K.PLAN_RECTANGLE, "trapezoid": K.PLAN_TRAPEZOID,
              "ellipse": K.PLAN_ELLIPSE, "table": K.PLAN_TABLE}

#: the design columns that change the fin's columns (with ``S, C, l1, m_p, I_p, rho``)
_FIN_SCALARS = ("C_root", "C_tip", "areal_density")


def fin_row_values(fin, rho: float, fin_added_mass: str, fin_inertia: str) -> dict[int, float]:
    """``{column: value}`` of one fin's appended columns and of ``m_p, I_p`` (:mod:`.layout`).

    ``fin_inertia`` is the resolved reading (``"paper"`` or ``"full"``). Raises the physics
    layer's :class:`ParameterError` where the fin cannot carry the option (a strip added mass
    larger than the fin's effective mass, a plate heavier about m than ``I_p``).
    """
    strip = fin_added_mass == "strip"
    full = fin_inertia == "full"
    ig = pf.integrals(fin)
    m_eff, I_eff = pf.effective_mass(fin, rho)
    m_solid, _ = pf.solid_mass(fin, rho, fin_added_mass)
    s_c, c_c = pf.fin_centre(fin)
    l1 = fin.l1
    v = {K.P_MP: m_solid if strip else m_eff, K.P_IP: I_eff,
         K.P_PLAN: float(PLAN_CODES[fin.planform]), K.P_CROOT: fin.C_root, K.P_CTIP: fin.C_tip,
         K.P_Q2F: ig.Q2, K.P_Q3F: ig.Q3, K.P_Q2CCF: ig.Q2cc,
         K.P_SC2: 2.0 * s_c, K.P_CC2: 2.0 * c_c,
         K.P_NTABLE: float(len(fin.chord_table)) if fin.planform == "table" else 0.0}
    gam_D = 0.0
    gam_J = 0.0
    if full:
        # the solid plate's moments about m (.loads.axis_moment notes) and about its centre
        # (.loads.plate_spin)
        sigma, _ = pf.plate_distribution(fin, rho, fin_added_mass)
        gam_D += sigma * pf.span_integral(fin, lambda s, c: (l1 + s) * c * c / 2.0)
        gam_J += sigma * ig.J3
        v[K.P_JSS] = sigma * pf.span_integral(fin, lambda s, c: c * (s - s_c) ** 2)
        v[K.P_JCC] = sigma * pf.span_integral(
            fin, lambda s, c: c ** 3 / 3.0 - c * c * c_c + c * c_c * c_c)
        v[K.P_JSC] = sigma * pf.span_integral(fin, lambda s, c: (s - s_c) * (c * c / 2.0 - c * c_c))
    A1 = A2h = E_a = D_a = B4 = 0.0
    if strip:
        # the strip water, m' = rho pi c^2 / 4 per unit span (.loads.strip_momentum notes)
        q = rho * math.pi / 4.0
        A1 = q * pf.span_integral(fin, lambda s, c: c * c * (l1 + s))
        A2h = 0.5 * q * pf.span_integral(fin, lambda s, c: c ** 3)
        E_a = q * pf.span_integral(fin, lambda s, c: c * c * (l1 + s) ** 2)
        D_a = 0.5 * q * pf.span_integral(fin, lambda s, c: c ** 3 * (l1 + s))
        B4 = 0.25 * q * pf.span_integral(fin, lambda s, c: c ** 4)
        gam_D += D_a
        gam_J -= E_a
    v.update({K.P_GD: gam_D, K.P_GJ: gam_J, K.P_SA1: A1, K.P_SA2H: A2h, K.P_SE: E_a,
              K.P_SD: D_a, K.P_SB4: B4})
    return v


def _span_nodes(fin, S: np.ndarray, C: np.ndarray, C_root: np.ndarray, C_tip: np.ndarray):
    """Per design ``(s, w, c)`` of shape ``(n, N_EXACT)``: the nodes of
    :func:`labriform.planform.span_rule` with :data:`labriform.planform.N_EXACT` points per
    piece and the chord :func:`labriform.planform.chord` there, for the design's ``S`` and
    chords (a table, fixed per map, takes the fin's own rule)."""
    if fin.planform == "table":
        s, w = pf.span_rule(fin, pf.N_EXACT)
        c = np.asarray(pf.chord(fin, s), dtype=float)
        n = S.size
        return (np.broadcast_to(s, (n, s.size)), np.broadcast_to(w, (n, s.size)),
                np.broadcast_to(c, (n, s.size)))
    x, wx = np.polynomial.legendre.leggauss(pf.N_EXACT)
    S = S[:, None]
    if fin.planform == "ellipse":
        th = 0.25 * math.pi * (x + 1.0)
        s = S * np.sin(th)
        w = 0.25 * math.pi * wx * S * np.cos(th)
        r = np.clip(s / S, 0.0, 1.0)
        return s, w, C_root[:, None] * np.sqrt(1.0 - r * r)
    s = 0.5 * S * (x + 1.0)
    w = 0.5 * S * wx
    if fin.planform == "rectangle":
        return s, w, np.broadcast_to(C[:, None], s.shape)
    return s, w, C_root[:, None] + (C_tip - C_root)[:, None] * (s / S)


def fin_rows(fin, cols: Mapping[str, np.ndarray], fin_added_mass: str,
             fin_inertia: str) -> tuple[dict[int, np.ndarray], np.ndarray]:
    """:func:`fin_row_values` for many designs at once: ``({column: values (n,)}, ok (n,))``.

    ``cols`` holds per design ``S, C, l1, m_p, I_p, rho, C_root, C_tip, areal_density``; the
    planform (and a table's points) is ``fin``'s. The same formulas as
    :func:`labriform.planform.integrals`, :func:`~labriform.planform.effective_mass`,
    :func:`~labriform.planform.solid_mass`, :func:`~labriform.planform.plate_distribution` and
    :func:`~labriform.planform.fin_centre` on the same span rule, vectorised over designs
    (a fin-parameter sweep gives every design its own fin; a twin test holds them equal to the
    physics layer's). ``ok`` is False where :func:`labriform.planform.solid_mass` would refuse
    the fin (the strip water heavier than the fin's effective mass or inertia).
    """
    S, C, l1 = cols["S"], cols["C"], cols["l1"]
    rho, sigma_given = cols["rho"], cols["areal_density"]
    s, w, c = _span_nodes(fin, S, C, cols["C_root"], cols["C_tip"])
    R = l1[:, None] + s

    def integral(f):
        return np.sum(w * f, axis=1)

    c2 = c * c
    A = integral(c)
    s_c = integral(s * c) / A
    c_c = integral(0.5 * c2) / A
    Q2 = integral(c * R ** 2)
    Q3 = integral(c * R ** 3)
    Q2cc = integral(0.5 * c2 * R ** 2)
    J3 = integral(c ** 3 / 3.0)
    K2 = integral(c2)
    K4 = integral(c ** 4)
    m_a = rho * math.pi * K2 / 4.0
    I_a = 9.0 * rho * math.pi * K4 / 128.0
    dense = sigma_given > 0.0
    m_eff = np.where(dense, sigma_given * A + m_a, cols["m_p"])
    I_eff = np.where(dense, sigma_given * J3 + I_a, cols["I_p"])
    strip = fin_added_mass == "strip"
    m_solid = m_eff - m_a if strip else m_eff
    ok = (m_eff - m_a > 0.0) & (I_eff - I_a > 0.0) if strip else np.ones(S.size, dtype=bool)
    rect = fin.planform == "rectangle"
    out = {K.P_MP: m_solid, K.P_IP: I_eff,
           K.P_PLAN: np.full(S.size, float(PLAN_CODES[fin.planform])),
           K.P_CROOT: cols["C_root"], K.P_CTIP: cols["C_tip"], K.P_Q2F: Q2, K.P_Q3F: Q3,
           K.P_Q2CCF: Q2cc, K.P_SC2: S if rect else 2.0 * s_c, K.P_CC2: C if rect else 2.0 * c_c,
           K.P_NTABLE: np.full(S.size, float(len(fin.chord_table)) if fin.planform == "table"
                               else 0.0)}
    zero = np.zeros(S.size)
    gam_D, gam_J = zero.copy(), zero.copy()
    if fin_inertia == "full":
        sigma = m_solid / A
        gam_D = gam_D + sigma * integral(R * c2 / 2.0)
        gam_J = gam_J + sigma * J3
        ds_ = s - s_c[:, None]
        cc_ = c_c[:, None]
        out[K.P_JSS] = sigma * integral(c * ds_ * ds_)
        out[K.P_JCC] = sigma * integral(c ** 3 / 3.0 - c2 * cc_ + c * cc_ * cc_)
        out[K.P_JSC] = sigma * integral(ds_ * (c2 / 2.0 - c * cc_))
    A1 = A2h = E_a = D_a = B4 = zero
    if strip:
        q = rho * math.pi / 4.0
        A1 = q * integral(c2 * R)
        A2h = 0.5 * q * integral(c ** 3)
        E_a = q * integral(c2 * R ** 2)
        D_a = 0.5 * q * integral(c ** 3 * R)
        B4 = 0.25 * q * K4
        gam_D = gam_D + D_a
        gam_J = gam_J - E_a
    out.update({K.P_GD: gam_D, K.P_GJ: gam_J, K.P_SA1: A1, K.P_SA2H: A2h, K.P_SE: E_a,
                K.P_SD: D_a, K.P_SB4: B4})
    return out, ok


def fin_columns(P: np.ndarray, named: Mapping[str, np.ndarray], valid: np.ndarray, fish: Fish,
                options: ModelOptions) -> np.ndarray:
    """Fill the fin columns of the design rows ``P`` (in place where it can) and return ``P``
    (widened by a table planform's points, :data:`.layout.P_NTABLE`).

    ``named`` are the design columns (canonical names), ``valid`` the designs still valid
    (updated in place: a design whose fin cannot carry the option becomes invalid, with the
    physics layer's reason). The base fish itself must carry the options: its
    :class:`ParameterError` is raised (the CLI's one line and exit 2).
    """
    fin = fish.fin
    n = P.shape[0]
    fam = options.fin_added_mass
    fin_inertia = options.resolved_fin_inertia()
    P[:, K.P_SC2] = P[:, K.P_S]
    P[:, K.P_CC2] = P[:, K.P_C]
    touched = any(k in named for k in _FIN_SCALARS)
    if (fin.planform == "rectangle" and fin.areal_density == 0.0 and not touched
            and fam == "none" and fin_inertia == "paper"):
        return P                  # the paper's fin: the paper's columns, nothing else
    rho = fish.fluid.rho
    fin_row_values(fin, rho, fam, fin_inertia)      # the base fish must carry the options
    cols = {"S": P[:, K.P_S], "C": P[:, K.P_C], "l1": P[:, K.P_L1], "m_p": P[:, K.P_MP],
            "I_p": P[:, K.P_IP], "rho": P[:, K.P_RHO]}
    for name in _FIN_SCALARS:
        cols[name] = (np.broadcast_to(named[name], (n,)) if name in named
                      else np.full(n, float(getattr(fin, name))))
    idx = np.flatnonzero(valid)
    if idx.size:
        out, ok = fin_rows(fin, {k: np.ascontiguousarray(v[idx]) for k, v in cols.items()},
                           fam, fin_inertia)
        for c, x in out.items():
            P[idx, c] = x
        valid[idx[~ok]] = False
    if fin.planform == "table":
        pts = np.asarray(fin.chord_table, dtype=float).reshape(-1)
        P = np.concatenate([P, np.broadcast_to(pts, (n, pts.size))], axis=1)
    return P
