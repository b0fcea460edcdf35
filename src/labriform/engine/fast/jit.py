"""Compiled twins of the physics layer's scalar functions (one source, two callers).

The physics modules (:mod:`labriform.kinematics`, :mod:`labriform.hydro`,
:mod:`labriform.joint`, :mod:`labriform.body`) write each scalar formula once as a plain-float
Python function and never import numba; this module compiles those same functions for the
kernels (hapsira's ``core/jit.py`` pattern). The reference path calls the Python originals.

Every kernel is compiled with ``cache=True`` into numba's on-disk cache. Numba keys a cached
function on its own source file only, so a kernel would keep the compiled code of a physics
function (or kernel) of another file after that file changed. :func:`drop_stale_cache` guards
against that: on import it compares a digest of every source the kernels are compiled from
with the one stored beside the cache and, when they differ, deletes those cached kernels, so
that an edit anywhere recompiles all of them (what one kernel file gave before the split).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import os
import types

from pathlib import Path

import numba
from numba import njit
from numba.core import types as nbtypes

from ... import body as _body
from ... import hydro as _hydro
from ... import joint as _joint
from ... import kinematics as _kin
from ... import planform as _planform
from ... import servo as _servo
from ..kernel_cache import PHYSICS_MODULES, source_digest  # one digest, shared with the CLI

__all__ = ["CACHE", "FASTMATH", "PHYSICS_MODULES", "source_digest", "drop_stale_cache", "jit", "kernel",
           "stroke_servo", "fin_frame", "frame_derivatives",
           "velocity_coefficients", "point_position", "fin_centre", "gauss_node", "gauss_weight",
           "span_moments_of", "locked_terms", "locked_terms_of", "held", "feathering_moment", "drag_loads", "inertial_rates",
           "world_velocity", "piece_servo", "half_stroke", "rest_state", "wake", "reversal",
           "piece_end"]

#: numba's on-disk cache for every kernel
CACHE = True
#: lets LLVM vectorise the blade-element quadrature sums (deterministic for a given build)
FASTMATH = {"reassoc", "contract", "nsz"}


#: physics modules the kernels are compiled from that :data:`PHYSICS_MODULES` (shared with the
#: CLI's stamps) does not list: their sources join this module's stale-cache digest, so an edit
#: of them recompiles the kernels too
EXTRA_MODULES = tuple(m for m in ("planform",) if m not in PHYSICS_MODULES)


def _kernel_digest() -> str:
    digest = source_digest()
    if not EXTRA_MODULES:
        return digest
    core = Path(__file__).resolve().parents[2]
    h = hashlib.sha256(digest.encode())
    for m in EXTRA_MODULES:
        h.update((core / f"{m}.py").read_bytes())
    return h.hexdigest()


def drop_stale_cache() -> bool:
    """Delete the cached kernels if any source they are compiled from changed; True if it did.

    Sources: this package's modules, :data:`PHYSICS_MODULES` and :data:`EXTRA_MODULES`. The
    digest is kept in
    ``engine/fast/__pycache__/kernel-sources.sha256``. A relocated cache (``NUMBA_CACHE_DIR``)
    or an unwritable tree is left alone.
    """
    if numba.config.CACHE_DIR:
        return False
    here = Path(__file__).resolve().parent
    core = here.parents[1]
    digest = _kernel_digest()
    stamp = here / "__pycache__" / "kernel-sources.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return False
        for f in (here / "__pycache__").glob("*.nb[ic]"):
            f.unlink(missing_ok=True)
        for f in (core / "__pycache__").glob("*.nb[ic]"):
            if f.name.split(".", 1)[0] in PHYSICS_MODULES + EXTRA_MODULES:
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True


drop_stale_cache()


def _serialise_cache_saves() -> None:
    """Make numba's on-disk cache safe for processes that compile at the same time.

    numba adds an overload to its cache by reading the function's index, choosing a data file
    name the index does not hold, writing the index, then the data
    (``numba.core.caching.IndexDataCacheFile.save``). Two processes adding *different*
    overloads of one function at once can choose the same name, and the index then points one
    overload at the other's code (numba issues 4807 and 10128; measured here with eight threads
    saving eight keys at once: 119 of 160 loads wrong). The engine's compile and the segmented
    fin's run side by side (``labriform reproduce``) and share kernels with two overloads each
    (``turning.replay_turn``, ``periodic.replay_1d``, ``etd.matmul``), so every save holds an
    exclusive ``flock`` on one lock file per cache directory (saves are short; loads need no
    lock: numba replaces its files atomically). Not POSIX: left as numba has it.
    """
    try:
        import fcntl
    except ImportError:          # pragma: no cover - not POSIX
        return
    from numba.core import caching
    save = caching.IndexDataCacheFile.save
    if getattr(save, "labriform_locked", False):
        return

    def locked_save(self, key, data):
        try:
            fh = open(os.path.join(self._cache_path, "labriform-save.lock"), "a")
        except OSError:          # numba's own save will say what is wrong with the directory
            return save(self, key, data)
        with fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            return save(self, key, data)     # closing the file releases the lock

    locked_save.labriform_locked = True
    caching.IndexDataCacheFile.save = locked_save


_serialise_cache_saves()


def _plain_arguments(disp, keep=()):
    """Compile ``disp`` for the types of its arguments, not for their constant values, except
    the arguments named in ``keep``.

    Numba types a constant argument of a call from one kernel to another as a literal
    (``Literal[bool](True)``, ``Literal[int](0)``) and compiles the callee once per literal
    value seen, besides the plain ``bool`` / ``int64`` version: the fin's stage, step and event
    kernels were compiled three to six times each (106 specialisations for the serial entry
    point, 43 s of compile). Every call here resolves to the plain types instead (the branches
    on such an argument are taken at run time) -- except for the arguments in ``keep``, whose
    constant value is worth a version of its own: a flag that removes a hot loop's work (the
    fin step's ``coupled``, measured: the default map ~12 % slower without it).
    """
    resolve = disp.get_call_template
    names = list(inspect.signature(disp.py_func).parameters)
    kept = frozenset(names.index(k) for k in keep)

    def get_call_template(args, kws):
        return resolve(tuple(a if j in kept else nbtypes.unliteral(a) for j, a in enumerate(args)),
                       {k: v if k in keep else nbtypes.unliteral(v) for k, v in kws.items()})

    disp.get_call_template = get_call_template
    return disp


def jit(f, *calls):
    """Compile a plain-float physics function ``f`` for the kernels.

    ``calls`` are compiled twins of the physics functions ``f`` calls: the compiled ``f`` sees
    them under their own names (a copy of ``f`` over its module's globals with those names
    rebound), so a physics function may call another and both stay plain Python. No allocation,
    so no reference counting (``_nrt=False``: numba would otherwise incref and decref every
    array argument of every call).
    """
    if calls:
        g = dict(f.__globals__)
        g.update({c.py_func.__name__: c for c in calls})
        h = types.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)
        functools.update_wrapper(h, f)
        del h.__wrapped__
        f = h
    return _plain_arguments(njit(cache=CACHE, _nrt=False)(f))


def kernel(f=None, *, literals=(), **flags):
    """``numba.njit(cache=True, **flags)`` for the engine's own kernels, compiled for its
    arguments' types (:func:`_plain_arguments`), and for the constant values of the arguments
    named in ``literals``."""
    def wrap(g):
        return _plain_arguments(njit(cache=CACHE, **flags)(g), literals)
    return wrap if f is None else wrap(f)


# kinematics (servo, eqs 8-10, eq 12)
stroke_servo = jit(_kin.stroke_servo)
fin_frame = jit(_kin.fin_frame)
frame_derivatives = jit(_kin.frame_derivatives)
velocity_coefficients = jit(_kin.velocity_coefficients, frame_derivatives)
point_position = jit(_kin.point_position)
fin_centre = jit(_kin.fin_centre, point_position)
# commanded servo schedules (DESIGN §7 item 6; the stepping kernel)
piece_servo = jit(_servo.piece_servo)
half_stroke = jit(_servo.half_stroke)
_set_piece = jit(_servo._set_piece)
rest_state = jit(_servo.rest_state, _set_piece)
_take_pending = jit(_servo._take_pending)
_start_beat = jit(_servo._start_beat, _set_piece)
wake = jit(_servo.wake, _take_pending, _start_beat)
piece_end = jit(_servo.piece_end)
reversal = jit(_servo.reversal, piece_end, _take_pending, _start_beat, rest_state, half_stroke,
               _set_piece)
# hydro (quadrature, eqs 4-7)
gauss_node = jit(_hydro.gauss_node)
gauss_weight = jit(_hydro.gauss_weight)
span_moments_of = jit(_hydro.span_moments_of)
locked_terms = jit(_hydro.locked_terms)
# planform (DESIGN §7 item 1: the power stroke's closed form for any planform)
locked_terms_of = jit(_planform.locked_terms_of)
# joint (eq 17, stopper)
held = jit(_joint.held)
feathering_moment = jit(_joint.feathering_moment)
# body (eqs 20-31)
drag_loads = jit(_body.drag_loads)
inertial_rates = jit(_body.inertial_rates)
world_velocity = jit(_body.world_velocity)
