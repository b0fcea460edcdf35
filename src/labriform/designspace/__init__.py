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
so it imports nothing but ``params``, ``_version``, numpy and xarray. Three small modules:
:mod:`.names` (registry, names, units, status), :mod:`.bounds` (the bounds table, issue 9) and
:mod:`.grids` (designs, grids, Datasets, provenance); everything is re-exported here.
"""

from __future__ import annotations

from .bounds import (BOUNDS, MAX_AXIS_POINTS, MAX_GRID_BYTES, Bound, bound, check_value,
                     format_value, grid_bytes, valid_mask)
from .grids import (design_fish_gait, grid_columns, grid_dataset, parse_grid, points_dataset,
                    provenance)
from .names import (EXPERIMENTS, GAIT_NAMES, METRICS, STATUS, STATUS_CODES, UNITS, Experiment,
                    canonical_name, experiment, metric_status, status_attrs, unit)

__all__ = ["Experiment", "EXPERIMENTS", "METRICS", "GAIT_NAMES", "UNITS", "STATUS",
           "STATUS_CODES", "metric_status", "status_attrs", "experiment", "canonical_name", "unit",
           "design_fish_gait", "parse_grid", "grid_columns", "grid_dataset", "points_dataset",
           "provenance", "Bound", "BOUNDS", "bound", "check_value", "valid_mask",
           "format_value", "MAX_GRID_BYTES", "MAX_AXIS_POINTS", "grid_bytes"]
