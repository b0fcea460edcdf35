"""Configuration files in (TOML), results out (netCDF), with provenance.

A config file overrides any parameter of the paper's robot. Every section and key is optional;
keys are the flat parameter names of :mod:`labriform.params` in SI units, except where the key
names its unit (``freq_hz``, ``amplitude_deg``, ``max_feathering_deg``,
``servo_rate_limit_deg_s``). See ``examples/fish.toml``::

    [body]                   # any field of labriform.params.Body
    C_D = 0.42

    [fin]                    # any field of labriform.params.Fin
    S = 0.035
    planform = "trapezoid"   # rectangle (C), trapezoid (C_root, C_tip), ellipse (C_root),
    C_root = 0.025           # or table: chord_table = [[0.0, 0.02], [0.035, 0.01]] (s, c) [m]
    C_tip = 0.012            # (DESIGN §7 item 1); areal_density [kg/m^2]; E_f [Pa], h_f [m],
                             # kappa_f [s] for a segmented fin (option fin_segments)

    [fluid]                  # rho [kg/m^3]; an ambient current [U_x, U_y] [m/s], world frame
    rho = 1000.0             # (DESIGN §7 item 5; Fluid.current_x, current_y)
    current = [0.0, 0.0]

    [joint]                  # K_S [N m], K_D [N m s], max_feathering_deg [deg]
    preset = "JF1"           # start from a joint preset (JF1..JF4, rigid); or type = "rigid"
    K_S = 1.31e-4

    [gait]
    freq_hz = 1.0
    amplitude_deg = 25.0
    pr = 1.0

    [options]                # labriform.params.ModelOptions
    stopper = "reset"

    [uncertainty]            # written by `labriform identify --out`: see below
    names = ["K_S", "K_D"]
    log = [true, true]
    values = [0.00018, 3.5e-05]
    covariance = [[0.0012, 0.0004], [0.0004, 0.0031]]

``[uncertainty]`` is the covariance of fitted parameters in the fit's coordinates (``ln x``
where ``log`` is true, ``x`` in SI units otherwise), a
:class:`labriform.uncertainty.ParameterUncertainty` (all four keys required; validated:
known distinct names, one value and one boolean per name, a finite symmetric positive
semi-definite matrix). It is stored in :attr:`Config.uncertainty` and does not change the fish:
commands that simulate ignore it; ``labriform optimize --uncertainty`` reads it.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import xarray as xr

from .designspace import bound, check_value, format_value
from .params import (JOINTS, OPTION_CHOICES, PLANFORMS, Body, FeatheringJoint, Fin, Fish, Fluid, Gait, Joint,
                     ModelOptions, ParameterError, RigidJoint, joint_preset, paper_fish)
from .planform import check_fin_options
from .uncertainty import ParameterUncertainty, UncertaintyError

__all__ = ["Config", "load_config", "parse_config", "dump_config", "write_config",
           "apply_option", "netcdf_safe", "write_netcdf", "OPTION_KEYS", "UNCERTAINTY_KEYS",
           "MAX_CONFIG_BYTES"]


@dataclass(frozen=True)
class Config:
    """A fish, a gait and model options, as read from a config file.

    ``given`` maps what the file itself set (``freq_hz``, ``amplitude_deg``, ``pr``, ``joint``
    and each option key) to its value, so that the CLI can say when a flag replaces one.
    ``uncertainty`` is the file's ``[uncertainty]`` section (fitted parameters' covariance,
    written by ``labriform identify --out``), or None.
    """

    fish: Fish
    gait: Gait
    options: ModelOptions
    given: dict = field(default_factory=dict, compare=False)
    uncertainty: ParameterUncertainty | None = None


def _field_names(cls) -> set[str]:
    return {f.name for f in fields(cls)}


def _number(where: str, key: str, value):
    """A TOML value that must be a number in the bounds table: never coerced or truncated."""
    return check_value(key, value, source=where, strict=True)


#: ``[fluid] current = [U_x, U_y]`` stands for these two Fluid fields (m/s, world frame)
_CURRENT_FIELDS = ("current_x", "current_y")


def _current(where: str, value) -> dict[str, float]:
    """``[fluid] current = [U_x, U_y]`` [m/s, world frame] as the two Fluid fields: an array of
    exactly two numbers (never text or booleans), each in the bounds table's range."""
    b = bound("current")
    ok = (isinstance(value, list) and len(value) == 2
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
          and bool(np.all(b.mask([float(v) for v in value]))))
    if not ok:
        shown = ("[" + ", ".join(format_value(v) for v in value) + "]"
                 if isinstance(value, list) and len(value) <= 4 else format_value(value))
        raise ParameterError(f"{where}: current = {shown} in [fluid] is invalid: must be an "
                             f"array of two numbers [U_x, U_y] (world frame), each "
                             f"{b.range_text()}")
    return dict(zip(_CURRENT_FIELDS, (float(v) for v in value)))


