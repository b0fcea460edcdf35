"""The design-space vocabulary every layer above shares (DESIGN §1, layer ``designspace``).

One place for:

* the names a design may vary: any flat parameter of :class:`labriform.params.Fish`
  (:data:`labriform.params.PARAMETER_NAMES`, SI units) and the gait names (:data:`GAIT_NAMES`:
  ``freq`` [Hz], ``amplitude`` [deg], ``pr`` [1], with their unit-suffixed aliases);
* the experiments and the metrics each reports (:data:`EXPERIMENTS`, the one registry the
  engines, sweeps, identification, the CLI and the tests read), with their units
  (:data:`UNITS`);
* a design -> ``(fish, gait)`` (:func:`design_fish_gait`: ``K_S`` keeps the joint's ``kappa``
  unless ``K_D`` is given, paper section 5);
* grids <-> flat columns <-> :class:`xarray.Dataset` (:func:`grid_columns`,
  :func:`grid_dataset`, :func:`parse_grid`) and the provenance attributes of a result
  (:func:`provenance`).

It sits just above :mod:`labriform.params` and below the physics, the engines and the analysis,
so it imports nothing but ``params``, ``_version``, numpy and xarray.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from ._version import __version__
from .params import PARAMETER_NAMES, Fish, Gait, ModelOptions, ParameterError

__all__ = ["Experiment", "EXPERIMENTS", "METRICS", "GAIT_NAMES", "UNITS", "STATUS",
           "STATUS_CODES", "metric_status", "status_attrs", "experiment", "canonical_name", "unit",
           "design_fish_gait", "parse_grid", "grid_columns", "grid_dataset", "points_dataset",
           "provenance", "Bound", "BOUNDS", "bound", "check_value", "valid_mask",
           "format_value", "MAX_GRID_BYTES", "MAX_AXIS_POINTS", "grid_bytes"]


@dataclass(frozen=True)
class Experiment:
    """One of the paper's experiments (sections 4.1, 4.4; DESIGN §3 item 15).

    name
        Canonical name (``forward``, ``turn``, ``anchored``).
    metrics
        The scalar metrics it reports, in order (names carry their unit where it is not SI).
    n_cycles
        Default number of cycles in the metric window.
    settles
        Whether a settle time precedes the window (the swimming experiments: 30 s from rest).
    code
        Stable small integer identifying it to the compiled fast engine.
    aliases
        Other names accepted for it (``swim`` for ``forward``, as the CLI command is called;
        ``turning`` for ``turn``, as measurement files name it).
    """

    name: str
    metrics: tuple[str, ...]
    n_cycles: int
    settles: bool
    code: int
    aliases: tuple[str, ...] = ()
    description: str = ""


#: the experiments, by canonical name (the one registry; DESIGN §3 item 15)
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (
    Experiment("forward", ("speed_m_s", "speed_bl_s", "strouhal", "efficiency",
                           "froude_efficiency", "cost_of_transport", "max_feathering_deg"),
               n_cycles=10, settles=True, code=0, aliases=("swim",),
               description="forward swimming from rest: speed, Strouhal number, efficiencies"),
    Experiment("turn", ("turning_radius_m", "turning_period_s", "max_feathering_deg"),
               n_cycles=10, settles=True, code=1, aliases=("turning",),
               description="turning with the left fin only: turning radius and period"),
    Experiment("anchored", ("max_feathering_deg", "mean_thrust_n"),
               n_cycles=5, settles=False, code=2,
               description="anchored body: max feathering angle per cycle, mean thrust"),
)}

#: data variables returned per experiment (derived from :data:`EXPERIMENTS`)
METRICS: dict[str, tuple[str, ...]] = {k: e.metrics for k, e in EXPERIMENTS.items()}

#: gait names a design may vary, and their canonical form
GAIT_NAMES = {"freq": "freq", "freq_hz": "freq", "amplitude": "amplitude",
              "amplitude_deg": "amplitude", "pr": "pr"}

#: units of the metrics and of the gait names (parameters are SI: see :func:`unit`)
UNITS = {"speed_m_s": "m/s", "speed_bl_s": "BL/s", "strouhal": "1", "efficiency": "1",
         "froude_efficiency": "1", "cost_of_transport": "J/(kg m)", "max_feathering_deg": "deg",
         "turning_radius_m": "m", "turning_period_s": "s", "mean_thrust_n": "N",
         "freq": "Hz", "amplitude": "deg", "pr": "1"}


#: per-design status of a sweep: code -> (name, meaning). A metric is NaN exactly where it is
#: undefined, and the status says why. The names are stable (they are written into files).
STATUS: dict[int, tuple[str, str]] = {
    0: ("ok", "every metric of the experiment is defined"),
    1: ("pending", "not computed yet (a chunk of a store that is still running)"),
    2: ("invalid_parameter", "a parameter or gait value outside its valid range"),
    3: ("infeasible_servo", "the gait's peak servo rate exceeds the servo rate limit"),
    4: ("backward", "the fish does not move forward: Strouhal number and cost of transport "
                    "are undefined"),
    5: ("no_turn", "no net heading change over the window: turning radius and period are "
                   "undefined"),
    6: ("integration_failure", "the integrator failed on this design"),
}
#: status name -> code
STATUS_CODES: dict[str, int] = {name: code for code, (name, _) in STATUS.items()}


#: the most memory a grid's columns and metrics may take before :func:`grid_columns` refuses it
#: (bytes): 4 GiB, well under the 16 GB of a small workstation; larger sweeps go to a store in
#: chunks (pass ``max_bytes=None``)
MAX_GRID_BYTES = 4 * 2**30
#: the most points one grid axis may have (a 10^8-point axis alone is 0.8 GB)
MAX_AXIS_POINTS = 10**7



def metric_status(experiment_name: str, metrics: Mapping[str, np.ndarray]) -> np.ndarray:
    """Status codes (int8, one per design) that follow from an experiment's metrics alone.

    ``backward`` where a forward run's speed is finite and <= 0 (the fish does not move
    forward), ``no_turn`` where a turning run's radius is NaN although the run itself succeeded
    (its max feathering is finite); ``ok`` elsewhere. A caller combines it with what only the engine knows
    (invalid parameters, servo limit, integration failures), which takes precedence.
    """
    name = experiment(experiment_name).name
    first = np.asarray(next(iter(metrics.values())), dtype=float)
    status = np.zeros(first.shape, dtype=np.int8)
    if name == "forward":
        speed = np.asarray(metrics["speed_m_s"], dtype=float)
        status[np.isfinite(speed) & (speed <= 0.0)] = STATUS_CODES["backward"]
    elif name == "turn":
        radius = np.asarray(metrics["turning_radius_m"], dtype=float)
        feather = np.asarray(metrics["max_feathering_deg"], dtype=float)
        status[np.isnan(radius) & np.isfinite(feather)] = STATUS_CODES["no_turn"]
    return status


def status_attrs() -> dict:
    """Attributes of a ``status`` variable (CF ``flag_values`` / ``flag_meanings``), with each
    status's meaning spelled out."""
    codes = sorted(STATUS)
    return {"long_name": "design status", "flag_values": codes,
            "flag_meanings": " ".join(STATUS[c][0] for c in codes),
            **{f"status_{STATUS[c][0]}": STATUS[c][1] for c in codes}}


