"""The identity of a sweep (axes in order, grid values, experiment, engine, every parameter and
option, block shape, version), its hash, and what differs between two of them."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import fields, is_dataclass

import numpy as np

from .._version import __version__
from ..params import Fish, Gait, ModelOptions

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
