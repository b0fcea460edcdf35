"""Benchmark: the closed-loop environments (labriform.control: Waypoint-v0 under its baseline
controller) on the fast engine, single and batched, against the reference path.

    python benchmarks/bench_control.py              # ~1-2 min on 2 cores
    python benchmarks/bench_control.py --quick      # one repeat, fewer steps
    python benchmarks/bench_control.py --json out.json

One step is one control period (0.5 s of simulated time) of every fish. After a warm-up (the
kernels loaded from numba's cache), each case resets ``labriform/Waypoint-v0`` with seed 0 and
times ``--steps`` steps under the waypoint follower (realistic commands: one-fin turns,
straight swimming, amplitude changes at stroke reversals), the median of ``--repeat`` runs:

* ``single``: ``gymnasium.make("labriform/Waypoint-v0")`` (with Gymnasium's wrappers);
* ``vector N``: the native vector environment of N = 1, 64, 256, 1024 fish (one kernel call
  per step for all N);
* ``reference``: the same vector environment on ``engine="reference"`` (the Simulation's
  solve_ivp path, fish by fish), 2 fish for a few steps.

It prints environment steps/s, fish-steps/s (N x steps/s), simulated seconds per wall second
(fish-steps/s x 0.5 s) and the ratio of each case's fish-steps/s to the reference path's.
Goals (issue 11, 2 cores): >= 10,000 fish-steps/s in the vector environment, >= 100x the
reference path.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

from labriform.control.batch import CONTROL_PERIOD_S
from labriform.control.controllers import make_controller
from labriform.control.evaluate import make_env, make_vector_env

SIZES = (1, 64, 256, 1024)


def _time_steps(env, steps: int) -> float:
    """Seconds for ``steps`` steps of ``env`` after a reset with seed 0."""
    obs, _ = env.reset(seed=0)
    ctrl = make_controller(env)
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, *_ = env.step(ctrl(obs))
    return time.perf_counter() - t0


def _case(make, n: int, steps: int, repeat: int) -> dict:
    env = make()
    _time_steps(env, 2)                  # warm: kernels loaded, arrays allocated
    walls = [_time_steps(env, steps) for _ in range(repeat)]
    env.close()
    wall = statistics.median(walls)
    sps = steps / wall
    return {"fish": n, "steps": steps, "repeats": repeat, "wall_s": wall,
            "env_steps_per_s": sps, "fish_steps_per_s": n * sps,
            "sim_s_per_wall_s": n * sps * CONTROL_PERIOD_S}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, fewer steps")
    ap.add_argument("--repeat", type=int, default=3, help="repeats per case (median; default 3)")
    ap.add_argument("--steps", type=int, default=60, help="steps per timed run (default 60)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    repeat, steps = (1, 20) if args.quick else (args.repeat, args.steps)
    import numba
    print(f"labriform bench_control: {platform.machine()}, {os.cpu_count()} CPUs, numba "
          f"{numba.__version__} ({numba.get_num_threads()} threads), load average "
          f"{', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"control period {CONTROL_PERIOD_S} s (one step); Waypoint-v0 under the waypoint "
          f"follower; medians of {repeat} runs of {steps} steps\n")
    cases = {"single": _case(lambda: make_env("waypoint"), 1, steps, repeat)}
    for n in SIZES:
        cases[f"vector {n}"] = _case(lambda n=n: make_vector_env("waypoint", n), n,
                                     steps, repeat)
    ref_steps = 2 if args.quick else 4
    cases["reference"] = _case(lambda: make_vector_env("waypoint", 2, engine="reference"), 2,
                               ref_steps, 1)
    ref = cases["reference"]["fish_steps_per_s"]
    print(f"{'case':<14}{'env steps/s':>13}{'fish-steps/s':>15}{'sim s / wall s':>16}"
          f"{'x reference':>13}")
    for name, c in cases.items():
        c["ratio_to_reference"] = c["fish_steps_per_s"] / ref
        print(f"{name:<14}{c['env_steps_per_s']:>13,.1f}{c['fish_steps_per_s']:>15,.0f}"
              f"{c['sim_s_per_wall_s']:>16,.0f}{c['ratio_to_reference']:>13,.0f}")
    best = max(c["fish_steps_per_s"] for k, c in cases.items() if k.startswith("vector"))
    print(f"\nbest vector environment: {best:,.0f} fish-steps/s (goal >= 10,000), "
          f"{best / ref:,.0f}x the reference path (goal >= 100x)")
    if args.json:
        out = {"control_period_s": CONTROL_PERIOD_S, "cpus": os.cpu_count(),
               "numba_threads": numba.get_num_threads(), "load_average": os.getloadavg(),
               "cases": cases}
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
