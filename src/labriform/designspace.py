"""The design-space vocabulary every layer above shares (DESIGN §1, layer ``designspace``).

One place for:

* the names a design may vary: any flat parameter of :class:`labriform.params.Fish`
  (:data:`labriform.params.PARAMETER_NAMES`, SI units) and the gait names (:data:`GAIT_NAMES`:
  ``freq`` [Hz], ``amplitude`` [deg], ``pr`` [1], with their unit-suffixed aliases);
* the experiments and the metrics each reports (:data:`EXPERIMENTS`, the one registry the
  engines, sweeps, identification, the CLI and the tests read), with their units
  (:data:`UNITS`);
* a design -> ``(fish, gait)`` (:func:`design_fish_gait`: ``K_S`` keeps the joint's ``kappa``
  unless ``K_D`` is given, paper section 5);
* grids <-> flat columns <-> :class:`xarray.Dataset` (:func:`grid_columns`,
  :func:`grid_dataset`, :func:`parse_grid`) and the provenance attributes of a result
  (:func:`provenance`).

It sits just above :mod:`labriform.params` and below the physics, the engines and the analysis,
so it imports nothing but ``params``, ``_version``, numpy and xarray.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from ._version import __version__
from .params import PARAMETER_NAMES, Fish, Gait, ModelOptions, ParameterError

__all__ = ["Experiment", "EXPERIMENTS", "METRICS", "GAIT_NAMES", "UNITS", "STATUS",
           "STATUS_CODES", "metric_status", "status_attrs", "experiment", "canonical_name", "unit",
           "design_fish_gait", "parse_grid", "grid_columns", "grid_dataset", "points_dataset",
           "provenance"]


@dataclass(frozen=True)
class Experiment:
    """One of the paper's experiments (sections 4.1, 4.4; DESIGN §3 item 15).

    name
        Canonical name (``forward``, ``turn``, ``anchored``).
    metrics
        The scalar metrics it reports, in order (names carry their unit where it is not SI).
    n_cycles
        Default number of cycles in the metric window.
    settles
        Whether a settle time precedes the window (the swimming experiments: 30 s from rest).
    code
        Stable small integer identifying it to the compiled fast engine.
    aliases
        Other names accepted for it (``swim`` for ``forward``, as the CLI command is called;
        ``turning`` for ``turn``, as measurement files name it).
    """

    name: str
    metrics: tuple[str, ...]
    n_cycles: int
    settles: bool
    code: int
    aliases: tuple[str, ...] = ()
    description: str = ""


#: the experiments, by canonical name (the one registry; DESIGN §3 item 15)
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (
    Experiment("forward", ("speed_m_s", "speed_bl_s", "strouhal", "efficiency",
                           "froude_efficiency", "cost_of_transport", "max_feathering_deg"),
               n_cycles=10, settles=True, code=0, aliases=("swim",),
               description="forward swimming from rest: speed, Strouhal number, efficiencies"),
    Experiment("turn", ("turning_radius_m", "turning_period_s", "max_feathering_deg"),
               n_cycles=10, settles=True, code=1, aliases=("turning",),
               description="turning with the left fin only: turning radius and period"),
    Experiment("anchored", ("max_feathering_deg", "mean_thrust_n"),
               n_cycles=5, settles=False, code=2,
               description="anchored body: max feathering angle per cycle, mean thrust"),
)}

#: data variables returned per experiment (derived from :data:`EXPERIMENTS`)
METRICS: dict[str, tuple[str, ...]] = {k: e.metrics for k, e in EXPERIMENTS.items()}

#: gait names a design may vary, and their canonical form
GAIT_NAMES = {"freq": "freq", "freq_hz": "freq", "amplitude": "amplitude",
              "amplitude_deg": "amplitude", "pr": "pr"}

#: units of the metrics and of the gait names (parameters are SI: see :func:`unit`)
UNITS = {"speed_m_s": "m/s", "speed_bl_s": "BL/s", "strouhal": "1", "efficiency": "1",
         "froude_efficiency": "1", "cost_of_transport": "J/(kg m)", "max_feathering_deg": "deg",
         "turning_radius_m": "m", "turning_period_s": "s", "mean_thrust_n": "N",
         "freq": "Hz", "amplitude": "deg", "pr": "1"}


#: per-design status of a sweep: code -> (name, meaning). A metric is NaN exactly where it is
#: undefined, and the status says why. The names are stable (they are written into files).
STATUS: dict[int, tuple[str, str]] = {
    0: ("ok", "every metric of the experiment is defined"),
    1: ("pending", "not computed yet (a chunk of a store that is still running)"),
    2: ("invalid_parameter", "a parameter or gait value outside its valid range"),
    3: ("infeasible_servo", "the gait's peak servo rate exceeds the servo rate limit"),
    4: ("backward", "the fish does not move forward: Strouhal number and cost of transport "
                    "are undefined"),
    5: ("no_turn", "no net heading change over the window: turning radius and period are "
                   "undefined"),
    6: ("integration_failure", "the integrator failed on this design"),
}
#: status name -> code
STATUS_CODES: dict[str, int] = {name: code for code, (name, _) in STATUS.items()}


def metric_status(experiment_name: str, metrics: Mapping[str, np.ndarray]) -> np.ndarray:
    """Status codes (int8, one per design) that follow from an experiment's metrics alone.

    ``backward`` where a forward run's speed is finite and <= 0 (the fish does not move
    forward), ``no_turn`` where a turning run's radius is NaN although the run itself succeeded
    (its max feathering is finite); ``ok`` elsewhere. A caller combines it with what only the engine knows
    (invalid parameters, servo limit, integration failures), which takes precedence.
    """
    name = experiment(experiment_name).name
    first = np.asarray(next(iter(metrics.values())), dtype=float)
    status = np.zeros(first.shape, dtype=np.int8)
    if name == "forward":
        speed = np.asarray(metrics["speed_m_s"], dtype=float)
        status[np.isfinite(speed) & (speed <= 0.0)] = STATUS_CODES["backward"]
    elif name == "turn":
        radius = np.asarray(metrics["turning_radius_m"], dtype=float)
        feather = np.asarray(metrics["max_feathering_deg"], dtype=float)
        status[np.isnan(radius) & np.isfinite(feather)] = STATUS_CODES["no_turn"]
    return status


def status_attrs() -> dict:
    """Attributes of a ``status`` variable (CF ``flag_values`` / ``flag_meanings``), with each
    status's meaning spelled out."""
    codes = sorted(STATUS)
    return {"long_name": "design status", "flag_values": codes,
            "flag_meanings": " ".join(STATUS[c][0] for c in codes),
            **{f"status_{STATUS[c][0]}": STATUS[c][1] for c in codes}}


