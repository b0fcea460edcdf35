"""The paper's three experiments (sections 4.1, 4.4): anchored body, forward swimming, turning.

Each function takes the fish, the gait and the model options and returns a typed result with
the scalar metrics, the time series as an :class:`xarray.Dataset` and a ``plot()`` method.
These run on the reference path (:mod:`labriform.engine.reference`); for batches of designs use
:func:`labriform.evaluate`, the fast engine.

Ambient current (``Fluid.current_x, current_y``, DESIGN §7 item 5): every experiment accepts
one. Speeds are over ground, as in still water: ``V_mean`` is the displacement over ground
along the mean heading divided by the window's duration (so a current along the heading adds
to it); a forward result also reports ``water_speed_m_s``, the same measure of the
displacement relative to the water (ground displacement minus ``U`` times the duration); the
turning radius is the path length over ground per heading change. The efficiencies and the
Strouhal number use ``V_mean`` as in still water. Under the anchored flow (the default) the
fins do not see the current (only the body's hydrodynamic terms act on the velocity relative
to the water): :func:`current_caveat` says so, and the results' attributes record it with the
resolved ``body_lift`` reading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ._version import __version__
from . import designspace as dsp
from . import metrics as mt
from .engine.reference import ACCUMULATORS, ReferenceRun, simulate
from .model import Model
from .params import Fish, Gait, ModelOptions

__all__ = ["SwimResult", "TurnResult", "AnchoredResult", "forward", "turn", "anchored",
           "series_dataset", "terms_dataset", "current_caveat", "RUNNERS", "run"]

_A = {name: k for k, name in enumerate(ACCUMULATORS)}


def series_dataset(run: ReferenceRun, attrs: dict | None = None) -> xr.Dataset:
    """Time series of a reference run as a Dataset (SI units in each variable's attrs).

    A segmented fin (``fin_segments = N >= 1``, DESIGN §7 item 4) adds its bending angles
    ``theta_left`` / ``theta_right`` with dims ``("time", "segment")``, segment = 1..N."""
    y = run.y
    md = run.model
    spec = [("X", 0, "m", "world x position"), ("Y", 1, "m", "world y position"),
            ("psi", 2, "rad", "heading"), ("V_x", 3, "m/s", "surge velocity (body frame)"),
            ("V_y", 4, "m/s", "sway velocity (body frame)"), ("omega", 5, "rad/s", "yaw rate"),
            ("Lambda_left", md.lam_index(0), "rad", "left fin feathering angle"),
            ("Lambda_right", md.lam_index(1), "rad", "right fin feathering angle")]
    data = {name: ("time", y[:, i], {"units": u, "long_name": ln}) for name, i, u, ln in spec}
    coords = {"time": ("time", run.t, {"units": "s"})}
    N = md.options.fin_segments
    if N > 0:
        for side, name in ((0, "left"), (1, "right")):
            i = md.lam_index(side)
            data[f"theta_{name}"] = (("time", "segment"), y[:, i + 1:i + 1 + N],
                                     {"units": "rad", "long_name": f"{name} fin bending angles "
                                      "(hinge k relative to segment k-1)"})
        coords["segment"] = ("segment", np.arange(1, N + 1))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"labriform_version": __version__, **(attrs or {})})
    return ds


def terms_dataset(run: ReferenceRun) -> xr.Dataset:
    """The model's force and power terms at every sample of a run, recomputed from the states.

    Per fin (dimension ``fin`` = left, right): hydrodynamic force ``F_hp`` (x, y), the fin's
    inertial load ``-m_p a_c`` (x), the force transmitted to the body ``F_A1`` (x, y), its z
    moment on the body, the feathering moment ``m . M_hp``, the power delivered to the water,
    the servo power and the damper dissipation; for the body: drag + lift (x, y) and the yaw
    damping moment. Body frame, SI. A fin at rest on a stop (Lambda = 0, or the optional upper
    stop) is taken to be held there (at a lift-off instant the two readings coincide).
    """
    from dataclasses import replace

    from .joint import AT_LIMIT, AT_STOP, FREE
    from .model import terms

    lim = getattr(run.model.fish.joint, "max_feathering", None)

    def mode(lam: float, ldot: float) -> int:
        if ldot == 0.0 and lam == 0.0:
            return AT_STOP
        if ldot == 0.0 and lim is not None and lam == lim:
            return AT_LIMIT
        return FREE

    md = run.model
    lam_ix = [(md.lam_index(s), md.ldot_index(s)) for s in (0, 1)]
    n = run.t.size
    names = ("F_hp_x", "F_hp_y", "inertial_x", "F_A1_x", "F_A1_y", "fin_moment_z",
             "feather_moment", "water_power", "servo_power", "damper_power")
    fin = {k: np.zeros((n, 2)) for k in names}
    body = {k: np.zeros(n) for k in ("drag_x", "drag_y", "drag_moment")}
    for i in range(n):
        y = run.y[i]
        modes = tuple(mode(float(y[j]), float(y[k])) for j, k in lam_ix)
        tm = terms(float(run.t[i]), y, replace(run.model, modes=modes))
        for s, ft in enumerate(tm.fins):
            vals = (ft.loads.force[0], ft.loads.force[1], ft.inertial[0], ft.transmitted[0],
                    ft.transmitted[1], ft.moment, ft.loads.feather_moment,
                    ft.loads.water_power, ft.servo_power, ft.damper_power)
            for k, v in zip(names, vals):
                fin[k][i, s] = v
        body["drag_x"][i], body["drag_y"][i] = tm.drag
        body["drag_moment"][i] = tm.drag_moment
    units = {"F_hp_x": "N", "F_hp_y": "N", "inertial_x": "N", "F_A1_x": "N", "F_A1_y": "N",
             "fin_moment_z": "N m", "feather_moment": "N m", "water_power": "W",
             "servo_power": "W", "damper_power": "W", "drag_x": "N", "drag_y": "N",
             "drag_moment": "N m"}
    data = {k: (("time", "fin"), v, {"units": units[k]}) for k, v in fin.items()}
    data.update({k: ("time", v, {"units": units[k]}) for k, v in body.items()})
    return xr.Dataset(data, coords={"time": ("time", run.t, {"units": "s"}),
                                    "fin": ["left", "right"]})


def current_caveat(fish: Fish, options: ModelOptions) -> str | None:
    """The caveat of a run with an ambient current under the anchored flow, or None.

    Under ``flow="anchored"`` (the paper's assumption, DESIGN §3 item 12) the fins' element
    velocities ignore the water's motion, so the fins do not see the current: only the body's
    drag, lift and added-mass terms do (DESIGN §7 item 5).
    """
    if not fish.fluid.has_current or options.flow == "relative":
        return None
    return ("the fins do not see the ambient current under the anchored flow: only the body's "
            "drag, lift and added-mass terms act on the velocity relative to the water "
            "(option flow=relative makes the fins see it too)")


def _attrs(model: Model) -> dict:
    j = model.fish.joint
    o = model.options
    g = [g for g in model.gaits if g is not None][0]
    attrs = {"joint": getattr(j, "name", "custom"), "K_S": getattr(j, "K_S", 0.0),
             "K_D": getattr(j, "K_D", 0.0), "freq_hz": g.frequency,
             "amplitude_deg": math.degrees(g.amplitude), "pr": g.pr, "stopper": o.stopper,
             "aoa": o.aoa, "flow": o.flow, "body_moment": o.body_moment}
    fl = model.fish.fluid
    # the current [m/s, world frame] and the body_lift reading it ran with ("auto" resolved)
    attrs.update({"current_x": fl.current_x, "current_y": fl.current_y,
                  "body_lift": model.body_lift})
    caveat = current_caveat(model.fish, o)
    if caveat:
        attrs["caveat"] = caveat
    return attrs


def _max_feathering(run: ReferenceRun, t1: float, t2: float) -> float:
    """Largest Lambda of either fin in ``[t1, t2]`` [rad] (samples and exact local maxima)."""
    sel = (run.t >= t1 - 1e-12) & (run.t <= t2 + 1e-12)
    lam = [run.model.lam_index(0), run.model.lam_index(1)]
    vals = [float(np.max(run.y[sel][:, lam])) if sel.any() else 0.0]
    vals += [lam for (t, _, lam) in run.maxima if t1 <= t <= t2]
    # a fin still rising when the power stroke resets it peaks just before the reset
    vals += [j.lam_before for j in run.jumps if t1 < j.time <= t2]
    return max(0.0, max(vals))


class _Result:
    """What every experiment result does: metrics as a dict, xarray, force terms, a figure."""

    METRICS: tuple[str, ...] = ()
    _PLOT = ""

    def metrics(self) -> dict[str, float]:
        """The CLI's metrics of this experiment, as a dict (SI units, fractions)."""
        return {k: float(getattr(self, k)) for k in self.METRICS}

    def to_xarray(self) -> xr.Dataset:
        """The time series with the metrics as attributes."""
        ds = self.series.copy() if self.series is not None else xr.Dataset()
        ds.attrs.update(self.metrics())
        return ds

    def forces(self) -> xr.Dataset:
        """The physics broken into its terms at each sample (:func:`terms_dataset`)."""
        if self.run is None:
            raise ValueError("this result was computed with keep_series=False; rerun with "
                             "keep_series=True to get its force terms")
        return terms_dataset(self.run)

    def plot(self, fig=None):
        """A matplotlib Figure of the result (drawn by :mod:`labriform.plots`)."""
        from . import plots
        return getattr(plots, self._PLOT)(self, fig=fig)


@dataclass(frozen=True)
class SwimResult(_Result):
    """Forward swimming from rest (section 4.1, DESIGN §3 item 15). SI units, fractions.

    speed_m_s, speed_bl_s : V_mean over the window [m/s], [body lengths/s]
    strouhal : eq 38; efficiency : eqs 34–37; froude_efficiency, cost_of_transport [J/(kg m)]
    max_feathering_deg : largest feathering angle in the window [deg]
    mean_thrust_n : mean forward hydrodynamic force of both fins [N]
    fin_work_per_cycle_j : W_T of eq 37 [J]; window : (t1, t2) [s]
    water_speed_m_s : V_mean of the displacement relative to the water [m/s] (equal to
    speed_m_s without an ambient current; not one of the CLI's metrics)
    """

    speed_m_s: float
    speed_bl_s: float
    strouhal: float
    efficiency: float
    froude_efficiency: float
    cost_of_transport: float
    max_feathering_deg: float
    mean_thrust_n: float
    fin_work_per_cycle_j: float
    window: tuple[float, float]
    model: Model = field(repr=False)
    series: xr.Dataset | None = field(default=None, repr=False)
    run: ReferenceRun | None = field(default=None, repr=False)

    water_speed_m_s: float = math.nan

    METRICS = dsp.EXPERIMENTS["forward"].metrics

    _PLOT = "plot_swim"


@dataclass(frozen=True)
class TurnResult(_Result):
    """Turning with the left fin only (section 4.4, DESIGN §3 item 15).

    turning_radius_m [m], turning_period_s [s], yaw_rate [rad/s] (mean, signed; negative is a
    turn to the right), max_feathering_deg [deg], window (t1, t2) [s].
    """

    turning_radius_m: float
    turning_period_s: float
    yaw_rate: float
    max_feathering_deg: float
    window: tuple[float, float]
    model: Model = field(repr=False)
    series: xr.Dataset | None = field(default=None, repr=False)
    run: ReferenceRun | None = field(default=None, repr=False)

    METRICS = dsp.EXPERIMENTS["turn"].metrics

    _PLOT = "plot_turn"


@dataclass(frozen=True)
class AnchoredResult(_Result):
    """Anchored body (section 4.4, fig 9): the fins beat, the body is held.

    max_feathering_per_cycle_deg : (n_cycles,) largest Lambda in each cycle [deg]
    max_feathering_deg : its value in the last cycle [deg]
    mean_thrust_n : mean forward hydrodynamic force of both fins over the last cycle [N]
    max_tip_deflection_m : the tip's largest bending deflection over the last cycle [m]: the
        largest distance of the bent fin tip (s = S, mid-chord) from where the rigid fin's tip
        would be at the same (gamma, Lambda), along the fin normal ``n``, of either fin
        (:func:`labriform.fin.tip_deflection`; 0 for a rigid fin, N = 0)
    """

    max_feathering_per_cycle_deg: np.ndarray
    max_feathering_deg: float
    mean_thrust_n: float
    model: Model = field(repr=False)
    series: xr.Dataset | None = field(default=None, repr=False)
    run: ReferenceRun | None = field(default=None, repr=False)
    max_tip_deflection_m: float = 0.0

    METRICS = dsp.EXPERIMENTS["anchored"].metrics

    _PLOT = "plot_anchored"

    def metrics(self) -> dict[str, float]:
        """The CLI's metrics, plus ``max_tip_deflection_m`` for a segmented fin."""
        out = super().metrics()
        if self.model.options.fin_segments > 0:
            out["max_tip_deflection_m"] = float(self.max_tip_deflection_m)
        return out


def _run(model: Model, t2: float, t1: float, **kw) -> ReferenceRun:
    return simulate(model, t2, sample_times=np.array([t1, t2]), **kw)


def forward(fish: Fish, gait: Gait, options: ModelOptions | None = None, *,
            settle: float = mt.SETTLE_TIME, n_cycles: int = mt.N_CYCLES,
            keep_series: bool = True, **solver) -> SwimResult:
    """Forward swimming from rest with both fins on the same gait (section 4.1).

    Returns V_mean over ``n_cycles`` after ``ceil(settle / T0) T0`` (DESIGN §3 item 15), the
    Strouhal number (eq 38), the mechanical efficiency (eqs 34–37), the Froude-type efficiency,
    the cost of transport and the largest feathering angle in the window. ``solver`` keywords
    go to :func:`labriform.engine.reference.simulate`.
    """
    options = options or ModelOptions()
    model = Model(fish, (gait, gait), options)
    T0 = gait.period
    t1, t2 = mt.measurement_window(T0, settle, n_cycles)
    run = _run(model, t2, t1, **solver)
    i1, i2 = run.at(t1), run.at(t2)
    dur = t2 - t1
    d = run.acc[i2] - run.acc[i1]
    psi_mean = d[_A["heading_integral"]] / dur
    dX, dY = run.y[i2, 0] - run.y[i1, 0], run.y[i2, 1] - run.y[i1, 1]
    V = mt.mean_speed(dX, dY, psi_mean, dur)
    fl = fish.fluid
    Vw = (mt.mean_speed(dX - fl.current_x * dur, dY - fl.current_y * dur, psi_mean, dur)
          if fl.has_current else V)
    W_T = d[_A["fin_positive_work"]] / n_cycles
    b, fl = fish.body, fish.fluid
    thrust = d[_A["thrust_impulse"]] / dur
    P = W_T / T0
    return SwimResult(
        speed_m_s=V, speed_bl_s=V / b.length,
        strouhal=mt.strouhal(gait.frequency, gait.amplitude, fish.fin.S, V),
        efficiency=mt.mechanical_efficiency(V, W_T, fl.rho, b.S_A, b.C_D, T0),
        froude_efficiency=mt.froude_efficiency(thrust, V, P),
        cost_of_transport=mt.cost_of_transport(P, b.mass, V),
        max_feathering_deg=math.degrees(_max_feathering(run, t1, t2)),
        mean_thrust_n=thrust, fin_work_per_cycle_j=W_T, window=(t1, t2), model=model,
        series=series_dataset(run, _attrs(model)) if keep_series else None,
        run=run if keep_series else None, water_speed_m_s=Vw)


def turn(fish: Fish, gait: Gait, options: ModelOptions | None = None, *,
         settle: float = mt.SETTLE_TIME, n_cycles: int = mt.N_CYCLES, side: str = "left",
         keep_series: bool = True, **solver) -> TurnResult:
    """Turning with one fin beating and the other resting at 90 deg on its stopper (section 4.2).

    ``side="left"`` (the paper's) turns the fish to the right; ``"right"`` is its mirror image.
    Radius = arc length / heading change and period = 2 pi / mean yaw rate over the window.
    """
    options = options or ModelOptions()
    if side not in ("left", "right"):
        raise ValueError(f"side = {side!r} is invalid: valid choices are left, right")
    gaits = (gait, None) if side == "left" else (None, gait)
    model = Model(fish, gaits, options)
    t1, t2 = mt.measurement_window(gait.period, settle, n_cycles)
    run = _run(model, t2, t1, **solver)
    i1, i2 = run.at(t1), run.at(t2)
    dpsi = float(run.y[i2, 2] - run.y[i1, 2])
    arc = float(run.acc[i2, _A["arc_length"]] - run.acc[i1, _A["arc_length"]])
    dur = t2 - t1
    return TurnResult(
        turning_radius_m=mt.turning_radius(arc, dpsi),
        turning_period_s=mt.turning_period(dpsi, dur), yaw_rate=dpsi / dur,
        max_feathering_deg=math.degrees(_max_feathering(run, t1, t2)), window=(t1, t2),
        model=model, series=series_dataset(run, _attrs(model)) if keep_series else None,
        run=run if keep_series else None)


def anchored(fish: Fish, gait: Gait, options: ModelOptions | None = None, *,
             n_cycles: int = 5, keep_series: bool = True, **solver) -> AnchoredResult:
    """Anchored body (section 4.4): both fins beat on ``gait``, the body is held still.

    Reports the largest feathering angle of each cycle (fig 9) and the mean forward force.
    Cycle k runs from the k-th recovery start, ``k T0 + T_p / 2``, so it holds one whole
    recovery stroke (the fin feathers only then with the reset stopper).
    """
    options = options or ModelOptions()
    model = Model(fish, (gait, gait), options, hold_body=True)
    T0 = gait.period
    starts = np.arange(n_cycles + 1) * T0 + 0.5 * gait.T_p
    t_end = float(starts[-1])
    run = simulate(model, t_end, sample_times=starts, **solver)
    per = np.array([math.degrees(_max_feathering(run, a, b)) for a, b in zip(starts[:-1], starts[1:])])
    i1, i2 = run.at(starts[-2]), run.at(starts[-1])
    thrust = (run.acc[i2, _A["thrust_impulse"]] - run.acc[i1, _A["thrust_impulse"]]) / T0
    return AnchoredResult(per, float(per[-1]), float(thrust), model,
                          series_dataset(run, _attrs(model)) if keep_series else None,
                          run if keep_series else None,
                          max_tip_deflection_m=_max_tip_deflection(run, starts[-2], starts[-1]))


def _max_tip_deflection(run: ReferenceRun, t1: float, t2: float) -> float:
    """Largest |tip bending deflection| of either fin in ``[t1, t2]`` [m] (samples and the
    per-segment maxima located on the dense output); 0 for a rigid fin."""
    md = run.model
    N = md.options.fin_segments
    if N == 0:
        return 0.0
    from .fin import tip_deflection
    g = md.fin_geometry
    sel = (run.t >= t1 - 1e-12) & (run.t <= t2 + 1e-12)
    vals = [0.0]
    for side in (0, 1):
        i = md.lam_index(side)
        vals += [abs(tip_deflection(g, y[i + 1:i + 1 + N])) for y in run.y[sel]]
    # a segment's maximum counts if it lies in the window (segments end at the window's ends)
    vals += [d for (t, _, d) in run.tip_maxima if t1 - 1e-12 <= t <= t2 + 1e-12]
    return float(max(vals))


#: the reference path's function for each experiment of :data:`labriform.designspace.EXPERIMENTS`
RUNNERS = {"forward": forward, "turn": turn, "anchored": anchored}


def run(name: str, fish: Fish, gait: Gait, options: ModelOptions | None = None, **kw):
    """Run the experiment called ``name`` (or an alias, e.g. ``swim``) on the reference path."""
    return RUNNERS[dsp.experiment(name).name](fish, gait, options, **kw)

