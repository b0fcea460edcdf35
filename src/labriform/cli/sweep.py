"""``labriform sweep``: evaluate a grid of designs and save it as a netCDF Dataset or a Zarr store.

Example (the paper's fig 16a map, 10^4 designs in a few seconds on the fast engine)::

    labriform sweep --joint JF1 --grid K_S=1e-5:1e-3:100:log --grid freq=0.5:3:100 --out map.nc

A grid is ``name=start:stop:num[:log]`` or ``name=v1,v2,...``; ``name`` is any flat parameter
(``K_S``, ``K_D``, ``C_D``, ...; SI units), ``freq`` [Hz], ``amplitude`` [deg] or ``pr``.
Sweeping ``K_S`` keeps the joint's ``kappa = K_D / K_S`` unless ``K_D`` is swept too (paper
section 5). The Dataset has one dimension per grid, named after it, the experiment's metrics
as data variables (SI units, efficiencies as fractions), the per-design ``status`` (why a metric
is NaN) and the base parameters, options and package version as attributes. With
``--store map.zarr`` the sweep goes into a Zarr store block by block, resumable
(:mod:`labriform.scaleout`). No physics here: parsing, calling :func:`labriform.evaluate`,
saving, printing.
"""

from __future__ import annotations

import math
import shlex
import sys
import time

import numpy as np

from .common import EXPERIMENT_CHOICES
from ..designspace import experiment as experiment_spec

__all__ = ["register", "run", "ProgressBar", "summary"]



def register(subparsers) -> None:
    """Add the ``sweep`` subcommand to the ``labriform`` parser."""
    from .common import add_design_arguments
    desc = ("evaluate a grid of designs (outer product of the --grid axes) on the fast batched "
            "engine and save the metrics as a netCDF Dataset or a Zarr store")
    p = subparsers.add_parser("sweep", help=desc, description=desc)
    add_design_arguments(p)
    p.add_argument("--grid", action="append", required=True, metavar="NAME=SPEC",
                   help="a grid axis: NAME=start:stop:num[:log] or NAME=v1,v2,... ; NAME is any "
                        "parameter (SI units, e.g. K_S, K_D, C_D) or freq [Hz], amplitude [deg], "
                        "pr (repeatable; one dimension each)")
    p.add_argument("--experiment", choices=EXPERIMENT_CHOICES, default="forward",
                   help="forward swimming (default), turning, or anchored body")
    p.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="fast: batched numba kernel (default); reference: scipy, ~5 s a design")
    p.add_argument("--out", metavar="FILE.nc", help="write the Dataset to this netCDF file")
    p.add_argument("--store", metavar="MAP.zarr",
                   help="write the sweep into this Zarr store block by block as it runs (needs "
                        "the store extra: pip install 'labriform[store]'); readable with "
                        "xarray.open_zarr meanwhile (unfinished blocks: NaN, status pending); "
                        "rerunning the same command resumes an interrupted sweep without "
                        "recomputing finished blocks, and a different sweep is refused")
    p.add_argument("--chunk-size", default="2000", metavar="N|AxB..",
                   help="the block written at a time with --store: at most N designs (default "
                        "2000; the last axes are filled first), or one length per axis, e.g. "
                        "50x100")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="compute the blocks on a Dask cluster (needs --store and the dask extra), "
                        "e.g. tcp://10.0.0.5:8786")
    p.add_argument("--progress", action="store_true",
                   help="show a progress bar on stderr (default: only when stderr is a terminal)")
    p.set_defaults(func=run)


