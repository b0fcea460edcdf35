"""``labriform`` command line: parses, loads, calls, prints. No physics here.

Subcommands: ``swim``, ``turn``, ``anchored`` (this module); ``sweep``, ``reproduce``,
``design``, ``identify`` (modules ``labriform.cli_*``, each with ``register(subparsers)``).
Any user error prints one line on stderr and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from dataclasses import replace

from . import __version__
from .io import Config, apply_option, load_config
from .params import Gait, ModelOptions, ParameterError, joint_preset, paper_fish

__all__ = ["main", "add_design_arguments", "design_from_args", "print_metrics", "jsonable"]

#: modules contributing subcommands, in help order
PLUGINS = ("labriform.cli_sweep", "labriform.cli_reproduce", "labriform.cli_identify")


class UsageError(Exception):
    """A command-line usage error (exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(f"{self.prog.removeprefix('labriform').strip() or 'usage'}: {message}")


def add_design_arguments(p: argparse.ArgumentParser, *, gait: bool = True) -> None:
    """Options shared by the simulation commands: the fish, the gait and the model options."""
    p.add_argument("--joint", help="joint preset: JF1, JF2, JF3, JF4 or rigid (default JF1, "
                                   "or the config file's)")
    if gait:
        p.add_argument("--freq", type=float, help="effective fin-beat frequency [Hz] (default 1)")
        p.add_argument("--amplitude", type=float, help="servo amplitude gamma_A [deg], in (0, 90) "
                                                       "(default 25)")
        p.add_argument("--pr", type=float, help="power/recovery stroke speed ratio P/R (default 1)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="model option, e.g. stopper=contact, aoa=3d, flow=relative, "
                        "body_moment=full, servo_rate_limit_deg_s=200, n_span=12 (repeatable)")
    p.add_argument("--config", metavar="FILE", help="TOML file overriding any parameter "
                                                    "(see examples/fish.toml)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def design_from_args(args) -> tuple:
    """``(fish, gait, options)`` from parsed arguments: paper robot < config file < flags."""
    base = Config(paper_fish("JF1"), Gait(), ModelOptions())
    if getattr(args, "config", None):
        base = load_config(args.config, base)
    fish, gait, options = base.fish, base.gait, base.options
    if getattr(args, "joint", None):
        fish = replace(fish, joint=joint_preset(args.joint))
    if any(getattr(args, k, None) is not None for k in ("freq", "amplitude", "pr")):
        f = args.freq if getattr(args, "freq", None) is not None else gait.frequency
        a = args.amplitude if getattr(args, "amplitude", None) is not None else math.degrees(gait.amplitude)
        r = args.pr if getattr(args, "pr", None) is not None else gait.pr
        gait = Gait.from_deg(f, a, r)
    for item in getattr(args, "option", []) or []:
        if "=" not in item:
            raise ParameterError(f"--option {item!r} is invalid: expected KEY=VALUE, e.g. "
                                 "stopper=contact")
        k, v = (s.strip() for s in item.split("=", 1))
        options = apply_option(options, k, v)
    return fish, gait, options


def jsonable(v):
    """A value JSON can carry: non-finite floats become null."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    return v


#: how a metric is shown in tables: label, scale, unit
_DISPLAY = {
    "speed_m_s": ("speed", 100.0, "cm/s"),
    "speed_bl_s": ("speed", 1.0, "BL/s"),
    "strouhal": ("Strouhal number", 1.0, ""),
    "efficiency": ("mechanical efficiency", 100.0, "%"),
    "froude_efficiency": ("Froude efficiency", 100.0, "%"),
    "cost_of_transport": ("cost of transport", 1.0, "J/(kg m)"),
    "max_feathering_deg": ("max feathering angle", 1.0, "deg"),
    "mean_thrust_n": ("mean thrust", 1000.0, "mN"),
    "turning_radius_m": ("turning radius", 100.0, "cm"),
    "turning_period_s": ("turning period", 1.0, "s"),
}


def print_metrics(metrics: dict, as_json: bool, header: str = "", extra: dict | None = None,
                  file=None) -> None:
    """Print metrics as JSON (SI, fractions) or as a readable table with units."""
    file = file or sys.stdout
    if as_json:
        print(json.dumps(jsonable({**metrics, **(extra or {})}), indent=2), file=file)
        return
    if header:
        print(header, file=file)
    for k, v in metrics.items():
        label, scale, unit = _DISPLAY.get(k, (k, 1.0, ""))
        val = "inf" if not math.isfinite(v) else f"{v * scale:.4g}"
        print(f"  {label:<24} {val:>10} {unit}", file=file)


def _header(fish, gait, options, what: str) -> str:
    j = fish.joint
    js = getattr(j, "name", "custom")
    if hasattr(j, "K_S"):
        js += f" (K_S = {j.K_S:.3g} N m, K_D = {j.K_D:.3g} N m s)"
    return (f"{what}: joint {js}, f = {gait.frequency:g} Hz, amplitude = "
            f"{math.degrees(gait.amplitude):g} deg, P/R = {gait.pr:g}; stopper {options.stopper}, "
            f"aoa {options.aoa}, flow {options.flow}, body moment {options.body_moment}")


def _simulate(args, experiment: str):
    from . import experiments as ex
    from .sweep import evaluate_points
    fish, gait, options = design_from_args(args)
    if args.plot and args.engine == "fast":
        raise UsageError("--plot needs the reference engine (the fast engine keeps no time "
                         "series)")
    if args.engine == "fast":
        ds = evaluate_points({}, fish=fish, gait=gait, options=options,
                             experiment={"swim": "forward"}.get(experiment, experiment))
        metrics = {k: float(ds[k].values[0]) for k in ds.data_vars}
        res = None
    else:
        fn = {"swim": ex.forward, "turn": ex.turn, "anchored": ex.anchored}[experiment]
        res = fn(fish, gait, options)
        metrics = res.metrics()
    if experiment == "swim":
        metrics = {k: metrics[k] for k in ex.SwimResult.METRICS}
    print_metrics(metrics, args.json, _header(fish, gait, options, experiment))
    if args.plot and res is not None:
        res.plot().savefig(args.plot, dpi=120)
        print(f"figure written to {args.plot}", file=sys.stderr)
    return 0


def _add_sim(sub, name: str, help_: str) -> None:
    p = sub.add_parser(name, help=help_, description=help_)
    add_design_arguments(p)
    p.add_argument("--engine", choices=("reference", "fast"), default="reference",
                   help="reference: scipy solve_ivp with events (default); fast: batched kernel")
    p.add_argument("--plot", metavar="FILE.png", help="also save the result's figure")
    p.set_defaults(func=lambda a, n=name: _simulate(a, n))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="labriform", description="Simulate and design pectoral-fin robotic "
                     "fish with passive feathering joints (Behbahani & Tan 2016).")
    parser.add_argument("--version", action="version", version=f"labriform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_sim(sub, "swim", "forward swimming from rest: speed, Strouhal number, efficiencies")
    _add_sim(sub, "turn", "turning with the left fin only: turning radius and period")
    _add_sim(sub, "anchored", "anchored body: max feathering angle per cycle, mean thrust")
    for mod in PLUGINS:
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as e:
            if e.name == mod:
                continue
            raise
        m.register(sub)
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
