"""TOML configs round-trip exactly and report unknown keys."""
import math

import pytest

from labriform.io import dump_config, load_config, parse_config
from labriform.params import FeatheringJoint, Gait, ModelOptions, ParameterError, paper_fish


def test_roundtrip(tmp_path):
    fish = paper_fish("JF3").replace(C_D=0.5, S=0.04)
    from dataclasses import replace
    fish = replace(fish, joint=FeatheringJoint(K_S=2e-4, K_D=3e-5, name="mine",
                                               max_feathering=math.radians(60)))
    gait = Gait.from_deg(1.7, 30.0, 2.0)
    opts = ModelOptions(stopper="contact", aoa="3d", servo_rate_limit=math.radians(200), n_span=6)
    p = tmp_path / "c.toml"
    p.write_text(dump_config(fish, gait, opts, header="test"))
    cfg = load_config(p)
    assert cfg.fish == fish
    assert cfg.gait.frequency == gait.frequency and cfg.gait.pr == gait.pr
    assert cfg.gait.amplitude == pytest.approx(gait.amplitude, rel=1e-15)
    assert cfg.options.stopper == "contact" and cfg.options.n_span == 6
    assert cfg.options.servo_rate_limit == pytest.approx(opts.servo_rate_limit, rel=1e-15)


def test_example_config_loads():
    cfg = load_config("examples/fish.toml")
    assert cfg.fish.joint.K_S == 8.0e-5
    assert cfg.fish.joint.kappa == pytest.approx(paper_fish("JF2").joint.kappa)
    assert cfg.gait.frequency == 1.5


@pytest.mark.parametrize("data, needle", [
    ({"gait": {"freq": 1}}, "unknown key 'freq' in [gait]"),
    ({"body": {"C_D": "big"}}, "C_D = 'big' in [body] is invalid: must be a number in [0, 10]"),
    ({"wing": {}}, "unknown section or key 'wing'"),
    ({"joint": {"preset": "JF7"}}, "preset = 'JF7' in [joint] is invalid: valid choices are JF1"),
    ({"body": {"mass": -1}}, "x.toml: mass = -1 in [body] is invalid: must be a number in "
                             "[0.01, 100] kg"),
    ({"options": {"n_span": 3.7}}, "n_span = 3.7 in [options] is invalid: must be an integer"),
    ({"options": {"n_span": True}}, "n_span = true in [options] is invalid"),
    ({"options": {"n_span": 3.0}}, "n_span = 3.0 in [options] is invalid"),
    ({"joint": {"max_feathering_deg": 500}}, "max_feathering_deg = 500 in [joint] is invalid: "
                                             "must be a number in (0, 90] deg"),
    ({"gait": {"freq_hz": {"a": 1}}}, "freq_hz = a table in [gait] is invalid"),
])
def test_errors(data, needle):
    with pytest.raises(ParameterError) as e:
        parse_config(data, where="x.toml")
    assert needle in str(e.value)
