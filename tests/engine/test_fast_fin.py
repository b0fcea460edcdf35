"""The fast engine's fin options (issue 10, DESIGN §7 items 1-3): invariants and twins.

No reference path here (``test_fast_fin_reference.py`` compares the engines): planform limits
that must reproduce the rectangle (1e-12), the per-design blade-element table and the
closed form against :mod:`labriform.planform`, the servo axis's moments and the strip water's
momentum against the kinematics of the physics layer (an independent path: mass points and
strips summed in the test), limits where ``strip`` must equal the lumped reading, sweepable
fin columns, and the routing of the segmented fin.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from labriform import planform as pf
from labriform.designspace import STATUS_CODES
from labriform.engine import fast
from labriform.engine.fast import finrow
from labriform.engine.fast import layout as K
from labriform.engine.fast import loads
from labriform.kinematics import fin_frame, fin_point_kinematics
from labriform.params import Gait, ModelOptions, ParameterError, paper_fish

SHORT = {"settle": 5.0, "n_cycles": 3}
ANCH, CONTACT, REL = (ModelOptions(), ModelOptions(stopper="contact"),
                      ModelOptions(flow="relative"))
OPTIONS = {"reset": ANCH, "contact": CONTACT, "relative": REL}


def _with_fin(fish, **kw):
    return dataclasses.replace(fish, fin=dataclasses.replace(fish.fin, **kw))


def _metrics(fish, options, experiment, cols=None, n=1):
    cols = cols if cols is not None else {"freq": np.full(n, 2.0)}
    proto = {} if experiment == "anchored" else SHORT
    out = fast.evaluate_points(cols, n, fish=fish, gait=Gait(), options=options,
                               experiment=experiment, **proto)
    return out


#: absolute floor of :func:`_close` (metrics are ~1e-3 .. 1e2 in SI; forces ~1e-3 N)
ATOL = 1e-15


def _close(a, b, rtol, label):
    for k in b:
        if k == "status":
            assert np.array_equal(a[k], b[k]), (label, k)
            continue
        x, y = np.asarray(a[k]), np.asarray(b[k])
        both_nan = np.isnan(x) & np.isnan(y)
        err = np.where(both_nan, 0.0, np.abs(x - y))
        # absolute floor: a rigid fin's P/R = 1 mean thrust is 0 up to round-off (1e-18 N)
        assert np.all(both_nan | (err <= rtol * np.abs(y) + ATOL)), (label, k, x, y)


# ----------------------------------------------------------------------------------------------
# must-show 2: planforms that are the rectangle

FISH = paper_fish("JF1")
C, S = FISH.fin.C, FISH.fin.S
SAME_AS_RECTANGLE = {
    "trapezoid": dict(planform="trapezoid", C_root=C, C_tip=C),
    "table": dict(planform="table", chord_table=((0.0, C), (S, C))),
}


@pytest.mark.parametrize("stopper", ["reset", "contact", "relative"])
@pytest.mark.parametrize("experiment", ["forward", "turn", "anchored"])
@pytest.mark.parametrize("joint", ["JF1", "rigid"])
@pytest.mark.parametrize("shape", list(SAME_AS_RECTANGLE))
def test_rectangular_planforms_equal_the_rectangle(shape, joint, experiment, stopper):
    fish = paper_fish(joint)
    opt = OPTIONS[stopper]
    rect = _metrics(fish, opt, experiment)
    other = _metrics(_with_fin(fish, **SAME_AS_RECTANGLE[shape]), opt, experiment)
    _close(other, rect, 1e-12, (shape, joint, experiment, stopper))


def test_areal_density_of_the_papers_mass_equals_the_given_mass():
    """A rectangle whose areal density reproduces m_p exactly swims as with m_p, I_p given
    when I_p is also the one that density implies (a consistent pair)."""
    fin = FISH.fin
    ig = pf.integrals(fin)
    m_a, I_a = ig.added_mass(FISH.fluid.rho)
    sigma = (fin.m_p - m_a) / ig.area
    given = _with_fin(FISH, I_p=sigma * ig.J3 + I_a)
    dense = _with_fin(FISH, areal_density=sigma, I_p=1.0, m_p=1.0)   # m_p, I_p ignored
    _close(_metrics(dense, ANCH, "forward"), _metrics(given, ANCH, "forward"), 1e-12, "sigma")


# ----------------------------------------------------------------------------------------------
# twins: the kernel's per-design tables against labriform.planform

PLANFORMS = {
    "trapezoid": dict(planform="trapezoid", C_root=0.026, C_tip=0.012),
    "triangle": dict(planform="trapezoid", C_root=0.03, C_tip=0.0),
    "ellipse": dict(planform="ellipse", C_root=0.025),
    "table": dict(planform="table", chord_table=((0.0, 0.018), (0.02, 0.024), (0.035, 0.01))),
}


def _row(fish, options=ANCH):
    P, opts = fast.design_table({}, 1, fish=fish, gait=Gait(), options=options,
                                experiment="forward")
    return P[0], opts


@pytest.mark.parametrize("shape", list(PLANFORMS))
def test_blade_element_table_is_the_planforms_quadrature(shape):
    fish = _with_fin(FISH, **PLANFORMS[shape])
    prm, opts = _row(fish)
    xs, ws = np.polynomial.legendre.leggauss(int(opts[K.O_NSPAN]))
    xc, wc = np.polynomial.legendre.leggauss(int(opts[K.O_NCHORD]))
    Q = loads.quad_nodes_fin(prm, xs, ws, xc, wc)
    q = pf.quadrature(fish.fin, int(opts[K.O_NSPAN]), int(opts[K.O_NCHORD]))
    np.testing.assert_allclose(Q[0], fish.fin.l1 + q.s.ravel(), rtol=1e-15, atol=1e-17)
    np.testing.assert_allclose(Q[1], q.c.ravel(), rtol=1e-14, atol=1e-17)
    np.testing.assert_allclose(Q[5], q.w.ravel(), rtol=1e-14, atol=1e-20)
    assert abs(Q[5].sum() - pf.integrals(fish.fin).area) <= 1e-6 * pf.integrals(fish.fin).area


@pytest.mark.parametrize("shape", list(PLANFORMS))
def test_closed_form_on_the_stopper_equals_the_blade_element_sum(shape):
    """The power stroke's closed form (planform.locked_terms_of with the kernel's integral
    columns) against the kernel's own blade-element sum at Lambda = 0: every element moves along
    n, alpha = 90 deg, and the span integrands are polynomials the span rule integrates exactly
    (the ellipse's in theta to its quadrature error): must-show 2's closed form, to 1e-12."""
    fish = _with_fin(FISH, **PLANFORMS[shape])
    prm, opts = _row(fish)
    xs, ws = np.polynomial.legendre.leggauss(int(opts[K.O_NSPAN]))
    xc, wc = np.polynomial.legendre.leggauss(int(opts[K.O_NCHORD]))
    Q = loads.quad_nodes_fin(prm, xs, ws, xc, wc)
    for g, gd in ((1.2, 9.0), (1.9, -4.0)):
        cg, sg = math.cos(g), math.sin(g)
        closed = np.zeros(K.N_LOADS + K.N_SUMS)
        summed = np.zeros(K.N_LOADS + K.N_SUMS)
        loads.fin_loads(cg, sg, gd, 1.0, 0.0, 0.0, True, 0.0, 0.0, 0.0, False, 1.0, prm, Q,
                        K.AOA_PAPER, closed, 0)
        loads.fin_loads(cg, sg, gd, 1.0, 0.0, 0.0, False, 0.0, 0.0, 0.0, False, 1.0, prm, Q,
                        K.AOA_PAPER, summed, 0)
        # the ellipse's span rule in theta is spectrally accurate, not exact (6e-10 measured at
        # the default n_span): its sum converges to the closed form
        rtol = 1e-8 if shape == "ellipse" else 1e-12
        np.testing.assert_allclose(closed[:K.N_LOADS], summed[:K.N_LOADS], rtol=rtol, atol=1e-18)
        # and the force and work of the closed forms of must-show 2, from the planform alone
        ig = pf.integrals(fish.fin)
        k = 0.5 * fish.fluid.rho * fish.fin.C_n_max * gd * abs(gd)
        assert closed[K.L_FX] == pytest.approx(k * ig.Q2 * sg, rel=1e-12)
        assert closed[K.L_POWER] == pytest.approx(gd * k * ig.Q3, rel=1e-12)


@pytest.mark.parametrize("shape", list(PLANFORMS))
def test_fin_centre_is_the_area_centroid(shape):
    fish = _with_fin(FISH, **PLANFORMS[shape])
    prm, _ = _row(fish)
    s_c, c_c = pf.fin_centre(fish.fin)
    g, gd, lam, ld = 1.3, 7.0, 0.4, -3.0
    v = loads.fin_centre(math.cos(g), math.sin(g), gd, math.cos(lam), math.sin(lam), ld, prm)
    r, vel, _ = fin_point_kinematics(s_c, c_c, g, gd, lam, ld, fish.fin.l1)
    np.testing.assert_allclose(v, [vel[0], vel[1], r[0], r[1]], rtol=1e-14, atol=1e-16)


# ----------------------------------------------------------------------------------------------
# the servo axis's moments and the strip water, against the physics layer's kinematics

def _plate_points(fin, n=24):
    q = pf.quadrature(fin, n, n)
    return q.s.ravel(), q.c.ravel(), q.w.ravel()


@pytest.mark.parametrize("shape", ["rectangle", "trapezoid", "ellipse", "table"])
def test_full_inertia_moment_is_the_plates_angular_momentum_rate(shape):
    """``m . sum dm (r x a)`` over the solid plate, with the accelerations of
    :func:`labriform.kinematics.fin_point_kinematics` (eq 12 differentiated: an independent
    path), equals ``I Lambda_ddot`` minus the kernel's axis moment (DESIGN §7 item 3)."""
    fish = FISH if shape == "rectangle" else _with_fin(FISH, **PLANFORMS[shape])
    opt = ModelOptions(fin_inertia="full")
    prm, _ = _row(fish, opt)
    fin = fish.fin
    sigma, _ = pf.plate_distribution(fin, fish.fluid.rho, "none")
    s, c, w = _plate_points(fin)
    rng = np.random.default_rng(4)
    for _ in range(4):
        g, gd, gdd = rng.uniform(0.9, 2.2), rng.uniform(-12, 12), rng.uniform(-300, 300)
        lam, ld, ldd = rng.uniform(0.0, 1.2), rng.uniform(-20, 20), rng.uniform(-500, 500)
        r, _, a = fin_point_kinematics(s, c, g, gd, lam, ld, fin.l1, gdd, ldd)
        m = np.array([math.cos(g), math.sin(g), 0.0])
        lhs = float(np.sum(sigma * w * (np.cross(r, a) @ m)))
        J3 = float(np.sum(w * c * c)) * sigma       # the plate's inertia about m
        expect = J3 * ldd - loads.axis_moment(prm, gd, gdd, math.cos(lam), math.sin(lam))
        assert lhs == pytest.approx(expect, rel=1e-10, abs=1e-16)


def _strip_energy(fin, rho, g, gd, lam, ld, n=64):
    """The strip water's kinetic energy (DESIGN §7 item 2), summed over strips in the test:
    ``1/2 m' w^2 + 1/2 rho pi c^4/128 Lambda_dot^2`` with ``w`` the mid-chord's normal
    velocity from the physics layer's kinematics."""
    s, ws = pf.span_rule(fin, n)
    cs = np.asarray(pf.chord(fin, s), dtype=float)
    _, v, _ = fin_point_kinematics(s, 0.5 * cs, g, gd, lam, ld, fin.l1)
    _, _, nx, ny, nz, _, _, _ = fin_frame(math.cos(g), math.sin(g), math.cos(lam), math.sin(lam))
    w = v @ np.array([nx, ny, nz])
    mu2 = rho * math.pi * cs ** 2 / 4.0
    mu4 = rho * math.pi * cs ** 4 / 128.0
    T = float(np.sum(ws * (0.5 * mu2 * w * w + 0.5 * mu4 * ld * ld)))
    return T, float(np.sum(ws * mu2 * w)), (s, ws, cs, w, mu2, (nx, ny, nz))


@pytest.mark.parametrize("shape", ["rectangle", "trapezoid", "ellipse"])
def test_strip_terms_are_lagranges_of_the_waters_kinetic_energy(shape):
    """The kernel's strip forcing equals ``-(d/dt dT_a/dLambda_dot - dT_a/dLambda - I_a
    Lambda_ddot)`` of the water's kinetic energy summed over strips in the test, differentiated
    numerically along a prescribed motion; its momentum equals ``sum m' w``; the added inertia
    about the edge is ``9 rho pi c^4/128`` per unit span (must-show 3, rotation isolated)."""
    fish = FISH if shape == "rectangle" else _with_fin(FISH, **PLANFORMS[shape])
    opt = ModelOptions(fin_added_mass="strip")
    prm, _ = _row(fish, opt)
    fin, rho = fish.fin, fish.fluid.rho
    I_a = pf.integrals(fin).added_mass(rho)[1]

    # the rotation isolated: gamma_dot = 0, T_a = 1/2 I_a Lambda_dot^2
    Ta, _, _ = _strip_energy(fin, rho, 1.1, 0.0, 0.3, 5.0)
    assert Ta == pytest.approx(0.5 * I_a * 25.0, rel=1e-12)

    def motion(t):   # gamma(t), Lambda(t) smooth
        return (1.2 + 0.3 * math.sin(7 * t), 2.1 * math.cos(7 * t),
                -14.7 * math.sin(7 * t), 0.5 + 0.4 * math.sin(5 * t), 2.0 * math.cos(5 * t),
                -10.0 * math.sin(5 * t))

    def dT(t, which, h=1e-6):
        g, gd, _, lam, ld, _ = motion(t)
        if which == "ld":
            return (_strip_energy(fin, rho, g, gd, lam, ld + h)[0]
                    - _strip_energy(fin, rho, g, gd, lam, ld - h)[0]) / (2 * h)
        return (_strip_energy(fin, rho, g, gd, lam + h, ld)[0]
                - _strip_energy(fin, rho, g, gd, lam - h, ld)[0]) / (2 * h)

    for t in (0.03, 0.11, 0.2):
        g, gd, gdd, lam, ld, ldd = motion(t)
        h = 1e-4
        lagrange = (dT(t + h, "ld") - dT(t - h, "ld")) / (2 * h) - dT(t, "l")
        forcing = -(lagrange - I_a * ldd)
        got = loads.axis_moment(prm, gd, gdd, math.cos(lam), math.sin(lam))
        assert got == pytest.approx(forcing, rel=1e-5, abs=1e-12)
        # the momentum along n, and its angular impulse about the servo axis
        _, P, (s, ws, cs, w, mu2, n) = _strip_energy(fin, rho, g, gd, lam, ld)
        Pa, La = loads.strip_momentum(prm, gd, math.cos(lam), ld)
        assert Pa == pytest.approx(P, rel=1e-12)
        r, _, _ = fin_point_kinematics(s, 0.5 * cs, g, gd, lam, ld, fin.l1)
        Lz = float(np.sum(ws * mu2 * w * (r[:, 0] * n[1] - r[:, 1] * n[0])))
        assert La == pytest.approx(Lz, rel=1e-12)


# ----------------------------------------------------------------------------------------------
# limits where the strip reading must equal the lumped one

@pytest.mark.parametrize("flow", ["anchored", "relative"])
@pytest.mark.parametrize("experiment", ["forward", "turn", "anchored"])
def test_strip_on_a_rigid_rectangle_equals_the_lumped_reading(experiment, flow):
    """On the rectangle held broadside (a rigid joint, Lambda = 0) the strip water's momentum
    is ``m_a v_c`` (DESIGN §7 item 2; must-show 3), so with the solid ``m_p - m_a`` every metric
    equals the paper's lumped reading to round-off (eq 19's body moment)."""
    fish = paper_fish("rigid")
    base = ModelOptions(flow=flow)
    lumped = _metrics(fish, base, experiment)
    strip = _metrics(fish, dataclasses.replace(base, fin_added_mass="strip"), experiment)
    _close(strip, lumped, 1e-11, (experiment, flow))


def test_strip_on_a_rigid_trapezoid_differs_from_the_lumped_reading():
    """... but not for another planform: its c^2-weighted centroid is not its area centroid."""
    fish = _with_fin(paper_fish("rigid"), **PLANFORMS["trapezoid"])
    lumped = _metrics(fish, ModelOptions(), "forward")
    strip = _metrics(fish, ModelOptions(fin_added_mass="strip"), "forward")
    assert abs(strip["speed_m_s"][0] - lumped["speed_m_s"][0]) > 1e-6 * abs(lumped["speed_m_s"][0])


@pytest.mark.parametrize("experiment", ["forward", "turn"])
def test_full_inertia_changes_nothing_on_a_rigid_joint(experiment):
    """A rigid joint absorbs every moment about m: the full inertia's terms change nothing."""
    fish = _with_fin(paper_fish("rigid"), **PLANFORMS["ellipse"])
    a = _metrics(fish, ModelOptions(), experiment)
    b = _metrics(fish, ModelOptions(fin_inertia="full"), experiment)
    _close(b, a, 0.0, experiment)


def test_full_inertia_moves_the_feathering():
    """The servo axis's moments are several times K_S Lambda at 2 Hz (DESIGN §7 item 3): the
    feathering angle changes by far more than the engines' tolerance."""
    a = _metrics(FISH, ModelOptions(), "anchored")["max_feathering_deg"][0]
    b = _metrics(FISH, ModelOptions(fin_inertia="full"), "anchored")["max_feathering_deg"][0]
    assert abs(b - a) > 1.0


# ----------------------------------------------------------------------------------------------
# design columns

def test_fin_scalars_are_sweepable_design_columns():
    """C_root, C_tip, areal_density as design columns give, design by design, the numbers of
    the fish with that value (bitwise); a strip fin too light for its water is invalid."""
    fish = _with_fin(FISH, **PLANFORMS["trapezoid"])
    opt = ModelOptions(fin_added_mass="strip", fin_inertia="full")
    cols = {"C_root": np.array([0.02, 0.026, 0.03, 0.026]),
            "C_tip": np.array([0.012, 0.012, 0.0, 0.02]),
            "areal_density": np.array([0.0, 1.5, 0.0, 0.0]),
            "m_p": np.array([0.0166, 0.0166, 0.0166, 1e-4]), "freq": np.full(4, 2.0)}
    out = _metrics(fish, opt, "forward", cols=cols, n=4)
    for d in range(3):
        one = _metrics(fish.replace(**{k: float(v[d]) for k, v in cols.items() if k != "freq"}),
                       opt, "forward")
        for k in one:
            assert np.array_equal(np.asarray(out[k][d:d + 1]), np.asarray(one[k]),
                                  equal_nan=True), (d, k)
    assert out["status"][3] == STATUS_CODES["invalid_parameter"]
    assert math.isnan(out["speed_m_s"][3])


def test_a_base_fin_too_light_for_its_strip_water_is_refused():
    fish = _with_fin(FISH, m_p=1e-4)
    with pytest.raises(ParameterError, match="m_p"):
        _metrics(fish, ModelOptions(fin_added_mass="strip"), "forward")


def test_the_papers_fin_keeps_the_papers_columns():
    P, _ = fast.design_table({}, 1, fish=FISH, gait=Gait(), options=ANCH, experiment="forward")
    assert P.shape[1] == K.N_PARAM
    assert P[0, K.P_PLAN] == K.PLAN_RECTANGLE
    assert P[0, K.P_SC2] == FISH.fin.S and P[0, K.P_CC2] == FISH.fin.C
    extra = [K.P_GD, K.P_GJ, K.P_SA1, K.P_SA2H, K.P_SE, K.P_SD, K.P_SB4, K.P_NTABLE]
    assert np.all(P[0, extra] == 0.0)
    assert finrow.PLAN_CODES["rectangle"] == K.PLAN_RECTANGLE


# ----------------------------------------------------------------------------------------------
# routing

@pytest.mark.parametrize("experiment", ["forward", "turn", "anchored"])
def test_supports_every_rigid_fin_option(experiment):
    """The rigid fin's options are all on the fast engine, in every combination; a segmented
    fin is on it too, through its own driver (:mod:`.flexfin`) -- with the strip water, and
    under the relative flow in every experiment -- and the rigid fin's design table refuses
    it."""
    for opt in (ModelOptions(fin_added_mass="strip"), ModelOptions(fin_inertia="full"),
                ModelOptions(fin_added_mass="strip", fin_inertia="full", stopper="contact",
                             flow="relative")):
        assert fast.supports(_with_fin(FISH, **PLANFORMS["table"]), opt, experiment)
    assert fast.supports(FISH, ModelOptions(fin_segments=4, fin_added_mass="strip"),
                         experiment)
    relative = ModelOptions(fin_segments=2, flow="relative")
    assert fast.supports(FISH, relative, experiment)
    with pytest.raises(ParameterError, match="fin_segments"):
        fast.design_table({}, 1, fish=FISH, gait=Gait(), options=ModelOptions(fin_segments=4),
                          experiment=experiment)


# ----------------------------------------------------------------------------------------------
# quadrature convergence per planform (must-show 2), on the fast path

@pytest.mark.parametrize("shape", list(PLANFORMS))
def test_blade_element_quadrature_converges_per_planform(shape):
    """The anchored fin's metrics with n_span x n_chord = 4x2 .. 32x16 points approach the
    finest rule: the error of each refinement is below the previous one's and the 16 x 8 rule
    is within 1e-4 of the 32 x 16 one."""
    fish = _with_fin(FISH, **PLANFORMS[shape])
    rules = [(4, 2), (8, 4), (16, 8), (32, 16)]
    vals = []
    for ns, nc in rules:
        out = _metrics(fish, ModelOptions(n_span=ns, n_chord=nc), "anchored")
        vals.append(np.array([out["max_feathering_deg"][0], out["mean_thrust_n"][0]]))
    best = vals[-1]
    errs = [float(np.max(np.abs(v - best) / np.abs(best))) for v in vals[:-1]]
    assert errs[0] > errs[1] > errs[2], errs
    assert errs[2] < 1e-4, errs


@pytest.mark.parametrize("options", [ModelOptions(), ModelOptions(fin_added_mass="strip"),
                                     ModelOptions(fin_inertia="full"),
                                     ModelOptions(fin_added_mass="strip", fin_inertia="full")],
                         ids=["paper", "strip", "full", "strip+full"])
@pytest.mark.parametrize("shape", ["rectangle"] + list(PLANFORMS))
def test_vectorised_fin_columns_equal_the_physics_layers(shape, options):
    """The design table's vectorised fin columns (:func:`.finrow.fin_rows`) against
    :func:`.finrow.fin_row_values`, i.e. labriform.planform's integrals, masses and centroid
    fin by fin, over random designs (areal density on and off)."""
    fish = FISH if shape == "rectangle" else _with_fin(FISH, **PLANFORMS[shape])
    rng = np.random.default_rng(7)
    n = 6
    cols = {"S": np.full(n, fish.fin.S) if shape == "table" else rng.uniform(0.03, 0.04, n),
            "C": rng.uniform(0.015, 0.025, n), "l1": rng.uniform(0.005, 0.015, n),
            "m_p": rng.uniform(0.015, 0.02, n), "I_p": rng.uniform(3e-6, 4e-6, n),
            "rho": rng.uniform(990.0, 1030.0, n), "C_root": rng.uniform(0.02, 0.03, n),
            "C_tip": rng.uniform(0.0, 0.02, n),
            "areal_density": np.where(np.arange(n) % 2 == 0, 0.0, rng.uniform(0.5, 2.0, n))}
    out, ok = finrow.fin_rows(fish.fin, cols, options.fin_added_mass,
                              options.resolved_fin_inertia())
    for d in range(n):
        f = dataclasses.replace(fish.fin, **{k: float(v[d]) for k, v in cols.items()
                                            if k != "rho"})
        try:
            ref = finrow.fin_row_values(f, float(cols["rho"][d]), options.fin_added_mass,
                                        options.resolved_fin_inertia())
        except ParameterError:
            assert not ok[d]
            continue
        assert ok[d]
        for c, x in ref.items():
            # the product of inertia spin_sc is 0 for a rectangle (by symmetry): compared at
            # the scale of the plate's other second moments
            floor = (1e-13 * (ref[K.P_JSS] + ref[K.P_JCC]) if c == K.P_JSC else 1e-300)
            assert out[c][d] == pytest.approx(x, rel=1e-13, abs=floor), (K.PARAM_NAMES[c], d)


@pytest.mark.parametrize("stopper", ["reset", "contact"])
def test_fin_options_bitwise_identical_whatever_the_batch(stopper):
    """Each design's numbers do not depend on the batch, the chunking or the order (DESIGN §4)
    with a planform, the strip water and the full inertia, C_tip swept."""
    fish = _with_fin(FISH, **PLANFORMS["trapezoid"])
    opt = ModelOptions(stopper=stopper, fin_added_mass="strip", fin_inertia="full")
    rng = np.random.default_rng(11)
    n = 12
    cols = {"freq": rng.uniform(0.8, 3.0, n), "K_S": 10 ** rng.uniform(-5, -3, n),
            "C_tip": rng.uniform(0.0, 0.02, n)}
    P, opts = fast.design_table(cols, n, fish=fish, gait=Gait(), options=opt,
                                experiment="forward", **SHORT)
    whole = fast.run_table(P, opts, chunk=n).view(np.int64)
    for chunk in (1, 5):
        assert np.array_equal(fast.run_table(P, opts, chunk=chunk).view(np.int64), whole)
    perm = rng.permutation(n)
    assert np.array_equal(fast.run_table(P[perm], opts, chunk=4).view(np.int64), whole[perm])
