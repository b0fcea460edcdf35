"""The fast engine's segmented flexible fin (DESIGN §7 item 4; engine/fast/chain.py,
chainstep.py, flexfin.py).

Physics by invariants and limits: free vibration without water (with or without the strip
water's inertia) conserves the chain's energy to the integrator's order; the static
cantilever (a test-only uniform load applied to the chain) reproduces Euler-Bernoulli's
q L^4 / 8 E I within 1 % at N = 16 and converges as 1/N^2; the equations of motion against a
second derivation (the Lagrangian differentiated numerically; the strip water's terms against
its kinetic energy differentiated numerically); the momentum channels against
labriform.fin.momenta; the blade-element rule's exactness on a kinked chord table; the
time-step refinement of the default settings; a stiff fin tends to the rigid plate under
the full inertia at the rate 1/E_f; the stopper's impulse removes energy >= 0 and keeps the
bending momenta; results are bitwise the same whatever the batch.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from numba import njit

from labriform.engine import fast
from labriform.engine.fast import chain as ch
from labriform.engine.fast import chainstep as cs
from labriform.engine.fast import flexfin as ff
from labriform.engine.fast import layout as K
from labriform.engine.fast.table import design_table
from labriform.params import (
    FeatheringJoint,
    Fish,
    Gait,
    ModelOptions,
    RigidJoint,
)


def _rows(fish: Fish, N: int, *, water: bool = True, servo: bool = True, q_test: float = 0.0,
          added_mass: str = "none"):
    """(G, prm, opts) of one design: the chain row and the rigid engine's parameter row
    (``water`` False: no blade-element loads; the strip water, ``added_mass``, stays)."""
    opt = ModelOptions(fin_segments=N, fin_added_mass=added_mass)
    # the rigid engine's row (body, joint, gait) is built for the rigid fin, as flexfin does
    P, opts = design_table({}, 1, fish=fish, gait=Gait(), options=ModelOptions(),
                           experiment="anchored", steps=ff.STEP_SETTINGS)
    prm = P[0].copy()
    if not water:
        prm[K.P_RHO] = 0.0
    if not servo:
        prm[K.P_AMP] = 0.0
    return ff.chain_row(fish.fin, fish.fluid.rho, opt, q_test=q_test), prm, opts


@njit(cache=True)
def _free_run(G, prm, opts, q, qd, h, nsteps, Phi, Psi, mu, cd, coef):
    """March the free chain (Lambda a coordinate) ``nsteps`` steps in the recovery stroke's
    servo law; return the largest energy change relative to the start."""
    N = int(G[0])
    ws = cs.new_chain(N)
    q1 = np.zeros(N + 1)
    qd1 = np.zeros(N + 1)
    Fst = np.zeros((4, 8))
    E0 = cs.energy(G, prm, q, qd, ws)
    worst = 0.0
    for k in range(nsteps):
        cs.chain_step(G, prm, opts, 1, k * h, h, True, Phi, Psi, mu, cd, coef, q, qd, q1, qd1,
                      Fst, 2.0, ws, np.zeros((0, K.N_BODY)))
        q[:] = q1
        qd[:] = qd1
        worst = max(worst, abs(cs.energy(G, prm, q, qd, ws) - E0))
    return worst / E0


@pytest.mark.parametrize("added_mass", ["none", "strip"])
def test_free_vibration_conserves_energy_to_fourth_order(added_mass):
    # no blade-element loads, servo at rest, no dampers: T + V is conserved; ETDRK4's error ~
    # h^4. With the strip water (potential flow: conservative) T holds the water's kinetic
    # energy in the mass matrix, and only the Kirchhoff loads consistent with it (the
    # velocity terms of chain_forces) conserve it
    fish = Fish()
    fish = replace(fish, fin=replace(fish.fin, kappa_f=0.0),
                   joint=FeatheringJoint(K_S=1.31e-4, K_D=0.0))
    N = 4
    G, prm, opts = _rows(fish, N, water=False, servo=False, added_mass=added_mass)
    assert (G[ch.G_STRIP] != 0.0) == (added_mass == "strip")
    _, sysd, _ = ff.chain_setup(G, prm)
    Phi, Psi, mu, cd = sysd[4:]
    errs = []
    for h in (2.5e-4, 1.25e-4, 6.25e-5):
        q = np.zeros(N + 1)
        qd = np.zeros(N + 1)
        q[0] = 0.3
        q[1:] = 0.02
        qd[0] = 1.0
        coef = cs.modal_coefficients(mu, cd, h, N + 1)
        errs.append(_free_run(G, prm, opts, q, qd, h, round(0.2 / h), Phi, Psi, mu, cd,
                              coef))
    assert errs[-1] < 1e-9
    for a, b in itertools.pairwise(errs):
        assert a / b > 10.0           # order 4: 16 per halving


def _cantilever_tip(N: int, qload: float) -> float:
    # the chain straight, at rest, no water, no servo motion: f = Q_load at theta = 0, so the
    # linear static deflection is theta = K^-1 Q (the springs are diagonal)
    fish = Fish(joint=RigidJoint())
    G, prm, _opts = _rows(fish, N, water=False, servo=False, q_test=qload)
    ws = cs.new_chain(N)
    Mm, f, _qdd, _Lw, wk, eg, sums, chn = ws[:8]
    q = np.zeros(N + 1)
    ch.mass_matrix(G, prm[K.P_L1], q, Mm, wk, eg)
    ch.chain_forces(G, prm, 0, 1.0, 0.0, 1.0, 0.0, 0.0, q, q, f, chn, wk, sums, False, 0.0,
                    0.0, 0.0)
    k = np.array([G[ch.G_SEG + ch.SB * s + ch.B_K] for s in range(N)])
    theta = f[1:] / k
    ds = fish.fin.S / N
    return float(np.sum(ds * np.cumsum(theta)))


def test_static_cantilever_matches_euler_bernoulli_and_converges_as_one_over_n_squared():
    fin = Fish().fin
    qload = 1e-3                                              # N/m, linear regime
    EI = fin.E_f * fin.C * fin.h_f ** 3 / 12.0
    exact = qload * fin.S ** 4 / (8.0 * EI)
    err = {N: abs(_cantilever_tip(N, qload) / exact - 1.0) for N in (4, 8, 16, 32)}
    assert err[16] < 0.01
    for N in (4, 8, 16):
        assert 3.5 < err[N] / err[2 * N] < 4.5                # 1/N^2


def _dalembert_residual(G, prm, q, qd, qdd, gam, gd, gdd):
    """Residual of d'Alembert's principle for the chain (independent of the kernel's
    Kane/recursive form): mass points on a Gauss grid of each segment's plate, positions in
    the BODY frame from the shared chain conventions (eqs 8-10 and the bending angles), their
    accelerations by a second difference along ``q(t) = q + qd t + qdd t^2/2``, ``gamma(t) =
    gam + gd t + gdd t^2/2``, the Jacobians ``dr/dq_j`` by central differences:
    ``sum_i m_i a_i . dr_i/dq_j + I_ex Lambda_ddot delta_j0 + k_j q_j + d_j qd_j`` (no water).
    Returns (residual, the springs' generalised force for scale)."""
    N = int(G[ch.G_N])
    ds = G[ch.G_DS]
    l1 = prm[K.P_L1]
    fin = Fish().fin
    xu, wu = np.polynomial.legendre.leggauss(6)
    sigma = G[ch.G_SEG + ch.B_M] / (fin.C * ds)
    u = 0.5 * ds * (xu + 1.0)
    c = 0.5 * fin.C * (xu + 1.0)
    U, Cc = (a.ravel() for a in np.meshgrid(u, c, indexing="ij"))
    W = np.tile((np.outer(0.5 * ds * wu, 0.5 * fin.C * wu) * sigma).ravel(), N)

    def pos(qq, g):
        th = np.cumsum(qq[1:])
        cg, sg, cL, sL = math.cos(g), math.sin(g), math.cos(qq[0]), math.sin(qq[0])
        m = np.array([cg, sg, 0.0])
        n = np.array([sg * cL, -cg * cL, -sL])
        p = np.array([-sg * sL, cg * sL, -cL])
        out, hinge = [], l1 * m
        for k in range(N):
            mk = math.cos(th[k]) * m + math.sin(th[k]) * n
            out.append(hinge + U[:, None] * mk + Cc[:, None] * p)
            hinge = hinge + ds * mk
        return np.concatenate(out)

    def at(t):
        return pos(q + qd * t + 0.5 * qdd * t * t, gam + gd * t + 0.5 * gdd * t * t)

    def second_difference(dt):
        return (at(dt) - 2.0 * at(0.0) + at(-dt)) / dt ** 2

    # the second difference's error ~ dt^2: Richardson's extrapolation leaves ~dt^4
    acc = (4.0 * second_difference(5e-5) - second_difference(1e-4)) / 3.0
    res = np.zeros(N + 1)
    for j in range(N + 1):
        e = np.zeros(N + 1)
        e[j] = 1e-6
        J = (pos(q + e, gam) - pos(q - e, gam)) / 2e-6
        res[j] = np.sum(W * np.sum(acc * J, axis=1))
    res[0] += G[ch.G_IEX] * qdd[0]
    kk = np.array([prm[K.P_KS]] + [G[ch.G_SEG + ch.SB * s + ch.B_K] for s in range(N)])
    dd = np.array([prm[K.P_KD]] + [G[ch.G_SEG + ch.SB * s + ch.B_D] for s in range(N)])
    return res + kk * q + dd * qd, np.abs(kk * q).max()


@pytest.mark.parametrize("N", [1, 3])
def test_equations_of_motion_satisfy_dalembert_with_numerical_accelerations(N):
    # the kernel's mass matrix and d'Alembert loads (Kane's form, recursive, in the fin frame)
    # against point accelerations differentiated numerically in the body frame: the servo's
    # gamma_dot, gamma_ddot (the full inertia's terms), Coriolis and centrifugal terms
    fish = Fish()
    G, prm, _opts = _rows(fish, N, water=False)
    rng = np.random.default_rng(N)
    q = np.concatenate([[0.4], rng.normal(0.0, 0.15, N)])
    qd = np.concatenate([[3.0], rng.normal(0.0, 4.0, N)])
    gam, gd, gdd = 1.2, 5.0, -40.0
    ws = cs.new_chain(N)
    Mm, f, qdd, Lw, wk, eg, sums, chn = ws[:8]
    ch.mass_matrix(G, prm[K.P_L1], q, Mm, wk, eg)
    ch.chain_forces(G, prm, 0, 1.0, math.cos(gam), math.sin(gam), gd, gdd, q, qd, f, chn, wk,
                    sums, False, 0.0, 0.0, 0.0)
    cs.solve_active(Mm, f, 0, N + 1, qdd, Lw)
    res, springs = _dalembert_residual(G, prm, q, qd, qdd.copy(), gam, gd, gdd)
    scale = max(springs, np.abs(Mm @ qdd).max())     # the largest term of the balance
    assert np.max(np.abs(res)) < 1e-5 * scale
    # ... and the residual is not small by accident: 1 % off in q_ddot is seen
    res2, _ = _dalembert_residual(G, prm, q, qd, 1.01 * qdd, gam, gd, gdd)
    assert np.max(np.abs(res2)) > 1e-3 * scale


def _strip_lagrange(N, rho, C, S, l1, q, qd, qdd, gam, gd, gdd):
    """Lagrange's terms ``d/dt dT/dqdot - dT/dq`` of the strip water's kinetic energy (DESIGN
    §7 item 2: ``T = sum 1/2 mu2 w^2 + 1/2 mu4 varpi^2``, ``w`` the mid-chord's normal
    velocity, ``varpi = -(dp/dt) . n_k``) of a rectangular chain, from the positions alone:
    velocities by the complex step of the body-frame positions (exact), ``dT/dq`` by central
    differences, ``d/dt`` by central differences along ``q + qd t + qdd t^2/2`` with
    Richardson's extrapolation. Independent of the kernel's Kirchhoff form."""
    ds = S / N
    xu, wu = np.polynomial.legendre.leggauss(4)
    u = 0.5 * ds * (xu + 1.0)
    mu2 = rho * np.pi * C * C / 4.0 * 0.5 * ds * wu
    mu4 = rho * np.pi * C ** 4 / 128.0 * 0.5 * ds * wu

    def geometry(x):
        # x = (Lambda, theta_1..theta_N, gamma), real or complex: mid-chord points, the
        # segments' normals, the chord direction p (eqs 8-10 and the bending angles)
        cg, sg, cL, sL = np.cos(x[-1]), np.sin(x[-1]), np.cos(x[0]), np.sin(x[0])
        m = np.array([cg, sg, 0.0 * cg])
        n = np.array([sg * cL, -cg * cL, -sL])
        p = np.array([-sg * sL, cg * sL, -cL])
        th = np.cumsum(x[1:N + 1])
        hinge, mids, nrm = l1 * m, [], []
        for k in range(N):
            mk = np.cos(th[k]) * m + np.sin(th[k]) * n
            mids.append(hinge + u[:, None] * mk + 0.5 * C * p)
            nrm.append(np.broadcast_to(-np.sin(th[k]) * m + np.cos(th[k]) * n, (u.size, 3)))
            hinge = hinge + ds * mk
        return np.concatenate(mids), np.concatenate(nrm), p

    def parts(qq, qqd, g, gdot):
        x = np.concatenate([qq, [g]])
        xd = np.concatenate([qqd, [gdot]])
        r0, nk, _p = geometry(x)
        Jr, Jp = [], []
        for j in range(x.size):
            e = np.zeros(x.size, dtype=complex)
            e[j] = 1e-30j
            rj, _, pj = geometry(x + e)
            Jr.append(rj.imag / 1e-30)
            Jp.append(pj.imag / 1e-30)
        nk = nk.real
        gw = np.stack([np.sum(nk * Jr[j], axis=1) for j in range(x.size)])   # dw/dxdot
        gp = np.stack([-np.sum(nk * Jp[j][None, :], axis=1) for j in range(x.size)])
        w = xd @ gw
        vp = xd @ gp
        T = 0.5 * np.sum(np.tile(mu2, N) * w * w + np.tile(mu4, N) * vp * vp)
        dT = gw @ (np.tile(mu2, N) * w) + gp @ (np.tile(mu4, N) * vp)
        return T, dT[:N + 1]

    def momenta_at(t):
        return parts(q + qd * t + 0.5 * qdd * t * t, qd + qdd * t,
                     gam + gd * t + 0.5 * gdd * t * t, gd + gdd * t)[1]

    def rate(dt):
        return (momenta_at(dt) - momenta_at(-dt)) / (2.0 * dt)

    ddt = (4.0 * rate(5e-5) - rate(1e-4)) / 3.0
    dq = np.zeros(N + 1)
    for j in range(N + 1):
        e = np.zeros(N + 1)
        e[j] = 1e-5
        dq[j] = (parts(q + e, qd, gam, gd)[0] - parts(q - e, qd, gam, gd)[0]) / 2e-5
    return ddt - dq


@pytest.mark.parametrize("N", [1, 3])
def test_strip_water_loads_are_the_lagrange_terms_of_its_kinetic_energy(N):
    # the kernel's strip water (engine/fast/chain.py: the mass matrix's water block and
    # Kirchhoff's -dP/dt, -(dH/dt + v x P) per strip) against the Lagrangian of T_strip
    # differentiated numerically, with the servo turning (gamma_dot, gamma_ddot) and the chain
    # feathered and bent: the same solid with and without the water, so the difference of the
    # kernel's equations is the water's alone
    fish = Fish()
    Gs, prm, _opts = _rows(fish, N, water=False, added_mass="strip")
    Gn = Gs.copy()
    Gn[ch.G_STRIP] = 0.0
    rng = np.random.default_rng(10 + N)
    q = np.concatenate([[0.4], rng.normal(0.0, 0.15, N)])
    qd = np.concatenate([[3.0], rng.normal(0.0, 4.0, N)])
    gam, gd, gdd = 1.2, 5.0, -40.0
    fin = fish.fin
    # q_ddot = 0 isolates the velocity terms (Coriolis, centrifugal, Munk, the servo's);
    # then the mass matrix's water block joins (~20x larger here)
    for qdd in (np.zeros(N + 1), np.concatenate([[-200.0], rng.normal(0.0, 300.0, N)])):
        E = []
        for G in (Gs, Gn):
            ws = cs.new_chain(N)
            Mm, f, _qdd, _Lw, wk, eg, sums, chn = ws[:8]
            ch.mass_matrix(G, prm[K.P_L1], q, Mm, wk, eg)
            ch.chain_forces(G, prm, 0, 1.0, math.cos(gam), math.sin(gam), gd, gdd, q, qd, f,
                            chn, wk, sums, False, 0.0, 0.0, 0.0)
            E.append(Mm @ qdd - f)
        kernel = E[0] - E[1]
        lag = _strip_lagrange(N, fish.fluid.rho, fin.C, fin.S, prm[K.P_L1], q, qd, qdd, gam,
                              gd, gdd)
        scale = np.abs(lag).max()
        assert scale > 1e-5                   # the water's terms are not negligible here
        assert np.max(np.abs(kernel - lag)) < 1e-6 * scale, (kernel, lag)


@pytest.mark.parametrize("N,added_mass", [(1, "none"), (3, "none"), (1, "strip"),
                                          (3, "strip")])
def test_momentum_channels_equal_the_reference_momenta(N, added_mass):
    # the fins' momentum and its z moment about the servo base, which the momentum-form body
    # folds in (its jumps the body's impulses): the kernel's recursion (segments with their
    # spin, the strip water's P and its pitch water's H) against labriform.fin.momenta's
    # mass points and strips, at a bent, feathered state with the servo turning
    from labriform import fin as fin_mod
    fish = Fish()
    G, prm, _opts = _rows(fish, N, added_mass=added_mass)
    opt = ModelOptions(fin_segments=N, fin_added_mass=added_mass)
    geo = fin_mod.geometry(fish.fin, fish.fluid.rho, opt.n_span, opt.n_chord, N, "full",
                           added_mass)
    rng = np.random.default_rng(N)
    q = np.concatenate([[0.4], rng.normal(0.0, 0.15, N)])
    qd = np.concatenate([[3.0], rng.normal(0.0, 4.0, N)])
    gam, gd = 1.2, 5.0
    ref = fin_mod.momenta(geo, gam, gd, q, qd)
    ws = cs.new_chain(N)
    Mm, f, _qdd, _Lw, wk, eg, sums, chn = ws[:8]
    ch.mass_matrix(G, prm[K.P_L1], q, Mm, wk, eg)
    ch.chain_forces(G, prm, 0, 1.0, math.cos(gam), math.sin(gam), gd, 0.0, q, qd, f, chn, wk,
                    sums, False, 0.0, 0.0, 0.0)
    assert chn[ch.C_WX] == pytest.approx(ref["P"][0], rel=1e-12)
    assert chn[ch.C_WY] == pytest.approx(ref["P"][1], rel=1e-12)
    assert chn[ch.C_HZ] == pytest.approx(ref["Lz"], rel=1e-12)
    # the momentum-only recursion (the body velocity the relative flow's fins see)
    mom = ch.chain_momenta(G, prm, math.cos(gam), math.sin(gam), gd, q, qd, wk)
    assert mom == pytest.approx((ref["P"][0], ref["P"][1], ref["Lz"]), rel=1e-12)


def test_stopper_impulse_keeps_bending_momenta_and_removes_energy():
    N = 4
    G, prm, _opts = _rows(Fish(), N, water=False, servo=False)
    ws = cs.new_chain(N)
    Mm, _f, _qdd, Lw, wk, eg = ws[:6]
    rng = np.random.default_rng(3)
    q = np.concatenate([[0.0], rng.normal(0.0, 0.1, N)])
    qd = np.concatenate([[-5.0], rng.normal(0.0, 3.0, N)])
    ch.mass_matrix(G, prm[K.P_L1], q, Mm, wk, eg)
    M = Mm.copy()
    p_before = M @ qd
    E_before = 0.5 * qd @ M @ qd
    qd2 = qd.copy()
    removed = cs.stop_impulse(Mm, qd2, N + 1, ws[12], ws[13], Lw)
    assert qd2[0] == 0.0
    np.testing.assert_allclose((M @ qd2)[1:], p_before[1:], rtol=0, atol=1e-12 * np.abs(p_before).max())
    E_after = 0.5 * qd2 @ M @ qd2
    assert removed > 0.0
    assert abs(E_before - E_after - removed) < 1e-12 * E_before


def _eval(N, exp, freq, *, stopper="reset", fish=None, steps=None, **fin):
    fish = fish or Fish()
    if fin:
        fish = replace(fish, fin=replace(fish.fin, **fin))
    opt = ModelOptions(fin_segments=N, stopper=stopper)
    return ff.evaluate_points({"freq": np.atleast_1d(np.asarray(freq, dtype=float))},
                              np.size(freq), fish=fish, gait=Gait(), options=opt,
                              experiment=exp, steps=steps, tip=True)


_KEYS = {"forward": ("speed_m_s", "efficiency", "max_feathering_deg"),
         "anchored": ("max_feathering_deg", "mean_thrust_n", "max_tip_deflection_m")}


@pytest.mark.parametrize("stopper", ["reset", "contact"])
@pytest.mark.parametrize("exp", ["forward", "anchored"])
def test_time_step_refinement_of_the_default_settings(exp, stopper):
    # ETDRK4 with events: each halving of the step shrinks the metrics' change (order >= 2.5
    # measured: 3-6); the default settings are within 1e-4 of a run with 8x the steps
    # (relative to each metric's largest value over the designs: a speed near 0 m/s is
    # compared with the others' scale)
    freq = np.array([1.0, 2.0])
    base = ff.step_settings(exp, stopper)

    def run(m):
        st = {k: (v * m if k != "max_step" else v / m) for k, v in base.items()}
        r = _eval(4, exp, freq, stopper=stopper, steps=st)
        return np.stack([r[k] for k in _KEYS[exp]])

    ref = run(8)
    scale = np.nanmax(np.abs(ref), axis=1, keepdims=True)
    d1 = np.nanmax(np.abs(run(1) - ref) / scale)
    d2 = np.nanmax(np.abs(run(2) - ref) / scale)
    assert d1 < 1e-4
    assert d2 < d1 / 4.0


def test_a_stiff_fin_tends_to_the_rigid_plate_at_the_rate_one_over_E():
    # E_f -> large: the chain locks into the rigid plate under the full inertia (DESIGN §7
    # item 3); the gap to the locked chain closes as 1/E_f (~10 per decade, measured from
    # 1e4 x the paper's modulus on; below, the deflection's higher powers add), and the locked
    # 4-segment chain is the rigid plate of one locked segment up to their blade-element
    # rules (2 points on each of 4 segments vs 8 on one: measured 5e-5)
    freq = 2.0
    base = Fish().fin.E_f

    def metrics(N, scale):
        r = _eval(N, "anchored", freq, E_f=base * scale)
        return np.concatenate([r["max_feathering_deg"], r["mean_thrust_n"]])

    locked = metrics(4, 1e9)
    gaps = [np.max(np.abs(metrics(4, s) - locked) / np.abs(locked)) for s in (1e4, 1e5, 1e6)]
    for a, b in itertools.pairwise(gaps):
        assert 7.0 < a / b < 13.0
    assert np.max(np.abs(locked - metrics(1, 1e9)) / np.abs(locked)) < 1e-4


@pytest.mark.parametrize("stopper", ["reset", "contact"])
@pytest.mark.parametrize("exp", ["forward", "turn"])
def test_the_fin_orbit_shortcut_equals_the_whole_protocol_marched(exp, stopper):
    # from the fin's orbit on (its cycle-start state repeating to ORBIT_TOL), its last cycle is
    # every later cycle's table; marching the fin through the whole protocol instead
    # (METHOD_INTEGRATE) changes no metric by more than ~ORBIT_TOL_RESET (reset stopper) or
    # ~ORBIT_TOL (contact) (measured <= 2e-7)
    freq = np.array([0.7, 1.0, 1.5, 2.0, 2.6])
    opt = ModelOptions(fin_segments=4, stopper=stopper)
    raw: list = []
    ff.evaluate_points({"freq": freq}, freq.size, fish=Fish(), gait=Gait(), options=opt,
                       experiment=exp, raw_out=raw)
    P, G, short = raw
    assert np.isfinite(short[:, K.R_FINCYC]).sum() >= 3       # the orbit was found and used
    rigid = replace(opt, fin_segments=0)
    _, opts = design_table({"freq": freq}, freq.size, fish=Fish(), gait=Gait(), options=rigid,
                           experiment=exp, steps=ff.step_settings(exp, stopper))
    opts[K.O_METHOD] = K.METHOD_INTEGRATE
    marched = np.full_like(short, np.nan)
    ff.run_rows(P, G, opts, marched)
    assert np.isnan(marched[:, K.R_FINCYC]).all()
    cols = ([K.R_DPSI, K.R_ARC] if exp == "turn" else [K.R_SPEED]) + [K.R_WORK, K.R_THRUST,
                                                                      K.R_LMAX, ff.R_TIP]
    rel = np.abs(short[:, cols] - marched[:, cols]) / np.abs(marched[:, cols]).max(axis=0)
    assert rel.max() < 2e-6, rel.max(axis=0)


def test_results_do_not_depend_on_the_batch():
    f = np.array([1.0, 1.3, 1.7, 2.0, 1.1, 1.9, 1.5, 1.2])
    opt = ModelOptions(fin_segments=2, stopper="contact")
    kw = {"fish": Fish(), "gait": Gait(), "options": opt, "experiment": "forward"}
    whole = ff.evaluate_points({"freq": f}, f.size, **kw)
    one = ff.evaluate_points({"freq": f[5:6]}, 1, **kw)
    chunked = ff.evaluate_points({"freq": f}, f.size, chunk=3, **kw)
    for k in whole:
        assert whole[k][5] == one[k][0] or (np.isnan(whole[k][5]) and np.isnan(one[k][0]))
        np.testing.assert_array_equal(whole[k], chunked[k])


def test_swept_fin_parameters_equal_the_fins_own():
    # E_f, h_f (springs) and C (geometry) as design columns: each design equals the run of the
    # fish with that fin, bitwise
    opt = ModelOptions(fin_segments=3)
    cols = {"E_f": np.array([1e9, 4e9]), "h_f": np.array([4e-4, 6e-4]),
            "C": np.array([0.02, 0.018])}
    kw = {"gait": Gait(), "options": opt, "experiment": "anchored", "tip": True}
    swept = ff.evaluate_points(cols, 2, fish=Fish(), **kw)
    for i in range(2):
        fish = Fish()
        fish = replace(fish, fin=replace(fish.fin, E_f=cols["E_f"][i], h_f=cols["h_f"][i],
                                         C=cols["C"][i]))
        own = ff.evaluate_points({}, 1, fish=fish, **kw)
        for k in own:
            assert swept[k][i] == own[k][0], k


def test_rigid_joint_holds_lambda_and_a_flexible_fin_bends():
    a = _eval(4, "anchored", 2.0, fish=Fish(joint=RigidJoint()))
    assert a["max_feathering_deg"][0] == 0.0
    assert a["max_tip_deflection_m"][0] > 1e-5


@pytest.mark.parametrize("N", [1, 2, 3])
def test_the_blade_elements_integrate_a_kinked_chord_table_exactly(N):
    # a table planform's chord is piecewise linear: Gauss points on each piece between its
    # kinks (the reference's rule, labriform.fin.geometry) integrate the area and the first
    # and second span moments exactly, both on the 2-D rule and on the span rule; one rule
    # across a kink (the chain's rule before) missed them by ~1e-3
    fish = Fish()
    fish = replace(fish, fin=replace(fish.fin, planform="table",
                                     chord_table=((0.0, 0.018), (0.02, 0.024), (0.035, 0.01))))
    G = ff.chain_row(fish.fin, fish.fluid.rho, ModelOptions(fin_segments=N))
    ds = G[ch.G_DS]
    nq2, nq1 = int(G[ch.G_NQ2]), int(G[ch.G_NQ1])
    o2 = ch.G_SEG + ch.SB * N
    o1 = o2 + 3 * nq2 * N
    pts = G[o2:o1].reshape(N, 3, nq2).transpose(0, 2, 1)     # (columns u, c, w per segment)
    span = G[o1:o1 + 4 * nq1 * N].reshape(N, nq1, 4)
    s2 = pts[:, :, 0] + ds * np.arange(N)[:, None]
    s1 = span[:, :, 0] + ds * np.arange(N)[:, None]
    sk, ck = np.array(fish.fin.chord_table).T
    for k in range(3):
        # int c(s) s^k ds over the piecewise-linear chord, in closed form per piece
        exact = sum(_piecewise_moment(a, b, ca, cb, k)
                    for a, b, ca, cb in zip(sk[:-1], sk[1:], ck[:-1], ck[1:]))
        assert np.sum(pts[:, :, 2] * s2 ** k) == pytest.approx(exact, rel=1e-12)
        assert np.sum(span[:, :, 1] * s1 ** k) == pytest.approx(exact, rel=1e-12)


def _piecewise_moment(a, b, ca, cb, k):
    """int_a^b c(s) s^k ds for c linear from ca to cb (closed form)."""
    m = (cb - ca) / (b - a)
    c0 = ca - m * a
    return (c0 * (b ** (k + 1) - a ** (k + 1)) / (k + 1)
            + m * (b ** (k + 2) - a ** (k + 2)) / (k + 2))


def test_supports_and_refusals():
    fish = Fish()
    assert ff.supports(fish, ModelOptions(fin_segments=4), "forward")
    assert not ff.supports(fish, ModelOptions(fin_segments=0), "forward")
    assert ff.supports(fish, ModelOptions(fin_segments=4, flow="relative"), "forward")
    assert ff.supports(fish, ModelOptions(fin_segments=4, flow="relative"), "turn")
    for exp in ("forward", "turn", "anchored"):
        assert ff.supports(fish, ModelOptions(fin_segments=4, fin_added_mass="strip"), exp)
    limited = replace(fish, joint=replace(fish.joint, max_feathering=0.4))
    assert ff.supports(limited, ModelOptions(fin_segments=4), "forward")
    current = replace(fish, fluid=replace(fish.fluid, current_y=0.01))
    assert ff.supports(current, ModelOptions(fin_segments=4), "turn")


def test_swept_limit_and_current_equal_the_fishs_own():
    # max_feathering and the current as design columns: each design equals the run of the
    # fish with that joint and water, bitwise
    opt = ModelOptions(fin_segments=2)
    cols = {"max_feathering": np.array([0.3, 0.5]), "current_x": np.array([0.0, 0.004]),
            "current_y": np.array([0.002, -0.001])}
    for exp in ("forward", "turn"):
        swept = ff.evaluate_points(cols, 2, fish=Fish(), gait=Gait(), options=opt,
                                   experiment=exp)
        for i in range(2):
            base = Fish()
            joint = replace(base.joint, max_feathering=cols["max_feathering"][i])
            fish = replace(base, joint=joint,
                           fluid=replace(base.fluid, current_x=cols["current_x"][i],
                                         current_y=cols["current_y"][i]))
            own = ff.evaluate_points({}, 1, fish=fish, gait=Gait(), options=opt, experiment=exp)
            for k in own:
                assert swept[k][i] == own[k][0], (exp, k)


@pytest.mark.parametrize("exp", ["forward", "turn"])
def test_a_current_moves_the_chain_as_it_moves_the_rigid_march(exp):
    # an ambient current across the heading, on a short protocol (the start at rest over
    # ground, i.e. at -U through the water, still alive in the window): the chain's body is
    # marched over every cycle's table, the rigid engine marches fin and body together
    # (.march). A segment as stiff as the plate (E_f x 1e9) under the full inertia against the
    # rigid fin_inertia = "full": they differ by their power-stroke quadrature (speed, radius,
    # period <= 6e-4 in still water, efficiencies <= 1.7e-3), and by no more in a current
    # (measured <= 9e-4)
    base = Fish()
    fish = replace(base, fluid=replace(base.fluid, current_x=0.002, current_y=-0.004))
    locked = replace(fish, fin=replace(fish.fin, E_f=fish.fin.E_f * 1e9))
    # (not 1 Hz: against this current the fish barely moves, 0.6 mm/s, and its metrics are
    # ill-conditioned ratios of small numbers)
    freq = np.array([1.5, 2.0, 2.5])
    short = {"settle": 2.0, "n_cycles": 3}
    chain = ff.evaluate_points({"freq": freq}, freq.size, fish=locked, gait=Gait(),
                               options=ModelOptions(fin_segments=1), experiment=exp, **short)
    rigid = fast.evaluate_points({"freq": freq}, freq.size, fish=fish, gait=Gait(),
                                 options=ModelOptions(fin_inertia="full"), experiment=exp,
                                 **short)
    for k in rigid:
        if k != "status":
            tol = 2e-3 if k in ("speed_m_s", "speed_bl_s", "turning_radius_m",
                                "turning_period_s", "max_feathering_deg") else 5e-3
            assert np.nanmax(np.abs(chain[k] / rigid[k] - 1.0)) < tol, k


def test_the_crossflow_lift_reading_reaches_the_chains_turn():
    # body_lift = "crossflow" in still water: the turn's sway makes it differ from the paper's
    # lift (by 1e-4 .. 2e-4 in radius here), and by as much for the locked chain as for the
    # rigid plate (their quadrature difference, ~5e-4, cancels in the ratio; measured 3.5e-7).
    # (Before this routing the chain's turn replayed the paper's lift whatever the reading.)
    base = Fish()
    locked = replace(base, fin=replace(base.fin, E_f=base.fin.E_f * 1e9))
    freq = np.array([1.5, 2.5])

    def ratio(evaluate, fish, **kw):
        r = {lift: evaluate({"freq": freq}, 2, fish=fish, gait=Gait(),
                            options=ModelOptions(body_lift=lift, **kw), experiment="turn")
             for lift in ("paper", "crossflow")}
        return r["crossflow"]["turning_radius_m"] / r["paper"]["turning_radius_m"]

    chain = ratio(ff.evaluate_points, locked, fin_segments=1)
    rigid = ratio(fast.evaluate_points, base, fin_inertia="full")
    assert np.all(np.abs(rigid - 1.0) > 5e-5)
    np.testing.assert_allclose(chain, rigid, rtol=5e-6, atol=0.0)


def _still_and_moved(exp, current):
    """One experiment (N = 2, the paper's lift) in still water and in ``current`` (m/s)."""
    base = Fish()
    opt = ModelOptions(fin_segments=2, body_lift="paper")
    freq = np.array([1.5, 2.0, 2.5])
    fish = replace(base, fluid=replace(base.fluid, current_x=current[0], current_y=current[1]))
    return [ff.evaluate_points({"freq": freq}, 3, fish=f, gait=Gait(), options=opt,
                               experiment=exp) for f in (base, fish)]


def test_a_current_changes_no_turning_period():
    # Galilean (below): the body's motion through the water is still water's once the start
    # has died away, so the turn's period (its heading rate) does not move in a current
    still, moved = _still_and_moved("turn", (0.002, 0.003))
    np.testing.assert_allclose(moved["turning_period_s"], still["turning_period_s"], rtol=1e-8)
    assert not np.allclose(moved["turning_radius_m"], still["turning_radius_m"], rtol=1e-4)


def test_a_current_along_the_heading_adds_to_the_speed_over_ground():
    # Galilean: the fins do not see the water (anchored flow) and the body's momenta are those
    # of its velocity through the water, so a current U along the heading adds U to the speed
    # over ground once the start (at rest over ground, -U through the water) has died away
    still, moved = _still_and_moved("forward", (0.003, 0.0))
    np.testing.assert_allclose(moved["speed_m_s"] - still["speed_m_s"], 0.003, atol=1e-8)
    assert (moved["max_feathering_deg"] == still["max_feathering_deg"]).all()
