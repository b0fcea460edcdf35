"""Physics written once, compiled twice; and what is still written twice, held equal.

The physics layer's scalar functions are compiled for the fast engine from their own source
(:mod:`labriform.engine.fast.jit`): the compiled twin must give the Python function's numbers
(bitwise: same source, same libm, no fastmath). Where the kernel keeps a form of its own --
the blade-element sums of eq 11 in affine form, the fin centre's eq 12 written out, the
momentum form of eqs 23-25, the ETD split of eq 17 -- a twin test holds it to the reference
form on random inputs, to 1e-12 relative (round-off of a different order of summation).
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from labriform import body, hydro, joint, kinematics
from labriform.engine import fast
from labriform.engine.fast import jit as J
from labriform.engine.fast import layout as L
from labriform.engine.fast import loads, step
from labriform.params import Gait, ModelOptions, paper_fish

RNG = np.random.default_rng(20261215)
N = 200
REL = 1e-12


def _close(a, b, scale, rel=REL):
    """|a - b| <= rel * scale, elementwise (scale: the size of the terms that were summed)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.all(np.abs(a - b) <= rel * scale), (a, b, np.max(np.abs(a - b) / scale))


def _angles():
    return (RNG.uniform(0.2, 2.9), RNG.uniform(-6, 6), RNG.uniform(0.0, 1.4),
            RNG.uniform(-8, 8))


# ----------------------------------------------------------------------------------------------
# one source, two callers: the compiled twin is the Python function

@pytest.mark.parametrize("name, draw", [
    ("stroke_servo", lambda: (int(RNG.integers(0, 3)), RNG.uniform(0, 0.6),
                              RNG.uniform(0.1, 1.2), RNG.uniform(0.1, 1.0),
                              RNG.uniform(0.1, 1.0))),
    ("fin_frame", lambda: tuple(RNG.uniform(-1, 1, 4))),
    ("frame_derivatives", lambda: tuple(RNG.uniform(-1, 1, 4))),
    ("velocity_coefficients", lambda: tuple(RNG.uniform(-3, 3, 6))),
    ("point_position", lambda: tuple(RNG.uniform(-1, 1, 6))),
    ("fin_centre", lambda: tuple(RNG.uniform(-3, 3, 6)) + (0.01, 0.035, 0.02)),
    ("gauss_node", lambda: (RNG.uniform(-1, 1), RNG.uniform(0.01, 0.1))),
    ("gauss_weight", lambda: (RNG.uniform(0, 1), RNG.uniform(0.01, 0.1))),
    ("span_moments_of", lambda: (RNG.uniform(0, 0.02), RNG.uniform(0.01, 0.05))),
    ("locked_terms", lambda: (math.cos(g := RNG.uniform(1, 2)), math.sin(g), RNG.uniform(-5, 5),
                              1000.0, 3.4, 0.02, RNG.uniform(1e-5, 1e-4),
                              RNG.uniform(1e-7, 1e-6), 0.025)),
    ("held", lambda: (int(RNG.integers(0, 3)), RNG.normal() * 10.0 ** RNG.integers(-15, -11))),
    ("feathering_moment", lambda: tuple(RNG.normal(size=5))),
    ("drag_loads", lambda: (RNG.normal(), RNG.normal() if RNG.random() < 0.7 else 0.0,
                            RNG.normal(), 1000.0, 0.0325, 0.42, 4.86, 7.6e-4)),
    ("inertial_rates", lambda: tuple(RNG.normal(size=8))),
    ("world_velocity", lambda: tuple(RNG.normal(size=3)) + (RNG.normal() if RNG.random() < 0.7
                                                            else 0.0,)),
])
def test_compiled_twin_is_the_physics_function(name, draw):
    twin = getattr(J, name)
    py = twin.py_func
    src = {f.__name__: f for m in (kinematics, hydro, joint, body) for f in vars(m).values()
           if callable(f)}
    assert py.__code__ is src[name].__code__      # compiled from the physics module's source
    for _ in range(N):
        args = draw()
        a, b = twin(*args), src[name](*args)
        assert np.array_equal(np.asarray(a, float), np.asarray(b, float)), (name, args, a, b)


