"""What a design problem is made of: variables, objectives, constraints (DESIGN §7 item 7).

Text forms (the CLI's; the Python API takes the same strings or the dataclasses):

* a variable ``NAME=LO:HI[:log]`` -- any flat parameter (SI units: ``K_S`` N m/rad, ``C_D``,
  ``S`` m, ``max_feathering`` rad, ...), the gait (``freq`` Hz, ``amplitude`` deg, ``pr``), the
  joint's flexure through eq 33 (``depth_mm``, ``width_mm``, ``thickness_mm`` in mm, ``kappa``
  in s), or the categorical ``material=FLX980,DM9850``;
* an objective ``max:METRIC`` or ``min:METRIC`` (a metric of the experiment, in the unit its
  name says), optionally ``@q05`` (a quantile in percent, 1..99) or ``@mean`` over the
  parameter uncertainty of an identification;
* a constraint ``METRIC<=V`` or ``METRIC>=V`` (``V`` in the metric's unit).

Every range is checked against the bounds table (:data:`labriform.designspace.BOUNDS`), so a
variable can never send the engine outside what it resolves; the messages name the field as
the user wrote it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from .. import flexure
from ..designspace import EXPERIMENTS, GAIT_NAMES, UNITS, Bound, bound, canonical_name
from ..params import PARAMETER_NAMES, ParameterError

__all__ = [
    "FLEXURE_BOUNDS",
    "MAX_CONSTRAINTS",
    "MAX_OBJECTIVES",
    "MAX_VARIABLES",
    "Constraint",
    "Objective",
    "Variable",
    "metric_unit",
    "parse_constraint",
    "parse_objective",
    "parse_variable",
]

#: a problem has at most this many variables / objectives / constraints (a typo guard)
MAX_VARIABLES, MAX_OBJECTIVES, MAX_CONSTRAINTS = 32, 4, 32

#: the flexure's variables (eq 33), in the unit the name says. Depth 0.05-50 mm and width
#: 0.5-50 mm: what a multi-material printer makes of a fin this size; thickness 0.1-10 mm; kappa
#: (K_D / K_S) from 1e-4 s to 10 s (FLX980: 0.354 s, DM9850 as printed: 3.56 s).
FLEXURE_BOUNDS: dict[str, Bound] = {b.name: b for b in (
    Bound("depth_mm", 0.05, 50.0, "mm", "[joint]", si_scale=1e-3),
    Bound("width_mm", 0.5, 50.0, "mm", "[joint]", si_scale=1e-3),
    Bound("thickness_mm", 0.1, 10.0, "mm", "[joint]", si_scale=1e-3),
    Bound("kappa", 1e-4, 10.0, "s", "[joint]"),
)}

_OBJ = re.compile(r"^(max|min):([A-Za-z_][A-Za-z0-9_]*)(?:@(mean|q\d{1,2}(?:\.\d+)?))?$")
_CON = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=)\s*(\S+)$")


@dataclass(frozen=True)
class Variable:
    """One design variable: a real interval ``[lo, hi]`` (``log``: sampled in log) in the unit
    its name gives it, or a categorical one (``choices``)."""

    name: str
    lo: float = math.nan
    hi: float = math.nan
    log: bool = False
    choices: tuple[str, ...] = ()

    @property
    def categorical(self) -> bool:
        return bool(self.choices)

    @property
    def unit(self) -> str:
        if self.categorical:
            return ""
        if self.name in FLEXURE_BOUNDS:
            return FLEXURE_BOUNDS[self.name].unit
        return bound(self.name).unit

    def text(self) -> str:
        if self.categorical:
            return f"{self.name}={','.join(self.choices)}"
        return f"{self.name}={self.lo:g}:{self.hi:g}{':log' if self.log else ''}"


@dataclass(frozen=True)
class Objective:
    """``sense`` ("max" or "min") of ``metric``; ``statistic`` is ``""`` (the design's own
    value), ``"mean"`` or ``"qNN"`` (a quantile over the parameter uncertainty)."""

    sense: str
    metric: str
    statistic: str = ""

    @property
    def name(self) -> str:
        """The column name of the objective (``speed_m_s``, ``speed_m_s@q05``)."""
        return self.metric + (f"@{self.statistic}" if self.statistic else "")

    @property
    def quantile(self) -> float | None:
        """The quantile as a fraction (``q05`` -> 0.05), None for the design's value or mean."""
        return float(self.statistic[1:]) / 100.0 if self.statistic.startswith("q") else None

    @property
    def sign(self) -> float:
        """+1 for a minimised objective, -1 for a maximised one (pymoo minimises)."""
        return 1.0 if self.sense == "min" else -1.0

    def text(self) -> str:
        return f"{self.sense}:{self.name}"


@dataclass(frozen=True)
class Constraint:
    """``metric <= value`` (``op`` "<=") or ``metric >= value``, in the metric's unit."""

    metric: str
    op: str
    value: float

    def violation(self, x):
        """How far ``x`` is on the wrong side (0 where it holds), relative to ``max(|value|,
        1e-12)`` so that constraints of different units weigh alike; NaN is a violation of 1."""
        import numpy as np
        x = np.asarray(x, dtype=float)
        scale = max(abs(self.value), 1e-12)
        d = (x - self.value) if self.op == "<=" else (self.value - x)
        with np.errstate(invalid="ignore"):
            v = np.where(np.isnan(d), 1.0, np.maximum(d / scale, 0.0))
        return v

    def text(self) -> str:
        return f"{self.metric}{self.op}{self.value:g}"


