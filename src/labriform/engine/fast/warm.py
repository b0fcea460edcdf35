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
import time

import numba

from ..kernel_cache import (STAMP_NAME, Lock, cache_writable, compile_in_background,
                            compiling_elsewhere, is_compiled, source_digest,
                            stamp_path)
from ..kernel_cache import CHILD_ENV as _CHILD

__all__ = ["ensure_compiled", "is_compiled", "cache_writable", "compile_in_background",
           "compiling_elsewhere", "COMPILE_PARTS", "STAMP_NAME"]

#: entry points compiled (or found compiled) in this process already
_done: set[str] = set()

#: what the child runs to compile each entry point: the engine's batch entry (one design of
#: the CLI or a map: a large batch runs it on several threads, :func:`.table.run_table`)
_CHILD_CODE = {
    "serial": "from labriform.engine.fast import table\ntable.warmup()\n",
    # the stepped simulation's kernels (labriform.control): serial and parallel batch
    "stepping": (
        "from labriform.engine.fast import stepping\n"
        "stepping.warmup()\n"),
    # the segmented fin's kernels (.chain, .chainstep, .flexfin: one batch entry for every experiment, run on threads)
    "chain": (
        "import numpy as np\n"
        "from labriform.engine.fast import flexfin\n"
        "from labriform.params import Fish, Gait, ModelOptions\n"
        "flexfin.evaluate_points({'freq': np.array([1.0])}, 1, fish=Fish(), gait=Gait(),\n"
        "                        options=ModelOptions(fin_segments=1), experiment='forward')\n"),
    # the segmented fin under the relative flow (.flexfin.run_pair_rows: one chain with the
    # body's surge, or both chains with the planar body, .chainpair), compiled on first use
    "chainpair": (
        "import numpy as np\n"
        "from labriform.engine.fast import flexfin\n"
        "from labriform.params import Fish, Gait, ModelOptions\n"
        "flexfin.evaluate_points({'freq': np.array([1.0])}, 1, fish=Fish(), gait=Gait(),\n"
        "                        options=ModelOptions(fin_segments=1, flow='relative'),\n"
        "                        experiment='turn', settle=0.5, n_cycles=1)\n"),
}


#: the engine's paths in two groups that compile side by side where there are two cores
#: (:func:`ensure_compiled`, each by :func:`.parts.compile_part` in a child): the fin step's
#: two versions (``coupled``) fall one in each, so the groups share little (32 s -> ~25 s)
COMPILE_PARTS = {
    "coupled": ("orbit.contact_orbit", "coupled.relative_forward"),
    "held": ("periodic.forward_periodic", "periodic.anchored_periodic", "turning.turn_periodic"),
}
#: entry points whose kernels are first compiled in parts, one child each
_PARTS = {"serial": tuple(COMPILE_PARTS)}
_PART_CODE = "from labriform.engine.fast import parts\nparts.compile_part({!r})\n"


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):      # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _compile_parts(entry: str, env: dict, free_core) -> None:
    """The parts of ``entry`` (:data:`_PARTS`) in children side by side; a part that fails is
    left to the whole entry's compile, which compiles what it needs and reports errors.
    (numba's cache saves are serialised across processes, :mod:`.jit`.)

    ``free_core()`` is called as soon as the first part ends: the parts take unequal times
    (41 and 55 s on a 2-core VM), and waiting for both left a core idle for the difference."""
    parts = _PARTS.get(entry, ())
    if len(parts) < 2 or _cores() < 2:
        return
    procs = [subprocess.Popen([sys.executable, "-c", _PART_CODE.format(p)], env=env,
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL) for p in parts]
    try:
        while all(proc.poll() is None for proc in procs):
            time.sleep(0.1)
        free_core()
    finally:
        for proc in procs:
            proc.wait()


def ensure_compiled(entry: str = "serial", *, then=None) -> bool:
    """Make sure numba's cache holds the kernel entry point ``entry`` (``"serial"``,
    ``"stepping"``, ``"chain"`` or ``"chainpair"``) for the current sources; True if it compiled it.

    ``then``: called once a core is free for other work -- once the first of the compile's
    side-by-side parts has ended, or at once where there is nothing (more) to compile
    (``labriform reproduce`` starts the segmented fin's compile there).

    Raises RuntimeError if the child fails (its last line of stderr says why).
    """
    state = {"then": then}

    def free_core():                      # ``then``, at most once
        fn, state["then"] = state["then"], None
        if fn is not None:
            fn()

    try:
        return _ensure_compiled(entry, free_core)
    finally:
        free_core()


def _ensure_compiled(entry: str, free_core) -> bool:
    if entry in _done:
        return False
    if os.environ.get(_CHILD) or numba.config.DISABLE_JIT or numba.config.CACHE_DIR:
        _done.add(entry)
        return False
    stamp = stamp_path(entry)
    digest = source_digest()
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            _done.add(entry)
            return False
        stamp.parent.mkdir(exist_ok=True)
        probe = stamp.with_suffix(".probe")
        probe.write_text("")
        probe.unlink()
    except OSError:          # no writable cache beside the sources: compile in-process
        _done.add(entry)
        return False
    with Lock(entry):       # one compile at a time (a background compile may be running)
        if stamp.is_file() and stamp.read_text() == digest:   # it finished meanwhile
            _done.add(entry)
            return False
        env = dict(os.environ, **{_CHILD: "1"})
        _compile_parts(entry, env, free_core)
        free_core()
        r = subprocess.run([sys.executable, "-c", _CHILD_CODE[entry]], env=env,
                           capture_output=True, text=True)
        if r.returncode != 0:
            last = (r.stderr.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"compiling the fast engine's kernels failed: {last}")
        stamp.write_text(digest)
    _done.add(entry)
    return True
