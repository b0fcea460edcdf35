"""The store on disk: blocks of the grid, the Zarr arrays, atomic writes, done markers and their
verification (the layout is described in :mod:`labriform.scaleout`)."""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import math
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from .. import designspace as dsp
from ..params import ParameterError
from ..sweep import evaluate_points
from .identity import identity_diff

log = logging.getLogger("labriform.scaleout")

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
