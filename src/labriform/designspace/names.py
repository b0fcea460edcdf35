"""Names: the experiment registry and its metrics, gait names, units, the per-design status."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..params import PARAMETER_NAMES, ParameterError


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
         "max_tip_deflection_m": "m",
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
