"""Multi-objective design optimisation (DESIGN §7 item 7; the paper's section 6 question).

A design is a point in named variables (any parameter, the gait, the joint's flexure geometry
and material through eq 33); objectives are metrics to maximise or minimise; constraints are
metric bounds, plus feasibility that is always on (a design whose status is not ok -- an
undefined metric, the servo rate limit exceeded, an invalid parameter -- is infeasible).
pymoo's NSGA-II (two or more objectives) or GA (one) feeds whole populations to the fast
engine in one batch; fronts are computed per model reading (``across``) and, given an
identification's fit, with its parameter uncertainty propagated to every Pareto design.

Example::

    from labriform.optimize import optimize
    r = optimize(["K_S=1e-6:1e-3:log", "freq=0.5:3"],
                 ["max:speed_m_s", "min:cost_of_transport"], budget=4000, seed=1)
    r.front.values["K_S"], r.front.hypervolume, r.pick("knee")

Modules: :mod:`.specs` (the text forms and their checks), :mod:`.problem` (population <->
designs, batched evaluation, archive), :mod:`.front` (non-dominated set, hypervolume, knee),
:mod:`.search` (the optimiser), :mod:`.result` (fronts, picks, outputs).
"""

from .search import (
                     DEFAULT_POP_SIZE,
                     MAX_BUDGET,
                     Front,
                     OptimizationResult,
                     check_pick,
                     optimize,
                     parse_across,
)
from .specs import (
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
                     "Constraint",
                     "Front",
                     "Objective",
                     "OptimizationResult",
                     "Variable",
                     "check_pick",
                     "optimize",
                     "parse_across",
                     "parse_constraint",
                     "parse_objective",
                     "parse_variable",
]
