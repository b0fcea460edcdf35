"""The Lagrangian fin of labriform.fin (DESIGN §7 items 2-4): strip added mass, the full
inertia, the segmented flexible fin -- analytic limits, invariants and convergence."""
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import labriform as lf
from labriform import fin as F
from labriform import planform
from labriform.kinematics import fin_point_kinematics

RHO = 1000.0
FIN = lf.paper_fish("JF1").fin
TRAP = replace(FIN, planform="trapezoid", C_root=0.026, C_tip=0.012)


def _servo(A, w, phase=0.0):
    def s(t):
        x = w * t + phase
        return (math.pi / 2 + A * math.sin(x), A * w * math.cos(x), -A * w * w * math.sin(x))
    return s


# ---- must-show 3: the strip added mass -----------------------------------------------------

@pytest.mark.parametrize("fin, N", [(FIN, 0), (TRAP, 0), (FIN, 3), (replace(
    FIN, planform="ellipse", C_root=0.025, m_p=0.02), 2)])
def test_added_mass_loads_of_a_periodic_motion_have_zero_mean_force_and_power(fin, N):
    """A fin oscillating in still water with only the added-mass loads (no blade-element
    drag, no resets or impacts): the water's force and the power the fin delivers to it are
    reactive, zero mean over a period (the water's momentum and energy are periodic)."""
    g = F.geometry(fin, RHO, 8, 8, N, "full", "strip")
    T0 = 0.5
    w = 2 * math.pi / T0
    servo = _servo(0.4, w)
    n = N + 1
    amp = np.array([0.5] + [0.08 * (k + 1) for k in range(N)])
    ph = np.arange(n) * 0.7
    ts = np.arange(256) * T0 / 256     # the trapezoid rule is spectral for periodic integrands
    F_w, P_w, scale_F, scale_P = np.zeros(3), 0.0, 0.0, 0.0
    for t in ts:
        x = 2 * w * t + ph    # the fin at twice the servo's frequency, out of phase
        q, qd, qdd = amp * np.sin(x), 2 * w * amp * np.cos(x), -4 * w * w * amp * np.sin(x)
        st = F.evaluate(g, *servo(t), q, qd, rho=RHO, C_n_max=3.4, qdd=qdd, hydro=False)
        F_w += st.water_force / ts.size
        P_w += st.added_power / ts.size
        scale_F = max(scale_F, float(np.max(np.abs(st.water_force))))
        scale_P = max(scale_P, abs(st.added_power))
    assert scale_F > 1e-3 and scale_P > 1e-4   # the loads themselves are not small
    assert np.max(np.abs(F_w)) < 1e-9 * scale_F
    assert abs(P_w) < 1e-9 * scale_P


def test_a_strip_whose_mid_chord_is_at_rest_gets_no_translational_added_force():
    """Broadside (Lambda = 0), the strip at span s has its mid-chord at rest (velocity and
    normal acceleration) when Lambda_dot = -2 (l1 + s) gamma_dot / C and Lambda_ddot =
    -2 (l1 + s) gamma_ddot / C: its added force is zero, its neighbours' is not."""
    g = F.geometry(FIN, RHO, 8, 8, 0, "paper", "strip")
    i = 3
    R = FIN.l1 + g.su[i]
    gam, gd, gdd = 1.3, 2.0, -5.0
    Ld, Ldd = -2 * R * gd / FIN.C, -2 * R * gdd / FIN.C

    def strip_force(k):
        gk = replace(g, sseg=g.sseg[k:k + 1], su=g.su[k:k + 1], sc=g.sc[k:k + 1],
                     mu2=g.mu2[k:k + 1], mu4=g.mu4[k:k + 1])
        return F.evaluate(gk, gam, gd, gdd, [0.0], [Ld], rho=RHO, C_n_max=3.4, qdd=[Ldd],
                          hydro=False).water_force

    _, v, _ = fin_point_kinematics(g.su[i], 0.5 * FIN.C, gam, gd, 0.0, Ld, FIN.l1)
    assert np.max(np.abs(v)) < 1e-15                       # the mid-chord is at rest
    f_i, f_j = strip_force(i), strip_force(i + 1)
    assert np.max(np.abs(f_j)) > 1e-4
    assert np.max(np.abs(f_i)) < 1e-12 * np.max(np.abs(f_j))


