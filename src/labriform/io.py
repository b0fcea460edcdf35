"""Configuration files in (TOML), results out (netCDF), with provenance.

A config file overrides any parameter of the paper's robot. Every section and key is optional;
keys are the flat parameter names of :mod:`labriform.params` in SI units, except where the key
names its unit (``freq_hz``, ``amplitude_deg``, ``max_feathering_deg``,
``servo_rate_limit_deg_s``). See ``examples/fish.toml``::

    [body]                   # any field of labriform.params.Body
    C_D = 0.42

    [fin]                    # any field of labriform.params.Fin
    S = 0.035

    [joint]                  # K_S [N m], K_D [N m s], max_feathering_deg [deg]
    preset = "JF1"           # start from a joint preset (JF1..JF4, rigid); or type = "rigid"
    K_S = 1.31e-4

    [gait]
    freq_hz = 1.0
    amplitude_deg = 25.0
    pr = 1.0

    [options]                # labriform.params.ModelOptions
    stopper = "reset"
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np
import xarray as xr

from .params import (Body, FeatheringJoint, Fin, Fish, Fluid, Gait, ModelOptions,
                     ParameterError, RigidJoint, joint_preset, paper_fish)

__all__ = ["Config", "load_config", "parse_config", "dump_config", "write_config",
           "apply_option", "netcdf_safe", "write_netcdf"]


@dataclass(frozen=True)
class Config:
    """A fish, a gait and model options, as read from a config file."""

    fish: Fish
    gait: Gait
    options: ModelOptions


def _field_names(cls) -> set[str]:
    return {f.name for f in fields(cls)}


def _number(where: str, key: str, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where}: {key} = {value!r} is invalid: must be a number")
    return float(value)


def _is_none(value) -> bool:
    return value is None or (isinstance(value, str) and value.strip().lower() in ("none", "off", ""))


def apply_option(options: ModelOptions, key: str, value) -> ModelOptions:
    """``options`` with one option set from text or a TOML value (``--option key=value``)."""
    names = _field_names(ModelOptions) | {"servo_rate_limit_deg_s"}
    if key not in names:
        raise ParameterError(f"unknown option {key!r}; valid options: {', '.join(sorted(names))}")
    if key == "servo_rate_limit_deg_s":
        key = "servo_rate_limit"
        if _is_none(value):
            value = None
        else:
            try:
                value = math.radians(float(value))
            except (TypeError, ValueError):
                raise ParameterError(f"option servo_rate_limit_deg_s = {value!r} is invalid: "
                                     "must be a number (deg/s) or none") from None
    elif key in ("n_span", "n_chord"):
        try:
            value = int(value)
        except (TypeError, ValueError):
            raise ParameterError(f"option {key} = {value!r} is invalid: must be an integer "
                                 "from 1 to 256") from None
    elif key == "servo_rate_limit":
        if _is_none(value):
            value = None
        else:
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"option servo_rate_limit = {value!r} is invalid: must be "
                                     "a number (rad/s) or none") from None
    return replace(options, **{key: value})


def parse_config(data: dict, where: str = "config", base: Config | None = None) -> Config:
    """Build a :class:`Config` from parsed TOML ``data`` on top of ``base`` (default: the paper)."""
    known = {"joint", "body", "fin", "fluid", "gait", "options"}
    for k in data:
        if k not in known:
            raise ParameterError(f"{where}: unknown section or key {k!r}; valid: "
                                 f"{', '.join(sorted(known))}")
    base = base or Config(paper_fish("JF1"), Gait(), ModelOptions())
    fish = base.fish
    for section in ("gait", "options"):
        if not isinstance(data.get(section, {}), dict):
            raise ParameterError(f"{where}: [{section}] must be a table")
    jsec = data.get("joint")
    if jsec is not None and not isinstance(jsec, (str, dict)):
        raise ParameterError(f"{where}: joint = {jsec!r} is invalid: must be a preset name "
                             "or a [joint] table")
    if isinstance(jsec, str):
        fish = replace(fish, joint=joint_preset(jsec))
        jsec = None
    elif isinstance(jsec, dict) and "preset" in jsec:
        fish = replace(fish, joint=joint_preset(str(jsec["preset"])))
    for section, cls in (("body", Body), ("fin", Fin), ("fluid", Fluid)):
        sec = data.get(section, {})
        if not isinstance(sec, dict):
            raise ParameterError(f"{where}: [{section}] must be a table")
        valid = _field_names(cls)
        vals = {}
        for k, v in sec.items():
            if k not in valid:
                raise ParameterError(f"{where}: unknown key {k!r} in [{section}]; valid keys: "
                                     f"{', '.join(sorted(valid))}")
            vals[k] = _number(f"{where} [{section}]", k, v)
        if vals:
            fish = replace(fish, **{section: replace(getattr(fish, section), **vals)})
    if isinstance(jsec, dict):
        valid = {"preset", "K_S", "K_D", "max_feathering_deg", "name", "type"}
        vals = {}
        for k, v in jsec.items():
            if k not in valid:
                raise ParameterError(f"{where}: unknown key {k!r} in [joint]; valid keys: "
                                     f"{', '.join(sorted(valid))}")
        if jsec.get("type") not in (None, "rigid", "feathering"):
            raise ParameterError(f"{where}: [joint] type = {jsec['type']!r} is invalid: valid "
                                 "choices are rigid, feathering")
        if jsec.get("type") == "rigid":
            extra = sorted(set(jsec) & {"K_S", "K_D", "max_feathering_deg"})
            if extra:
                raise ParameterError(f"{where}: [joint] type = \"rigid\" has no "
                                     f"{', '.join(extra)}")
            fish = replace(fish, joint=RigidJoint())
        else:
            for k in ("K_S", "K_D"):
                if k in jsec:
                    vals[k] = _number(f"{where} [joint]", k, jsec[k])
            if vals:
                fish = fish.replace(**vals)
            if "max_feathering_deg" in jsec:
                j = fish.joint if isinstance(fish.joint, FeatheringJoint) else FeatheringJoint()
                lim = math.radians(_number(f"{where} [joint]", "max_feathering_deg",
                                           jsec["max_feathering_deg"]))
                fish = replace(fish, joint=replace(j, max_feathering=lim))
            if "name" in jsec and isinstance(fish.joint, FeatheringJoint):
                fish = replace(fish, joint=replace(fish.joint, name=str(jsec["name"])))
    gsec = data.get("gait", {})
    gvalid = {"freq_hz", "amplitude_deg", "pr"}
    for k in gsec:
        if k not in gvalid:
            raise ParameterError(f"{where}: unknown key {k!r} in [gait]; valid keys: "
                                 f"{', '.join(sorted(gvalid))}")
    g = base.gait
    gait = Gait.from_deg(_number(where, "freq_hz", gsec.get("freq_hz", g.frequency)),
                         _number(where, "amplitude_deg",
                                 gsec.get("amplitude_deg", math.degrees(g.amplitude))),
                         _number(where, "pr", gsec.get("pr", g.pr)))
    options = base.options
    for k, v in data.get("options", {}).items():
        options = apply_option(options, k, v)
    return Config(fish, gait, options)


def load_config(path: str | Path, base: Config | None = None) -> Config:
    """Read a TOML config file (see module docstring); errors name the file and the key."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"config file {str(path)!r} not found") from None
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{path}: not valid TOML: {e}") from None
    return parse_config(data, where=str(path), base=base)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def dump_config(fish: Fish, gait: Gait | None = None, options: ModelOptions | None = None,
                header: str = "") -> str:
    """TOML text that :func:`load_config` reads back into the same fish, gait and options."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for section in ("body", "fin", "fluid"):
        obj = getattr(fish, section)
        lines.append(f"\n[{section}]")
        lines += [f"{f.name} = {_toml_value(getattr(obj, f.name))}" for f in fields(obj)]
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
    return "\n".join(lines).lstrip("\n") + "\n"


def write_config(path: str | Path, fish: Fish, gait: Gait | None = None,
                 options: ModelOptions | None = None, header: str = "") -> Path:
    """Write :func:`dump_config` to ``path``."""
    path = Path(path)
    path.write_text(dump_config(fish, gait, options, header))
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