#: the [fin] keys that belong to one planform only (DESIGN §7 item 1)
_PLANFORM_KEYS = {"C": ("rectangle",), "C_root": ("trapezoid", "ellipse"),
                  "C_tip": ("trapezoid",), "chord_table": ("table",)}


def _check_planform_keys(where: str, sec: dict, planform: str) -> None:
    """Refuse a [fin] key that the planform does not use (a chord given and silently ignored)."""
    for k, owners in _PLANFORM_KEYS.items():
        if k in sec and planform not in owners:
            raise ParameterError(f"{where}: {k} in [fin] is invalid with planform = "
                                 f"{planform!r}: it applies to planform "
                                 f"{' or '.join(repr(o) for o in owners)} only")
    if planform == "table" and "chord_table" not in sec:
        raise ParameterError(f"{where}: planform = 'table' in [fin] needs chord_table = "
                             "[[s, c], ...] [m], spanning s = 0 to S")


def _choice(where: str, section: str, key: str, value, choices) -> str:
    if not isinstance(value, str) or value.strip() not in choices:
        raise ParameterError(f"{where}: {key} = {format_value(value)} in [{section}] is "
                             f"invalid: valid choices are {', '.join(choices)}")
    return value.strip()


#: the most points of a chord table (a hand-made planform has tens)
MAX_CHORD_POINTS = 1000


def _chord_table(where: str, value) -> tuple:
    """``[fin] chord_table = [[s, c], ...]`` [m]: at least two pairs of numbers (never text or
    booleans), s strictly increasing from 0 to S, each c in its bounds (checked against S by
    :class:`labriform.params.Fin`)."""
    def bad(why):
        return ParameterError(f"{where}: chord_table = {format_value(value)} in [fin] is "
                              f"invalid: {why}")
    if not isinstance(value, list) or not 2 <= len(value) <= MAX_CHORD_POINTS:
        raise bad(f"must be an array of 2 to {MAX_CHORD_POINTS} [s, c] pairs [m]")
    for k, pt in enumerate(value):
        if not (isinstance(pt, list) and len(pt) == 2 and all(_is_number(v) for v in pt)):
            raise bad(f"point {k + 1} = {format_value(pt)} must be a pair of numbers [s, c] [m]")
        c = float(pt[1])
        b = bound("C_tip")
        if not bool(b.mask(c)):
            raise ParameterError(f"{where}: chord_table c = {pt[1]!r} (point {k + 1}) in [fin] "
                                 f"is invalid: must be {b.range_text()}")
    return tuple((float(a), float(c)) for a, c in value)


def _is_none(value) -> bool:
    return value is None or (isinstance(value, str) and value.strip().lower() in ("none", "off", ""))


#: the keys ``[options]`` / ``--option`` accept (the ModelOptions fields and the deg/s form)
OPTION_KEYS = tuple(sorted({f.name for f in fields(ModelOptions)} | {"servo_rate_limit_deg_s"}))


