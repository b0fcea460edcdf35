"""The answer of an optimisation: the Pareto set, its hypervolume, a picked design.

Objectives are compared oriented for minimisation (a maximised metric negated), the
non-dominated set is pymoo's (fast non-dominated sort), the hypervolume pymoo's indicator. The
reference point of the hypervolume is given per objective in the metric's own unit and sense;
by default it is each objective's worst feasible value among all evaluated designs, moved 5 %
of its feasible range further out (so every feasible design counts).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .specs import Objective

__all__ = ["default_reference", "hypervolume", "knee_index", "non_dominated"]


def non_dominated(F: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of ``F`` (minimised), duplicates (to 1e-9 of each
    objective's magnitude) kept once, sorted by the first objective."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    F = np.atleast_2d(np.asarray(F, dtype=float))
    if F.shape[0] == 0:
        return np.zeros(0, dtype=int)
    idx = NonDominatedSorting().do(F, only_non_dominated_front=True)
    idx = np.asarray(idx, dtype=int)
    # designs a rounding apart (an optimum on a bound reached twice) are one point: keyed to
    # 1e-9 of each objective's magnitude
    scale = np.maximum(np.abs(F[idx]).max(axis=0), 1e-300)
    _, first = np.unique((F[idx] / scale).round(9), axis=0, return_index=True)
    idx = idx[np.sort(first)]
    return idx[np.argsort(F[idx, 0], kind="stable")]


def oriented(objectives: Sequence[Objective], values: Mapping[str, float]) -> np.ndarray:
    """A point given in the objectives' own units and senses, oriented for minimisation."""
    return np.array([o.sign * float(values[o.name]) for o in objectives])


def default_reference(F_feasible: np.ndarray) -> np.ndarray:
    """Each objective's worst feasible value moved 5 % of its range outward (minimised)."""
    F = np.atleast_2d(F_feasible)
    worst, best = F.max(axis=0), F.min(axis=0)
    span = worst - best
    pad = np.where(span > 0, 0.05 * span, np.maximum(0.05 * np.abs(worst), 1e-12))
    return worst + pad


def hypervolume(F_front: np.ndarray, reference: np.ndarray) -> float:
    """Hypervolume (minimised objectives) dominated by ``F_front`` and bounded by
    ``reference``; points not strictly better than the reference in every objective add
    nothing."""
    from pymoo.indicators.hv import HV
    F = np.atleast_2d(np.asarray(F_front, dtype=float))
    ref = np.asarray(reference, dtype=float)
    F = F[np.all(F < ref, axis=1)]
    if F.shape[0] == 0:
        return 0.0
    return float(HV(ref_point=ref)(F))


def knee_index(F_front: np.ndarray) -> int:
    """The knee of a front: the design nearest the ideal point once each objective is scaled
    to [0, 1] over the front (the compromise a designer without preferences would take)."""
    F = np.atleast_2d(np.asarray(F_front, dtype=float))
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    d = np.linalg.norm((F - lo) / span, axis=1)
    return int(np.argmin(d))
