"""The fast batched engine against the reference path (DESIGN §4, §6; issue 3).

Tolerances are the issue's: speed and Strouhal number within 0.2 %, efficiencies within
0.5 %, max feathering within 0.2 deg, turning radius and period within 0.5 %. A gait with no
net thrust (rigid joint, P/R = 1) swims at ~1e-5 m/s, a residue of opposing forces; its
speed is checked against an absolute floor of 1e-6 m/s instead of a relative error.

Most designs here run a shortened protocol (settle 5 s, 3 window cycles) on both paths: the
same computation as the 30-s one -- rest at t = 0, transient, window -- at a fraction of the
reference's cost, and one that leans harder on the fast path's transient handling. The full
protocol is checked on a few designs here and on a wider spread under ``-m slow``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from labriform import designspace, sweep
from labriform import experiments as ex
from labriform.engine import fast
from labriform.engine.fast import drivers, etd
from labriform.engine.fast import jit as fast_jit
from labriform.engine.fast import layout as K
from labriform.params import Gait, ModelOptions, ParameterError, paper_fish

REL_TOL = {"speed_m_s": 2e-3, "speed_bl_s": 2e-3, "strouhal": 2e-3, "efficiency": 5e-3,
           "froude_efficiency": 5e-3, "cost_of_transport": 5e-3, "turning_radius_m": 5e-3,
           "turning_period_s": 5e-3, "mean_thrust_n": 2e-3}
ABS_FLOOR = {"speed_m_s": 1e-6, "speed_bl_s": 1e-5, "efficiency": 1e-9,
             "froude_efficiency": 1e-7, "mean_thrust_n": 1e-9}
MAX_FEATHERING_TOL_DEG = 0.2
SHORT = {"settle": 5.0, "n_cycles": 3}


def _fast(joint, values, options, experiment, settle=30.0, n_cycles=None):
    cols = {k: np.array([v], dtype=float) for k, v in values.items()}
    out = fast.evaluate_points(cols, 1, fish=paper_fish(joint), gait=Gait(), options=options,
                               experiment=experiment, settle=settle, n_cycles=n_cycles)
    return {k: float(v[0]) for k, v in out.items() if k != "status"}


def _reference(joint, values, options, experiment, settle=30.0, n_cycles=None):
    fish, gait = designspace.design_fish_gait(paper_fish(joint), Gait(), values)
    kw = {} if n_cycles is None else {"n_cycles": n_cycles}
    if experiment == "forward":
        r = ex.forward(fish, gait, options, settle=settle, keep_series=False, **kw)
    elif experiment == "turn":
        r = ex.turn(fish, gait, options, settle=settle, keep_series=False, **kw)
    else:
        r = ex.anchored(fish, gait, options, keep_series=False, **kw)
    return {k: float(getattr(r, k)) for k in designspace.METRICS[experiment]}


def _assert_agree(fast_m, ref_m, label):
    assert set(fast_m) == set(ref_m)
    for k, r in ref_m.items():
        f = fast_m[k]
        if k == "max_feathering_deg":
            assert abs(f - r) <= MAX_FEATHERING_TOL_DEG, (label, k, f, r)
        elif math.isnan(r):
            assert math.isnan(f), (label, k, f, r)     # undefined on both paths
        elif not math.isfinite(r):
            assert f == r, (label, k, f, r)
        else:
            tol = REL_TOL[k] * abs(r) + ABS_FLOOR.get(k, 0.0)
            assert abs(f - r) <= tol, (label, k, f, r, (f - r) / r if r else f - r)


ANCH, REL = ModelOptions(), ModelOptions(flow="relative")
CONTACT = ModelOptions(stopper="contact")

# (experiment, joint, design values, options, protocol)
CASES = [
    ("forward", "JF1", {"freq": 1.0}, ANCH, {}),                       # the paper's, full 30 s
    ("forward", "rigid", {"freq": 0.8, "pr": 3.0}, ANCH, {}),
    ("forward", "JF1", {"freq": 3.0}, ANCH, SHORT),
    ("forward", "JF2", {"freq": 2.0}, ANCH, SHORT),
    ("forward", "JF3", {"freq": 0.5}, ANCH, SHORT),
    ("forward", "JF4", {"freq": 2.0}, ANCH, SHORT),                    # stiff: I_p/K_D ~ 0.5 ms
    ("forward", "JF1", {"freq": 1.5, "K_S": 1e-5}, ANCH, SHORT),
    ("forward", "JF1", {"freq": 2.5, "K_S": 1e-3}, ANCH, SHORT),
    ("forward", "rigid", {"freq": 1.5, "pr": 1.0}, ANCH, SHORT),       # no net thrust
    ("forward", "rigid", {"freq": 1.0, "pr": 5.0}, ANCH, SHORT),
    ("forward", "JF1", {"freq": 1.5, "pr": 2.0}, ANCH, SHORT),
    ("forward", "JF1", {"freq": 2.0}, CONTACT, SHORT),
    ("forward", "JF1", {"freq": 1.5}, REL, SHORT),
    ("forward", "JF2", {"freq": 1.0}, ModelOptions(flow="relative", stopper="contact"), SHORT),
    ("forward", "JF1", {"freq": 2.0}, ModelOptions(aoa="3d"), SHORT),
    ("forward", "JF1", {"freq": 2.0}, ModelOptions(aoa="signed", stopper="contact"), SHORT),
    ("forward", "JF2", {"freq": 1.5}, ModelOptions(aoa="signed", flow="relative"), SHORT),
    ("forward", "JF1", {"freq": 2.5, "max_feathering": 0.25}, ANCH, SHORT),
    ("forward", "JF1", {"freq": 1.5, "amplitude": 35.0}, ANCH, SHORT),
    ("forward", "JF2", {"freq": 2.0}, ModelOptions(n_span=12, n_chord=4), SHORT),
    ("turn", "JF1", {"freq": 1.5}, ANCH, SHORT),
    ("turn", "rigid", {"freq": 1.0, "pr": 2.0}, ANCH, SHORT),
    ("turn", "JF1", {"freq": 2.0}, CONTACT, SHORT),
    ("turn", "JF1", {"freq": 1.5}, REL, SHORT),
    ("turn", "JF1", {"freq": 2.0}, ModelOptions(body_moment="full"), SHORT),
    ("turn", "JF3", {"freq": 1.5, "C_D": 0.6, "C_L": 3.0, "C_M": 1e-3}, ANCH, SHORT),
    ("anchored", "JF1", {"freq": 2.0}, ANCH, {}),
    ("anchored", "JF1", {"freq": 1.5}, CONTACT, {}),
]


def _id(case):
    exp, joint, values, opt, proto = case
    o = ",".join(f"{k}={getattr(opt, k)}" for k in ("stopper", "flow", "aoa", "body_moment",
                                                    "n_span", "n_chord")
                 if getattr(opt, k) != getattr(ModelOptions(), k))
    v = ",".join(f"{k}={v:g}" for k, v in values.items())
    return f"{exp}-{joint}-{v}" + (f"-{o}" if o else "") + ("-short" if proto else "")


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_fast_agrees_with_reference(case):
    exp, joint, values, opt, proto = case
    _assert_agree(_fast(joint, values, opt, exp, **proto),
                  _reference(joint, values, opt, exp, **proto), _id(case))


SLOW_CASES = [
    ("forward", "JF1", {"freq": 3.0}, ANCH, {}),
    ("forward", "JF1", {"freq": 0.5}, ANCH, {}),
    ("forward", "JF3", {"freq": 1.5}, ANCH, {}),
    ("forward", "JF4", {"freq": 1.0}, ANCH, {}),
    ("forward", "JF4", {"freq": 2.5}, ANCH, {}),
    ("forward", "JF1", {"freq": 1.0, "K_S": 1e-5}, ANCH, {}),
    ("forward", "JF1", {"freq": 2.0, "K_S": 1e-3}, ANCH, {}),
    ("forward", "rigid", {"freq": 1.0, "pr": 1.0}, ANCH, {}),
    ("forward", "rigid", {"freq": 1.0, "pr": 2.0}, ANCH, {}),
    ("forward", "JF1", {"freq": 1.0}, CONTACT, {}),
    ("forward", "JF1", {"freq": 2.5}, CONTACT, {}),
    ("forward", "JF1", {"freq": 1.0}, REL, {}),
    ("forward", "JF1", {"freq": 2.0}, REL, {}),
    ("forward", "JF3", {"freq": 0.5}, ModelOptions(flow="relative", stopper="contact"), {}),
    ("turn", "JF1", {"freq": 1.0}, ANCH, {}),
    ("turn", "JF1", {"freq": 2.5}, ANCH, {}),
    ("turn", "rigid", {"freq": 1.0, "pr": 3.0}, ANCH, {}),
    ("turn", "JF1", {"freq": 1.5}, CONTACT, {}),
    ("turn", "JF1", {"freq": 1.5}, REL, {}),
    ("turn", "JF4", {"freq": 2.0}, ANCH, {}),
    ("anchored", "JF3", {"freq": 1.0, "max_feathering": 0.2}, ANCH, {}),
]


@pytest.mark.slow
@pytest.mark.parametrize("case", SLOW_CASES, ids=[_id(c) for c in SLOW_CASES])
def test_fast_agrees_with_reference_full_protocol(case):
    exp, joint, values, opt, proto = case
    _assert_agree(_fast(joint, values, opt, exp, **proto),
                  _reference(joint, values, opt, exp, **proto), _id(case))


# ----------------------------------------------------------------------------------------------
# determinism

def _mixed_designs(n=48, seed=3):
    rng = np.random.default_rng(seed)
    return {"K_S": 10 ** rng.uniform(-5, -3, n), "freq": rng.uniform(0.5, 3.0, n),
            "pr": rng.choice([1.0, 1.5, 3.0], n), "C_D": rng.uniform(0.3, 0.6, n)}


@pytest.mark.parametrize("options", [ANCH, CONTACT], ids=["reset-anchored", "contact"])
def test_bitwise_identical_whatever_the_batch_size_or_order(options):
    cols = _mixed_designs(24 if options.stopper == "contact" else 48)
    n = cols["freq"].size
    P, opts = fast.design_table(cols, n, fish=paper_fish("JF1"), gait=Gait(), options=options,
                                experiment="forward")
    whole = fast.run_table(P, opts, chunk=n)
    bits = whole.view(np.int64)
    for chunk in (1, 3, 7, n - 1):
        assert np.array_equal(fast.run_table(P, opts, chunk=chunk).view(np.int64), bits), chunk
    perm = np.random.default_rng(0).permutation(n)
    shuffled = fast.run_table(P[perm], opts, chunk=5)
    assert np.array_equal(shuffled.view(np.int64), bits[perm])
    # a design alone gives the same bits as within the batch
    assert np.array_equal(fast.run_table(P[7:8], opts).view(np.int64), bits[7:8])


def test_bitwise_identical_whatever_the_thread_count():
    numba = pytest.importorskip("numba")
    cols = _mixed_designs(32)
    P, opts = fast.design_table(cols, 32, fish=paper_fish("JF1"), gait=Gait(),
                                options=ANCH, experiment="turn")
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = fast.run_table(P, opts)
        numba.set_num_threads(before)
        many = fast.run_table(P, opts)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one.view(np.int64), many.view(np.int64))


# ----------------------------------------------------------------------------------------------
# numerics

def test_etd_coefficients_are_the_phi_functions():
    """ETDRK4 coefficients against phi-functions from scipy's expm (Cox & Matthews 2002)."""
    fin = paper_fish().fin
    for K_S, K_D, h in ((1.31e-4, 4.64e-5, 0.01), (0.0018, 0.0064, 0.02), (0.0, 0.0, 0.05),
                        (1e-2, 0.05, 0.01)):
        A = np.array([[0.0, 1.0], [-K_S / fin.I_p, -K_D / fin.I_p]])
        out = np.zeros(etd.N_COEF)
        etd.etd_coefficients(A[1, 0], A[1, 1], h, out, np.zeros(etd.EXPM_SCRATCH))

        def phis(Z):
            M = np.zeros((5, 5))
            M[:2, :2] = Z
            M[1, 2] = M[2, 3] = M[3, 4] = 1.0
            E = scipy.linalg.expm(M)
            return E[:2, :2], E[:2, 2], E[:2, 3], E[:2, 4]

        E, p1, p2, p3 = phis(A * h)
        Eh, q1, _, _ = phis(A * h / 2)
        np.testing.assert_allclose(out[etd.C_E:etd.C_E + 4], E.ravel(), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(out[etd.C_EH:etd.C_EH + 4], Eh.ravel(), rtol=1e-12,
                                   atol=1e-14)
        np.testing.assert_allclose(out[etd.C_PHI1H:etd.C_PHI1H + 2], q1, rtol=1e-12, atol=1e-16)
        np.testing.assert_allclose(out[etd.C_B1:etd.C_B1 + 2], p1 - 3 * p2 + 4 * p3, rtol=1e-9,
                                   atol=1e-15)
        np.testing.assert_allclose(out[etd.C_B23:etd.C_B23 + 2], p2 - 2 * p3, rtol=1e-9,
                                   atol=1e-15)
        np.testing.assert_allclose(out[etd.C_B4:etd.C_B4 + 2], -p2 + 4 * p3, rtol=1e-9,
                                   atol=1e-15)


def test_periodic_shortcut_equals_marching_the_protocol():
    """The anchored/reset decomposition (one fin cycle, body over the table) is exact: it gives
    what marching fins and body together gives, to roundoff, on both of its branches."""
    cols = {"freq": np.array([0.7, 1.0, 3.0, 2.0, 1.2]),
            "K_S": np.array([1.31e-4, 1e-5, 1.31e-4, 0.0018, 3e-4]),
            "K_D": np.array([4.64e-5, 3.5e-6, 4.64e-5, 0.0064, 1e-4])}
    for exp in ("forward", "turn", "anchored"):
        P, opts = fast.design_table(cols, 5, fish=paper_fish("JF1"), gait=Gait(), options=ANCH,
                                    experiment=exp)
        short = fast.run_table(P, opts)
        o2 = opts.copy()
        o2[K.O_METHOD] = K.METHOD_INTEGRATE
        march = fast.run_table(P, o2)
        m_short = fast.metrics_from_raw(short, P, exp)
        m_march = fast.metrics_from_raw(march, P, exp)
        for k in m_short:
            np.testing.assert_allclose(m_short[k], m_march[k], rtol=2e-7, atol=1e-12,
                                       err_msg=f"{exp} {k}")
        if exp != "anchored":
            # both branches exercised: steady state by Newton, and the transient from rest
            assert set(short[:, K.R_PATH]) == {K.PATH_STEADY, K.PATH_TRANSIENT}


def test_step_refinement_converges():
    """Doubling the fixed steps changes no metric by more than a tenth of its tolerance."""
    cols = {"freq": np.array([0.5, 1.3, 3.0, 2.0]), "K_S": np.array([1e-5, 1.31e-4, 1e-3,
                                                                     0.0018])}
    for exp, options in (("forward", ANCH), ("forward", CONTACT), ("turn", ANCH)):
        res = []
        for scale in (1, 2):
            st = {k: v * scale for k, v in fast.STEP_SETTINGS.items() if k != "max_step"}
            st["max_step"] = fast.STEP_SETTINGS["max_step"] / scale
            P, opts = fast.design_table(cols, 4, fish=paper_fish("JF1"), gait=Gait(),
                                        options=options, experiment=exp, steps=st, **SHORT)
            res.append(fast.metrics_from_raw(fast.run_table(P, opts), P, exp))
        for k, v in res[0].items():
            if k == "max_feathering_deg":
                np.testing.assert_allclose(v, res[1][k], atol=0.02, err_msg=k)
            else:
                np.testing.assert_allclose(v, res[1][k], rtol=REL_TOL[k] / 10,
                                           atol=ABS_FLOOR.get(k, 0.0), err_msg=f"{exp} {k}")


def test_stiff_joints_neither_blow_up_nor_need_smaller_steps():
    """JF4 as printed (I_p / K_D ~ 0.5 ms) and stiffer: the exponential integrator's step is
    set by the stroke, not the damper -- a stiff batch takes the soft one's steps, stays finite
    and behaves like the rigid joint it approaches."""
    n = 40
    freq = np.linspace(0.5, 3.0, n)
    soft = {"freq": freq, "K_S": np.full(n, 1.31e-4), "K_D": np.full(n, 4.64e-5)}
    stiff = {"freq": freq, "K_S": np.full(n, 0.01), "K_D": np.full(n, 0.05)}  # I_p/K_D ~ 66 us
    results = {}
    for name, cols in (("soft", soft), ("stiff", stiff)):
        P, opts = fast.design_table(cols, n, fish=paper_fish("JF1"), gait=Gait(), options=ANCH,
                                    experiment="forward")
        for col in (K.P_NP, K.P_NR):    # same steps whatever the joint
            assert np.array_equal(P[:, col], fast.design_table(
                soft, n, fish=paper_fish("JF1"), gait=Gait(), options=ANCH,
                experiment="forward")[0][:, col])
        raw = fast.run_table(P, opts)
        results[name] = fast.metrics_from_raw(raw, P, "forward")
    m = results["stiff"]
    assert np.all(np.isfinite(m["speed_m_s"])) and np.all(np.isfinite(m["efficiency"]))
    # nearly rigid in the recovery: barely feathers, and drags itself backwards
    assert np.all(m["max_feathering_deg"] < 0.5)
    rigid = fast.evaluate_points({"freq": freq}, n, fish=paper_fish("rigid"), gait=Gait(),
                                 options=ANCH, experiment="forward")
    np.testing.assert_allclose(m["speed_m_s"], rigid["speed_m_s"], atol=5e-4)


def test_transient_check_uses_the_reference_protocol_for_slow_designs():
    """A slow design has not settled by t1 = 30 s: the fast path must integrate the same
    transient from rest (its steady state would be several percent off)."""
    fish = paper_fish("JF4")
    P, opts = fast.design_table({"freq": np.array([1.0])}, 1, fish=fish, gait=Gait(),
                                options=ANCH, experiment="forward")
    raw = fast.run_table(P, opts)
    assert raw[0, K.R_PATH] == K.PATH_TRANSIENT
    long = fast.evaluate_points({"freq": np.array([1.0])}, 1, fish=fish, gait=Gait(),
                                options=ANCH, experiment="forward", settle=3000.0)
    assert abs(long["speed_m_s"][0] / raw[0, K.R_SPEED] - 1) > 0.01


# ----------------------------------------------------------------------------------------------
# the design table and the sweep contract

def test_k_s_sweep_keeps_kappa_unless_k_d_given():
    j = paper_fish("JF2").joint
    P, _ = fast.design_table({"K_S": np.array([1e-5, 1e-3])}, 2, fish=paper_fish("JF2"),
                             gait=Gait(), options=ANCH, experiment="forward")
    np.testing.assert_allclose(P[:, K.P_KD] / P[:, K.P_KS], j.kappa, rtol=1e-14)
    P, _ = fast.design_table({"K_S": np.array([1e-5, 1e-3]), "K_D": np.array([1e-6, 2e-6])}, 2,
                             fish=paper_fish("JF2"), gait=Gait(), options=ANCH,
                             experiment="forward")
    np.testing.assert_array_equal(P[:, K.P_KD], [1e-6, 2e-6])
    # same semantics as Fish.replace / designspace.design_fish_gait, rigid base included
    for base in ("JF1", "rigid"):
        fish, _ = designspace.design_fish_gait(paper_fish(base), Gait(), {"K_S": 2e-4})
        P, _ = fast.design_table({"K_S": np.array([2e-4])}, 1, fish=paper_fish(base),
                                 gait=Gait(), options=ANCH, experiment="forward")
        assert P[0, K.P_KD] == pytest.approx(fish.joint.K_D, rel=1e-15)
        assert P[0, K.P_FLEX] == 1.0


def test_invalid_designs_are_nan_like_the_reference_path():
    lim = math.radians(200.0)
    ds = sweep.evaluate_points({"freq": [1.0, 3.0, -1.0], "K_S": [1e-4, 1e-4, 1e-4]},
                               options=ModelOptions(servo_rate_limit=lim))
    assert np.isfinite(ds["speed_m_s"].values[0])
    assert np.isnan(ds["speed_m_s"].values[1])   # peak servo rate 471 deg/s > 200 deg/s
    assert np.isnan(ds["speed_m_s"].values[2])   # negative frequency
    ds = sweep.evaluate_points({"K_S": [-1.0, 1e-4]})
    assert np.isnan(ds["efficiency"].values[0]) and np.isfinite(ds["efficiency"].values[1])
    with pytest.raises(ParameterError):
        sweep.evaluate_points({"not_a_parameter": [1.0]})


def test_sweep_api_uses_the_fast_engine_with_the_contract_keys():
    for exp in designspace.EXPERIMENTS:
        assert fast.supports(paper_fish(), ModelOptions(), exp)
        out = fast.evaluate_points({"freq": np.array([1.0, 2.0])}, 2, fish=paper_fish(),
                                   gait=Gait(), options=ANCH, experiment=exp)
        assert set(out) == set(designspace.METRICS[exp]) | {"status"}
        assert all(v.shape == (2,) for v in out.values())
        assert out["status"].dtype == np.int8 and np.all(out["status"] == 0)
    ds = sweep.evaluate({"K_S": np.geomspace(1e-5, 1e-3, 3), "freq": [1.0, 2.0]})
    assert ds["efficiency"].dims == ("K_S", "freq") and ds.attrs["engine"] == "fast"


def test_progress_is_reported_between_chunks():
    calls = []
    fast.evaluate_points({"freq": np.linspace(1, 2, 10)}, 10, fish=paper_fish(), gait=Gait(),
                         options=ANCH, experiment="forward", chunk=4,
                         progress=lambda d, n: calls.append((d, n)))
    assert calls == [(4, 10), (8, 10), (10, 10)]


def test_kernels_are_kept_in_numba_s_on_disk_cache():
    """After a run, the entry points' compiled code is on disk (``cache=True``), so a new
    process loads it instead of compiling again."""
    import numba
    fast.warmup()                                     # batches of one: run_serial
    n = fast.SERIAL_MAX + 1                           # and a batch on threads: run_serial too
    fast.evaluate_points({"freq": np.linspace(1, 2, n)}, n, fish=paper_fish(), gait=Gait(),
                         options=ANCH, experiment="forward")
    if numba.config.CACHE_DIR:
        pytest.skip("NUMBA_CACHE_DIR relocates the cache")
    here = Path(drivers.__file__).parent / "__pycache__"
    for name in ("run_serial", "run_design"):
        assert list(here.glob(f"drivers.{name}-*.nbi")), name
    # the sources are what the cache was made from: nothing is dropped
    assert not fast_jit.drop_stale_cache()
    assert (here / "kernel-sources.sha256").read_text() != ""


def test_signed_aoa_reading_on_the_stopper_is_alpha_90():
    """A fin held on its stopper in the anchored flow meets the water at alpha = 90 deg, so the
    ``signed`` reading equals the paper's there: a rigid joint gives identical metrics. (The
    kernel forms ``v.m = -c gamma_dot sin(Lambda)`` exactly; the reference path's
    ``vx cos(g) + vy sin(g)`` leaves a roundoff sign on the stopper -- see the engine notes.)"""
    cols = {"freq": np.array([0.8, 2.0]), "pr": np.array([1.0, 3.0])}
    a = fast.evaluate_points(cols, 2, fish=paper_fish("rigid"), gait=Gait(),
                             options=ModelOptions(aoa="signed"), experiment="forward")
    b = fast.evaluate_points(cols, 2, fish=paper_fish("rigid"), gait=Gait(), options=ANCH,
                             experiment="forward")
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
