"""Replay a command timeline on one fish, on either engine (tests, benchmarks, examples).

A timeline is a list of :class:`Command` (or plain tuples ``(t, fin, frequency, amplitude, pr,
rest)``): at time ``t`` [s] fin ``fin`` (0 left, 1 right, ``None`` or ``"both"`` both) is told
``frequency`` [Hz], ``amplitude`` [rad], ``pr`` [1], ``rest`` (bool); as
:meth:`labriform.control.Simulation.command`, it takes effect at the fin's next stroke reversal.
:func:`replay` advances one fish from a reset through the timeline and samples its state at
every command time, every ``sample_period`` and at ``t_end``; the same timeline runs on both
engines, so the fast kernel can be held to the reference path (must show 2 of issue 11).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import Fish, ModelOptions, ParameterError
from .sim import Simulation

__all__ = ["Command", "Trajectory", "replay"]


@dataclass(frozen=True)
class Command:
    """One timeline entry (module notes): time [s], fin (0, 1 or None for both), frequency
    [Hz], amplitude [rad], P/R [1], rest."""

    t: float
    fin: int | None
    frequency: float
    amplitude: float
    pr: float = 1.0
    rest: bool = False


@dataclass(frozen=True)
class Trajectory:
    """A replayed fish, sampled: ``times (m,)`` [s], ``pose (m, 3)`` [m, m, rad], ``velocity
    (m, 3)`` [m/s, m/s, rad/s], ``feathering (m, 2)``, ``gamma (m, 2)`` [rad], ``servo_work
    (m, 2)`` [J] (cumulative), ``lengthened (2,)`` half-strokes lengthened by the rate limit,
    ``extra_time (2,)`` [s] they added."""

    times: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    feathering: np.ndarray
    gamma: np.ndarray
    servo_work: np.ndarray
    lengthened: np.ndarray
    extra_time: np.ndarray


def _entry(e) -> Command:
    if isinstance(e, Command):
        return e
    try:
        t, fin, f, a, pr, rest = e
    except (TypeError, ValueError):
        raise ParameterError(f"timeline entry {e!r} is invalid: must be (t, fin, frequency, "
                             "amplitude, pr, rest)") from None
    return Command(float(t), None if fin in (None, "both") else fin, f, a, pr, bool(rest))


def replay(fish: Fish | None, options: ModelOptions | None, timeline, t_end: float, *,
           engine: str = "fast", sample_period: float = 0.5) -> Trajectory:
    """Run ``timeline`` on one fish from a reset to ``t_end`` [s] (module notes)."""
    cmds = sorted((_entry(e) for e in timeline), key=lambda c: c.t)
    if not (math.isfinite(t_end) and t_end > 0):
        raise ParameterError(f"t_end = {t_end!r} is invalid: must be a finite number > 0 (s)")
    for c in cmds:
        if not (math.isfinite(c.t) and 0.0 <= c.t <= t_end):
            raise ParameterError(f"timeline time t = {c.t!r} is invalid: must be in [0, "
                                 f"{t_end:g}] s")
    sim = Simulation(fish, 1, options, engine=engine, control_period=sample_period)
    k = max(1, round(t_end / sample_period))
    grid = np.linspace(0.0, t_end, k + 1)
    stops = np.union1d(grid, [c.t for c in cmds])
    rows = {name: [] for name in ("pose", "velocity", "feathering", "gamma", "servo_work")}

    def sample():
        rows["pose"].append(sim.pose[0])
        rows["velocity"].append(sim.velocity[0])
        rows["feathering"].append(sim.feathering[0])
        rows["gamma"].append(sim.gamma[0])
        rows["servo_work"].append(sim.servo_work[0])

    j = 0
    t = 0.0
    nlen = np.zeros(2, dtype=np.int64)
    xt = np.zeros(2)
    for ts in stops:
        if ts > t:
            info = sim.advance(ts - t)
            nlen += info.lengthened[0]
            xt += info.extra_time[0]
            t = ts
        sample()
        while j < len(cmds) and cmds[j].t <= t:
            c = cmds[j]
            sim.command(c.frequency, c.amplitude, c.pr, c.rest, fins=c.fin)
            j += 1
    return Trajectory(stops, *(np.array(rows[n]) for n in ("pose", "velocity", "feathering",
                                                            "gamma", "servo_work")),
                      nlen, xt)