def apply_option(options: ModelOptions, key: str, value, *, source: str | None = None,
                 strict: bool = False) -> ModelOptions:
    """``options`` with one option set (see :func:`_apply_option`); a value that is valid alone
    but not with the options already set (``fin_inertia = "paper"`` with ``fin_segments``) is
    refused in the user's words, naming ``source``."""
    try:
        return _apply_option(options, key, value, source=source, strict=strict)
    except ParameterError as e:
        msg = str(e)
        if not msg.startswith("ModelOptions."):
            raise
        pre = f"{source}: " if source else ""
        where = " in [options]" if source else ""
        raise ParameterError(f"{pre}option {msg.removeprefix('ModelOptions.')}"
                             .replace(" is invalid", f"{where} is invalid", 1)) from None


def _apply_option(options: ModelOptions, key: str, value, *, source: str | None = None,
                  strict: bool = False) -> ModelOptions:
    """``options`` with one option set from text or a TOML value (``--option key=value``).

    Values are checked against :data:`labriform.designspace.BOUNDS` (messages in the user's
    units and names). ``source`` names where the value came from (a file: the message starts
    with it; default: ``--option``); ``strict`` (TOML) refuses text where a number belongs and
    non-text where a choice belongs.
    """
    src = source or f"--option {key}="
    if key not in OPTION_KEYS:
        pre = f"{source}: " if source else ""
        raise ParameterError(f"{pre}unknown option {key!r}; valid options: {', '.join(OPTION_KEYS)}")
    if key in OPTION_CHOICES:
        choices = OPTION_CHOICES[key]
        if not isinstance(value, str) or value.strip() not in choices:
            shown = (f"option {key} = {format_value(value)} in [options]" if source
                     else f"--option {key}={value}")
            pre = f"{source}: " if source else ""
            raise ParameterError(f"{pre}{shown} is invalid: valid choices are "
                                 f"{', '.join(choices)}")
        return replace(options, **{key: value.strip()})
    if key in ("servo_rate_limit_deg_s", "servo_rate_limit"):
        if isinstance(value, str) and _is_none(value):
            return replace(options, servo_rate_limit=None)
        v = check_value(key, value, source=src, strict=strict)
        return replace(options, servo_rate_limit=math.radians(v) if key.endswith("_deg_s") else v)
    # n_span, n_chord: integers (text such as "12" from the command line; TOML: an integer)
    v = check_value(key, value, source=src, strict=strict)
    return replace(options, **{key: int(v)})


def _text(where: str, section: str, key: str, value) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ParameterError(f"{where}: {key} = {format_value(value)} in [{section}] is invalid: "
                             "must be a non-empty string")
    return value.strip()


def _preset(where: str, key: str, value) -> Joint:
    name = _text(where, "joint", key, value) if key != "joint" else value
    try:
        return joint_preset(name)
    except ParameterError:
        raise ParameterError(f"{where}: {key} = {format_value(value)} "
                             f"{'in [joint] ' if key != 'joint' else ''}is invalid: valid "
                             f"choices are {', '.join(JOINTS)}") from None


