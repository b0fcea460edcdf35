"""Reference path: the assembled ``rhs`` integrated by ``scipy.integrate.solve_ivp``.

Slow, simple, trusted (DESIGN §4). The integration is split into smooth segments at every
stroke change (scheduled) and every stopper contact or lift-off (located by solve_ivp events).
At each segment end the discrete logic of DESIGN §3 items 6–7 is applied:

* ``reset`` stopper, start of a power stroke: Lambda, Lambda_dot -> 0, the fin is held until
  the recovery starts; the spring and feathering kinetic energy are removed;
* a free fin reaching Lambda = 0 (or the optional upper stop) moving toward it: perfectly
  inelastic impact, Lambda_dot -> 0; the fin stays on the stop while the net moment pushes it
  on (:func:`labriform.joint.held`) and lifts off when that moment changes sign;
* every jump of the fin centre's velocity ``v_c`` gives the body the impulse ``-m_p * jump``
  (item 7), so the fin's inertial load has zero mean over a cycle.

Alongside the state, the integrator carries the running integrals that the metrics and energy
audits need (fin power, damper dissipation, body drag work, ...), so that they are exact to the
integration tolerance rather than sampled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

from ..joint import AT_LIMIT, AT_STOP, FREE, HOLD_TOL, held, impact_energy, joint_energy
from ..kinematics import fin_point_kinematics, in_power_stroke, servo_angle, stroke_boundaries
from ..model import (N_STATE, Model, derivative, fin_centre_velocity, initial_state,
                     moment_at_stop, terms)

__all__ = ["ACCUMULATORS", "Jump", "ReferenceRun", "simulate"]

#: running integrals carried with the state (all in J, or N s, m, rad s as stated)
ACCUMULATORS = (
    "fin_positive_work",  # J   — int sum_fins max(0, P_water) dt (eq 37, item 11)
    "servo_work",         # J   — int sum_fins gamma_dot tau_servo dt
    "water_work",         # J   — int sum_fins P_water dt
    "damper_work",        # J   — int sum_fins K_D Lambda_dot^2 dt
    "fin_body_work",      # J   — int (F_A1 . V + M_h omega) dt, work of the fin loads on the body
    "drag_dissipation",   # J   — int -(f_drag . V + M_D omega) dt >= 0
    "thrust_impulse",     # N s — int sum_fins F_hp,x dt (hydrodynamic thrust, body frame)
    "arc_length",         # m   — int |V| dt
    "coriolis_work",      # J   — int (m_y - m_x) V_x V_y omega dt (exchange term of eqs 23-24)
    "heading_integral",   # rad s — int psi dt
)
NA = len(ACCUMULATORS)
_LAM = (6, 8)


@dataclass(frozen=True)
class Jump:
    """A velocity jump of one fin: a reset, an impact on the stopper or on the upper stop.

    time [s]; side 0 = left, 1 = right; kind ``"reset" | "impact" | "limit"``;
    impulse ``(J_x, J_y, M_z)`` on the body [N s, N s, N m s]; energy_removed from the joint [J];
    body_work: work of the impulse on the body [J]; lam_before: Lambda just before [rad].
    """

    time: float
    side: int
    kind: str
    impulse: tuple[float, float, float]
    energy_removed: float
    body_work: float
    lam_before: float = 0.0


@dataclass
class ReferenceRun:
    """Samples of one reference integration.

    t : (n,) sample times [s]; y : (n, 10) states; acc : (n, NA) running integrals
    (:data:`ACCUMULATORS`); jumps : list of :class:`Jump`; maxima : list of
    ``(time, side, Lambda)`` local maxima of the feathering angle; nfev : rhs evaluations.
    """

    model: Model
    t: np.ndarray
    y: np.ndarray
    acc: np.ndarray
    jumps: list[Jump] = field(default_factory=list)
    maxima: list[tuple[float, int, float]] = field(default_factory=list)
    nfev: int = 0

    def at(self, time: float) -> int:
        """Index of the sample at ``time`` (which must be a sample time)."""
        i = int(np.argmin(np.abs(self.t - time)))
        if abs(self.t[i] - time) > 1e-9 * max(1.0, abs(time)):
            raise ValueError(f"{time} s is not a sample time of this run")
        return i

    def jump_sum(self, t0: float, t1: float, attr: str) -> float:
        """Sum of a jump attribute over jumps with ``t0 < time <= t1``."""
        return float(sum(getattr(j, attr) for j in self.jumps if t0 < j.time <= t1))


def _augmented(t, ya, p: Model):
    y = ya[:N_STATE]
    tm = terms(t, y, p)
    d = np.empty(N_STATE + NA)
    d[:N_STATE] = derivative(t, y, p, tm)
    f0, f1 = tm.fins
    Vx, Vy, om = y[3], y[4], y[5]
    body = p.fish.body
    d[N_STATE + 0] = max(0.0, f0.loads.water_power) + max(0.0, f1.loads.water_power)
    d[N_STATE + 1] = f0.loads.servo_power + f1.loads.servo_power
    d[N_STATE + 2] = f0.loads.water_power + f1.loads.water_power
    d[N_STATE + 3] = f0.damper_power + f1.damper_power
    d[N_STATE + 4] = ((f0.transmitted[0] + f1.transmitted[0]) * Vx
                      + (f0.transmitted[1] + f1.transmitted[1]) * Vy
                      + (f0.moment + f1.moment) * om)
    d[N_STATE + 5] = -(tm.drag[0] * Vx + tm.drag[1] * Vy + tm.drag_moment * om)
    d[N_STATE + 6] = f0.loads.force[0] + f1.loads.force[0]
    d[N_STATE + 7] = math.hypot(Vx, Vy)
    d[N_STATE + 8] = (body.m_y - body.m_x) * Vx * Vy * om
    d[N_STATE + 9] = y[2]
    return d


def _forced(p: Model, side: int, t: float) -> bool:
    """A fin forced onto its stopper: reset stopper during the power stroke."""
    return p.options.stopper == "reset" and in_power_stroke(t, p.gaits[side])


def _impulse(p: Model, t: float, side: int, before: tuple[float, float],
             after: tuple[float, float]) -> tuple[float, float, float]:
    """Impulse ``-m_p * (v_c+ - v_c-)`` on the body and its z moment (DESIGN §3 item 7).

    With ``body_moment="full"`` the lever arm is the fin centre's position after the jump (at a
    reset the fin's position jumps too; the paper is silent, and the ``"paper"`` reading's lever
    ``c_p j`` does not depend on it).
    """
    fin = p.fish.fin
    dv = (fin_centre_velocity(t, *after, p, side) - fin_centre_velocity(t, *before, p, side))
    J = -fin.m_p * dv
    sgn = 1.0 if side == 0 else -1.0
    c_p = p.fish.body.c_p
    if p.options.body_moment == "paper":
        Mz = -sgn * c_p * J[0]  # k . (+-c_p j x J)
    else:
        gamma, gdot, _ = servo_angle(t, p.gaits[side])
        r, _, _ = fin_point_kinematics(0.5 * fin.S, 0.5 * fin.C, gamma, gdot, *after, fin.l1)
        rx, ry = r[0], sgn * (c_p + r[1])
        Mz = rx * J[1] - ry * J[0]
    return float(J[0]), float(J[1]), float(Mz)


def _apply_impulse(p: Model, y: np.ndarray, J: tuple[float, float, float]) -> float:
    """Apply an impulse to the body velocities in place; return its work on the body [J]."""
    if p.hold_body:
        return 0.0
    b = p.fish.body
    V0 = y[3:6].copy()
    y[3] += J[0] / b.m_x
    y[4] += J[1] / b.m_y
    y[5] += J[2] / b.J_z
    return float(J[0] * 0.5 * (V0[0] + y[3]) + J[1] * 0.5 * (V0[1] + y[4])
                 + J[2] * 0.5 * (V0[2] + y[5]))


def _auto_method(p: Model) -> str:
    j = p.fish.joint
    if p.flexible and (j.K_D / p.fish.fin.I_p > 300.0
                       or math.sqrt(j.K_S / p.fish.fin.I_p) > 300.0):
        return "Radau"
    return "DOP853"


def simulate(model: Model, t_end: float, *, samples_per_second: float = 200.0,
             sample_times: np.ndarray | None = None, rtol: float = 1e-8, atol: float = 1e-11,
             method: str = "auto", y0: np.ndarray | None = None) -> ReferenceRun:
    """Integrate ``model`` from rest (or ``y0``) to ``t_end`` [s] with solve_ivp and events.

    Parameters
    ----------
    model : Model
        Fish, gaits and options; its ``modes`` are ignored: the fins start on their stoppers
        (DESIGN §2), or free where ``y0`` gives them a feathering angle or rate.
    t_end : float
        End time [s].
    samples_per_second : float
        Density of the uniform output grid (the integration itself is adaptive).
    sample_times : array, optional
        Extra times that must be samples (e.g. the metric window's ends).
    rtol, atol : float
        solve_ivp tolerances (``atol`` scaled per component: angles and velocities as given,
        the running integrals 100 times finer).
    method : str
        ``"auto"`` (DOP853, or Radau for stiff joints such as JF4), or any solve_ivp method.

    Returns
    -------
    ReferenceRun
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r} is invalid: must be a finite number > 0 (s)")
    if method == "auto":
        method = _auto_method(model)
    n = max(2, int(math.ceil(t_end * samples_per_second)) + 1)
    grid = np.linspace(0.0, t_end, n)
    if sample_times is not None:
        grid = np.union1d(grid, np.asarray(sample_times, dtype=float))
    grid = grid[(grid >= 0) & (grid <= t_end)]
    ya = np.zeros(N_STATE + NA)
    ya[:N_STATE] = initial_state() if y0 is None else np.asarray(y0, dtype=float)
    atol_v = np.full(N_STATE + NA, atol)
    atol_v[N_STATE:] = atol * 1e-2
    # fins start on their stoppers (DESIGN §2) unless y0 puts them off it
    modes = [FREE if model.flexible and (ya[i] > 0.0 or ya[i + 1] != 0.0) else AT_STOP
             for i in _LAM]
    flexible = model.flexible
    lim = model.fish.joint.max_feathering if flexible else None
    periods = [g.period for g in model.gaits if g is not None]
    max_step = min(periods) / 40.0 if periods else t_end / 40.0

    # scheduled stroke changes of both fins
    sched = sorted({round(tb, 12) for g in model.gaits
                    for tb, _ in stroke_boundaries(g, 0.0, t_end)} | {t_end})
    out_t, out_y, out_acc = [], [], []
    run = ReferenceRun(model, np.empty(0), np.empty((0, N_STATE)), np.empty((0, NA)))
    t = 0.0
    gi = 0  # next grid index to fill
    guard = 0
    while t < t_end - 1e-14:
        guard += 1
        if guard > 200000:
            raise RuntimeError("reference integrator made no progress (event chattering)")
        p = replace(model, modes=tuple(modes))
        t_next = next((ts for ts in sched if ts > t + 1e-13), t_end)
        events, kinds = [], []
        if flexible:
            for side in (0, 1):
                i = _LAM[side]
                if modes[side] == FREE:
                    ev = (lambda tt, yy, _p, i=i: yy[i])
                    ev.terminal, ev.direction = True, -1.0
                    events.append(ev)
                    kinds.append(("impact", side))
                    if lim is not None:
                        ev = (lambda tt, yy, _p, i=i: yy[i] - lim)
                        ev.terminal, ev.direction = True, 1.0
                        events.append(ev)
                        kinds.append(("limit", side))
                    ev = (lambda tt, yy, _p, i=i: yy[i + 1])
                    ev.terminal, ev.direction = False, -1.0
                    events.append(ev)
                    kinds.append(("max", side))
                elif not _forced(p, side, 0.5 * (t + t_next)):
                    mode = modes[side]
                    off = HOLD_TOL if mode == AT_STOP else -HOLD_TOL
                    ev = (lambda tt, yy, _p, side=side, mode=mode, off=off:
                          moment_at_stop(tt, yy[:N_STATE], _p, side, mode) - off)
                    ev.terminal = True
                    ev.direction = 1.0 if mode == AT_STOP else -1.0
                    events.append(ev)
                    kinds.append(("liftoff", side))
        sol = solve_ivp(_augmented, (t, t_next), ya, method=method, args=(p,), rtol=rtol,
                        atol=atol_v, events=events or None, dense_output=True, max_step=max_step)
        if sol.status < 0:
            raise RuntimeError(f"solve_ivp failed at t = {t:.6g} s: {sol.message}")
        run.nfev += sol.nfev
        t_stop = float(sol.t[-1])
        hit = None
        if events:
            for k, te in enumerate(sol.t_events):
                kind, side = kinds[k]
                if kind == "max":
                    for tt, yy in zip(te, sol.y_events[k]):
                        run.maxima.append((float(tt), side, float(yy[_LAM[side]])))
                elif len(te) and sol.status == 1 and abs(te[-1] - t_stop) < 1e-12 * max(1, t_stop):
                    hit = (kind, side)
        # samples inside this segment (right-continuous at jumps)
        j0 = gi
        while gi < len(grid) and grid[gi] < t_stop - 1e-13:
            gi += 1
        if gi > j0:
            vals = sol.sol(grid[j0:gi])
            out_t.append(grid[j0:gi])
            out_y.append(vals[:N_STATE].T)
            out_acc.append(vals[N_STATE:].T)
        ya = sol.y[:, -1].copy()
        t = t_stop
        y = ya[:N_STATE]
        p = replace(model, modes=tuple(modes))
        if not flexible:
            continue
        # --- discrete transitions at t ---
        # a contact of the other fin at the same instant (mirror-symmetric gaits) is found
        # an ulp past its root; treat it here, or it would be missed by the next segment
        contacts = [hit] if hit is not None and hit[0] in ("impact", "limit") else []
        for side in (0, 1):
            i = _LAM[side]
            if modes[side] != FREE or (hit is not None and hit[1] == side):
                continue
            if y[i] <= 1e-9 and y[i + 1] < 0.0:
                contacts.append(("impact", side))
            elif lim is not None and y[i] >= lim - 1e-9 and y[i + 1] > 0.0:
                contacts.append(("limit", side))
        for kind, side in contacts:
            i = _LAM[side]
            before = (float(y[i]), float(y[i + 1]))
            stop_mode = AT_STOP if kind == "impact" else AT_LIMIT
            y[i] = p.stop_angle(stop_mode)
            y[i + 1] = 0.0
            J = _impulse(p, t, side, before, (float(y[i]), 0.0))
            w = _apply_impulse(p, y, J)
            run.jumps.append(Jump(t, side, kind, J, impact_energy(before[1], p.fish.fin), w,
                                  before[0]))
            pm = replace(model, modes=tuple(modes))
            m_stop = moment_at_stop(t, y, pm, side, stop_mode)
            modes[side] = stop_mode if (held(stop_mode, m_stop) or _forced(pm, side, t + 1e-12)) else FREE
        if hit is not None and hit[0] == "liftoff":
            modes[hit[1]] = FREE
            y[_LAM[hit[1]]] = p.stop_angle(p.modes[hit[1]])
            y[_LAM[hit[1]] + 1] = 0.0
        # scheduled stroke changes at t
        for side in (0, 1):
            g = model.gaits[side]
            if g is None:
                continue
            i = _LAM[side]
            for tb, kind in stroke_boundaries(g, t - 1e-10, t + 1e-10):
                if kind == "power" and model.options.stopper == "reset" and modes[side] != AT_STOP:
                    before = ((float(y[i]) if modes[side] == FREE else p.stop_angle(modes[side])),
                              float(y[i + 1]) if modes[side] == FREE else 0.0)
                    y[i] = 0.0
                    y[i + 1] = 0.0
                    J = _impulse(p, t, side, before, (0.0, 0.0))
                    w = _apply_impulse(p, y, J)
                    run.jumps.append(Jump(t, side, "reset", J,
                                          joint_energy(*before, model.fish.joint, model.fish.fin), w,
                                          before[0]))
                    modes[side] = AT_STOP
                elif kind == "recovery" and modes[side] == AT_STOP:
                    pm = replace(model, modes=tuple(modes))
                    dt = 1e-9 * g.period
                    if not held(AT_STOP, moment_at_stop(t + dt, y, pm, side, AT_STOP)):
                        modes[side] = FREE
        # a held fin whose holding moment has already turned (e.g. after a reset) lifts off
        for side in (0, 1):
            if modes[side] != FREE and not _forced(replace(model, modes=tuple(modes)), side, t + 1e-12):
                pm = replace(model, modes=tuple(modes))
                if not held(modes[side], moment_at_stop(t + 1e-9, y, pm, side, modes[side])):
                    y[_LAM[side]] = pm.stop_angle(modes[side])
                    y[_LAM[side] + 1] = 0.0
                    modes[side] = FREE
    # final sample(s)
    if gi < len(grid):
        out_t.append(grid[gi:])
        out_y.append(np.tile(ya[:N_STATE], (len(grid) - gi, 1)))
        out_acc.append(np.tile(ya[N_STATE:], (len(grid) - gi, 1)))
    run.t = np.concatenate(out_t)
    run.y = np.concatenate(out_y)
    run.acc = np.concatenate(out_acc)
    return run
