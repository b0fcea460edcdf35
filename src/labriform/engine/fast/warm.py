"""Compile the kernels in a child process, so that every process runs numba's cached code.

Why: the kernels' blade-element sums are compiled with ``fastmath`` (reassociation lets LLVM
vectorise them: 1.6x the map speed, 2.6x on the contact stopper), and numba's in-process JIT
and the object code it writes to its on-disk cache vectorise them differently. A process that
compiled the kernels itself therefore differs in the last bits from one that loaded them from
the cache (measured: up to 1.2e-13 relative on well-conditioned designs, 2.6e-4 on marches with
the contact stopper), so a sweep resumed in a new process, or spread over Dask workers, would
not be bitwise equal to one run in a single process. Compiling in a child and loading the
cache here makes every process run the same object code.

:func:`ensure_compiled` is called by :func:`labriform.engine.fast.run_table` before its first
kernel call. It does nothing when the kernels are already in the cache for the current sources
(a stamp beside the cache records the sources' digest after a successful compile), when numba's
cache cannot be written (the process then compiles for itself, as numba does), or inside the
child itself.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba

from .jit import source_digest

__all__ = ["ensure_compiled", "STAMP_NAME"]

#: the stamp (beside numba's cache) holding the digest of the sources last compiled
STAMP_NAME = "kernels-compiled.sha256"
#: set in the child's environment so that it compiles for itself
_CHILD = "LABRIFORM_COMPILING_KERNELS"
#: compiled (or found compiled) in this process already
_done = False

_CHILD_CODE = (
    "import numpy as np\n"
    "from labriform.engine.fast import table\n"
    "table.warmup()\n"
    # a batch above SERIAL_MAX compiles the parallel entry point too
    "table.evaluate_points({'freq': np.linspace(1.0, 2.0, table.SERIAL_MAX + 1)},\n"
    "                      table.SERIAL_MAX + 1, fish=table.Fish(), gait=table.Gait(),\n"
    "                      options=table.ModelOptions(), experiment='forward')\n")


def _stamp() -> Path:
    return Path(__file__).resolve().parent / "__pycache__" / STAMP_NAME


def ensure_compiled() -> bool:
    """Make sure numba's cache holds the kernels for the current sources; True if it compiled.

    Raises RuntimeError if the child fails (its last line of stderr says why).
    """
    global _done
    if _done or os.environ.get(_CHILD) or numba.config.DISABLE_JIT or numba.config.CACHE_DIR:
        _done = True
        return False
    stamp = _stamp()
    digest = source_digest()
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            _done = True
            return False
        stamp.parent.mkdir(exist_ok=True)
        probe = stamp.with_suffix(".probe")
        probe.write_text("")
        probe.unlink()
    except OSError:          # no writable cache beside the sources: compile in-process
        _done = True
        return False
    env = dict(os.environ, **{_CHILD: "1"})
    r = subprocess.run([sys.executable, "-c", _CHILD_CODE], env=env, capture_output=True,
                       text=True)
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"compiling the fast engine's kernels failed: {last}")
    stamp.write_text(digest)
    _done = True
    return True
