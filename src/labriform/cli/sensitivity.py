"""``labriform sensitivity``: Sobol' indices of a metric over design variables (issue 12).

Example (which of the joint stiffness and the fin-beat frequency drives the speed, and do
they interact?)::

    labriform sensitivity --var K_S=1e-6:1e-3:log --var freq=0.5:3 --metric speed_m_s \\
        --plot sobol.png --out indices.nc

The variables are ``labriform optimize``'s (``NAME=LO:HI`` uniform, ``NAME=LO:HI:log``
log-uniform, ``material=FLX980,DM9850`` each choice equally likely), independent, over the
base design of ``--joint`` / ``--config`` / ``--option``. Prints one row per variable with the
first-order index S1 and the total index ST, each with its confidence half-width (``--json``:
the same as JSON, NaN as null). No analysis here: parsing, calling
:func:`labriform.sensitivity.sensitivity`, printing and writing.
"""

from __future__ import annotations

import math
import sys

from ..designspace import EXPERIMENTS
from .common import EXPERIMENT_CHOICES

__all__ = ["register", "run"]

#: the metrics of every experiment, for the help
_METRICS = ", ".join(f"{e.name}: {' '.join(e.metrics)}" for e in EXPERIMENTS.values())


def register(subparsers) -> None:
    """Add the ``sensitivity`` subcommand to the ``labriform`` parser."""
    from ..sensitivity import DEFAULT_MAX_FAILED, DEFAULT_N_BASE, MAX_N_BASE, MIN_N_BASE
    from .common import add_design_arguments
    desc = ("global sensitivity of a metric to design variables: Sobol' first-order (S1) and "
            "total (ST) indices with confidence intervals (SALib: Saltelli sampling of a "
            "scrambled Sobol' sequence), over the variables of 'labriform optimize', all "
            "designs in one batch on the fast engine. S1: the share of the metric's variance "
            "a variable explains alone; ST: with its interactions (ST ~ 0: the variable does "
            "not matter over its range). A design whose metric is undefined is left out with "
            "its base sample (reported); more than --max-failed of them is refused. Needs "
            "the optimize extra: pip install 'labriform[optimize]'.")
    p = subparsers.add_parser("sensitivity", help="Sobol' sensitivity indices of a metric "
                              "over design variables", description=desc)
    p.add_argument("--var", action="append", required=True, metavar="NAME=LO:HI[:log]",
                   help="a variable, uniform on [LO, HI] (':log': log-uniform): any parameter "
                        "(SI units, e.g. K_S, C_D, rho), freq [Hz], amplitude [deg], pr, the "
                        "flexure's depth_mm, width_mm, thickness_mm [mm], kappa [s], or "
                        "material=FLX980,DM9850 (repeatable)")
    p.add_argument("--metric", required=True, metavar="METRIC",
                   help=f"the metric analysed, one of the experiment's ({_METRICS})")
    p.add_argument("--experiment", choices=EXPERIMENT_CHOICES, default="forward",
                   help="forward swimming (default), turning, or anchored body")
    p.add_argument("--samples", default=str(DEFAULT_N_BASE), metavar="N",
                   help=f"base samples, a power of 2 in [{MIN_N_BASE}, {MAX_N_BASE}] (default "
                        f"{DEFAULT_N_BASE}); the run evaluates N (D + 2) designs for D "
                        "variables (N (2 D + 2) with --second-order)")
    p.add_argument("--seed", default="0", metavar="S",
                   help="scrambles the Sobol' sequence and seeds the bootstrap (default 0): "
                        "the same seed gives the same indices")
    p.add_argument("--second-order", action="store_true",
                   help="also estimate the pairwise interaction indices S2")
    p.add_argument("--confidence", default="0.95", metavar="LEVEL",
                   help="level of the confidence intervals, in (0, 1) (default 0.95)")
    p.add_argument("--max-failed", default=str(DEFAULT_MAX_FAILED), metavar="FRACTION",
                   help="the largest fraction of base samples that may be left out because a "
                        f"design's metric is undefined (default {DEFAULT_MAX_FAILED}); beyond "
                        "it the run is refused, since leaving them out biases the indices")
    add_design_arguments(p)
    p.add_argument("--plot", metavar="FILE.png",
                   help="write a bar plot of S1 and ST with their intervals")
    p.add_argument("--out", metavar="FILE.nc",
                   help="write the indices as a netCDF Dataset over 'variable'")
    p.add_argument("--progress", action="store_true",
                   help="show a progress bar on stderr (default: only when stderr is a terminal)")
    p.set_defaults(func=run)


