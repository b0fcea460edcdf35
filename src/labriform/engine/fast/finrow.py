"""The fin columns of the fast engine's design rows (DESIGN §7 items 1-3), from the physics layer.

:func:`fin_columns` fills the columns of :mod:`.layout` that describe the fin beyond the
paper's rectangle: the planform (its code, ``C_root``, ``C_tip``, a table's points), the power
stroke's closed-form integrals, the area centroid, the masses (:func:`labriform.planform.
effective_mass`, :func:`~labriform.planform.solid_mass`, :func:`~labriform.planform.
plate_distribution`) and the coefficients of the servo axis's moments and of the strip water's
momentum (:func:`.loads.axis_moment`, :func:`.loads.strip_momentum`). Every number comes from
:mod:`labriform.planform`'s own functions, once per distinct fin of a map (a sweep over the
gait or the joint has one fin; a sweep over ``C_tip`` has one per value).

The paper's fin (rectangle, given ``m_p, I_p``, no strip added mass, eq 17's inertia) keeps
exactly the paper's columns: ``planform = 0``, ``s_cen2 = S``, ``c_cen2 = C``, the rest 0; the
kernels then take the paper's branches, bitwise.

Units: SI.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ... import planform as pf
from ...params import Fish, ModelOptions, ParameterError
from . import layout as K

__all__ = ["PLAN_CODES", "fin_columns", "fin_row_values"]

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
        # the solid plate's moments about m (.loads.axis_moment notes)
        sigma, _ = pf.plate_distribution(fin, rho, fin_added_mass)
        gam_D += sigma * pf.span_integral(fin, lambda s, c: (l1 + s) * c * c / 2.0)
        gam_J += sigma * ig.J3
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
    keys = list(cols)
    M = np.column_stack([cols[k] for k in keys])
    idx = np.flatnonzero(valid)
    if idx.size:
        uniq, inv = np.unique(M[idx], axis=0, return_inverse=True)
        inv = np.asarray(inv).reshape(-1)
        for u, row in enumerate(uniq):
            vals = dict(zip(keys, (float(x) for x in row)))
            rows = idx[inv == u]
            try:
                f = dataclasses.replace(fin, **{k: vals[k] for k in keys if k != "rho"})
                out = fin_row_values(f, vals["rho"], fam, fin_inertia)
            except ParameterError:
                valid[rows] = False
                continue
            for c, x in out.items():
                P[rows, c] = x
    if fin.planform == "table":
        pts = np.asarray(fin.chord_table, dtype=float).reshape(-1)
        P = np.concatenate([P, np.broadcast_to(pts, (n, pts.size))], axis=1)
    return P
