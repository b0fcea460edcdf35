"""Nothing moved: every metric of the regression corpus, recomputed, equals the stored value.

The corpus (``corpus.json``, made by ``make_corpus.py`` before the architecture refactor of
issue 8) holds 729 designs on the fast engine (every experiment x every model option x rigid and
JF1-JF4, with gait and parameter variations) and 25 on the reference path. The fast engine must
reproduce it to 1e-13 relative (bitwise where the arithmetic is unchanged: the same source
compiled afresh or loaded from numba's cache can differ by ~1e-15, since ``fastmath`` contraction
and reassociation in the blade-element sums depend on how LLVM inlines them); the reference path
to 1e-9 relative (its adaptive step control amplifies round-off in the order of arithmetic). A change that moves a default on purpose regenerates the
file in the same commit and says what moved and why.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from make_corpus import run_fast, run_reference

CORPUS = json.loads((Path(__file__).with_name("corpus.json")).read_text())


def _ids(cases):
    return [f"{c['experiment']}-{c['joint']}-" + ("-".join(f"{k}={v}" for k, v in
            c["options"].items()) or "default") for c in cases]


def _floats(v):
    return np.array([float(x) for x in (v if isinstance(v, list) else [v])])


def _compare(got: dict, want: dict, rtol: float) -> float:
    """Worst relative deviation; asserts same keys, same NaN/inf pattern and deviation <= rtol.

    A value is compared relative to itself, with a floor of ``1e-9`` of the largest value of
    the same metric in the case (so a speed of 1e-12 m/s, zero up to round-off, is compared on
    the scale of its batch).
    """
    assert set(got) == set(want)
    worst = 0.0
    for k in want:
        g, w = _floats(got[k]), _floats(want[k])
        assert np.array_equal(np.isnan(g), np.isnan(w)), (k, g, w)
        fin = np.isfinite(w)
        assert np.array_equal(g[~fin & ~np.isnan(w)], w[~fin & ~np.isnan(w)]), (k, g, w)
        scale = np.maximum(np.abs(w[fin]), 1e-9 * np.abs(w[fin]).max(initial=0.0))
        d = np.abs(g[fin] - w[fin]) / np.where(scale > 0, scale, 1.0)
        worst = max(worst, float(d.max(initial=0.0)))
        assert worst <= rtol, (k, g, w, worst)
    return worst


def test_corpus_is_large_enough():
    n_fast = sum(len(next(iter(c["points"].values()))) for c in CORPUS["fast"])
    assert n_fast >= 200 and len(CORPUS["reference"]) >= 20
    assert {c["experiment"] for c in CORPUS["fast"]} == {"forward", "turn", "anchored"}
    assert {c["joint"] for c in CORPUS["reference"]} == {"rigid", "JF1", "JF2", "JF3", "JF4"}


@pytest.mark.parametrize("case", CORPUS["fast"], ids=_ids(CORPUS["fast"]))
def test_fast_engine_unchanged_bitwise(case):
    assert _compare(run_fast(case), case["metrics"], rtol=1e-13) <= 1e-13


@pytest.mark.slow
@pytest.mark.parametrize("case", CORPUS["reference"], ids=_ids(CORPUS["reference"]))
def test_reference_path_unchanged(case):
    assert _compare(run_reference(case), case["metrics"], rtol=1e-9) <= 1e-9
