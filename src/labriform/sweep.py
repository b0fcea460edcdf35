"""Evaluate many designs: grids and point lists over named parameters -> xarray Dataset.

Names a design may vary:

* any flat parameter of :class:`labriform.params.Fish` (:data:`labriform.params.PARAMETER_NAMES`:
  ``K_S``, ``K_D``, ``C_D``, ``C_L``, ``C_M``, ``S``, ``I_p``, ...; SI units). Varying ``K_S``
  keeps the joint's ``kappa = K_D / K_S`` unless ``K_D`` is varied too (paper section 5);
* the gait: ``freq`` [Hz] (alias ``freq_hz``), ``amplitude`` [deg] (alias ``amplitude_deg``),
  ``pr`` [1].

:func:`evaluate` runs a full grid (one Dataset dimension per name, in the given order);
:func:`evaluate_points` runs a list of designs (dimension ``design``). Both return the metrics of
the chosen experiment as data variables and, as a coordinate on the same dimensions, the
per-design ``status`` (int8, :data:`labriform.designspace.STATUS`, its meanings in the
attributes): ``ok``, or why the design's metrics are (partly) NaN. ``engine="reference"`` runs
each design on the scipy reference path; ``engine="fast"`` uses the batched kernel where
available.

``status`` is a coordinate, not a data variable, so ``ds.data_vars`` stays exactly the
experiment's metrics and every metric's DataArray carries the status of its designs
(``ds.speed_m_s.where(ds.status == 0)``); each metric names it in ``ancillary_variables``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from . import designspace as dsp
from .designspace import canonical_name, design_fish_gait, grid_columns, grid_dataset
from .params import Fish, Gait, ModelOptions, ParameterError, paper_fish

__all__ = ["evaluate", "evaluate_points", "design_status", "status_counts", "add_status"]

_OK = dsp.STATUS_CODES["ok"]
_INVALID = dsp.STATUS_CODES["invalid_parameter"]
_SERVO = dsp.STATUS_CODES["infeasible_servo"]
_FAILED = dsp.STATUS_CODES["integration_failure"]


def _reference_point(fish: Fish, gait: Gait, options: ModelOptions, experiment: str
                     ) -> dict[str, float]:
    # lazy: a fast-engine sweep never pays for importing the reference path (scipy.integrate)
    from . import experiments as ex
    r = ex.run(experiment, fish, gait, options, keep_series=False)
    return {k: float(getattr(r, k)) for k in dsp.METRICS[experiment]}


def _feasibility(fish: Fish, gait: Gait, options: ModelOptions, values: Mapping[str, float]
                 ) -> tuple[int, tuple[Fish, Gait] | None]:
    """``(status, (fish, gait))`` of one design before it runs: invalid_parameter where the
    parameter classes refuse it, infeasible_servo where its gait exceeds the servo rate limit
    (the check :class:`labriform.model.Model` makes), ok otherwise."""
    try:
        f, g = design_fish_gait(fish, gait, values)
    except ParameterError:
        return _INVALID, None
    if ModelOptions.exceeds_rate_limit(g.peak_rate, options.servo_rate_limit):
        return _SERVO, (f, g)
    return _OK, (f, g)


def design_status(experiment: str, metrics: Mapping[str, np.ndarray],
                  engine_status: np.ndarray | None = None, *,
                  explain: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """Per-design status codes (int8) of evaluated designs.

    ``engine_status`` (what the engine knows: invalid parameters, servo limit, integration
    failures) takes precedence; where it says ok (or is not given),
    :func:`labriform.designspace.metric_status` adds ``backward`` / ``no_turn``. Designs still
    ``ok`` with a NaN metric are passed (as an index array) to ``explain``, which returns their
    codes; whatever remains unexplained is ``integration_failure``, so every NaN metric has a
    non-ok status.
    """
    first = np.asarray(next(iter(metrics.values())), dtype=float)
    status = (np.zeros(first.shape, dtype=np.int8) if engine_status is None
              else np.asarray(engine_status).astype(np.int8, copy=True))
    ms = dsp.metric_status(experiment, metrics)
    status = np.where(status == _OK, ms, status).astype(np.int8)
    nan = np.zeros(first.shape, dtype=bool)
    for v in metrics.values():
        nan |= np.isnan(np.asarray(v, dtype=float))
    todo = np.flatnonzero(nan & (status == _OK))
    if todo.size and explain is not None:
        status[todo] = explain(todo)
    status[nan & (status == _OK)] = _FAILED
    return status


def _explainer(cols: Mapping[str, np.ndarray], fish: Fish, gait: Gait, options: ModelOptions
               ) -> Callable[[np.ndarray], np.ndarray]:
    """Why the fast engine left these designs NaN (when it does not say itself): each distinct
    design is checked once by the parameter classes and the servo rate limit."""
    names = list(cols)

    def explain(idx: np.ndarray) -> np.ndarray:
        if not names:
            return np.full(idx.size, _feasibility(fish, gait, options, {})[0], dtype=np.int8)
        rows = np.column_stack([np.asarray(cols[k])[idx] for k in names])
        uniq, inv = np.unique(rows, axis=0, return_inverse=True)
        codes = np.array([_feasibility(fish, gait, options, dict(zip(names, map(float, r))))[0]
                          for r in uniq], dtype=np.int8)
        return codes[np.ravel(inv)]
    return explain


def add_status(ds: xr.Dataset, status: np.ndarray, dims: Sequence[str] | None = None
               ) -> xr.Dataset:
    """``ds`` with ``status`` as a coordinate over ``dims`` (default: the metrics' dims), its
    CF flag attributes, and each metric's ``ancillary_variables`` naming it."""
    dims = tuple(dims) if dims is not None else next(iter(ds.data_vars.values())).dims
    ds = ds.assign_coords(status=(dims, np.asarray(status, dtype=np.int8), dsp.status_attrs()))
    for k in ds.data_vars:
        ds[k].attrs["ancillary_variables"] = "status"
    return ds


def status_counts(status: np.ndarray) -> dict[str, int]:
    """Designs per status name (every name of :data:`labriform.designspace.STATUS`, in code
    order, zeros included)."""
    s = np.asarray(status).ravel()
    return {name: int(np.count_nonzero(s == code)) for code, (name, _) in sorted(dsp.STATUS.items())}


def evaluate_points(points: Mapping[str, Sequence[float]], *, fish: Fish | None = None,
                    gait: Gait | None = None, options: ModelOptions | None = None,
                    experiment: str = "forward", engine: str = "fast",
                    progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Evaluate a list of designs given column-wise: ``{"K_S": [...], "freq": [...]}``.

    Every column has the same length n; the result has dimension ``design`` (n) with each
    column as a coordinate, one data variable per metric of ``experiment``
    (:data:`METRICS`) and the ``status`` coordinate. Designs that cannot run (an invalid
    parameter, an infeasible gait, a failed integration) are NaN, and their status says why.
    """
    experiment = dsp.experiment(experiment).name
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
            out = dict(fast.evaluate_points(cols, n, fish=fish, gait=gait, options=options,
                                            experiment=experiment, progress=progress))
            engine_status = out.pop("status", None)
            status = design_status(experiment, out, engine_status,
                                   explain=_explainer(cols, fish, gait, options))
            return _dataset(out, status, cols, n, fish, gait, options, experiment, engine)
        engine = "reference"
    if engine != "reference":
        raise ParameterError(f"engine = {engine!r} is invalid: valid choices are fast, reference")
    out = {k: np.full(n, np.nan) for k in dsp.METRICS[experiment]}
    status = np.zeros(n, dtype=np.int8)
    for i in range(n):
        code, fg = _feasibility(fish, gait, options, {k: v[i] for k, v in cols.items()})
        res = {}
        if code == _OK:
            try:
                res = _reference_point(*fg, options, experiment)
            except ParameterError:
                code = _INVALID
            except (RuntimeError, FloatingPointError, np.linalg.LinAlgError):
                code = _FAILED   # solve_ivp failed, or the integrator made no progress
        status[i] = code
        for k, v in res.items():
            out[k][i] = v
        if progress is not None:
            progress(i + 1, n)
    status = design_status(experiment, out, status)
    return _dataset(out, status, cols, n, fish, gait, options, experiment, engine)


def _dataset(out, status, cols, n, fish, gait, options, experiment, engine) -> xr.Dataset:
    ds = dsp.points_dataset(out, cols, n, dsp.provenance(fish, gait, options, experiment,
                                                         engine))
    return add_status(ds, status, ("design",))


def evaluate(grid: Mapping[str, Sequence[float]], *, fish: Fish | None = None,
             gait: Gait | None = None, options: ModelOptions | None = None,
             experiment: str = "forward", engine: str = "fast",
             progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Evaluate the full grid over the named parameters (outer product, in the given order).

    Example: ``evaluate({"K_S": np.geomspace(1e-5, 1e-3, 50), "freq": np.linspace(.5, 3, 50)})``
    returns a Dataset with dims ``("K_S", "freq")``, the metrics of ``experiment`` and their
    ``status``.
    """
    axes, cols = grid_columns(grid)
    flat = evaluate_points(cols, fish=fish, gait=gait, options=options, experiment=experiment,
                           engine=engine, progress=progress)
    ds = grid_dataset(axes, {k: flat[k].values for k in flat.data_vars}, flat.attrs)
    shape = tuple(a.size for a in axes.values())
    status = (flat["status"].values if "status" in flat.variables  # (a stand-in may not say)
              else design_status(dsp.experiment(experiment).name,
                                 {k: flat[k].values for k in flat.data_vars}))
    return add_status(ds, status.reshape(shape), tuple(axes))
