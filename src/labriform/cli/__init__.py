"""``labriform`` command line: parses, loads, calls, prints. No physics here.

One module per command, each with ``register(subparsers)``: ``swim``, ``turn``, ``anchored``
(:mod:`.swim`, :mod:`.turn`, :mod:`.anchored`, sharing :func:`.simulation.add_simulation_command`),
``sweep``, ``reproduce``, ``design``, ``identify``, ``optimize``, ``sensitivity`` and
``control``. Any user error prints one line on stderr and exits with status 2, without a
traceback; Ctrl-C at any moment (the imports included: this module imports nothing of
labriform until :func:`main` runs, inside its guard) prints one line and exits 130; a closed
output pipe (``labriform swim | head -1``) ends quietly with 141 (128 + SIGPIPE), as the
shell's own tools do.
"""

from __future__ import annotations

import sys

__all__ = ["main", "build_parser", "COMMANDS", "EXIT_USAGE", "EXIT_INTERRUPT", "EXIT_PIPE"]

#: the command modules, in help order
COMMANDS = ("swim", "turn", "anchored", "sweep", "reproduce", "design", "identify", "optimize",
            "sensitivity", "control", "animate")
#: exit statuses: a user error, Ctrl-C (128 + SIGINT), a closed output pipe (128 + SIGPIPE)
EXIT_USAGE, EXIT_INTERRUPT, EXIT_PIPE = 2, 130, 141


