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

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from . import designspace as dsp
from .designspace import canonical_name, design_fish_gait, grid_columns, grid_dataset
from .params import Fish, Gait, ModelOptions, ParameterError, paper_fish

__all__ = ["evaluate", "evaluate_points"]


def _reference_point(fish: Fish, gait: Gait, options: ModelOptions, experiment: str
                     ) -> dict[str, float]:
    from . import experiments as ex  # noqa: PLC0415 (lazy: keeps scipy/xarray of the reference off a fast-only import)
    r = ex.run(experiment, fish, gait, options, keep_series=False)
    return {k: float(getattr(r, k)) for k in dsp.METRICS[experiment]}


def evaluate_points(points: Mapping[str, Sequence[float]], *, fish: Fish | None = None,
                    gait: Gait | None = None, options: ModelOptions | None = None,
                    experiment: str = "forward", engine: str = "fast",
                    progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Evaluate a list of designs given column-wise: ``{"K_S": [...], "freq": [...]}``.

    Every column has the same length n; the result has dimension ``design`` (n) with each
    column as a coordinate and one data variable per metric of ``experiment``
    (:data:`METRICS`). Designs that cannot run (e.g. an infeasible gait) are NaN.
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
            out = fast.evaluate_points(cols, n, fish=fish, gait=gait, options=options,
                                       experiment=experiment, progress=progress)
            return _dataset(out, cols, n, fish, gait, options, experiment, engine)
        engine = "reference"
    if engine != "reference":
        raise ParameterError(f"engine = {engine!r} is invalid: valid choices are fast, reference")
    out = {k: np.full(n, np.nan) for k in dsp.METRICS[experiment]}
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
    return dsp.points_dataset(out, cols, n, dsp.provenance(fish, gait, options, experiment,
                                                           engine))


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
