"""The reference path's quick setting (a fresh install's first answer) against its default.

:data:`labriform.engine.reference.QUICK` is used only while the fast engine's kernels compile;
its claim is that it stays inside the engines' stated agreement: here it is held to 1e-3
relative on every metric (of the metric's typical magnitude where it is near zero) and 0.05 deg
on angles against the default tolerance, on the experiments and stopper readings a first
command can ask for.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pytest

from labriform import experiments as ex
from labriform.engine.reference import QUICK
from labriform.params import Gait, ModelOptions, paper_fish


#: a typical magnitude of each metric (the paper's robot): a metric near zero (a nearly rigid
#: joint's efficiency, a symmetric stroke's speed) is compared at 1e-3 of this instead
SCALE = {"speed_m_s": 0.01, "speed_bl_s": 0.07, "strouhal": 1.0, "efficiency": 0.01,
         "froude_efficiency": 0.01, "cost_of_transport": 0.5, "turning_radius_m": 0.1,
         "turning_period_s": 10.0, "mean_thrust_n": 1e-3}


def _close(a: dict, b: dict):
    for k, v in b.items():
        if not math.isfinite(v):
            assert not math.isfinite(a[k]), k
        elif k.endswith("_deg"):
            assert abs(a[k] - v) <= 0.05, (k, a[k], v)
        else:
            assert abs(a[k] - v) <= 1e-3 * max(abs(v), SCALE[k]), (k, a[k], v)


@pytest.mark.parametrize("stopper", ["reset", "contact"])
def test_quick_setting_agrees_anchored(stopper):
    f, g, o = paper_fish("JF1"), Gait.from_deg(2.0, 25.0, 1.0), ModelOptions(stopper=stopper)
    quick = ex.run("anchored", f, g, o, keep_series=False, **QUICK).metrics()
    full = ex.run("anchored", f, g, o, keep_series=False).metrics()
    _close(quick, full)


@pytest.mark.slow
@pytest.mark.parametrize("experiment", ["forward", "turn"])
@pytest.mark.parametrize("joint,stopper,pr", [("JF1", "reset", 1.0), ("JF1", "contact", 1.0),
                                              ("JF4", "reset", 2.0), ("rigid", "reset", 2.0)])
def test_quick_setting_agrees(experiment, joint, stopper, pr):
    # the stiff and rigid joints at P/R = 2, as the paper runs them (fig 8): at P/R = 1 they
    # make almost no net force, and a turning radius of hundreds of metres is ill-conditioned
    # for any tolerance
    f, g, o = paper_fish(joint), Gait.from_deg(1.5, 25.0, pr), ModelOptions(stopper=stopper)
    quick = ex.run(experiment, f, g, o, keep_series=False, **QUICK).metrics()
    full = ex.run(experiment, f, g, o, keep_series=False).metrics()
    _close(quick, full)


def test_cold_kernels_answer_from_the_quick_setting_and_say_so(monkeypatch, capsys):
    """With the fast engine's kernels not compiled, the default engine answers from the quick
    reference setting (one note line on stderr), and agrees with the fast engine."""
    from labriform.cli import main, simulation
    started = []
    monkeypatch.setattr(simulation, "_compile_for_next_time", lambda: started.append(1))
    monkeypatch.setattr(simulation, "_fast_ready", lambda: False)
    assert main(["anchored", "--freq", "2", "--json"]) == 0
    cap = capsys.readouterr()
    notes = cap.err.splitlines()
    assert len(notes) == 1 and "compile in the background" in notes[0] and "LSODA" in notes[0]
    quick = json.loads(cap.out)
    assert started == [1]          # the compile for next time, started after the answer
    monkeypatch.setattr(simulation, "_fast_ready", lambda: True)
    assert main(["anchored", "--freq", "2", "--json"]) == 0
    fast = json.loads(capsys.readouterr().out)
    assert abs(quick["max_feathering_deg"] - fast["max_feathering_deg"]) < 0.2
    assert quick["mean_thrust_n"] == pytest.approx(fast["mean_thrust_n"], rel=2e-3)
    # asked for explicitly, the fast engine is used even when cold (it waits for its compile)
    monkeypatch.setattr(simulation, "_fast_ready", lambda: False)
    assert main(["anchored", "--freq", "2", "--engine", "fast", "--json"]) == 0
    assert "background" not in capsys.readouterr().err


def test_a_held_compile_lock_is_seen_from_another_process(tmp_path, monkeypatch):
    from labriform.engine import kernel_cache as warm
    monkeypatch.setattr(warm, "lock_path", lambda entry: tmp_path / f"{entry}.lock")
    assert not warm.compiling_elsewhere("serial")
    holder = subprocess.Popen([sys.executable, "-c", (
        "import fcntl, sys, time\n"
        f"fh = open({str(tmp_path / 'serial.lock')!r}, 'a')\n"
        "fcntl.flock(fh, fcntl.LOCK_EX)\n"
        "print('held', flush=True)\n"
        "time.sleep(30)\n")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert warm.compiling_elsewhere("serial")
        t0 = time.perf_counter()
        with warm.Lock("serial", blocking=False) as lock:
            assert not lock.held          # non-blocking: refused at once, never waits
        assert time.perf_counter() - t0 < 1.0
    finally:
        holder.kill()
        holder.wait()
    assert not warm.compiling_elsewhere("serial")
