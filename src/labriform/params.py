"""Parameters of the fish, its fins and joints, the gait and the model options.

Every quantity is SI (m, kg, s, rad, N, N m). Each field names its unit and its source; the
defaults are the paper's robot (Behbahani & Tan 2016, Table 1 and sections 4.2, 5). Parameter
objects are frozen dataclasses validated in ``__post_init__``: an invalid value raises
:class:`ParameterError`, whose message names the field, the value and the valid range. Use
:func:`dataclasses.replace` (or :meth:`Fish.replace` for flat names) to vary a parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Literal, Union

import numpy as np

from . import flexure

__all__ = [
    "ParameterError",
    "PLANFORMS",
    "Fluid",
    "Body",
    "Fin",
    "RigidJoint",
    "FeatheringJoint",
    "Joint",
    "Gait",
    "ModelOptions",
    "Fish",
    "JOINTS",
    "joint_preset",
    "paper_fish",
    "PARAMETER_NAMES",
    "OPTION_CHOICES",
    "MAX_FIN_SEGMENTS",
]


class ParameterError(ValueError):
    """An invalid parameter value or name; the message says which field and the valid range."""


def _check(owner: str, name: str, value, *, lo: float | None = 0.0, lo_open: bool = True,
           hi: float | None = None, hi_open: bool = True, unit: str = "") -> None:
    """Raise ParameterError unless ``value`` is a finite real in the stated range."""
    rng = []
    if lo is not None:
        rng.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        rng.append(f"{'<' if hi_open else '<='} {hi:g}")
    expect = "a finite number" + (" " + " and ".join(rng) if rng else "") + (f" ({unit})" if unit else "")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{owner}.{name} = {value!r} is invalid: must be {expect}") from None
    ok = math.isfinite(v)
    if ok and lo is not None:
        ok = v > lo if lo_open else v >= lo
    if ok and hi is not None:
        ok = v < hi if hi_open else v <= hi
    if not ok:
        raise ParameterError(f"{owner}.{name} = {value!r} is invalid: must be {expect}")


def _validate_positive(obj, names_units: dict[str, str]) -> None:
    for name, unit in names_units.items():
        _check(type(obj).__name__, name, getattr(obj, name), unit=unit)


@dataclass(frozen=True)
class Fluid:
    """The water: its density and an ambient current (DESIGN §7 item 5).

    ``current_x, current_y`` are a constant, uniform current ``U`` [m/s] in the WORLD frame
    (irrotational); default none, the paper's still water. The body's hydrodynamic terms act on
    the velocity relative to the water (:mod:`labriform.body`); under ``flow="relative"`` the
    fins see it too. Config files give it as ``[fluid] current = [U_x, U_y]``.
    """

    rho: float = 1000.0  # kg m^-3 — water density, Table 1
    current_x: float = 0.0  # m/s — ambient current, world X component (DESIGN §7 item 5)
    current_y: float = 0.0  # m/s — ambient current, world Y component (DESIGN §7 item 5)

    def __post_init__(self) -> None:
        _validate_positive(self, {"rho": "kg m^-3"})
        for name in ("current_x", "current_y"):
            _check("Fluid", name, getattr(self, name), lo=None, unit="m/s, world frame")

    @property
    def current(self) -> tuple[float, float]:
        """The ambient current ``(U_x, U_y)`` [m/s], world frame."""
        return (float(self.current_x), float(self.current_y))

    @property
    def has_current(self) -> bool:
        """Whether there is an ambient current (either component nonzero)."""
        return self.current_x != 0.0 or self.current_y != 0.0


@dataclass(frozen=True)
class Body:
    """The rigid body of the robot (Table 1, section 4.1–4.2).

    Added masses are stored as the positive numbers Table 1 lists for ``-m_ax``, ``-m_ay``,
    ``-I_az`` (DESIGN §3 item 9, Fossen's sign convention): the effective inertias of eqs 23–25
    are ``mass + added_mass_x`` etc.
    """

    mass: float = 0.295  # kg — m_b, Table 1
    I_z: float = 4.26e-4  # kg m^2 — yaw inertia, Table 1 (printed "kg m^-2", a typo)
    added_mass_x: float = 0.095  # kg — -m_ax, Table 1
    added_mass_y: float = 0.1794  # kg — -m_ay, Table 1
    added_inertia_z: float = 2.7e-5  # kg m^2 — -I_az, Table 1
    S_A: float = 0.0325  # m^2 — wetted surface area, Table 1
    C_D: float = 0.42  # 1 — body drag coefficient, eq 20, identified in section 4.2
    C_L: float = 4.86  # 1 (per rad) — body lift coefficient, eq 21, section 4.2
    C_M: float = 7.6e-4  # kg m^2 — yaw damping coefficient, eq 22, section 4.2 (printed "Kg m^-2")
    c_p: float = 0.025  # m — centre of mass to servo base A0, Table 1
    length: float = 0.15  # m — body length, section 4.1 ("about 15 cm"); used for BL/s only

    def __post_init__(self) -> None:
        _validate_positive(self, {"mass": "kg", "I_z": "kg m^2", "S_A": "m^2", "c_p": "m",
                                  "length": "m"})
        for name, unit in (("added_mass_x", "kg"), ("added_mass_y", "kg"),
                           ("added_inertia_z", "kg m^2"), ("C_D", "1"), ("C_L", "1/rad"),
                           ("C_M", "kg m^2")):
            _check("Body", name, getattr(self, name), lo=0.0, lo_open=False, unit=unit)

    @staticmethod
    def effective_inertias(mass, added_mass_x, added_mass_y, I_z, added_inertia_z):
        """``(m_x, m_y, J_z)`` of eqs 23–25 [kg, kg, kg m^2] from the fields' values (floats or
        numpy arrays): ``mass + added_mass_x``, ``mass + added_mass_y``, ``I_z +
        added_inertia_z`` (added masses stored positive, DESIGN §3 item 9)."""
        return mass + added_mass_x, mass + added_mass_y, I_z + added_inertia_z

    @property
    def m_x(self) -> float:
        """Effective surge inertia ``m_b - m_ax`` [kg], eq 23."""
        return self._inertias[0]

    @property
    def m_y(self) -> float:
        """Effective sway inertia ``m_b - m_ay`` [kg], eq 24."""
        return self._inertias[1]

    @property
    def J_z(self) -> float:
        """Effective yaw inertia ``I_z - I_az`` [kg m^2], eq 25."""
        return self._inertias[2]

    @property
    def _inertias(self) -> tuple[float, float, float]:
        return Body.effective_inertias(self.mass, self.added_mass_x, self.added_mass_y, self.I_z,
                                       self.added_inertia_z)


#: the fin planforms of DESIGN §7 item 1 (``rectangle`` is the paper's fin)
PLANFORMS = ("rectangle", "trapezoid", "ellipse", "table")


@dataclass(frozen=True)
class Fin:
    """A pectoral fin on its servo arm: the paper's rigid rectangle (Table 1, figs 4–5) by default.

    Planform (DESIGN §7 item 1): ``planform`` is ``"rectangle"`` (chord ``C``, the paper),
    ``"trapezoid"`` (chord ``C_root`` at the root s = 0 to ``C_tip`` at the tip s = S,
    linearly), ``"ellipse"`` (``c = C_root sqrt(1 - (s/S)^2)``) or ``"table"`` (piecewise-linear
    through the ``(s, c)`` points of ``chord_table``, which must start at s = 0 and end at
    s = S). The chord runs from the span (feathering) axis to the free edge. ``C`` is used by
    the rectangle only; ``C_root``/``C_tip`` by the planforms that name them.

    Mass: ``m_p`` and ``I_p`` are *effective* values, the solid fin plus the water it carries
    (the paper, section 3.2), unless ``areal_density`` [kg/m^2] is given (> 0): then
    ``m_p = sigma A + m_a`` and ``I_p = sigma int c^3/3 ds + I_a`` with the strip-theory added
    mass and inertia (:func:`labriform.planform.effective_mass`).

    Flexibility (DESIGN §7 item 4, used only with ``fin_segments >= 1``): Young's modulus
    ``E_f`` [Pa], thickness ``h_f`` [m] and the material damping time ``kappa_f`` [s]
    (hinge damping = ``kappa_f`` x hinge stiffness); defaults: the paper's polypropylene fin.
    """

    S: float = 0.035  # m — span length, Table 1
    C: float = 0.02  # m — chord (depth), Table 1
    l1: float = 0.01  # m — servo arm length, Table 1
    m_p: float = 0.0166  # kg — effective mass (fin + added mass), Table 1
    I_p: float = 3.32e-6  # kg m^2 — effective feathering inertia, Table 1 (printed "kg m^-2")
    C_n_max: float = 3.4  # 1 — normal-force coefficient at 90 deg, section 3.1 (after [41])
    planform: str = "rectangle"  # DESIGN §7 item 1: one of PLANFORMS
    C_root: float = 0.02  # m — root chord (trapezoid, ellipse)
    C_tip: float = 0.02  # m — tip chord (trapezoid); 0 is a triangle
    chord_table: tuple = ()  # ((s, c), ...) [m] — piecewise-linear chord (table)
    areal_density: float = 0.0  # kg/m^2 — solid plate's sigma; 0: m_p, I_p as given
    E_f: float = 2.0e9  # Pa — fin Young's modulus (polypropylene), DESIGN §7 item 4
    h_f: float = 5.0e-4  # m — fin thickness (the paper's 0.5 mm sheet)
    kappa_f: float = 5.0e-4  # s — fin material damping time (hinge damping / stiffness)

    def __post_init__(self) -> None:
        _validate_positive(self, {"S": "m", "C": "m", "l1": "m", "m_p": "kg", "I_p": "kg m^2",
                                  "C_n_max": "1", "C_root": "m", "E_f": "Pa", "h_f": "m"})
        _check("Fin", "l1", self.l1, lo=0.0, lo_open=False, unit="m")
        _check("Fin", "C_tip", self.C_tip, lo=0.0, lo_open=False, unit="m")
        _check("Fin", "areal_density", self.areal_density, lo=0.0, lo_open=False, unit="kg/m^2")
        _check("Fin", "kappa_f", self.kappa_f, lo=0.0, lo_open=False, unit="s")
        if self.planform not in PLANFORMS:
            raise ParameterError(f"Fin.planform = {self.planform!r} is invalid: valid choices "
                                 f"are {', '.join(PLANFORMS)}")
        object.__setattr__(self, "chord_table", _chord_table(self.chord_table, self.S,
                                                             self.planform == "table"))

    @property
    def root_chord(self) -> float:
        """The chord at the root s = 0 [m]."""
        if self.planform == "rectangle":
            return self.C
        if self.planform == "table":
            return float(self.chord_table[0][1])
        return self.C_root


def _chord_table(table, S: float, required: bool) -> tuple:
    """``chord_table`` as a tuple of ``(s, c)`` float pairs, checked (DESIGN §7 item 1)."""
    if table is None or (hasattr(table, "__len__") and len(table) == 0):
        if required:
            raise ParameterError("Fin.chord_table = () is invalid: planform 'table' needs at "
                                 "least two (s, c) points spanning [0, S]")
        return ()
    try:
        pts = tuple((float(a), float(b)) for a, b in table)
    except (TypeError, ValueError):
        raise ParameterError(f"Fin.chord_table = {table!r} is invalid: must be a sequence of "
                             "(s, c) pairs of numbers [m]") from None
    if len(pts) < 2:
        raise ParameterError(f"Fin.chord_table has {len(pts)} point: needs at least two (s, c) "
                             "points spanning [0, S]")
    s = [a for a, _ in pts]
    c = [b for _, b in pts]
    if not all(math.isfinite(v) for v in s + c):
        raise ParameterError(f"Fin.chord_table = {pts!r} is invalid: every s and c must be finite")
    for k in range(1, len(s)):
        if not s[k] > s[k - 1]:
            raise ParameterError(f"Fin.chord_table s = {s[k]!r} (point {k + 1}) is invalid: s "
                                 f"must be strictly increasing (previous s = {s[k - 1]!r} m)")
    tol = 1e-9 * S
    if abs(s[0]) > tol or abs(s[-1] - S) > tol:
        raise ParameterError(f"Fin.chord_table spans [{s[0]!r}, {s[-1]!r}] m: must span "
                             f"[0, S] = [0, {S!r}] m")
    for k, ck in enumerate(c):
        if ck < 0:
            raise ParameterError(f"Fin.chord_table c = {ck!r} (point {k + 1}) is invalid: must "
                                 "be >= 0 (m)")
    if max(c) <= 0:
        raise ParameterError("Fin.chord_table is invalid: every chord is 0 (the fin has no area)")
    # the ends exactly at 0 and S, so the pieces tile the span
    pts = ((0.0, c[0]),) + pts[1:-1] + ((float(S), c[-1]),)
    return pts


@dataclass(frozen=True)
class RigidJoint:
    """A rigid connection between servo arm and fin: the fin never feathers (section 4.3)."""

    name: str = "rigid"

    @property
    def flexible(self) -> bool:
        return False


@dataclass(frozen=True)
class FeatheringJoint:
    """Passive flexible feathering joint: torsion spring and damper, eq 16, with a stopper at 0.

    ``max_feathering`` is an optional upper stop [rad] modelling the fabrication limit the
    paper invokes for fig 9 above 1.5 Hz (section 4.4); ``None`` (default) is no limit.
    """

    K_S: float = 1.31e-4  # N m / rad — spring constant, JF1, section 4.2
    K_D: float = 4.64e-5  # N m s / rad — damper constant, JF1, section 4.2
    name: str = "custom"
    max_feathering: float | None = None  # rad — optional upper stop; None = unlimited

    def __post_init__(self) -> None:
        _check("FeatheringJoint", "K_S", self.K_S, lo=0.0, lo_open=False, unit="N m/rad")
        _check("FeatheringJoint", "K_D", self.K_D, lo=0.0, lo_open=False, unit="N m s/rad")
        if self.max_feathering is not None:
            _check("FeatheringJoint", "max_feathering", self.max_feathering, lo=0.0,
                   hi=math.pi, hi_open=False, unit="rad")

    @property
    def flexible(self) -> bool:
        return True

    @property
    def kappa(self) -> float:
        """Damping-to-stiffness ratio ``K_D / K_S`` [s] (section 5)."""
        return self.K_D / self.K_S if self.K_S > 0 else math.inf

    @staticmethod
    def damping_keeping_kappa(K_S_new, K_S: float, K_D: float):
        """``K_D`` [N m s/rad] that keeps ``kappa = K_D / K_S`` when the stiffness becomes
        ``K_S_new`` (float or array; paper section 5); a joint with ``K_S = 0`` (no kappa) keeps
        its ``K_D``. The rule of :meth:`Fish.replace` when ``K_S`` is set without ``K_D``."""
        if K_S > 0:
            return (K_D / K_S) * K_S_new
        return K_D


Joint = Union[RigidJoint, FeatheringJoint]


@dataclass(frozen=True)
class Gait:
    """The servo trajectory of one fin (eq 32; asymmetric strokes of DESIGN §3 item 14).

    ``frequency`` is the effective fin-beat frequency ``1 / (T_p + T_R)`` [Hz]; ``amplitude``
    is gamma_A [rad]; ``pr`` is the power-to-recovery stroke *speed* ratio, so the recovery
    stroke lasts ``pr`` times the power stroke. ``pr = 1`` is the sinusoid of eq 32.
    """

    frequency: float = 1.0  # Hz — effective fin-beat frequency
    amplitude: float = math.radians(25.0)  # rad — gamma_A, section 4.2/4.4 use 25 deg
    pr: float = 1.0  # 1 — power/recovery stroke speed ratio P/R, section 4.2

    def __post_init__(self) -> None:
        _check("Gait", "frequency", self.frequency, unit="Hz")
        _check("Gait", "amplitude", self.amplitude, hi=math.pi / 2, unit="rad, i.e. (0, 90) deg")
        _check("Gait", "pr", self.pr, unit="1")

    @classmethod
    def from_deg(cls, frequency: float = 1.0, amplitude_deg: float = 25.0, pr: float = 1.0) -> "Gait":
        """Gait from the edge units: frequency [Hz], amplitude [deg]."""
        try:
            a = math.radians(float(amplitude_deg))
        except (TypeError, ValueError):
            raise ParameterError(f"Gait.amplitude_deg = {amplitude_deg!r} is invalid: must be a "
                                 "finite number > 0 and < 90 (deg)") from None
        if not (math.isfinite(a) and 0.0 < a < math.pi / 2):
            raise ParameterError(f"Gait.amplitude_deg = {amplitude_deg!r} is invalid: must be a "
                                 "finite number > 0 and < 90 (deg)")
        return cls(frequency=frequency, amplitude=a, pr=pr)

    @staticmethod
    def durations(frequency, pr):
        """``(T0, T_p, T_R)`` [s] for a frequency [Hz] and P/R ratio (floats or numpy arrays):
        ``T0 = 1 / f``, ``T_p = T0 / (1 + P/R)``, ``T_R = (P/R) T_p`` (DESIGN §3 item 14)."""
        T0 = 1.0 / frequency
        T_p = T0 / (1.0 + pr)
        return T0, T_p, pr * T_p

    @staticmethod
    def peak_rate_of(amplitude, T_p, T_R):
        """Largest servo rate ``pi gamma_A / min(T_p, T_R)`` [rad/s] of half-cosine strokes
        (floats or numpy arrays; amplitude in rad, durations in s)."""
        return math.pi * amplitude / np.minimum(T_p, T_R)

    @property
    def period(self) -> float:
        """Fin-beat period ``T0 = T_p + T_R`` [s]."""
        return Gait.durations(self.frequency, self.pr)[0]

    @property
    def T_p(self) -> float:
        """Power-stroke duration [s]."""
        return Gait.durations(self.frequency, self.pr)[1]

    @property
    def T_R(self) -> float:
        """Recovery-stroke duration ``(P/R) T_p`` [s]."""
        return Gait.durations(self.frequency, self.pr)[2]

    @property
    def peak_rate(self) -> float:
        """Largest servo rate |gamma_dot| of the gait [rad/s] (half-cosine strokes)."""
        return float(Gait.peak_rate_of(self.amplitude, self.T_p, self.T_R))


StopperMode = Literal["reset", "contact"]
AoAMode = Literal["paper", "signed", "3d"]
FlowMode = Literal["anchored", "relative"]
MomentMode = Literal["paper", "full"]
LiftMode = Literal["auto", "paper", "crossflow"]

OPTION_CHOICES: dict[str, tuple[str, ...]] = {
    "stopper": ("reset", "contact"),
    "aoa": ("paper", "signed", "3d"),
    "flow": ("anchored", "relative"),
    "body_moment": ("paper", "full"),
    "body_lift": ("auto", "paper", "crossflow"),
    "fin_added_mass": ("none", "strip"),
    "fin_inertia": ("auto", "paper", "full"),
}

#: the most segments of a flexible fin (DESIGN §7 item 4): the chain's mass matrix is
#: (N + 1)^2 per fin and stage, and its stiffest bending mode ~ N^2 times the first, which sets
#: the step; 64 is far beyond the 1 % of Euler-Bernoulli reached at N = 16
MAX_FIN_SEGMENTS = 64


@dataclass(frozen=True)
class ModelOptions:
    """The readings of the paper's gaps (DESIGN §3); defaults are the first reading of each.

    stopper
        ``"reset"``: Lambda and its rate are set to 0 at the start of each power stroke and the
        fin is held there until the recovery starts (section 3.1 taken literally, item 6);
        ``"contact"``: a one-sided stop all cycle long, no reset.
    aoa
        Angle of attack for ``C_n = C_n_max sin(alpha)`` (item 2): ``"paper"`` uses
        ``|sin(atan(v.n / v.m))|``; ``"signed"`` keeps the sign, ``sin(atan2(v.n', v.m))`` with
        the stroke's own normal (see :mod:`labriform.hydro`); ``"3d"`` uses ``|v.n| / |v|``.
    flow
        ``"anchored"`` (paper, item 12): element velocities ignore the body's motion;
        ``"relative"``: velocities relative to the water, including body translation and yaw.
    body_moment
        ``"paper"``: ``M_h = (±c_p j) x F_A1`` (eq 19, item 8); ``"full"``: the moment of the
        fin loads about the centre of mass with their true lever arms.
    body_lift
        Eq 21's body lift (DESIGN §7 item 5): ``"paper"``, ``F_L = 1/2 rho V^2 S_A C_L beta``;
        ``"crossflow"``, ``C_L sin(beta) cos(beta)`` in place of ``C_L beta`` (the same to first
        order in beta, zero in pure cross-flow, beta = +-pi/2, where the paper's is largest);
        ``"auto"`` (default) is ``"paper"`` in still water and ``"crossflow"`` with an ambient
        current ("anything that runs with a current uses crossflow unless told otherwise"):
        :meth:`resolved_body_lift`. Results record the resolved reading.
    servo_rate_limit
        ``None`` (default, as the paper's model runs) or the servo's rate limit [rad/s]; a gait
        whose peak rate exceeds it is rejected as infeasible (the paper's servos run "up to the
        limit of 200 deg/s", section 4.3).
    n_span, n_chord
        Gauss–Legendre points along span and chord for the blade-element integrals (eqs 7, 13,
        15); defaults chosen by the convergence study in ``tests/engine/test_convergence.py``.
    fin_added_mass
        DESIGN §7 item 2: ``"none"`` (default): the water the fin carries is lumped into the
        effective ``m_p``, ``I_p`` (the paper); ``"strip"``: it is distributed by strip theory
        (each span strip's 2-D flat-plate added mass ``rho pi c^2/4`` along the normal and the
        added inertia ``9 rho pi c^4/128`` about the edge), and the solid fin is
        ``m_p - m_a``, ``I_p - I_a`` (refused where either would be <= 0).
    fin_inertia
        DESIGN §7 item 3: ``"paper"``: eq 17 as printed (a fixed feathering axis, the inertial
        load ``-m_p a_c`` at the area centroid); ``"full"``: the rigid fin's rotation by
        Lagrange with the servo angle prescribed, which adds the moments the turning servo axis
        drives (gamma_ddot, gamma_dot^2). ``"auto"`` (default) is ``"paper"`` for a rigid fin
        and ``"full"`` for a segmented one (:meth:`resolved_fin_inertia`); ``"paper"`` with
        segments is refused.
    fin_segments
        DESIGN §7 item 4: 0 (default) is the paper's rigid fin; N >= 1 a flexible fin of N rigid
        segments joined by N bending hinges (the root one included), up to
        :data:`MAX_FIN_SEGMENTS`.
    """

    stopper: StopperMode = "reset"
    aoa: AoAMode = "paper"
    flow: FlowMode = "anchored"
    body_moment: MomentMode = "paper"
    servo_rate_limit: float | None = None  # rad/s
    n_span: int = 8
    n_chord: int = 8
    body_lift: LiftMode = "auto"
    fin_added_mass: Literal["none", "strip"] = "none"
    fin_inertia: Literal["auto", "paper", "full"] = "auto"
    fin_segments: int = 0

    def resolved_fin_inertia(self) -> str:
        """``"paper"`` or ``"full"``: :attr:`fin_inertia` with ``"auto"`` resolved (``"full"``
        for a segmented fin, ``"paper"`` for the rigid one)."""
        if self.fin_inertia != "auto":
            return self.fin_inertia
        return "full" if self.fin_segments > 0 else "paper"

    @property
    def paper_fin(self) -> bool:
        """Whether the fin subsystem is the paper's (rigid, eq 17 as printed, lumped added
        mass): the default; the other fin options (DESIGN §7 items 2-4) leave it."""
        return (self.fin_segments == 0 and self.fin_added_mass == "none"
                and self.resolved_fin_inertia() == "paper")

    def resolved_body_lift(self, fluid: "Fluid") -> str:
        """``"paper"`` or ``"crossflow"``: :attr:`body_lift` with ``"auto"`` resolved for this
        water (``"crossflow"`` where ``fluid`` has a current, ``"paper"`` where not)."""
        if self.body_lift != "auto":
            return self.body_lift
        return "crossflow" if fluid.has_current else "paper"

    @staticmethod
    def exceeds_rate_limit(peak_rate, limit: float | None):
        """Whether a gait of this peak servo rate [rad/s] (float or array) is infeasible under
        ``servo_rate_limit = limit`` [rad/s] (``None``: never); a relative 1e-12 allowance
        keeps a gait exactly at the limit feasible."""
        if limit is None:
            return np.zeros(np.shape(peak_rate), dtype=bool) if np.ndim(peak_rate) else False
        return peak_rate > limit * (1 + 1e-12)

    def __post_init__(self) -> None:
        for name, choices in OPTION_CHOICES.items():
            value = getattr(self, name)
            if value not in choices:
                raise ParameterError(f"ModelOptions.{name} = {value!r} is invalid: valid choices "
                                     f"are {', '.join(choices)}")
        if self.servo_rate_limit is not None:
            _check("ModelOptions", "servo_rate_limit", self.servo_rate_limit, unit="rad/s")
        for name in ("n_span", "n_chord"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= 256:
                raise ParameterError(f"ModelOptions.{name} = {v!r} is invalid: must be an "
                                     "integer from 1 to 256")
        v = self.fin_segments
        if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v <= MAX_FIN_SEGMENTS:
            raise ParameterError(f"ModelOptions.fin_segments = {v!r} is invalid: must be an "
                                 f"integer from 0 to {MAX_FIN_SEGMENTS}")
        if v > 0 and self.fin_inertia == "paper":
            raise ParameterError("ModelOptions.fin_inertia = 'paper' is invalid with "
                                 f"fin_segments = {v}: a segmented fin always uses the full "
                                 "inertia (DESIGN §7 item 4); valid choices are auto, full")


@dataclass(frozen=True)
class Fish:
    """The whole robot: body, one fin design used on both sides, the joint and the water."""

    body: Body = field(default_factory=Body)
    fin: Fin = field(default_factory=Fin)
    joint: Joint = field(default_factory=FeatheringJoint)
    fluid: Fluid = field(default_factory=Fluid)

    def __post_init__(self) -> None:
        for name, typ in (("body", Body), ("fin", Fin), ("fluid", Fluid),
                          ("joint", (RigidJoint, FeatheringJoint))):
            if not isinstance(getattr(self, name), typ):
                raise ParameterError(f"Fish.{name} must be a {typ}, got {getattr(self, name)!r}")

    def replace(self, **values) -> "Fish":
        """Copy with flat parameter names replaced, e.g. ``fish.replace(K_S=2e-4, C_D=0.5)``.

        Setting ``K_S`` on a feathering joint keeps its ``kappa = K_D / K_S`` unless ``K_D`` is
        given too (paper section 5). Names are listed in :data:`PARAMETER_NAMES`.
        """
        groups: dict[str, dict[str, float]] = {}
        for name, value in values.items():
            if name not in PARAMETER_NAMES:
                raise ParameterError(f"unknown parameter {name!r}; valid names: "
                                     f"{', '.join(sorted(PARAMETER_NAMES))}")
            groups.setdefault(PARAMETER_NAMES[name], {})[name] = value
        new = {}
        for group, vals in groups.items():
            current = getattr(self, group)
            if group == "joint":
                if not isinstance(current, FeatheringJoint):
                    current = FeatheringJoint(name="custom")
                if "K_S" in vals and "K_D" not in vals and current.K_S > 0:
                    vals = dict(vals, K_D=FeatheringJoint.damping_keeping_kappa(
                        float(vals["K_S"]), current.K_S, current.K_D))
                vals = dict(vals, name="custom")
            new[group] = replace(current, **vals)
        return replace(self, **new)

    def get(self, name: str) -> float:
        """Value of a flat parameter name (see :data:`PARAMETER_NAMES`)."""
        if name not in PARAMETER_NAMES:
            raise ParameterError(f"unknown parameter {name!r}; valid names: "
                                 f"{', '.join(sorted(PARAMETER_NAMES))}")
        group = getattr(self, PARAMETER_NAMES[name])
        if not hasattr(group, name):
            raise ParameterError(f"parameter {name!r} does not apply to a {type(group).__name__}")
        return getattr(group, name)


def _names(cls) -> list[str]:
    # the scalar (sweepable) fields: not names, choices or tables
    return [f.name for f in fields(cls) if f.name not in ("name", "planform", "chord_table")]


#: flat parameter name -> the Fish component that holds it
PARAMETER_NAMES: dict[str, str] = {
    **{n: "body" for n in _names(Body)},
    **{n: "fin" for n in _names(Fin)},
    **{n: "joint" for n in ("K_S", "K_D", "max_feathering")},
    **{n: "fluid" for n in _names(Fluid)},
}

#: Joint depths of the paper's FLX980 joints [m], section 2
JF_DEPTHS = {"JF1": 0.5e-3, "JF2": 1.0e-3, "JF3": 1.5e-3}


def _flx_joint(name: str) -> FeatheringJoint:
    # JF1–JF3: eq 33 with FLX980's E and kappa (themselves from JF1), DESIGN §3 item 13
    K_S, K_D = flexure.joint_coefficients(flexure.FLX980, JF_DEPTHS[name])
    return FeatheringJoint(K_S=K_S, K_D=K_D, name=name)


JOINTS: dict[str, Joint] = {
    "JF1": _flx_joint("JF1"),
    "JF2": _flx_joint("JF2"),
    "JF3": _flx_joint("JF3"),
    # JF4 (DM9850, 0.5 mm) as printed in section 5; its kappa (3.56 s) is ten times JF1's and may
    # be a misprint of K_D = 6.4e-4 — shipped as printed (DESIGN §3 item 13).
    "JF4": FeatheringJoint(K_S=0.0018, K_D=0.0064, name="JF4"),
    "rigid": RigidJoint(),
}


def joint_preset(name: str) -> Joint:
    """A joint preset by name: ``JF1``..``JF4`` or ``rigid``."""
    try:
        return JOINTS[name]
    except KeyError:
        raise ParameterError(f"unknown joint {name!r}; valid choices: {', '.join(JOINTS)}") from None


def paper_fish(joint: str | Joint = "JF1") -> Fish:
    """The paper's robot (Table 1) with the given joint preset or joint object."""
    j = joint_preset(joint) if isinstance(joint, str) else joint
    return Fish(joint=j)
