"""The contact stopper's fin-orbit shortcut (``engine/fast/orbit.py``) and the engine's status.

The shortcut is accepted only where the fin's state at a cycle start repeats after one fin-beat
cycle of a march from rest (the orbit that march reaches, of period T0); elsewhere the whole
protocol is marched. Both branches are held to the march here.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from labriform.cli import main
from labriform.designspace import STATUS_CODES
from labriform.engine import fast
from labriform.engine.fast import layout as K
from labriform.params import Gait, ModelOptions, paper_fish

CONTACT = ModelOptions(stopper="contact")
SHORT = {"settle": 5.0, "n_cycles": 3}


def _run(cols, experiment, method=K.METHOD_AUTO, **proto):
    n = len(next(iter(cols.values())))
    P, opts = fast.design_table(cols, n, fish=paper_fish("JF1"), gait=Gait(), options=CONTACT,
                                experiment=experiment, **proto)
    opts = opts.copy()
    opts[K.O_METHOD] = method
    return P, opts, fast.run_table(P, opts)


@pytest.mark.parametrize("experiment", ["forward", "turn"])
def test_accepted_orbit_equals_the_march(experiment):
    """Designs whose fin repeats its cycle (held on the stopper at the cycle start, or free and
    contracting) take the shortcut, and it gives the march's numbers to roundoff."""
    cols = {"freq": np.array([0.7, 1.5, 2.0, 2.5, 3.0]),
            "K_S": np.array([1.31e-4, 3e-4, 1.31e-4, 1e-3, 5e-4])}
    P, opts, short = _run(cols, experiment, **SHORT)
    assert np.all(np.isfinite(short[:, K.R_FINCYC]))          # every one on its orbit
    _, _, march = _run(cols, experiment, K.METHOD_INTEGRATE, **SHORT)
    m_short = fast.metrics_from_raw(short, P, experiment)
    m_march = fast.metrics_from_raw(march, P, experiment)
    for k in m_short:
        np.testing.assert_allclose(m_short[k], m_march[k], rtol=1e-9, atol=1e-12, err_msg=k)


def test_orbit_found_at_the_power_stroke_end_after_one_and_a_quarter_cycles():
    """A fin still returning at the cycle start (mid power stroke) and held on its stopper at the
    power stroke's end in cycles 0 and 1: cycle 1 repeats cycle 0 from there, so the orbit is
    found during cycle 1's first segment (``fin_cycles`` 1: one whole cycle marched) and it is
    the march's to roundoff."""
    cols = {"freq": np.array([1.5, 2.0, 2.6]), "K_S": np.array([1e-4, 1.31e-4, 5e-4])}
    P, opts, short = _run(cols, "forward", **SHORT)
    assert (short[:, K.R_FINCYC] == 1.0).all()
    _, _, march = _run(cols, "forward", K.METHOD_INTEGRATE, **SHORT)
    for c in (K.R_SPEED, K.R_WORK, K.R_THRUST, K.R_LMAX):
        np.testing.assert_allclose(short[:, c], march[:, c], rtol=1e-9, atol=1e-15)


def test_a_fin_that_never_repeats_its_cycle_is_marched():
    """A soft joint at 0.835 Hz: the fin's state at the cycle start does not repeat after one
    cycle within 300 s of a march from rest (no period-T0 orbit is reached), so the shortcut
    is refused and the design is marched -- bitwise what the march gives."""
    cols = {"freq": np.array([0.835]), "K_S": np.array([1.169e-5])}
    _, _, auto = _run(cols, "forward", **SHORT)
    _, _, march = _run(cols, "forward", K.METHOD_INTEGRATE, **SHORT)
    assert math.isnan(auto[0, K.R_FINCYC]) and auto[0, K.R_PATH] == K.PATH_MARCH
    assert np.array_equal(auto.view(np.int64), march.view(np.int64))
    # not a slow transient: it has not repeated by 300 s either
    P, opts = fast.design_table(cols, 1, fish=paper_fish("JF1"), gait=Gait(), options=CONTACT,
                                experiment="forward", settle=300.0)
    opts[K.O_ORBIT_MAXCYC] = 400
    assert math.isnan(fast.run_table(P, opts)[0, K.R_FINCYC])


def test_every_contact_map_is_checked_against_the_march_on_a_sample():
    rng = np.random.default_rng(5)
    cols = {"freq": rng.uniform(0.5, 3.0, 12), "K_S": 10 ** rng.uniform(-4.5, -3, 12)}
    P, opts, raw = _run(cols, "forward", **SHORT)
    assert np.isfinite(raw[:, K.R_FINCYC]).sum() >= 3
    assert fast.check_orbits(P, opts, raw) < 1e-9


def test_status_codes_and_nan_metrics():
    lim = math.radians(200.0)
    out = fast.evaluate_points({"freq": np.array([1.0, 3.0, -1.0])}, 3, fish=paper_fish("JF1"),
                               gait=Gait(), options=ModelOptions(servo_rate_limit=lim),
                               experiment="forward")
    assert out["status"].dtype == np.int8
    assert list(out["status"]) == [STATUS_CODES["ok"], STATUS_CODES["infeasible_servo"],
                                   STATUS_CODES["invalid_parameter"]]
    for k, v in out.items():
        if k != "status":
            assert math.isfinite(v[0]) and np.isnan(v[1:]).all(), k


def test_integration_failure_status_from_the_raw_outputs():
    P, _ = fast.design_table({"freq": np.array([1.0, 2.0])}, 2, fish=paper_fish("JF1"),
                             gait=Gait(), options=ModelOptions(), experiment="forward")
    raw = np.zeros((2, K.N_OUT))
    raw[1, K.R_SPEED] = np.nan             # a march that blew up
    st = fast.design_status(raw, P, "forward")
    assert list(st) == [STATUS_CODES["ok"], STATUS_CODES["integration_failure"]]


def test_fast_cli_refuses_an_infeasible_servo_like_the_reference(capsys):
    for engine in ("fast", "reference"):
        rc = main(["swim", "--freq", "3", "--option", "servo_rate_limit_deg_s=200",
                   "--engine", engine])
        err = capsys.readouterr()
        assert rc == 2, engine
        assert "inf" not in err.out
        lines = [ln for ln in err.err.splitlines() if ln.strip()]
        assert len(lines) == 1 and "servo_rate_limit 200.0 deg/s" in lines[0], (engine, lines)