class ProgressBar:
    """A plain-text progress bar on a stream, for ``progress(done, total)`` callbacks.

    The first call gives the starting point (designs a resumed sweep already had), and the
    rate, hence the ETA, counts only the work done since; :meth:`message` ends the bar's line
    before printing a line of its own, so messages never land in the middle of the bar.
    """

    def __init__(self, stream=None, width: int = 30, label: str = "sweep",
                 unit: str = "designs"):
        self.stream = stream or sys.stderr
        self.width = width
        self.label = label
        self.unit = unit
        self.t0 = time.perf_counter()
        self._start: int | None = None
        self._last = -1
        self._open = False      # a bar is drawn and its line not ended

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if self._start is None:
            self._start, self.t0 = done, now
        frac = done / total if total else 1.0
        filled = int(round(self.width * frac))
        if filled == self._last and done < total:
            return
        self._last = filled
        el = now - self.t0
        work = done - self._start
        eta = (total - done) * el / work if work > 0 and el > 0 else math.inf
        bar = "#" * filled + "-" * (self.width - filled)
        resumed = f" ({self._start} done before)" if self._start else ""
        msg = (f"\r{self.label}: [{bar}] {100 * frac:5.1f}% {done}/{total} {self.unit}{resumed}, "
               f"{el:.1f} s" + (f", ~{eta:.0f} s left" if done < total and math.isfinite(eta)
                                else ""))
        self.stream.write(msg)
        self._open = done < total
        if not self._open:
            self.stream.write("\n")
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line if one is drawn (before an error or interruption message)."""
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False

    def message(self, text: str) -> None:
        """Print one line, ending the bar's line first if one is drawn."""
        if self._open:
            self.stream.write("\n")
            self._open = False
            self._last = -1    # redraw the bar on the next update
        self.stream.write(text.rstrip("\n") + "\n")
        self.stream.flush()


def summary(ds, seconds: float | None = None) -> dict:
    """A JSON-able summary of a sweep Dataset: size, timing, the designs per status, and per
    metric its range, where its maximum lies and, where it is NaN, why (designs per status)."""
    from ..designspace import STATUS
    from ..sweep import status_counts
    from .common import jsonable
    dims = {d: int(ds.sizes[d]) for d in ds.dims}
    n = int(np.prod(list(dims.values()))) if dims else 1
    out = {"experiment": ds.attrs.get("experiment"), "engine": ds.attrs.get("engine"),
           "designs": n, "dims": dims,
           "grid": {d: [float(ds[d].values.min()), float(ds[d].values.max()), int(ds.sizes[d])]
                    for d in ds.dims}}
    if seconds is not None:
        out["seconds"] = round(float(seconds), 4)
        out["designs_per_s"] = round(n / seconds, 1) if seconds > 0 else None
    status = ds["status"].values if "status" in ds.variables else None
    if status is not None:
        out["status"] = status_counts(status)
    metrics = {}
    for name, da in ds.data_vars.items():
        v = np.asarray(da.values, dtype=float)
        finite = np.isfinite(v)
        nan = np.isnan(v)
        entry = {"units": da.attrs.get("units", ""), "nan": int(nan.sum())}
        if status is not None and nan.any():
            s = np.broadcast_to(status, v.shape)[nan]
            entry["nan_status"] = {STATUS[c][0]: int(np.count_nonzero(s == c))
                                   for c in sorted(STATUS) if np.any(s == c)}
        if finite.any():
            entry["min"] = float(v[finite].min())
            entry["max"] = float(v[finite].max())
            idx = np.unravel_index(int(np.argmax(np.where(finite, v, -np.inf))), v.shape)
            entry["argmax"] = {d: float(ds[d].values[i]) for d, i in zip(da.dims, idx)}
        metrics[name] = entry
    out["metrics"] = metrics
    return jsonable(out)


def _why(m: dict) -> str:
    return ", ".join(f"{k} {name}" for name, k in (m.get("nan_status") or {}).items())


def _print_table(s: dict, file) -> None:
    grid = ", ".join(f"{d} {lo:g}..{hi:g} ({k})" for d, (lo, hi, k) in s["grid"].items())
    line = f"sweep ({s['experiment']}, {s['engine']} engine): {s['designs']} designs over {grid}"
    if "seconds" in s:
        line += f" in {s['seconds']:.2f} s"
    print(line, file=file)
    if "status" in s:
        counts = ", ".join(f"{k} {name}" for name, k in s["status"].items() if k)
        print(f"  {'status':<22} {counts}", file=file)
    for name, m in s["metrics"].items():
        if "max" not in m:
            print(f"  {name:<22} n/a ({_why(m) or 'no finite value'})", file=file)
            continue
        at = ", ".join(f"{d}={v:.4g}" for d, v in m["argmax"].items())
        nan = f"  (n/a: {_why(m) or m['nan']})" if m["nan"] else ""
        print(f"  {name:<22} {m['min']:.4g} .. {m['max']:.4g} {m['units']}  max at {at}{nan}",
              file=file)
    if s.get("store"):
        print(f"stored in {s['store']}", file=file)
    if s.get("out"):
        print(f"written to {s['out']}", file=file)


