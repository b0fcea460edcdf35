"""A design problem as numbers: decode a population, evaluate it in one batch, score it.

:class:`DesignSpace` maps a population matrix ``X`` (one row a design, one column a variable:
the value itself, its log10 for a ``log`` variable, a choice index in ``[0, k)`` for a
categorical one) to the design columns that :func:`labriform.sweep.evaluate_points` runs: the
flexure variables go through eq 33 (``K_S = E d h^3 / (12 l)``, ``K_D = kappa K_S``).

:class:`Evaluator` runs a whole population on the fast engine in one call, optionally under
every draw of an identification's parameter uncertainty (the same draws for every design),
and keeps every evaluation in an archive, from which the Pareto set is taken.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .. import flexure
from ..designspace import EXPERIMENTS, STATUS_CODES
from ..params import FeatheringJoint, Fish, Gait, ModelOptions, ParameterError
from .specs import FLEXURE_BOUNDS, Constraint, Objective, Variable

__all__ = ["DesignSpace", "Evaluation", "Evaluator"]

_OK = STATUS_CODES["ok"]
_GEOMETRY = ("depth_mm", "width_mm", "thickness_mm", "material")


class DesignSpace:
    """The variables of a problem over a base fish: ``X`` <-> designs.

    Flexure variables (``depth_mm``, ``width_mm``, ``thickness_mm``, ``material``, ``kappa``)
    start from the base joint read as a flexure: material FLX980 unless ``material`` varies,
    width 4 mm and thickness 1 mm (the paper's), and the depth that gives the base ``K_S``
    with them (eq 33 inverted: JF1 -> 0.5 mm). ``K_D = kappa K_S`` with ``kappa`` the
    variable, else the material's when ``material`` varies, else the base joint's.
    """

    def __init__(self, variables: Sequence[Variable], fish: Fish):
        self.variables = tuple(variables)
        names = [v.name for v in self.variables]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ParameterError(f"--var {dup[0]} is given twice; give each variable once")
        self.fish = fish
        flex = [n for n in names if n in FLEXURE_BOUNDS or n == "material"]
        self.flexure = bool(flex)
        if flex and not isinstance(fish.joint, FeatheringJoint):
            raise ParameterError(f"--var {flex[0]} needs a feathering joint (the base joint is "
                                 "rigid): give --joint JF1 or a [joint] with K_S, K_D")
        geometry = [n for n in names if n in _GEOMETRY]
        if geometry and "K_S" in names:
            raise ParameterError(f"--var K_S and --var {geometry[0]} both set the joint "
                                 "stiffness (eq 33): vary one of them")
        if "kappa" in names and "K_D" in names:
            raise ParameterError("--var kappa and --var K_D both set the joint damping "
                                 "(K_D = kappa K_S): vary one of them")
        if self.flexure:
            j = fish.joint
            self._base_material = flexure.FLX980
            if j.K_S <= 0:
                raise ParameterError("--var " + flex[0] + " needs a base joint with K_S > 0")
            self._base_depth = flexure.depth_for_spring_constant(self._base_material, j.K_S)
            self._base_kappa = j.kappa

    # ------------------------------------------------------------------ encoding
    @property
    def n_var(self) -> int:
        return len(self.variables)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(xl, xu)`` of the encoded variables."""
        lo, hi = [], []
        for v in self.variables:
            if v.categorical:
                lo.append(0.0)
                hi.append(float(len(v.choices)))
            elif v.log:
                lo.append(math.log10(v.lo))
                hi.append(math.log10(v.hi))
            else:
                lo.append(v.lo)
                hi.append(v.hi)
        return np.array(lo), np.array(hi)

    def values(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """The variables' values in their units (a categorical one as its choice index)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        out = {}
        for j, v in enumerate(self.variables):
            x = X[:, j]
            if v.categorical:
                out[v.name] = np.clip(np.floor(x), 0, len(v.choices) - 1).astype(int)
            elif v.log:
                out[v.name] = np.clip(10.0 ** x, v.lo, v.hi)
            else:
                out[v.name] = np.clip(x, v.lo, v.hi)
        return out

    def encode(self, values: Mapping[str, Sequence]) -> np.ndarray:
        """The inverse of :meth:`values` (a categorical value as its index or its name)."""
        cols = []
        for v in self.variables:
            x = np.asarray(values[v.name])
            if v.categorical:
                idx = (np.array([v.choices.index(s) for s in x.ravel()]) if x.dtype.kind in "US"
                       else x.astype(float))
                cols.append(np.asarray(idx, dtype=float) + 0.5)
            else:
                x = x.astype(float)
                cols.append(np.log10(x) if v.log else x)
        return np.column_stack(cols)

    def columns(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Design columns for :func:`labriform.sweep.evaluate_points` (parameters SI, ``freq``
        Hz, ``amplitude`` deg), the flexure variables resolved through eq 33."""
        vals = self.values(X)
        cols = {k: np.asarray(v, dtype=float) for k, v in vals.items()
                if k not in FLEXURE_BOUNDS and k != "material"}
        if not self.flexure:
            return cols
        n = next(iter(vals.values())).size
        if "material" in vals:
            mats = [flexure.MATERIALS[c] for c in self._choices("material")]
            E = np.array([m.E for m in mats])[vals["material"]]
            kappa_m = np.array([m.kappa for m in mats])[vals["material"]]
        else:
            E = np.full(n, self._base_material.E)
            kappa_m = np.full(n, self._base_kappa)
        mm = 1e-3
        depth = vals["depth_mm"] * mm if "depth_mm" in vals else np.full(n, self._base_depth)
        width = vals["width_mm"] * mm if "width_mm" in vals else np.full(n, flexure.JOINT_WIDTH)
        thick = (vals["thickness_mm"] * mm if "thickness_mm" in vals
                 else np.full(n, flexure.JOINT_THICKNESS))
        if any(k in vals for k in _GEOMETRY):
            K_S = E * width * thick**3 / (12.0 * depth)  # eq 33
        else:
            K_S = np.full(n, self.fish.joint.K_S)
        kappa = vals["kappa"] if "kappa" in vals else kappa_m
        cols["K_S"] = K_S
        if "K_D" not in cols:
            cols["K_D"] = kappa * K_S
        return cols

    def _choices(self, name: str) -> tuple[str, ...]:
        return next(v.choices for v in self.variables if v.name == name)

    def labelled(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """The variables' values for output: a categorical one by its choice's name."""
        vals = self.values(X)
        return {v.name: (np.array(v.choices, dtype=object)[vals[v.name]] if v.categorical
                         else vals[v.name]) for v in self.variables}


@dataclass
class Evaluation:
    """The scores of evaluated designs (n rows): objective values ``F`` (n, m) oriented for
    minimisation (a maximised metric negated), constraint violations ``G`` (n, k + 1; the
    first column says whether the status is not ok), the raw ``metrics`` (name -> (n,)), the
    objective columns in their own sense (``objectives``), the per-design ``status``, and the
    encoded designs ``X``."""

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    metrics: dict
    objectives: dict
    status: np.ndarray

    @property
    def violation(self) -> np.ndarray:
        """Total constraint violation (0: feasible)."""
        return self.G.clip(0.0, None).sum(axis=1)

    @property
    def feasible(self) -> np.ndarray:
        return self.violation <= 0.0

    def take(self, idx) -> Evaluation:
        """The rows ``idx`` of this evaluation."""
        idx = np.asarray(idx, dtype=int)
        return Evaluation(X=self.X[idx], F=self.F[idx], G=self.G[idx],
                          metrics={k: v[idx] for k, v in self.metrics.items()},
                          objectives={k: v[idx] for k, v in self.objectives.items()},
                          status=self.status[idx])

    @staticmethod
    def concat(parts: Sequence[Evaluation]) -> Evaluation:
        return Evaluation(
            X=np.concatenate([p.X for p in parts]), F=np.concatenate([p.F for p in parts]),
            G=np.concatenate([p.G for p in parts]),
            metrics={k: np.concatenate([p.metrics[k] for p in parts]) for k in parts[0].metrics},
            objectives={k: np.concatenate([p.objectives[k] for p in parts])
                        for k in parts[0].objectives},
            status=np.concatenate([p.status for p in parts]))


class Evaluator:
    """Runs populations of a :class:`DesignSpace` through the fast engine, one batch each.

    ``draws`` (name -> (S,) values, from :meth:`labriform.uncertainty.ParameterUncertainty.
    sample`) are the parameter draws an ``@mean`` / ``@qNN`` objective is taken over: each
    design is then run once as given and once per draw (S + 1 runs). Every evaluation is kept
    (:attr:`archive`); :attr:`n_evaluations` counts designs, not runs.
    """

    def __init__(self, space: DesignSpace, objectives: Sequence[Objective],
                 constraints: Sequence[Constraint] = (), *, gait: Gait, options: ModelOptions,
                 experiment: str = "forward", engine: str = "fast",
                 draws: Mapping[str, np.ndarray] | None = None):
        self.space = space
        self.objectives = tuple(objectives)
        self.constraints = tuple(constraints)
        self.gait, self.options = gait, options
        self.experiment = EXPERIMENTS[experiment].name
        self.engine = engine
        self.draws = {k: np.asarray(v, dtype=float) for k, v in (draws or {}).items()}
        needs = [o.name for o in self.objectives if o.statistic]
        if needs and not self.draws:
            raise ParameterError(f"--objective {needs[0]} needs parameter draws: give "
                                 "--uncertainty FITTED.toml (an identification's output)")
        self.n_draws = next(iter(self.draws.values())).size if self.draws else 0
        self._parts: list[Evaluation] = []
        self._seen: dict[bytes, int] = {}   # a design's encoded row -> its archive index
        self.n_evaluations = 0
        self.n_runs = 0

    def _run(self, cols: Mapping[str, np.ndarray]) -> tuple[dict, np.ndarray]:
        from ..sweep import evaluate_points
        ds = evaluate_points(cols, fish=self.space.fish, gait=self.gait, options=self.options,
                             experiment=self.experiment, engine=self.engine)
        self.n_runs += ds.sizes["design"]
        return ({k: ds[k].values.astype(float) for k in ds.data_vars},
                ds["status"].values.astype(np.int8))

    def under_draws(self, X: np.ndarray) -> tuple[dict, np.ndarray]:
        """Every design of ``X`` under every draw: metrics (name -> (n, S)) and status (n, S)."""
        cols = self.space.columns(X)
        n = np.atleast_2d(X).shape[0]
        clash = sorted(set(cols) & set(self.draws))
        if clash:
            raise ParameterError(f"--var {clash[0]} is also an uncertain parameter of the "
                                 "identification: a variable cannot also be drawn")
        S = self.n_draws
        rep = {k: np.repeat(v, S) for k, v in cols.items()}
        rep.update({k: np.tile(v, n) for k, v in self.draws.items()})
        metrics, status = self._run(rep)
        return ({k: v.reshape(n, S) for k, v in metrics.items()}, status.reshape(n, S))

    def __call__(self, X: np.ndarray) -> Evaluation:
        """Score the designs of ``X``; a design evaluated before is looked up, not rerun
        (nor counted again)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        keys = [row.tobytes() for row in X]
        first: dict[bytes, int] = {}        # each design not seen before, once, in order
        for i, k in enumerate(keys):
            if k not in self._seen:
                first.setdefault(k, i)
        new = list(first.values())
        if new:
            Xn = X[new]
            metrics, status = self._run(self.space.columns(Xn))
            drawn = None
            if any(o.statistic for o in self.objectives):
                drawn = self.under_draws(Xn)
            ev = self.score(Xn, metrics, status, drawn)
            for k, i in enumerate(new):
                self._seen[keys[i]] = self.n_evaluations + k
            self._parts.append(ev)
            self.n_evaluations += Xn.shape[0]
        return self.archive.take([self._seen[k] for k in keys])

    def score(self, X, metrics, status, drawn=None) -> Evaluation:
        """Objectives and violations of evaluated designs (see :class:`Evaluation`)."""
        n = X.shape[0]
        obj = {}
        for o in self.objectives:
            if not o.statistic:
                obj[o.name] = metrics[o.metric]
                continue
            vals, st = drawn[0][o.metric], drawn[1]
            vals = np.where(st == _OK, vals, np.nan)   # a draw that failed undefines the stat
            with np.errstate(invalid="ignore"):
                obj[o.name] = (vals.mean(axis=1) if o.statistic == "mean"
                               else np.quantile(vals, o.quantile, axis=1))
        F = np.column_stack([o.sign * obj[o.name] for o in self.objectives])
        bad = (status != _OK) | ~np.all(np.isfinite(F), axis=1)
        G = np.zeros((n, 1 + len(self.constraints)))
        G[:, 0] = bad.astype(float)
        for k, c in enumerate(self.constraints):
            G[:, 1 + k] = c.violation(metrics[c.metric])
        F = np.where(np.isfinite(F), F, 0.0)   # infeasible rows: ranked by violation only
        return Evaluation(X=X, F=F, G=G, metrics=metrics, objectives=obj, status=status)

    @property
    def archive(self) -> Evaluation:
        """Every design evaluated so far."""
        if not self._parts:
            raise RuntimeError("nothing evaluated yet")
        if len(self._parts) > 1:
            self._parts = [Evaluation.concat(self._parts)]
        return self._parts[0]
