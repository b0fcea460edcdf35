"""The relative flow's section map (:mod:`labriform.engine.fast.coupled`): the forward run as
the iteration of the body's one-dimensional cycle map, its window from interpolants through a
few exact cycles. It must give the full march's numbers, be exactly the march when the map is
iterated exactly, refuse (march) where it is not believed, and be checked on every map."""
import math

import numpy as np
import pytest

from labriform.engine.fast import layout as K
from labriform.engine.fast import table
from labriform.engine.fast.coupled import (
    N_SEC,
    S_LB,
    S_WA,
    S_WB,
    S_XA,
    S_XB,
    probe_map,
)
from labriform.params import Gait, ModelOptions, paper_fish

REL = ModelOptions(flow="relative")
#: the benchmark map's range (K_S x frequency), a design per point
MAP = {"K_S": np.geomspace(1e-5, 1e-3, 40), "freq": np.linspace(0.5, 3.0, 40)}


def _raw(cols, options, method=K.METHOD_AUTO, joint="JF1", **kw):
    n = len(next(iter(cols.values())))
    P, opts = table.design_table(cols, n, fish=paper_fish(joint), gait=Gait(), options=options,
                                 experiment="forward", **kw)
    opts[K.O_METHOD] = method
    return P, opts, table.run_table(P, opts)


def _assert_close(a, b, rtol, lam_tol=1e-9):
    # the arc (no forward metric uses it) integrates |V|, whose kink where V changes sign in
    # the early cycles the interpolants follow less closely: held to 10 rtol
    for c in (K.R_SPEED, K.R_WORK, K.R_THRUST, K.R_ARC):
        rel = np.abs(a[:, c] - b[:, c]) / np.abs(b[:, c])
        assert rel.max() <= (10 * rtol if c == K.R_ARC else rtol), (K.OUT_NAMES[c], rel.max())
    assert np.abs(a[:, K.R_LMAX] - b[:, K.R_LMAX]).max() <= lam_tol


@pytest.mark.parametrize("options", [
    REL,
    ModelOptions(flow="relative", fin_added_mass="strip", fin_inertia="full"),
    ModelOptions(flow="relative", aoa="3d", body_moment="full"),
], ids=["paper", "strip-full", "3d-fullmoment"])
def test_section_map_equals_the_march(options):
    P, _, auto = _raw(MAP, options)
    _, _, march = _raw(MAP, options, K.METHOD_INTEGRATE)
    assert (march[:, K.R_PATH] == K.PATH_MARCH).all()
    assert (auto[:, K.R_PATH] == K.PATH_SECTION).all()
    # a handful of exact cycles instead of the protocol's 25-100
    assert auto[:, K.R_NEWTON].max() <= 9 and (P[:, K.P_K] + 10 >= 25).all()
    _assert_close(auto, march, 1e-6)


def test_short_settling_transient_alive_in_the_window():
    # a 3-s settle: the transient is far from dead at the window (K = 2..9 cycles): the
    # interpolants carry it, held to the march, or the design is marched
    _, _, auto = _raw(MAP, REL, settle=3.0)
    _, _, march = _raw(MAP, REL, K.METHOD_INTEGRATE, settle=3.0)
    sec = auto[:, K.R_PATH] == K.PATH_SECTION
    assert sec.any()
    # accepted when the last node changed the window by < 1e-6 (INTERP_TOL): the error left
    # is of that order (measured up to 1.3e-6 on the thrust here)
    _assert_close(auto[sec], march[sec], 3e-6)
    # where the interpolants do not agree the design is the march, bitwise
    np.testing.assert_array_equal(auto[~sec][:, :K.R_PATH], march[~sec][:, :K.R_PATH])


def test_rigid_joint_and_feathering_limit():
    cols = {"freq": np.linspace(0.6, 2.6, 6), "pr": np.linspace(1.5, 4.0, 6)}
    _, _, auto = _raw(cols, REL, joint="rigid")
    _, _, march = _raw(cols, REL, K.METHOD_INTEGRATE, joint="rigid")
    assert (auto[:, K.R_PATH] == K.PATH_SECTION).all()
    _assert_close(auto, march, 1e-6)
    assert (auto[:, K.R_LMAX] == 0.0).all()
    cols = {"freq": np.linspace(0.8, 2.8, 6), "max_feathering": np.full(6, 0.3)}
    _, _, auto = _raw(cols, REL)
    _, _, march = _raw(cols, REL, K.METHOD_INTEGRATE)
    assert np.isclose(march[:, K.R_LMAX], 0.3).sum() >= 3      # the limit is reached
    _assert_close(auto, march, 1e-6)


def test_paths_the_section_map_does_not_take():
    cols = {"freq": np.array([1.0, 2.0])}
    for options, exp in ((ModelOptions(flow="relative", stopper="contact"), "forward"),
                         (REL, "turn")):
        P, opts = table.design_table(cols, 2, fish=paper_fish("JF1"), gait=Gait(),
                                     options=options, experiment=exp)
        assert (table.run_table(P, opts)[:, K.R_PATH] == K.PATH_MARCH).all()
    # the full-replay twin marches
    _, _, raw = _raw(cols, REL, K.METHOD_REPLAY)
    assert (raw[:, K.R_PATH] == K.PATH_MARCH).all()