@pytest.mark.parametrize("fin", [FIN, TRAP, replace(FIN, planform="ellipse", C_root=0.025,
                                                    m_p=0.02)])
def test_added_inertia_about_the_edge_is_9_rho_pi_c4_over_128_per_unit_span(fin):
    """The servo at rest, the fin broadside, turning about its edge only: the water's moment is
    -I_a Lambda_ddot with I_a = int 9 rho pi c^4 / 128 ds (no lumped value involved)."""
    g = F.geometry(fin, RHO, 16, 8, 0, "paper", "strip")
    Ldd = 7.0
    st = F.evaluate(g, math.pi / 2, 0.0, 0.0, [0.0], [0.0], rho=RHO, C_n_max=3.4, qdd=[Ldd],
                    hydro=False)
    c = lambda s: np.asarray(planform.chord(fin, s), dtype=float)
    s, w = planform.span_rule(fin, 64)
    I_edge = float(np.sum(w * 9 * RHO * math.pi * c(s) ** 4 / 128))
    assert st.water_Q[0] == pytest.approx(-I_edge * Ldd, rel=1e-9)
    # the same from the mass matrix: the water's share of M is I_edge
    M_w = F.momenta(g, math.pi / 2, 0.0, [0.0], [0.0])["M"][0, 0] - g.I_axis
    assert M_w == pytest.approx(I_edge, rel=1e-9)


def test_broadside_rectangle_strip_force_equals_the_lumped_added_mass_force():
    """On the paper's rectangle held broadside (Lambda = 0) the strip reading's added-mass
    force equals the lumped -m_a a_c at the fin centre; on a trapezoid it does not (its
    c^2-weighted centroid is not the area centroid)."""
    gam, gd, gdd = 1.2, 3.0, -20.0
    for fin, equal in ((FIN, True), (TRAP, False)):
        g = F.geometry(fin, RHO, 8, 8, 0, "paper", "strip")
        st = F.evaluate(g, gam, gd, gdd, [0.0], [0.0], rho=RHO, C_n_max=3.4, lam_free=False,
                        hydro=False)
        m_a, _ = planform.integrals(fin).added_mass(RHO)
        s_c, c_c = planform.fin_centre(fin)
        _, _, a_c = fin_point_kinematics(s_c, c_c, gam, gd, 0.0, 0.0, fin.l1, gdd, 0.0)
        lumped = -m_a * a_c
        err = np.max(np.abs(st.water_force - lumped)) / np.max(np.abs(lumped))
        if equal:
            assert err < 1e-12
        else:
            assert err > 1e-3
    # once the fin feathers the two readings differ on the rectangle too
    g = F.geometry(FIN, RHO, 8, 8, 0, "paper", "strip")
    st = F.evaluate(g, gam, gd, gdd, [0.4], [1.0], rho=RHO, C_n_max=3.4, qdd=[0.0],
                    hydro=False)
    m_a, _ = planform.integrals(FIN).added_mass(RHO)
    _, _, a_c = fin_point_kinematics(0.5 * FIN.S, 0.5 * FIN.C, gam, gd, 0.4, 1.0, FIN.l1, gdd)
    assert np.max(np.abs(st.water_force + m_a * a_c)) > 1e-2 * np.max(np.abs(m_a * a_c))


# ---- energy: the Lagrangian's consistency ----------------------------------------------------

