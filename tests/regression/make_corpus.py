"""Build the regression corpus: every metric of a fixed set of designs, as the code computes it now.

Run ``python tests/regression/make_corpus.py`` to regenerate ``corpus.json`` (only in a commit
that changes a default on purpose, saying in its message what moved and why; issue 8 item 6).
``test_regression.py`` recomputes every case and compares.

The corpus covers every experiment, every model option and every joint preset (rigid with
several P/R, JF1-JF4) with gait and parameter variations:

* fast engine: batched designs through :func:`labriform.evaluate_points` (the public API), with
  the full protocol (30 s settle, 10 cycles);
* reference path: single designs through :func:`labriform.forward` / ``turn`` / ``anchored``
  with a shortened protocol (``settle``, ``n_cycles`` stored with each case) so the reference part
  takes about a minute.

Floats are stored with ``repr`` (shortest round-trip), so a bitwise comparison is possible.
"""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CORPUS = HERE / "corpus.json"

#: option sets (keyword arguments of ModelOptions); the first is the paper's model
OPTION_SETS = [
    {},
    {"stopper": "contact"},
    {"flow": "relative"},
    {"aoa": "signed"},
    {"aoa": "3d"},
    {"body_moment": "full"},
    {"servo_rate_limit": math.radians(200.0)},
    {"n_span": 4, "n_chord": 6},
    {"stopper": "contact", "flow": "relative", "body_moment": "full"},
]


def fast_cases() -> list[dict]:
    """Batches for the fast engine: (experiment, joint, options, design columns)."""
    cases = []
    freqs = [0.5, 1.0, 1.7, 2.5, 3.0]
    for experiment in ("forward", "turn", "anchored"):
        for k, opts in enumerate(OPTION_SETS):
            # rigid joint over P/R and frequency (the servo limit makes some infeasible)
            cases.append({"experiment": experiment, "joint": "rigid", "options": opts,
                          "points": {"freq": [0.5, 1.0, 2.0, 1.5], "pr": [1.0, 2.0, 3.0, 5.0]}})
            for joint in ("JF1", "JF2", "JF3", "JF4"):
                pts = {"freq": freqs}
                if joint == "JF1":
                    # parameter and gait variations around JF1
                    pts = {"freq": freqs + [2.0, 1.2, 0.8],
                           "K_S": [1.31e-4] * 5 + [3e-5, 6e-4, 1e-3],
                           "amplitude": [25.0] * 5 + [15.0, 35.0, 25.0]}
                if joint == "JF2" and k == 0:
                    pts = {"freq": freqs, "max_feathering": [0.3, 0.5, 1.0, 0.2, 0.4]}
                if joint == "JF3" and k == 0:
                    pts = {"freq": freqs, "C_D": [0.3, 0.5, 0.7, 0.9, 1.1],
                           "I_p": [1e-6, 2e-6, 3e-6, 4e-6, 5e-6]}
                cases.append({"experiment": experiment, "joint": joint, "options": opts,
                              "points": pts})
    return cases