def test_reference_path_uses_the_same_functions():
    """The Python path's wrappers are thin: servo_angle, locked_loads and body_loads give the
    scalar functions' numbers exactly."""
    gait = Gait.from_deg(1.3, 30.0, 2.0)
    for t in RNG.uniform(0, 3, N):
        tau = kinematics.phase(t, gait)
        if tau < gait.T_p:
            want = kinematics.stroke_servo(kinematics.POWER, tau, gait.amplitude, gait.T_p,
                                           gait.T_R)
        else:
            want = kinematics.stroke_servo(kinematics.RECOVERY, tau - gait.T_p, gait.amplitude,
                                           gait.T_p, gait.T_R)
        assert kinematics.servo_angle(t, gait) == want
    fish = paper_fish()
    fin, fl, b = fish.fin, fish.fluid, fish.body
    for _ in range(N):
        g, gd = RNG.uniform(1, 2), RNG.uniform(-5, 5)
        ll = hydro.locked_loads(g, gd, fin, fl, b.c_p)
        Q2, Q3, _ = hydro.span_moments(fin)
        t = hydro.locked_terms(math.cos(g), math.sin(g), gd, fl.rho, fin.C_n_max, fin.C, Q2, Q3,
                               b.c_p)
        assert (ll.force[0], ll.force[1], ll.feather_moment, ll.water_power, ll.moment_cm) == t
        V = RNG.normal(size=3)
        assert body.body_loads(*V, b, fl) == body.drag_loads(*V, fl.rho, b.S_A, b.C_D, b.C_L,
                                                             b.C_M)


# ----------------------------------------------------------------------------------------------
# written twice, held equal

def test_eq_12_in_its_three_orders_of_summation():
    """point_velocity (the reference's blade elements), velocity_coefficients (the kernels'
    affine form, and fin_point_kinematics) and fin_centre (the kernels' fin centre)."""
    for _ in range(N):
        g, gd, lam, ld = _angles()
        cg, sg, cL, sL = math.cos(g), math.sin(g), math.cos(lam), math.sin(lam)
        R, c = RNG.uniform(0.0, 0.06), RNG.uniform(0.0, 0.03)
        v = kinematics.point_velocity(R, c, cg, sg, cL, sL, gd, ld)
        Ax, Ay, Bx, By, Bz = kinematics.velocity_coefficients(cg, sg, cL, sL, gd, ld)
        scale = abs(gd) * R + c * (abs(gd) + abs(ld))
        _close(v, [R * Ax + c * Bx, R * Ay + c * By, c * Bz], scale)
        # fin_centre at (R, c) = (l1 + S/2, C/2): choose l1, S, C to put the centre there
        vc = kinematics.fin_centre(cg, sg, gd, cL, sL, ld, R / 2, R, 2 * c)
        _close(vc[:2], v[:2], scale)


def test_span_moments_in_products_and_powers():
    """hydro.span_moments (``**``, the reference) and span_moments_of (products, the kernels)."""
    fin = paper_fish().fin
    for _ in range(N):
        l1, S = RNG.uniform(0.0, 0.03), RNG.uniform(0.005, 0.08)
        Q = hydro.span_moments(type(fin)(S=S, l1=l1))
        b = l1 + S
        _close(hydro.span_moments_of(l1, S), Q[:2], np.array([b ** 3 / 3, b ** 4 / 4]), rel=1e-14)