def _chunk_size(text: str):
    """``--chunk-size``: ``N`` (designs per block) or ``AxBx..`` (one block length per axis)."""
    from ..params import ParameterError
    t = str(text).strip().lower()
    try:
        parts = [int(x) for x in t.split("x")]
        if not parts or min(parts) < 1:
            raise ValueError
    except ValueError:
        raise ParameterError(f"--chunk-size {text!r} is invalid: expected N (designs per block, "
                             "an integer >= 1) or one block length per axis, e.g. 50x100"
                             ) from None
    return parts[0] if "x" not in t else tuple(parts)


def _compute(args, grid, fish, gait, options, experiment, chunk_size, progress, attrs):
    """The sweep itself: into the store (``--store``) or in memory."""
    from ..sweep import evaluate
    if args.store:
        from ..scaleout import sweep_to_store

        def report(text):
            if progress is not None:
                progress.message(f"labriform: {text}")
            else:
                print(f"labriform: {text}", file=sys.stderr)

        ds = sweep_to_store(grid, args.store, fish=fish, gait=gait, options=options,
                            experiment=experiment, engine=args.engine, chunk_size=chunk_size,
                            scheduler=args.scheduler, progress=progress, report=report,
                            attrs=attrs)
    else:
        ds = evaluate(grid, fish=fish, gait=gait, options=options, experiment=experiment,
                      engine=args.engine, progress=progress)
    return ds


def run(args) -> int:
    """Run ``labriform sweep``; returns the exit status."""
    from .._version import __version__
    from .common import design_from_args
    from ..io import netcdf_safe, write_netcdf
    from ..params import ParameterError
    from ..designspace import canonical_name, parse_grid
    fish, gait, options = design_from_args(args)
    grid, specs, seen = {}, {}, {}
    for spec in args.grid:
        name, vals = parse_grid(spec)
        c = canonical_name(name)
        if c in seen:
            raise ParameterError(f"--grid {spec!r}: parameter {c!r} is already gridded by "
                                 f"{seen[c]!r}")
        seen[c] = spec
        grid[name] = vals
        specs[name] = spec.split("=", 1)[1].strip()
    experiment = experiment_spec(args.experiment).name
    chunk_size = _chunk_size(args.chunk_size)
    if args.scheduler and not args.store:
        raise ParameterError("--scheduler needs --store MAP.zarr (the blocks are written there "
                             "as the workers finish them)")
    if isinstance(chunk_size, tuple) and len(chunk_size) != len(grid):
        raise ParameterError(f"--chunk-size {args.chunk_size!r} is invalid: give one block "
                             f"length per --grid axis ({len(grid)}), or a number of designs")
    show = args.progress or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    progress = ProgressBar() if show else None
    command = "labriform sweep " + " ".join(
        shlex.quote(a) for a in (sys.argv[2:] if len(sys.argv) > 2 and sys.argv[1] == "sweep"
                                 else []))
    extra = {**{f"grid_{k}": v for k, v in specs.items()}, "labriform_version": __version__}
    t0 = time.perf_counter()
    try:
        ds = _compute(args, grid, fish, gait, options, experiment, chunk_size, progress,
                      {**extra, "command": command})
    finally:               # an error or Ctrl-C: its line starts on a line of its own
        if progress is not None:
            progress.close()
    seconds = time.perf_counter() - t0
    ds.attrs.update(extra)
    ds.attrs["command"] = command
    if args.out:
        write_netcdf(netcdf_safe(ds), args.out)
    s = summary(ds, seconds)
    if args.store:
        s["store"] = args.store
    if args.out:
        s["out"] = args.out
    if args.json:
        import json
        print(json.dumps(s, indent=2))
    else:
        _print_table(s, sys.stdout)
    return 0