def experiment(name: str) -> Experiment:
    """The experiment called ``name`` (canonical or alias); raises ParameterError otherwise."""
    if name in EXPERIMENTS:
        return EXPERIMENTS[name]
    for e in EXPERIMENTS.values():
        if name in e.aliases:
            return e
    raise ParameterError(f"experiment = {name!r} is invalid: valid choices are "
                         f"{', '.join(EXPERIMENTS)}")


def canonical_name(name: str) -> str:
    """Canonical design-parameter name; raises ParameterError naming the valid ones."""
    if name in GAIT_NAMES:
        return GAIT_NAMES[name]
    if name in PARAMETER_NAMES:
        return name
    valid = sorted(set(GAIT_NAMES) | set(PARAMETER_NAMES))
    raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(valid)}")


def unit(name: str) -> str:
    """The unit of a design name or metric (parameters not listed in :data:`UNITS` are SI)."""
    return UNITS.get(canonical_name(name) if name not in UNITS else name, "SI")


def design_fish_gait(fish: Fish, gait: Gait, values: Mapping[str, float]) -> tuple[Fish, Gait]:
    """The fish and gait of one design: ``values`` (name -> value) applied to the base ones.

    Gait values are in the CLI's units (``freq`` Hz, ``amplitude`` deg); parameters in SI.
    Parameters go through :meth:`labriform.params.Fish.replace` (``K_S`` keeps ``kappa``).
    """
    fvals, g = {}, {"freq": gait.frequency, "amplitude": math.degrees(gait.amplitude),
                    "pr": gait.pr}
    for name, v in values.items():
        c = canonical_name(name)
        if c in g:
            g[c] = float(v)
        else:
            fvals[c] = float(v)
    if fvals:
        fish = fish.replace(**fvals)
    return fish, Gait.from_deg(g["freq"], g["amplitude"], g["pr"])


