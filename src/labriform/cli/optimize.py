"""``labriform optimize``: the best design, or the Pareto front of several objectives.

Example (the paper's section 6 question: which joint and frequency swim fastest for the least
energy, the feathering kept within 30 deg)::

    labriform optimize --var K_S=1e-6:1e-3:log --var freq=0.5:3 \\
        --objective max:speed_m_s --objective min:cost_of_transport \\
        --constraint "max_feathering_deg<=30" --budget 4000 --seed 1 \\
        --out front.nc --plot front.png --pick knee --pick-out best.toml

Variables are ``NAME=LO:HI[:log]`` (any parameter in SI units, ``freq`` Hz, ``amplitude`` deg,
``pr``; the flexure's ``depth_mm``, ``width_mm``, ``thickness_mm``, ``kappa`` s; or
``material=FLX980,DM9850``), objectives ``max:METRIC`` / ``min:METRIC`` (``@q05``, ``@mean``
over an identification's uncertainty), constraints ``METRIC<=V`` / ``METRIC>=V``. Parsing,
calling :func:`labriform.optimize.optimize`, printing and writing: no physics here.
"""

from __future__ import annotations

import json
import math
import sys

from .common import EXPERIMENT_CHOICES

__all__ = ["register", "run"]

#: at most this many front designs are printed in the table (evenly spaced along the front)
MAX_TABLE_ROWS = 15


def register(subparsers) -> None:
    """Add the ``optimize`` subcommand to the ``labriform`` parser."""
    from ..optimize import DEFAULT_POP_SIZE, MAX_BUDGET
    from .common import add_design_arguments
    desc = ("optimise a design: the best one for one objective, the Pareto front for several "
            "(pymoo's NSGA-II on the fast engine; needs the optimize extra: pip install "
            "'labriform[optimize]')")
    p = subparsers.add_parser("optimize", help=desc, description=desc)
    add_design_arguments(p)
    p.add_argument("--var", action="append", required=True, metavar="NAME=LO:HI[:log]",
                   help="a design variable: any parameter (SI units, e.g. K_S, C_D, S, "
                        "max_feathering [rad]), freq [Hz], amplitude [deg], pr, the flexure's "
                        "depth_mm, width_mm, thickness_mm [mm], kappa [s] (eq 33), or "
                        "material=FLX980,DM9850 (repeatable)")
    p.add_argument("--objective", action="append", required=True, metavar="max|min:METRIC",
                   help="an objective: max:METRIC or min:METRIC, a metric of the experiment "
                        "(e.g. max:speed_m_s, min:cost_of_transport); @q05 or @mean over the "
                        "--uncertainty draws (repeatable: two or more give a Pareto front)")
    p.add_argument("--constraint", action="append", default=[], metavar="METRIC<=V",
                   help="a constraint METRIC<=V or METRIC>=V in the metric's unit, e.g. "
                        "\"max_feathering_deg<=45\" (repeatable); designs whose status is not ok "
                        "are always infeasible")
    p.add_argument("--experiment", choices=EXPERIMENT_CHOICES, default="forward",
                   help="whose metrics are scored: forward (default), turning, anchored")
    p.add_argument("--across", metavar="OPTION=V1,V2",
                   help="one front per value of a model option, e.g. stopper=reset,contact; "
                        "each front's designs are checked under the other readings")
    p.add_argument("--budget", type=int, default=2000, metavar="N",
                   help=f"designs evaluated per reading, at most (default 2000, at most "
                        f"{MAX_BUDGET:,})")
    p.add_argument("--pop-size", type=int, default=DEFAULT_POP_SIZE, metavar="N",
                   help=f"population per generation (default {DEFAULT_POP_SIZE})")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0): the same seed "
                                                        "gives the same front")
    p.add_argument("--uncertainty", metavar="FITTED.toml",
                   help="an identification's output (labriform identify --out): its "
                        "[uncertainty] draws are propagated to every Pareto design (mean and "
                        "5-95 %% band); the file is also the base design unless --config is "
                        "given")
    p.add_argument("--samples", type=int, default=200, metavar="N",
                   help="parameter draws with --uncertainty (default 200)")
    p.add_argument("--reference", action="append", default=[], metavar="OBJECTIVE=V",
                   help="hypervolume reference point, one per objective (default: each "
                        "objective's worst feasible value, 5 %% of its range further out)")
    p.add_argument("--pick", default="knee", metavar="knee|max:NAME|min:NAME",
                   help="the design to pick from the front (default knee: nearest the ideal "
                        "point, objectives scaled over the front)")
    p.add_argument("--pick-out", metavar="DESIGN.toml",
                   help="write the picked design as a config file (--config reads it)")
    p.add_argument("--out", metavar="FRONT.nc", help="write the Pareto set as a netCDF Dataset")
    p.add_argument("--plot", metavar="FRONT.png", help="draw the front(s) into this image")
    p.add_argument("--progress", action="store_true",
                   help="show a progress bar on stderr (default: only when stderr is a terminal)")
    p.set_defaults(func=run)


def _reference(items) -> dict | None:
    from ..params import ParameterError
    if not items:
        return None
    out = {}
    for item in items:
        name, eq, value = (s.strip() for s in item.partition("="))
        try:
            v = float(value)
        except ValueError:
            v = math.nan
        if not eq or not name or not math.isfinite(v):
            raise ParameterError(f"--reference {item!r} is invalid: expected OBJECTIVE=VALUE "
                                 "(a finite number in the objective's unit)")
        if name in out:
            raise ParameterError(f"--reference {name} is given twice")
        out[name] = v
    return out


