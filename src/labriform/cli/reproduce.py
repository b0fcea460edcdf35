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


def _compile_announced(quiet: bool) -> None:
    """On a fresh install, compile the fast engine's batch kernels before the studies, saying
    so on stderr with the time (:func:`.simulation._announce_compile`; silent where numba's
    cache already holds them), the segmented fin's compiling beside them on the other core."""
    from ..engine.fast import warm
    from .simulation import _announce_compile

    def chain_beside():                  # once the engine's compile leaves a core free
        if not warm.is_compiled("chain") and not warm.compiling_elsewhere("chain"):
            warm.compile_in_background("chain")

    stop = (lambda: None) if quiet else _announce_compile()
    try:
        warm.ensure_compiled("serial", then=chain_beside)
    finally:
        stop()


_ANIMATION_CHILD = (
    "import pathlib, sys\n"
    "from labriform.studies.fin import fin_animation\n"
    "gif, cap = fin_animation()\n"
    "d = pathlib.Path(sys.argv[1])\n"
    "(d / 'caption.txt').write_text(cap, encoding='utf-8')\n"
    "(d / 'fin.gif').write_bytes(gif)\n")


class _AnimationChild:
    """The fin study's animation (:func:`labriform.studies.fin.fin_animation`: the reference
    path, scipy, one core) drawn by a child process while the paper's studies run in this one
    (the design stage's optimiser leaves a core free); :meth:`result` waits for it, and draws
    it here instead if the child failed."""

    def __init__(self):
        import subprocess
        import tempfile
        self._dir = tempfile.TemporaryDirectory(prefix="labriform-animation-")
        self._proc = subprocess.Popen([sys.executable, "-c", _ANIMATION_CHILD, self._dir.name],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def result(self) -> tuple[bytes, str]:
        from pathlib import Path
        try:
            d = Path(self._dir.name)
            if self._proc.wait() == 0 and (d / "fin.gif").is_file():
                return (d / "fin.gif").read_bytes(), (d / "caption.txt").read_text("utf-8")
            from ..studies.fin import fin_animation
            return fin_animation()
        finally:
            self.close()

    def close(self) -> None:
        """Stop the child if it still runs (the studies failed) and remove its folder."""
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._dir.cleanup()


def _run_reproduce(args) -> int:
    from ..io import apply_option
    from ..params import ModelOptions
    from ..report import write_report
    from ..studies import FULL, QUICK, ResultWriter, run_all, write_outputs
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
    if args.engine == "fast":
        _compile_announced(quiet=args.quiet)
    animation = _AnimationChild()
    # each study's figures and data are written as its stage ends (~12 s of drawing in all
    # on a 2-core machine), beside the segmented fin's first compile, not after the fin stage
    writer = ResultWriter(args.out)
    try:
        run = run_all(resolution, options=options, engine=args.engine, progress=progress,
                      animation=animation.result, on_result=writer)
    finally:
        animation.close()
    command = " ".join(["labriform reproduce --out", shlex.quote(str(args.out))]
                       + (["--quick"] if args.quick else [])
                       + ([f"--engine {args.engine}"] if args.engine != "fast" else [])
                       + [f"--option {shlex.quote(o)}" for o in args.option])
    written = write_outputs(run, args.out, writer=writer)
    write_report(run, written.folder / "index.html", files=written.files, pngs=written.pngs,
                 command=command)
    el = time.perf_counter() - t0
    if not args.quiet:
        print(f"[{el:6.1f} s] wrote {args.out}/index.html — the model reproduces "
              f"{run.n_reproduced} of {run.n_evaluated} findings", file=sys.stderr)
    print(f"{args.out}/index.html")
    return 0
