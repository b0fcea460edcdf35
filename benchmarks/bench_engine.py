"""Benchmark: the fast batched engine against the reference path, measured in one run.

    python benchmarks/bench_engine.py            # everything (~2-3 min, most of it the reference)
    python benchmarks/bench_engine.py --quick    # fewer reference designs, no cold compile
    python benchmarks/bench_engine.py --json out.json

Prints, from measurements taken in this run (medians of repeats):

* the reference path (scipy, one design at a time) and the fast path on the *same* designs:
  seconds per design, designs/s, their ratio, and the largest deviation between the two paths
  for every metric;
* the fast path's single-design latency after warm-up;
* the paper's fig-16a map (K_S x frequency, 100 x 100 = 10^4 designs): wall time, designs/s,
  and the marginal cost per design (slope between a 10^3 and the 10^4 map);
* the coupled ``flow="relative"`` option and the ``contact`` stopper (marched) in designs/s;
* turning (anchored flow, periodic shortcut) in designs/s;
* peak memory (resident set) of a fresh process that evaluates the 10^4 map;
* the kernels' first-call compile time, uncached (fresh numba cache) and loaded from the cache.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import labriform as lf
from labriform import designspace
from labriform.engine import fast
from labriform.params import Gait, ModelOptions, paper_fish

METRICS = ("speed_m_s", "strouhal", "efficiency", "froude_efficiency", "max_feathering_deg")
#: reference designs: a spread over the fig-16a map (K_S [N m/rad], frequency [Hz]), JF1's kappa
REF_DESIGNS = [(1e-5, 0.5), (3e-5, 2.5), (1e-4, 1.0), (1.31e-4, 2.0), (3e-4, 3.0), (1e-3, 1.5)]
RELATIVE_DESIGNS = [(1.31e-4, 1.5)]


def _map_cols(n_ks=100, n_f=100):
    ks = np.geomspace(1e-5, 1e-3, n_ks)
    fr = np.linspace(0.5, 3.0, n_f)
    KS, FR = np.meshgrid(ks, fr, indexing="ij")
    return {"K_S": KS.ravel(), "freq": FR.ravel()}


def _fast_points(cols, options=None, experiment="forward"):
    n = len(next(iter(cols.values())))
    return fast.evaluate_points(cols, n, fish=paper_fish("JF1"), gait=Gait(),
                                options=options or ModelOptions(), experiment=experiment)


def _median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def _deviation(f, r, name):
    if name == "max_feathering_deg":
        return abs(f - r), "deg"
    if not (np.isfinite(f) and np.isfinite(r)):
        return (0.0 if f == r else np.inf), "rel"
    return (abs(f - r) / abs(r) if r != 0 else abs(f - r)), "rel"


def _reference_vs_fast(designs, options, label, out):
    """Reference and fast path on the same designs; timing and deviations."""
    ref_t, ref_m = [], []
    for K_S, f in designs:
        fish, gait = designspace.design_fish_gait(paper_fish("JF1"), Gait(), {"K_S": K_S, "freq": f})
        t = time.perf_counter()
        r = lf.forward(fish, gait, options, keep_series=False)
        ref_t.append(time.perf_counter() - t)
        ref_m.append({k: float(getattr(r, k)) for k in METRICS})
    single = []
    fast_m = []
    for K_S, f in designs:
        cols = {"K_S": np.array([K_S]), "freq": np.array([f])}
        _fast_points(cols, options)
        single.append(_median_time(lambda: _fast_points(cols, options), 15))
        fast_m.append({k: float(v[0]) for k, v in _fast_points(cols, options).items()})
    dev = {}
    for fm, rm in zip(fast_m, ref_m):
        for k in METRICS:
            d, unit = _deviation(fm[k], rm[k], k)
            dev[k] = (max(dev.get(k, (0.0, unit))[0], d), unit)
    t_ref = statistics.median(ref_t)
    t_fast = statistics.median(single)
    out[label] = {"designs": len(designs), "reference_s_per_design": t_ref,
                  "fast_single_s_per_design": t_fast, "ratio": t_ref / t_fast,
                  "max_deviation": {k: v[0] for k, v in dev.items()},
                  "deviation_units": {k: v[1] for k, v in dev.items()}}
    print(f"\n[{label}] {len(designs)} designs, each on both paths")
    print(f"  reference : {t_ref:8.3f} s/design  ({1 / t_ref:8.2f} designs/s)")
    print(f"  fast      : {t_fast * 1e3:8.3f} ms/design ({1 / t_fast:8.0f} designs/s), "
          "one design per call, after warm-up")
    print(f"  ratio     : {t_ref / t_fast:8.0f} x")
    print("  max deviation fast vs reference: " + ", ".join(
        f"{k} {v[0]:.1e}{' deg' if v[1] == 'deg' else ''}" for k, v in dev.items()))


def _peak_memory_of_map():
    """Peak RSS of a fresh process that warms up and then evaluates the 10^4 map [MiB]."""
    code = (
        "import resource, numpy as np, sys\n"
        "sys.path.insert(0, %r)\n"
        "from bench_engine import _map_cols, _fast_points\n"
        "_fast_points({'freq': np.array([1.0])})\n"
        "r0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "_fast_points(_map_cols())\n"
        "r1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "print(r0 / 1024, r1 / 1024)\n") % os.path.dirname(os.path.abspath(__file__))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = (float(x) for x in res.stdout.split())
    return before, after


def _compile_times(cold: bool):
    """First-call time of every kernel path in a fresh process: with an empty numba cache
    (compile) and with the cache it leaves (load)."""
    code = ("import time; t = time.perf_counter()\n"
            "from labriform.engine import fast\n"
            "t1 = time.perf_counter(); fast.warmup(); t2 = time.perf_counter()\n"
            "print(t1 - t, t2 - t1)\n")
    out = {}
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as d:
        if cold:
            env["NUMBA_CACHE_DIR"] = d
            res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True, env=env)
            out["uncached_s"] = float(res.stdout.split()[1])
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True, env=env)
        out["cached_s"] = float(res.stdout.split()[1])
        out["import_s"] = float(res.stdout.split()[0])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="3 reference designs, no relative-flow reference, no cold compile")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time runs")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    import numba
    res = {"machine": {"python": platform.python_version(), "numba": numba.__version__,
                       "cpus": os.cpu_count(), "numba_threads": numba.get_num_threads(),
                       "loadavg_start": os.getloadavg()[0]}}
    print(f"labriform {lf.__version__} fast-engine benchmark: {os.cpu_count()} CPUs, "
          f"numba {numba.__version__} with {numba.get_num_threads()} threads, "
          f"load average {os.getloadavg()[0]:.2f}")
    t = time.perf_counter()
    fast.warmup()
    print(f"warm-up (kernels loaded from numba's cache or compiled): {time.perf_counter() - t:.2f} s")

    designs = REF_DESIGNS[:3] if args.quick else REF_DESIGNS
    _reference_vs_fast(designs, ModelOptions(), "forward, anchored flow, reset stopper", res)

    # the 10^4 map and the marginal cost per design
    cols = _map_cols()
    sub = {k: v[::10] for k, v in cols.items()}
    _fast_points(sub)
    t4 = _median_time(lambda: _fast_points(cols), 3)
    t3 = _median_time(lambda: _fast_points(sub), 5)
    marginal = (t4 - t3) / (cols["freq"].size - sub["freq"].size)
    m = _fast_points(cols)
    res["map_1e4"] = {"seconds": t4, "designs_per_s": 1e4 / t4, "seconds_1e3": t3,
                      "marginal_s_per_design": marginal, "marginal_designs_per_s": 1 / marginal,
                      "nan": int(np.isnan(m["speed_m_s"]).sum())}
    print("\n[fig-16a map: K_S 1e-5..1e-3 (log, 100) x freq 0.5..3 Hz (100), JF1 kappa]")
    print(f"  10^4 designs: {t4:.2f} s  ({1e4 / t4:.0f} designs/s); 10^3: {t3:.3f} s")
    print(f"  marginal cost: {marginal * 1e6:.0f} us/design ({1 / marginal:.0f} designs/s)")
    print(f"  vs reference: {res['forward, anchored flow, reset stopper']['reference_s_per_design'] / marginal:.0f} x per design")

    # the marched options
    fr = np.linspace(0.5, 3.0, 32)
    for label, opt in (("relative flow", ModelOptions(flow="relative")),
                       ("contact stopper", ModelOptions(stopper="contact"))):
        c = {"freq": fr, "K_S": np.full(fr.size, 1.31e-4)}
        _fast_points({k: v[:2] for k, v in c.items()}, opt)
        tm = _median_time(lambda: _fast_points(c, opt), 2)
        res[label] = {"designs": fr.size, "seconds": tm, "designs_per_s": fr.size / tm}
        print(f"\n[{label}, marched] {fr.size} designs: {tm:.2f} s ({fr.size / tm:.0f} designs/s)")
    if not args.quick:
        _reference_vs_fast(RELATIVE_DESIGNS, ModelOptions(flow="relative"),
                           "forward, relative flow (coupled)", res)
    # turning
    c = {k: v[::25] for k, v in cols.items()}
    _fast_points({k: v[:2] for k, v in c.items()}, experiment="turn")
    tt = _median_time(lambda: _fast_points(c, experiment="turn"), 3)
    res["turn"] = {"designs": c["freq"].size, "seconds": tt,
                   "designs_per_s": c["freq"].size / tt}
    print(f"\n[turning, periodic shortcut] {c['freq'].size} designs: {tt:.3f} s "
          f"({c['freq'].size / tt:.0f} designs/s)")

    before, after = _peak_memory_of_map()
    res["memory"] = {"peak_rss_mib_after_warmup": before, "peak_rss_mib_with_map": after}
    print(f"\n[memory] peak RSS of a process evaluating the 10^4 map: {after:.0f} MiB "
          f"({before:.0f} MiB before the map, i.e. {after - before:.0f} MiB for it)")

    if not args.no_compile:
        ct = _compile_times(cold=not args.quick)
        res["compile"] = ct
        if "uncached_s" in ct:
            print(f"\n[compile] first call, empty numba cache: {ct['uncached_s']:.1f} s; "
                  f"from the cache: {ct['cached_s']:.2f} s (import {ct['import_s']:.2f} s)")
        else:
            print(f"\n[compile] first call from the cache: {ct['cached_s']:.2f} s")
    res["machine"]["loadavg_end"] = os.getloadavg()[0]
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