def parse_grid(spec: str, *, source: str | None = None) -> tuple[str, np.ndarray]:
    """Parse ``name=start:stop:num[:log]`` or ``name=v1,v2,...`` into ``(name, values)``.

    Every value must lie in :data:`BOUNDS` (the same message as the value given as a flag),
    values must be distinct, and an axis may have at most :data:`MAX_AXIS_POINTS` points
    (checked before anything is allocated). ``source`` prefixes messages (default ``grid``).
    """
    where = f"{source or 'grid'} {spec!r}"
    form = ("expected name=start:stop:num[:log] (num an integer >= 1; log needs positive "
            "ends) or name=v1,v2,... (finite numbers)")
    if not isinstance(spec, str) or "=" not in spec:
        raise ParameterError(f"{where} is invalid: {form}")
    name, rhs = (x.strip() for x in spec.split("=", 1))
    try:
        canonical_name(name)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None
    try:
        if ":" in rhs:
            parts = [x.strip() for x in rhs.split(":")]
            if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin")):
                raise ValueError
            a, b = float(parts[0]), float(parts[1])
            if not parts[2].isdigit():
                raise ValueError
            n = int(parts[2])
            if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            if n > MAX_AXIS_POINTS:
                raise ParameterError(f"{where} is invalid: num = {n} points; an axis may have "
                                     f"at most {MAX_AXIS_POINTS:.0e} (use a store for larger "
                                     "sweeps, or a coarser axis)")
            log = len(parts) == 4 and parts[3] == "log"
            if log and (a <= 0 or b <= 0):
                raise ValueError
            ends = (a, b)
        else:
            items = [x.strip() for x in rhs.split(",")]
            if not items or any(x == "" for x in items):
                raise ValueError
            vals = np.array([float(x) for x in items])
            if not np.all(np.isfinite(vals)):
                raise ValueError
            ends = None
    except ValueError as e:
        if isinstance(e, ParameterError):
            raise
        raise ParameterError(f"{where} is invalid: {form}") from None
    for v in (ends if ends is not None else vals):
        check_value(name, float(v), source=where)
    if ends is not None:
        vals = np.geomspace(a, b, n) if log else np.linspace(a, b, n)
    if np.unique(vals).size != vals.size:
        raise ParameterError(f"{where} is invalid: its values repeat (each grid value must be "
                             "distinct)")
    return name, vals


def grid_columns(grid: Mapping[str, Sequence[float]], *,
                 max_bytes: int | None = MAX_GRID_BYTES) -> tuple[dict[str, np.ndarray],
                                                                 dict[str, np.ndarray]]:
    """``(axes, columns)`` of a grid: each axis as an array, and the outer product flattened
    into one column per name (C order, first name slowest), as the point evaluators take.

    Refuses (ParameterError, before allocating) a grid whose columns and metrics would take
    more than ``max_bytes`` (:func:`grid_bytes`; default :data:`MAX_GRID_BYTES`; ``None``: no
    limit, for chunked stores that never hold the whole grid).
    """
    for k in grid:
        canonical_name(k)
    sizes = {k: int(np.size(v)) for k, v in grid.items()}
    n = math.prod(sizes.values()) if sizes else 1
    if max_bytes is not None and grid_bytes(n, len(sizes)) > max_bytes:
        shape = " x ".join(f"{s} {k}" for k, s in sizes.items())
        raise ParameterError(f"grid of {n:.4g} designs ({shape}) is too large: about "
                             f"{grid_bytes(n, len(sizes)) / 2**30:.3g} GiB in memory, limit "
                             f"{max_bytes / 2**30:.3g} GiB; use coarser axes or a store "
                             "(--store) that sweeps it in chunks")
    axes = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in grid.items()}
    mesh = np.meshgrid(*axes.values(), indexing="ij") if axes else []
    return axes, {k: m.ravel() for k, m in zip(axes, mesh)}


