"""The extrapolated transient (:mod:`labriform.engine.fast.periodic` notes): where the body's
transient from rest has not died by the window, it is replayed only until the linearised cycle
map predicts the window start; this must give the full replay's numbers to the stated margin,
refuse where its error estimate is not trustworthy, and leave the default forward run bitwise
unchanged."""
import math

import numpy as np
import pytest

from labriform.engine.fast import layout as K
from labriform.engine.fast import table
from labriform.engine.fast.periodic import (
    EXTRAP_QMAX,
    EXTRAP_TOL,
    accept_prediction,
    speed_margin,
)
from labriform.params import Gait, ModelOptions, paper_fish


def _raw(cols, n, options, experiment, method):
    P, opts = table.design_table(cols, n, fish=paper_fish("JF1"), gait=Gait(), options=options,
                                 experiment=experiment)
    opts[K.O_METHOD] = method
    return P, table.run_table(P, opts)


#: turning designs across the benchmark map's range (transient alive at the window start)
TURN = {"freq": np.linspace(1.2, 3.0, 12), "K_S": np.geomspace(2e-5, 1e-3, 12)}


def test_turning_extrapolated_transient_equals_the_full_replay():
    P, auto = _raw(TURN, 12, ModelOptions(), "turn", K.METHOD_AUTO)
    _, full = _raw(TURN, 12, ModelOptions(), "turn", K.METHOD_REPLAY)
    assert (full[:, K.R_PATH] == K.PATH_TRANSIENT).all()
    # the full replay goes to the window start; the shortcut stops earlier on most designs
    assert (full[:, K.R_REPLAY] == P[:, K.P_K]).all()
    short = auto[:, K.R_REPLAY] < P[:, K.P_K]
    assert short.sum() >= 6
    for c in (K.R_DPSI, K.R_ARC):
        rel = np.abs(auto[:, c] - full[:, c]) / np.abs(full[:, c])
        # the state is held to EXTRAP_TOL; the window's metrics follow it within a factor ~10
        assert rel.max() <= 10 * EXTRAP_TOL, (c, rel.max())
        assert (rel[~short] == 0.0).all()            # not extrapolated: the same replay, bitwise
    for c in (K.R_WORK, K.R_THRUST, K.R_LMAX):       # the fin is untouched
        np.testing.assert_array_equal(auto[:, c], full[:, c])


def test_default_forward_run_is_the_plain_replay_bitwise():
    cols = {"freq": np.linspace(0.5, 3.0, 8), "K_S": np.geomspace(1e-5, 1e-3, 8)}
    _, auto = _raw(cols, 8, ModelOptions(), "forward", K.METHOD_AUTO)
    _, full = _raw(cols, 8, ModelOptions(), "forward", K.METHOD_REPLAY)
    np.testing.assert_array_equal(auto, full)


def test_contact_extrapolated_transient_equals_the_full_replay():
    # contact-stopper designs of the benchmark map: the body's V changes sign inside the cycle
    # (almost no net speed); extrapolated once within the orbit's stage margins
    cols = {"freq": np.linspace(0.8, 2.8, 6), "K_S": np.geomspace(1e-5, 1e-3, 6)}
    _, auto = _raw(cols, 6, ModelOptions(stopper="contact"), "forward", K.METHOD_AUTO)
    _, full = _raw(cols, 6, ModelOptions(stopper="contact"), "forward", K.METHOD_REPLAY)
    rel = np.abs(auto[:, K.R_SPEED] - full[:, K.R_SPEED]) / np.abs(full[:, K.R_SPEED])
    short = auto[:, K.R_REPLAY] < full[:, K.R_REPLAY]   # (NaN: marched, no body replay)
    assert short.sum() >= 2
    assert (rel[~short] == 0.0).all()
    assert rel.max() <= 10 * EXTRAP_TOL


