"""Evaluate many designs: grids and point lists over named parameters -> xarray Dataset.

Names a design may vary:

* any flat parameter of :class:`labriform.params.Fish` (:data:`labriform.params.PARAMETER_NAMES`:
  ``K_S``, ``K_D``, ``C_D``, ``C_L``, ``C_M``, ``S``, ``I_p``, ...; SI units). Varying ``K_S``
  keeps the joint's ``kappa = K_D / K_S`` unless ``K_D`` is varied too (paper section 5);
* the gait: ``freq`` [Hz] (alias ``freq_hz``), ``amplitude`` [deg] (alias ``amplitude_deg``),
  ``pr`` [1].

:func:`evaluate` runs a full grid (one Dataset dimension per name, in the given order);
:func:`evaluate_points` runs a list of designs (dimension ``design``). Both return the metrics of
the chosen experiment as data variables. ``engine="reference"`` runs each design on the scipy
reference path; ``engine="fast"`` uses the batched kernel where available.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from . import __version__
from .params import PARAMETER_NAMES, Fish, Gait, ModelOptions, ParameterError, paper_fish

__all__ = ["GAIT_NAMES", "EXPERIMENTS", "METRICS", "evaluate", "evaluate_points",
           "canonical_name", "design_fish_gait", "parse_grid", "grid_columns", "grid_dataset"]

#: gait names a design may vary, and their canonical form
GAIT_NAMES = {"freq": "freq", "freq_hz": "freq", "amplitude": "amplitude",
              "amplitude_deg": "amplitude", "pr": "pr"}
EXPERIMENTS = ("forward", "turn", "anchored")
#: data variables returned per experiment
METRICS: dict[str, tuple[str, ...]] = {
    "forward": ("speed_m_s", "speed_bl_s", "strouhal", "efficiency", "froude_efficiency",
                "cost_of_transport", "max_feathering_deg"),
    "turn": ("turning_radius_m", "turning_period_s", "max_feathering_deg"),
    "anchored": ("max_feathering_deg", "mean_thrust_n"),
}
UNITS = {"speed_m_s": "m/s", "speed_bl_s": "BL/s", "strouhal": "1", "efficiency": "1",
         "froude_efficiency": "1", "cost_of_transport": "J/(kg m)", "max_feathering_deg": "deg",
         "turning_radius_m": "m", "turning_period_s": "s", "mean_thrust_n": "N",
         "freq": "Hz", "amplitude": "deg", "pr": "1"}


def canonical_name(name: str) -> str:
    """Canonical design-parameter name; raises ParameterError naming the valid ones."""
    if name in GAIT_NAMES:
        return GAIT_NAMES[name]
    if name in PARAMETER_NAMES:
        return name
    valid = sorted(set(GAIT_NAMES) | set(PARAMETER_NAMES))
    raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(valid)}")


def design_fish_gait(fish: Fish, gait: Gait, values: Mapping[str, float]) -> tuple[Fish, Gait]:
    """The fish and gait of one design: ``values`` (name -> value) applied to the base ones."""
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


def _reference_point(fish: Fish, gait: Gait, options: ModelOptions, experiment: str
                     ) -> dict[str, float]:
    from . import experiments as ex
    if experiment == "forward":
        r = ex.forward(fish, gait, options, keep_series=False)
    elif experiment == "turn":
        r = ex.turn(fish, gait, options, keep_series=False)
    else:
        r = ex.anchored(fish, gait, options, keep_series=False)
    return {k: float(getattr(r, k)) for k in METRICS[experiment]}


def _check_experiment(experiment: str) -> None:
    if experiment not in EXPERIMENTS:
        raise ParameterError(f"experiment = {experiment!r} is invalid: valid choices are "
                             f"{', '.join(EXPERIMENTS)}")


def evaluate_points(points: Mapping[str, Sequence[float]], *, fish: Fish | None = None,
                    gait: Gait | None = None, options: ModelOptions | None = None,
                    experiment: str = "forward", engine: str = "fast",
                    progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Evaluate a list of designs given column-wise: ``{"K_S": [...], "freq": [...]}``.

    Every column has the same length n; the result has dimension ``design`` (n) with each
    column as a coordinate and one data variable per metric of ``experiment``
    (:data:`METRICS`). Designs that cannot run (e.g. an infeasible gait) are NaN.
    """
    _check_experiment(experiment)
    fish = fish or paper_fish("JF1")
    gait = gait or Gait()
    options = options or ModelOptions()
    cols = {name: np.atleast_1d(np.asarray(v, dtype=float)) for name, v in points.items()}
    for name in cols:
        canonical_name(name)
    sizes = {v.size for v in cols.values()}
    if len(sizes) > 1:
        raise ParameterError(f"design columns differ in length: "
                             f"{ {k: v.size for k, v in cols.items()} }")
    n = sizes.pop() if sizes else 1
    if engine == "fast":
        from .engine import fast
        if fast.supports(fish, options, experiment):
            out = fast.evaluate_points(cols, n, fish=fish, gait=gait, options=options,
                                       experiment=experiment, progress=progress)
            return _dataset(out, cols, n, fish, gait, options, experiment, engine)
        engine = "reference"
    if engine != "reference":
        raise ParameterError(f"engine = {engine!r} is invalid: valid choices are fast, reference")
    out = {k: np.full(n, np.nan) for k in METRICS[experiment]}
    for i in range(n):
        try:
            f, g = design_fish_gait(fish, gait, {k: v[i] for k, v in cols.items()})
            res = _reference_point(f, g, options, experiment)
        except ParameterError:
            res = {}
        for k, v in res.items():
            out[k][i] = v
        if progress is not None:
            progress(i + 1, n)
    return _dataset(out, cols, n, fish, gait, options, experiment, engine)


