"""The last part of a run: a local search around the Pareto set found so far (``polish``).

An evolutionary search finds the region of the front quickly but closes the last percent of
the hypervolume slowly: its offspring are spread over the whole population, and where the
front's best designs lie on a bound or in a narrow feasible band (under ``stopper=contact``
with ``max_feathering_deg<=30`` the fastest designs sit at 3 Hz in a band of K_S ~0.06 decades
wide, between too much feathering and swimming backward) few of them land near it. The polish
spends the end of the budget where the front is: each round perturbs the current feasible
non-dominated designs by Gaussian steps of ``sigma`` times each variable's range (clipped to
the bounds; a categorical variable keeps its parent's choice), half of the round around the
best design of each objective (the ends of the front carry most of its hypervolume and are
where a bound or a constraint is active), the rest around front designs drawn at random.
A round that does not raise the front's hypervolume (one objective: its best value) halves
``sigma``, down to :data:`SIGMA_MIN`; a round that does keeps it. It is a plain (mu + lambda)
local search with step-size control (a 1/5th-rule cousin), seeded, so a run stays
reproducible.
"""

from __future__ import annotations

import numpy as np

from .front import default_reference, hypervolume, non_dominated
from .problem import Evaluator

__all__ = ["POLISH_FRACTION", "SIGMA_START", "SIGMA_MIN", "polish"]

#: share of the budget after the exploration that the polish spends (see :func:`polish`)
POLISH_FRACTION = 0.25
#: the first step, as a fraction of each variable's range
SIGMA_START = 0.05
#: the smallest step (a 200-point grid's spacing is 0.005 of the range)
SIGMA_MIN = 1e-3


def _quality(ev: Evaluator, ref: np.ndarray | None) -> tuple[float, np.ndarray | None]:
    """What the polish improves: the feasible front's hypervolume (one objective: minus its
    best value), with the reference fixed at the first call."""
    a = ev.archive
    F = a.F[a.feasible]
    if F.shape[0] == 0:
        return -float(a.violation.min()), ref
    if F.shape[1] == 1:
        return -float(F[:, 0].min()), ref
    if ref is None:
        ref = default_reference(F)
    return hypervolume(F[non_dominated(F)], ref), ref


def _parents(ev: Evaluator, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` parent rows: half split over the best feasible design of each objective, the rest
    drawn from the feasible front (the least-violating designs while none is feasible)."""
    a = ev.archive
    feas = np.flatnonzero(a.feasible)
    if feas.size == 0:
        order = np.argsort(a.violation, kind="stable")[:max(1, min(k, 8))]
        return a.X[order[rng.integers(0, order.size, k)]]
    front = feas[non_dominated(a.F[feas])]
    ends = [feas[int(np.argmin(a.F[feas, j]))] for j in range(a.F.shape[1])]
    n_end = k // 2
    picks = [ends[i % len(ends)] for i in range(n_end)]
    picks += list(front[rng.integers(0, front.size, k - n_end)])
    return a.X[np.asarray(picks, dtype=int)]


def polish(ev: Evaluator, n_designs: int, pop: int, seed: int, tick) -> None:
    """Spend ``n_designs`` new evaluations of ``ev`` on the local search described above, in
    rounds of at most ``pop`` designs; ``tick(n_evaluations)`` after each round."""
    if n_designs <= 0:
        return
    rng = np.random.default_rng([seed, 0x70115])
    xl, xu = ev.space.bounds
    span = xu - xl
    cont = np.array([not v.categorical for v in ev.space.variables])
    target = ev.n_evaluations + n_designs
    sigma = SIGMA_START
    best, ref = _quality(ev, None)
    stale = 0
    while ev.n_evaluations < target and stale < 50:
        k = min(pop, target - ev.n_evaluations)
        P = _parents(ev, k, rng)
        step = rng.standard_normal(P.shape) * (sigma * span)
        X = np.where(cont, np.clip(P + step, xl, xu), P)
        # only designs not evaluated before, each once (so the round spends what it says)
        _, first = np.unique(X, axis=0, return_index=True)
        X = X[np.sort(first)]
        X = X[[r.tobytes() not in ev._seen for r in X]]
        if X.shape[0] == 0:      # every child a repeat: the step is below the bounds' reach
            stale += 1
            sigma = max(SIGMA_MIN, 0.5 * sigma)
            continue
        ev(X)
        tick(ev.n_evaluations)
        q, ref = _quality(ev, ref)
        if q > best:
            best = q
        else:
            sigma = max(SIGMA_MIN, 0.5 * sigma)
