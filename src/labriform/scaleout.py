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

import contextlib
import hashlib
import itertools
import json
import logging
import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import fields, is_dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from . import designspace as dsp
from ._version import __version__
from .params import Fish, Gait, ModelOptions, ParameterError, paper_fish
from .sweep import evaluate_points

__all__ = ["sweep_to_store", "StoreError", "block_shape", "sweep_identity", "identity_diff",
           "identity_hash", "open_store", "FORMAT", "MANIFEST"]

log = logging.getLogger(__name__)

#: the store format this module writes and reads
FORMAT = "labriform-sweep-store/1"
#: the manifest file (identity of the sweep), written by rename
MANIFEST = "sweep.json"
#: the folder of per-block done markers
DONE = "done"
_PENDING = dsp.STATUS_CODES["pending"]


class StoreError(ParameterError):
    """A store that cannot be used for this sweep (a different sweep, not a store, corrupt
    beyond recovery)."""


# ----------------------------------------------------------------------------------------------
# identity

def _plain(v):
    """JSON-able, exact form of parameters: dataclasses as dicts with their type, floats as
    floats (repr round-trips exactly), non-finite floats as strings."""
    if is_dataclass(v) and not isinstance(v, type):
        return {"type": type(v).__name__, **{f.name: _plain(getattr(v, f.name)) for f in fields(v)}}
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else repr(v)
    return v


def sweep_identity(axes: Mapping[str, np.ndarray], fish: Fish, gait: Gait,
                   options: ModelOptions, experiment: str, engine: str,
                   block: Sequence[int], chunk_size) -> dict:
    """Everything that decides a store's numbers and their place: the axes in order with
    their values, experiment, engine, every fish / gait / option field, the block shape and the
    chunk size asked for, and the package version. JSON-normalised (compare with ``==``)."""
    ident = {"axes": list(axes), "grid": {k: _plain(np.asarray(v, dtype=float))
                                          for k, v in axes.items()},
             "experiment": experiment, "engine": engine, "fish": _plain(fish),
             "gait": _plain(gait), "options": _plain(options), "block": [int(b) for b in block],
             "chunk_size": _plain(chunk_size), "labriform_version": __version__}
    return json.loads(json.dumps(ident))


def identity_hash(identity: dict) -> str:
    """sha256 (hex, 16 digits) of an identity's canonical JSON."""
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:16]


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _values(v: list) -> str:
    return (f"{len(v)} values {v[0]!r}..{v[-1]!r}" if len(v) > 1 else f"[{v[0]!r}]") if v else "[]"


def identity_diff(stored: dict, new: dict) -> list[str]:
    """What differs between two identities, one short phrase each (store's value, then this
    run's)."""
    out = []
    sa, na = stored.get("axes"), new.get("axes")
    if sa != na:
        what = "axis order" if sa and na and sorted(sa) == sorted(na) else "axes"
        out.append(f"{what} ({', '.join(map(str, sa or []))}) in the store, "
                   f"({', '.join(map(str, na or []))}) here")
    sg, ng = stored.get("grid") or {}, new.get("grid") or {}
    for k in (na or []):
        a, b = sg.get(k), ng.get(k)
        if a is None or a == b:
            continue
        if len(a) == len(b) and a[0] == b[0] and a[-1] == b[-1]:
            i = next(i for i, (x, y) in enumerate(zip(a, b)) if x != y)
            out.append(f"grid {k}: value {i} is {a[i]!r} in the store, {b[i]!r} here")
        else:
            out.append(f"grid {k}: {_values(a)} in the store, {_values(b)} here")
    for key in ("experiment", "engine", "block", "chunk_size", "labriform_version"):
        if stored.get(key) != new.get(key):
            out.append(f"{key} {stored.get(key)!r} in the store, {new.get(key)!r} here")
    for group in ("fish", "gait", "options"):
        a, b = _flat(stored.get(group) or {}), _flat(new.get(group) or {})
        for k in sorted(set(a) | set(b), key=lambda k: (k not in b, k)):
            if a.get(k, "(absent)") != b.get(k, "(absent)"):
                out.append(f"{group}.{k} {a.get(k, '(absent)')!r} in the store, "
                           f"{b.get(k, '(absent)')!r} here")
    return out


# ----------------------------------------------------------------------------------------------
# blocks