def _dataset(out, cols, n, fish, gait, options, experiment, engine) -> xr.Dataset:
    coords = {name: ("design", v, {"units": UNITS.get(canonical_name(name), "SI")})
              for name, v in cols.items()}
    data = {k: ("design", np.asarray(v, dtype=float), {"units": UNITS[k]}) for k, v in out.items()}
    ds = xr.Dataset(data, coords={"design": np.arange(n), **coords})
    ds.attrs.update(_provenance(fish, gait, options, experiment, engine))
    return ds


def _provenance(fish: Fish, gait: Gait, options: ModelOptions, experiment: str, engine: str) -> dict:
    from dataclasses import asdict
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


def evaluate(grid: Mapping[str, Sequence[float]], *, fish: Fish | None = None,
             gait: Gait | None = None, options: ModelOptions | None = None,
             experiment: str = "forward", engine: str = "fast",
             progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Evaluate the full grid over the named parameters (outer product, in the given order).

    Example: ``evaluate({"K_S": np.geomspace(1e-5, 1e-3, 50), "freq": np.linspace(.5, 3, 50)})``
    returns a Dataset with dims ``("K_S", "freq")`` and the metrics of ``experiment``.
    """
    axes, cols = grid_columns(grid)
    flat = evaluate_points(cols, fish=fish, gait=gait, options=options, experiment=experiment,
                           engine=engine, progress=progress)
    return grid_dataset(axes, {k: flat[k].values for k in flat.data_vars}, flat.attrs)


def grid_columns(grid: Mapping[str, Sequence[float]]) -> tuple[dict[str, np.ndarray],
                                                               dict[str, np.ndarray]]:
    """``(axes, columns)`` of a grid: each axis as an array, and the outer product flattened
    into one column per name (C order, first name slowest), as :func:`evaluate_points` takes."""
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
    coords = {k: (k, a, {"units": UNITS.get(canonical_name(k), "SI")}) for k, a in axes.items()}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    return ds