#: the keys of ``[uncertainty]`` (all required)
UNCERTAINTY_KEYS = ("names", "log", "values", "covariance")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _uncertainty(where: str, sec) -> ParameterUncertainty:
    """The ``[uncertainty]`` table as a :class:`ParameterUncertainty`; messages name the file,
    the key and the section."""
    if not isinstance(sec, dict):
        raise ParameterError(f"{where}: uncertainty = {format_value(sec)} is invalid: must be "
                             "an [uncertainty] table")
    for k in sec:
        if k not in UNCERTAINTY_KEYS:
            raise ParameterError(f"{where}: unknown key {k!r} in [uncertainty]; valid keys: "
                                 f"{', '.join(UNCERTAINTY_KEYS)}")
    missing = [k for k in UNCERTAINTY_KEYS if k not in sec]
    if missing:
        raise ParameterError(f"{where}: [uncertainty] has no {', '.join(missing)}; it needs "
                             f"all of {', '.join(UNCERTAINTY_KEYS)}")

    def bad(key, problem):
        return ParameterError(f"{where}: {key} = {format_value(sec[key])} in [uncertainty] is "
                              f"invalid: {problem}")
    checks = (("names", lambda v: isinstance(v, str), "an array of parameter names (strings)"),
              ("log", lambda v: isinstance(v, bool), "an array of booleans (true, false)"),
              ("values", _is_number, "an array of numbers"))
    for key, ok, expect in checks:
        if not isinstance(sec[key], list) or not all(ok(v) for v in sec[key]):
            raise bad(key, f"must be {expect}")
    cov = sec["covariance"]
    if not isinstance(cov, list) or not all(isinstance(r, list) and all(_is_number(v) for v in r)
                                            for r in cov):
        raise bad("covariance", "must be an array of arrays of numbers (one row per name)")
    p = len(sec["names"])
    if len(cov) != p or any(len(r) != p for r in cov):
        widths = ", ".join(str(w) for w in sorted({len(r) for r in cov}))
        shape = f"{len(cov)} rows" + (f" of {widths} numbers" if cov else "")
        raise bad("covariance", f"must be a {p} x {p} array (one row and one column per "
                                f"name), not {shape}")
    try:
        return ParameterUncertainty(tuple(sec["names"]), sec["values"], tuple(sec["log"]),
                                    cov, source=where)
    except UncertaintyError as e:
        raise bad(e.field, e.problem) from None


