"""Nothing moved: every metric of the regression corpus, recomputed, equals the stored value.

The corpus (``corpus.json``, made by ``make_corpus.py`` before the architecture refactor of
issue 8) holds 729 designs on the fast engine (every experiment x every model option x rigid and
JF1-JF4, with gait and parameter variations) and 25 on the reference path. The refactor of issue 8
reproduced it bitwise on both paths (measured with kernels freshly compiled and loaded from
numba's cache). The test holds the fast engine to :data:`FAST_RTOL` and the reference path to
1e-9 relative (its adaptive step control amplifies round-off in the order of arithmetic).

Measured when the corpus was made: the refactor reproduces it bitwise, both paths. But the same
kernel source compiled afresh in a process, or loaded from numba's on-disk cache, differs in the
last bits: the blade-element sums are compiled with ``fastmath`` (reassociation lets LLVM
vectorise them, 1.6x the map speed, 2.6x on the contact stopper) and the JIT and the cached
object code vectorise differently (the same holds between CPUs with different vector units).
Most designs turn that into < 1e-15 (1.2e-13 at worst, on the stiff JF4 joint's small
thrust); the marches with the ``contact`` stopper (an impact oscillator, marched through the
whole 30-s protocol) amplify it to up to 2.6e-4 relative between a fresh compile and a cached
one. Those cases are held to :data:`CONTACT_RTOL`, the others to :data:`FAST_RTOL`, so the
test holds on a fresh install, whatever the state of numba's cache.
 A change that moves a default on purpose regenerates the
file in the same commit and says what moved and why.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from make_corpus import run_fast, run_reference

#: tolerance of the fast engine (a fresh compile differs from the cached code by <= 1.2e-13)
FAST_RTOL = 1e-12
#: tolerance of the ill-conditioned contact-stopper marches (measured 2.6e-4 between a fresh
#: compile and a cached one; the engines' stated agreement with the reference is 2e-3)
CONTACT_RTOL = 1e-3

CORPUS = json.loads((Path(__file__).with_name("corpus.json")).read_text())


def _ids(cases):
    return [f"{c['experiment']}-{c['joint']}-" + ("-".join(f"{k}={v}" for k, v in
            c["options"].items()) or "default") for c in cases]


def _floats(v):
    return np.array([float(x) for x in (v if isinstance(v, list) else [v])])


def _compare(got: dict, want: dict, rtol: float) -> float:
    """Worst relative deviation; asserts same keys, same NaN/inf pattern and deviation <= rtol.

    A value is compared relative to itself, with a floor of ``1e-4`` of the largest value of
    the same metric in the case: a value that is the small difference of large ones (a rigid
    fin's mean speed at P/R = 1, -1.5e-8 m/s in a batch up to 3e-2) carries the round-off of
    the batch's scale, and another CPU's vector width (the kernels' ``fastmath`` sums) moves
    it by ~1e-19 m/s, 6e-12 of itself; on the floor the test still asks for 1e-16 of the
    batch's scale.
    """
    assert set(got) == set(want)
    worst = 0.0
    for k in want:
        g, w = _floats(got[k]), _floats(want[k])
        assert np.array_equal(np.isnan(g), np.isnan(w)), (k, g, w)
        fin = np.isfinite(w)
        assert np.array_equal(g[~fin & ~np.isnan(w)], w[~fin & ~np.isnan(w)]), (k, g, w)
        scale = np.maximum(np.abs(w[fin]), 1e-4 * np.abs(w[fin]).max(initial=0.0))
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
def test_fast_engine_unchanged(case):
    rtol = CONTACT_RTOL if case["options"].get("stopper") == "contact" else FAST_RTOL
    assert _compare(run_fast(case), case["metrics"], rtol=rtol) <= rtol


@pytest.mark.slow
@pytest.mark.parametrize("case", CORPUS["reference"], ids=_ids(CORPUS["reference"]))
def test_reference_path_unchanged(case):
    assert _compare(run_reference(case), case["metrics"], rtol=1e-9) <= 1e-9
