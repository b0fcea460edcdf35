"""``labriform reproduce``: every study of the paper into a report.

``reproduce --out DIR`` runs every study of the paper (figs 8–16, Table 2, the model-option
comparison, the design question's Pareto fronts) and writes figures, data, ``table2.csv``, the
knee designs and the HTML report ``DIR/index.html``; progress goes to stderr.
"""

from __future__ import annotations

import shlex
import sys
import time

from ..params import ParameterError

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``reproduce`` subcommand."""
    p = subparsers.add_parser(
        "reproduce", help="regenerate every result of the paper (figs 8-16, Table 2) and an "
                          "HTML report of which findings the model reproduces",
        description="Run all of the paper's studies with the fast engine and write DIR/fig08.png "
                    "... fig16.png, options.png, design.png (and .svg), each study's data as "
                    "netCDF, DIR/table2.csv, the design study's knee designs "
                    "(DIR/design_knee_*.toml), DIR/findings.json and the report "
                    "DIR/index.html.")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids (a preview in seconds; findings on few points)")
    p.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="fast: batched kernel (default); reference: scipy, very slow")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="model option for every study, e.g. stopper=contact (repeatable); the "
                        "option comparison varies stopper and flow around these")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=_run_reproduce)


# ---------------------------------------------------------------------------- reproduce

class _StderrProgress:
    """Progress lines on stderr: each stage's start, every ~10 % and its end."""

    def __init__(self, stream=None):
        from ..studies.reproduce import STAGES
        self.stages = STAGES
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.last: dict[str, int] = {}

    def __call__(self, stage: str, done: int, total: int) -> None:
        el = time.perf_counter() - self.t0
        if total < 0:
            print(f"[{el:6.1f} s] {stage}: {self.stages.get(stage, '')}", file=self.stream,
                  flush=True)
            return
        step = max(1, total // 10)
        if done == total or done - self.last.get(stage, 0) >= step:
            self.last[stage] = done
            print(f"[{el:6.1f} s] {stage}: {done}/{total} designs", file=self.stream,
                  flush=True)


def _compile_announced(quiet: bool, meanwhile=None):
    """On a fresh install, compile the fast engine's batch kernels before the studies, saying
    so on stderr with the time (:func:`.simulation._announce_compile`; silent where numba's
    cache already holds them), the segmented fin's compiling beside them on the other core.

    ``meanwhile`` (a callable, no numba in it) runs in a thread while this process waits for
    the compiling child, where there is a compile to wait for; returns a callable giving its
    result (or None without one), which re-raises what it raised."""
    from ..engine.fast import warm
    from .simulation import _announce_compile
    if not warm.is_compiled("chain") and not warm.compiling_elsewhere("chain"):
        warm.compile_in_background("chain")
    pending = None
    if meanwhile is not None and not warm.is_compiled("parallel"):
        pending = _Background(meanwhile)
    stop = (lambda: None) if quiet else _announce_compile()
    try:
        warm.ensure_compiled("parallel")
    finally:
        stop()
    return pending.result if pending is not None else None


class _Background:
    """``fn()`` in a daemon thread (Ctrl-C never waits for it); :meth:`result` joins it and
    returns its value or re-raises its exception."""

    def __init__(self, fn):
        import threading
        self._out: list = []
        self._thread = threading.Thread(target=self._run, args=(fn,), daemon=True,
                                        name="labriform-reproduce-meanwhile")
        self._thread.start()

    def _run(self, fn) -> None:
        try:
            self._out.append((True, fn()))
        except BaseException as e:          # handed to the caller of result()
            self._out.append((False, e))

    def result(self):
        self._thread.join()
        ok, value = self._out[0]
        if not ok:
            raise value
        return value


def _run_reproduce(args) -> int:
    from ..io import apply_option
    from ..params import ModelOptions
    from ..report import write_report
    from ..studies import FULL, QUICK, run_all, write_outputs
    from .common import check_output_path

    # a bad --out is refused before the studies run, never after
    check_output_path(args.out, flag="--out", kind="dir")
    options = ModelOptions()
    for item in args.option:
        if "=" not in item:
            raise ParameterError(f"--option {item!r} is invalid: expected KEY=VALUE, e.g. "
                                 "stopper=contact")
        k, v = (s.strip() for s in item.split("=", 1))
        options = apply_option(options, k, v)
    resolution = QUICK if args.quick else FULL
    progress = None if args.quiet else _StderrProgress()
    t0 = time.perf_counter()
    animation = None
    if args.engine == "fast":
        # the fin study's animation (the reference path: scipy, no numba) is drawn while the
        # kernels compile, on the core the segmented fin's compile leaves free once done
        from ..studies.fin import fin_animation
        animation = _compile_announced(quiet=args.quiet, meanwhile=fin_animation)
    run = run_all(resolution, options=options, engine=args.engine, progress=progress,
                  animation=animation)
    command = " ".join(["labriform reproduce --out", shlex.quote(str(args.out))]
                       + (["--quick"] if args.quick else [])
                       + ([f"--engine {args.engine}"] if args.engine != "fast" else [])
                       + [f"--option {shlex.quote(o)}" for o in args.option])
    written = write_outputs(run, args.out)
    write_report(run, written.folder / "index.html", files=written.files, pngs=written.pngs,
                 command=command)
    el = time.perf_counter() - t0
    if not args.quiet:
        print(f"[{el:6.1f} s] wrote {args.out}/index.html — the model reproduces "
              f"{run.n_reproduced} of {run.n_evaluated} findings", file=sys.stderr)
    print(f"{args.out}/index.html")
    return 0
