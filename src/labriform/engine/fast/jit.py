"""Compiled twins of the physics layer's scalar functions (one source, two callers).

The physics modules (:mod:`labriform.kinematics`, :mod:`labriform.hydro`,
:mod:`labriform.joint`, :mod:`labriform.body`) write each scalar formula once as a plain-float
Python function and never import numba; this module compiles those same functions for the
kernels (hapsira's ``core/jit.py`` pattern). The reference path calls the Python originals.

Every kernel is compiled with ``cache=True`` into numba's on-disk cache. Numba keys a cached
function on its own source file only: after editing a physics module or a kernel module, clear
the cache (``find src -name '*.nbi' -delete; find src -name '*.nbc' -delete``) so that callers
in other files are recompiled too.
"""

from __future__ import annotations

import functools
import types

from numba import njit

from ... import body as _body
from ... import hydro as _hydro
from ... import joint as _joint
from ... import kinematics as _kin

__all__ = ["CACHE", "FASTMATH", "jit", "kernel", "stroke_servo", "fin_frame", "frame_derivatives",
           "velocity_coefficients", "point_position", "fin_centre", "gauss_node", "gauss_weight",
           "span_moments_of", "locked_terms", "held", "feathering_moment", "drag_loads", "inertial_rates",
           "world_velocity"]

#: numba's on-disk cache for every kernel
CACHE = True
#: lets LLVM vectorise the blade-element quadrature sums (deterministic for a given build)
FASTMATH = {"reassoc", "contract", "nsz"}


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
    return njit(cache=CACHE, _nrt=False)(f)


def kernel(f=None, **flags):
    """``numba.njit(cache=True, **flags)`` for the engine's own kernels."""
    if f is None:
        return lambda g: njit(cache=CACHE, **flags)(g)
    return njit(cache=CACHE, **flags)(f)


# kinematics (servo, eqs 8-10, eq 12)
stroke_servo = jit(_kin.stroke_servo)
fin_frame = jit(_kin.fin_frame)
frame_derivatives = jit(_kin.frame_derivatives)
velocity_coefficients = jit(_kin.velocity_coefficients, frame_derivatives)
point_position = jit(_kin.point_position)
fin_centre = jit(_kin.fin_centre)
# hydro (quadrature, eqs 4-7)
gauss_node = jit(_hydro.gauss_node)
gauss_weight = jit(_hydro.gauss_weight)
span_moments_of = jit(_hydro.span_moments_of)
locked_terms = jit(_hydro.locked_terms, span_moments_of)
# joint (eq 17, stopper)
held = jit(_joint.held)
feathering_moment = jit(_joint.feathering_moment)
# body (eqs 20-31)
drag_loads = jit(_body.drag_loads)
inertial_rates = jit(_body.inertial_rates)
world_velocity = jit(_body.world_velocity)