def test_fin_centre_is_eq_12_at_the_centre():
    """kinematics.fin_centre (eq 12 written out, the kernels' form) against the affine form
    (velocity_coefficients, point_position) and fin_point_kinematics at s = S/2, c = C/2."""
    fin = paper_fish().fin
    for _ in range(N):
        g, gd, lam, ld = _angles()
        cg, sg, cL, sL = math.cos(g), math.sin(g), math.cos(lam), math.sin(lam)
        vx, vy, rx, ry = kinematics.fin_centre(cg, sg, gd, cL, sL, ld, fin.l1, fin.S, fin.C)
        R, c = fin.l1 + 0.5 * fin.S, 0.5 * fin.C
        Ax, Ay, Bx, By, _ = kinematics.velocity_coefficients(cg, sg, cL, sL, gd, ld)
        vscale = (abs(gd) * R + c * (abs(gd) + abs(ld)))
        _close([vx, vy], [R * Ax + c * Bx, R * Ay + c * By], vscale)
        r, v, _ = kinematics.fin_point_kinematics(0.5 * fin.S, 0.5 * fin.C, g, gd, lam, ld, fin.l1)
        _close([vx, vy], v[:2], vscale)
        _close([rx, ry], r[:2], R + c)


@pytest.mark.parametrize("aoa_name, aoa", [("paper", L.AOA_PAPER), ("signed", L.AOA_SIGNED),
                                           ("3d", L.AOA_3D)])