def parse_config(data: dict, where: str = "config", base: Config | None = None) -> Config:
    """Build a :class:`Config` from parsed TOML ``data`` on top of ``base`` (default: the paper).

    Every value is type-checked (a number where a number belongs, never coerced; an integer
    for counts; text for choices and names) and checked against the bounds table
    (:data:`labriform.designspace.BOUNDS`); unknown sections and keys are refused with the
    valid ones. Messages start with ``where`` (the file) and name the key and its section.
    """
    known = ("body", "fin", "fluid", "gait", "joint", "options", "uncertainty")
    for k in data:
        if k not in known:
            raise ParameterError(f"{where}: unknown section or key {k!r}; valid: "
                                 f"{', '.join(known)}")
    base = base or Config(paper_fish("JF1"), Gait(), ModelOptions())
    fish = base.fish
    given: dict = {}
    for section in ("body", "fin", "fluid", "gait", "options"):
        if not isinstance(data.get(section, {}), dict):
            raise ParameterError(f"{where}: {section} = {format_value(data[section])} is "
                                 f"invalid: must be a [{section}] table")
    jsec = data.get("joint")
    if jsec is not None and not isinstance(jsec, (str, dict)):
        raise ParameterError(f"{where}: joint = {format_value(jsec)} is invalid: must be a "
                             "preset name or a [joint] table")
    if isinstance(jsec, str):
        fish = replace(fish, joint=_preset(where, "joint", jsec))
        given["joint"] = jsec
        jsec = None
    for section, cls in (("body", Body), ("fin", Fin), ("fluid", Fluid)):
        sec = data.get(section, {})
        valid = _field_names(cls)
        if section == "fluid":
            valid = (valid - set(_CURRENT_FIELDS)) | {"current"}
        vals = {}
        for k, v in sec.items():
            if k not in valid:
                raise ParameterError(f"{where}: unknown key {k!r} in [{section}]; valid keys: "
                                     f"{', '.join(sorted(valid))}")
            if section == "fluid" and k == "current":
                vals.update(_current(where, v))
            elif section == "fin" and k == "planform":
                vals[k] = _choice(where, "fin", k, v, PLANFORMS)
            elif section == "fin" and k == "chord_table":
                vals[k] = _chord_table(where, v)
            else:
                vals[k] = _number(where, k, v)
        if section == "fin":
            _check_planform_keys(where, sec, vals.get("planform", fish.fin.planform))
        if vals:
            try:
                part = replace(getattr(fish, section), **vals)
            except ParameterError as e:  # a check across keys (the chord table against S)
                raise ParameterError(f"{where}: {str(e).replace(cls.__name__ + '.', '')} "
                                     f"(in [{section}])") from None
            fish = replace(fish, **{section: part})
    if isinstance(jsec, dict):
        valid = ("K_D", "K_S", "max_feathering_deg", "name", "preset", "type")
        for k in jsec:
            if k not in valid:
                raise ParameterError(f"{where}: unknown key {k!r} in [joint]; valid keys: "
                                     f"{', '.join(valid)}")
        if "preset" in jsec:
            fish = replace(fish, joint=_preset(where, "preset", jsec["preset"]))
        kind = _text(where, "joint", "type", jsec["type"]) if "type" in jsec else None
        if kind not in (None, "rigid", "feathering"):
            raise ParameterError(f"{where}: type = {format_value(jsec['type'])} in [joint] is "
                                 "invalid: valid choices are rigid, feathering")
        if kind == "rigid":
            extra = sorted(set(jsec) & {"K_S", "K_D", "max_feathering_deg"})
            if extra:
                raise ParameterError(f"{where}: type = \"rigid\" in [joint] has no "
                                     f"{', '.join(extra)}")
            fish = replace(fish, joint=RigidJoint())
        else:
            if kind == "feathering" and not isinstance(fish.joint, FeatheringJoint):
                fish = replace(fish, joint=FeatheringJoint())
            vals = {k: _number(where, k, jsec[k]) for k in ("K_S", "K_D") if k in jsec}
            if vals:
                fish = fish.replace(**vals)
            if "max_feathering_deg" in jsec:
                j = fish.joint if isinstance(fish.joint, FeatheringJoint) else FeatheringJoint()
                lim = math.radians(_number(where, "max_feathering_deg",
                                           jsec["max_feathering_deg"]))
                fish = replace(fish, joint=replace(j, max_feathering=lim))
            if "name" in jsec:
                name = _text(where, "joint", "name", jsec["name"])
                if isinstance(fish.joint, FeatheringJoint):
                    fish = replace(fish, joint=replace(fish.joint, name=name))
        given["joint"] = getattr(fish.joint, "name", "custom")
    gsec = data.get("gait", {})
    gvalid = ("amplitude_deg", "freq_hz", "pr")
    for k in gsec:
        if k not in gvalid:
            raise ParameterError(f"{where}: unknown key {k!r} in [gait]; valid keys: "
                                 f"{', '.join(gvalid)}")
    g = base.gait
    gv = {"freq_hz": g.frequency, "amplitude_deg": math.degrees(g.amplitude), "pr": g.pr}
    for k, v in gsec.items():
        gv[k] = _number(where, k, v)
        given[k] = gv[k]
    gait = Gait.from_deg(gv["freq_hz"], gv["amplitude_deg"], gv["pr"]) if gsec else g
    options = base.options
    for k, v in data.get("options", {}).items():
        options = apply_option(options, k, v, source=where, strict=True)
        given[f"option {k}"] = v
    unc = _uncertainty(where, data["uncertainty"]) if "uncertainty" in data else base.uncertainty
    try:  # the fin readings its mass must carry (DESIGN §7 items 2-4)
        check_fin_options(fish.fin, fish.fluid.rho, options)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None
    return Config(fish, gait, options, {**base.given, **given}, unc)


#: the largest config file read (bytes): a config is a few hundred bytes; this bounds memory
MAX_CONFIG_BYTES = 1 << 20


