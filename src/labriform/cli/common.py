"""What the commands share: the design arguments, the fish/gait/options they build, the tables."""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace

from ..io import Config, apply_option, load_config
from ..params import Gait, ModelOptions, ParameterError, joint_preset, paper_fish

__all__ = ["UsageError", "add_design_arguments", "design_from_args", "print_metrics", "jsonable"]

class UsageError(Exception):
    """A command-line usage error (exit 2)."""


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
