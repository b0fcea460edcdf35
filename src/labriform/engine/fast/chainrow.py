"""The segmented fin's chain row (:mod:`.chain` layout), built in Python once per fin.

The geometry of each of the N equal segments from the planform (DESIGN §7 items 1, 4): the
plate's mass moments and the strip water's on the blade elements' span nodes (the
reference's rule, :func:`labriform.fin.geometry`: exact for the rectangle, a trapezoid and a
table, the reference's own quadrature for the ellipse), the blade elements themselves (Gauss
points on each piece of a segment between a chord table's kinks), and the hinge springs and
dampers (Hencky's bar-chain, the root's doubled); per design, the rows of a map
(:func:`design_rows`).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping

import numpy as np

from ... import fin as fin_mod
from ... import planform as pf
from ...params import Fish, ModelOptions, ParameterError
from .chain import (
    B_A0,
    B_AC,
    B_ACC,
    B_AU,
    B_AUC,
    B_AUU,
    B_CR,
    B_D,
    B_J4,
    B_JCC,
    B_JUC,
    B_JUU,
    B_K,
    B_M,
    B_SC,
    B_SU,
    G_DS,
    G_IEX,
    G_N,
    G_NQ1,
    G_NQ2,
    G_QTEST,
    G_SEG,
    G_STRIP,
    SB,
    row_size,
)

__all__ = ["chain_row", "design_rows", "segment_rule"]

def segment_rule(N: int, n_span: int) -> int:
    """Span points per segment of the blade-element rule: the fin's ``n_span`` shared out
    over the segments, at least 2 per segment (Gauss-Legendre on each segment)."""
    return max(2, -(-n_span // N))


def _segment_pieces(fin, a: float, b: float) -> list[tuple[float, float]]:
    """The span interval ``[a, b]`` of a segment cut at the chord table's points inside it
    (one piece but for a ``table`` planform; pieces shorter than 1e-15 S dropped, as
    :func:`labriform.fin.geometry` does)."""
    cuts = [a, b]
    if fin.planform == "table":
        cuts = sorted({a, b, *[p[0] for p in fin.chord_table if a < p[0] < b]})
    return [(lo, hi) for lo, hi in itertools.pairwise(cuts) if hi - lo > 1e-15 * fin.S]


def _piece_nodes(fin, pieces, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` Gauss points on each piece, the reference's rule (:func:`labriform.fin.
    span_nodes`: ``theta``-substituted for the ellipse): nodes ``s`` [m] and weights [m]."""
    nodes = [fin_mod.span_nodes(fin, lo, hi, n) for lo, hi in pieces]
    return np.concatenate([a for a, _ in nodes]), np.concatenate([b for _, b in nodes])


