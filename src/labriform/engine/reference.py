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

The Lagrangian fin of :mod:`labriform.fin` (strip added mass, the full inertia, N segments;
DESIGN §7 items 2-4) carries ``(q, q_dot)`` per fin (:class:`labriform.model.Model`); its
stoppers act on Lambda only, as an impulse along Lambda (:func:`labriform.fin.stopper_jump`:
at a reset Lambda := 0; Lambda_dot := 0 with the bending momenta conserved); the body takes
minus the jump of the fin's and its strip water's linear momentum; the energy removed and the
servo's impulsive work are booked in each :class:`Jump`. A segmented fin (N >= 2) is
integrated with BDF (its higher bending modes are stiff, see :func:`_auto_method`).

Alongside the state, the integrator carries the running integrals that the metrics and energy
audits need (fin power, damper dissipation, body drag work, ...), so that they are exact to the
integration tolerance rather than sampled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

from .. import planform
from ..joint import AT_LIMIT, AT_STOP, FREE, HOLD_TOL, held
from ..kinematics import fin_point_kinematics, in_power_stroke, servo_angle, stroke_boundaries
from .. import fin as fin_mod
from ..model import (Model, derivative, fin_centre_velocity, fin_q, initial_state,
                     moment_at_stop, terms, water_velocity)

__all__ = ["ACCUMULATORS", "Jump", "ReferenceRun", "simulate"]

#: running integrals carried with the state (all in J, or N s, m, rad s as stated)
ACCUMULATORS = (
    "fin_positive_work",  # J   — int sum_fins max(0, P_water) dt (eq 37, item 11)
    "servo_work",         # J   — int sum_fins gamma_dot tau_servo dt
    "water_work",         # J   — int sum_fins P_water dt
    "damper_work",        # J   — int sum_fins K_D Lambda_dot^2 dt
    "fin_body_work",      # J   — int (F_A1 . v_r + M_h omega) dt, work of the fin loads on the body
    "drag_dissipation",   # J   — int -(f_drag . v_r + M_D omega) dt >= 0
    "thrust_impulse",     # N s — int sum_fins F_hp,x dt (hydrodynamic thrust, body frame)
    "arc_length",         # m   — int |V| dt (path length over ground)
    "coriolis_work",      # J   — int (m_y - m_x) v_rx v_ry omega dt (exchange term of eqs 23-24)
    "heading_integral",   # rad s — int psi dt
)
NA = len(ACCUMULATORS)
#: With an ambient current (DESIGN §7 item 5) the energy integrals are taken in the water's
#: frame (``v_r``, :func:`labriform.model.water_velocity`): the body audit then balances the
#: kinetic energy relative to the water, which eqs 23-25 in ``v_r`` conserve as in still water.


@dataclass(frozen=True)
class Jump:
    """A velocity jump of one fin: a reset, an impact on the stopper or on the upper stop.

    time [s]; side 0 = left, 1 = right; kind ``"reset" | "impact" | "limit"``;
    impulse ``(J_x, J_y, M_z)`` on the body [N s, N s, N m s]; energy_removed from the joint [J];
    body_work: work of the impulse on the body [J]; lam_before: Lambda just before [rad];
    servo_work: the servo's impulsive work [J] (the Lagrangian fin of :mod:`labriform.fin`,
    whose inertia couples to the servo; 0 for the paper's fin).
    """

    time: float
    side: int
    kind: str
    impulse: tuple[float, float, float]
    energy_removed: float
    body_work: float
    lam_before: float = 0.0
    servo_work: float = 0.0


