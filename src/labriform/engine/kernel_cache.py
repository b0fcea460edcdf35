"""Where the fast engine's compiled kernels stand, without importing numba or the engine.

The command line asks, before it imports anything heavy, whether numba's cache already holds
the kernels for the current sources (:func:`is_compiled`), whether another process is compiling
them (:func:`compiling_elsewhere`), and starts a compile in a detached process
(:func:`compile_in_background`). The compile itself, and why it runs in a child process, is
:mod:`labriform.engine.fast.warm`; a stamp beside numba's cache records the digest of the
sources after a successful compile, and an advisory lock (:class:`Lock`) lets one compile run
at a time, whoever starts it.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

__all__ = ["PHYSICS_MODULES", "STAMP_NAME", "source_digest", "Lock", "is_compiled",
           "cache_writable", "compiling_elsewhere", "compile_in_background"]

#: the physics modules compiled into the kernels (their cache lives in labriform/__pycache__)
PHYSICS_MODULES = ("kinematics", "servo", "hydro", "joint", "body", "planform")
#: the stamp (beside numba's cache) holding the digest of the sources last compiled, per entry
#: point (``{}`` is ``serial`` or ``parallel``)
STAMP_NAME = "kernels-compiled-{}.sha256"
#: set in a compiling child's environment (it compiles for itself)
CHILD_ENV = "LABRIFORM_COMPILING_KERNELS"
#: the fast engine's package folder
FAST_DIR = Path(__file__).resolve().parent / "fast"


def source_digest() -> str:
    """sha256 of every source the kernels are compiled from (the fast engine's package and
    :data:`PHYSICS_MODULES`)."""
    core = FAST_DIR.parents[1]
    sources = sorted(FAST_DIR.glob("*.py")) + [core / f"{m}.py" for m in PHYSICS_MODULES]
    h = hashlib.sha256()
    for path in sources:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _numba_off() -> bool:
    """numba's JIT disabled or its cache moved (read from the environment, as numba does)."""
    return os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0") \
        or bool(os.environ.get("NUMBA_CACHE_DIR"))


def stamp_path(entry: str = "serial") -> Path:
    return FAST_DIR / "__pycache__" / STAMP_NAME.format(entry)


def lock_path(entry: str) -> Path:
    return stamp_path(entry).with_suffix(".lock")


class Lock:
    """An exclusive advisory lock (``fcntl.flock``) on the entry's lock file, so that one
    compile runs at a time, whoever starts it (a command in the foreground, a background
    compile, a test). Where flock is unavailable (not POSIX) it locks nothing."""

    def __init__(self, entry: str, blocking: bool = True):
        self.path, self.blocking, self.fh, self.held = lock_path(entry), blocking, None, False

    def __enter__(self):
        try:
            import fcntl
        except ImportError:      # pragma: no cover - not POSIX
            self.held = True
            return self
        self.path.parent.mkdir(exist_ok=True)
        self.fh = open(self.path, "a")
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | (0 if self.blocking else fcntl.LOCK_NB))
            self.held = True
        except OSError:
            self.fh.close()
            self.fh = None
        return self

    def __exit__(self, *exc):
        if self.fh is not None:
            self.fh.close()      # closing releases the lock
        return False


def is_compiled(entry: str = "serial") -> bool:
    """True if numba's cache holds ``entry`` for the current sources (or nothing needs it:
    JIT disabled, a private cache dir)."""
    if os.environ.get(CHILD_ENV) or _numba_off():
        return True
    try:
        stamp = stamp_path(entry)
        return stamp.is_file() and stamp.read_text() == source_digest()
    except OSError:
        return True              # no readable cache beside the sources: nothing to wait for


def compiling_elsewhere(entry: str = "serial") -> bool:
    """True if another process holds the compile lock of ``entry`` right now."""
    try:
        with Lock(entry, blocking=False) as lock:
            return not lock.held
    except OSError:
        return False


def cache_writable(entry: str = "serial") -> bool:
    """True if the stamp (and numba's cache) beside the sources can be written."""
    try:
        stamp_path(entry).parent.mkdir(exist_ok=True)
        probe = stamp_path(entry).with_suffix(".probe")
        probe.write_text("")
        probe.unlink()
    except OSError:
        return False
    return True


def compile_in_background(entry: str = "serial"):
    """Start compiling ``entry`` in a detached process (it takes the compile lock, so it never
    overlaps another compile, and writes the stamp when done); returns the process, or None
    where the cache cannot be written. Its output goes nowhere: a later command that finds no
    stamp compiles in the foreground and reports what failed."""
    if not cache_writable(entry):
        return None
    code = (f"from labriform.engine.fast import warm\n"
            f"warm.ensure_compiled({entry!r})\n")
    return subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
