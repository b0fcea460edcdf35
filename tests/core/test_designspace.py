"""The design-space vocabulary: names, the experiment registry, designs, grids <-> Datasets."""
import math

import numpy as np
import pytest

from labriform import designspace as dsp
from labriform.params import (PARAMETER_NAMES, FeatheringJoint, Gait, ModelOptions, ParameterError,
                              paper_fish)


def test_canonical_names_and_aliases():
    assert dsp.canonical_name("freq_hz") == "freq"
    assert dsp.canonical_name("amplitude_deg") == "amplitude"
    for name in PARAMETER_NAMES:
        assert dsp.canonical_name(name) == name
    with pytest.raises(ParameterError, match="unknown parameter 'K_s'.*K_S"):
        dsp.canonical_name("K_s")


def test_units_of_gait_names_and_parameters():
    assert dsp.unit("freq_hz") == "Hz" and dsp.unit("amplitude") == "deg" and dsp.unit("pr") == "1"
    assert dsp.unit("K_S") == "SI" and dsp.unit("speed_m_s") == "m/s"


def test_design_keeps_kappa_unless_K_D_given_and_gait_in_cli_units():
    base = paper_fish("JF1")
    kappa = base.joint.K_D / base.joint.K_S
    fish, gait = dsp.design_fish_gait(base, Gait(), {"K_S": 2e-4, "freq_hz": 2.0,
                                                     "amplitude": 30.0})
    assert fish.joint.K_D == pytest.approx(kappa * 2e-4, rel=1e-15)
    assert gait.frequency == 2.0 and gait.amplitude == pytest.approx(math.radians(30.0))
    fish, _ = dsp.design_fish_gait(base, Gait(), {"K_S": 2e-4, "K_D": 1e-5})
    assert (fish.joint.K_S, fish.joint.K_D) == (2e-4, 1e-5)
    # a joint parameter on a rigid base makes a feathering joint
    fish, _ = dsp.design_fish_gait(paper_fish("rigid"), Gait(), {"K_S": 2e-4})
    assert isinstance(fish.joint, FeatheringJoint)


@pytest.mark.parametrize("spec, name, values", [
    ("freq=0.5:2:4", "freq", [0.5, 1.0, 1.5, 2.0]),
    ("K_S=1e-5:1e-3:3:log", "K_S", [1e-5, 1e-4, 1e-3]),
    ("pr = 1, 2,3", "pr", [1.0, 2.0, 3.0]),
])
def test_parse_grid(spec, name, values):
    n, v = dsp.parse_grid(spec)
    assert n == name
    np.testing.assert_allclose(v, values, rtol=1e-12)


@pytest.mark.parametrize("spec", ["freq", "freq=1:2", "freq=1:2:0", "K_S=-1:1:3:log",
                                  "freq=1,nan", "freq=", "nope=1,2", "freq=1:2:3:cubic"])
def test_parse_grid_refuses_malformed_specs(spec):
    with pytest.raises(ParameterError):
        dsp.parse_grid(spec)


def test_grid_columns_and_dataset_round_trip():
    axes, cols = dsp.grid_columns({"K_S": [1e-4, 2e-4, 3e-4], "freq": [1.0, 2.0]})
    assert list(cols) == ["K_S", "freq"] and cols["K_S"].size == 6
    # C order: the first name varies slowest
    np.testing.assert_array_equal(cols["K_S"], [1e-4, 1e-4, 2e-4, 2e-4, 3e-4, 3e-4])
    np.testing.assert_array_equal(cols["freq"], [1.0, 2.0] * 3)
    flat = {"speed_m_s": cols["K_S"] * 10 + cols["freq"]}
    ds = dsp.grid_dataset(axes, flat, {"experiment": "forward"})
    assert ds["speed_m_s"].dims == ("K_S", "freq")
    # each grid value sits on its own design
    for i, ks in enumerate(axes["K_S"]):
        for j, f in enumerate(axes["freq"]):
            assert ds["speed_m_s"].values[i, j] == ks * 10 + f
    assert ds["freq"].attrs["units"] == "Hz" and ds["speed_m_s"].attrs["units"] == "m/s"
    assert ds.attrs["experiment"] == "forward"


def test_provenance_records_every_parameter_and_option():
    fish = paper_fish("JF2")
    attrs = dsp.provenance(fish, Gait.from_deg(2.0, 30.0, 1.0), ModelOptions(stopper="contact"),
                           "forward", "fast")
    assert attrs["joint"] == "JF2" and attrs["freq_hz"] == 2.0
    assert attrs["amplitude_deg"] == pytest.approx(30.0)
    for name in PARAMETER_NAMES:
        if name != "max_feathering":
            assert name in attrs, name
    for name in ("stopper", "aoa", "flow", "body_moment", "servo_rate_limit", "n_span", "n_chord"):
        assert f"option_{name}" in attrs
    assert attrs["option_stopper"] == "contact" and attrs["option_servo_rate_limit"] == "none"
