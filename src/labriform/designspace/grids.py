"""Designs and grids: a design -> (fish, gait), grids <-> flat columns <-> Datasets, provenance."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict

import numpy as np
import xarray as xr

from .._version import __version__
from ..params import Fish, Gait, ModelOptions, ParameterError
from .bounds import MAX_AXIS_POINTS, MAX_GRID_BYTES, check_value, grid_bytes
from .names import UNITS, canonical_name, unit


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


def parse_grid(spec: str, *, source: str | None = None) -> tuple[str, np.ndarray]:
    """Parse ``name=start:stop:num[:log]`` or ``name=v1,v2,...`` into ``(name, values)``.

    Every value must lie in :data:`BOUNDS` (the same message as the value given as a flag),
    values must be distinct, and an axis may have at most :data:`MAX_AXIS_POINTS` points
    (checked before anything is allocated). ``source`` prefixes messages (default ``grid``).
    """
    where = f"{source or 'grid'} {spec!r}"
    form = ("expected name=start:stop:num[:log] (num an integer >= 1; log needs positive "
            "ends) or name=v1,v2,... (finite numbers)")
    if not isinstance(spec, str) or "=" not in spec:
        raise ParameterError(f"{where} is invalid: {form}")
    name, rhs = (x.strip() for x in spec.split("=", 1))
    try:
        canonical_name(name)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None
    try:
        if ":" in rhs:
            parts = [x.strip() for x in rhs.split(":")]
            if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin")):
                raise ValueError
            a, b = float(parts[0]), float(parts[1])
            if not parts[2].isdigit():
                raise ValueError
            n = int(parts[2])
            if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            if n > MAX_AXIS_POINTS:
                raise ParameterError(f"{where} is invalid: num = {n} points; an axis may have "
                                     f"at most {MAX_AXIS_POINTS:.0e} (use a store for larger "
                                     "sweeps, or a coarser axis)")
            log = len(parts) == 4 and parts[3] == "log"
            if log and (a <= 0 or b <= 0):
                raise ValueError
            ends = (a, b)
        else:
            items = [x.strip() for x in rhs.split(",")]
            if not items or any(x == "" for x in items):
                raise ValueError
            vals = np.array([float(x) for x in items])
            if not np.all(np.isfinite(vals)):
                raise ValueError
            ends = None
    except ValueError as e:
        if isinstance(e, ParameterError):
            raise
        raise ParameterError(f"{where} is invalid: {form}") from None
    for v in (ends if ends is not None else vals):
        check_value(name, float(v), source=where)
    if ends is not None:
        vals = np.geomspace(a, b, n) if log else np.linspace(a, b, n)
    if np.unique(vals).size != vals.size:
        raise ParameterError(f"{where} is invalid: its values repeat (each grid value must be "
                             "distinct)")
    return name, vals


def grid_columns(grid: Mapping[str, Sequence[float]], *,
                 max_bytes: int | None = MAX_GRID_BYTES) -> tuple[dict[str, np.ndarray],
                                                                 dict[str, np.ndarray]]:
    """``(axes, columns)`` of a grid: each axis as an array, and the outer product flattened
    into one column per name (C order, first name slowest), as the point evaluators take.

    Refuses (ParameterError, before allocating) a grid whose columns and metrics would take
    more than ``max_bytes`` (:func:`grid_bytes`; default :data:`MAX_GRID_BYTES`; ``None``: no
    limit, for chunked stores that never hold the whole grid).
    """
    for k in grid:
        canonical_name(k)
    sizes = {k: int(np.size(v)) for k, v in grid.items()}
    n = math.prod(sizes.values()) if sizes else 1
    if max_bytes is not None and grid_bytes(n, len(sizes)) > max_bytes:
        shape = " x ".join(f"{s} {k}" for k, s in sizes.items())
        raise ParameterError(f"grid of {n:.4g} designs ({shape}) is too large: about "
                             f"{grid_bytes(n, len(sizes)) / 2**30:.3g} GiB in memory, limit "
                             f"{max_bytes / 2**30:.3g} GiB; use coarser axes or a store "
                             "(--store) that sweeps it in chunks")
    axes = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in grid.items()}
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
            if k == "planform":
                attrs[k] = v
            elif k == "chord_table":  # (s, c) pairs [m], as text (attributes are flat)
                attrs[k] = repr([list(p) for p in v])
            else:
                attrs[k] = float(v)
    for k in ("K_S", "K_D"):
        if hasattr(fish.joint, k):
            attrs[k] = float(getattr(fish.joint, k))
    for k, v in asdict(options).items():
        attrs[f"option_{k}"] = "none" if v is None else v
    return attrs