@functools.lru_cache(maxsize=256)
def _geometry(fin, rho: float, fin_added_mass: str, N: int, n_span: int, n_chord: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """The chain row without its springs ``(row, root chords c(s_k))``."""
    sigma, I_ex = pf.plate_distribution(fin, rho, fin_added_mass, segments=N)
    ds = fin.S / N
    # the blade elements: ns Gauss points on each piece of a segment between the chord
    # table's kinks (the reference's rule, labriform.fin.geometry), every segment padded with
    # zero-weight points to the most pieces any segment has (1 but for a table planform)
    pieces = [_segment_pieces(fin, k * ds, (k + 1) * ds if k < N - 1 else fin.S)
              for k in range(N)]
    ns = segment_rule(N, n_span) * max(len(pc) for pc in pieces)
    nq2 = ns * n_chord
    row = np.zeros(row_size(N, nq2, ns))
    row[G_N] = N
    row[G_DS] = ds
    row[G_IEX] = I_ex
    row[G_NQ2] = nq2
    row[G_NQ1] = ns
    row[G_STRIP] = 1.0 if fin_added_mass == "strip" else 0.0
    xc, wc = np.polynomial.legendre.leggauss(n_chord)
    o2 = G_SEG + SB * N
    o1 = o2 + 3 * nq2 * N
    croot = np.zeros(N)
    for k in range(N):
        a = k * ds
        # the plate's mass moments on the blade elements' span nodes, whose points carry the
        # reference's mass (labriform.fin.geometry): exact for the rectangle, a trapezoid and
        # a table (piecewise linear chords), the reference's own quadrature for the ellipse
        s, w = _piece_nodes(fin, pieces[k], segment_rule(N, n_span))
        c = np.asarray(pf.chord(fin, s), dtype=float)
        u = s - a
        o = G_SEG + SB * k
        row[o + B_M] = sigma * np.sum(w * c)
        row[o + B_SU] = sigma * np.sum(w * u * c)
        row[o + B_SC] = sigma * np.sum(w * c * c / 2.0)
        row[o + B_JUU] = sigma * np.sum(w * u * u * c)
        row[o + B_JUC] = sigma * np.sum(w * u * c * c / 2.0)
        row[o + B_JCC] = sigma * np.sum(w * c ** 3 / 3.0)
        croot[k] = float(pf.chord(fin, a))
        row[o + B_CR] = croot[k]
        if fin_added_mass == "strip":
            # the strip water's moments (.chain notes): mu2 = rho pi c^2/4 ds, mu4 = rho pi
            # c^4/128 ds per strip, the strips at the blade elements' span nodes
            m2 = w * rho * math.pi * c * c / 4.0
            row[o + B_A0] = np.sum(m2)
            row[o + B_AU] = np.sum(m2 * u)
            row[o + B_AC] = np.sum(m2 * c / 2.0)
            row[o + B_AUU] = np.sum(m2 * u * u)
            row[o + B_AUC] = np.sum(m2 * u * c / 2.0)
            row[o + B_ACC] = np.sum(m2 * c * c / 4.0)
            row[o + B_J4] = np.sum(w * rho * math.pi * c ** 4 / 128.0)
        # blade elements: the span points x n_chord on [0, c(s)]
        for i in range(s.size):
            for j in range(n_chord):
                # (columns u, c, w of the segment's points one after another: the sums
                # vectorise on contiguous loads, .chain.seg_sums2)
                r = o2 + 3 * nq2 * k + i * n_chord + j
                row[r] = u[i]
                row[r + nq2] = 0.5 * c[i] * (xc[j] + 1.0)
                row[r + 2 * nq2] = w[i] * 0.5 * c[i] * wc[j]
            r = o1 + 4 * (ns * k + i)
            row[r] = u[i]
            row[r + 1] = w[i] * c[i]
            row[r + 2] = w[i] * c[i] ** 2 / 2.0
            row[r + 3] = w[i] * c[i] ** 3 / 3.0
    row.setflags(write=False)
    croot.setflags(write=False)
    return row, croot


def chain_row(fin, rho: float, options: ModelOptions, *, q_test: float = 0.0) -> np.ndarray:
    """The chain row of one fin (:mod:`.chain` layout): geometry, mass, springs and
    quadrature. ``q_test`` [N/m]: a test-only uniform load on every segment."""
    N = options.fin_segments
    row, croot = _geometry(fin, float(rho), options.fin_added_mass, N, options.n_span,
                           options.n_chord)
    row = row.copy()
    ds = fin.S / N
    for k in range(N):
        kk = fin.E_f * croot[k] * fin.h_f ** 3 / 12.0 / ds * (2.0 if k == 0 else 1.0)
        row[G_SEG + SB * k + B_K] = kk
        row[G_SEG + SB * k + B_D] = fin.kappa_f * kk
    row[G_QTEST] = q_test
    return row


#: design columns that change the chain's geometry (its row is rebuilt per distinct value)
_GEOMETRY = ("S", "C", "l1", "m_p", "I_p", "C_root", "C_tip", "areal_density", "rho")
#: design columns that change only its springs
_SPRINGS = ("E_f", "h_f", "kappa_f")


def design_rows(cols: Mapping[str, np.ndarray], n: int, *, fish: Fish, options: ModelOptions,
                valid: np.ndarray) -> np.ndarray:
    """Chain rows ``(n, row_size)`` of the designs (invalid designs get the base fin's)."""
    named = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)) for k, v in cols.items()}
    geo = [k for k in _GEOMETRY if k in named]
    base = chain_row(fish.fin, fish.fluid.rho, options)
    rows = np.tile(base, (n, 1))
    if geo:
        keys = np.stack([named[k] for k in geo], axis=1)
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        for u, vals in enumerate(uniq):
            idx = np.flatnonzero((inv == u) & valid)
            if idx.size == 0:
                continue
            kw = dict(zip(geo, map(float, vals)))
            rho = kw.pop("rho", fish.fluid.rho)
            try:
                fin = fish.replace(**kw).fin if kw else fish.fin
                r = chain_row(fin, rho, options)
            except ParameterError:
                valid[idx] = False
                continue
            if r.size != rows.shape[1]:
                raise ParameterError("a design changes the chain's quadrature size")
            rows[idx] = r
    if any(k in named for k in _SPRINGS):
        # the same expression as chain_row's, per design (a swept E_f equals the fin's own)
        fin = fish.fin
        N = options.fin_segments
        ds_ = rows[:, G_DS]
        E = named.get("E_f", np.full(n, fin.E_f))
        h = named.get("h_f", np.full(n, fin.h_f))
        kap = named.get("kappa_f", np.full(n, fin.kappa_f))
        for k in range(N):
            croot = rows[:, G_SEG + SB * k + B_CR]
            kk = E * croot * h ** 3 / 12.0 / ds_ * (2.0 if k == 0 else 1.0)
            rows[:, G_SEG + SB * k + B_K] = kk
            rows[:, G_SEG + SB * k + B_D] = kap * kk
    return rows
