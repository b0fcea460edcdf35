"""Sobol' sensitivity indices (issue 12): the generic estimator against the Ishigami function's
analytic indices, its determinism and checks, the failure policy; then the labriform model,
where a parameter that symmetry rules out must get a total index of zero; then the command."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from labriform.cli import main
from labriform.io import apply_option
from labriform.params import ModelOptions, ParameterError
from labriform.sensitivity import (
    DEFAULT_N_BASE,
    MAX_EVALUATIONS,
    MAX_N_BASE,
    check_n_base,
    sensitivity,
    sobol_indices,
)

# --------------------------------------------------------------------------------------------
# the generic estimator: Ishigami, f = sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3

A, B = 7.0, 0.1
PI_BOUNDS = [[-math.pi, math.pi]] * 3


def ishigami(X):
    return np.sin(X[:, 0]) + A * np.sin(X[:, 1]) ** 2 + B * X[:, 2] ** 4 * np.sin(X[:, 0])


def ishigami_analytic(a=A, b=B):
    """Analytic S1 and ST (Ishigami & Homma 1990; Sobol' & Levitan 1999): the partial
    variances V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8, V3 = 0 and the interaction
    V13 = b^2 pi^8 (1/18 - 1/50) over V = V1 + V2 + V13."""
    V1 = 0.5 * (1.0 + b * math.pi**4 / 5.0) ** 2
    V2 = a * a / 8.0
    V13 = b * b * math.pi**8 * (1.0 / 18.0 - 1.0 / 50.0)
    V = V1 + V2 + V13
    return np.array([V1, V2, 0.0]) / V, np.array([V1 + V13, V2, V13]) / V


def test_ishigami_analytic_values_are_the_published_ones():
    S1, ST = ishigami_analytic()
    np.testing.assert_allclose(S1, [0.3139, 0.4424, 0.0], atol=1e-4)
    np.testing.assert_allclose(ST, [0.5576, 0.4424, 0.2437], atol=1e-4)


@pytest.fixture(scope="module")
def ishigami_default():
    return sobol_indices(ishigami, PI_BOUNDS, names=("x1", "x2", "x3"))


def test_ishigami_within_0_05_at_the_default_sample_size(ishigami_default):
    r = ishigami_default
    S1, ST = ishigami_analytic()
    assert r.n_base == DEFAULT_N_BASE and r.n_evaluations == DEFAULT_N_BASE * (3 + 2)
    np.testing.assert_allclose(r.S1, S1, atol=0.05)
    np.testing.assert_allclose(r.ST, ST, atol=0.05)
    # the intervals are real half-widths, and not absurdly wide
    assert np.all(r.S1_conf > 0) and np.all(r.ST_conf > 0)
    assert np.all(r.S1_conf < 0.15) and np.all(r.ST_conf < 0.15)


def test_ishigami_indices_are_consistent(ishigami_default):
    r = ishigami_default
    assert r.S1.sum() <= 1.0 + 0.05           # first-order shares cannot exceed the variance
    assert r.ST.sum() >= r.S1.sum() - 0.05    # x1 and x3 interact: sum ST > sum S1
    assert np.all(r.ST >= r.S1 - 0.05)
    assert r.n_failed == r.n_dropped == 0


def test_same_seed_same_indices_other_seed_other_sample():
    a = sobol_indices(ishigami, PI_BOUNDS, n_base=256, seed=3)
    b = sobol_indices(ishigami, PI_BOUNDS, n_base=256, seed=3)
    c = sobol_indices(ishigami, PI_BOUNDS, n_base=256, seed=4)
    for k in ("S1", "S1_conf", "ST", "ST_conf"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))   # bitwise
    np.testing.assert_array_equal(a.X, b.X)
    assert not np.array_equal(a.X, c.X)
    # seed 0 too (SALib's bootstrap would otherwise fall back to the global RNG)
    np.random.seed(1)
    d = sobol_indices(ishigami, PI_BOUNDS, n_base=64, seed=0)
    np.random.seed(2)
    e = sobol_indices(ishigami, PI_BOUNDS, n_base=64, seed=0)
    np.testing.assert_array_equal(d.ST_conf, e.ST_conf)


def test_second_order_interaction_is_x1_x3():
    r = sobol_indices(ishigami, PI_BOUNDS, n_base=1024, calc_second_order=True)
    _, ST = ishigami_analytic()
    assert r.n_evaluations == 1024 * (2 * 3 + 2)
    assert r.S2[0, 2] == pytest.approx(ST[2], abs=0.1)    # V13 / V: x3 acts only through x1
    assert abs(r.S2[0, 1]) < 0.1 and abs(r.S2[1, 2]) < 0.1


@pytest.mark.parametrize("n_base, match", [
    (1000, "power of 2 \\(nearest: 512 or 1024\\)"),
    (4, "integer in \\[8, "),
    (2 * MAX_N_BASE, "integer in \\[8, "),
    (True, "must be an integer"),
    (64.0, "must be an integer"),
])
def test_n_base_is_checked(n_base, match):
    with pytest.raises(ParameterError, match=match):
        sobol_indices(ishigami, PI_BOUNDS, n_base=n_base)


def test_the_number_of_evaluations_is_capped():
    with pytest.raises(ParameterError, match=f"more than {MAX_EVALUATIONS}"):
        check_n_base(MAX_N_BASE, 32)
    assert check_n_base(MAX_N_BASE, 3) == MAX_N_BASE


@pytest.mark.parametrize("kw, match", [
    ({"bounds": [[0.0, 1.0], [2.0, 1.0]]}, "row 1"),
    ({"bounds": [0.0, 1.0]}, "shape \\(D, 2\\)"),
    ({"confidence": 1.0}, "confidence"),
    ({"seed": -1}, "seed"),
    ({"max_failed": 1.5}, "max_failed"),
])
def test_bad_arguments_are_refused(kw, match):
    kw = {"bounds": PI_BOUNDS, **kw}
    with pytest.raises(ParameterError, match=match):
        sobol_indices(ishigami, kw.pop("bounds"), n_base=64, **kw)


def test_nan_outputs_drop_their_base_samples_or_are_refused():
    def holed(X):   # undefined on a thin slab: x1 > 2.9 (3.8 % of the range)
        y = ishigami(X)
        y[X[:, 0] > 2.9] = np.nan
        return y
    r = sobol_indices(holed, PI_BOUNDS, n_base=512, max_failed=0.2)
    assert r.n_failed == int(np.count_nonzero(r.X[:, 0] > 2.9)) > 0
    # a base sample is a block of D + 2 = 5 rows: dropped if any row failed
    blocks = (r.X[:, 0] > 2.9).reshape(512, 5).any(axis=1)
    assert r.n_dropped == int(blocks.sum()) > 0.05 * 512
    assert np.all(np.isfinite(r.ST))
    with pytest.raises(ParameterError, match=r"undefined for \d+ of 2560 designs .* base "
                                             r"samples .* more than max_failed = 5 %"):
        sobol_indices(holed, PI_BOUNDS, n_base=512)


def test_constant_output_is_refused():
    with pytest.raises(ParameterError, match="constant"):
        sobol_indices(lambda X: np.full(X.shape[0], 2.5), PI_BOUNDS, n_base=16)


# --------------------------------------------------------------------------------------------
# the labriform model (fast engine; small samples)


@pytest.fixture(scope="module")
def speed_indices():
    return sensitivity(["freq=0.5:3", "C_D=0.1:1", "added_inertia_z=0:1e-3"], "speed_m_s",
                       n_base=64, seed=1)


def test_yaw_inertia_does_not_matter_for_straight_swimming(speed_indices):
    """Both fins row in mirror image (DESIGN §2), so the yaw moments cancel and the fish never
    turns: the yaw added inertia never enters forward swimming, and its total index must be 0
    (a mix-up of the variables' columns would give it freq's or C_D's share)."""
    r = speed_indices
    assert r.names == ("freq", "C_D", "added_inertia_z")
    assert r.ST[2] == pytest.approx(0.0, abs=1e-9)
    assert abs(r.S1[2]) <= r.S1_conf[2] + 1e-9
    assert r.ST[0] > 0.2 and r.ST[1] > 0.05      # frequency and body drag do matter
    assert r.S1.sum() <= 1.0 + 0.1


def test_result_forms_agree(speed_indices):
    r = speed_indices
    d = r.to_dict()
    assert d["metric"] == "speed_m_s" and d["unit"] == "m/s" and d["experiment"] == "forward"
    assert d["n_evaluations"] == 64 * 5 == r.n_evaluations and d["n_failed"] == 0
    assert d["indices"]["C_D"]["ST"] == r.ST[1]
    ds = r.to_xarray()
    np.testing.assert_array_equal(ds["S1"].values, r.S1)
    assert list(ds["variable"].values) == list(r.names)
    assert ds.attrs["metric"] == "speed_m_s" and ds.attrs["option_stopper"] == "reset"
    table = r.table()
    assert "added_inertia_z" in table and "±" in table and "64 base samples" in table


def test_model_designs_without_a_metric_follow_the_policy():
    """With the paper servo's rate limit (200 deg/s), gaits above ~1.3 Hz at 25 deg are
    infeasible: their speed is undefined, and most base samples hold one."""
    opts = apply_option(ModelOptions(), "servo_rate_limit_deg_s", "200")
    with pytest.raises(ParameterError, match="infeasible_servo"):
        sensitivity(["freq=0.5:3", "C_D=0.1:1"], "speed_m_s", options=opts, n_base=16)
    r = sensitivity(["freq=0.5:3", "C_D=0.1:1"], "speed_m_s", options=opts, n_base=16,
                    max_failed=1.0)
    assert r.n_failed > 0 and r.failed == {"infeasible_servo": r.n_failed}
    assert 0 < r.n_dropped < 16


def test_model_bad_inputs():
    with pytest.raises(ParameterError,
                       match="'turning_radius_m' is invalid: unknown metric of the forward"):
        sensitivity(["freq=0.5:3"], "turning_radius_m", n_base=8)
    with pytest.raises(ParameterError, match="given twice"):
        sensitivity(["freq=0.5:3", "freq=1:2"], "speed_m_s", n_base=8)


# --------------------------------------------------------------------------------------------
# the command

BASE = ["sensitivity", "--var", "freq=0.5:3", "--var", "material=FLX980,DM9850",
        "--metric", "speed_m_s", "--samples", "16"]


def test_cli_table(capsys):
    assert main(BASE) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert "Sobol' indices of speed_m_s" in lines[0] and "64 designs" in lines[0]
    rows = {ln.split()[0]: ln for ln in lines[2:]}
    assert "±" in rows["freq"] and "FLX980,DM9850" in rows["material"]


def test_cli_json_plot_and_out(capsys, tmp_path):
    png, nc = tmp_path / "sobol.png", tmp_path / "indices.nc"
    assert main([*BASE, "--json", "--plot", str(png), "--out", str(nc), "--seed", "5"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"metric", "n_evaluations", "indices", "n_failed", "seed", "plot", "out"} <= set(d)
    assert d["seed"] == 5 and d["n_evaluations"] == 16 * 4
    assert set(d["indices"]) == {"freq", "material"}
    assert set(d["indices"]["freq"]) == {"S1", "S1_conf", "ST", "ST_conf"}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import xarray as xr
    with xr.open_dataset(nc) as ds:
        assert ds["ST"].values.tolist() == [d["indices"]["freq"]["ST"],
                                            d["indices"]["material"]["ST"]]


@pytest.mark.parametrize("argv, match", [
    (["--var", "freq=0.5:3", "--metric", "nope"], "--metric 'nope' is invalid: unknown metric"),
    (["--var", "bogus=1:2", "--metric", "speed_m_s"], "unknown variable 'bogus'"),
    (["--var", "freq=2:1", "--metric", "speed_m_s"], "LO = 2 must be below HI = 1"),
    (["--var", "freq=0.5:3", "--metric", "speed_m_s", "--samples", "1000"], "power of 2"),
    (["--var", "freq=0.5:3", "--metric", "speed_m_s", "--samples", "many"],
     "--samples 'many' is invalid"),
    (["--var", "freq=0.5:3", "--metric", "speed_m_s", "--seed", "-3"], "--seed -3"),
    (["--var", "freq=0.5:3", "--metric", "speed_m_s", "--confidence", "95"], "--confidence"),
    (["--var", "freq=0.5:3", "--metric", "speed_m_s", "--max-failed", "nan"], "--max-failed"),
    (["--var", "freq=0.5:3", "--metric", "speed_m_s", "--plot", "x.nope"], "image format"),
    (["--var", "freq=0.5:3", "--metric", "mean_thrust_n"], "forward experiment"),
    (["--var", "freq=0.5:3", "--metric", "max_feathering_deg", "--joint", "rigid",
      "--samples", "8"], "constant"),
    (["--metric", "speed_m_s"], "required: --var"),
])
def test_cli_bad_inputs_are_one_line_exit_2(argv, match, capsys):
    assert main(["sensitivity", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("labriform: error: "), err
    assert match in err


def test_cli_bad_input_in_a_real_process_has_no_traceback():
    r = subprocess.run([sys.executable, "-m", "labriform", "sensitivity", "--var", "freq=0.5:3",
                        "--metric", "speed_m_s", "--samples", "12"],
                       capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == [
        ("labriform: error: --samples 12 is invalid: the Sobol' sequence needs a power of 2 "
         "(nearest: 8 or 16)")]