@dataclass
class ReferenceRun:
    """Samples of one reference integration.

    t : (n,) sample times [s]; y : (n, 10) states; acc : (n, NA) running integrals
    (:data:`ACCUMULATORS`); jumps : list of :class:`Jump`; maxima : list of
    ``(time, side, Lambda)`` local maxima of the feathering angle; nfev : rhs evaluations;
    tip_maxima : ``(time, side, |d|)`` the largest tip bending deflection of each fin in each
    integration segment [m] (a segmented fin, :func:`labriform.fin.tip_deflection`; located
    on the dense output: the solver's steps, then a golden-section refinement).
    """

    model: Model
    t: np.ndarray
    y: np.ndarray
    acc: np.ndarray
    jumps: list[Jump] = field(default_factory=list)
    maxima: list[tuple[float, int, float]] = field(default_factory=list)
    nfev: int = 0
    tip_maxima: list[tuple[float, int, float]] = field(default_factory=list)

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
    N_STATE = p.n_state
    y = ya[:N_STATE]
    tm = terms(t, y, p)
    d = np.empty(N_STATE + NA)
    d[:N_STATE] = derivative(t, y, p, tm)
    f0, f1 = tm.fins
    # relative to the water (= y[3], y[4] in still water); a held body does no work
    Vx, Vy = water_velocity(y, p) if not p.hold_body else (y[3], y[4])
    om = y[5]
    body = p.fish.body
    d[N_STATE + 0] = max(0.0, f0.loads.water_power) + max(0.0, f1.loads.water_power)
    d[N_STATE + 1] = f0.servo_power + f1.servo_power
    d[N_STATE + 2] = f0.loads.water_power + f1.loads.water_power
    d[N_STATE + 3] = f0.damper_power + f1.damper_power
    d[N_STATE + 4] = ((f0.transmitted[0] + f1.transmitted[0]) * Vx
                      + (f0.transmitted[1] + f1.transmitted[1]) * Vy
                      + (f0.moment + f1.moment) * om)
    d[N_STATE + 5] = -(tm.drag[0] * Vx + tm.drag[1] * Vy + tm.drag_moment * om)
    d[N_STATE + 6] = f0.loads.force[0] + f1.loads.force[0]
    d[N_STATE + 7] = math.hypot(y[3], y[4])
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
    J = -p.fin_mass[0] * dv
    sgn = 1.0 if side == 0 else -1.0
    c_p = p.fish.body.c_p
    if p.options.body_moment == "paper":
        Mz = -sgn * c_p * J[0]  # k . (+-c_p j x J)
    else:
        gamma, gdot, _ = servo_angle(t, p.gaits[side])
        r, _, _ = fin_point_kinematics(*planform.fin_centre(fin), gamma, gdot, *after, fin.l1)
        rx, ry = r[0], sgn * (c_p + r[1])
        Mz = rx * J[1] - ry * J[0]
    return float(J[0]), float(J[1]), float(Mz)


def _apply_impulse(p: Model, y: np.ndarray, J: tuple[float, float, float]) -> float:
    """Apply an impulse to the body velocities in place; return its work on the body [J]
    (in the water's frame with an ambient current, as the energy integrals)."""
    if p.hold_body:
        return 0.0
    b = p.fish.body
    V0 = y[3:6].copy()
    y[3] += J[0] / b.m_x
    y[4] += J[1] / b.m_y
    y[5] += J[2] / b.J_z
    V1 = y[3:6].copy()
    if p.fish.fluid.has_current:
        V0[0], V0[1] = water_velocity(np.concatenate((y[:3], V0)), p)
        V1[0], V1[1] = water_velocity(y, p)
    return float(J[0] * 0.5 * (V0[0] + V1[0]) + J[1] * 0.5 * (V0[1] + V1[1])
                 + J[2] * 0.5 * (V0[2] + V1[2]))


def _auto_method(p: Model) -> str:
    if p.options.fin_segments >= 2:
        # the chain's higher bending modes are stiff (N = 4: 360 Hz, damped at 2.5e3 /s by the
        # hinges' kappa_f k; N = 8: 1.6 kHz, 5e4 /s): an explicit method crawls at their
        # stability limit. Measured on JF1's anchored cycle at 1.5 Hz, N = 4, rtol 1e-8: BDF
        # 7.8e3 right-hand sides, LSODA 1.5e4, Radau 2.9e4, the three within 1e-7 relative.
        return "BDF"
    j = p.fish.joint
    I_p = p.fin_mass[1]
    if p.flexible and (j.K_D / I_p > 300.0 or math.sqrt(j.K_S / I_p) > 300.0):
        return "Radau"
    return "DOP853"


