"""``labriform animate``: a 3-D animation of the fins over one fin-beat cycle, in the body frame.

Runs the anchored experiment on the reference path (it keeps the series) and draws the last
whole cycle (:mod:`labriform.animation`): the servo arm, the fin at its planform, the
feathering and, for a segmented fin, the bending, with the time and stroke in each frame. Every
input, the output path and the writer (MP4 needs ffmpeg) are checked before the run.
"""

from __future__ import annotations

import json
import math
import sys
import time

from ..params import ParameterError
from .common import add_design_arguments, check_output_path, design_from_args

__all__ = ["register", "FRAMES_RANGE", "CYCLES_RANGE", "FPS_RANGE", "DPI_RANGE", "SUFFIXES"]

#: the flags' valid ranges: frames per cycle and cycles run (integers), frames per second,
#: dots per inch
FRAMES_RANGE, CYCLES_RANGE, FPS_RANGE, DPI_RANGE = (2, 1000), (1, 100), (1.0, 100.0), (20.0, 600.0)
#: the animation formats
SUFFIXES = (".gif", ".mp4")


def register(subparsers) -> None:
    help_ = ("a 3-D animation (GIF, or MP4 with ffmpeg) of the fins over one fin-beat cycle of "
             "the anchored experiment, in the body frame")
    p = subparsers.add_parser("animate", help=help_, description=help_)
    add_design_arguments(p)
    p.add_argument("--fins", choices=("left", "both"), default="both",
                   help="draw the left fin or both (default both)")
    p.add_argument("--frames", default=None,
                   help=f"frames per cycle, an integer from {FRAMES_RANGE[0]} to "
                        f"{FRAMES_RANGE[1]} (default 24)")
    p.add_argument("--cycles", default=None,
                   help=f"fin-beat cycles the anchored run lasts, {CYCLES_RANGE[0]} to "
                        f"{CYCLES_RANGE[1]}; the last one is drawn (default 5, the anchored "
                        "experiment's: the feathering settles within them; fewer is faster "
                        "for a slow segmented fin)")
    p.add_argument("--fps", default=None,
                   help=f"frames per second of the file, {FPS_RANGE[0]:g} to {FPS_RANGE[1]:g} "
                        "(default 12: one cycle of 24 frames in 2 s)")
    p.add_argument("--dpi", default=None,
                   help=f"resolution, {DPI_RANGE[0]:g} to {DPI_RANGE[1]:g} dots per inch "
                        "(default 100: 640 x 480 pixels)")
    p.add_argument("--progress", action="store_true",
                   help="show a progress bar of the frames on stderr (default: only when stderr "
                        "is a terminal)")
    p.add_argument("--out", default="fin.gif", metavar="FILE",
                   help="the animation file, .gif (Pillow) or .mp4 (needs ffmpeg); default "
                        "fin.gif")
    p.set_defaults(func=_animate)


def _integer(flag: str, v, lo: int, hi: int) -> int:
    text = str(v).strip()
    if text.isascii() and text.lstrip("+").isdigit():
        n = int(text)
        if lo <= n <= hi:
            return n
    raise ParameterError(f"{flag} {v!r} is invalid: must be an integer from {lo} to {hi}")


def _number(flag: str, v, lo: float, hi: float) -> float:
    text = str(v).strip()
    try:
        x = float(text) if text.isascii() else math.nan
    except ValueError:
        x = math.nan
    if not (math.isfinite(x) and lo <= x <= hi):
        raise ParameterError(f"{flag} {v!r} is invalid: must be a number in [{lo:g}, {hi:g}]")
    return x


def _animate(args) -> int:
    from ..animation import DEFAULT_FRAMES
    from ..plots import animation_writer_available, gif_memory_refusal

    n = DEFAULT_FRAMES
    if args.frames is not None:
        n = _integer("--frames", args.frames, *FRAMES_RANGE)
    cycles = 5 if args.cycles is None else _integer("--cycles", args.cycles, *CYCLES_RANGE)
    fps = 12.0 if args.fps is None else _number("--fps", args.fps, *FPS_RANGE)
    dpi = 100.0 if args.dpi is None else _number("--dpi", args.dpi, *DPI_RANGE)
    out = check_output_path(args.out, flag="--out", suffixes=SUFFIXES)
    suffix = out.suffix.lower()
    if not animation_writer_available(suffix):
        raise ParameterError(f"--out {str(args.out)!r} is invalid: writing {suffix} needs "
                             "ffmpeg, which is not installed; write a .gif instead")
    why = gif_memory_refusal(suffix, n, dpi, "--frames", "--dpi")
    if why is not None:
        raise ParameterError(why)
    fish, gait, options = design_from_args(args)
    from .. import animation
    from .. import experiments as ex
    from .simulation import header
    caveat = ex.current_caveat(fish, options)
    if caveat:
        print(f"labriform: note: {caveat}", file=sys.stderr)
    title = header(fish, gait, options, "anchored")
    t0 = time.perf_counter()
    frames = animation.anchored_frames(fish, gait, options, n, fins=args.fins, n_cycles=cycles,
                                       title=title)
    bar = None
    if args.progress or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()):
        from .sweep import ProgressBar
        bar = ProgressBar(label="animate", unit="frames")
        bar(0, frames.n_frames)          # its first call is where the count starts

    def progress(done, n):
        bar(done, n)
        if done == n:           # encoding a GIF takes about as long as drawing its frames
            print(f"animate: writing {out}", file=sys.stderr, flush=True)
    try:
        animation.write_animation(frames, out, fps=fps, dpi=dpi,
                                  progress=progress if bar is not None else None)
    finally:                    # an error or Ctrl-C: its line starts on a line of its own
        if bar is not None:
            bar.close()
    took = time.perf_counter() - t0
    if args.json:
        print(json.dumps({"path": str(out), "frames": frames.n_frames, "fins": args.fins,
                          "t_start_s": frames.t_start, "period_s": frames.period,
                          "fps": fps, "dpi": dpi, "seconds": took}, indent=2))
    else:
        print(f"animate: {frames.n_frames} frames of one cycle (t = {frames.t_start:.4g} to "
              f"{frames.t_start + frames.period:.4g} s, {args.fins} fin"
              f"{'s' if args.fins == 'both' else ''}) written to {out} in {took:.1f} s")
    return 0