def build_parser():
    """The ``labriform`` argument parser (argparse): one-line errors, no abbreviated flags, and
    a single-valued flag given twice is refused (``--freq 1 --freq 2`` would silently keep 2)."""
    import argparse
    import importlib
    import re

    from .._version import __version__
    from .common import UsageError

    class _StoreOnce(argparse._StoreAction):
        def __call__(self, parser, namespace, values, option_string=None):
            seen = namespace.__dict__.setdefault("_given_flags", set())
            if self.dest in seen:
                raise UsageError(f"{parser.prog.removeprefix('labriform').strip()}: "
                                 f"{option_string} given twice ({getattr(namespace, self.dest)!r}"
                                 f" and {values!r}); give it once")
            seen.add(self.dest)
            super().__call__(parser, namespace, values, option_string)

    class _Parser(argparse.ArgumentParser):
        def __init__(self, *a, **kw):
            kw.setdefault("allow_abbrev", False)
            super().__init__(*a, **kw)
            self.register("action", None, _StoreOnce)
            self.register("action", "store", _StoreOnce)
            # "-inf", "-1e5", "-nan" are values, not flags (argparse knows only -1 and -.5)
            self._negative_number_matcher = re.compile(
                r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

        def error(self, message):  # one line, no usage dump
            raise UsageError(f"{self.prog.removeprefix('labriform').strip() or 'usage'}: "
                             f"{message}")

    parser = _Parser(prog="labriform", description="Simulate and design pectoral-fin robotic "
                     "fish with passive feathering joints (Behbahani & Tan 2016).")
    parser.add_argument("--version", action="version", version=f"labriform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _quiet_pipe() -> None:
    """After a closed pipe: point stdout at /dev/null so the interpreter's final flush of the
    unwritten buffer raises nothing at exit (the Python docs' idiom for SIGPIPE)."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


class _NeverRaised(Exception):
    """Placeholder for the error classes until their modules are imported."""


class _SigintSeen:
    """SIGINT handler that remembers the signal, then raises KeyboardInterrupt as Python's own
    does. Why: a C extension importing under Ctrl-C may swallow the KeyboardInterrupt and raise
    ImportError instead (numpy: "PyCapsule_Import could not import module 'datetime'"), and only
    the remembered signal tells that apart from a broken installation."""

    def __init__(self):
        self.seen = False

    def __call__(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt


def _watch_sigint():
    """Install a :class:`_SigintSeen` where Python's default handler is (main thread only);
    returns (watcher, previous handler or None when nothing was installed)."""
    import _signal as signal  # built in, no Python to run: "signal" would import enum (slow)
    watcher = _SigintSeen()
    try:
        previous = signal.getsignal(signal.SIGINT)
        if previous is not signal.default_int_handler:
            return watcher, None
        signal.signal(signal.SIGINT, watcher)
    except (ValueError, OSError):  # not the main thread: leave the handler alone
        return watcher, None
    return watcher, previous


def _restore_sigint(previous) -> None:
    if previous is not None:
        import _signal as signal
        try:
            signal.signal(signal.SIGINT, previous)
        except (ValueError, OSError):
            pass


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``labriform`` console script; returns the exit status.

    Run as the process (``argv`` None: the console script, ``python -m labriform``), an
    interrupted command ends the process at once after its one line (:func:`_exit_now`).
    """
    watcher, previous = None, None
    try:
        watcher, previous = _watch_sigint()
        status = _main(argv, watcher)
    except KeyboardInterrupt:  # before _main's own guard: while installing the watcher
        status = _interrupted(process=argv is None)
    finally:
        _restore_sigint(previous)
    if status == EXIT_INTERRUPT and argv is None:
        _exit_now(status)
    return status


def _exit_now(status: int) -> None:
    """Flush and leave without the interpreter's shutdown. Why: a library's worker threads can
    still be busy when Ctrl-C lands (zarr's I/O loop in the middle of a block write), and at
    shutdown they print tracebacks (``cannot schedule new futures after shutdown``) after the
    one line. Skipping it loses nothing a finished command made: the store's blocks, done
    markers and manifest are written atomically (a temporary file renamed into place), as a
    SIGKILL needs; an output the command was still writing is unfinished either way."""
    import os
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


def _main(argv, watcher) -> int:
    # the except clauses below name these: bound before the imports, so that a Ctrl-C during
    # the imports does not make evaluating them fail
    UsageError = ParameterError = _NeverRaised
    try:
        try:
            from ..params import ParameterError
            from .common import UsageError
            parser = build_parser()
            args = parser.parse_args(argv)
            args.__dict__.pop("_given_flags", None)
            if not getattr(args, "func", None):
                parser.print_help()
                return EXIT_USAGE
            status = int(args.func(args) or 0)
            sys.stdout.flush()
            return status
        except BrokenPipeError:
            _quiet_pipe()
            return EXIT_PIPE
        except (UsageError, ParameterError) as e:
            _error("error", e)
            return EXIT_USAGE
        except RecursionError as e:  # e.g. a pathologically nested input
            _error("error", f"input nested too deeply ({e})")
            return EXIT_USAGE
        except MemoryError:
            _error("error", "out of memory (a grid or input too large for this machine)")
            return EXIT_USAGE
        except (ValueError, OSError) as e:
            _error("error", e)
            return EXIT_USAGE
        except RuntimeError as e:  # an integration that failed: not the user's input
            _error("failed", e)
            return 1
        except ImportError as e:
            if not watcher.seen:  # a broken installation: one line, then the library's advice
                _error("failed", f"import failed ({type(e).__name__}: "
                       f"{str(e).strip().splitlines()[-1] if str(e).strip() else e!r})")
                return 1
            raise KeyboardInterrupt from e  # Ctrl-C swallowed by an extension's import
    except KeyboardInterrupt:
        return _interrupted(process=argv is None)


def _interrupted(process: bool = False) -> int:
    """The one line of an interrupted command. Run as the process (``process``: it ends at
    once, :func:`_exit_now`), Python's warnings are silenced first: a library's worker thread
    cut off mid-write (zarr's asyncio I/O loop) can warn of a coroutine never awaited between
    this line and the exit (seen once in CI: ``RuntimeWarning: Enable tracemalloc ...`` after
    the line)."""
    if process:
        import warnings
        warnings.simplefilter("ignore")
    try:
        print("labriform: interrupted", file=sys.stderr)
    except (OSError, ValueError, KeyboardInterrupt):
        pass
    return EXIT_INTERRUPT


def _error(kind: str, e) -> None:
    """One line on stderr (a message spanning lines is joined)."""
    text = " ".join(str(e).split("\n")).strip() or type(e).__name__
    try:
        print(f"labriform: {kind}: {text}", file=sys.stderr)
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
