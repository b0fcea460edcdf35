"""Long sweeps: chunked, resumable, optionally spread over a Dask cluster (DESIGN §5).

:func:`sweep_to_store` evaluates a grid of designs in chunks and writes each finished chunk to
``STORE/chunk-NNNNN.nc`` as soon as it completes (atomically: written under a temporary name,
then renamed). Run it again on the same store after an interruption and it computes only the
chunks that are missing; a manifest records what the store holds, so a store is never mixed with
a different sweep. With ``scheduler`` (a Dask scheduler address, or a ``distributed.Client``)
the chunks run on the cluster; results are the same numbers either way, since each design is
computed independently of the others.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ._version import __version__
from .io import write_netcdf
from .params import Fish, Gait, ModelOptions, ParameterError, paper_fish
from .designspace import grid_columns, grid_dataset, provenance
from .sweep import evaluate_points

__all__ = ["sweep_to_store", "sweep_spec_hash"]

MANIFEST = "manifest.json"


def _spec(grid, fish, gait, options, experiment, engine) -> dict:
    return {"grid": {k: [float(x) for x in v] for k, v in grid.items()},
            "fish": repr(fish), "gait": repr(gait), "options": repr(options),
            "experiment": experiment, "engine": engine, "version": __version__}


def sweep_spec_hash(spec: dict) -> str:
    """Stable hash of a sweep's specification (grid values, parameters, options, version)."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def _chunk_path(store: Path, i: int) -> Path:
    return store / f"chunk-{i:05d}.nc"


def _evaluate_chunk(cols, fish, gait, options, experiment, engine):
    ds = evaluate_points(cols, fish=fish, gait=gait, options=options, experiment=experiment,
                         engine=engine)
    return {k: ds[k].values for k in ds.data_vars}


def _write_chunk(path: Path, out: dict, start: int) -> None:
    n = len(next(iter(out.values())))
    ds = xr.Dataset({k: ("design", np.asarray(v, dtype=float)) for k, v in out.items()},
                    coords={"design": np.arange(start, start + n)})
    tmp = path.with_suffix(".nc.tmp")
    write_netcdf(ds, tmp)
    os.replace(tmp, path)


def _read_chunk(path: Path) -> dict:
    with xr.open_dataset(path, engine="scipy") as ds:
        return {k: ds[k].values.copy() for k in ds.data_vars}


def sweep_to_store(grid: Mapping[str, Sequence[float]], store: str | Path, *,
                   fish: Fish | None = None, gait: Gait | None = None,
                   options: ModelOptions | None = None, experiment: str = "forward",
                   engine: str = "fast", chunk_size: int = 1000, scheduler=None,
                   progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Evaluate ``grid`` chunk by chunk into ``store``, resuming what an earlier run finished.

    Parameters
    ----------
    grid : mapping name -> values
        As for :func:`labriform.evaluate` (outer product, dims in the given order).
    store : path
        Directory for the chunk files and the manifest (created if missing).
    chunk_size : int
        Designs per chunk (the unit of work that is saved and resumed).
    scheduler : str or distributed.Client, optional
        Dask scheduler address (e.g. ``"tcp://10.0.0.5:8786"``) or a client; ``None`` runs
        in-process. Needs the ``dask`` extra (``pip install 'labriform[dask]'``).
    progress : callable(done_designs, total_designs), optional

    Returns
    -------
    xarray.Dataset over the grid, as :func:`labriform.evaluate` returns it.
    """
    fish = fish or paper_fish("JF1")
    gait = gait or Gait()
    options = options or ModelOptions()
    if not isinstance(chunk_size, int) or chunk_size < 1:
        raise ParameterError(f"chunk_size = {chunk_size!r} is invalid: must be an integer >= 1")
    axes, cols = grid_columns(grid)
    if not axes or any(a.size == 0 for a in axes.values()):
        raise ParameterError("the grid needs at least one axis, each with at least one value")
    n = int(np.prod([a.size for a in axes.values()]))
    store = Path(store)
    store.mkdir(parents=True, exist_ok=True)
    spec = _spec(grid, fish, gait, options, experiment, engine)
    h = sweep_spec_hash(spec)
    man = store / MANIFEST
    if man.exists():
        old = json.loads(man.read_text())
        if old.get("hash") != h or old.get("chunk_size") != chunk_size:
            raise ParameterError(f"store {str(store)!r} holds a different sweep (or chunk size); "
                                 "use a new directory or delete it")
    else:
        man.write_text(json.dumps({"hash": h, "chunk_size": chunk_size, "n_designs": n,
                                   "spec": spec}, indent=1))
    nchunks = math.ceil(n / chunk_size)
    bounds = [(i * chunk_size, min(n, (i + 1) * chunk_size)) for i in range(nchunks)]
    results: dict[int, dict] = {}
    todo = []
    for i, (a, b) in enumerate(bounds):
        p = _chunk_path(store, i)
        if p.exists():
            results[i] = _read_chunk(p)
        else:
            todo.append(i)
    done = sum(b - a for i, (a, b) in enumerate(bounds) if i in results)
    if progress is not None:
        progress(done, n)

    def chunk_cols(i):
        a, b = bounds[i]
        return {k: v[a:b] for k, v in cols.items()}

    if scheduler is None:
        for i in todo:
            out = _evaluate_chunk(chunk_cols(i), fish, gait, options, experiment, engine)
            _write_chunk(_chunk_path(store, i), out, bounds[i][0])
            results[i] = out
            done += bounds[i][1] - bounds[i][0]
            if progress is not None:
                progress(done, n)
    elif todo:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise ParameterError("a Dask scheduler needs the dask extra: "
                                 "pip install 'labriform[dask]'") from None
        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futs = {client.submit(_evaluate_chunk, chunk_cols(i), fish, gait, options,
                                  experiment, engine, pure=False): i for i in todo}
            for fut in as_completed(futs):
                i = futs[fut]
                out = fut.result()
                _write_chunk(_chunk_path(store, i), out, bounds[i][0])
                results[i] = out
                done += bounds[i][1] - bounds[i][0]
                if progress is not None:
                    progress(done, n)
        finally:
            if not isinstance(scheduler, Client):
                client.close()
    keys = list(next(iter(results.values())).keys())
    flat = {k: np.concatenate([results[i][k] for i in range(nchunks)]) for k in keys}
    ds = grid_dataset(axes, flat, provenance(fish, gait, options, experiment, engine))
    ds.attrs["store"] = str(store)
    return ds
