"""The fast engine for the segmented flexible fin (DESIGN §7 item 4, issue 10): the driver.

Under the anchored flow the fin subsystem does not depend on the body (DESIGN §4, §7 item 4),
whatever the stopper: the chain (:mod:`.chain`) is marched alone from rest (DESIGN §2: t = 0 in
the middle of the first power stroke, the fin straight and at rest on its stopper), one
fin-beat cycle ``[k T0, (k+1) T0]`` at a time, and its state at each cycle start -- the
stopper mode, ``q = (Lambda, theta_1..theta_N)`` and ``q_dot`` -- is compared with the previous
one. With a flexible fin even the reset stopper does not restart the fin: the reset takes
Lambda and Lambda_dot only, the bending coordinates keep their momenta. The orbit is accepted,
as the contact stopper's (:mod:`.orbit`), when the state repeats exactly or to
:data:`ORBIT_TOL` (:data:`ORBIT_TOL_RESET` with the reset stopper) while still contracting,
before the metric window: the march from rest reaches it, and its period is the fin-beat
period. Every cycle marched so far drives the body
(the same RK4 over the same stages as the coupled march, :func:`.periodic.replay_1d`,
:func:`.turning.replay_turn`), and from the orbit on the last cycle is the forcing table of
every later cycle: the body's own shortcuts (:func:`.periodic.forward_body`,
:func:`.turning.turn_body`: Newton where the transient has provably died, the protocol
replayed or extrapolated where not). Where the fin does not repeat its cycle in time the march
goes on through the window, each cycle's table driving the body (exact, slower). The anchored
experiment is the reference protocol itself: ``n_cycles`` cycles from rest, the metrics over
the last one, from the recovery start ``(n - 1) T0 + T_p / 2``.

The forcing channels are those of the rigid fin (:mod:`.layout`): the water's force (and, for
the turn, its yaw moment), the water power's positive part, and the fins' momenta
``w = sum_k m_k v_Gk`` over the segment centres, so the momentum-form body state absorbs the
momentum jumps at resets and impacts (DESIGN §3 item 7 per segment).

Outputs: the rigid engine's raw row (:data:`.layout.OUT_NAMES`) plus ``max_tip_deflection``
(:data:`R_TIP`, m): the largest distance of the bent tip (s = S, mid-chord) from the rigid
fin's tip along the fin normal n, ``|sum_k ds sin Theta_k|``, over the window (the Hermite
cubic of each step, as the feathering angle's maximum).

Under ``flow = "relative"`` the fins see the body's motion, so no orbit of the fin alone
exists: chains and body are marched together, stage by stage, through the whole protocol
(:mod:`.chainpair`; the body's RK4 at the chains' ETDRK4 stage times, the body's velocity
through the water added to every blade element). In a forward run in still water the fins
mirror each other and one chain is marched with the body's surge
(:func:`.chainmarch.relative_march`); in a turn or a current both chains are, with the planar
body (:func:`.chainpair.pair_march`). The anchored experiment under the relative flow is the
anchored flow's in still water (a held body: the fins see nothing more); in a current both
fins see it.

Coverage (:func:`supports`): fin_segments >= 1 under the anchored flow, rigid and feathering
joints with or without an upper feathering limit (``max_feathering``: impacts on it and rests
at it, as on the stopper), both stoppers, every planform, forward / turn / anchored,
``fin_added_mass`` none or strip (the strip water's Kirchhoff loads, :mod:`.chain` notes),
still water or an ambient current (the anchored flow's fins do not
see it; the body is then marched over every cycle's table, as it is for the crossflow lift in a
turn: the body's shortcuts assume still water and the paper's lift); the relative flow in every
experiment, in still water or a current.

Time step: ETDRK4 in the chain's modal coordinates (:mod:`.chain`), a fixed step of
:func:`step_settings` per stroke (events split it), chosen by the refinement study of
``tests/engine/test_fast_chain.py`` (every metric within 1e-4 of a run with 8x the steps);
a turn under the relative flow takes :data:`RELATIVE_TURN_REFINE` times the steps.

Agreement with the reference path (:mod:`labriform.fin`, an independent derivation;
``tests/engine/test_fast_chain_reference.py``), measured at 2 Hz, anchored experiment, reset
stopper: max feathering within 3e-9 relative for N = 1, 2, 4 and 2e-8 for N = 8; mean thrust
within 4e-7 (N = 1, 2, 4) and 7e-6 (N = 8); contact stopper, N = 4: 2e-6 and 2e-8 N;
turning (N = 2, reset, 2 Hz, the body driven over the fin's orbit): radius 3e-7, period
4e-6; the strip water (N = 1, anchored, 2 Hz): max feathering 9e-9, mean thrust 7e-7. The
contact stopper with N = 1 at 2 Hz is an ill-conditioned impact oscillator (the reference's
own cycle maxima move by 0.13 deg between rtol 1e-8 and 1e-10; at 1e-10 its last cycle's
maximum is this engine's to 2e-9). The relative flow with both chains (short runs, 2 Hz):
N = 1 turn, radius 4e-5 and period 1.6e-5; in a current, forward speed 8e-7, the anchored
experiment's mean thrust 3e-7, a turn's radius 5e-7; N = 2, contact stopper, 1.5 Hz turn:
radius 1.5e-6. Marched whole (two chains, the whole protocol; a turn at 4x the steps), the
relative flow costs most: N = 4, 1-2 Hz, 20 designs in one run: 8 designs/s turning, 34/s
forward in a current, 180/s anchored in a current (N = 1: 13, 53, 290).

Cost (``benchmarks/bench_chain.py``, 2 cores, a 900-design JF1 map at 1-2 Hz, one run of
2026-12-24, the rigid map at 16,900 designs/s in it): forward with the reset stopper 1,864
(N = 1), 1,693 (2), 1,311 (4), 753 (8) designs/s; N = 4 turning 988/s, contact stopper 68/s,
anchored 400/s, the upper stop 1,006/s, a current 891/s (forward) and 821/s (turn), the strip
water 1,213/s. The fin reaches its orbit after 3 cycles with the reset stopper
(:data:`ORBIT_TOL_RESET`), ~8 with the contact stopper; 91 % of a design's time is those
cycles, ~150 ETDRK4 steps each of ~3.1 us (per stage: mass matrix 0.08 us, loads and blade
elements 0.34 us, Cholesky 0.10 us, the modal transforms). The stage's arithmetic of
2026-12-25 made that 1.18x faster: the rule stored column-wise, the solve's reciprocal diagonal,
FASTMATH and the sums inlined (A/B in one process on a slower machine; ``benchmarks/README``).
The step is bound by the fixed steps' erratic error: the free fin's blade elements each have
a kink in ``|v_n|`` at their own time, the model's and the reference's alike, and
``max_step`` 5 ms holds the metrics to 1e-4 of their scale. So the goal of 2,000 designs/s
for N = 4 is not met.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

import numpy as np

from ... import metrics as mt
from ... import planform as pf
from ...designspace import STATUS_CODES
from ...params import Fish, Gait, ModelOptions, ParameterError
from . import layout as K
from .chain import (
    G_N,
    N_MAX,
)
from .chainrow import chain_row, design_rows, segment_rule
from .chainmarch import (MAX_EVENTS, N_OUT, R_TIP, chain_segment, chain_setup, chain_state,
                         window_start)
from .chainpair import pair_march
from .flexrel import pair_needed, relative_entry, run_relative
from .threads import run_rows_threaded
from .jit import kernel
from .layout import (
    EXP_ANCHORED,
    EXP_TURN,
    F_WH,
    F_WX,
    F_WY,
    FLOW_RELATIVE,
    METHOD_AUTO,
    METHOD_INTEGRATE,
    N_TAB,
    O_EXPERIMENT,
    O_FLOW,
    O_METHOD,
    O_NCYCLES,
    O_STOPPER,
    P_K,
    P_LIFT,
    P_MX,
    P_MY,
    P_NP,
    P_NR,
    P_OK,
    P_T0,
    P_UX,
    P_UY,
    PATH_INVALID,
    PATH_MARCH,
    R_ARC,
    R_DPSI,
    R_DUR,
    R_FINCYC,
    R_LMAX,
    R_PATH,
    R_SPEED,
    R_THRUST,
    R_WORK,
    STOPPER_RESET,
)
from .march import body_window
from .periodic import forward_body, replay_1d, surge_table
from .step import new_work
from .turning import replay_3d, replay_turn, turn_body

__all__ = [
    "N_OUT",
    "ORBIT_TOL",
    "ORBIT_TOL_RESET",
    "R_TIP",
    "STEP_REFINE",
    "STEP_SETTINGS",
    "chain_row",
    "design_rows",
    "evaluate_points",
    "pair_needed",
    "relative_entry",
    "run_design",
    "run_pair_rows",
    "run_relative",
    "run_rows",
    "segment_rule",
    "step_settings",
    "supports",
]

#: the fin's state at a cycle start repeats when it moved by at most this much since the
#: previous cycle start (angles [rad]; rates times T0 / 2 pi): :data:`ORBIT_TOL` with the
#: contact stopper, :data:`ORBIT_TOL_RESET` with the reset one. With the reset stopper the fin's
#: cycle map contracts by ~1e-3 per cycle (measured, N = 4, 0.5-3 Hz: deviations 5e-3,
#: 1e-6..5e-4, 5e-11..6e-7, 1e-12..2e-10 after cycles 1-4), so the cycle accepted lies within
#: ~ORBIT_TOL_RESET of the orbit and its table moves the metrics by less (measured <= 2e-7
#: against the whole protocol marched: ``test_fast_chain.py``), a 500th of the engine's 1e-4;
#: 1e-8 cost a fourth cycle on most designs above 1 Hz (3.7 cycles per design instead of 3).
#: The impacts make the contact stopper's metrics ~30x more sensitive to the cycle-start state
#: (6e-6 at 1e-6), so it keeps 1e-8.
ORBIT_TOL = 1e-8
ORBIT_TOL_RESET = 1e-6
#: fixed-step resolution of the chain (see the module notes): steps per power stroke (even),
#: per recovery, and the longest step [s], for the forward and turning runs with the reset
#: stopper; :func:`step_settings` refines it where the refinement study of
#: ``tests/engine/test_fast_chain.py`` needs it for 1e-4 (the contact stopper's impacts; the
#: anchored experiment's tip deflection, a maximum over the bending modes' ringing)
STEP_SETTINGS = {"n_power": 48, "n_recovery": 64, "max_step": 0.005}
#: the refinement factor of :data:`STEP_SETTINGS` per (experiment, stopper)
STEP_REFINE = {("forward", "reset"): 1, ("turn", "reset"): 1, ("forward", "contact"): 4,
               ("turn", "contact"): 4, ("anchored", "reset"): 2, ("anchored", "contact"): 4}


#: the least refinement of a turn under ``flow = "relative"`` (both chains and the body
#: marched together, :mod:`.chainpair`): in still water the turn is slow and the resting fin
#: is pushed on and off its stopper by the body's motion, and the radius on a short protocol
#: converges erratically, 2.9e-4 (N = 1) and 1.7e-4 (N = 4) off a run with 8x the steps at
#: the forward run's settings, 4e-5 at 4x (measured, 2 Hz; a turn in a current, 3e-7 at 1x)
RELATIVE_TURN_REFINE = 4


def step_settings(experiment: str, stopper: str, flow: str = "anchored") -> dict[str, float]:
    """The step settings of a run (:data:`STEP_SETTINGS` refined by :data:`STEP_REFINE`, and
    at least :data:`RELATIVE_TURN_REFINE` for a turn under the relative flow)."""
    m = STEP_REFINE.get((experiment, stopper), 1)
    if flow == "relative" and experiment == "turn":
        m = max(m, RELATIVE_TURN_REFINE)
    return {"n_power": STEP_SETTINGS["n_power"] * m, "n_recovery": STEP_SETTINGS["n_recovery"] * m,
            "max_step": STEP_SETTINGS["max_step"] / m}


def _unsupported(fish: Fish, options: ModelOptions, experiment: str) -> str | None:
    if options.fin_segments < 1:
        return "fin_segments = 0 (the rigid fin: the rigid engine's)"
    if options.fin_segments > N_MAX:
        return f"fin_segments = {options.fin_segments} (at most {N_MAX})"
    if experiment not in ("forward", "turn", "anchored"):
        return f"experiment {experiment!r}"
    return None


def supports(fish: Fish, options: ModelOptions, experiment: str) -> bool:
    """Whether this engine covers the case (module notes, Coverage)."""
    return _unsupported(fish, options, experiment) is None


# ----------------------------------------------------------------------------------------------
# the kernels (one chain's cycle: .chainmarch; both fins' chains with the body: .chainpair)

@kernel
def run_design(prm, G, opts, out):
    """Evaluate one design (rows ``prm`` of :data:`.layout.PARAM_NAMES`, ``G`` of :mod:`.chain`)
    into ``out`` (:data:`.layout.OUT_NAMES` + ``max_tip_deflection``)."""
    for k in range(out.shape[0]):
        out[k] = np.nan
    if prm[P_OK] != 1.0 or relative_entry(prm, opts):
        # (the fins that see the body's motion: the relative flow's own entry point,
        # run_pair_rows)
        out[R_PATH] = PATH_INVALID
        return
    N = int(G[G_N])
    ws, sysd, coefs = chain_setup(G, prm)
    q, qd, q1, qd1, Fst, mode, acc, track = chain_state(N)
    exp = opts[O_EXPERIMENT]
    T0 = prm[P_T0]
    Nw = opts[O_NCYCLES]
    notab = np.zeros((0, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    nobody = np.zeros((0, K.N_BODY))       # (no body marched with the chain)
    current = prm[P_UX] != 0.0 or prm[P_UY] != 0.0
    if exp == EXP_ANCHORED:
        # the reference protocol: Nw cycles from rest, the last one from its recovery start
        for c in range(Nw + 1):
            for seg in range(3):
                if c == Nw and seg == 1:
                    break
                if c == Nw - 1 and seg == 1:
                    a0, a1 = window_start(G, q, qd, mode, acc, track)
                chain_segment(G, prm, opts, seg, sysd, coefs, q, qd, mode, acc, track, notab,
                              ntab, 2.0, ws, q1, qd1, Fst, nobody)
        out[R_LMAX] = track[0]
        out[R_THRUST] = (acc[1] - a1) / T0
        out[R_WORK] = acc[0] - a0
        out[R_TIP] = track[1]
        out[R_PATH] = PATH_MARCH
        return
    turn = exp == EXP_TURN
    mult = 1.0 if turn else 2.0
    # an ambient current (it breaks the straight line's symmetry and drives the body's drift)
    # or the crossflow lift in a turn: the fins still do not see the body (anchored flow), but
    # the body's shortcuts assume still water and the paper's lift, so the planar body is
    # marched over every cycle's table (.turning.replay_3d, the rigid march's RK4 and
    # eqs 23-31 with the current), its window metrics as the march's (.march.body_window)
    whole = current or (turn and prm[P_LIFT] != 0.0)
    Yb = np.zeros(K.N_BODY)
    Yw0 = np.zeros(K.N_BODY)
    bw = new_work(1)
    Kc = int(prm[P_K])
    cap = int(prm[P_NP]) + int(prm[P_NR]) + 16 * MAX_EVENTS
    tab = np.zeros((cap, N_TAB))
    # body: forward u = P_x / m_x, turn x = (P_x, P_y, H) (momentum form, .step notes)
    u = 0.0
    x = np.zeros(3)
    Jc = np.zeros((3, 3))
    Ds = np.zeros((4, 3, 3))
    A3 = np.zeros((3, 3))
    G3 = np.zeros((2, 3))
    prev = math.inf
    Xs = 0.0
    psi_w = 0.0
    arc_w = 0.0
    w_w = 0.0
    th_w = 0.0
    lmax_w = 0.0
    tip_w = 0.0
    qs0 = np.zeros(N + 1)
    qds0 = np.zeros(N + 1)
    st = np.zeros((0, 9))
    for c in range(Kc + Nw):
        m0 = mode[0]
        for j in range(N + 1):
            qs0[j] = q[j]
            qds0[j] = qd[j]
        a0, a1 = window_start(G, q, qd, mode, acc, track)
        ntab[0] = 0
        for seg in range(3):
            chain_segment(G, prm, opts, seg, sysd, coefs, q, qd, mode, acc, track, tab, ntab,
                          mult, ws, q1, qd1, Fst, nobody)
        ns = ntab[0]
        if ns > cap:
            out[R_PATH] = PATH_INVALID
            return
        if whole:
            if c == 0:
                # at rest over ground (DESIGN §2), so at v_r = -U through the water (heading
                # 0): P = -m U + the fins' momenta (.step.start_momenta)
                Yb[K.B_PX] = tab[0, 1 + F_WX] - prm[P_MX] * prm[P_UX]
                Yb[K.B_PY] = tab[0, 1 + F_WY] - prm[P_MY] * prm[P_UY]
                Yb[K.B_H] = tab[0, 1 + F_WH]
            if c == Kc:
                Yw0[:] = Yb
            replay_3d(Yb, tab, ns, prm, bw)
        elif turn:
            if c == 0:
                x[0] = tab[0, 1 + F_WX]
                x[1] = tab[0, 1 + F_WY]
                x[2] = tab[0, 1 + F_WH]
            dpsi, arc = replay_turn(x, tab, ns, prm, False, Jc, Ds, A3, G3)
        else:
            st = surge_table(tab, ns, prm)
            if c == 0:
                u = st[0, 5]
            u, X, _ = replay_1d(u, st, prm, False)
        if c >= Kc:
            # the window, marched
            if turn:
                psi_w += dpsi
                arc_w += arc
            else:
                Xs += X
            w_w += acc[0] - a0
            th_w += acc[1] - a1
            lmax_w = max(lmax_w, track[0])
            tip_w = max(tip_w, track[1])
            continue
        # the fin's orbit: its state at this cycle start against the last one (not looked
        # for with METHOD_INTEGRATE: the whole protocol marched, the twin the tests compare)
        if mode[0] != m0 or opts[O_METHOD] == METHOD_INTEGRATE:
            prev = math.inf
            continue
        dev = 0.0
        for j in range(N + 1):
            dev = max(dev, abs(q[j] - qs0[j]), abs(qd[j] - qds0[j]) * T0 / (2.0 * math.pi))
        tol = ORBIT_TOL_RESET if opts[O_STOPPER] == STOPPER_RESET else ORBIT_TOL
        if dev == 0.0 or (dev <= tol and dev <= 0.5 * prev):
            K_left = Kc - (c + 1)
            out[R_FINCYC] = c + 1
            out[R_LMAX] = track[0]
            out[R_TIP] = track[1]
            out[R_WORK] = acc[0] - a0
            out[R_THRUST] = (acc[1] - a1) / T0
            extrap = opts[O_METHOD] == METHOD_AUTO
            if whole:
                # the orbit's table drives the body through the rest of the protocol
                for cc in range(c + 1, Kc + Nw):
                    if cc == Kc:
                        Yw0[:] = Yb
                    replay_3d(Yb, tab, ns, prm, bw)
                body_window(Yb, Yw0, Nw * T0, out)
                out[R_PATH] = PATH_MARCH
            elif turn:
                Y = np.zeros(K.N_BODY)
                Y[K.B_PX] = x[0]
                Y[K.B_PY] = x[1]
                Y[K.B_H] = x[2]
                turn_body(tab, ns, prm, opts, Y, K_left, out, extrap)
            else:
                forward_body(st, prm, opts, u, K_left, out, extrap)
            return
        prev = dev
    out[R_LMAX] = lmax_w
    out[R_TIP] = tip_w
    out[R_WORK] = w_w / Nw
    out[R_THRUST] = th_w / (Nw * T0)
    if whole:
        body_window(Yb, Yw0, Nw * T0, out)
    elif turn:
        out[R_DPSI] = psi_w
        out[R_ARC] = arc_w
        out[R_DUR] = Nw * T0
    else:
        out[R_SPEED] = Xs / (Nw * T0)
    out[R_PATH] = PATH_MARCH


@kernel(nogil=True)
def run_rows(P, G, opts, out):
    """:func:`run_design` over every design, on the calling thread without the GIL (a large
    batch runs in blocks on several threads, :mod:`.threads`); each design's result is
    independent of the batch and the threads."""
    for d in range(P.shape[0]):
        run_design(P[d], G[d], opts, out[d])


@kernel(nogil=True)
def run_pair_rows(P, G, opts, out):
    """:func:`run_rows` for a batch under the relative flow (:func:`relative_entry`): the
    designs that need both chains (:func:`pair_needed`) by :func:`.chainpair.pair_march`, a
    straight run in still water by :func:`run_relative`, the others by :func:`run_design`, so
    each design's result is still independent of the batch. (Its own entry point, compiled on
    first use: the report's fin study never needs it. With ``METHOD_INTEGRATE`` a mirrored
    relative-flow run is marched as a pair too: the twin the tests compare with the mirrored
    march.)"""
    twin = opts[O_FLOW] == FLOW_RELATIVE and opts[O_METHOD] == METHOD_INTEGRATE
    for d in range(P.shape[0]):
        prm = P[d]
        o = out[d]
        if prm[P_OK] != 1.0 or not (relative_entry(prm, opts) or twin):
            run_design(prm, G[d], opts, o)
            continue
        if not (pair_needed(prm, opts) or twin):
            run_relative(prm, G[d], opts, o)
            continue
        for k in range(o.shape[0]):
            o[k] = np.nan
        ws, sysd, coefs = chain_setup(G[d], prm)
        pair_march(G[d], prm, opts, ws, sysd, coefs, o)


# ----------------------------------------------------------------------------------------------
# the Python API (the contract of labriform.engine.fast.evaluate_points)

def evaluate_points(cols: Mapping[str, np.ndarray], n: int, *, fish: Fish, gait: Gait,
                    options: ModelOptions, experiment: str,
                    progress: Callable[[int, int], None] | None = None, chunk: int = 1024,
                    settle: float = mt.SETTLE_TIME, n_cycles: int | None = None,
                    steps: Mapping[str, float] | None = None, raw_out: list | None = None,
                    tip: bool | None = None) -> dict[str, np.ndarray]:
    """Metrics of ``n`` designs with a segmented fin (the contract of
    :func:`labriform.engine.fast.evaluate_points`: exactly the keys of
    ``labriform.designspace.METRICS[experiment]`` and ``"status"``). The anchored experiment
    adds ``max_tip_deflection_m`` [m] where ``tip`` is True, or, with ``tip=None``, where the
    metric registry lists it for the anchored experiment (so a sweep's fast and reference
    datasets hold the same variables). ``steps`` overrides :func:`step_settings`;
    ``raw_out``, a list, receives ``(P, G, raw)`` (tests)."""
    from ...designspace import METRICS
    from .table import design_status, design_table, metrics_from_raw
    from .warm import ensure_compiled

    why = _unsupported(fish, options, experiment)
    if why is not None:
        raise ParameterError(f"the fast engine does not cover {why}: use engine='reference'")
    pf.check_fin_options(fish.fin, fish.fluid.rho, options)
    # the rigid engine's parameter row (body, joint, gait, protocol, step counts, validity):
    # built for the same case with the rigid fin, whose columns the chain reads
    rigid = dataclasses.replace(options, fin_segments=0, fin_inertia="auto")
    P, opts = design_table(cols, n, fish=fish, gait=gait, options=rigid,
                           experiment=experiment, settle=settle, n_cycles=n_cycles,
                           steps=dict(step_settings(experiment, options.stopper, options.flow),
                                      **(steps or {})))
    valid = P[:, K.P_OK] == 1.0
    G = design_rows(cols, n, fish=fish, options=options, valid=valid)
    P[~valid, K.P_OK] = 0.0
    st = P[:, K.P_STATUS]
    st[(~valid) & (st == STATUS_CODES["ok"])] = STATUS_CODES["invalid_parameter"]
    raw = np.full((n, N_OUT), np.nan)
    # every process runs numba's cached code (.warm: fastmath sums bitwise across processes);
    # the relative flow's marches (relative_entry) have their own entry point
    pair = options.flow == "relative" and (experiment != "anchored" or bool(
        np.any(P[:, K.P_UX] != 0.0) or np.any(P[:, K.P_UY] != 0.0)))
    ensure_compiled("chainpair" if pair else "chain")
    run_rows_threaded(run_pair_rows if pair else run_rows,
                      (np.ascontiguousarray(P), np.ascontiguousarray(G)), (opts,), raw,
                      chunk=chunk, min_block=1, progress=progress)
    if raw_out is not None:
        raw_out.extend([P, G, raw])
    length = cols.get("length")
    length = (np.broadcast_to(np.asarray(length, dtype=float), (n,)) if length is not None
              else np.full(n, fish.body.length))
    out = metrics_from_raw(raw[:, :K.N_OUT], P, experiment, length)
    if tip is None:
        tip = "max_tip_deflection_m" in METRICS[experiment]
    if experiment == "anchored" and tip:
        tip = raw[:, R_TIP].copy()
        tip[P[:, K.P_OK] != 1.0] = np.nan
        out["max_tip_deflection_m"] = tip
    status = design_status(raw[:, :K.N_OUT], P, experiment)
    for v in out.values():
        v[status != STATUS_CODES["ok"]] = np.nan
    out["status"] = status
    return out