def _metric(name: str, experiment: str, where: str) -> str:
    """``name`` if it is a metric of ``experiment``; else a one-line error naming the valid
    ones."""
    metrics = EXPERIMENTS[experiment].metrics
    if name not in metrics:
        raise ParameterError(f"{where}: unknown metric {name!r} of the {experiment} "
                             f"experiment; valid metrics: {', '.join(metrics)}")
    return name


def _number(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(f"{where} is invalid: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ParameterError(f"{where} is invalid: {text!r} is not a finite number")
    return v


def _variable_bound(name: str, where: str) -> Bound:
    if name in FLEXURE_BOUNDS:
        return FLEXURE_BOUNDS[name]
    try:
        c = canonical_name(name)
    except ParameterError:
        c = None
    if c is None or (c not in PARAMETER_NAMES and c not in GAIT_NAMES.values()):
        valid = sorted(set(PARAMETER_NAMES) | set(GAIT_NAMES.values()) | set(FLEXURE_BOUNDS)
                       | {"material"})
        raise ParameterError(f"{where}: unknown variable {name!r}; valid names: "
                             f"{', '.join(valid)}")
    return bound(c)


def parse_variable(spec: str | Variable, *, source: str = "--var") -> Variable:
    """A :class:`Variable` from ``NAME=LO:HI[:log]`` or ``material=A,B`` (checked)."""
    if isinstance(spec, Variable):
        spec = spec.text()
    where = f"{source} {spec!r}"
    form = "expected NAME=LO:HI[:log] (LO < HI) or material=FLX980,DM9850"
    if not isinstance(spec, str) or "=" not in spec:
        raise ParameterError(f"{where} is invalid: {form}")
    name, _, rest = (s.strip() for s in spec.partition("="))
    if name == "material":
        choices = tuple(c.strip() for c in rest.split(","))
        bad = [c for c in choices if c not in flexure.MATERIALS]
        if bad or not choices:
            raise ParameterError(f"{where} is invalid: unknown material {bad[0] if bad else ''!r};"
                                 f" valid choices: {', '.join(flexure.MATERIALS)}")
        if len(set(choices)) != len(choices):
            raise ParameterError(f"{where} is invalid: a material is listed twice")
        return Variable("material", choices=choices)
    b = _variable_bound(name, where)
    parts = rest.split(":")
    log = False
    if len(parts) == 3 and parts[2].strip() == "log":
        log, parts = True, parts[:2]
    if len(parts) != 2:
        raise ParameterError(f"{where} is invalid: {form}")
    lo, hi = (_number(p.strip(), where) for p in parts)
    if not lo < hi:
        raise ParameterError(f"{where} is invalid: LO = {lo:g} must be below HI = {hi:g}")
    if log and lo <= 0:
        raise ParameterError(f"{where} is invalid: a log range needs LO > 0 (got {lo:g})")
    if b.integer:
        raise ParameterError(f"{where} is invalid: {name} is a count, not a design variable")
    for v in (lo, hi):
        if not b.mask(v):
            raise ParameterError(f"{where} is invalid: {name} = {v:g} must be "
                                 f"{b.range_text()}")
    return Variable(name if name in FLEXURE_BOUNDS else canonical_name(name), lo, hi, log)


def parse_objective(spec: str | Objective, experiment: str, *,
                    source: str = "--objective") -> Objective:
    """An :class:`Objective` from ``max:METRIC[@q05|@mean]`` (a metric of ``experiment``)."""
    if isinstance(spec, Objective):
        spec = spec.text()
    where = f"{source} {spec!r}"
    m = _OBJ.match(spec.strip()) if isinstance(spec, str) else None
    if m is None:
        raise ParameterError(f"{where} is invalid: expected max:METRIC or min:METRIC, "
                             "optionally @qNN (a quantile in percent) or @mean")
    sense, metric, stat = m.group(1), _metric(m.group(2), experiment, where), m.group(3) or ""
    if stat.startswith("q") and not 1.0 <= float(stat[1:]) <= 99.0:
        raise ParameterError(f"{where} is invalid: the quantile must be in [1, 99] percent")
    return Objective(sense, metric, stat)


def parse_constraint(spec: str | Constraint, experiment: str, *,
                     source: str = "--constraint") -> Constraint:
    """A :class:`Constraint` from ``METRIC<=V`` or ``METRIC>=V``."""
    if isinstance(spec, Constraint):
        spec = spec.text()
    where = f"{source} {spec!r}"
    m = _CON.match(spec.strip()) if isinstance(spec, str) else None
    if m is None:
        raise ParameterError(f"{where} is invalid: expected METRIC<=VALUE or METRIC>=VALUE "
                             "(e.g. \"max_feathering_deg<=45\")")
    metric, op = _metric(m.group(1), experiment, where), m.group(2)
    return Constraint(metric, op, _number(m.group(3), where))


def metric_unit(name: str) -> str:
    """Unit of a metric or objective column (``speed_m_s@q05`` -> ``m/s``)."""
    return UNITS.get(name.split("@")[0], "")