def test_speed_margin_is_the_smallest_stage_speed():
    P, _ = table.design_table({"freq": np.array([1.5])}, 1, fish=paper_fish("JF1"), gait=Gait(),
                              options=ModelOptions(), experiment="forward")
    prm = P[0]
    ns = 50
    st = np.zeros((ns, 9))
    st[:, 0] = 0.01
    w = 0.02 * np.sin(np.linspace(0.0, 2 * math.pi, ns))     # fin momentum / m_x [m/s]
    st[:, 5:9] = w[:, None]
    # body speed 0.05 m/s (decaying under drag) against a 0.02 m/s oscillation: V > 0 throughout
    m = speed_margin(0.05, st, prm)
    assert 0.02 < m < 0.05
    assert speed_margin(-0.05, st, prm) > 0.0           # one sign (negative): a margin too
    # V crosses zero inside the cycle: the margin is the stage closest to the crossing
    m = speed_margin(0.01, st, prm)
    assert 0.0 < m < 0.005
    st[0, 5] = 0.01                                      # the first stage exactly at V = 0
    assert speed_margin(0.01, st, prm) == 0.0


def test_accept_prediction_needs_a_steady_geometric_decay():
    inf = math.inf
    small = EXTRAP_TOL * 1e-3
    assert not accept_prediction(small, inf, inf)                     # too few changes
    assert accept_prediction(small, 2 * small, 4 * small)            # q = 1/2: remainder small
    assert accept_prediction(-small, -2 * small, -4 * small)
    assert not accept_prediction(small, -2 * small, 4 * small)       # a change of sign
    q = 0.5 * (1 + EXTRAP_QMAX)                                      # too slow a decay
    assert not accept_prediction(small, small / q, small / q ** 2)
    big = 2 * EXTRAP_TOL
    assert not accept_prediction(big, 2 * big, 4 * big)               # remainder 2 tol: not yet
    assert accept_prediction(0.0, 0.0, 1.0)                           # converged to round-off


@pytest.mark.parametrize("experiment", ["forward", "turn"])
def test_extrapolation_does_not_depend_on_the_batch(experiment):
    cols = {"freq": np.linspace(1.2, 3.0, 6), "K_S": np.geomspace(2e-5, 1e-3, 6)}
    _, whole = _raw(cols, 6, ModelOptions(), experiment, K.METHOD_AUTO)
    _, one = _raw({k: v[3:4] for k, v in cols.items()}, 1, ModelOptions(), experiment,
                  K.METHOD_AUTO)
    np.testing.assert_array_equal(whole[3], one[0])


def test_every_map_checks_a_sample_of_its_extrapolated_transients():
    P, opts = table.design_table(TURN, 12, fish=paper_fish("JF1"), gait=Gait(),
                                 options=ModelOptions(), experiment="turn")
    raw = table.run_table(P, opts)
    worst = table.check_transients(P, opts, raw)
    assert 0.0 < worst <= table.TRANSIENT_CHECK_TOL          # extrapolated, and close
    # a sampled design's heading change 1e-4 off: the check sees it
    k_left = P[:, K.P_K]
    idx = np.flatnonzero(raw[:, K.R_REPLAY] < k_left)
    bad = raw.copy()
    bad[idx, K.R_DPSI] *= 1.0 + 1e-4
    assert table.check_transients(P, opts, bad) > table.TRANSIENT_CHECK_TOL
    # nothing extrapolated (the full replay): nothing to check
    opts[K.O_METHOD] = K.METHOD_REPLAY
    assert table.check_transients(P, opts, table.run_table(P, opts)) == 0.0


@pytest.mark.parametrize("check, match, options, experiment, method", [
    ("check_transients", "extrapolated transient differs", ModelOptions(), "turn",
     K.METHOD_REPLAY),
    ("check_sections", "section-map shortcut differs", ModelOptions(flow="relative"),
     "forward", K.METHOD_INTEGRATE),
], ids=["transient", "section"])
def test_a_map_whose_sample_disagrees_is_run_in_full(monkeypatch, check, match, options,
                                                     experiment, method):
    """The fall-back of :func:`table.evaluate_points`: a sampled check above its tolerance
    warns and reruns the whole map in full (every transient replayed; the section map's
    designs marched)."""
    cols = {k: v[::3] for k, v in TURN.items()}
    n = cols["freq"].size
    kw = dict(fish=paper_fish("JF1"), gait=Gait(), options=options, experiment=experiment)
    P, opts = table.design_table(cols, n, **kw)
    opts[K.O_METHOD] = method
    full = table.metrics_from_raw(table.run_table(P, opts), P, experiment, np.full(n, 0.15))
    monkeypatch.setattr(table, check, lambda *a: 1.0)
    with pytest.warns(RuntimeWarning, match=match):
        out = table.evaluate_points(cols, n, **kw)
    for name, v in full.items():
        np.testing.assert_array_equal(out[name], v)