def run(args) -> int:
    """Run ``labriform optimize``; returns the exit status."""
    from ..io import dump_config, load_config, write_netcdf
    from ..params import ParameterError
    from .common import PLOT_SUFFIXES, check_output_path, design_from_args, jsonable
    for flag, suffixes in (("out", None), ("pick_out", None), ("plot", PLOT_SUFFIXES)):
        path = getattr(args, flag)
        if path is not None:
            check_output_path(path, flag="--" + flag.replace("_", "-"), suffixes=suffixes)
    uncertainty = None
    if args.uncertainty is not None:
        cfg = load_config(args.uncertainty)
        uncertainty = getattr(cfg, "uncertainty", None)
        if uncertainty is None:
            raise ParameterError(f"--uncertainty {args.uncertainty}: the file has no "
                                 "[uncertainty] section (labriform identify --out writes one)")
        if args.config is None:
            args.config = args.uncertainty
    fish, gait, options = design_from_args(args)
    reference = _reference(args.reference)
    progress = None
    if args.progress or sys.stderr.isatty():
        from .sweep import ProgressBar
        progress = ProgressBar(label="optimize")
    from ..optimize import check_pick, optimize
    check_pick(args.pick, args.var, args.objective, args.experiment)
    try:
        import pymoo  # noqa: F401  (the optional extra)
    except ImportError as e:
        raise ParameterError(f"labriform optimize needs pymoo ({e}): pip install "
                             "'labriform[optimize]'") from None
    result = optimize(args.var, args.objective, args.constraint, fish=fish, gait=gait,
                      options=options, experiment=args.experiment, across=args.across,
                      budget=args.budget, pop_size=args.pop_size, seed=args.seed,
                      uncertainty=uncertainty, samples=args.samples, reference=reference,
                      progress=progress)
    if progress is not None:
        progress.close()
    if not result.feasible:
        bad = next(f for f in result.fronts if not f.feasible)
        lv = bad.least_violating
        shown = ", ".join(f"{k}={_fmt(v)}" for k, v in lv.items())
        print(f"labriform: infeasible: no design of {bad.n_evaluations} "
              f"{'under ' + bad.reading + ' ' if bad.reading else ''}meets the constraints; "
              f"the least violating: {shown}", file=sys.stderr)
        if args.json:
            print(json.dumps(jsonable(result.to_dict(pick=None)), indent=2))
        return 1
    picked = result.pick(args.pick)   # checked before anything is written
    if args.json:
        print(json.dumps(jsonable(result.to_dict(pick=args.pick)), indent=2))
    else:
        _print(result, picked, args)
    if args.out:
        write_netcdf(result.to_dataset(), args.out)
        print(f"Pareto set written to {args.out}", file=sys.stderr)
    if args.pick_out:
        f, g = result.picked_fish_gait(picked)
        header = (f"labriform optimize, picked ({args.pick}) from the "
                  f"{result.front.reading or 'default'} front:\n"
                  + ", ".join(f"{k} = {_fmt(v)}" for k, v in picked.items()))
        with open(args.pick_out, "w", encoding="utf-8") as fh:
            fh.write(dump_config(f, g, options, header=header))
        print(f"picked design written to {args.pick_out}", file=sys.stderr)
    if args.plot:
        fig = result.plot()
        fig.savefig(args.plot, dpi=120)
        print(f"figure written to {args.plot}", file=sys.stderr)
    return 0


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _print(result, picked: dict, args) -> None:
    import numpy as np
    names = ([v.name for v in result.variables] + [o.name for o in result.objectives]
             + [c.metric for c in result.constraints])
    names = list(dict.fromkeys(names))
    print(f"labriform optimize: {result.experiment}, {len(result.variables)} variables, "
          f"{len(result.objectives)} objective(s), {len(result.constraints)} constraint(s), "
          f"seed {result.seed}: {result.n_evaluations} designs in {result.elapsed_s:.1f} s")
    for f in result.fronts:
        ref = ", ".join(f"{k}={v:.4g}" for k, v in f.reference_point.items())
        title = f"reading {f.reading}" if f.reading else "front"
        kind = "best design" if len(result.objectives) == 1 else f"{f.size} Pareto designs"
        print(f"\n{title}: {kind} of {f.feasible_count} feasible "
              f"(of {f.n_evaluations}); hypervolume {f.hypervolume:.6g} (reference {ref})")
        if f.note:
            print(f"  note: {f.note}")
        rows = (np.arange(f.size) if f.size <= MAX_TABLE_ROWS
                else np.unique(np.linspace(0, f.size - 1, MAX_TABLE_ROWS).round().astype(int)))
        cols = names + ([f"{o.metric}@{s}" for o in result.objectives if o.metric in f.propagated
                         for s in ("q05", "q95")] if f.propagated else [])
        cols += ["robust"] if f.robust is not None else []
        width = max(12, *(len(c) + 1 for c in cols))
        print("  " + "".join(f"{c:>{width}}" for c in cols))
        for i in rows:
            r = f.row(int(i))
            print("  " + "".join(f"{_fmt(r.get(c, float('nan'))):>{width}}" for c in cols))
        if f.size > len(rows):
            print(f"  ({f.size - len(rows)} more designs in --out / --json)")
    print(f"\npicked ({args.pick}): " + ", ".join(f"{k}={_fmt(picked[k])}" for k in names
                                                 if k in picked))