def grid_dataset(axes: Mapping[str, np.ndarray], flat: Mapping[str, np.ndarray],
                 attrs: Mapping) -> xr.Dataset:
    """The Dataset over the grid ``axes`` of flat metric columns (inverse of :func:`grid_columns`)."""
    names = list(axes)
    shape = tuple(a.size for a in axes.values())
    data = {k: (names, np.asarray(v).reshape(shape), {"units": UNITS.get(k, "")})
            for k, v in flat.items()}
    coords = {k: (k, a, {"units": unit(k)}) for k, a in axes.items()}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    return ds


def points_dataset(out: Mapping[str, np.ndarray], cols: Mapping[str, np.ndarray], n: int,
                   attrs: Mapping) -> xr.Dataset:
    """The Dataset of ``n`` designs given column-wise (dimension ``design``)."""
    coords = {name: ("design", v, {"units": unit(name)}) for name, v in cols.items()}
    data = {k: ("design", np.asarray(v, dtype=float), {"units": UNITS[k]}) for k, v in out.items()}
    ds = xr.Dataset(data, coords={"design": np.arange(n), **coords})
    ds.attrs.update(attrs)
    return ds


def provenance(fish: Fish, gait: Gait, options: ModelOptions, experiment: str,
               engine: str) -> dict:
    """Attributes that identify a result: version, experiment, engine, every parameter, option."""
    attrs = {"labriform_version": __version__, "experiment": experiment, "engine": engine,
             "joint": getattr(fish.joint, "name", "custom"),
             "freq_hz": gait.frequency, "amplitude_deg": math.degrees(gait.amplitude),
             "pr": gait.pr}
    for group in ("body", "fin", "fluid"):
        for k, v in asdict(getattr(fish, group)).items():
            attrs[k] = float(v)
    for k in ("K_S", "K_D"):
        if hasattr(fish.joint, k):
            attrs[k] = float(getattr(fish.joint, k))
    for k, v in asdict(options).items():
        attrs[f"option_{k}"] = "none" if v is None else v
    return attrs


# ------------------------------------------------------------------------------ bounds
#
# One table of the valid range of every gait value, parameter and numeric option (issue 9
# item 4), in the units the user gives it in. The parameter dataclasses keep their own (wider)
# validation, so the core stays safe from Python; the CLI, config files, grids, sweeps, the
# optimiser and the control actions check against this table, so that nothing inside it hangs,
# explodes or eats memory, and every message names the field as the user wrote it.

