"""Run the optimiser: pymoo's NSGA-II (two or more objectives) or GA (one), whole populations
to the fast engine in one batch, every evaluation archived; fronts per model reading.

The budget counts designs: the initial sample (scrambled Sobol') and then generations of
the same size until the next one would exceed it, so a run never evaluates more designs than
``budget``. The Pareto set is taken from *every* evaluated feasible design, not only the
last population. A design is feasible when its status is ok (every metric of the experiment
defined, the servo rate limit kept, its parameters valid: a design whose objective is
undefined is infeasible) and it meets every constraint.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np

from ..designspace import EXPERIMENTS, STATUS
from ..params import Fish, Gait, ModelOptions, ParameterError, paper_fish
from .front import default_reference, hypervolume, non_dominated, oriented
from .polish import POLISH_FRACTION, polish
from .problem import DesignSpace, Evaluation, Evaluator
from .result import Front, OptimizationResult, _scalar
from .specs import (
    MAX_CONSTRAINTS,
    MAX_OBJECTIVES,
    MAX_VARIABLES,
    Constraint,
    Objective,
    Variable,
    parse_constraint,
    parse_objective,
    parse_variable,
)

__all__ = [
    "DEFAULT_POP_SIZE",
    "MAX_BUDGET",
    "Front",
    "OptimizationResult",
    "check_pick",
    "optimize",
    "parse_across",
]

#: the largest budget (designs) a run accepts: 10^7 designs is hours on two cores
MAX_BUDGET = 10_000_000
#: the population of a generation (fewer when the budget is smaller)
DEFAULT_POP_SIZE = 100
#: the largest number of parameter draws per design
MAX_SAMPLES = 10_000
#: a front whose designs differ by at most this (relative) in every objective is one point
SINGLE_POINT_RTOL = 1e-3
#: what the search sees for an undefined objective (minimised): worse than any metric
_UNDEFINED = 1e12
#: with constraints, the share of the evolution's generations spent refining the feasible
#: front under plain constraint domination, after the search with the violation as an
#: objective (see :func:`_search`)
REFINE_FRACTION = 0.5


def check_pick(rule: str, variables, objectives, experiment: str = "forward") -> str:
    """Refuse a ``--pick`` rule before any work: ``knee``, or ``max:NAME`` / ``min:NAME`` with
    NAME a real variable, an objective or a metric of the experiment (``METRIC@mean``,
    ``@q05``, ``@q95`` with an uncertainty)."""
    if rule == "knee":
        return rule
    experiment, variables, objectives, _ = _resolve(variables, objectives, (), experiment)
    metrics = EXPERIMENTS[experiment].metrics
    names = ({v.name for v in variables if not v.categorical} | {o.name for o in objectives}
             | set(metrics) | {f"{m}@{s}" for m in metrics for s in ("mean", "q05", "q95")})
    sense, _, name = rule.partition(":")
    if sense not in ("max", "min") or name not in names:
        raise ParameterError(f"--pick {rule!r} is invalid: expected knee, max:NAME or min:NAME "
                             f"with NAME a variable, objective or metric "
                             f"({', '.join(sorted(n for n in names if '@' not in n))})")
    return rule


def parse_across(spec: str | None, options: ModelOptions) -> list[tuple[str, ModelOptions]]:
    """``KEY=v1,v2`` -> ``[("KEY=v1", options with KEY=v1), ...]`` (any model option);
    ``None`` -> ``[("", options)]``."""
    if spec is None:
        return [("", options)]
    from ..io import apply_option
    key, eq, rest = spec.partition("=")
    key = key.strip()
    values = [v.strip() for v in rest.split(",") if v.strip()]
    if not eq or not key or not values:
        raise ParameterError(f"--across {spec!r} is invalid: expected OPTION=v1,v2 (e.g. "
                             "stopper=reset,contact)")
    if len(set(values)) != len(values):
        raise ParameterError(f"--across {spec!r} is invalid: a value is listed twice")
    return [(f"{key}={v}", apply_option(options, key, v, source=None)) for v in values]


def _resolve(variables, objectives, constraints, experiment):
    exp = EXPERIMENTS.get(experiment) or next(
        (e for e in EXPERIMENTS.values() if experiment in e.aliases), None)
    if exp is None:
        raise ParameterError(f"experiment {experiment!r} is invalid: valid choices are "
                             f"{', '.join(EXPERIMENTS)}")
    variables = [parse_variable(v) for v in variables]
    objectives = [parse_objective(o, exp.name) for o in objectives]
    constraints = [parse_constraint(c, exp.name) for c in constraints]
    if not variables:
        raise ParameterError("give at least one --var NAME=LO:HI")
    if not objectives:
        raise ParameterError("give at least one --objective max:METRIC or min:METRIC")
    for what, items, cap in (("--var", variables, MAX_VARIABLES),
                             ("--objective", objectives, MAX_OBJECTIVES),
                             ("--constraint", constraints, MAX_CONSTRAINTS)):
        if len(items) > cap:
            raise ParameterError(f"{what} is given {len(items)} times: at most {cap}")
    names = [o.name for o in objectives]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ParameterError(f"--objective {dup[0]} is given twice")
    return exp.name, variables, objectives, constraints


def _count(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} = {value!r} is invalid: must be an integer in [{lo}, {hi}]")
    if not lo <= int(value) <= hi:
        raise ParameterError(f"{name} = {int(value)} is invalid: must be an integer in "
                             f"[{lo}, {hi}]")
    return int(value)


def optimize(variables: Sequence[str | Variable], objectives: Sequence[str | Objective],
             constraints: Sequence[str | Constraint] = (), *, fish: Fish | None = None,
             gait: Gait | None = None, options: ModelOptions | None = None,
             experiment: str = "forward", across: str | None = None, budget: int = 2000,
             pop_size: int = DEFAULT_POP_SIZE, seed: int = 0, uncertainty=None,
             samples: int = 200, reference: Mapping[str, float] | None = None,
             engine: str = "fast", explore: float = 0.25,
             progress: Callable[[int, int], None] | None = None) -> OptimizationResult:
    """Optimise a design over ``variables`` for ``objectives`` subject to ``constraints``.

    Parameters
    ----------
    variables, objectives, constraints
        Text forms of :mod:`labriform.optimize.specs` (``"K_S=1e-6:1e-3:log"``,
        ``"max:speed_m_s"``, ``"max_feathering_deg<=30"``) or their dataclasses.
    fish, gait, options
        The base design (default: the paper's JF1 fish, the default gait and options).
    experiment
        ``forward`` (alias ``swim``), ``turn`` or ``anchored``: whose metrics are scored.
    across
        ``"OPTION=v1,v2"``: one front per value of a model option (same seed for each),
        each front's designs then checked under every other reading (``Front.robust``).
    budget
        Designs evaluated per reading, at most (the uncertainty's draws not counted).
    pop_size, seed
        Population per generation; the seed makes the run reproducible (same seed, same
        front).
    uncertainty, samples
        A :class:`labriform.uncertainty.ParameterUncertainty` (an identification's fit):
        ``samples`` parameter draws (the same for every design, in the fit's coordinates)
        propagated to every Pareto design (``Front.propagated``) and, for an ``@mean`` /
        ``@qNN`` objective, to every design the optimiser evaluates.
    reference
        Hypervolume reference point, objective name -> value in its unit (default: see
        :mod:`labriform.optimize.front`).
    explore
        The fraction of the budget spent on an initial Sobol' sample before evolution
        (see :func:`_search`).
    progress
        ``progress(done, total)`` after each generation (designs, over all readings).
    """
    import time
    t0 = time.perf_counter()
    fish = fish or paper_fish("JF1")
    gait = gait or Gait()
    options = options or ModelOptions()
    experiment, variables, objectives, constraints = _resolve(variables, objectives,
                                                              constraints, experiment)
    budget = _count("--budget", budget, 1, MAX_BUDGET)
    pop_size = _count("--pop-size", pop_size, 2, 100_000)
    seed = _count("--seed", seed, 0, 2**32 - 1)
    if not (isinstance(explore, (int, float)) and 0.0 <= explore <= 1.0):
        raise ParameterError(f"explore = {explore!r} is invalid: must be in [0, 1]")
    readings = parse_across(across, options)
    space = DesignSpace(variables, fish)
    draws = None
    samples = _count("--samples", samples, 2, MAX_SAMPLES)
    if uncertainty is not None:
        draws = _checked_draws(uncertainty, samples, seed)
    elif any(o.statistic for o in objectives):
        raise ParameterError(f"--objective {next(o for o in objectives if o.statistic).text()} "
                             "needs --uncertainty FITTED.toml (an identification's output)")
    if reference is not None:
        if set(reference) != {o.name for o in objectives}:
            raise ParameterError(f"--reference needs one value per objective "
                                 f"({', '.join(o.name for o in objectives)}); got "
                                 f"{', '.join(sorted(reference)) or 'none'}")
    fronts = []
    done_before = 0
    total = budget * len(readings)
    evaluators = []
    for label, opts in readings:
        ev = Evaluator(space, objectives, constraints, gait=gait, options=opts,
                       experiment=experiment, engine=engine, draws=draws)

        def tick(n, _base=done_before):
            if progress is not None:
                progress(min(_base + n, total), total)
        _search(ev, budget, pop_size, seed, len(objectives), tick, explore)
        evaluators.append(ev)
        fronts.append(_front(ev, label, opts, objectives, reference))
        done_before += budget
    if draws is not None:
        fronts = [_propagate(f, ev) for f, ev in zip(fronts, evaluators)]
    if len(fronts) > 1:
        fronts = _cross_check(fronts, evaluators)
    return OptimizationResult(tuple(fronts), tuple(variables), tuple(objectives),
                              tuple(constraints), experiment, fish, gait, seed, budget,
                              samples if draws is not None else 0,
                              time.perf_counter() - t0)


def _checked_draws(uncertainty, samples: int, seed: int) -> dict:
    """The parameter draws, refused when a parameter the fit leaves undetermined would be
    drawn outside its valid range (a huge variance in its fit coordinates)."""
    import warnings

    from ..designspace import bound
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # exp overflow: reported below
        draws = uncertainty.sample(samples, seed)
    for name, v in draws.items():
        out = int(np.count_nonzero(~bound(name).mask(v)))
        if out:
            j = list(uncertainty.names).index(name)
            sd = math.sqrt(max(float(uncertainty.covariance[j, j]), 0.0))
            raise ParameterError(
                f"--uncertainty: {out} of {samples} draws of {name} fall outside its valid "
                f"range {bound(name).range_text()} (std of {'ln ' if uncertainty.log[j] else ''}"
                f"{name} = {sd:.3g}): the fit leaves {name} undetermined; refit with data that "
                "constrain it, or fix it")
    return draws


def _search(ev: Evaluator, budget: int, pop_size: int, seed: int, n_obj: int, tick,
            explore: float) -> None:
    """Explore, then evolve; at most ``budget`` designs.

    First a scrambled Sobol' sample of about ``explore x budget`` designs (a power of 2, at
    least one population) covers the whole space, evenly in every pair of variables (a Latin
    hypercube is even only along each one: the narrow band below was then found for 9 of 10
    seeds, with Sobol' for 18 of 20); the rest of the budget goes to pymoo's NSGA-II (or, with one objective
    and no constraint, GA) in generations of ``pop_size``, seeded with the best of the
    hypercube.

    With constraints, the total violation is one more objective of the search (pymoo's
    ``ConstraintsAsObjective``), and the seeds are the non-dominated designs in (violation,
    objectives). Why: a feasible region can be a narrow band (under ``stopper=contact`` with
    ``max_feathering_deg<=30``, above 2 Hz only ~0.06 decades of K_S, with the fastest
    designs of the front in it); under plain constraint domination a feasible population
    drops the near-feasible fast designs beside the band and seldom reaches it, while as
    objectives they stay in the running until their offspring cross into it. The last
    :data:`REFINE_FRACTION` of the generations then refine the feasible front under plain
    constraint domination (NSGA-II or GA), seeded with the best feasible designs found. Only
    feasible designs enter the front, whatever the search kept.
    """
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from scipy.stats import qmc
    xl, xu = ev.space.bounds
    pop = min(pop_size, budget)
    # a power of 2 keeps the Sobol' points balanced in every projection
    n0 = min(budget, max(pop, 2 ** max(0, round(math.log2(max(1.0, explore * budget))))))
    sobol = qmc.Sobol(d=ev.space.n_var, scramble=True, seed=np.random.default_rng(seed))
    with warnings.catch_warnings():     # a budget-capped n0 that is no power of 2 is fine
        warnings.simplefilter("ignore", UserWarning)
        X0 = qmc.scale(sobol.random(n0), xl, xu)
    first = ev(X0)
    tick(ev.n_evaluations)
    # the last generation may be partly run: its surplus rows are not evaluated (below), so
    # a run spends its whole budget
    # the end of the budget goes to the local search around the front (:mod:`.polish`)
    n_polish = int(round(POLISH_FRACTION * (budget - n0)))
    evo_budget = budget - n_polish
    n_gen = -(-(evo_budget - n0) // pop)
    if n_gen == 0:
        polish(ev, budget - ev.n_evaluations, pop, seed, tick)
        return
    n_constr = 1 + len(ev.constraints)

    class _Problem(Problem):
        def __init__(self):
            super().__init__(n_var=ev.space.n_var, n_obj=n_obj, n_ieq_constr=n_constr,
                             xl=xl, xu=xu)

        def _evaluate(self, x, out, *args, **kwargs):
            # the generation count keeps a run within the budget; should pymoo still ask for
            # more new designs, the surplus rows are not run (infeasible, not archived)
            new = sum(1 for r in x if r.tobytes() not in ev._seen)
            left = evo_budget - ev.n_evaluations
            F = np.zeros((x.shape[0], n_obj))
            G = np.ones((x.shape[0], n_constr))
            m = x.shape[0] if new <= left else _rows_within(x, ev, left)
            if m:
                e = ev(x[:m])
                F[:m], G[:m] = e.F, e.G
                # undefined objectives (status not ok): the worst, so that as objectives
                # (with constraints) they never look good; ranked by violation otherwise
                F[:m][G[:m, 0] > 0] = _UNDEFINED
            out["F"], out["G"] = F, G

    class _Tick(Callback):
        def notify(self, algorithm):
            tick(ev.n_evaluations)

    relax = bool(ev.constraints)
    seeds = X0[_best(first, pop, with_violation=relax)]
    problem = _Problem()
    if n_obj >= 2 or relax:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        algo = NSGA2(pop_size=pop, sampling=seeds, eliminate_duplicates=True)
    else:
        from pymoo.algorithms.soo.nonconvex.ga import GA
        algo = GA(pop_size=pop, sampling=seeds, eliminate_duplicates=True)
    n_ref = int(round(REFINE_FRACTION * n_gen)) if relax else 0
    if relax:
        from pymoo.constraints.as_obj import ConstraintsAsObjective
        problem = ConstraintsAsObjective(problem)
    # generation 1 is the seeds (already evaluated: looked up, not rerun)
    if n_gen - n_ref > 0:
        minimize(problem, algo, ("n_gen", n_gen - n_ref + 1), seed=seed, verbose=False,
                 callback=_Tick(), copy_algorithm=True)
    if n_ref > 0:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.algorithms.soo.nonconvex.ga import GA
        a = ev.archive
        cls = NSGA2 if n_obj >= 2 else GA
        algo = cls(pop_size=pop, sampling=a.X[_best(a, pop)], eliminate_duplicates=True)
        minimize(_Problem(), algo, ("n_gen", n_ref + 1), seed=seed + 1, verbose=False,
                 callback=_Tick(), copy_algorithm=True)
    polish(ev, budget - ev.n_evaluations, pop, seed, tick)


def _rows_within(x: np.ndarray, ev: Evaluator, left: int) -> int:
    """How many leading rows of ``x`` fit in ``left`` new evaluations."""
    new = 0
    for m, r in enumerate(x):
        if r.tobytes() not in ev._seen:
            if new == left:
                return m
            new += 1
    return x.shape[0]


def _best(e: Evaluation, k: int, with_violation: bool = False) -> np.ndarray:
    """Indices of the ``k`` best designs of ``e``: by non-dominated rank of the objectives
    among the feasible designs (``with_violation``: of (violation, objectives) among the
    designs whose status is ok), then the rest by total violation."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    pool = np.flatnonzero(e.G[:, 0] <= 0 if with_violation else e.feasible)
    A = np.column_stack([e.violation[pool], e.F[pool]]) if with_violation else e.F[pool]
    order = []
    if pool.size:
        if A.shape[1] == 1:
            order = list(pool[np.argsort(A[:, 0], kind="stable")])
        else:
            for front in NonDominatedSorting().do(A):
                order += list(pool[np.sort(front)])
                if len(order) >= k:
                    break
    if len(order) < k:
        rest = np.setdiff1d(np.arange(e.X.shape[0]), pool)
        order += list(rest[np.argsort(e.violation[rest], kind="stable")])
    return np.asarray(order[:k], dtype=int)


def _front(ev: Evaluator, label: str, opts: ModelOptions, objectives, reference) -> Front:
    a = ev.archive
    feas = np.flatnonzero(a.feasible)
    n_obj = len(objectives)
    if feas.size == 0:
        i = int(np.argmin(a.violation))
        least = {**{k: _scalar(v[0]) for k, v in ev.space.labelled(a.X[i:i + 1]).items()},
                 **{k: _scalar(v[i]) for k, v in a.metrics.items()},
                 "status": STATUS[int(a.status[i])][0], "violation": float(a.violation[i])}
        empty = np.zeros(0)
        return Front(label, opts, a.X[:0], {k: empty for k in ev.space.labelled(a.X[:0])},
                     {}, {k: empty for k in a.metrics}, {k: empty for k in a.objectives},
                     a.status[:0], 0.0, {}, ev.n_evaluations, 0, least)
    Ff = a.F[feas]
    if n_obj == 1:
        pick = feas[[int(np.argmin(Ff[:, 0]))]]
    else:
        pick = feas[non_dominated(Ff)]
    if reference is None:
        ref = default_reference(Ff)
    else:
        ref = oriented(objectives, reference)
    F = a.F[pick]
    hv = hypervolume(F, ref)
    X = a.X[pick]
    note = ""
    spread = np.ptp(a.F[pick], axis=0) / np.maximum(np.abs(a.F[pick]).max(axis=0), 1e-300)
    if n_obj >= 2 and (pick.size == 1 or np.all(spread <= SINGLE_POINT_RTOL)):
        note = ("the objectives peak at the same design: the front is a single point "
                "(no trade-off between them over these variables)"
                + ("" if pick.size == 1 else f"; its {pick.size} designs differ by at most "
                   f"{100 * SINGLE_POINT_RTOL:g} % in every objective"))
    return Front(
        reading=label, options=opts, X=X, values=ev.space.labelled(X),
        columns=ev.space.columns(X), metrics={k: v[pick] for k, v in a.metrics.items()},
        objectives={k: v[pick] for k, v in a.objectives.items()}, status=a.status[pick],
        hypervolume=hv, reference_point={o.name: float(o.sign * r)
                                         for o, r in zip(objectives, ref)},
        n_evaluations=ev.n_evaluations, feasible_count=int(feas.size), note=note)


def _propagate(front: Front, ev: Evaluator) -> Front:
    """Mean and 5-95 % band of every metric of the front's designs over the draws."""
    if not front.feasible:
        return front
    metrics, status = ev.under_draws(front.X)
    out = {}
    for m, v in metrics.items():
        v = np.where(status == 0, v, np.nan)
        with np.errstate(invalid="ignore"):
            out[m] = {"mean": np.nanmean(v, axis=1) if np.any(np.isfinite(v)) else
                      np.full(v.shape[0], np.nan),
                      "q05": np.nanquantile(v, 0.05, axis=1),
                      "q95": np.nanquantile(v, 0.95, axis=1)}
    return replace(front, propagated=out)


def _cross_check(fronts: list[Front], evaluators: list[Evaluator]) -> list[Front]:
    """Mark each front's designs that no design of any other reading's front dominates when
    both are run under that reading (the designs the readings agree on)."""
    out = []
    for i, f in enumerate(fronts):
        if not f.feasible:
            out.append(f)
            continue
        robust = np.ones(f.size, dtype=bool)
        for j, g in enumerate(fronts):
            if j == i:
                continue
            ev = evaluators[j]
            if not g.feasible:
                robust[:] = False
                continue
            metrics, status = ev._run(ev.space.columns(f.X))
            mine = ev.score(f.X, metrics, status,
                            ev.under_draws(f.X) if any(o.statistic for o in ev.objectives)
                            else None)
            theirs = np.column_stack([o.sign * g.objectives[o.name] for o in ev.objectives])
            for k in range(f.size):
                if not mine.feasible[k]:
                    robust[k] = False
                    continue
                a = mine.F[k]
                dominated = np.any(np.all(theirs <= a + 1e-12 * np.abs(a), axis=1)
                                   & np.any(theirs < a - 1e-12 * np.abs(a), axis=1))
                robust[k] &= not dominated
        out.append(replace(f, robust=robust))
    return out

