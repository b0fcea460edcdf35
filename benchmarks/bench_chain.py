"""Benchmark: the fast engine's segmented flexible fin (issue 10, DESIGN §7 item 4).

    python benchmarks/bench_chain.py              # N = 1, 2, 4, 8; forward, anchored, turn
    python benchmarks/bench_chain.py --quick      # N = 4 forward only, fewer designs
    python benchmarks/bench_chain.py --json out.json

Prints, from measurements taken in this run (medians of repeats, after a warm-up call that
compiles or loads the kernels): designs/s of a JF1 map (frequency 1-2 Hz x K_S around JF1's,
the paper's fish, anchored flow) for N = 1, 2, 4, 8 segments with the reset stopper in the
forward experiment (the goal of issue 10: at least 2,000 designs/s on 2 cores for N = 4), the
contact stopper, the anchored and the turning experiments, the upper feathering stop and an
ambient current (the body marched over every cycle's table), ``flow = "relative"`` (fin and
body marched together through the protocol; in a turn or a current both fins' chains, timed
on the map's first 40 designs), the strip water (``fin_added_mass = "strip"``,
forward and turn), and the default rigid map
(``engine.fast``) on the same designs in the same run; the mean number of fin cycles marched
to the orbit, and the share of designs whose body ran the periodic shortcut.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from dataclasses import replace

import numpy as np

from labriform.engine import fast
from labriform.engine.fast import flexfin
from labriform.engine.fast import layout as K
from labriform.params import Gait, ModelOptions, paper_fish

from bench_engine import _median_time  # the same timing rule (this folder is on sys.path)


def _cols(n: int) -> dict[str, np.ndarray]:
    k = round(np.sqrt(n))
    ks = np.geomspace(0.5e-4, 3e-4, k)
    fr = np.linspace(1.0, 2.0, max(1, n // k))
    KS, FR = np.meshgrid(ks, fr, indexing="ij")
    return {"K_S": KS.ravel(), "freq": FR.ravel()}


def run(quick: bool = False) -> dict:
    fish = paper_fish("JF1")
    gait = Gait()
    n = 400 if quick else 900
    cols = _cols(n)
    n = cols["freq"].size
    repeats = 3
    out = {"machine": platform.platform(), "cpus": os.cpu_count(), "designs": n, "runs": []}
    rigid = lambda: fast.evaluate_points(cols, n, fish=fish, gait=gait, options=ModelOptions(),
                                          experiment="forward")
    rigid()
    t = _median_time(rigid, repeats)
    out["rigid_forward_designs_per_s"] = n / t
    print(f"rigid fin (engine.fast, default), forward: {n / t:10.0f} designs/s")
    # the fish of a case: the paper's, with the upper feathering stop at 0.3 rad (17 deg, below
    # the free fin's 18-34 deg on this map), or in a current across the heading
    current = replace(fish, fluid=replace(fish.fluid, current_x=0.002, current_y=-0.004))
    fishes = {"": fish, "relative": fish, "strip": fish,
              "stop 0.3 rad": replace(fish, joint=replace(fish.joint, max_feathering=0.3)),
              "current": current, "relative current": current}
    # the relative flow in a turn or a current marches both chains and the body through the
    # whole protocol (~10-50 designs/s): timed on the map's first designs
    few = 40
    cases = [(4, "reset", "forward", "")] if quick else (
        [(N, "reset", "forward", "") for N in (1, 2, 4, 8)]
        + [(4, "contact", "forward", ""), (4, "reset", "anchored", ""),
           (4, "reset", "turn", ""), (4, "reset", "forward", "stop 0.3 rad"),
           (4, "reset", "forward", "current"), (4, "reset", "turn", "current"),
           (4, "reset", "forward", "relative"), (4, "reset", "forward", "strip"),
           (4, "reset", "turn", "strip"), (4, "reset", "turn", "relative"),
           (4, "reset", "forward", "relative current"), (4, "reset", "turn", "relative current")])
    for N, stopper, exp, variant in cases:
        opt = ModelOptions(fin_segments=N, stopper=stopper,
                           flow="relative" if variant.startswith("relative") else "anchored",
                           fin_added_mass="strip" if variant == "strip" else "none")
        raw: list = []
        whole = variant == "relative current" or (variant == "relative" and exp == "turn")
        m = min(few, n) if whole else n
        cm = {k: v[:m] for k, v in cols.items()}

        def go(raw=raw, opt=opt, exp=exp, f=fishes[variant], cm=cm, m=m):
            raw.clear()
            flexfin.evaluate_points(cm, m, fish=f, gait=gait, options=opt, experiment=exp,
                                    raw_out=raw)

        go()                                     # compile / load the kernels
        t = _median_time(go, repeats)
        r = raw[2]
        fc = r[:, K.R_FINCYC]
        cyc = float(np.nanmean(fc)) if np.isfinite(fc).any() else float("nan")
        short = float(np.mean(r[:, K.R_PATH] != K.PATH_MARCH))
        row = {"N": N, "stopper": stopper, "experiment": exp, "variant": variant,
               "designs": m, "designs_per_s": m / t, "seconds": t,
               "mean_fin_cycles_to_orbit": cyc, "share_shortcut": short}
        out["runs"].append(row)
        print(f"N = {N}, {stopper:7s} {exp:8s} {variant:16s}: {m / t:10.0f} designs/s "
              f"(fin orbit after {cyc:.1f} cycles, {100 * short:.0f} % with the body's "
              "shortcut)")
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json")
    a = ap.parse_args()
    res = run(a.quick)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=2)