@dataclass(frozen=True)
class Bound:
    """The valid range of one design value, in the unit the user gives it in.

    ``lo``/``hi`` with ``lo_closed``/``hi_closed`` (``inclusivity`` reads ``"[]"``, ``"(]"``,
    ...); ``where`` is the config section that holds it (``"[gait]"``, ``"[joint]"``, ...);
    ``integer`` for counts; ``si_scale`` converts the user's unit to SI (deg -> rad).
    """

    name: str
    lo: float
    hi: float
    unit: str
    where: str
    lo_closed: bool = True
    hi_closed: bool = True
    integer: bool = False
    si_scale: float = 1.0

    @property
    def inclusivity(self) -> str:
        return ("[" if self.lo_closed else "(") + ("]" if self.hi_closed else ")")

    def range_text(self) -> str:
        """E.g. ``in (0, 90] deg`` or ``an integer in [1, 256]``."""
        r = f"{self.inclusivity[0]}{self.lo:g}, {self.hi:g}{self.inclusivity[1]}"
        unit = "" if self.unit in ("", "1") else f" {self.unit}"
        return (f"an integer in {r}" if self.integer else f"in {r}") + unit

    def mask(self, values) -> np.ndarray:
        """Bool array: finite, inside the range (and integral for counts)."""
        v = np.asarray(values, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(v)
            ok &= (v >= self.lo) if self.lo_closed else (v > self.lo)
            ok &= (v <= self.hi) if self.hi_closed else (v < self.hi)
            if self.integer:
                ok &= np.floor(v) == v
        return ok


def _b(name, lo, hi, unit, where, lo_closed=True, hi_closed=True, **kw) -> Bound:
    return Bound(name, float(lo), float(hi), unit, where, lo_closed, hi_closed, **kw)


_DEG = math.pi / 180.0

#: name -> its :class:`Bound` (gait values in Hz / deg, parameters in SI, ``*_deg`` forms in
#: deg). Why each range:
BOUNDS: dict[str, Bound] = {b.name: b for b in (
    # gait. 0.05-20 Hz keeps the 30-s protocol (DESIGN §3 item 15) at 2..600 cycles plus the
    # 10-cycle window (at 1e-6 Hz one cycle is 11 days: the fast engine's per-cycle tables
    # grow to GBs; at 1e6 Hz the reference path needs 3e7 cycles) and the steps per stroke
    # bounded; the paper's robot beats at 0.5-3 Hz. Amplitude 0.5-85 deg: below 0.5 deg a
    # stroke is within a hobby servo's dead band and gives no measurable thrust; at 90 deg the
    # fin would sweep along the hull (gamma = 90 +- gamma_A reaches 0 / 180 deg), 85 deg leaves
    # it clear. P/R 0.1-10: the shorter stroke keeps at least 1/11 of the period, so the steps
    # per stroke and the peak servo rate (pi gamma_A / min(T_p, T_R)) stay bounded.
    _b("freq", 0.05, 20.0, "Hz", "[gait]"),
    _b("amplitude", 0.5, 85.0, "deg", "[gait]", si_scale=_DEG),
    _b("pr", 0.1, 10.0, "1", "[gait]"),
    # body (SI). From a 10 g palm-sized robot to a 100 kg vehicle, so the body's time scales
    # (m / (rho S_A C_D V), I_z / C_M) stay far above the integrator's step whatever the fins
    # push; coefficients from none (0: no drag, lift or yaw damping) to ten times any fitted
    # value of the paper's (C_D 0.42, C_L 4.86 /rad, C_M 7.6e-4 kg m^2); lengths from 1 mm
    # (c_p > 0: the fins need a lever arm) to 10 m.
    _b("mass", 0.01, 100.0, "kg", "[body]"),
    _b("I_z", 1e-6, 10.0, "kg m^2", "[body]"),
    _b("added_mass_x", 0.0, 100.0, "kg", "[body]"),
    _b("added_mass_y", 0.0, 100.0, "kg", "[body]"),
    _b("added_inertia_z", 0.0, 10.0, "kg m^2", "[body]"),
    _b("S_A", 1e-6, 10.0, "m^2", "[body]"),
    _b("C_D", 0.0, 10.0, "1", "[body]"),
    _b("C_L", 0.0, 100.0, "1/rad", "[body]"),
    _b("C_M", 0.0, 10.0, "kg m^2", "[body]"),
    _b("c_p", 1e-3, 1.0, "m", "[body]"),
    _b("length", 1e-3, 10.0, "m", "[body]"),
    # fin (SI). Span and chord 1 mm - 1 m, arm 0 - 1 m; effective mass 0.1 g - 10 kg and
    # feathering inertia 1e-9 - 1 kg m^2 (the paper's fin: 16.6 g, 3.3e-6 kg m^2), so the
    # feathering rates sqrt(K_S / I_p) and K_D / I_p stay within what the exponential
    # integrator (fast) and Radau (reference) resolve; C_n at 90 deg 0.01-10 (flat plates
    # about 2, the paper 3.4).
    _b("S", 1e-3, 1.0, "m", "[fin]"),
    _b("C", 1e-3, 1.0, "m", "[fin]"),
    _b("l1", 0.0, 1.0, "m", "[fin]"),
    _b("m_p", 1e-4, 10.0, "kg", "[fin]"),
    _b("I_p", 1e-9, 1.0, "kg m^2", "[fin]"),
    _b("C_n_max", 0.01, 10.0, "1", "[fin]"),
    # joint. K_S 0 (a free hinge) to 1 N m/rad (ten thousand times JF1: a rigid joint for any
    # hydrodynamic moment of a fin this size), K_D 0 to 1 N m s/rad (JF4: 6.4e-3); the upper
    # stop (0, 90] deg: at 90 deg the fin lies flat, beyond it the free edge would pass the
    # horizontal, which the planar feathering of eq 10 does not describe.
    _b("K_S", 0.0, 1.0, "N m/rad", "[joint]"),
    _b("K_D", 0.0, 1.0, "N m s/rad", "[joint]"),
    _b("max_feathering", 0.0, math.pi / 2, "rad", "[joint]", lo_closed=False),
    _b("max_feathering_deg", 0.0, 90.0, "deg", "[joint]", lo_closed=False, si_scale=_DEG),
    # fluid: liquids a robot fish swims in, light oils (~700) to dense brines (~1,300), with
    # margin; the added masses are given separately, so rho only scales the fin loads.
    _b("rho", 500.0, 2000.0, "kg/m^3", "[fluid]"),
    # options. The servo limit is a comparison, not a dynamic: any positive rate is safe (1e6
    # deg/s caps typos; the paper's servo: 200 deg/s). Quadrature points 1-256: the cost is
    # n_span x n_chord per step (the default 8 x 8 is converged, tests/engine/test_convergence).
    _b("servo_rate_limit_deg_s", 0.0, 1e6, "deg/s", "[options]", lo_closed=False,
       si_scale=_DEG),
    _b("servo_rate_limit", 0.0, 1e6 * _DEG, "rad/s", "[options]", lo_closed=False),
    _b("n_span", 1, 256, "1", "[options]", integer=True),
    _b("n_chord", 1, 256, "1", "[options]", integer=True),
)}

#: names the table also accepts for its entries (the gait's unit-suffixed forms)
_BOUND_ALIASES = {"freq_hz": "freq", "amplitude_deg": "amplitude"}


def bound(name: str) -> Bound:
    """The :class:`Bound` of a design name (canonical, alias, or a ``*_deg`` form)."""
    key = _BOUND_ALIASES.get(name, name)
    if key in BOUNDS:
        return BOUNDS[key]
    raise ParameterError(f"unknown parameter {name!r}; valid names: "
                         f"{', '.join(sorted(set(BOUNDS) | set(_BOUND_ALIASES)))}")


def format_value(value) -> str:
    """A value as the user wrote it, for a message: numbers by ``repr`` (``1e-300``, ``nan``),
    booleans as TOML writes them, text quoted, tables and lists by kind."""
    if isinstance(value, bool) or isinstance(value, np.bool_):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "an array"
    return repr(value)[:40]


def check_value(name: str, value, *, source: str | None = None, strict: bool = False) -> float:
    """``value`` as a float if it lies in :data:`BOUNDS` ``[name]``; else ParameterError.

    ``name`` is the field as the user wrote it (``freq``, ``freq_hz``, ``max_feathering_deg``,
    ``K_S``, ...), ``value`` is in that field's unit (a number, or text to parse). ``source``
    says where the value came from: a flag (``"--freq"``: the message names the flag) or a
    file / context (``"fish.toml"``: the message starts with it and names the section), e.g.
    ``fish.toml: max_feathering_deg = 500 in [joint] is invalid: must be in (0, 90] deg``.
    Booleans are refused (never read as 0 / 1); counts must be integers. ``strict=True`` (a
    typed source such as TOML) also refuses text, and floats for counts (``n_span = 3.0``).
    """
    b = bound(name)
    flag = bool(source) and source.startswith("-")
    if flag:
        shown = (value if isinstance(value, str) and value and not any(c.isspace() for c in value)
                 and len(value) <= 40 else format_value(value))
        field = f"{source}{'' if source.endswith('=') else ' '}{shown}"
    else:
        field = f"{name} = {format_value(value)} in {b.where}"
    prefix = f"{source}: " if source and not flag else ""
    what = "must be a number " if not b.integer else "must be "

    def refuse():
        return ParameterError(f"{prefix}{field} is invalid: {what}{b.range_text()}")

    if isinstance(value, (bool, np.bool_)):
        raise refuse()
    if strict and (isinstance(value, str) or (b.integer and not isinstance(value, (int, np.integer)))):
        raise refuse()
    if isinstance(value, str):
        if not value.isascii():  # float() reads '１' (fullwidth) as 1: refuse what one can't see
            raise refuse()
        try:
            v = float(value.strip())
        except ValueError:
            raise refuse() from None
    elif isinstance(value, (int, float, np.integer, np.floating)):
        v = float(value)
    else:
        raise refuse()
    if not bool(b.mask(v)):
        raise refuse()
    return v


def valid_mask(name: str, values) -> np.ndarray:
    """Bool array, True where ``values`` (in the unit of ``name``) lie in its bounds."""
    return bound(name).mask(values)


def grid_bytes(n_designs: int, n_axes: int) -> int:
    """Estimated bytes for a grid of ``n_designs`` over ``n_axes`` axes: float64 columns (the
    mesh and its flattened copy), the largest experiment's metrics, the status byte and the
    fast engine's per-design parameter row (~64 floats)."""
    n_metrics = max(len(m) for m in METRICS.values())
    return int(n_designs) * (8 * (2 * n_axes + n_metrics + 64) + 1)