def reference_cases() -> list[dict]:
    """Single designs for the reference path, on a shortened protocol."""
    cases = []
    combos = [
        ("forward", "JF1", {}, 2.0, 25.0, 1.0),
        ("forward", "rigid", {}, 1.0, 25.0, 2.0),
        ("forward", "rigid", {}, 1.0, 25.0, 1.0),
        ("forward", "JF2", {}, 1.5, 25.0, 1.0),
        ("forward", "JF3", {}, 1.0, 20.0, 1.0),
        ("forward", "JF4", {}, 2.0, 25.0, 1.0),
        ("forward", "JF1", {"stopper": "contact"}, 2.0, 25.0, 1.0),
        ("forward", "JF1", {"flow": "relative"}, 1.5, 25.0, 1.0),
        ("forward", "JF1", {"aoa": "3d"}, 2.0, 25.0, 1.0),
        ("forward", "JF1", {"aoa": "signed"}, 1.0, 25.0, 1.0),
        ("forward", "JF1", {"body_moment": "full"}, 2.0, 25.0, 1.0),
        ("forward", "rigid", {"servo_rate_limit": math.radians(200.0)}, 0.5, 25.0, 3.0),
        ("forward", "JF3", {"n_span": 4, "n_chord": 6}, 2.5, 25.0, 1.0),
        ("turn", "JF1", {}, 1.5, 25.0, 1.0),
        ("turn", "rigid", {}, 1.0, 25.0, 2.0),
        ("turn", "JF2", {"stopper": "contact"}, 2.0, 25.0, 1.0),
        ("turn", "JF1", {"flow": "relative"}, 1.0, 25.0, 1.0),
        ("turn", "JF4", {"body_moment": "full"}, 1.5, 25.0, 1.0),
        ("turn", "JF3", {"aoa": "3d"}, 1.0, 25.0, 1.0),
        ("anchored", "JF1", {}, 1.0, 25.0, 1.0),
        ("anchored", "JF2", {"stopper": "contact"}, 2.0, 25.0, 1.0),
        ("anchored", "JF3", {"aoa": "signed"}, 3.0, 25.0, 1.0),
        ("anchored", "JF4", {}, 2.0, 30.0, 1.0),
        ("anchored", "rigid", {}, 1.0, 25.0, 2.0),
        ("anchored", "JF1", {"flow": "relative", "stopper": "contact"}, 1.5, 25.0, 1.0),
    ]
    for experiment, joint, opts, f, amp, pr in combos:
        cases.append({"experiment": experiment, "joint": joint, "options": opts,
                      "freq": f, "amplitude_deg": amp, "pr": pr,
                      "settle": 3.0, "n_cycles": 2})
    return cases


def run_fast(case: dict) -> dict[str, list[float]]:
    import labriform as lf
    ds = lf.evaluate_points(case["points"], fish=lf.paper_fish(case["joint"]),
                            options=lf.ModelOptions(**case["options"]),
                            experiment=case["experiment"], engine="fast")
    return {k: [float(x) for x in ds[k].values] for k in ds.data_vars}


def run_reference(case: dict) -> dict[str, float]:
    import labriform as lf
    fn = {"forward": lf.forward, "turn": lf.turn, "anchored": lf.anchored}[case["experiment"]]
    kw = {"n_cycles": case["n_cycles"], "keep_series": False}
    if case["experiment"] != "anchored":
        kw["settle"] = case["settle"]
    r = fn(lf.paper_fish(case["joint"]), lf.Gait.from_deg(case["freq"], case["amplitude_deg"],
                                                          case["pr"]),
           lf.ModelOptions(**case["options"]), **kw)
    return {k: float(v) for k, v in r.metrics().items()}


def _enc(x):
    # JSON has no NaN/inf; store them as strings so the file is strict JSON
    if isinstance(x, float) and not math.isfinite(x):
        return repr(x)
    return x


def encode(d: dict) -> dict:
    return {k: ([_enc(v) for v in vals] if isinstance(vals, list) else _enc(vals))
            for k, vals in d.items()}


def decode_value(x) -> float:
    return float(x)


def main() -> int:
    import labriform as lf
    t = time.perf_counter()
    fast = []
    for c in fast_cases():
        fast.append({**c, "metrics": encode(run_fast(c))})
    n_fast = sum(len(next(iter(c["points"].values()))) for c in fast)
    print(f"fast: {len(fast)} batches, {n_fast} designs, {time.perf_counter() - t:.1f} s",
          file=sys.stderr)
    t = time.perf_counter()
    ref = []
    for c in reference_cases():
        ref.append({**c, "metrics": encode(run_reference(c))})
    print(f"reference: {len(ref)} designs, {time.perf_counter() - t:.1f} s", file=sys.stderr)
    doc = {"labriform_version": lf.__version__,
           "made_by": "tests/regression/make_corpus.py",
           "numpy": np.__version__, "fast": fast, "reference": ref}
    CORPUS.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