def load_config(path: str | Path, base: Config | None = None) -> Config:
    """Read a TOML config file (see module docstring); errors name the file and the key.

    UTF-8 with or without a byte-order mark; anything else (not UTF-8, not a regular file,
    larger than :data:`MAX_CONFIG_BYTES`, not TOML) is refused with its path.
    """
    path = Path(path)
    shown = repr(str(path))
    try:
        if not path.exists():
            raise ParameterError(f"config file {shown} not found")
        if not path.is_file():
            raise ParameterError(f"config file {shown} is not a regular file")
        size = path.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise ParameterError(f"config file {shown} is {size / 2**20:.1f} MiB: not a config "
                                 f"(limit {MAX_CONFIG_BYTES / 2**20:g} MiB)")
        raw = path.read_bytes()
    except OSError as e:
        raise ParameterError(f"config file {shown} cannot be read: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ParameterError(f"config file {shown} is not UTF-8 text (byte 0x{raw[e.start]:02x} "
                             f"at offset {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{path}: not valid TOML: {e}") from None
    except RecursionError:
        raise ParameterError(f"{path}: not valid TOML: nested too deeply") from None
    return parse_config(data, where=str(path), base=base)


def _toml_value(v) -> str:
    if isinstance(v, tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def dump_config(fish: Fish, gait: Gait | None = None, options: ModelOptions | None = None,
                header: str = "", uncertainty: ParameterUncertainty | None = None) -> str:
    """TOML text that :func:`load_config` reads back into the same fish, gait and options
    (and, if given, the ``[uncertainty]`` section, bitwise)."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for section in ("body", "fin", "fluid"):
        obj = getattr(fish, section)
        lines.append(f"\n[{section}]")
        lines += [f"{f.name} = {_toml_value(getattr(obj, f.name))}" for f in fields(obj)
                  if f.name not in _CURRENT_FIELDS and (
                      section != "fin" or obj.planform in _PLANFORM_KEYS.get(f.name, (obj.planform,)))]
        if section == "fluid":
            lines.append(f"current = [{_toml_value(obj.current_x)}, "
                         f"{_toml_value(obj.current_y)}]")
    j = fish.joint
    lines.append("\n[joint]")
    if isinstance(j, RigidJoint):
        lines.append('type = "rigid"')
    else:
        lines += [f'name = {_toml_value(j.name)}', f"K_S = {_toml_value(j.K_S)}",
                  f"K_D = {_toml_value(j.K_D)}"]
        if j.max_feathering is not None:
            lines.append(f"max_feathering_deg = {_toml_value(math.degrees(j.max_feathering))}")
    if gait is not None:
        lines += ["\n[gait]", f"freq_hz = {_toml_value(gait.frequency)}",
                  f"amplitude_deg = {_toml_value(math.degrees(gait.amplitude))}",
                  f"pr = {_toml_value(gait.pr)}"]
    if options is not None:
        lines.append("\n[options]")
        for f in fields(options):
            v = getattr(options, f.name)
            if f.name == "servo_rate_limit":
                if v is not None:
                    lines.append(f"servo_rate_limit_deg_s = {_toml_value(math.degrees(v))}")
                continue
            lines.append(f"{f.name} = {_toml_value(v)}")
    if uncertainty is not None:
        lines += ["", *uncertainty.to_toml_lines()]
    return "\n".join(lines).lstrip("\n") + "\n"


def write_config(path: str | Path, fish: Fish, gait: Gait | None = None,
                 options: ModelOptions | None = None, header: str = "",
                 uncertainty: ParameterUncertainty | None = None) -> Path:
    """Write :func:`dump_config` to ``path``."""
    path = Path(path)
    path.write_text(dump_config(fish, gait, options, header, uncertainty))
    return path


def netcdf_safe(ds: xr.Dataset) -> xr.Dataset:
    """A copy whose attributes netCDF-3 can store: None -> "none", bools -> int, sequences ->
    arrays, anything else that is not a number or a string -> its ``str``."""
    def fix(attrs):
        out = {}
        for k, v in attrs.items():
            if v is None:
                v = "none"
            elif isinstance(v, (bool, np.bool_)):
                v = int(v)
            elif isinstance(v, (list, tuple)):
                v = np.asarray(v)
            elif not isinstance(v, (str, int, float, np.integer, np.floating, np.ndarray)):
                v = str(v)
            out[k] = v
        return out
    ds = ds.copy()
    ds.attrs = fix(ds.attrs)
    for name in list(ds.variables):
        ds[name].attrs = fix(ds[name].attrs)
    return ds


def write_netcdf(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` as netCDF (scipy backend: no netCDF4 dependency), attributes made safe."""
    path = Path(path)
    netcdf_safe(ds).to_netcdf(path, engine="scipy")
    return path