def _int(flag: str, text: str) -> int:
    from ..params import ParameterError
    try:
        return int(str(text).strip())
    except ValueError:
        raise ParameterError(f"{flag} {text!r} is invalid: expected an integer") from None


def _float(flag: str, text: str) -> float:
    from ..params import ParameterError
    try:
        v = float(str(text).strip())
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise ParameterError(f"{flag} {text!r} is invalid: expected a finite number")
    return v


def run(args) -> int:
    from ..io import write_netcdf
    from ..optimize.specs import MAX_VARIABLES, parse_variable
    from ..params import ParameterError
    from ..sensitivity import check_n_base, sensitivity
    from .common import design_from_args, jsonable
    from .sweep import ProgressBar

    variables = [parse_variable(v, source="--var") for v in args.var]
    if len(variables) > MAX_VARIABLES:
        raise ParameterError(f"--var is given {len(variables)} times: at most {MAX_VARIABLES}")
    exp = next(e for e in EXPERIMENTS.values() if args.experiment in (e.name, *e.aliases))
    if args.metric not in exp.metrics:
        raise ParameterError(f"--metric {args.metric!r} is invalid: unknown metric of the "
                             f"{exp.name} experiment; valid metrics: {', '.join(exp.metrics)}")
    n_base = check_n_base(_int("--samples", args.samples), len(variables), args.second_order,
                          flag="--samples")
    seed = _int("--seed", args.seed)
    if not 0 <= seed <= 2**32 - 1:
        raise ParameterError(f"--seed {seed} is invalid: must be an integer in [0, {2**32 - 1}]")
    confidence = _float("--confidence", args.confidence)
    if not 0.0 < confidence < 1.0:
        raise ParameterError(f"--confidence {args.confidence} is invalid: must be in (0, 1), "
                             "e.g. 0.95")
    max_failed = _float("--max-failed", args.max_failed)
    if not 0.0 <= max_failed <= 1.0:
        raise ParameterError(f"--max-failed {args.max_failed} is invalid: must be a fraction "
                             "in [0, 1], e.g. 0.05")
    fish, gait, options = design_from_args(args)   # also checks --plot and --out
    show = args.progress or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    progress = ProgressBar(label="sensitivity") if show else None
    try:
        result = sensitivity(variables, args.metric, fish=fish, gait=gait, options=options,
                             experiment=exp.name, n_base=n_base, seed=seed,
                             calc_second_order=args.second_order, confidence=confidence,
                             max_failed=max_failed, progress=progress)
    finally:               # an error or Ctrl-C: its line starts on a line of its own
        if progress is not None:
            progress.close()
    out = result.to_dict()
    if args.out:
        import shlex
        ds = result.to_xarray()
        ds.attrs["command"] = "labriform sensitivity " + " ".join(
            shlex.quote(a) for a in (sys.argv[2:] if len(sys.argv) > 2
                                     and sys.argv[1] == "sensitivity" else []))
        write_netcdf(ds, args.out)
        out["out"] = args.out
    if args.plot:
        fig = result.plot()
        fig.savefig(args.plot, dpi=120)
        out["plot"] = args.plot
    if args.json:
        import json
        print(json.dumps(jsonable(out), indent=2))
    else:
        print(result.table())
        for key, what in (("out", "indices"), ("plot", "figure")):
            if key in out:
                print(f"{what} written to {out[key]}")
    return 0