def _fin_run(g, servo, q0, qd0, t_end, K_S, K_D, hydro=True, rtol=1e-11, method="DOP853"):
    n = g.N + 1

    def f(t, y):
        st = F.evaluate(g, *servo(t), y[:n], y[n:2 * n], rho=RHO, C_n_max=3.4, K_S=K_S,
                        K_D=K_D, hydro=hydro)
        return np.concatenate((y[n:2 * n], st.qdd,
                               [st.servo_power, st.water_power, st.damper_power]))

    y0 = np.concatenate((q0, qd0, [0.0, 0.0, 0.0]))
    sol = solve_ivp(f, (0.0, t_end), y0, method=method, rtol=rtol, atol=1e-13)
    assert sol.success

    def E(t, y):
        st = F.evaluate(g, *servo(t), y[:n], y[n:2 * n], rho=RHO, C_n_max=3.4, K_S=K_S,
                        K_D=K_D, hydro=hydro)
        return st.kinetic + st.spring

    return sol, E(0.0, sol.y[:, 0]), E(sol.t[-1], sol.y[:, -1])


def test_free_vibration_without_water_conserves_energy():
    """N = 4, servo at rest, no water, no dampers: T + V is conserved (1e-9)."""
    fin = replace(FIN, kappa_f=0.0)
    g = F.geometry(fin, RHO, 8, 4, 4, "full", "none")
    rest = lambda t: (math.pi / 2, 0.0, 0.0)
    q0 = np.array([0.3, 0.05, -0.04, 0.03, 0.02])
    sol, E0, E1 = _fin_run(g, rest, q0, np.zeros(5), 0.15, 1.31e-4, 0.0, hydro=False,
                           rtol=1e-12)
    assert E0 > 1e-6
    assert abs(E1 - E0) < 1e-9 * E0
    assert np.ptp(sol.y[1]) > 0.05   # it does vibrate


ELLIPSE = replace(FIN, planform="ellipse", C_root=0.025, m_p=0.02)


@pytest.mark.parametrize("fin, N, strip, inertia", [
    (FIN, 0, "none", "full"), (FIN, 0, "strip", "full"), (FIN, 0, "strip", "paper"),
    (FIN, 3, "strip", "full"), (TRAP, 0, "strip", "full"), (ELLIPSE, 2, "none", "full")],
    ids=["full", "strip-full", "strip-paper", "N3-strip", "trapezoid-strip", "ellipse-N2"])
def test_fin_energy_balance_with_the_servo_turning_and_the_water(fin, N, strip, inertia):
    """Servo work = work on the water + dampers + change of T (solid and water) + V, along a
    free trajectory (no stop) with the blade-element loads: the servo torque is the Lagrange
    equation of gamma, so the balance closes to the integration tolerance (1e-7)."""
    g = F.geometry(fin, RHO, 8, 8, N, inertia, strip)
    servo = _servo(0.4, 2 * math.pi * 1.5)
    n = N + 1
    q0 = np.zeros(n)
    q0[0] = 0.3
    sol, E0, E1 = _fin_run(g, servo, q0, np.zeros(n), 0.6, 1.31e-4, 4.64e-5)
    W_s, W_w, W_d = sol.y[2 * n:, -1]
    resid = W_s - W_w - W_d - (E1 - E0)
    assert W_w > 0 and W_d > 0
    assert abs(resid) < 1e-7 * (abs(W_s) + abs(W_w) + abs(E1 - E0))


# ---- must-show 4: the segmented fin ----------------------------------------------------------

