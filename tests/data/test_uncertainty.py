"""The fitted parameters' covariance (issue 12, "Robust to the data"): ``identify --out`` writes
it as ``[uncertainty]``, ``load_config`` reads it back bitwise, and
:class:`labriform.uncertainty.ParameterUncertainty` validates it and samples from it."""

from __future__ import annotations

import math
import tomllib
from types import SimpleNamespace

import numpy as np
import pytest

from labriform.io import dump_config, load_config, parse_config
from labriform.params import ParameterError, paper_fish
from labriform.uncertainty import ParameterUncertainty, UncertaintyError

NAMES = ("C_D", "C_L")
VALUES = np.array([0.5, 4.2])
LOG = (True, False)
COV = np.array([[0.01, 0.002], [0.002, 0.3]])   # ln C_D, C_L


def make(**kw):
    args = {"names": NAMES, "values": VALUES, "log": LOG, "covariance": COV}
    args.update(kw)
    return ParameterUncertainty(**args)


# --------------------------------------------------------------------------------------------
# identify --out, then --config: the real model on the bundled synthetic data (fast engine)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """Stage 2 of the documented example (JF1 K_S, K_D from three forward speeds) through the
    command line, the FitResult caught on its way to the file."""
    from labriform import identify as idf
    from labriform.cli import main
    from labriform.engine import fast
    from labriform.measurements import bundled_path
    from labriform.params import ModelOptions
    if not fast.supports(paper_fish("JF1"), ModelOptions(), "forward"):
        pytest.skip("needs the fast engine (the reference path is too slow for fits)")
    out = tmp_path_factory.mktemp("uncertainty") / "fitted.toml"
    caught = []
    real = idf.identify

    def spy(*a, **k):
        caught.append(real(*a, **k))
        return caught[-1]
    mp = pytest.MonkeyPatch()
    mp.setattr(idf, "identify", spy)
    try:
        rc = main(["identify", str(bundled_path()), "--joint", "JF1", "--select",
                   "experiment=forward", "--fit", "K_S,K_D", "--out", str(out)])
    finally:
        mp.undo()
    assert rc == 0
    (result,) = caught
    return result.fit, out


def test_identify_out_round_trips_bitwise(fitted):
    fit, out = fitted
    assert fit.identifiable
    text = out.read_text()
    assert "\n[uncertainty]\n" in text and "fit's coordinates: ln(x)" in text
    u = load_config(out).uncertainty
    assert u is not None and u.source == str(out)
    assert u.names == fit.names == ("K_S", "K_D") and u.log == fit.log == (True, True)
    assert u.values.tobytes() == np.asarray(fit.values, dtype=float).tobytes()
    expect = ParameterUncertainty.from_fit(fit)
    assert u.covariance.tobytes() == expect.covariance.tobytes()
    assert u == expect
    # C_z = C_x / outer(g, g), g = x for log parameters (dx / dln x = x)
    g = np.where(fit.log, fit.values, 1.0)
    np.testing.assert_allclose(u.covariance * np.outer(g, g), fit.covariance, rtol=1e-12,
                               atol=0)
    np.testing.assert_allclose(u.covariance, fit.covariance / np.outer(g, g), rtol=1e-12,
                               atol=0)
    np.testing.assert_allclose(u.std, fit.std, rtol=1e-12)
    np.testing.assert_allclose(u.natural_covariance, fit.covariance, rtol=1e-12)
    # the fitted fish is the file's fish: the values in [uncertainty] are the fit's
    cfg = load_config(out)
    assert (cfg.fish.joint.K_S, cfg.fish.joint.K_D) == tuple(fit.values)


def test_other_commands_ignore_the_section(fitted, tmp_path, capsys):
    """The section does not change the fish: the same file without it loads the same model."""
    _, out = fitted
    text = out.read_text()
    bare = tmp_path / "bare.toml"
    bare.write_text(text.split("\n[uncertainty]\n")[0] + "\n")
    a, b = load_config(out), load_config(bare)
    assert b.uncertainty is None and a.uncertainty is not None
    assert (a.fish, a.gait, a.options) == (b.fish, b.gait, b.options)
    from labriform.cli import main
    assert main(["design", "--config", str(out), "--no-swim", "--json"]) == 0, \
        capsys.readouterr().err


def test_dump_config_without_uncertainty_is_unchanged():
    fish = paper_fish("JF1")
    assert "[uncertainty]" not in dump_config(fish)
    assert parse_config(tomllib.loads(dump_config(fish))).uncertainty is None


def test_dump_and_parse_round_trip_bitwise():
    # awkward floats: repr round-trips them exactly
    cov = np.array([[1 / 3, 1e-300], [1e-300, 2 / 7]])
    u = make(values=np.array([0.1 + 0.2, -1e-17]), covariance=cov, log=(True, False))
    text = dump_config(paper_fish("JF1"), uncertainty=u)
    back = parse_config(tomllib.loads(text), where="f.toml").uncertainty
    assert back == u and back.source == "f.toml"
    assert back.values.tobytes() == u.values.tobytes()
    assert back.covariance.tobytes() == cov.tobytes()


def test_base_uncertainty_kept_unless_the_file_has_one():
    from labriform.io import Config
    from labriform.params import Gait, ModelOptions
    base = Config(paper_fish("JF1"), Gait(), ModelOptions(), {}, make())
    assert parse_config({"gait": {"freq_hz": 1.5}}, base=base).uncertainty == make()
    other = make(values=np.array([0.6, 4.0]))
    data = tomllib.loads("\n".join(other.to_toml_lines()))
    assert parse_config(data, base=base).uncertainty == other


# --------------------------------------------------------------------------------------------
# sampling


def test_sample_mean_and_covariance_match():
    n = 20000
    d = make().sample(n, seed=7)
    assert set(d) == set(NAMES) and all(v.shape == (n,) for v in d.values())
    z = np.column_stack([np.log(d["C_D"]), d["C_L"]])   # fit coordinates
    mean = np.array([math.log(VALUES[0]), VALUES[1]])
    se_mean = np.sqrt(np.diag(COV) / n)
    assert np.all(np.abs(z.mean(axis=0) - mean) < 4 * se_mean)
    C = np.cov(z, rowvar=False)
    se_cov = np.sqrt((np.outer(np.diag(COV), np.diag(COV)) + COV ** 2) / n)
    assert np.all(np.abs(C - COV) < 4 * se_cov), (C, COV)


def test_sample_is_deterministic_for_a_seed():
    u = make()
    a, b, c = u.sample(100, seed=3), u.sample(100, seed=3), u.sample(100, seed=4)
    for n in NAMES:
        assert a[n].tobytes() == b[n].tobytes()
        assert not np.array_equal(a[n], c[n])


def test_log_parameter_draws_are_positive():
    u = make(covariance=np.array([[4.0, 0.0], [0.0, 9.0]]))    # sd 2 in ln C_D: factor e^2
    d = u.sample(20000, seed=0)
    assert np.all(d["C_D"] > 0)
    assert d["C_L"].min() < 0          # the linear parameter is not forced positive


def test_singular_covariance_samples():
    # a parameter with zero variance stays at its value
    u = make(covariance=np.array([[0.0, 0.0], [0.0, 0.3]]))
    d = u.sample(1000, seed=1)
    np.testing.assert_allclose(d["C_D"], VALUES[0], rtol=1e-15)
    assert d["C_L"].std() > 0.4
    np.testing.assert_array_equal(u.std, [0.0, math.sqrt(0.3)])
    # perfectly correlated (rank 1): the draws lie on the line C_L - 4.2 = 2 (ln C_D - ln 0.5)
    v = np.array([0.1, 0.2])
    d = make(covariance=np.outer(v, v)).sample(1000, seed=2)
    np.testing.assert_allclose(d["C_L"] - VALUES[1], 2 * (np.log(d["C_D"]) - math.log(0.5)),
                               atol=1e-12)
    # all zero: every draw is the value
    d = make(covariance=np.zeros((2, 2))).sample(10, seed=0)
    np.testing.assert_allclose(d["C_L"], VALUES[1], rtol=0)


@pytest.mark.parametrize("n, seed", [(0, 0), (-1, 0), (1.5, 0), (True, 0), (10, -1),
                                     (10, 1.0)])
def test_sample_arguments(n, seed):
    with pytest.raises(ParameterError, match="n = |seed = "):
        make().sample(n, seed)


# --------------------------------------------------------------------------------------------
# validation


@pytest.mark.parametrize("kw, field, needle", [
    ({"names": ()}, "names", "at least one"),
    ({"names": "C_D"}, "names", "sequence"),
    ({"names": ("C_D", "C_Q")}, "names", "'C_Q' is not a parameter name"),
    ({"names": ("C_D", "C_D")}, "names", "twice"),
    ({"log": (True,)}, "log", "one boolean per name"),
    ({"log": (1, 0)}, "log", "booleans"),
    ({"values": [0.5]}, "values", "one number per name"),
    ({"values": ["a", 1.0]}, "values", "numbers"),
    ({"values": [0.5, math.nan]}, "values", "finite"),
    ({"values": [-0.5, 4.2]}, "values", "C_D = -0.5 must be > 0"),
    ({"values": [0.0, 4.2]}, "values", "log space"),
    ({"covariance": np.eye(3)}, "covariance", "2 x 2"),
    ({"covariance": [[1.0, 0.0], [0.0, math.inf]]}, "covariance", "finite"),
    ({"covariance": [[1.0, 0.1], [0.1 + 1e-9, 1.0]]}, "covariance", "symmetric"),
    ({"covariance": [[1.0, 2.0], [2.0, 1.0]]}, "covariance", "positive semi-definite"),
    ({"covariance": [[-1.0, 0.0], [0.0, 1.0]]}, "covariance", "negative"),
])
def test_invalid_fields_raise_naming_the_field(kw, field, needle):
    with pytest.raises(UncertaintyError, match=f"ParameterUncertainty.{field} is invalid") as e:
        make(**kw)
    assert e.value.field == field and needle in str(e.value) and "\n" not in str(e.value)
    assert isinstance(e.value, ParameterError)


def test_tolerances_accept_rounding():
    # asymmetry and negative eigenvalues at the rounding level pass
    c = np.array([[1.0, 0.5], [0.5 * (1 + 1e-15), 0.25]])   # singular, rounded
    u = make(covariance=c)
    assert u.covariance[1, 0] == c[1, 0]
    # a non-log parameter may be zero or negative
    make(values=[0.5, -3.0])


def test_frozen_and_read_only():
    u = make()
    with pytest.raises(ValueError):
        u.covariance[0, 0] = 1.0
    with pytest.raises(AttributeError):
        u.names = ("K_S",)
    cov = COV.copy()
    u = make(covariance=cov)
    cov[0, 0] = 99.0          # the input is copied
    assert u.covariance[0, 0] == COV[0, 0]


def test_from_fit_duck_typed_and_refuses_an_undetermined_parameter():
    x = np.array([2e-4, 4e-5])
    cov_x = np.array([[1e-10, 1e-15], [1e-15, 4e-12]])
    fit = SimpleNamespace(names=("K_S", "K_D"), values=x, covariance=cov_x, log=(True, True))
    u = ParameterUncertainty.from_fit(fit)
    np.testing.assert_allclose(u.covariance, cov_x / np.outer(x, x), rtol=1e-15)
    lin = SimpleNamespace(names=("K_S", "K_D"), values=x, covariance=cov_x, log=(False, True))
    u = ParameterUncertainty.from_fit(lin)
    assert u.covariance[0, 0] == cov_x[0, 0]
    und = SimpleNamespace(names=("K_S", "K_D"), values=x, covariance=np.zeros((2, 2)),
                          log=(True, True), std=np.array([math.inf, 1e-6]))
    with pytest.raises(UncertaintyError, match="do not determine K_S"):
        ParameterUncertainty.from_fit(und)
    from labriform.cli.identify import _uncertainty
    unc, why = _uncertainty(und)
    assert unc is None and "K_S" in why