def experiment(name: str) -> Experiment:
    """The experiment called ``name`` (canonical or alias); raises ParameterError otherwise."""
    if name in EXPERIMENTS:
        return EXPERIMENTS[name]
    for e in EXPERIMENTS.values():
        if name in e.aliases:
            return e
    raise ParameterError(f"experiment = {name!r} is invalid: valid choices are "
                         f"{', '.join(EXPERIMENTS)}")


def canonical_name(name: str) -> str:
    """Canonical design-parameter name; raises ParameterError naming the valid ones."""
    if name in GAIT_NAMES:
        return GAIT_NAMES[name]
    if name in PARAMETER_NAMES:
        return name
    valid = sorted(set(GAIT_NAMES) | set(PARAMETER_NAMES))
    raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(valid)}")


def unit(name: str) -> str:
    """The unit of a design name or metric (parameters not listed in :data:`UNITS` are SI)."""
    return UNITS.get(canonical_name(name) if name not in UNITS else name, "SI")


def design_fish_gait(fish: Fish, gait: Gait, values: Mapping[str, float]) -> tuple[Fish, Gait]:
    """The fish and gait of one design: ``values`` (name -> value) applied to the base ones.

    Gait values are in the CLI's units (``freq`` Hz, ``amplitude`` deg); parameters in SI.
    Parameters go through :meth:`labriform.params.Fish.replace` (``K_S`` keeps ``kappa``).
    """
    fvals, g = {}, {"freq": gait.frequency, "amplitude": math.degrees(gait.amplitude),
                    "pr": gait.pr}
    for name, v in values.items():
        c = canonical_name(name)
        if c in g:
            g[c] = float(v)
        else:
            fvals[c] = float(v)
    if fvals:
        fish = fish.replace(**fvals)
    return fish, Gait.from_deg(g["freq"], g["amplitude"], g["pr"])


