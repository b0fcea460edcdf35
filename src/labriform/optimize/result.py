"""The answer of an optimisation, per model reading and as a whole: :class:`Front`,
:class:`OptimizationResult` (the Pareto sets, a picked design, netCDF / JSON / figure data).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..designspace import EXPERIMENTS
from ..params import Fish, Gait, ModelOptions, ParameterError
from .front import knee_index
from .problem import DesignSpace
from .specs import Constraint, Objective, Variable

__all__ = ["Front", "OptimizationResult"]


@dataclass(frozen=True)
class Front:
    """The Pareto set of one model reading.

    ``values`` (variable -> (n,), in the variable's unit; a material by name), ``columns``
    (the design columns the engine ran: ``K_S``, ``K_D`` from eq 33 included), ``metrics``
    (every metric of the experiment), ``objectives`` (objective column -> (n,), in its own
    sense), ``propagated`` (with an uncertainty: metric -> {"mean", "q05", "q95"} -> (n,)),
    ``hypervolume`` of the front with ``reference_point`` (objective -> value, own unit and
    sense). Infeasible problems have an empty front and ``least_violating`` (one design's
    values, metrics and total violation).
    """

    reading: str
    options: ModelOptions
    X: np.ndarray
    values: dict
    columns: dict
    metrics: dict
    objectives: dict
    status: np.ndarray
    hypervolume: float
    reference_point: dict
    n_evaluations: int
    feasible_count: int
    least_violating: dict | None = None
    propagated: dict = field(default_factory=dict)
    robust: np.ndarray | None = None
    note: str = ""

    @property
    def size(self) -> int:
        return int(self.X.shape[0])

    @property
    def feasible(self) -> bool:
        return self.size > 0

    def row(self, i: int) -> dict:
        """Design ``i`` of the front: every variable, objective and metric by name."""
        d = {k: _scalar(v[i]) for k, v in self.values.items()}
        d.update({k: _scalar(v[i]) for k, v in self.objectives.items()})
        d.update({k: _scalar(v[i]) for k, v in self.metrics.items() if k not in d})
        for m, stats in self.propagated.items():
            for s, v in stats.items():
                d[f"{m}@{s}"] = _scalar(v[i])
        if self.robust is not None:
            d["robust"] = bool(self.robust[i])
        return d


def _scalar(v):
    if isinstance(v, (np.floating, float)):
        return float(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


@dataclass(frozen=True)
class OptimizationResult:
    """Fronts (one per model reading) of a design problem, with what defined it."""

    fronts: tuple[Front, ...]
    variables: tuple[Variable, ...]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...]
    experiment: str
    fish: Fish
    gait: Gait
    seed: int
    budget: int
    n_samples: int = 0
    elapsed_s: float = 0.0

    @property
    def front(self) -> Front:
        """The first (or only) reading's front."""
        return self.fronts[0]

    @property
    def n_evaluations(self) -> int:
        return sum(f.n_evaluations for f in self.fronts)

    @property
    def feasible(self) -> bool:
        return all(f.feasible for f in self.fronts)

    def pick(self, rule: str = "knee", front: Front | None = None) -> dict:
        """One design of a front: ``knee`` (nearest the ideal point, objectives scaled over
        the front) or ``max:NAME`` / ``min:NAME`` (a variable, objective or metric)."""
        f = front or self.front
        if not f.feasible:
            raise ParameterError("no feasible design to pick (the problem is infeasible)")
        if rule == "knee":
            F = np.column_stack([o.sign * f.objectives[o.name] for o in self.objectives])
            return f.row(knee_index(F))
        sense, _, name = rule.partition(":")
        cols = {**f.metrics, **f.objectives, **{k: v for k, v in f.values.items()
                                               if np.asarray(v).dtype.kind == "f"}}
        for m, stats in f.propagated.items():
            cols.update({f"{m}@{s}": v for s, v in stats.items()})
        if sense not in ("max", "min") or name not in cols:
            raise ParameterError(f"--pick {rule!r} is invalid: expected knee, max:NAME or "
                                 f"min:NAME with NAME one of {', '.join(sorted(cols))}")
        v = np.asarray(cols[name], dtype=float)
        if not np.any(np.isfinite(v)):
            raise ParameterError(f"--pick {rule!r}: {name} is undefined on the front")
        i = int(np.nanargmax(v) if sense == "max" else np.nanargmin(v))
        return f.row(i)

    def picked_fish_gait(self, picked: Mapping) -> tuple[Fish, Gait]:
        """The fish and gait of a picked design (for :func:`labriform.io.dump_config`; every
        reading shares the variables and the base design)."""
        from ..designspace import design_fish_gait
        space = DesignSpace(self.variables, self.fish)
        X = space.encode({v.name: [picked[v.name]] for v in self.variables})
        cols = {k: float(v[0]) for k, v in space.columns(X).items()}
        return design_fish_gait(self.fish, self.gait, cols)

    def to_dataset(self):
        """The Pareto sets as one :class:`xarray.Dataset` (dimension ``design``; the model
        reading of each design in the ``reading`` coordinate; variables and the resolved design
        columns as coordinates; every metric and objective as data variables, with units)."""
        import xarray as xr

        from ..designspace import provenance, status_attrs
        from .specs import metric_unit
        fronts = [f for f in self.fronts if f.feasible]

        def cat(get):
            return np.concatenate([np.asarray(get(f)) for f in fronts]) if fronts else np.zeros(0)
        coords = {"reading": ("design", cat(lambda f: np.array([f.reading] * f.size,
                                                                dtype=object)).astype(str))}
        for v in self.variables:
            arr = cat(lambda f, v=v: f.values[v.name])
            coords[v.name] = ("design", arr.astype(str) if v.categorical else arr.astype(float),
                              {"units": v.unit, "long_name": f"design variable {v.text()}"})
        for k in (fronts[0].columns if fronts else {}):
            if k not in coords:
                coords[k] = ("design", cat(lambda f, k=k: f.columns[k]).astype(float),
                             {"units": _param_unit(k), "long_name": "design column run"})
        coords["status"] = ("design", cat(lambda f: f.status).astype(np.int8), status_attrs())
        data = {}
        metric_names = EXPERIMENTS[self.experiment].metrics
        for m in metric_names:
            data[m] = ("design", cat(lambda f, m=m: f.metrics[m]).astype(float),
                       {"units": metric_unit(m)})
        for o in self.objectives:
            key = _nc_name(o.name)
            if key not in data:
                data[key] = ("design", cat(lambda f, o=o: f.objectives[o.name]).astype(float),
                             {"units": metric_unit(o.name), "objective": o.text()})
            else:
                data[key][2]["objective"] = o.text()
        if fronts and fronts[0].propagated:
            for m, stats in fronts[0].propagated.items():
                for s in stats:
                    data[_nc_name(f"{m}@{s}")] = (
                        "design", cat(lambda f, m=m, s=s: f.propagated[m][s]).astype(float),
                        {"units": metric_unit(m),
                         "long_name": f"{s} of {m} over {self.n_samples} parameter draws"})
        if fronts and fronts[0].robust is not None:
            data["robust"] = ("design", cat(lambda f: f.robust).astype(np.int8),
                              {"long_name": "non-dominated under every model reading",
                               "flag_values": "0 1", "flag_meanings": "no yes"})
        ds = xr.Dataset(data, coords=coords)
        attrs = provenance(self.fish, self.gait, self.front.options, self.experiment, "fast")
        attrs.update({
            "title": "labriform optimize: Pareto set",
            # not "variables": scipy's netCDF writer keeps attributes as its own fields
            "design_variables": " ".join(v.text() for v in self.variables),
            "design_objectives": " ".join(o.text() for o in self.objectives),
            "design_constraints": " ".join(c.text() for c in self.constraints) or "none",
            "readings": " ".join(f.reading or "default" for f in self.fronts),
            "seed": self.seed, "budget": self.budget, "n_evaluations": self.n_evaluations,
            "n_samples": self.n_samples,
            "hypervolume": " ".join(repr(f.hypervolume) for f in self.fronts),
            "reference_point": " ".join(
                ",".join(f"{k}={v!r}" for k, v in f.reference_point.items())
                for f in self.fronts)})
        ds.attrs.update(attrs)
        return ds

    def to_dict(self, pick: str | None = "knee") -> dict:
        """JSON-ready summary: ``n_evaluations``, ``pareto`` (one entry per design: every
        variable, objective and metric by name), ``hypervolume``, ``reference_point``,
        ``picked``; with several readings also ``readings`` (the same per reading)."""
        def one(f: Front) -> dict:
            d = {"reading": f.reading or "default", "n_evaluations": f.n_evaluations,
                 "n_feasible": f.feasible_count,
                 "pareto": [f.row(i) for i in range(f.size)],
                 "hypervolume": f.hypervolume, "reference_point": f.reference_point}
            if f.note:
                d["note"] = f.note
            if not f.feasible:
                d["least_violating"] = f.least_violating
            d["picked"] = self.pick(pick, f) if (pick and f.feasible) else None
            return d
        first = one(self.front)
        out = {"n_evaluations": self.n_evaluations, **{k: v for k, v in first.items()
                                                       if k != "n_evaluations"},
               "experiment": self.experiment, "seed": self.seed, "budget": self.budget,
               "variables": [v.text() for v in self.variables],
               "objectives": [o.text() for o in self.objectives],
               "constraints": [c.text() for c in self.constraints],
               "elapsed_s": self.elapsed_s}
        if len(self.fronts) > 1:
            out["readings"] = [one(f) for f in self.fronts]
        return out

    def plot(self, ax=None):
        """The fronts in objective space (see :func:`labriform.plots.plot_front`)."""
        from ..plots import plot_front
        return plot_front(self.front_curves(), ax=ax)

    def front_curves(self) -> dict:
        """What :func:`labriform.plots.plot_front` draws: per reading the objective values of
        the front, the objectives' labels, and with uncertainty the 5-95 % bands."""
        from .specs import metric_unit
        out = {"objectives": [o.text() + f" [{metric_unit(o.name)}]" for o in self.objectives],
               "fronts": []}
        for f in self.fronts:
            pts = np.column_stack([f.objectives[o.name] for o in self.objectives]) \
                if f.feasible else np.zeros((0, len(self.objectives)))
            band = None
            if f.propagated and len(self.objectives) >= 2:
                ms = [o.metric for o in self.objectives[:2]]
                if all(m in f.propagated for m in ms):
                    band = [np.column_stack([f.propagated[m]["q05"], f.propagated[m]["q95"]])
                            for m in ms]
            out["fronts"].append({"label": f.reading or "default", "points": pts,
                                  "band": band})
        return out


def _nc_name(name: str) -> str:
    """``speed_m_s@q05`` -> ``speed_m_s_q05`` (a netCDF-friendly variable name)."""
    return name.replace("@", "_")


def _param_unit(name: str) -> str:
    from ..designspace import unit
    try:
        return unit(name)
    except (ParameterError, KeyError):
        return ""