#: segments after which the integrator gives up (events chattering at one instant)
MAX_SEGMENTS = 200000


@dataclass
class _March:
    """The mutable state of one reference integration, carried from segment to segment.

    The fast kernel's ``_march`` keeps the same things in flat arrays: the time, the state with
    its running integrals (``ya``, ``N_STATE + NA``), each fin's joint mode, and the next
    output sample to fill.
    """

    model: Model
    t_end: float
    grid: np.ndarray            # output sample times [s]
    sched: list[float]          # scheduled stroke changes of both fins and t_end [s]
    ya: np.ndarray              # state and running integrals at ``t``
    modes: list[int]            # FREE | AT_STOP | AT_LIMIT per fin
    lim: float | None           # the optional upper stop [rad], None without one
    solver: dict                # solve_ivp method and tolerances
    run: ReferenceRun
    t: float = 0.0
    gi: int = 0                 # next grid index to fill
    out: tuple[list, list, list] = field(default_factory=lambda: ([], [], []))

    def current(self) -> Model:
        """The model with the fins' present modes."""
        return replace(self.model, modes=tuple(self.modes))


def _start(model: Model, t_end: float, samples_per_second: float, sample_times, rtol: float,
           atol: float, method: str, y0) -> _March:
    """Output grid, stroke schedule, initial state and modes, solver settings."""
    if method == "auto":
        method = _auto_method(model)
    n = max(2, int(math.ceil(t_end * samples_per_second)) + 1)
    grid = np.linspace(0.0, t_end, n)
    if sample_times is not None:
        grid = np.union1d(grid, np.asarray(sample_times, dtype=float))
    grid = grid[(grid >= 0) & (grid <= t_end)]
    N_STATE = model.n_state
    ya = np.zeros(N_STATE + NA)
    ya[:N_STATE] = initial_state(N_STATE) if y0 is None else np.asarray(y0, dtype=float)
    atol_v = np.full(N_STATE + NA, atol)
    atol_v[N_STATE:] = atol * 1e-2
    # fins start on their stoppers (DESIGN §2) unless y0 puts them off it
    modes = [FREE if model.flexible and (ya[model.lam_index(s)] > 0.0
                                         or ya[model.ldot_index(s)] != 0.0) else AT_STOP
             for s in (0, 1)]
    lim = model.fish.joint.max_feathering if model.flexible else None
    periods = [g.period for g in model.gaits if g is not None]
    max_step = min(periods) / 40.0 if periods else t_end / 40.0
    sched = sorted({round(tb, 12) for g in model.gaits
                    for tb, _ in stroke_boundaries(g, 0.0, t_end)} | {t_end})
    run = ReferenceRun(model, np.empty(0), np.empty((0, N_STATE)), np.empty((0, NA)))
    solver = {"method": method, "rtol": rtol, "atol": atol_v, "max_step": max_step}
    return _March(model, t_end, grid, sched, ya, modes, lim, solver, run)


def _stop_events(m: _March, p: Model, t_next: float) -> tuple[list, list[tuple[str, int]]]:
    """The solve_ivp events of the segment ``(m.t, t_next)`` and what each one means.

    A free fin: an impact on the stopper (Lambda falling through 0, terminal), on the upper
    stop (terminal) and a local maximum of Lambda (recorded only). A held fin that the reset
    stopper does not force: its lift-off, the net moment at the stop crossing ``HOLD_TOL``
    (terminal; the fast kernel's ``_stop_moment`` / ``_liftoff_time``).
    """
    events, kinds = [], []
    if not m.model.flexible:
        return events, kinds
    lim = m.lim
    for side in (0, 1):
        i, j = p.lam_index(side), p.ldot_index(side)
        if m.modes[side] == FREE:
            ev = (lambda tt, yy, _p, i=i: yy[i])
            ev.terminal, ev.direction = True, -1.0
            events.append(ev)
            kinds.append(("impact", side))
            if lim is not None:
                ev = (lambda tt, yy, _p, i=i: yy[i] - lim)
                ev.terminal, ev.direction = True, 1.0
                events.append(ev)
                kinds.append(("limit", side))
            ev = (lambda tt, yy, _p, j=j: yy[j])
            ev.terminal, ev.direction = False, -1.0
            events.append(ev)
            kinds.append(("max", side))
        elif not _forced(p, side, 0.5 * (m.t + t_next)):
            mode = m.modes[side]
            off = HOLD_TOL if mode == AT_STOP else -HOLD_TOL
            ev = (lambda tt, yy, _p, side=side, mode=mode, off=off:
                  moment_at_stop(tt, yy[:_p.n_state], _p, side, mode) - off)
            ev.terminal = True
            ev.direction = 1.0 if mode == AT_STOP else -1.0
            events.append(ev)
            kinds.append(("liftoff", side))
    return events, kinds