@pytest.mark.parametrize("moving", [False, True])
def test_kernel_blade_element_sums_are_hydro_fin_loads(aoa_name, aoa, moving):
    """Eq 11 summed in the kernel's affine form (loads.fin_loads, loads.quad_sums) against
    labriform.hydro.fin_loads (vectorised over the elements), anchored and relative flow.

    The scale of each comparison is the sum of the magnitudes of the terms summed (the same
    integrand with |.|), so cancellation in a small total is not read as an error.
    """
    fish = paper_fish()
    fin, fl, cp = fish.fin, fish.fluid, fish.body.c_p
    quad = hydro.quadrature(fin.S, fin.C, 8, 8)
    P, _ = fast.design_table({}, 1, fish=fish, gait=Gait(), options=ModelOptions(),
                             experiment="forward")
    xs, ws = np.polynomial.legendre.leggauss(8)
    Q = loads.quad_nodes(P[0], xs, ws, xs, ws)
    buf = np.zeros(L.N_TMP)
    o = L.T_LOADS
    for _ in range(N // 4):
        g, gd, lam, ld = _angles()
        vb = RNG.uniform(-0.1, 0.1, 2) if moving else np.zeros(2)
        om = RNG.uniform(-1, 1) if moving else 0.0
        ss = float(RNG.choice([-1.0, 1.0]))
        ref = hydro.fin_loads(g, gd, lam, ld, fin, fl, quad, aoa=aoa_name, stroke_sign=ss,
                              base_velocity=tuple(vb), yaw_rate=om, c_p=cp)
        loads.fin_loads(math.cos(g), math.sin(g), gd, math.cos(lam), math.sin(lam), ld, False,
                        vb[0], vb[1], om, moving, ss, P[0], Q, aoa, buf, o)
        # magnitude scale: |k| |v|^2 summed (force), times lever arms (moments)
        vmax = (abs(gd) + abs(om)) * (fin.l1 + fin.S + fin.C) + abs(ld) * fin.C + np.abs(vb).sum()
        Fs = 0.5 * fl.rho * fin.C_n_max * fin.S * fin.C * vmax ** 2
        _close(buf[o + L.L_FX: o + L.L_FY + 1], ref.force[:2], Fs)
        _close(buf[o + L.L_FEATHER], ref.feather_moment, Fs * fin.C)
        _close(buf[o + L.L_POWER], ref.water_power, Fs * vmax)
        _close(buf[o + L.L_MCM], ref.moment_cm, Fs * (fin.l1 + fin.S + fin.C + cp))


def test_quadrature_nodes_are_hydro_quadrature():
    fish = paper_fish()
    P, _ = fast.design_table({}, 1, fish=fish, gait=Gait(), options=ModelOptions(),
                             experiment="forward")
    xs, ws = np.polynomial.legendre.leggauss(5)
    xc, wc = np.polynomial.legendre.leggauss(3)
    Q = loads.quad_nodes(P[0], xs, ws, xc, wc)
    q = hydro.quadrature(fish.fin.S, fish.fin.C, 5, 3)
    np.testing.assert_array_equal(Q[0], (fish.fin.l1 + q.s).ravel())
    np.testing.assert_array_equal(Q[1], q.c.ravel())
    np.testing.assert_array_equal(Q[5], q.w.ravel())


def test_momentum_form_body_rhs_is_eqs_23_to_31():
    """step.body_rhs (momentum form, fin momenta w folded in) against body.body_acceleration
    and world_velocity: dP/dt = m dV/dt when the fins' momenta are steady."""
    fish = paper_fish()
    P, _ = fast.design_table({}, 1, fish=fish, gait=Gait(), options=ModelOptions(),
                             experiment="forward")
    b, fl = fish.body, fish.fluid
    Y = np.zeros(L.N_BODY)
    F = np.zeros((1, L.N_CH))
    G = np.zeros((1, L.N_BODY))
    for _ in range(N):
        V = RNG.normal(scale=0.1, size=3)
        w = RNG.normal(scale=1e-3, size=3)
        Ffin = RNG.normal(scale=1e-2, size=3)
        psi = RNG.uniform(-3, 3)
        Y[L.B_PX] = b.m_x * V[0] + w[0]
        Y[L.B_PY] = b.m_y * V[1] + w[1]
        Y[L.B_H] = b.J_z * V[2] + w[2]
        Y[L.B_PSI] = psi
        F[0, [L.F_WX, L.F_WY, L.F_WH]] = w
        F[0, [L.F_FX, L.F_FY, L.F_M]] = Ffin
        step.body_rhs(Y, F, 0, P[0], G, 0)
        Vx, Vy, om = ((Y[L.B_PX] - w[0]) / b.m_x, (Y[L.B_PY] - w[1]) / b.m_y,
                      (Y[L.B_H] - w[2]) / b.J_z)
        dx, dy, md = body.body_loads(Vx, Vy, om, b, fl)
        acc = body.body_acceleration(Vx, Vy, om, Ffin[0] + dx, Ffin[1] + dy, Ffin[2] + md, b)
        scale = np.abs(Ffin).sum() + abs(dx) + abs(dy) + abs(md) + b.m_y * abs(V[1] * V[2]) \
            + b.m_x * abs(V[0] * V[2])
        _close([G[0, L.B_PX], G[0, L.B_PY], G[0, L.B_H]],
               [b.m_x * acc[0], b.m_y * acc[1], b.J_z * acc[2]], scale)
        _close(G[0, [L.B_X, L.B_Y, L.B_PSI]], body.world_velocity(Vx, Vy, om, psi),
               np.abs([Vx, Vy, om]).sum())


def test_etd_split_is_eq_17():
    """The exponential integrator's linear part A (rows of the ETD coefficients) plus the
    hydrodynamic term is joint.feathering_acceleration."""
    fish = paper_fish("JF2")
    j, fin = fish.joint, fish.fin
    a21, a22 = -j.K_S / fin.I_p, -j.K_D / fin.I_p
    for _ in range(N):
        lam, ld, M = RNG.uniform(0, 1), RNG.uniform(-5, 5), RNG.normal(scale=1e-5)
        split = a21 * lam + a22 * ld + M / fin.I_p
        want = joint.feathering_acceleration(M, lam, ld, j, fin)
        _close(split, want, (abs(a21 * lam) + abs(a22 * ld) + abs(M / fin.I_p)))


def test_scratch_regions_do_not_overlap():
    spans = sorted(L.scratch_layout().values())
    for (a0, a1), (b0, b1) in itertools.pairwise(spans):
        assert a1 <= b0, (a0, a1, b0, b1)
    assert spans[-1][1] <= L.N_TMP


def test_physics_layer_does_not_import_numba():
    """The physics stays plain Python (DESIGN §1): only the engine compiles it."""
    import subprocess
    import sys
    code = ("import sys; import labriform.params, labriform.kinematics, labriform.hydro, "
            "labriform.joint, labriform.body, labriform.model; print('numba' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"
