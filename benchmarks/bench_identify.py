"""Benchmark: how long identification fits take on the bundled synthetic data set.

Fits of 2–5 parameters to 3–12 measurements with the given engine (default fast), after one
warm-up model call (numba compilation is reported separately). Prints one line per case:
wall time, batched model evaluations, parameter vectors and model runs (designs).

    python benchmarks/bench_identify.py [--engine fast|reference] [--repeat 3] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

from labriform.identify import MeasurementModel, identify
from labriform.io import load_config
from labriform.measurements import MeasurementSet, bundled_path, load_measurements
from labriform.params import joint_preset, paper_fish


def _rows(data, pred):
    return MeasurementSet(tuple(m for m in data if pred(m)), data.source)


def cases(data):
    """(name, fitted names, base fish, rows). Parameters not fitted are at their true values
    (the truth config), fitted ones start at the paper's (Table 1, section 4.2)."""
    truth = load_config(bundled_path("paper_synthetic_truth.toml")).fish
    paper = paper_fish("JF1")
    rigid = replace(truth, joint=joint_preset("rigid"), body=paper.body)
    jf1 = replace(truth, joint=paper.joint)
    jf1_cm = replace(jf1, body=replace(truth.body, C_M=paper.body.C_M))
    return [
        ("body C_D,C_L,C_M / rigid P/R 2 fwd+turn", ("C_D", "C_L", "C_M"), rigid,
         _rows(data, lambda m: m.joint == "rigid" and m.pr == 2.0)),
        ("joint K_S,K_D / JF1 forward 1-2 Hz", ("K_S", "K_D"), jf1,
         _rows(data, lambda m: m.joint == "JF1" and m.experiment == "forward")),
        ("joint K_S,K_D / JF1 fwd+turn+anchored", ("K_S", "K_D"), jf1,
         _rows(data, lambda m: m.joint == "JF1")),
        ("C_M,K_S,K_D / JF1 fwd+turn+anchored", ("C_M", "K_S", "K_D"), jf1_cm,
         _rows(data, lambda m: m.joint == "JF1")),
        ("all five / rigid P/R 2 + JF1 forward", ("C_D", "C_L", "C_M", "K_S", "K_D"),
         replace(paper, body=paper.body),
         _rows(data, lambda m: (m.joint == "rigid" and m.pr == 2.0)
               or (m.joint == "JF1" and m.experiment == "forward"))),
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", default="fast", choices=("fast", "reference"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", help="also write the timings as JSON")
    args = ap.parse_args(argv)
    data = load_measurements(bundled_path())
    t = time.perf_counter()
    for name, names, fish, rows in cases(data):   # warm-up: compile every experiment's kernel
        model = MeasurementModel(rows, names, fish=fish, engine=args.engine)
        model([model.start()])
    warm = time.perf_counter() - t
    print(f"engine {args.engine}; warm-up (compilation, one model call per case) {warm:.1f} s")
    out = {"engine": args.engine, "warmup_s": warm, "cases": []}
    for name, names, fish, rows in cases(data):
        best = None
        for _ in range(args.repeat):
            res = identify(rows, names, fish=replace(fish), engine=args.engine)
            if best is None or res.fit.elapsed_s < best.fit.elapsed_s:
                best = res
        f = best.fit
        designs = f.n_model_points * best.model.n_conditions
        print(f"  {name:<42} p={len(names)} m={len(rows):>2}  {f.elapsed_s:6.2f} s  "
              f"{f.nfev:>3} batched evaluations, {f.n_model_points:>3} parameter vectors, "
              f"{designs:>4} model runs; chi2_red {f.chi2_reduced:.2f}; "
              f"{'identified' if f.identifiable else 'NOT identified'}")
        out["cases"].append({"case": name, "p": len(names), "m": len(rows),
                             "seconds": f.elapsed_s, "nfev": f.nfev,
                             "parameter_vectors": f.n_model_points, "model_runs": designs,
                             "chi2_reduced": f.chi2_reduced, "identifiable": f.identifiable})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