def _design(freq, K_S):
    P, opts = table.design_table({"freq": np.array([freq]), "K_S": np.array([K_S])}, 1,
                                 fish=paper_fish("JF1"), gait=Gait(), options=REL,
                                 experiment="forward")
    return P, opts, (P[0], opts, *table.kernel_inputs(P[0], opts))


def _g(args, u):
    r = np.zeros((1, 1 + N_SEC))
    probe_map(*args, np.array([u]), r)
    return r[0]


@pytest.mark.parametrize("freq, K_S", [(0.5, 1e-5), (1.7, 1e-4), (3.0, 1e-3)])
def test_iterating_the_exact_map_is_the_march(freq, K_S):
    """The decomposition itself (no interpolation): the section-to-section cycles from rest,
    summed over the window as the module notes say, are the march to round-off."""
    P, opts, args = _design(freq, K_S)
    march = table.run_table(P, np.where(np.arange(opts.size) == K.O_METHOD,
                                        K.METHOD_INTEGRATE, opts))[0]
    k, n = int(P[0, K.P_K]), int(opts[K.O_NCYCLES])
    u = probe_map(*args, np.zeros(0), np.zeros((0, 1 + N_SEC)))
    rows = []
    for _ in range(k + n):
        r = _g(args, u)
        rows.append(r)
        u = r[0]
    rows = np.array(rows)
    X = rows[k - 1, 1 + S_XB] + rows[k:k + n, 1 + S_XA].sum() + rows[k:k + n - 1, 1 + S_XB].sum()
    W = rows[k - 1, 1 + S_WB] + rows[k:k + n, 1 + S_WA].sum() + rows[k:k + n - 1, 1 + S_WB].sum()
    T0 = P[0, K.P_T0]
    assert math.isclose(X / (n * T0), march[K.R_SPEED], rel_tol=1e-12)
    assert math.isclose(W / n, march[K.R_WORK], rel_tol=1e-12)
    assert max(rows[k - 1:k + n - 1, 1 + S_LB]) == pytest.approx(march[K.R_LMAX], abs=1e-14)


def test_the_map_contracts_to_one_fixed_point():
    # from either side the exact map converges to the same fixed point, at the rate the
    # shortcut's secant slope reports
    P, opts, args = _design(1.5, 1e-4)
    raw = table.run_table(P, opts)[0]
    u = 0.0
    for _ in range(80):
        u = _g(args, u)[0]
    v = 10 * u
    for _ in range(80):
        v = _g(args, v)[0]
    assert abs(u - v) <= 1e-13 * abs(u)
    h = 1e-6 * abs(u)
    lam = (_g(args, u + h)[0] - _g(args, u - h)[0]) / (2 * h)
    assert 0.0 < lam < 1.0
    assert raw[K.R_LAMC] == pytest.approx(lam, rel=1e-3)


def test_every_map_checks_a_sample_of_its_sections():
    P, opts, raw = _raw(MAP, REL)
    worst = table.check_sections(P, opts, raw)
    assert 0.0 < worst <= table.SECTION_CHECK_TOL
    bad = raw.copy()
    bad[:, K.R_SPEED] *= 1.0 + 1e-4
    assert table.check_sections(P, opts, bad) > table.SECTION_CHECK_TOL
    opts[K.O_METHOD] = K.METHOD_INTEGRATE
    assert table.check_sections(P, opts, table.run_table(P, opts)) == 0.0


def test_section_map_does_not_depend_on_the_batch():
    _, _, whole = _raw(MAP, REL)
    _, _, one = _raw({k: v[17:18] for k, v in MAP.items()}, REL)
    np.testing.assert_array_equal(whole[17], one[0])


def test_section_map_agrees_with_the_reference_path():
    """The whole chain -- section map on the fast engine vs the reference path's scipy
    integration of the coupled model -- on the full 30-s protocol. Measured: speed 2.1e-5,
    efficiencies up to 6.3e-5, max feathering 4e-5 deg (the fast engine's fixed steps; the
    section map adds ~1e-8). Held to 2e-4 and 1e-3 deg, ten times tighter than the engines'
    stated tolerances (0.2 %, 0.5 %, 0.2 deg)."""
    from labriform import experiments as ex
    fish = paper_fish("JF1")
    cols = {"freq": np.array([2.0])}
    P, opts = table.design_table(cols, 1, fish=fish, gait=Gait(), options=REL,
                                 experiment="forward")
    assert table.run_table(P, opts)[0, K.R_PATH] == K.PATH_SECTION
    fast = table.evaluate_points(cols, 1, fish=fish, gait=Gait(), options=REL,
                                 experiment="forward")
    ref = ex.run("forward", fish, Gait(frequency=2.0), REL, keep_series=False).metrics()
    for k in ("speed_m_s", "efficiency", "froude_efficiency", "cost_of_transport"):
        assert abs(fast[k][0] - ref[k]) <= 2e-4 * abs(ref[k]), (k, fast[k][0], ref[k])
    assert abs(fast["max_feathering_deg"][0] - ref["max_feathering_deg"]) <= 1e-3
