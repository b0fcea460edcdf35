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
    ({"body": {"C_D": "big"}}, "C_D = 'big' is invalid"),
    ({"wing": {}}, "unknown section or key 'wing'"),
    ({"joint": {"preset": "JF7"}}, "unknown joint 'JF7'"),
    ({"body": {"mass": -1}}, "Body.mass = -1.0 is invalid"),
])
def test_errors(data, needle):
    with pytest.raises(ParameterError) as e:
        parse_config(data, where="x.toml")
    assert needle in str(e.value)