def _advance(m: _March, t_next: float) -> tuple[str, int] | None:
    """Integrate to ``t_next`` (the next stroke change) or to the first terminal event.

    Records the Lambda maxima and the samples inside the segment, moves ``m`` to the segment's
    end, and returns the terminal event that ended it, ``(kind, side)``, or None.
    """
    p = m.current()
    events, kinds = _stop_events(m, p, t_next)
    sol = solve_ivp(_augmented, (m.t, t_next), m.ya, args=(p,), events=events or None,
                    dense_output=True, **m.solver)
    if sol.status < 0:
        raise RuntimeError(f"solve_ivp failed at t = {m.t:.6g} s: {sol.message}")
    m.run.nfev += sol.nfev
    t_stop = float(sol.t[-1])
    hit = None
    for k, te in enumerate(sol.t_events or ()):
        kind, side = kinds[k]
        if kind == "max":
            for tt, yy in zip(te, sol.y_events[k]):
                m.run.maxima.append((float(tt), side, float(yy[p.lam_index(side)])))
        elif len(te) and sol.status == 1 and abs(te[-1] - t_stop) < 1e-12 * max(1, t_stop):
            hit = (kind, side)
    _sample(m, sol, t_stop)
    if m.model.options.fin_segments > 0:
        _tip_maxima(m, sol)
    m.ya = sol.y[:, -1].copy()
    m.t = t_stop
    return hit


def _tip_maxima(m: _March, sol) -> None:
    """The largest |tip deflection| of each fin over the segment just integrated: the maximum
    over the solver's steps and their midpoints, refined by golden section on the dense
    output (a smooth function between steps)."""
    md = m.model
    g = md.fin_geometry
    N = md.options.fin_segments
    ts = np.asarray(sol.t, dtype=float)
    if ts.size > 1:
        ts = np.sort(np.concatenate((ts, 0.5 * (ts[1:] + ts[:-1]))))
    Y = sol.sol(ts) if ts.size > 1 else sol.y[:, -1:]
    for side in (0, 1):
        i = md.lam_index(side)

        def d(yy, i=i):
            return abs(fin_mod.tip_deflection(g, yy[i + 1:i + 1 + N]))

        vals = np.array([d(Y[:, k]) for k in range(Y.shape[1])])
        k = int(np.argmax(vals))
        best_t, best = float(ts[k]), float(vals[k])
        if 0 < k < ts.size - 1:
            a, b = float(ts[k - 1]), float(ts[k + 1])
            gr = 0.5 * (math.sqrt(5.0) - 1.0)
            for _ in range(40):
                x1, x2 = b - gr * (b - a), a + gr * (b - a)
                if d(sol.sol(x1)) >= d(sol.sol(x2)):
                    b = x2
                else:
                    a = x1
                if b - a < 1e-12 * max(1.0, abs(b)):
                    break
            tm = 0.5 * (a + b)
            dm = d(sol.sol(tm))
            if dm > best:
                best_t, best = tm, dm
        m.run.tip_maxima.append((best_t, side, best))


