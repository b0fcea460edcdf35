"""Long sweeps into a Zarr store: N-D blocks, resumable, verified, optionally on Dask (DESIGN §5).

:func:`sweep_to_store` evaluates a grid of designs block by block into a Zarr store (format 3,
through ``xarray.Dataset.to_zarr(region=...)``), so a sweep larger than memory, or one that is
interrupted, loses nothing that was finished.

Store layout (``map.zarr/``)::

    zarr.json                 the group: provenance attributes, ``labriform_sweep`` (the
                              identity, JSON) and consolidated metadata
    K_S/, freq/, ...          one coordinate array per grid axis, in the grid's order
    speed_m_s/, ...           one float64 array per metric, NaN until its block is done
    status/                   int8 coordinate (designspace.STATUS), ``pending`` until done
    sweep.json                the manifest: format, identity, its hash, block shape, counts
    done/block-I-J.json       one marker per finished block: its region and the sha256 of
                              every variable's block as written

Every array is chunked exactly by the blocks, so a block is one chunk file per variable
(``speed_m_s/c/I/J``) and blocks never share a file. The store is initialised with the full
grid before any work (metadata only: unfinished blocks read as their fill values, NaN and
``pending``), so ``xarray.open_zarr`` reads it at any moment while the sweep runs.

Atomicity and integrity: zarr writes each chunk file under a temporary name and renames it; a
block is marked done only after its chunk files are written, flushed to disk (fsync) and read
back equal to what was computed, and the marker itself is written by rename. On a rerun every
done block is verified against its marker's checksums before it is trusted: a chunk file that
cannot be read, or that does not hold what was written (truncated, corrupt, copied from another
store), and a marker that is unreadable or belongs to another sweep, are named with the cause
and the block is recomputed. An empty or unreadable manifest, a store written for a different
sweep (any difference of axes and their order, grid values, experiment, engine, parameter,
option, block shape or package version), or a directory that is not a labriform store, is
refused with one line saying what differs.

With ``scheduler`` (a Dask scheduler address, or a ``distributed.Client``) the blocks are
computed on the cluster and written here as they complete; the numbers are the same either way,
since each design is computed independently of the others (bitwise, whatever the batch).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from .. import designspace as dsp
from ..params import Fish, Gait, ModelOptions, ParameterError, paper_fish
from .identity import identity_diff, identity_hash, sweep_identity
from .store import (
    DONE,
    FORMAT,
    MANIFEST,
    StoreError,
    _block_name,
    _check_store,
    _evaluate_block,
    _init_store,
    _quiet_zarr,
    _region,
    _verify,
    _write_block,
    _zarr,
    block_shape,
    log,
    open_store,
)

__all__ = ["sweep_to_store", "StoreError", "block_shape", "sweep_identity", "identity_diff",
           "identity_hash", "open_store", "FORMAT", "MANIFEST"]


# ----------------------------------------------------------------------------------------------
# the sweep

def sweep_to_store(grid: Mapping[str, Sequence[float]], store: str | Path, *,
                   fish: Fish | None = None, gait: Gait | None = None,
                   options: ModelOptions | None = None, experiment: str = "forward",
                   engine: str = "fast", chunk_size: int | Sequence[int] = 2000,
                   scheduler=None, progress: Callable[[int, int], None] | None = None,
                   report: Callable[[str], None] | None = None,
                   attrs: Mapping | None = None) -> xr.Dataset:
    """Evaluate ``grid`` block by block into the Zarr store ``store``, resuming what an earlier
    run finished.

    Parameters
    ----------
    grid : mapping name -> values
        As for :func:`labriform.evaluate` (outer product, dims in the given order).
    store : path
        The Zarr store (a directory; created if missing). See the module docstring for its
        layout and what a rerun checks.
    chunk_size : int or sequence of int
        The block: the most designs per block, or one block length per axis
        (:func:`block_shape`). A block is the unit that is written, verified and resumed.
    scheduler : str or distributed.Client, optional
        Dask scheduler address (e.g. ``"tcp://10.0.0.5:8786"``) or a client; ``None`` runs
        in-process. Needs the ``dask`` extra (``pip install 'labriform[dask]'``).
    progress : callable(done_designs, total_designs), optional
        Called first with the designs a previous run finished, then as blocks complete.
    report : callable(str), optional
        Receives one line per event worth telling (resuming, a block found corrupt and
        recomputed); default: the ``labriform.scaleout`` logger.
    attrs : mapping, optional
        Extra descriptive attributes for the store (not part of the identity).

    Returns
    -------
    xarray.Dataset over the grid, as :func:`labriform.evaluate` returns it, read lazily from
    the store (bitwise the numbers :func:`labriform.evaluate` computes in memory).
    """
    zarr = _zarr()
    with _quiet_zarr():
        return _sweep(zarr, grid, Path(store), fish, gait, options, experiment, engine,
                      chunk_size, scheduler, progress, report or log.warning, attrs or {})


def _sweep(zarr, grid, store, fish, gait, options, experiment, engine, chunk_size, scheduler,
           progress, say, attrs) -> xr.Dataset:
    experiment = dsp.experiment(experiment).name
    if engine not in ("fast", "reference"):
        raise ParameterError(f"engine = {engine!r} is invalid: valid choices are fast, reference")
    fish = fish or paper_fish("JF1")
    gait = gait or Gait()
    options = options or ModelOptions()
    axes = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in grid.items()}
    if not axes or any(a.size == 0 for a in axes.values()) or any(a.ndim != 1 for a in axes.values()):
        raise ParameterError("the grid needs at least one axis, each a list of at least one value")
    for k, a in axes.items():
        dsp.grid_columns({k: a})          # names and values checked axis by axis (no product)
    canon = [dsp.canonical_name(k) for k in axes]
    if len(set(canon)) < len(canon):
        raise ParameterError(f"grid axes {list(axes)} name a parameter twice")
    shape = tuple(a.size for a in axes.values())
    block = block_shape(shape, chunk_size)
    metrics = dsp.METRICS[experiment]
    names = (*metrics, "status")
    identity = sweep_identity(axes, fish, gait, options, experiment, engine, block, chunk_size)
    h = identity_hash(identity)
    if not _check_store(store, identity, h):
        prov = dsp.provenance(fish, gait, options, experiment, engine)
        _init_store(store, axes, metrics, block, identity, h, {**prov, **attrs})
    arrays = {var: zarr.open_array(store / var, mode="r") for var in names}
    counts = [math.ceil(s / b) for s, b in zip(shape, block)]
    blocks = list(itertools.product(*(range(c) for c in counts)))
    regions = {idx: _region(idx, block, shape) for idx in blocks}
    sizes = {idx: math.prod(s.stop - s.start for s in regions[idx]) for idx in blocks}
    todo, done = [], 0
    for idx in blocks:
        marker = store / DONE / _block_name(idx)
        if not marker.exists():
            todo.append(idx)
            continue
        why = _verify(arrays, marker, idx, regions[idx], h, names)
        if why is None:
            done += sizes[idx]
        else:
            say(f"store {str(store)!r}: {why}; recomputing block {tuple(idx)}")
            marker.unlink()
            todo.append(idx)
    n = math.prod(shape)
    if done:
        say(f"store {str(store)!r}: resuming, {len(blocks) - len(todo)} of {len(blocks)} blocks "
            f"({done} of {n} designs) already done")
    if progress is not None:
        progress(done, n)

    def cols_of(idx):
        _, cols = dsp.grid_columns({k: a[s] for (k, a), s in zip(axes.items(), regions[idx])})
        return cols

    def finish(idx, out):
        nonlocal done
        _write_block(arrays, store, axes, idx, regions[idx], out, h, names)
        done += sizes[idx]
        if progress is not None:
            progress(done, n)

    if scheduler is None:
        for idx in todo:
            inner = None
            if progress is not None:
                inner = (lambda d, m, base=done: progress(base + d, n) if d < m else None)
            finish(idx, _evaluate_block(cols_of(idx), fish, gait, options, experiment, engine,
                                        inner))
    elif todo:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise ParameterError("a Dask scheduler needs the dask extra: "
                                 "pip install 'labriform[dask]'") from None
        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futs = {client.submit(_evaluate_block, cols_of(idx), fish, gait, options,
                                  experiment, engine, pure=False): idx for idx in todo}
            for fut in as_completed(futs):
                finish(futs[fut], fut.result())
        finally:
            if not isinstance(scheduler, Client):
                client.close()
    ds = open_store(store)
    ds.attrs["store"] = str(store)
    return ds