def parse_grid(spec: str) -> tuple[str, np.ndarray]:
    """Parse ``name=start:stop:num[:log]`` or ``name=v1,v2,...`` into ``(name, values)``."""
    if "=" not in spec:
        raise ParameterError(f"grid {spec!r} is invalid: expected name=start:stop:num[:log] "
                             "or name=v1,v2,...")
    name, rhs = (x.strip() for x in spec.split("=", 1))
    canonical_name(name)
    try:
        if ":" in rhs:
            parts = rhs.split(":")
            if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin")):
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            if len(parts) == 4 and parts[3] == "log":
                if a <= 0 or b <= 0:
                    raise ValueError
                vals = np.geomspace(a, b, n)
            else:
                vals = np.linspace(a, b, n)
        else:
            vals = np.array([float(x) for x in rhs.split(",") if x.strip()])
            if vals.size == 0 or not np.all(np.isfinite(vals)):
                raise ValueError
    except ValueError:
        raise ParameterError(f"grid {spec!r} is invalid: expected name=start:stop:num[:log] "
                             "(num >= 1 integer, log needs positive ends) or a comma list of "
                             "finite numbers") from None
    return name, vals


def grid_columns(grid: Mapping[str, Sequence[float]]) -> tuple[dict[str, np.ndarray],
                                                               dict[str, np.ndarray]]:
    """``(axes, columns)`` of a grid: each axis as an array, and the outer product flattened
    into one column per name (C order, first name slowest), as the point evaluators take."""
    axes = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in grid.items()}
    for k in axes:
        canonical_name(k)
    mesh = np.meshgrid(*axes.values(), indexing="ij") if axes else []
    return axes, {k: m.ravel() for k, m in zip(axes, mesh)}


def grid_dataset(axes: Mapping[str, np.ndarray], flat: Mapping[str, np.ndarray],
                 attrs: Mapping) -> xr.Dataset:
    """The Dataset over the grid ``axes`` of flat metric columns (inverse of :func:`grid_columns`)."""
    names = list(axes)
    shape = tuple(a.size for a in axes.values())
    data = {k: (names, np.asarray(v).reshape(shape), {"units": UNITS.get(k, "")})
            for k, v in flat.items()}
    coords = {k: (k, a, {"units": unit(k)}) for k, a in axes.items()}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    return ds


def points_dataset(out: Mapping[str, np.ndarray], cols: Mapping[str, np.ndarray], n: int,
                   attrs: Mapping) -> xr.Dataset:
    """The Dataset of ``n`` designs given column-wise (dimension ``design``)."""
    coords = {name: ("design", v, {"units": unit(name)}) for name, v in cols.items()}
    data = {k: ("design", np.asarray(v, dtype=float), {"units": UNITS[k]}) for k, v in out.items()}
    ds = xr.Dataset(data, coords={"design": np.arange(n), **coords})
    ds.attrs.update(attrs)
    return ds


def provenance(fish: Fish, gait: Gait, options: ModelOptions, experiment: str,
               engine: str) -> dict:
    """Attributes that identify a result: version, experiment, engine, every parameter, option."""
    attrs = {"labriform_version": __version__, "experiment": experiment, "engine": engine,
             "joint": getattr(fish.joint, "name", "custom"),
             "freq_hz": gait.frequency, "amplitude_deg": math.degrees(gait.amplitude),
             "pr": gait.pr}
    for group in ("body", "fin", "fluid"):
        for k, v in asdict(getattr(fish, group)).items():
            attrs[k] = float(v)
    for k in ("K_S", "K_D"):
        if hasattr(fish.joint, k):
            attrs[k] = float(getattr(fish.joint, k))
    for k, v in asdict(options).items():
        attrs[f"option_{k}"] = "none" if v is None else v
    return attrs
