"""Benchmark: the fast engine's map speed with the rigid fin's options of issue 10, in one run.

    python benchmarks/bench_fin.py               # 2,500-design maps, 3 repeats (~1-2 min)
    python benchmarks/bench_fin.py --quick       # 400-design maps
    python benchmarks/bench_fin.py --json out.json

The map is the paper's fig-16a map (K_S x frequency, JF1's kappa), the forward experiment under
the anchored flow with the reset stopper, evaluated by :func:`labriform.engine.fast.
evaluate_points` (the design table, the kernels and the metrics). For the default fin and for
each new option -- the trapezoid, the ellipse, a three-point table, the areal density, the strip
added mass, the full inertia, both together -- it prints the median wall time of the repeats,
designs/s and the ratio to the default map measured in the same run. Two further rows: a
``C_tip`` sweep (every design its own fin: the design table's vectorised fin columns) and the
contact stopper (the fin-orbit path) for the paper's fin and with strip + full. The kernels
are compiled (or loaded from numba's cache) before timing.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import time

import numpy as np

from labriform.engine import fast
from labriform.params import Gait, ModelOptions, paper_fish


def _map_cols(n_ks, n_f):
    ks = np.geomspace(1e-5, 1e-3, n_ks)
    fr = np.linspace(0.5, 3.0, n_f)
    KS, FR = np.meshgrid(ks, fr, indexing="ij")
    return {"K_S": KS.ravel(), "freq": FR.ravel()}


def _with_fin(fish, **kw):
    return dataclasses.replace(fish, fin=dataclasses.replace(fish.fin, **kw))


def cases():
    """``{label: (fish, options, extra design columns or None)}``."""
    jf1 = paper_fish("JF1")
    trap = _with_fin(jf1, planform="trapezoid", C_root=0.026, C_tip=0.012)
    return {
        "default (paper's fin)": (jf1, ModelOptions(), None),
        "trapezoid": (trap, ModelOptions(), None),
        "ellipse": (_with_fin(jf1, planform="ellipse", C_root=0.025), ModelOptions(), None),
        "table (3 points)": (_with_fin(jf1, planform="table",
                                       chord_table=((0.0, 0.018), (0.02, 0.024), (0.035, 0.01))),
                             ModelOptions(), None),
        "areal_density (trapezoid)": (_with_fin(trap, areal_density=1.0), ModelOptions(), None),
        "fin_added_mass=strip": (jf1, ModelOptions(fin_added_mass="strip"), None),
        "fin_inertia=full": (jf1, ModelOptions(fin_inertia="full"), None),
        "strip + full": (jf1, ModelOptions(fin_added_mass="strip", fin_inertia="full"), None),
        "trapezoid, C_tip swept (a fin per design)": (trap, ModelOptions(), "C_tip"),
        "contact stopper (paper's fin)": (jf1, ModelOptions(stopper="contact"), None),
        "contact stopper, strip + full": (jf1, ModelOptions(stopper="contact",
                                                            fin_added_mass="strip",
                                                            fin_inertia="full"), None),
    }


def run(n_ks, n_f, repeats):
    cols0 = _map_cols(n_ks, n_f)
    n = cols0["freq"].size
    rows = {}
    for label, (fish, opt, swept) in cases().items():
        cols = dict(cols0)
        if swept == "C_tip":
            cols["C_tip"] = np.linspace(0.004, 0.02, n)
        # compile / load this path, then time it
        fast.evaluate_points({k: v[:8] for k, v in cols.items()}, 8, fish=fish, gait=Gait(),
                             options=opt, experiment="forward")
        ts = []
        for _ in range(repeats):
            t = time.perf_counter()
            out = fast.evaluate_points(cols, n, fish=fish, gait=Gait(), options=opt,
                                       experiment="forward")
            ts.append(time.perf_counter() - t)
        wall = statistics.median(ts)
        ok = int(np.sum(out["status"] == 0))
        rows[label] = {"designs": n, "ok": ok, "wall_s": wall, "designs_per_s": n / wall,
                       "repeats": ts}
    base = rows["default (paper's fin)"]["designs_per_s"]
    for r in rows.values():
        r["ratio_to_default"] = r["designs_per_s"] / base
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="400-design maps")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", help="write the figures to this JSON file")
    a = ap.parse_args(argv)
    n_ks, n_f = (20, 20) if a.quick else (50, 50)
    t0 = time.perf_counter()
    rows = run(n_ks, n_f, a.repeats)
    print(f"fast engine, forward map {n_ks} x {n_f} (K_S x freq, JF1), anchored flow; "
          f"median of {a.repeats}; {os.cpu_count()} CPUs, {platform.machine()}")
    print(f"{'case':44s} {'designs/s':>10s} {'wall [s]':>9s} {'ratio':>6s} {'ok':>6s}")
    for label, r in rows.items():
        print(f"{label:44s} {r['designs_per_s']:10.0f} {r['wall_s']:9.3f} "
              f"{r['ratio_to_default']:6.2f} {r['ok']:6d}")
    print(f"(benchmark wall time {time.perf_counter() - t0:.0f} s)")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"map": [n_ks, n_f], "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
