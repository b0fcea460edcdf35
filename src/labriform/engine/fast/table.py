"""The fast engine's Python side: designs -> parameter table -> kernels -> metrics.

:func:`design_table` applies design columns to a base fish and gait with the parameter classes'
own rules (:meth:`labriform.params.Fish.replace`'s keep-kappa rule, the effective inertias of
:class:`~labriform.params.Body`, the stroke durations and peak rate of
:class:`~labriform.params.Gait`, the servo-rate check of
:class:`~labriform.params.ModelOptions`); :func:`run_table` runs the compiled kernels
(:mod:`.drivers`) chunk by chunk; :func:`metrics_from_raw` turns their raw outputs into the
experiment's metrics by :mod:`labriform.metrics`.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Mapping

import numpy as np

from ... import metrics as mt
from ...designspace import EXPERIMENTS, STATUS_CODES, canonical_name
from ...params import Body, FeatheringJoint, Fish, Gait, ModelOptions, ParameterError
from . import layout as K
from .warm import ensure_compiled
from .drivers import run_serial
from .threads import run_rows_threaded
from .finrow import fin_columns
from .orbit import ORBIT_MAXCYC

__all__ = ["supports", "evaluate_points", "design_table", "run_table", "metrics_from_raw",
           "design_status", "check_orbits", "check_transients", "check_sections",
           "kernel_inputs", "warmup", "STEP_SETTINGS", "CHUNK"]

#: Fixed-step resolution: at least ``n_power`` steps per power stroke (even, split at its
#: middle) and ``n_recovery`` per recovery, and no step longer than ``max_step`` [s]. Chosen by
#: the step-refinement study in ``tests/engine/test_fast_engine.py`` (errors ~1e-5 of the metrics).
STEP_SETTINGS = {"n_power": 24, "n_recovery": 48, "max_step": 0.01}
#: designs per kernel call (progress is reported between calls; results do not depend on it)
CHUNK = 1024
#: batches up to this size run on the calling thread (no thread start-up; same results);
#: larger ones in blocks on numba.get_num_threads() threads (:mod:`.threads`)
SERIAL_MAX = 4

#: kernel code of each registered experiment (labriform.designspace.EXPERIMENTS)
_EXPERIMENTS = {name: e.code for name, e in EXPERIMENTS.items()}


def supports(fish: Fish, options: ModelOptions, experiment: str) -> bool:
    """Whether the fast engine covers this case: every fish, option and experiment of the rigid
    fin -- every planform, ``fin_added_mass`` and ``fin_inertia`` (DESIGN §7 items 1-3) -- but
    not the segmented fin (``fin_segments >= 1``, item 4), which takes the reference path."""
    return experiment in _EXPERIMENTS and options.fin_segments == 0


# ----------------------------------------------------------------------------------------------
# designs -> parameter table

def _valid_values(name: str, vals: np.ndarray, fish: Fish, gait: Gait) -> np.ndarray:
    """Boolean mask: which values of one design column the parameter classes accept.

    Each distinct value is validated once by the parameter classes themselves (the same
    ``ParameterError`` the reference path would raise), so the fast path rejects exactly what
    :func:`labriform.designspace.design_fish_gait` rejects.
    """
    uniq, inv = np.unique(vals, return_inverse=True)
    ok = np.zeros(uniq.size, dtype=bool)
    for k, v in enumerate(uniq):
        try:
            if name == "freq":
                Gait(frequency=float(v), amplitude=gait.amplitude, pr=gait.pr)
            elif name == "amplitude":
                Gait.from_deg(gait.frequency, float(v), gait.pr)
            elif name == "pr":
                Gait(frequency=gait.frequency, amplitude=gait.amplitude, pr=float(v))
            else:
                fish.replace(**{name: float(v)})
            ok[k] = True
        except ParameterError:
            ok[k] = False
    return ok[inv.reshape(vals.shape)]


def design_table(cols: Mapping[str, np.ndarray], n: int, *, fish: Fish, gait: Gait,
                 options: ModelOptions, experiment: str, settle: float = mt.SETTLE_TIME,
                 n_cycles: int | None = None, steps: Mapping[str, float] | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Per-design parameter rows ``(n, N_PARAM)`` and the integer option vector.

    ``settle`` [s] and ``n_cycles`` set the metric window as in
    :func:`labriform.experiments.forward` (defaults: 30 s and 10 cycles; the anchored
    experiment's ``n_cycles`` defaults to 5 as in :func:`labriform.experiments.anchored`).
    ``steps`` overrides :data:`STEP_SETTINGS`.

    Applies the design columns to the base fish and gait as
    :func:`labriform.designspace.design_fish_gait` does (``K_S`` keeps the joint's ``kappa`` unless
    ``K_D`` is given; a rigid base joint becomes a feathering one when a joint parameter is
    set). Designs the parameter classes reject, or whose gait exceeds the servo rate limit,
    get ``valid = 0`` (their metrics are NaN).

    The ambient current (``Fluid.current_x, current_y``, or design columns of those names) goes
    to the columns ``current_x, current_y`` and the resolved ``body_lift`` reading to
    ``lift_crossflow`` (:mod:`.layout`); a design with a current is marched (:mod:`.drivers`).
    """
    if experiment not in _EXPERIMENTS:
        raise ParameterError(f"experiment = {experiment!r} is invalid: valid choices are "
                             f"{', '.join(_EXPERIMENTS)}")
    if options.fin_segments > 0:
        raise ParameterError(f"fin_segments = {options.fin_segments} is not covered by the fast "
                             "engine: the segmented fin runs on the reference path "
                             "(engine=reference)")
    st = dict(STEP_SETTINGS, **(steps or {}))
    named = {}
    for name, v in cols.items():
        c = canonical_name(name)
        if c in named:
            raise ParameterError(f"design parameter {c!r} given twice")
        named[c] = np.broadcast_to(np.asarray(v, dtype=float), (n,))
    valid = np.ones(n, dtype=bool)
    for c, v in named.items():
        valid &= _valid_values(c, v, fish, gait)

    def base(name):
        return np.full(n, float(fish.get(name)))

    def col(name, default):
        return named[name] if name in named else default

    body, fin, fl = fish.body, fish.fin, fish.fluid
    P = np.zeros((n, K.N_PARAM))
    P[:, K.P_RHO] = col("rho", np.full(n, fl.rho))
    P[:, K.P_CN] = col("C_n_max", np.full(n, fin.C_n_max))
    P[:, K.P_S] = col("S", np.full(n, fin.S))
    P[:, K.P_C] = col("C", np.full(n, fin.C))
    P[:, K.P_L1] = col("l1", np.full(n, fin.l1))
    P[:, K.P_MP] = col("m_p", np.full(n, fin.m_p))
    P[:, K.P_IP] = col("I_p", np.full(n, fin.I_p))
    # the joint (Fish.replace semantics)
    joint = fish.joint
    touches_joint = any(k in named for k in ("K_S", "K_D", "max_feathering"))
    if not isinstance(joint, FeatheringJoint) and touches_joint:
        joint = FeatheringJoint(name="custom")
    if isinstance(joint, FeatheringJoint):
        K_S = col("K_S", np.full(n, joint.K_S))
        if "K_D" in named:
            K_D = named["K_D"]
        elif "K_S" in named:
            K_D = np.broadcast_to(FeatheringJoint.damping_keeping_kappa(K_S, joint.K_S, joint.K_D),
                                  (n,))
        else:
            K_D = np.full(n, joint.K_D)
        lmax = col("max_feathering", np.full(n, math.inf if joint.max_feathering is None
                                             else joint.max_feathering))
        P[:, K.P_KS] = K_S
        P[:, K.P_KD] = K_D
        P[:, K.P_LMAX] = lmax
        P[:, K.P_FLEX] = 1.0
    else:
        P[:, K.P_LMAX] = math.inf
        P[:, K.P_FLEX] = 0.0
    mass = col("mass", np.full(n, body.mass))
    P[:, K.P_MX], P[:, K.P_MY], P[:, K.P_JZ] = Body.effective_inertias(
        mass, col("added_mass_x", np.full(n, body.added_mass_x)),
        col("added_mass_y", np.full(n, body.added_mass_y)), col("I_z", np.full(n, body.I_z)),
        col("added_inertia_z", np.full(n, body.added_inertia_z)))
    P[:, K.P_SA] = col("S_A", np.full(n, body.S_A))
    P[:, K.P_CD] = col("C_D", np.full(n, body.C_D))
    P[:, K.P_CL] = col("C_L", np.full(n, body.C_L))
    P[:, K.P_CM] = col("C_M", np.full(n, body.C_M))
    P[:, K.P_CP] = col("c_p", np.full(n, body.c_p))
    P[:, K.P_MASS] = mass
    # ambient current [m/s, world frame] and the resolved body_lift reading (DESIGN §7 item 5):
    # "auto" is the crossflow lift exactly where a design has a current
    ux = col("current_x", np.full(n, fl.current_x))
    uy = col("current_y", np.full(n, fl.current_y))
    P[:, K.P_UX] = ux
    P[:, K.P_UY] = uy
    if options.body_lift == "auto":
        P[:, K.P_LIFT] = ((ux != 0.0) | (uy != 0.0)).astype(float)
    else:
        P[:, K.P_LIFT] = 1.0 if options.body_lift == "crossflow" else 0.0
    # the fin beyond the paper's rectangle: planform, masses, servo-axis and strip-water terms
    # (DESIGN §7 items 1-3; the paper's fin keeps the paper's columns)
    P = fin_columns(P, named, valid, fish, options)
    freq = col("freq", np.full(n, gait.frequency))
    amp = np.radians(named["amplitude"]) if "amplitude" in named else np.full(n, gait.amplitude)
    pr = col("pr", np.full(n, gait.pr))
    with np.errstate(all="ignore"):
        T0, Tp, TR = Gait.durations(freq, pr)
        P[:, K.P_FREQ] = freq
        P[:, K.P_AMP] = amp
        P[:, K.P_PR] = pr
        P[:, K.P_T0] = T0
        P[:, K.P_TP] = Tp
        P[:, K.P_TR] = TR
        finite = np.isfinite(np.delete(P[:, :K.N_PARAM], K.P_LMAX, axis=1)).all(axis=1)
        valid &= finite
        servo = valid & ModelOptions.exceeds_rate_limit(Gait.peak_rate_of(amp, Tp, TR),
                                                        options.servo_rate_limit)
        status = np.where(valid, STATUS_CODES["ok"], STATUS_CODES["invalid_parameter"])
        status[servo] = STATUS_CODES["infeasible_servo"]
        valid &= ~servo
        kset = mt.settle_cycles(T0, float(settle))   # t1 = ceil(settle / T0) T0
        n_p = np.maximum(st["n_power"], 2 * np.ceil(Tp / (2 * st["max_step"])))
        n_r = np.maximum(st["n_recovery"], np.ceil(TR / st["max_step"]))
    n_p = 2 * np.ceil(n_p / 2)
    P[:, K.P_K] = np.where(valid, kset, 0)
    P[:, K.P_NP] = np.where(valid, n_p, 2)
    P[:, K.P_NR] = np.where(valid, n_r, 1)
    P[:, K.P_OK] = valid.astype(float)
    P[:, K.P_STATUS] = status
    P[~valid, K.P_T0] = 1.0
    opts = np.zeros(K.N_OPT, dtype=np.int64)
    opts[K.O_STOPPER] = {"reset": K.STOPPER_RESET, "contact": K.STOPPER_CONTACT}[options.stopper]
    opts[K.O_AOA] = {"paper": K.AOA_PAPER, "signed": K.AOA_SIGNED, "3d": K.AOA_3D}[options.aoa]
    opts[K.O_FLOW] = {"anchored": K.FLOW_ANCHORED, "relative": K.FLOW_RELATIVE}[options.flow]
    opts[K.O_MOMENT] = {"paper": K.MOMENT_PAPER, "full": K.MOMENT_FULL}[options.body_moment]
    opts[K.O_EXPERIMENT] = _EXPERIMENTS[experiment]
    if n_cycles is None:
        n_cycles = 5 if experiment == "anchored" else mt.N_CYCLES
    if int(n_cycles) < 1:
        raise ParameterError(f"n_cycles = {n_cycles!r} is invalid: must be an integer >= 1")
    opts[K.O_NCYCLES] = int(n_cycles)
    opts[K.O_NSPAN] = options.n_span
    opts[K.O_NCHORD] = options.n_chord
    opts[K.O_METHOD] = K.METHOD_AUTO
    opts[K.O_ORBIT_MAXCYC] = ORBIT_MAXCYC
    opts[K.O_FINADD] = {"none": K.FINADD_NONE, "strip": K.FINADD_STRIP}[options.fin_added_mass]
    opts[K.O_FININERTIA] = {"paper": K.FININ_PAPER,
                            "full": K.FININ_FULL}[options.resolved_fin_inertia()]
    return P, opts


