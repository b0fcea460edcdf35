"""What the commands share: the design arguments, the fish/gait/options they build, the tables."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from ..designspace import EXPERIMENTS, STATUS, STATUS_CODES, bound, check_value
from ..io import Config, apply_option, load_config
from ..planform import check_fin_options
from ..params import JOINTS, Gait, ModelOptions, ParameterError, joint_preset, paper_fish

__all__ = ["UsageError", "add_design_arguments", "design_from_args", "print_metrics", "jsonable",
           "check_output_path", "check_output_args", "PLOT_SUFFIXES", "status_name",
           "NA_REASONS"]

class UsageError(Exception):
    """A command-line usage error (exit 2)."""


#: --experiment choices (sweep, optimize, sensitivity): every registered experiment and its
#: aliases
EXPERIMENT_CHOICES = sorted({n for e in EXPERIMENTS.values() for n in (e.name, *e.aliases)})


def add_design_arguments(p: argparse.ArgumentParser, *, gait: bool = True) -> None:
    """Options shared by the simulation commands: the fish, the gait and the model options.

    Gait values are parsed and checked against :data:`labriform.designspace.BOUNDS` by
    :func:`design_from_args` (so a bad value's message names the flag, the value and the range).
    """
    p.add_argument("--joint", help="joint preset: JF1, JF2, JF3, JF4 or rigid (default JF1, "
                                   "or the config file's; naming the config's own joint keeps it)")
    if gait:
        # the ranges come from the bounds table, so the help cannot drift from the checks
        p.add_argument("--freq", help="effective fin-beat frequency, "
                                      f"{bound('freq').range_text()} (default 1)")
        p.add_argument("--amplitude", help="servo amplitude gamma_A, "
                                           f"{bound('amplitude').range_text()} (default 25)")
        p.add_argument("--pr", help="power/recovery stroke speed ratio P/R, "
                                    f"{bound('pr').range_text()} (default 1)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="model option, e.g. stopper=contact, aoa=3d, flow=relative, "
                        "body_moment=full, body_lift=crossflow, servo_rate_limit_deg_s=200, "
                        "n_span=12 (repeatable)")
    p.add_argument("--config", metavar="FILE", help="TOML file overriding any parameter, "
                                                    "e.g. an ambient current: [fluid] current "
                                                    "= [U_x, U_y] in m/s (see examples/fish.toml)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


#: image formats matplotlib writes (by file suffix), for --plot
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".svgz", ".eps", ".ps", ".jpg", ".jpeg", ".tif",
                 ".tiff", ".webp", ".pgf", ".raw", ".rgba")


def _writable_dir(d: Path) -> bool:
    """Whether a file can be created in folder ``d`` (tried, so it holds for root and for
    read-only file systems too)."""
    try:
        fd, name = tempfile.mkstemp(dir=d, prefix=".labriform-check-")
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


def check_output_path(path, *, flag: str, kind: str = "file", suffixes=None) -> Path:
    """Refuse an output path that cannot be written, before any work starts.

    ``kind="file"``: not empty, not an existing folder, its folder exists and is writable, an
    existing file is writable; ``suffixes`` (e.g. :data:`PLOT_SUFFIXES`) restricts the suffix.
    ``kind="dir"`` (created if missing, e.g. a store or a report folder): not an existing file,
    and the nearest existing folder above it is writable. Raises ParameterError naming the flag
    and the path; returns the path.
    """
    text = "" if path is None else str(path)
    shown = repr(text)
    if not text.strip():
        raise ParameterError(f"{flag} {shown} is invalid: expected a "
                             f"{'file' if kind == 'file' else 'folder'} path")
    if "\0" in text:
        raise ParameterError(f"{flag} {shown} is invalid: the path contains a NUL character")
    p = Path(text)
    try:
        if kind == "dir":
            if p.exists() and not p.is_dir():
                raise ParameterError(f"{flag} {shown} is invalid: it is a file; expected a folder")
            up = p
            while not up.exists():
                if up.parent == up:
                    break
                up = up.parent
            if not up.is_dir():
                raise ParameterError(f"{flag} {shown} is invalid: {str(up)!r} is a file, not a "
                                     "folder")
            if not _writable_dir(up):
                raise ParameterError(f"{flag} {shown} is invalid: folder {str(up)!r} is not "
                                     "writable")
            return p
        if p.is_dir() or text.endswith(("/", os.sep)):
            raise ParameterError(f"{flag} {shown} is invalid: it is a folder; expected a file "
                                 "path")
        if suffixes is not None and p.suffix.lower() not in suffixes:
            raise ParameterError(f"{flag} {shown} is invalid: unknown image format "
                                 f"{p.suffix or '(no suffix)'!r}; valid: "
                                 f"{', '.join(s.lstrip('.') for s in suffixes)}")
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.exists():
            raise ParameterError(f"{flag} {shown} is invalid: folder {str(parent)!r} does not "
                                 "exist")
        if not parent.is_dir():
            raise ParameterError(f"{flag} {shown} is invalid: {str(parent)!r} is not a folder")
        if p.exists() and not os.access(p, os.W_OK):
            raise ParameterError(f"{flag} {shown} is invalid: the file is not writable")
        if not _writable_dir(parent):
            raise ParameterError(f"{flag} {shown} is invalid: folder {str(parent)!r} is not "
                                 "writable")
    except OSError as e:  # e.g. a name too long
        raise ParameterError(f"{flag} {shown} is invalid: {e.strerror or e}") from None
    return p


#: output-path arguments checked by :func:`check_output_args`: dest -> (flag, kind, suffixes)
_OUTPUT_ARGS = {"plot": ("--plot", "file", PLOT_SUFFIXES), "store": ("--store", "dir", None)}


def check_output_args(args) -> None:
    """Check the output paths among parsed ``args`` (``--plot``, ``--store``, and ``--out``: a
    file, or a folder where the command writes one) before the work starts."""
    for dest, (flag, kind, suffixes) in _OUTPUT_ARGS.items():
        v = getattr(args, dest, None)
        if v is not None:
            check_output_path(v, flag=flag, kind=kind, suffixes=suffixes)
    out = getattr(args, "out", None)
    if out is not None:
        kind = "dir" if getattr(args, "command", None) == "reproduce" else "file"
        check_output_path(out, flag="--out", kind=kind)


def _joint_matches(joint, name: str) -> bool:
    return getattr(joint, "name", "").casefold() == name.strip().casefold()


def design_from_args(args, *, notes=None) -> tuple:
    """``(fish, gait, options)`` from parsed arguments: paper robot < config file < flags.

    Every value is checked against :data:`labriform.designspace.BOUNDS`, and the output paths
    (:func:`check_output_args`) before any work. ``--joint NAME`` naming the config's own joint
    keeps it; a flag that replaces a value the config file set says so in one line on stderr
    (``notes``: a list to collect the line in instead).
    """
    check_output_args(args)
    base = Config(paper_fish("JF1"), Gait(), ModelOptions())
    config = getattr(args, "config", None)
    if config is not None:
        if not str(config).strip():
            raise ParameterError(f"--config {config!r} is invalid: expected a TOML file path")
        base = load_config(config, base)
    fish, gait, options = base.fish, base.gait, base.options
    given = base.given if config is not None else {}
    replaced = []
    joint = getattr(args, "joint", None)
    if joint is not None:
        if not joint.strip():
            raise ParameterError(f"--joint {joint!r} is invalid: valid choices are "
                                 f"{', '.join(JOINTS)}")
        if not (config is not None and _joint_matches(fish.joint, joint)):
            try:
                preset = joint_preset(joint.strip())
            except ParameterError:
                raise ParameterError(f"--joint {joint} is invalid: unknown joint; valid choices are "
                                     f"{', '.join(JOINTS)}"
                                     + (f" or the config's joint "
                                        f"{getattr(fish.joint, 'name', 'custom')!r}"
                                        if config is not None else "")) from None
            if "joint" in given:
                replaced.append(f"--joint {joint} (was joint {given['joint']!r})")
            fish = replace(fish, joint=preset)
    g = {"freq": gait.frequency, "amplitude": math.degrees(gait.amplitude), "pr": gait.pr}
    keys = {"freq": "freq_hz", "amplitude": "amplitude_deg", "pr": "pr"}
    changed = False
    for name in g:
        v = getattr(args, name, None)
        if v is not None:
            g[name] = check_value(name, v, source=f"--{name}")
            changed = True
            if keys[name] in given:
                replaced.append(f"--{name} {v} (was {keys[name]} = {given[keys[name]]:g})")
    if changed:
        gait = Gait.from_deg(g["freq"], g["amplitude"], g["pr"])
    for item in getattr(args, "option", []) or []:
        if "=" not in item:
            raise ParameterError(f"--option {item!r} is invalid: expected KEY=VALUE, e.g. "
                                 "stopper=contact")
        k, v = (s.strip() for s in item.split("=", 1))
        options = apply_option(options, k, v)
        if f"option {k}" in given:
            replaced.append(f"--option {k}={v} (was {k} = {given[f'option {k}']!r})")
    # the fin readings its mass must carry (DESIGN §7 items 2-4), refused before any work
    check_fin_options(fish.fin, fish.fluid.rho, options)
    if replaced:
        line = f"labriform: note: flags replace values of {config}: " + ", ".join(replaced)
        if notes is not None:
            notes.append(line)
        else:
            print(line, file=sys.stderr)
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
    "max_tip_deflection_m": ("max tip deflection", 1000.0, "mm"),
    "mean_thrust_n": ("mean thrust", 1000.0, "mN"),
    "turning_radius_m": ("turning radius", 100.0, "cm"),
    "turning_period_s": ("turning period", 1.0, "s"),
}


#: the short reason a table gives for an undefined (NaN) metric, per status name
NA_REASONS = {
    "ok": "undefined",
    "pending": "not computed yet",
    "invalid_parameter": "invalid parameter",
    "infeasible_servo": "servo rate limit exceeded",
    "backward": "no forward motion",
    "no_turn": "no net turn",
    "integration_failure": "integration failed",
}


def status_name(status) -> str:
    """A status name (:data:`labriform.designspace.STATUS`) from a name or a code."""
    if isinstance(status, str) and status in STATUS_CODES:
        return status
    try:
        code = int(status)
    except (TypeError, ValueError):
        code = None
    if code in STATUS and not isinstance(status, (bool, str)):
        return STATUS[code][0]
    raise ValueError(f"status = {status!r} is invalid: valid names are {', '.join(STATUS_CODES)}")


def print_metrics(metrics: dict, as_json: bool, header: str = "", extra: dict | None = None,
                  file=None, status="ok") -> None:
    """Print metrics as JSON (SI, fractions; ``"status"``; NaN as null) or as a readable table
    with units, where an undefined metric reads ``n/a (<reason>)`` after the design's ``status``
    (a :data:`labriform.designspace.STATUS` name or code), never ``inf`` or ``nan``."""
    file = file or sys.stdout
    name = status_name(status)
    if as_json:
        print(json.dumps(jsonable({**metrics, "status": name, **(extra or {})}), indent=2),
              file=file)
        return
    if header:
        print(header, file=file)
    for k, v in metrics.items():
        label, scale, unit = _DISPLAY.get(k, (k, 1.0, ""))
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        if math.isfinite(x):
            print(f"  {label:<24} {x * scale:>10.4g} {unit}", file=file)
        else:
            print(f"  {label:<24} {'n/a (' + NA_REASONS[name] + ')':>10}", file=file)
