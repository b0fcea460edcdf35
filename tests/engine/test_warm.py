"""Every process runs the same compiled kernels (labriform.engine.fast.warm).

The kernels are compiled in a child process and loaded from numba's cache, because numba's
in-process JIT and its cached object code round the fastmath blade-element sums differently:
without this, a sweep resumed in a new process, or spread over workers, would not be bitwise
equal to one run in a single process.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from labriform.engine.fast import jit, table, warm

_CODE = ("import json, numpy as np, labriform as lf\n"
         "ds = lf.evaluate_points({'freq': np.linspace(0.5, 3, 6), 'K_S': np.geomspace(1e-5, 1e-3, 6)},"
         " options=lf.ModelOptions(stopper='contact'))\n"
         "print(json.dumps({k: ds[k].values.tobytes().hex() for k in ds.data_vars}))\n")


def test_the_kernels_are_compiled_once_for_the_current_sources():
    table.evaluate_points({"freq": np.array([1.0])}, 1, fish=table.Fish(), gait=table.Gait(),
                          options=table.ModelOptions(), experiment="forward")
    stamp = warm.stamp_path("serial")
    assert stamp.is_file() and stamp.read_text() == jit.source_digest()
    # with the stamp current, nothing is compiled again, and ``then`` runs once, at once
    warm._done.clear()
    calls = []
    assert warm.ensure_compiled("serial", then=lambda: calls.append(1)) is False
    assert calls == [1]


def test_the_engine_compiles_in_parts_that_name_its_paths():
    """The side-by-side parts (.warm.COMPILE_PARTS) name kernels that exist, each once, and
    the coupled and held versions of the fin step fall one in each part."""
    names = [n for part in warm.COMPILE_PARTS.values() for n in part]
    assert len(names) == len(set(names))
    import importlib
    for name in names:
        mod, fn = name.split(".")
        assert hasattr(importlib.import_module(f"labriform.engine.fast.{mod}"), fn), name
    assert set(warm._PARTS["serial"]) == set(warm.COMPILE_PARTS)


def test_a_core_freed_by_the_first_part_is_offered_at_once(monkeypatch):
    """``then`` runs as soon as the first side-by-side part ends, not after the slower one
    (which left a core idle for ~14 s of the report's compile), and every part is still
    waited for, also when ``then`` fails."""
    events = []

    class Part:                     # a compile part's process: ends after `polls` polls
        def __init__(self, args, **kw):
            self.name = args[-1].split("compile_part(")[1].rstrip(")\n")
            self.polls = 2 if "coupled" in self.name else 50

        def poll(self):
            self.polls -= 1
            if self.polls <= 0:
                events.append(("ended", self.name))
                return 0
            return None

        def wait(self):
            events.append(("waited", self.name))
            return 0

    monkeypatch.setattr(warm.subprocess, "Popen", Part)
    monkeypatch.setattr(warm.time, "sleep", lambda s: None)
    monkeypatch.setattr(warm, "_cores", lambda: 2)
    warm._compile_parts("serial", {}, lambda: events.append(("then",)))
    assert events.index(("then",)) < events.index(("waited", "'held'"))
    assert ("ended", "'held'") not in events[:events.index(("then",))]
    assert {e for e in events if e[0] == "waited"} == {("waited", repr(p)) for p in warm.COMPILE_PARTS}

    def fails():
        raise RuntimeError("no process")
    events.clear()
    with pytest.raises(RuntimeError, match="no process"):
        warm._compile_parts("serial", {}, fails)
    assert {e for e in events if e[0] == "waited"} == {("waited", repr(p)) for p in warm.COMPILE_PARTS}


def test_two_processes_give_bitwise_the_same_numbers():
    # the contact stopper's marches amplify any difference of rounding ~1e9-fold
    runs = [subprocess.run([sys.executable, "-c", _CODE], capture_output=True, text=True,
                           check=True).stdout for _ in range(2)]
    a, b = (json.loads(r) for r in runs)
    assert a == b
    # and this process (which compiled nothing itself) agrees with both
    import labriform as lf
    ds = lf.evaluate_points({"freq": np.linspace(0.5, 3, 6), "K_S": np.geomspace(1e-5, 1e-3, 6)},
                            options=lf.ModelOptions(stopper="contact"))
    assert {k: ds[k].values.tobytes().hex() for k in ds.data_vars} == a
