"""Bounds: the valid range of every gait value, parameter and numeric option, and of a grid."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import ParameterError
from .names import METRICS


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
    # planforms (DESIGN §7 item 1): chords like C (the tip may close to 0, a triangle); the
    # areal density of a solid plate, 0 (not given: m_p, I_p as given) to 1000 kg/m^2 (12 cm
    # of steel); the flexible fin (item 4): E_f from a soft silicone (1 kPa) to beyond steel
    # (1e12 Pa), thickness 10 um - 10 cm, material damping time 0 - 1 s (the default 5e-4 s is
    # a loss factor ~0.05 at the paper's fin's first bending mode)
    _b("C_root", 1e-3, 1.0, "m", "[fin]"),
    _b("C_tip", 0.0, 1.0, "m", "[fin]"),
    _b("areal_density", 0.0, 1000.0, "kg/m^2", "[fin]"),
    _b("E_f", 1e3, 1e12, "Pa", "[fin]"),
    _b("h_f", 1e-5, 0.1, "m", "[fin]"),
    _b("kappa_f", 0.0, 1.0, "s", "[fin]"),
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
    # ambient current (DESIGN §7 item 5), each world component (config: current = [U_x, U_y]).
    # The paper's robot swims at 1-3 cm/s; 1 m/s is fifty times that, a fast river. Beyond it
    # the body's drag time scale m_x / (rho S_A C_D |U|) (~34 ms at 1 m/s for the paper's
    # body) approaches the fast engine's 10-ms step, and the fish is a leaf in the stream.
    _b("current", -1.0, 1.0, "m/s", "[fluid]"),
    _b("current_x", -1.0, 1.0, "m/s", "[fluid]"),
    _b("current_y", -1.0, 1.0, "m/s", "[fluid]"),
    # options. The servo limit is a comparison, not a dynamic: any positive rate is safe (1e6
    # deg/s caps typos; the paper's servo: 200 deg/s). Quadrature points 1-256: the cost is
    # n_span x n_chord per step (the default 8 x 8 is converged, tests/engine/test_convergence).
    _b("servo_rate_limit_deg_s", 0.0, 1e6, "deg/s", "[options]", lo_closed=False,
       si_scale=_DEG),
    _b("servo_rate_limit", 0.0, 1e6 * _DEG, "rad/s", "[options]", lo_closed=False),
    _b("n_span", 1, 256, "1", "[options]", integer=True),
    _b("n_chord", 1, 256, "1", "[options]", integer=True),
    # the flexible fin's segments (DESIGN §7 item 4): 0 is the paper's rigid fin; the chain is
    # within 1 % of Euler-Bernoulli at 16, and its cost grows as N^3 (mass matrix) times N^2
    # (the stiffest bending mode sets the step), so 64 caps typos (10^6 would never finish)
    _b("fin_segments", 0, 64, "1", "[options]", integer=True),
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


#: the most memory a grid's columns and metrics may take before :func:`grid_columns` refuses it
#: (bytes): 4 GiB, well under the 16 GB of a small workstation; larger sweeps go to a store in
#: chunks (pass ``max_bytes=None``)
MAX_GRID_BYTES = 4 * 2**30
#: the most points one grid axis may have (a 10^8-point axis alone is 0.8 GB)
MAX_AXIS_POINTS = 10**7


def grid_bytes(n_designs: int, n_axes: int) -> int:
    """Estimated bytes for a grid of ``n_designs`` over ``n_axes`` axes: float64 columns (the
    mesh and its flattened copy), the largest experiment's metrics, the status byte and the
    fast engine's per-design parameter row (~64 floats)."""
    n_metrics = max(len(m) for m in METRICS.values())
    return int(n_designs) * (8 * (2 * n_axes + n_metrics + 64) + 1)