def _sample(m: _March, sol, t_stop: float) -> None:
    """The output samples inside the segment ending at ``t_stop`` (right-continuous at jumps:
    a sample at ``t_stop`` is left to the next segment)."""
    j0 = m.gi
    while m.gi < len(m.grid) and m.grid[m.gi] < t_stop - 1e-13:
        m.gi += 1
    if m.gi > j0:
        N_STATE = m.model.n_state
        vals = sol.sol(m.grid[j0:m.gi])
        m.out[0].append(m.grid[j0:m.gi])
        m.out[1].append(vals[:N_STATE].T)
        m.out[2].append(vals[N_STATE:].T)


def _contacts(m: _March, y: np.ndarray, hit) -> list[tuple[str, int]]:
    """The fins reaching a stop at ``m.t``: the event that ended the segment and any other.

    A contact of the other fin at the same instant (mirror-symmetric gaits) is found an ulp
    past its root; it is treated here, or the next segment would miss it.
    """
    contacts = [hit] if hit is not None and hit[0] in ("impact", "limit") else []
    for side in (0, 1):
        i, j = m.model.lam_index(side), m.model.ldot_index(side)
        if m.modes[side] != FREE or (hit is not None and hit[1] == side):
            continue
        if y[i] <= 1e-9 and y[j] < 0.0:
            contacts.append(("impact", side))
        elif m.lim is not None and y[i] >= m.lim - 1e-9 and y[j] > 0.0:
            contacts.append(("limit", side))
    return contacts


def _impact(m: _March, p: Model, y: np.ndarray, kind: str, side: int) -> None:
    """A free fin reaching its stopper (``"impact"``) or upper stop (``"limit"``): perfectly
    inelastic, Lambda_dot -> 0, with the body's impulse; the fin then stays on the stop while
    the net moment pushes it on (or the reset stopper forces it), else it is free again."""
    t = m.t
    i = p.lam_index(side)
    stop_mode = AT_STOP if kind == "impact" else AT_LIMIT
    if p.general_fin:
        _general_jump(m, p, y, side, kind, p.stop_angle(stop_mode), FREE)
    else:
        before = (float(y[i]), float(y[i + 1]))
        y[i] = p.stop_angle(stop_mode)
        y[i + 1] = 0.0
        J = _impulse(p, t, side, before, (float(y[i]), 0.0))
        w = _apply_impulse(p, y, J)
        m.run.jumps.append(Jump(t, side, kind, J, 0.5 * p.fin_mass[1] * before[1] * before[1],
                                w, before[0]))  # joint.impact_energy with the effective I_p
    pm = m.current()
    m_stop = moment_at_stop(t, y, pm, side, stop_mode)
    m.modes[side] = stop_mode if (held(stop_mode, m_stop) or _forced(pm, side, t + 1e-12)) \
        else FREE


def _lift_off(m: _March, p: Model, y: np.ndarray, side: int) -> None:
    """A held fin whose net moment at the stop has turned: free, from rest on the stop."""
    m.modes[side] = FREE
    y[p.lam_index(side)] = p.stop_angle(p.modes[side])
    y[p.ldot_index(side)] = 0.0


def _general_jump(m: _March, p: Model, y: np.ndarray, side: int, kind: str, lam_after: float,
                  mode_before: int) -> None:
    """A reset or an impact of the Lagrangian fin (DESIGN §7 item 4,
    :func:`labriform.fin.stopper_jump`): Lambda := ``lam_after`` (the stop angle; unchanged at
    an impact), Lambda_dot := 0, the bending momenta conserved; the body takes minus the jump
    of the fin's (and its strip water's) linear momentum, with its z moment (about the centre
    of mass, or the paper's lever ``c_p j``), the fin audit books the energy removed and the
    servo's impulsive work."""
    t = m.t
    q, qd = fin_q(y, p, side, mode_before)
    gamma, gdot, _ = servo_angle(t, p.gaits[side])
    j = p.fish.joint
    jump = fin_mod.stopper_jump(p.fin_geometry, gamma, gdot, q, qd, lam_after,
                                j.K_S if p.flexible else 0.0)
    i, k, n = p.lam_index(side), p.ldot_index(side), p.n_q
    y[i:i + n] = jump["q"]
    y[k:k + n] = jump["qd"]
    dP = jump["dP"]
    c_p = p.fish.body.c_p
    if p.options.body_moment == "paper":
        Mz = c_p * float(dP[0])          # k . (c_p j x (-dP))
    else:
        Mz = -(jump["dLz"] - c_p * float(dP[0]))   # minus the jump of k . ((c_p j + r) x P)
    sgn = 1.0 if side == 0 else -1.0
    J = (-float(dP[0]), -sgn * float(dP[1]), sgn * Mz)
    w = _apply_impulse(p, y, J)
    m.run.jumps.append(Jump(t, side, kind, J, jump["energy_removed"], w, float(q[0]),
                            jump["servo_work"]))


