"""The runner of the three simulation commands (``swim``, ``turn``, ``anchored``), which differ
only in the experiment they run (:data:`labriform.designspace.EXPERIMENTS`)."""

from __future__ import annotations

import math
import sys

from ..designspace import experiment as experiment_spec
from .common import UsageError, add_design_arguments, design_from_args, print_metrics

__all__ = ["add_simulation_command", "header"]


def header(fish, gait, options, what: str) -> str:
    j = fish.joint
    js = getattr(j, "name", "custom")
    if hasattr(j, "K_S"):
        js += f" (K_S = {j.K_S:.3g} N m, K_D = {j.K_D:.3g} N m s)"
    return (f"{what}: joint {js}, f = {gait.frequency:g} Hz, amplitude = "
            f"{math.degrees(gait.amplitude):g} deg, P/R = {gait.pr:g}; stopper {options.stopper}, "
            f"aoa {options.aoa}, flow {options.flow}, body moment {options.body_moment}")


def _simulate(args, experiment: str):
    from .. import experiments as ex
    from ..sweep import evaluate_points
    fish, gait, options = design_from_args(args)
    if args.plot and args.engine == "fast":
        raise UsageError("--plot needs the reference engine (the fast engine keeps no time "
                         "series)")
    if args.engine == "fast":
        ds = evaluate_points({}, fish=fish, gait=gait, options=options, experiment=experiment)
        metrics = {k: float(ds[k].values[0]) for k in ds.data_vars}
        res = None
    else:
        res = ex.run(experiment, fish, gait, options)
        metrics = res.metrics()
    print_metrics(metrics, args.json, header(fish, gait, options, experiment))
    if args.plot and res is not None:
        res.plot().savefig(args.plot, dpi=120)
        print(f"figure written to {args.plot}", file=sys.stderr)
    return 0


def add_simulation_command(sub, name: str) -> None:
    """Register one of the simulation commands (``swim``, ``turn``, ``anchored``)."""
    help_ = experiment_spec(name).description
    p = sub.add_parser(name, help=help_, description=help_)
    add_design_arguments(p)
    p.add_argument("--engine", choices=("reference", "fast"), default="reference",
                   help="reference: scipy solve_ivp with events (default); fast: batched kernel")
    p.add_argument("--plot", metavar="FILE.png", help="also save the result's figure")
    p.set_defaults(func=lambda a, n=name: _simulate(a, n))
