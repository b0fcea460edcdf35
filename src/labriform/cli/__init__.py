"""``labriform`` command line: parses, loads, calls, prints. No physics here.

One module per command, each with ``register(subparsers)``: ``swim``, ``turn``, ``anchored``
(:mod:`.swim`, :mod:`.turn`, :mod:`.anchored`, sharing :func:`.simulation.add_simulation_command`),
``sweep``, ``reproduce``, ``design`` and ``identify``. Any user error prints one line on stderr
and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .._version import __version__
from ..params import ParameterError
from .common import UsageError

__all__ = ["main", "build_parser", "COMMANDS"]

#: the command modules, in help order
COMMANDS = ("swim", "turn", "anchored", "sweep", "reproduce", "design", "identify")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(f"{self.prog.removeprefix('labriform').strip() or 'usage'}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="labriform", description="Simulate and design pectoral-fin robotic "
                     "fish with passive feathering joints (Behbahani & Tan 2016).")
    parser.add_argument("--version", action="version", version=f"labriform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``labriform`` console script; returns the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except (UsageError, ParameterError) as e:
        print(f"labriform: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as e:
        print(f"labriform: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # an integration that failed: not the user's input
        print(f"labriform: failed: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("labriform: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
