"""Benchmark: the design optimiser (labriform.optimize, pymoo's NSGA-II on the fast engine).

    python benchmarks/bench_optimize.py              # ~1-2 min on 2 cores
    python benchmarks/bench_optimize.py --quick      # one repeat, smaller contact run
    python benchmarks/bench_optimize.py --json out.json

After a warm-up (the kernels loaded from numba's cache, and pymoo
imported), each case is a two-objective run at a fixed seed, timed as the median of
``--repeat`` runs:

* ``2 vars``: K_S 1e-6..1e-3 N m/rad (log) x frequency 0.5..3 Hz, max speed_m_s, min
  cost_of_transport, 10^4 designs (the goal of issue 12: under 5 s);
* ``4 vars``: the flexure's depth, width, thickness (eq 33) x frequency, same objectives;
* ``6 vars``: the same and the gait's amplitude and P/R;
* ``2 vars, contact``: the first case under ``stopper="contact"`` (marched: ~30x slower per
  design), with a smaller budget.

For each it prints wall time, designs evaluated, designs/s and the process's CPU time (all
threads: less sensitive than wall time to other jobs on the machine), the engine calls and the
time spent in them, and beside it a plain ``labriform.sweep.evaluate_points`` of *the same
designs* (recorded as the optimiser evaluated them, then run as one batch right after each
optimiser run, so both see the same load): the ratio of the two is the optimiser's overhead
(pymoo's selection and variation, one engine call per generation instead of one for all).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from labriform import sweep
from labriform.optimize import optimize
from labriform.params import ModelOptions

OBJECTIVES = ("max:speed_m_s", "min:cost_of_transport")
#: name -> (variables, options, budget, quick budget)
CASES = {
    "2 vars": (("K_S=1e-6:1e-3:log", "freq=0.5:3"), ModelOptions(), 10_000, 10_000),
    "4 vars": (("depth_mm=0.3:3", "width_mm=2:8", "thickness_mm=0.5:2", "freq=0.5:3"),
               ModelOptions(), 10_000, 10_000),
    "6 vars": (("depth_mm=0.3:3", "width_mm=2:8", "thickness_mm=0.5:2", "freq=0.5:3",
                "amplitude=10:40", "pr=0.5:3"), ModelOptions(), 10_000, 10_000),
    "2 vars, contact": (("K_S=1e-6:1e-3:log", "freq=0.5:3"), ModelOptions(stopper="contact"),
                        2_000, 1_000),
}
POP_SIZE = 100
SEED = 0


class Recorder:
    """Wraps ``labriform.sweep.evaluate_points`` (which the optimiser's evaluator calls) to keep
    every design it is given and the time spent in it."""

    def __init__(self):
        self.inner = sweep.evaluate_points
        self.calls: list[dict] = []
        self.seconds = 0.0

    def __call__(self, points, **kw):
        t = time.perf_counter()
        out = self.inner(points, **kw)
        self.seconds += time.perf_counter() - t
        self.calls.append({k: np.array(v, dtype=float) for k, v in points.items()})
        return out

    def designs(self) -> dict:
        keys = self.calls[0].keys()
        return {k: np.concatenate([c[k] for c in self.calls]) for k in keys}


def run_case(variables, options, budget, repeat):
    """``repeat`` optimiser runs, each followed at once by a plain evaluate_points of the designs
    it evaluated (so both see the same load): medians of wall and CPU time, and of the
    per-repeat ratio."""
    walls, cpus, engine_s, calls, plains, plain_cpus, ratios = [], [], [], [], [], [], []
    for _ in range(repeat):
        rec = Recorder()
        sweep.evaluate_points = rec
        try:
            c, t = time.process_time(), time.perf_counter()
            res = optimize(list(variables), list(OBJECTIVES), options=options, budget=budget,
                           pop_size=POP_SIZE, seed=SEED)
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
        finally:
            sweep.evaluate_points = rec.inner
        engine_s.append(rec.seconds)
        calls.append(len(rec.calls))
        designs = rec.designs()
        c, t = time.process_time(), time.perf_counter()
        sweep.evaluate_points(designs, options=options)
        plains.append(time.perf_counter() - t)
        plain_cpus.append(time.process_time() - c)
        ratios.append(walls[-1] / plains[-1])
    n = len(next(iter(designs.values())))
    med = statistics.median
    wall, plain_s = med(walls), med(plains)
    return {"variables": list(variables), "stopper": options.stopper, "budget": budget,
            "pop_size": POP_SIZE, "seed": SEED, "n_evaluations": res.n_evaluations,
            "engine_designs": n, "engine_calls": int(med(calls)), "wall_s": wall,
            "wall_s_all": walls, "cpu_s": med(cpus), "designs_per_s": res.n_evaluations / wall,
            "engine_s_in_optimizer": med(engine_s), "plain_evaluate_points_s": plain_s,
            "plain_cpu_s": med(plain_cpus), "plain_designs_per_s": n / plain_s,
            "overhead_ratio": med(ratios), "overhead_ratio_cpu": med(cpus) / med(plain_cpus),
            "front_size": res.front.size}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, smaller contact run")
    ap.add_argument("--repeat", type=int, default=5, help="repeats per case (median; "
                                                          "default 5)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{platform.machine()} {platform.system()}, {os.cpu_count()} CPUs, "
          f"load average {load:.2f}; pop {POP_SIZE}, seed {SEED}, median of {repeat}")
    t = time.perf_counter()   # warm-up: kernels (the batch entry point), pymoo
    for variables, options, _, _ in CASES.values():
        optimize(list(variables), list(OBJECTIVES), options=options, budget=400,
                 pop_size=POP_SIZE, seed=SEED)
    print(f"warm-up {time.perf_counter() - t:.1f} s")
    out = {"machine": platform.machine(), "cpus": os.cpu_count(), "load_average": load,
           "date": time.strftime("%Y-%m-%d"), "cases": {}}
    print(f"  {'case':<16} {'designs':>7} {'wall':>7} {'designs/s':>10} {'CPU':>7} "
          f"{'calls':>5} {'in engine':>9}   {'plain evaluate_points':>26}   overhead (wall, CPU)")
    for name, (variables, options, budget, quick_budget) in CASES.items():
        r = run_case(variables, options, quick_budget if args.quick else budget, repeat)
        out["cases"][name] = r
        print(f"  {name:<16} {r['n_evaluations']:>7} {r['wall_s']:>6.2f}s "
              f"{r['designs_per_s']:>10.0f} {r['cpu_s']:>6.2f}s {r['engine_calls']:>5} "
              f"{r['engine_s_in_optimizer']:>8.2f}s   {r['plain_evaluate_points_s']:>6.2f}s "
              f"({r['plain_designs_per_s']:>6.0f}/s, CPU {r['plain_cpu_s']:>5.2f}s)   "
              f"x{r['overhead_ratio']:.2f}, x{r['overhead_ratio_cpu']:.2f}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg")
          else "")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