def _reset(m: _March, p: Model, y: np.ndarray, side: int) -> None:
    """Reset stopper at the start of a power stroke: Lambda, Lambda_dot -> 0 and the fin held;
    the joint's spring and kinetic energy are removed, the body takes the impulse."""
    t, model = m.t, m.model
    if model.general_fin:
        _general_jump(m, p, y, side, "reset", 0.0, m.modes[side])
        m.modes[side] = AT_STOP
        return
    i = model.lam_index(side)
    free = m.modes[side] == FREE
    before = ((float(y[i]) if free else p.stop_angle(m.modes[side])),
              float(y[i + 1]) if free else 0.0)
    y[i] = 0.0
    y[i + 1] = 0.0
    J = _impulse(p, t, side, before, (0.0, 0.0))
    w = _apply_impulse(p, y, J)
    I_p = model.fin_mass[1]  # joint.joint_energy with the effective I_p
    m.run.jumps.append(Jump(t, side, "reset", J,
                            0.5 * I_p * before[1] * before[1]
                            + 0.5 * model.fish.joint.K_S * before[0] * before[0], w,
                            before[0]))
    m.modes[side] = AT_STOP


def _stroke_changes(m: _March, p: Model, y: np.ndarray) -> None:
    """Scheduled stroke changes at ``m.t``: a reset at a power stroke's start; at a recovery
    stroke's start a fin on its stopper is released unless the moment still holds it."""
    t, model = m.t, m.model
    for side in (0, 1):
        g = model.gaits[side]
        if g is None:
            continue
        for tb, kind in stroke_boundaries(g, t - 1e-10, t + 1e-10):
            if kind == "power" and model.options.stopper == "reset" \
                    and m.modes[side] != AT_STOP:
                _reset(m, p, y, side)
            elif kind == "recovery" and m.modes[side] == AT_STOP:
                dt = 1e-9 * g.period
                if not held(AT_STOP, moment_at_stop(t + dt, y, m.current(), side, AT_STOP)):
                    m.modes[side] = FREE


def _release_turned(m: _March, y: np.ndarray) -> None:
    """A held fin whose holding moment has already turned (e.g. after a reset) lifts off."""
    t = m.t
    for side in (0, 1):
        pm = m.current()
        if m.modes[side] != FREE and not _forced(pm, side, t + 1e-12):
            if not held(m.modes[side], moment_at_stop(t + 1e-9, y, pm, side, m.modes[side])):
                y[pm.lam_index(side)] = pm.stop_angle(m.modes[side])
                y[pm.ldot_index(side)] = 0.0
                m.modes[side] = FREE


#: a held fin lifts off with the one whose lift-off event ended the segment when its net
#: moment at the stop is this close (relative) to the other's, or farther along: the
#: mirror-symmetric pair, whose event solve_ivp locates once
LIFTOFF_TWIN_RTOL = 1e-9