def test_static_uniform_load_gives_the_euler_bernoulli_tip_deflection():
    """A uniform load q per unit span along n on the chain (a test-only load): the tip
    deflection tends to Euler-Bernoulli's q L^4 / (8 E I), within 1 % at N = 16, the error
    falling as 1/N^2 (Hencky's chain with the doubled root spring)."""
    fin = replace(FIN, kappa_f=0.0)
    L, EI = fin.S, fin.E_f * fin.C * fin.h_f ** 3 / 12
    qload = 1e-6   # N/m: small, so the chain stays in its linear range
    errs = []
    for N in (2, 4, 8, 16, 32):
        g = F.geometry(fin, RHO, 8, 2, N, "full", "none")
        th = np.zeros(N)
        r, v, a0, J, T, (m, n, p, _) = F.point_kinematics(
            N, g.ds, g.l1, g.sseg, g.su, 0.5 * g.sc, math.pi / 2, 0.0, 0.0, 0.0, 0.0, th, th)
        # the span weights of the strips: sum over chord of the area weights / chord
        ws = np.bincount(np.repeat(np.arange(g.su.size), 2), weights=g.w) / g.sc
        Fs = qload * ws[:, None] * n[None, :]
        Q = np.einsum("qi,qia->a", Fs, J)[1:N + 1]
        theta = np.linalg.solve(np.diag(g.k_h), Q)
        tip = F.tip_deflection(g, theta)
        errs.append(tip / (qload * L ** 4 / (8 * EI)) - 1.0)
    errs = np.abs(np.array(errs))
    assert errs[3] < 0.01                      # N = 16
    rates = np.log2(errs[:-1] / errs[1:])
    assert np.all(np.abs(rates - 2.0) < 0.1), rates   # second order


def test_stiff_segmented_fin_converges_to_the_rigid_fin_under_full_inertia():
    """N = 4 segments with E_f multiplied by 100, 1000, 10000: the feathering angle and the force
    on the arm over a cycle (no stop, the blade-element loads) converge to the rigid fin's
    (same points, full inertia) as 1/E_f (the bending ~ load / stiffness)."""
    servo = _servo(0.4, 2 * math.pi * 1.5)
    rigid = F.geometry(FIN, RHO, 8, 4, 0, "full", "none", split=4)
    ts = np.linspace(0.05, 0.6, 12)

    def traj(g):
        n = g.N + 1
        q0 = np.zeros(n)
        q0[0] = 0.2
        sol = solve_ivp(lambda t, y: np.concatenate((y[n:], F.evaluate(
            g, *servo(t), y[:n], y[n:], rho=RHO, C_n_max=3.4, K_S=1.31e-4, K_D=4.64e-5).qdd)),
            (0.0, 0.6), np.concatenate((q0, np.zeros(n))), method="BDF", rtol=1e-10,
            atol=1e-13, dense_output=True)
        Y = sol.sol(ts)
        Fx = [F.evaluate(g, *servo(t), Y[:n, k], Y[n:, k], rho=RHO, C_n_max=3.4, K_S=1.31e-4,
                         K_D=4.64e-5).transmitted[0] for k, t in enumerate(ts)]
        return Y[0], np.array(Fx)

    L0, F0 = traj(rigid)
    dev = []
    for fac in (100.0, 1000.0, 10000.0):
        g = F.geometry(replace(FIN, E_f=FIN.E_f * fac), RHO, 8, 4, 4, "full", "none")
        L, Fx = traj(g)
        dev.append((np.max(np.abs(L - L0)), np.max(np.abs(Fx - F0)) / np.max(np.abs(F0))))
    dev = np.array(dev)
    ratios = dev[:-1] / dev[1:]
    assert np.all((ratios > 7.0) & (ratios < 13.0)), ratios   # ~ 10 per decade: 1/E_f
    assert dev[-1, 0] < 1e-3 and dev[-1, 1] < 1e-3


def test_stopper_jump_conserves_the_bending_momenta_and_removes_energy():
    """An impact: Lambda_dot -> 0, p_theta conserved, the energy removed is Carnot's
    1/2 dq^T M dq >= 0; the body's impulse is minus the jump of the linear momentum."""
    for strip in ("none", "strip"):
        g = F.geometry(FIN, RHO, 8, 4, 3, "full", strip)
        q = np.array([0.0, 0.05, -0.02, 0.03])
        qd = np.array([-2.0, 1.0, 3.0, -1.5])
        gam, gd = 1.7, 2.5
        jmp = F.stopper_jump(g, gam, gd, q, qd, 0.0, K_S=1.31e-4)
        before = F.momenta(g, gam, gd, q, qd)
        after = F.momenta(g, gam, gd, jmp["q"], jmp["qd"])
        assert jmp["qd"][0] == 0.0
        np.testing.assert_allclose(after["p_q"][1:], before["p_q"][1:], rtol=1e-12,
                                   atol=1e-15)
        dq = qd - jmp["qd"]
        carnot = 0.5 * dq @ before["M"] @ dq
        assert carnot > 0
        assert jmp["energy_removed"] == pytest.approx(carnot, rel=1e-10)
        np.testing.assert_allclose(jmp["dP"], after["P"] - before["P"], rtol=1e-14)