def block_shape(shape: Sequence[int], chunk_size) -> tuple[int, ...]:
    """The block (one Zarr chunk per variable) of a grid of ``shape``.

    ``chunk_size`` is either an int, the most designs per block (the last axes are filled
    first, so a block is a C-order run of the grid: ``100 x 100`` with 2000 gives ``20 x 100``),
    or a sequence with one block length per axis (each clipped to its axis).
    """
    shape = tuple(int(s) for s in shape)
    if isinstance(chunk_size, (int, np.integer)) and not isinstance(chunk_size, bool):
        if chunk_size < 1:
            raise ParameterError(f"chunk_size = {chunk_size!r} is invalid: must be an integer "
                                 ">= 1 (designs per block) or one block length per axis")
        left, block = int(chunk_size), []
        for s in reversed(shape):
            b = max(1, min(s, left))
            block.append(b)
            left = max(1, left // b)
        return tuple(reversed(block))
    try:
        block = tuple(int(b) for b in chunk_size)
        ok = len(block) == len(shape) and all(b >= 1 and b == c for b, c in zip(block, chunk_size))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParameterError(f"chunk_size = {chunk_size!r} is invalid: must be an integer >= 1 "
                             f"(designs per block) or {len(shape)} block lengths >= 1, one per "
                             "axis")
    return tuple(min(b, s) for b, s in zip(block, shape))


def _block_name(idx: Sequence[int]) -> str:
    return "block-" + "-".join(str(i) for i in idx) + ".json"


def _region(idx, block, shape) -> tuple[slice, ...]:
    return tuple(slice(i * b, min(s, (i + 1) * b)) for i, b, s in zip(idx, block, shape))


def _sha(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    return hashlib.sha256(a.dtype.str.encode() + str(a.shape).encode() + a.tobytes()).hexdigest()


def _evaluate_block(cols, fish, gait, options, experiment, engine, progress=None) -> dict:
    """One block's metrics and status (flat, C order), as plain arrays (what a Dask worker
    returns)."""
    ds = evaluate_points(cols, fish=fish, gait=gait, options=options, experiment=experiment,
                         engine=engine, progress=progress)
    out = {k: ds[k].values for k in ds.data_vars}
    out["status"] = ds["status"].values
    return out


# ----------------------------------------------------------------------------------------------
# the store on disk

def _zarr():
    try:
        import zarr
    except ImportError:
        raise ParameterError("a store needs zarr: pip install 'labriform[store]'") from None
    return zarr


@contextlib.contextmanager
def _quiet_zarr():
    """Silence zarr's notes on what the labriform files beside the arrays are (``sweep.json``,
    ``done/``: not Zarr nodes, on purpose) and on consolidated metadata under format 3."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Object at .* is not recognized")
        warnings.filterwarnings("ignore", message="Consolidated metadata is currently not part")
        yield


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _chunk_file(arrays, var: str, idx) -> str:
    """The chunk file (relative to the store) of block ``idx`` of variable ``var``."""
    return f"{var}/{arrays[var].metadata.encode_chunk_key(tuple(int(i) for i in idx))}"


def _init_store(store: Path, axes, metrics, block, identity, h, attrs) -> None:
    """Write the full grid's metadata: coordinates, NaN metrics and ``pending`` status as fill
    values (no chunk is written), then the manifest (by rename) that marks the store ready."""
    shape = tuple(a.size for a in axes.values())
    dims = tuple(axes)
    nan = np.broadcast_to(np.float64(np.nan), shape)
    data = {k: (dims, nan, {"units": dsp.UNITS.get(k, ""), "ancillary_variables": "status"})
            for k in metrics}
    coords = {k: (k, a, {"units": dsp.unit(k)}) for k, a in axes.items()}
    coords["status"] = (dims, np.broadcast_to(np.int8(_PENDING), shape), dsp.status_attrs())
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({k: v for k, v in attrs.items() if v is not None})
    ds.attrs.update({"labriform_store_format": FORMAT, "labriform_sweep_hash": h,
                     "labriform_sweep": json.dumps(identity, sort_keys=True)})
    enc = {k: {"chunks": block} for k in metrics}
    enc["status"] = {"chunks": block, "fill_value": _PENDING}
    for k, a in axes.items():
        enc[k] = {"chunks": (a.size,)}
    ds.to_zarr(store, mode="w", encoding=enc, zarr_format=3, consolidated=True)
    (store / DONE).mkdir(exist_ok=True)
    _write_atomic(store / MANIFEST, json.dumps(
        {"format": FORMAT, "hash": h, "identity": identity, "shape": list(shape),
         "block": list(block), "n_designs": int(math.prod(shape)),
         "n_blocks": int(math.prod(math.ceil(s / b) for s, b in zip(shape, block)))},
        indent=1, sort_keys=True))


def _check_store(store: Path, identity: dict, h: str) -> bool:
    """Whether ``store`` already holds this sweep (True) or is to be initialised (False);
    raises StoreError for anything else."""
    man = store / MANIFEST
    if not store.exists():
        return False
    if not store.is_dir():
        raise StoreError(f"store {str(store)!r} is a file, not a directory")
    if man.exists():
        try:
            text = man.read_text(encoding="utf-8")
            old = json.loads(text)
            if not isinstance(old, dict):
                raise ValueError("not a JSON object")
        except (OSError, UnicodeDecodeError, ValueError) as e:
            cause = "it is empty" if man.exists() and man.stat().st_size == 0 else \
                f"{type(e).__name__}: {e}"
            raise StoreError(f"store {str(store)!r}: manifest {MANIFEST} is unreadable ({cause}), "
                             "so which sweep the store holds is unknown; delete the store or use "
                             "another path") from None
        if old.get("format") != FORMAT:
            raise StoreError(f"store {str(store)!r}: manifest {MANIFEST} has format "
                             f"{old.get('format')!r}, not {FORMAT!r}; delete the store or use "
                             "another path")
        if old.get("identity") != identity:
            diffs = identity_diff(old.get("identity") or {}, identity) or ["its record"]
            raise StoreError(f"store {str(store)!r} holds a different sweep: "
                             f"{'; '.join(diffs)} (use another store path, or delete it to start "
                             "again)")
        if old.get("hash") != h:
            raise StoreError(f"store {str(store)!r}: manifest {MANIFEST} hash {old.get('hash')!r} "
                             f"does not match its identity ({h}); the manifest was edited")
        return True
    entries = [p for p in store.iterdir()]
    if not entries:
        return False
    if (store / "manifest.json").exists() and any(store.glob("chunk-*.nc")):
        raise StoreError(f"store {str(store)!r} is a netCDF chunk store of an older labriform "
                         "(manifest.json, chunk-*.nc); use another path")
    # initialisation interrupted before the manifest was written: start it again only if the
    # zarr attributes say it is this very sweep and no block was marked done
    try:
        attrs = json.loads((store / "zarr.json").read_text(encoding="utf-8")).get("attributes", {})
    except (OSError, ValueError, AttributeError):
        attrs = {}
    done = list((store / DONE).glob("*.json")) if (store / DONE).is_dir() else []
    if attrs.get("labriform_sweep_hash") == h and not done:
        return False
    raise StoreError(f"store {str(store)!r} exists and is not a labriform sweep store (no "
                     f"{MANIFEST}); use another path")


def _verify(arrays, marker: Path, idx, region, h: str, names) -> str | None:
    """None if the block named by ``marker`` is intact; else the reason (file and cause)."""
    rel = f"{DONE}/{marker.name}"
    try:
        m = json.loads(marker.read_text(encoding="utf-8"))
        if not isinstance(m, dict):
            raise ValueError("not a JSON object")
    except (OSError, UnicodeDecodeError, ValueError) as e:
        return f"done marker {rel} is unreadable ({'empty' if not marker.stat().st_size else e})"
    if m.get("sweep") != h:
        return f"done marker {rel} belongs to another sweep ({m.get('sweep')!r}, this is {h})"
    want_region = [[s.start, s.stop] for s in region]
    if m.get("block") != list(idx) or m.get("region") != want_region:
        return f"done marker {rel} names block {m.get('block')} region {m.get('region')}"
    sums = m.get("sha256") or {}
    for var in names:
        f = _chunk_file(arrays, var, idx)
        try:
            got = np.asarray(arrays[var][region])
        except Exception as e:  # noqa: BLE001 (any failure to decode is a corrupt chunk)
            return f"chunk file {f} cannot be read ({type(e).__name__}: {e})"
        if var not in sums:
            return f"done marker {rel} has no checksum for {var}"
        if _sha(got) != sums[var]:
            return (f"chunk file {f} does not hold what was written (sha256 mismatch: corrupt, "
                    "truncated, or from another store)")
    return None


def _write_block(arrays, store: Path, axes, idx, region, out: dict, h: str, names) -> None:
    """Write one block's region, flush it, read it back, then mark it done (by rename)."""
    dims = tuple(axes)
    shape = tuple(s.stop - s.start for s in region)
    data = {k: (dims, np.asarray(out[k], dtype=np.float64).reshape(shape))
            for k in names if k != "status"}
    status = np.asarray(out["status"], dtype=np.int8).reshape(shape)
    ds = xr.Dataset(data, coords={"status": (dims, status)})
    ds.to_zarr(store, region=dict(zip(dims, region)), consolidated=False)
    sums = {}
    for var in names:
        f = store / _chunk_file(arrays, var, idx)
        if f.exists():
            with open(f, "rb+") as fh:
                os.fsync(fh.fileno())
            _fsync_dir(f.parent)
        want = status if var == "status" else data[var][1]
        back = np.asarray(arrays[var][region])
        if _sha(back) != _sha(want):
            raise StoreError(f"store {str(store)!r}: chunk file {f.relative_to(store)} reads back "
                             "different from what was written")
        sums[var] = _sha(want)
    _write_atomic(store / DONE / _block_name(idx), json.dumps(
        {"sweep": h, "block": list(idx), "region": [[s.start, s.stop] for s in region],
         "sha256": sums}, sort_keys=True))


def open_store(store: str | Path) -> xr.Dataset:
    """The sweep Dataset of a store (lazy, numpy-backed: no dask needed); unfinished blocks
    read as NaN with status ``pending``."""
    _zarr()
    with _quiet_zarr():
        ds = xr.open_zarr(store, chunks=None, consolidated=True)
    if "status" in ds.data_vars:
        ds = ds.set_coords("status")
    order = [k for k in dsp.METRICS.get(ds.attrs.get("experiment"), ()) if k in ds.data_vars]
    return ds[order + [k for k in ds.data_vars if k not in order]]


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