def _lift_offs(m: _March, p: Model, y: np.ndarray, side: int) -> list[int]:
    """The fins lifting off at ``m.t``: ``side``, whose event ended the segment, and any other
    held fin (not forced) on the same stop whose moment has reached the same point.

    Without it the twin of a mirror-symmetric pair stayed held: at the located root its
    moment is a rounding short of the threshold (so :func:`_release_turned` keeps it), and
    the next segment starts with its event function already past zero, so solve_ivp sees no
    crossing -- the pair lost its symmetry until the next stroke change (found on a
    segmented fin under ``flow = "relative"`` with the contact stopper at 2 Hz: the right fin
    held 61 ms longer, the run swimming 3 % slower than the mirrored pair).
    """
    mode = m.modes[side]
    sign = 1.0 if mode == AT_STOP else -1.0        # the event's direction
    m_hit = moment_at_stop(m.t, y, p, side, mode)
    out = [side]
    for o in (0, 1):
        if o == side or m.modes[o] != mode or _forced(p, o, m.t + 1e-12):
            continue
        m_o = moment_at_stop(m.t, y, p, o, mode)
        if sign * (m_o - m_hit) >= -LIFTOFF_TWIN_RTOL * (abs(m_hit) + abs(m_o) + HOLD_TOL):
            out.append(o)
    return out


def _transitions(m: _March, hit) -> None:
    """The discrete logic of DESIGN §3 items 6-7 at a segment's end, in place on ``m.ya``:
    impacts, lift-offs (:func:`_lift_offs`), the scheduled stroke changes, then any fin no
    longer held."""
    p = m.current()            # the modes the segment ran with
    y = m.ya[:p.n_state]       # a view: the jumps change the state carried on
    for kind, side in _contacts(m, y, hit):
        _impact(m, p, y, kind, side)
    if hit is not None and hit[0] == "liftoff":
        for side in _lift_offs(m, p, y, hit[1]):
            _lift_off(m, p, y, side)
    _stroke_changes(m, p, y)
    _release_turned(m, y)


def _finish(m: _March) -> ReferenceRun:
    """Samples at or after the last segment's end (the final state), and the run's arrays."""
    out_t, out_y, out_acc = m.out
    k = len(m.grid) - m.gi
    if k > 0:
        out_t.append(m.grid[m.gi:])
        out_y.append(np.tile(m.ya[:m.model.n_state], (k, 1)))
        out_acc.append(np.tile(m.ya[m.model.n_state:], (k, 1)))
    run = m.run
    run.t = np.concatenate(out_t)
    run.y = np.concatenate(out_y)
    run.acc = np.concatenate(out_acc)
    return run


#: the reference path's quick setting, for a first answer while the fast engine's kernels
#: compile (a fresh install): LSODA (it switches between stiff and non-stiff itself, so JF4's
#: stiff joint needs no special case) at rtol 1e-5. Measured against the default setting on a
#: sample of designs (tests/engine/test_reference_quick.py: forward, turning, anchored; JF1
#: under both stopper readings, JF4, rigid): within 1e-3 relative on every metric (of the
#: metric's typical magnitude where it is near zero) and 0.05 deg on angles, inside the fast
#: engine's stated agreement (0.2 % on speed), in about a third of the default's time (JF1
#: forward at 2 Hz: 2.2 s against 7-30 s, by the machine's load).
QUICK = {"method": "LSODA", "rtol": 1e-5, "atol": 1e-8}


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
        ``"auto"`` (DOP853, or Radau for stiff joints such as JF4, BDF for a fin of two or
        more segments), or any solve_ivp method.

    Returns
    -------
    ReferenceRun

    Notes
    -----
    One loop over smooth segments, each ended by a stroke change or a stopper event
    (:func:`_advance`), followed by the discrete transitions at its end (:func:`_transitions`:
    :func:`_impact`, :func:`_lift_off`, :func:`_reset`, :func:`_release_turned`) — the steps
    of the fast kernel's ``_march`` / ``_advance``, with solve_ivp's events in place of its
    Hermite and bisection root finding.
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r} is invalid: must be a finite number > 0 (s)")
    m = _start(model, t_end, samples_per_second, sample_times, rtol, atol, method, y0)
    segments = 0
    while m.t < t_end - 1e-14:
        segments += 1
        if segments > MAX_SEGMENTS:
            raise RuntimeError("reference integrator made no progress (event chattering)")
        t_next = next((ts for ts in m.sched if ts > m.t + 1e-13), t_end)
        hit = _advance(m, t_next)
        if model.flexible:
            _transitions(m, hit)
    return _finish(m)