def test_hinge_stiffness_is_hencky_with_the_doubled_root_spring():
    k = F.hinge_stiffness(FIN, 4)
    EI = FIN.E_f * FIN.C * FIN.h_f ** 3 / 12
    np.testing.assert_allclose(k, np.array([2, 1, 1, 1]) * EI / (FIN.S / 4), rtol=1e-14)
    kt = F.hinge_stiffness(TRAP, 2)
    c = np.array([TRAP.C_root, 0.5 * (TRAP.C_root + TRAP.C_tip)])
    np.testing.assert_allclose(kt, np.array([2, 1]) * TRAP.E_f * c * TRAP.h_f ** 3 / 12
                               / (TRAP.S / 2), rtol=1e-14)


def test_jacobian_and_accelerations_match_finite_differences():
    """The analytic Jacobian columns and the velocity-product accelerations of the chain
    against central differences of the positions along a trajectory."""
    N = 3
    g = F.geometry(TRAP, RHO, 4, 2, N, "full", "none")
    q = lambda t: np.array([0.3 + 0.2 * t, 0.1 * math.sin(3 * t), -0.05 + 0.2 * t * t,
                            0.07 * math.cos(2 * t)])
    gamf = lambda t: 1.2 + 0.5 * math.sin(1.3 * t)

    def pos(t):
        qq = q(t)
        return F.point_kinematics(N, g.ds, g.l1, g.sseg, g.su, g.sc, gamf(t), 0, 0, qq[0], 0,
                                  qq[1:], np.zeros(N))[0]

    t, h = 0.4, 1e-4
    qq = q(t)
    qd = (q(t + h) - q(t - h)) / (2 * h)
    qdd = (q(t + h) - 2 * qq + q(t - h)) / h ** 2
    gd = (gamf(t + h) - gamf(t - h)) / (2 * h)
    gdd = (gamf(t + h) - 2 * gamf(t) + gamf(t - h)) / h ** 2
    r, v, a0, J, _, _ = F.point_kinematics(N, g.ds, g.l1, g.sseg, g.su, g.sc, gamf(t), gd, gdd,
                                           qq[0], qd[0], qq[1:], qd[1:])
    v_fd = (pos(t + h) - pos(t - h)) / (2 * h)
    a_fd = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h ** 2
    acc = a0 + np.einsum("pia,a->pi", J[:, :, :N + 1], qdd)
    np.testing.assert_allclose(v, v_fd, atol=1e-8)
    np.testing.assert_allclose(acc, a_fd, atol=2e-5)
    np.testing.assert_allclose(np.einsum("pia,a->pi", J, np.concatenate((qd, [gd]))), v,
                               atol=1e-14)


@pytest.mark.parametrize("fin", [FIN, TRAP], ids=["rectangle", "trapezoid"])
@pytest.mark.parametrize("inertia", ["paper", "full"])
def test_strip_redistributes_the_lumped_inertia_without_adding_any(fin, inertia):
    """With ``strip`` the solid is I_p - I_a and the water adds I_a: in still water, the servo
    at rest and the fin broadside, the feathering inertia is the effective I_p, as without
    strip (DESIGN §7 item 2: the strip reading redistributes the water, it adds none)."""
    m_p, I_p = planform.effective_mass(fin, RHO)
    for strip in ("none", "strip"):
        g = F.geometry(fin, RHO, 8, 8, 0, inertia, strip)
        M = F.momenta(g, math.pi / 2, 0.0, [0.0], [0.0])["M"][0, 0]
        assert M == pytest.approx(I_p, rel=1e-12), strip
