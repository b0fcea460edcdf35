"""One part of the engine's compile (:data:`.warm.COMPILE_PARTS`), run in a child process by
:func:`.warm.ensure_compiled` beside the other part."""

from __future__ import annotations

import importlib

import numba
import numpy as np

from . import layout as K
from .table import Fish, Gait, ModelOptions, design_table, kernel_inputs
from .warm import COMPILE_PARTS

__all__ = ["compile_part"]


def compile_part(part: str) -> None:
    """Compile the kernels of :data:`COMPILE_PARTS` ``[part]`` into numba's cache, for the
    argument types :func:`.drivers.run_design` calls them with (those of one design's row, its
    ``Q`` and coefficients), without running them; the whole entry point's compile then loads
    them. A type that differs from run_design's only costs time: run_design compiles its own."""
    P, opts = design_table({"freq": np.array([1.5])}, 1, fish=Fish(), gait=Gait(),
                           options=ModelOptions(), experiment="forward")
    prm = np.ascontiguousarray(P[0])
    Q, coef_p, coef_r = kernel_inputs(prm, opts)
    out = np.full(K.N_OUT, np.nan)
    sig = tuple(numba.typeof(a) for a in (prm, opts, Q, coef_p, coef_r, out))
    for name in COMPILE_PARTS[part]:
        mod, fn = name.split(".")
        disp = getattr(importlib.import_module(f"{__package__}.{mod}"), fn)
        disp.compile(sig + ((numba.typeof(opts[K.O_ORBIT_MAXCYC]),) if fn == "contact_orbit"
                            else ()))
