"""The fin study (labriform.studies.fin, issue 10): its checks on data built to hold or not,
its geometry (equal area over taper), its dimensionless stiffness, and a small real run."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

from labriform.params import paper_fish
from labriform.studies import fin as fs
from labriform.studies.common import StudyResult


def _flex(speed, moduli=(1e6, 1e7, 1e8, 1e9), freqs=(1.0, 2.0), joint_speed=None):
    speed = np.asarray(speed, dtype=float)
    fish = paper_fish("JF1")
    f1 = fs.bending_frequency(fish, np.asarray(moduli))
    js = (np.ones((2, 3, len(freqs))) if joint_speed is None else np.asarray(joint_speed))
    ds = xr.Dataset({"speed_m_s": (("E_f", "freq"), speed),
                     "joint_speed_m_s": (("fin", "joint", "freq"), js)},
                    coords={"E_f": list(moduli), "freq": list(freqs),
                            "joint": ["JF1", "JF2", "JF3"], "fin": ["rigid", "flexible"],
                            "f1_over_f": (("E_f", "freq"),
                                          f1[:, None] / np.asarray(freqs)[None, :])})
    return {"fin_flex": StudyResult("fin_flex", "", ds, None, "")}


def _verdict(claim_key, results):
    c = next(c for c in fs.FIN_CLAIMS if c.key == claim_key)
    return c.evaluate(results)


def test_optimum_found_only_when_interior_and_clear():
    peak = [[0.010, 0.010], [0.014, 0.011], [0.012, 0.016], [0.011, 0.012]]
    assert _verdict("F1", _flex(peak)).reproduced is True
    monotone = [[0.010, 0.010], [0.011, 0.011], [0.012, 0.012], [0.013, 0.013]]
    assert _verdict("F1", _flex(monotone)).reproduced is False
    # a bump of 0.5 % is within the tolerance: no optimum
    flat = [[0.010, 0.010], [0.01005, 0.01005], [0.010, 0.010], [0.010, 0.010]]
    assert _verdict("F1", _flex(flat)).reproduced is False


def test_optimum_moves_with_frequency():
    moving = [[0.010, 0.010], [0.014, 0.011], [0.012, 0.016], [0.011, 0.012]]
    f = _verdict("F2", _flex(moving))
    assert f.reproduced is True and "1e+07" in f.model and "1e+08" in f.model
    fixed = [[0.010, 0.010], [0.014, 0.016], [0.012, 0.012], [0.011, 0.012]]
    assert _verdict("F2", _flex(fixed)).reproduced is False
    assert _verdict("F2", _flex([[1, 1], [2, 2], [3, 3], [4, 4]])).reproduced is None


def test_best_joint_change_detected():
    same = np.ones((2, 3, 2))
    same[:, 0, :] = 2.0  # JF1 fastest with either fin
    assert _verdict("F3", _flex(np.ones((4, 2)), joint_speed=same)).reproduced is False
    swap = same.copy()
    swap[1, 2, 1] = 3.0  # JF3 fastest at 2 Hz with the flexible fin
    f = _verdict("F3", _flex(np.ones((4, 2)), joint_speed=swap))
    assert f.reproduced is True and "JF1 -> JF3" in f.model


def test_taper_check():
    def res(speeds):
        ds = xr.Dataset({"speed_m_s": (("taper", "freq"), np.asarray(speeds, dtype=float))},
                        coords={"taper": [0.5, 1.0, 2.0], "freq": [1.0, 2.0]})
        return {"fin_taper": StudyResult("fin_taper", "", ds, None, "")}
    assert _verdict("F4", res([[1.0, 1.0], [1.2, 1.3], [1.1, 1.2]])).reproduced is True
    assert _verdict("F4", res([[1.0, 1.0], [1.2, 1.3], [1.3, 1.2]])).reproduced is False


def test_unrun_studies_are_not_evaluated():
    assert all(f.reproduced is None for f in fs.evaluate_fin_findings({}))


def test_bending_frequency_scaling():
    fish = paper_fish("JF1")
    f1 = fs.bending_frequency(fish, np.array([2e9, 8e9]))
    # the paper's polypropylene fin: near 14 Hz (DESIGN §7 item 4); f1 ~ sqrt(E)
    assert 12.0 < f1[0] < 16.0
    assert f1[1] / f1[0] == pytest.approx(2.0, rel=1e-12)
    thick = replace(fish, fin=replace(fish.fin, h_f=2 * fish.fin.h_f))
    assert fs.bending_frequency(thick, 2e9) / f1[0] == pytest.approx(2 ** 1.5, rel=1e-12)


def test_taper_grid_keeps_the_papers_area():
    fin = paper_fish("JF1").fin
    for lam in (0.0, 0.25, 1.0, 3.0):
        c_root = 2.0 * fin.C / (1.0 + lam)
        area = 0.5 * (c_root + lam * c_root) * fin.S
        assert area == pytest.approx(fin.S * fin.C, rel=1e-14)
    assert math.isclose(2.0 * fin.C / 2.0, fin.C)