@functools.lru_cache(maxsize=16)
def _leggauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def kernel_inputs(prm: np.ndarray, opts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What :func:`.drivers.run_design` builds for one design row before its path: the
    blade-element table ``Q`` and the ETDRK4 coefficients of the power and recovery strokes'
    regular steps ``(coef_p, coef_r)`` -- for tests and studies that call a path's kernel
    directly."""
    from .etd import EXPM_SCRATCH, N_COEF, etd_coefficients
    from .loads import quad_nodes_fin
    xs, ws = _leggauss(int(opts[K.O_NSPAN]))
    xc, wc = _leggauss(int(opts[K.O_NCHORD]))
    Q = quad_nodes_fin(prm, xs, ws, xc, wc)
    coef_p, coef_r, scratch = np.zeros(N_COEF), np.zeros(N_COEF), np.zeros(EXPM_SCRATCH)
    a21, a22 = -prm[K.P_KS] / prm[K.P_IP], -prm[K.P_KD] / prm[K.P_IP]
    etd_coefficients(a21, a22, 0.5 * prm[K.P_TP] / (int(prm[K.P_NP]) // 2), coef_p, scratch)
    etd_coefficients(a21, a22, prm[K.P_TR] / int(prm[K.P_NR]), coef_r, scratch)
    return Q, coef_p, coef_r


def run_table(P: np.ndarray, opts: np.ndarray, *, chunk: int = CHUNK,
              progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """Run the kernel over parameter rows, ``chunk`` designs per call; raw outputs ``(n, N_OUT)``.

    The first call in a process makes sure the kernels are in numba's cache, compiling them in
    a child process if not (:func:`.warm.ensure_compiled`), so that every process runs the same
    object code and results are bitwise the same across processes.
    """
    xs, ws = _leggauss(int(opts[K.O_NSPAN]))
    xc, wc = _leggauss(int(opts[K.O_NCHORD]))
    n = P.shape[0]
    out = np.full((n, K.N_OUT), np.nan)
    if n:
        ensure_compiled("serial")
    run_rows_threaded(run_serial, (np.ascontiguousarray(P),), (opts, xs, ws, xc, wc), out,
                      chunk=chunk, min_block=SERIAL_MAX, progress=progress)
    return out


def metrics_from_raw(raw: np.ndarray, P: np.ndarray, experiment: str,
                     length: np.ndarray | float = 0.15) -> dict[str, np.ndarray]:
    """The experiment's metrics (:data:`labriform.designspace.METRICS`) from raw kernel outputs.

    The same formulas as :mod:`labriform.metrics` (eqs 34-38), vectorised.
    """
    ok = P[:, K.P_OK] != 0.0
    lam_deg = np.degrees(np.maximum(0.0, raw[:, K.R_LMAX]))
    lam_deg[~ok] = np.nan
    with np.errstate(all="ignore"):
        if experiment == "forward":
            # the metrics of eqs 34-38 by the same functions as the reference path (metrics.py)
            V = raw[:, K.R_SPEED]
            W_T = raw[:, K.R_WORK]
            T0 = P[:, K.P_T0]
            Pm = W_T / T0
            out = {"speed_m_s": V, "speed_bl_s": V / length,
                   "strouhal": mt.strouhal(P[:, K.P_FREQ], P[:, K.P_AMP], P[:, K.P_S], V),
                   "efficiency": mt.mechanical_efficiency(V, W_T, P[:, K.P_RHO], P[:, K.P_SA],
                                                          P[:, K.P_CD], T0),
                   "froude_efficiency": mt.froude_efficiency(raw[:, K.R_THRUST], V, Pm),
                   "cost_of_transport": mt.cost_of_transport(Pm, P[:, K.P_MASS], V),
                   "max_feathering_deg": lam_deg}
        elif experiment == "turn":
            dpsi = raw[:, K.R_DPSI]
            out = {"turning_radius_m": mt.turning_radius(raw[:, K.R_ARC], dpsi),
                   "turning_period_s": mt.turning_period(dpsi, raw[:, K.R_DUR]),
                   "max_feathering_deg": lam_deg}
        else:
            out = {"max_feathering_deg": lam_deg, "mean_thrust_n": raw[:, K.R_THRUST].copy()}
    for v in out.values():
        v[~ok] = np.nan
    return out


#: raw outputs that must be finite for a design's run to count as a success, per experiment
_PRIMARY = {"forward": (K.R_SPEED, K.R_WORK, K.R_THRUST, K.R_LMAX),
            "turn": (K.R_DPSI, K.R_ARC, K.R_LMAX),
            "anchored": (K.R_LMAX, K.R_THRUST, K.R_WORK)}


def design_status(raw: np.ndarray, P: np.ndarray, experiment: str) -> np.ndarray:
    """Per-design :data:`labriform.designspace.STATUS_CODES` (int8) of a run of the kernels.

    The design table's verdict (``ok``, ``invalid_parameter``, ``infeasible_servo``), and
    ``integration_failure`` where a design that could run did not finish: its forcing table
    overflowed (chattering events) or its march blew up (a non-finite primary output).
    """
    status = P[:, K.P_STATUS].astype(np.int8)
    ok = status == STATUS_CODES["ok"]
    with np.errstate(invalid="ignore"):
        failed = raw[:, K.R_PATH] == K.PATH_INVALID
        for r in _PRIMARY[experiment]:
            failed |= ~np.isfinite(raw[:, r])
    status[ok & failed] = STATUS_CODES["integration_failure"]
    return status


#: designs of a map whose contact-stopper orbit is checked against the full march
ORBIT_CHECK_SAMPLE = 3


def _rerun_sample(P: np.ndarray, opts: np.ndarray, idx: np.ndarray, sample: int,
                  method: int) -> tuple[np.ndarray, np.ndarray]:
    """``sample`` of the designs ``idx`` (evenly spread over them) rerun under ``method``:
    ``(their indices, their raw outputs)``."""
    pick = idx[np.unique(np.linspace(0, idx.size - 1, min(sample, idx.size)).round().astype(int))]
    o2 = opts.copy()
    o2[K.O_METHOD] = method
    return pick, run_table(P[pick], o2)


def check_orbits(P: np.ndarray, opts: np.ndarray, raw: np.ndarray,
                 sample: int = ORBIT_CHECK_SAMPLE) -> float:
    """March a sample of the designs the fin-orbit shortcut (:mod:`.orbit`) solved, and return
    the largest relative difference of their raw outputs from the shortcut's (0 if none).

    The orbit the shortcut accepts is by construction the one a march from rest reaches (it is
    that march, stopped once the fin's cycle repeats); this check holds every map to it.
    """
    idx = np.flatnonzero(np.isfinite(raw[:, K.R_FINCYC]) & (P[:, K.P_OK] == 1.0))
    if idx.size == 0:
        return 0.0
    pick, march = _rerun_sample(P, opts, idx, sample, K.METHOD_INTEGRATE)
    worst = 0.0
    turn = opts[K.O_EXPERIMENT] == K.EXP_TURN
    cols = [K.R_DPSI, K.R_ARC] if turn else [K.R_SPEED]
    cols += [K.R_WORK, K.R_THRUST]
    with np.errstate(all="ignore"):
        for c in cols:
            a, b = raw[pick, c], march[:, c]
            m = np.isfinite(a) | np.isfinite(b)
            if m.any():
                d = np.abs(a[m] - b[m]) / np.maximum(np.abs(b[m]), 1e-9)
                worst = max(worst, float(np.nanmax(np.where(np.isnan(d), np.inf, d))))
        lam = np.abs(raw[pick, K.R_LMAX] - march[:, K.R_LMAX])
        worst = max(worst, float(np.nanmax(lam)) if np.isfinite(lam).any() else 0.0)
    return worst


#: the shortcut and the march may differ by the march's own conditioning (events over 30 s:
#: up to ~3e-4 of a metric); beyond this the map is marched instead, with a warning
ORBIT_CHECK_TOL = 1e-3

#: designs of a map whose extrapolated transient is checked against the full replay
TRANSIENT_CHECK_SAMPLE = 3
#: the extrapolated transient holds the window start to 1e-7 of the steady state
#: (:data:`.periodic.EXTRAP_TOL`), the window's metrics follow within ~10x; a metric further
#: than this from the full replay on the sample sends the whole map to the full replay, with a
#: warning
TRANSIENT_CHECK_TOL = 1e-5


def check_transients(P: np.ndarray, opts: np.ndarray, raw: np.ndarray,
                     sample: int = TRANSIENT_CHECK_SAMPLE) -> float:
    """Replay in full (``METHOD_REPLAY``) a sample of the designs whose transient was
    extrapolated (:mod:`.periodic` notes: fewer settling cycles replayed than the window start
    needs), and return the largest relative difference of their body metrics (0 if none)."""
    k_left = P[:, K.P_K] - np.nan_to_num(raw[:, K.R_FINCYC], nan=0.0)
    with np.errstate(invalid="ignore"):
        extrap = raw[:, K.R_REPLAY] < k_left
    idx = np.flatnonzero(extrap & (P[:, K.P_OK] == 1.0))
    if idx.size == 0:
        return 0.0
    pick, full = _rerun_sample(P, opts, idx, sample, K.METHOD_REPLAY)
    cols = [K.R_DPSI, K.R_ARC] if opts[K.O_EXPERIMENT] == K.EXP_TURN else [K.R_SPEED]
    worst = 0.0
    with np.errstate(all="ignore"):
        for c in cols:
            a, b = raw[pick, c], full[:, c]
            d = np.abs(a - b) / np.maximum(np.abs(b), 1e-12)
            worst = max(worst, float(np.max(np.where(np.isnan(d), np.inf, d))))
    return worst


#: designs of a map whose section-map shortcut (relative flow, :mod:`.coupled`) is checked
#: against the full march
SECTION_CHECK_SAMPLE = 3
#: the section map holds each window sum to 1e-6 of itself (:data:`.coupled.INTERP_TOL`);
#: a sampled design further than this from its march sends the whole map to the march
SECTION_CHECK_TOL = 1e-5


def check_sections(P: np.ndarray, opts: np.ndarray, raw: np.ndarray,
                   sample: int = SECTION_CHECK_SAMPLE) -> float:
    """March (``METHOD_INTEGRATE``) a sample of the designs the section map solved
    (:mod:`.coupled`) and return the largest relative difference of their raw outputs (0 if
    none); the largest feathering angle is compared in radians."""
    idx = np.flatnonzero((raw[:, K.R_PATH] == K.PATH_SECTION) & (P[:, K.P_OK] == 1.0))
    if idx.size == 0:
        return 0.0
    pick, march = _rerun_sample(P, opts, idx, sample, K.METHOD_INTEGRATE)
    worst = 0.0
    with np.errstate(all="ignore"):
        # the speed floored by a thousandth of the mean |V| (the window's arc / duration), so
        # that a design of almost no net speed is not held to its round-off
        vabs = march[:, K.R_ARC] / march[:, K.R_DUR]
        for c in (K.R_SPEED, K.R_WORK, K.R_THRUST, K.R_ARC):
            a, b = raw[pick, c], march[:, c]
            floor = 1e-3 * vabs if c == K.R_SPEED else 1e-12
            d = np.abs(a - b) / np.maximum(np.abs(b), floor)
            worst = max(worst, float(np.max(np.where(np.isnan(d), np.inf, d))))
        lam = np.abs(raw[pick, K.R_LMAX] - march[:, K.R_LMAX])
        worst = max(worst, float(np.max(np.where(np.isnan(lam), np.inf, lam))))
    return worst


def evaluate_points(cols: Mapping[str, np.ndarray], n: int, *, fish: Fish, gait: Gait,
                    options: ModelOptions, experiment: str,
                    progress: Callable[[int, int], None] | None = None,
                    chunk: int = CHUNK, settle: float = mt.SETTLE_TIME,
                    n_cycles: int | None = None) -> dict[str, np.ndarray]:
    """Metrics of ``n`` designs given column-wise (the contract of :mod:`labriform.sweep`).

    Returns ``{metric: array (n,)}`` with exactly the keys of
    ``labriform.designspace.METRICS[experiment]``, plus ``"status"``: an int8 array of
    :data:`labriform.designspace.STATUS_CODES` (:func:`design_status`); every metric is NaN
    where the status is not ``ok``. ``progress`` is called as ``progress(done, n)`` after every
    ``chunk`` designs. ``settle`` and ``n_cycles`` are the protocol's, as in
    :func:`labriform.experiments.forward`.
    """
    P, opts = design_table(cols, n, fish=fish, gait=gait, options=options, experiment=experiment,
                           settle=settle, n_cycles=n_cycles)
    raw = run_table(P, opts, chunk=chunk, progress=progress)

    def fall_back(worst, tol, what, method):
        # a shortcut that a sampled full run contradicts is not used for this map
        nonlocal opts, raw
        if worst <= tol:
            return
        import warnings
        warnings.warn(f"the {what} differs from the full run by {worst:.2g} (relative) on a "
                      f"sample of this map: running every design in full", RuntimeWarning,
                      stacklevel=3)
        opts = opts.copy()
        opts[K.O_METHOD] = method
        raw = run_table(P, opts, chunk=chunk)

    fall_back(check_transients(P, opts, raw), TRANSIENT_CHECK_TOL, "extrapolated transient",
              K.METHOD_REPLAY)
    fall_back(check_sections(P, opts, raw), SECTION_CHECK_TOL,
              "relative flow's section-map shortcut", K.METHOD_INTEGRATE)
    if options.stopper == "contact" and options.flow == "anchored" and experiment != "anchored":
        fall_back(check_orbits(P, opts, raw), ORBIT_CHECK_TOL,
                  "contact stopper's fin-orbit shortcut", K.METHOD_INTEGRATE)
    length = cols.get("length")
    length = (np.broadcast_to(np.asarray(length, dtype=float), (n,)) if length is not None
              else np.full(n, fish.body.length))
    out = metrics_from_raw(raw, P, experiment, length)
    status = design_status(raw, P, experiment)
    for v in out.values():
        v[status != STATUS_CODES["ok"]] = np.nan
    out["status"] = status
    return out


def warmup() -> float:
    """Compile (or load from numba's cache) every kernel path; returns the seconds it took."""
    t = time.perf_counter()
    fish = Fish()
    for experiment in _EXPERIMENTS:
        for opt in (ModelOptions(), ModelOptions(stopper="contact")):
            evaluate_points({"freq": np.array([2.0])}, 1, fish=fish, gait=Gait(), options=opt,
                            experiment=experiment)
    return time.perf_counter() - t
