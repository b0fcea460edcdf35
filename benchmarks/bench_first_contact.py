"""Benchmark: what a new user meets (issue 9, must show 1), measured in one run on a fresh venv.

    python benchmarks/bench_first_contact.py            # ~3-5 min on 2 cores
    python benchmarks/bench_first_contact.py --json out.json

Makes a new virtual environment (``python3 -m venv``), installs this checkout into it as the
README's main command does (``pip install '.[optimize]'``: packages from the registry, the
project from here), then times, each in a new process:

* the first ``labriform swim --freq 2`` (cold: the fast engine's kernels not compiled; it
  answers from the reference path's quick setting and starts their compile in the background),
* the wait until that background compile is done,
* ``labriform swim --freq 2`` again (warm: the fast engine, loaded from numba's cache),
* ``labriform reproduce --out DIR`` (the kernels already compiled by then),
* the fast engine's designs/s on 2,000 designs: default options, ``stopper=contact``,
  turning, ``flow=relative`` (in the fresh venv, kernels cached),
* ``labriform reproduce --out DIR`` straight after the install (the README's main command:
  the same venv with numba's cache and the compile stamps removed), with the time at which
  its paper part (figs 8-16, Table 2) ends: where the first other stage starts.

Figures from one run are compared only with each other: these machines are shared and noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

RATES = r"""
import json, time
import numpy as np
from labriform.sweep import evaluate_points
from labriform.params import ModelOptions
n = 2000
cols = {"K_S": np.geomspace(1e-5, 1e-3, n), "freq": np.linspace(0.5, 3.0, n)}
out = {}
for label, opts, exp in (("default", ModelOptions(), "forward"),
                         ("contact", ModelOptions(stopper="contact"), "forward"),
                         ("turning", ModelOptions(), "turn"),
                         ("relative", ModelOptions(flow="relative"), "forward")):
    evaluate_points({k: v[:8] for k, v in cols.items()}, options=opts, experiment=exp)
    t = time.perf_counter()
    evaluate_points(cols, options=opts, experiment=exp)
    out[label] = n / (time.perf_counter() - t)
print(json.dumps(out))
"""


#: the stages of ``labriform reproduce`` that are the paper's (figs 8-16, Table 2); the
#: paper's part ends where the first other stage starts
PAPER_STAGES = ("fig08", "joints", "fig09", "turn", "fig16")


def _timed(cmd, **kw) -> tuple[float, subprocess.CompletedProcess]:
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed ({r.returncode}): "
                         f"{(r.stderr.strip().splitlines() or ['no output'])[-1]}")
    return dt, r


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args()
    fig = {"load_average": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        venv = Path(tmp) / "venv"
        py, exe = venv / "bin" / "python", venv / "bin" / "labriform"
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        _timed([str(py), "-m", "pip", "install", "-q", f"{ROOT}[optimize]"])
        fig["install_s"] = time.perf_counter() - t0
        env = dict(os.environ)
        env.pop("NUMBA_CACHE_DIR", None)
        fig["first_swim_cold_s"], r = _timed([str(exe), "swim", "--freq", "2"], env=env, cwd=tmp)
        fig["first_swim_note"] = (r.stderr.strip().splitlines() or [""])[0]
        t = time.perf_counter()
        _timed([str(py), "-c", "from labriform.engine.fast import warm; "
                               "warm.ensure_compiled('serial')"], env=env)
        fig["background_compile_left_s"] = time.perf_counter() - t
        fig["swim_warm_s"], _ = _timed([str(exe), "swim", "--freq", "2"], env=env, cwd=tmp)
        fig["reproduce_s"], _ = _timed([str(exe), "reproduce", "--out", str(Path(tmp) / "rep")],
                                       env=env, cwd=tmp)
        _, r = _timed([str(py), "-c", RATES], env=env, cwd=tmp)
        fig["designs_per_s"] = json.loads(r.stdout)
        # the README's main command as a new user meets it: reproduce straight after the
        # install, nothing compiled (the same venv with numba's cache and the stamps removed)
        _, r = _timed([str(py), "-c", "import labriform, os; "
                                      "print(os.path.dirname(labriform.__file__))"], env=env)
        pkg = Path(r.stdout.strip())
        for f in [*pkg.rglob("*.nbi"), *pkg.rglob("*.nbc"),
                  *pkg.rglob("__pycache__/kernels-compiled-*")]:
            f.unlink()
        fig["reproduce_cold_s"], r = _timed(
            [str(exe), "reproduce", "--out", str(Path(tmp) / "rep-cold")], env=env, cwd=tmp)
        stages = [(m.group(2), float(m.group(1)))
                  for m in re.finditer(r"^\[\s*([\d.]+) s\] (\w+): ", r.stderr, re.M)]
        firsts = {}                              # each stage's first line, in order
        for k, t in stages:
            firsts.setdefault(k, t)
        fig["reproduce_cold_stages_s"] = firsts
        fig["reproduce_cold_paper_s"] = next(
            (t for k, t in firsts.items() if k not in PAPER_STAGES), fig["reproduce_cold_s"])
    print(f"fresh venv on this machine (load average {fig['load_average']:.1f} at the start)")
    print(f"  pip install '.[optimize]'                {fig['install_s']:7.1f} s")
    print(f"  first swim --freq 2 (cold kernels)       {fig['first_swim_cold_s']:7.1f} s"
          "   goal <= 3 s")
    print(f"    ({fig['first_swim_note'][:90]}...)")
    print(f"  background compile, left after it        {fig['background_compile_left_s']:7.1f} s")
    print(f"  swim --freq 2 (warm: the fast engine)    {fig['swim_warm_s']:7.1f} s")
    print(f"  reproduce --out DIR (after the above)    {fig['reproduce_s']:7.1f} s"
          "   goal <= 30 s for the paper's part, 90 s whole")
    print(f"  reproduce --out DIR straight after install {fig['reproduce_cold_s']:5.1f} s"
          "   goal <= 90 s")
    print(f"    its paper part (figs 8-16, Table 2) ends at {fig['reproduce_cold_paper_s']:.1f} s"
          "   goal <= 30 s")
    print("  fast engine, 2,000 designs (designs/s):")
    for k, v in fig["designs_per_s"].items():
        goal = {"contact": 5000, "turning": 5000, "relative": 2000}.get(k)
        print(f"    {k:<10} {v:9.0f}" + (f"   goal >= {goal:,}" if goal else ""))
    d = fig["designs_per_s"]
    print(f"    ratios to default: contact {d['contact'] / d['default']:.3f}, turning "
          f"{d['turning'] / d['default']:.3f}, relative {d['relative'] / d['default']:.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
