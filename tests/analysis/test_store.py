"""Zarr sweep stores under faults (issue 9, "Must show" 3): SIGKILL and SIGINT mid-sweep, then
resume bitwise with no finished block recomputed; swapped axes and a changed option refused;
a truncated chunk, an empty manifest, a foreign chunk and foreign or empty done markers each
refused or recovered with one clear line."""
from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import labriform as lf
from labriform.cli import main

pytest.importorskip("zarr")
from labriform import scaleout as so  # noqa: E402

GRID = ["--grid", "K_S=1e-5:1e-3:30:log", "--grid", "freq=0.5:3:30"]
SMALL = ["--grid", "K_S=1e-5:1e-3:4:log", "--grid", "freq=0.5,1.5,2.5"]


def _grid(argv):
    from labriform.designspace import parse_grid
    return dict(parse_grid(argv[i + 1]) for i in range(0, len(argv), 2))


@pytest.fixture
def counted(monkeypatch):
    """The blocks computed in this process (their first K_S and freq)."""
    calls = []
    real = so._evaluate_block

    def counting(cols, *a, **kw):
        calls.append((float(cols["K_S"][0]), float(cols["freq"][0])))
        return real(cols, *a, **kw)

    monkeypatch.setattr(so, "_evaluate_block", counting)
    return calls


def _sweep(capsys, store, *extra, grid=SMALL, chunk="3"):
    rc = main(["sweep", *grid, "--store", str(store), "--chunk-size", chunk, "--json", *extra])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _arrays(store):
    with xr.open_zarr(store) as ds:
        ds = ds.load()
    return {k: ds[k].values for k in ds.variables}


def _assert_bitwise(a, b):
    assert set(a) == set(b)
    for k in a:
        assert a[k].dtype == b[k].dtype, k
        assert a[k].tobytes() == b[k].tobytes(), k


@pytest.mark.parametrize("sig, rc_want", [(signal.SIGKILL, -signal.SIGKILL),
                                          (signal.SIGINT, 130)])
def test_killed_sweep_resumes_bitwise_without_recomputing(tmp_path, capsys, counted, sig,
                                                          rc_want):
    store = tmp_path / "map.zarr"
    cmd = [sys.executable, "-m", "labriform", "sweep", *GRID, "--store", str(store),
           "--chunk-size", "9", "--json"]      # blocks of 1 x 9 designs: 30 x 4 = 120 blocks
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    done_dir = store / "done"
    t_end = time.monotonic() + 120
    while time.monotonic() < t_end and proc.poll() is None:
        if done_dir.is_dir() and len(list(done_dir.glob("block-*.json"))) >= 3:
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the sweep finished before it could be interrupted"
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == rc_want, err
    if sig == signal.SIGINT:
        assert err.strip().splitlines()[-1] == "labriform: interrupted"
        assert "Traceback" not in err
    finished = len(list(done_dir.glob("block-*.json")))
    assert 3 <= finished < 120
    # resume: only the unfinished blocks are computed, and the result is the uninterrupted one
    rc = main(["sweep", *GRID, "--store", str(store), "--chunk-size", "9", "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert len(counted) == 120 - finished
    assert f"resuming, {finished} of 120 blocks" in cap.err
    assert len(list(done_dir.glob("block-*.json"))) == 120
    assert json.loads(cap.out)["status"]["pending"] == 0
    got = _arrays(store)
    ref = lf.evaluate(_grid(GRID))
    for k in ref.data_vars:
        assert got[k].tobytes() == ref[k].values.tobytes(), k
    assert got["status"].tobytes() == ref["status"].values.tobytes()
    # and an uninterrupted store holds the same bytes
    counted.clear()
    rc = main(["sweep", *GRID, "--store", str(tmp_path / "whole.zarr"), "--chunk-size", "9"])
    capsys.readouterr()
    assert rc == 0 and len(counted) == 120
    _assert_bitwise(got, _arrays(tmp_path / "whole.zarr"))


def test_swapped_axes_are_refused(tmp_path, capsys):
    store = tmp_path / "s.zarr"
    assert _sweep(capsys, store)[0] == 0
    before = _arrays(store)
    swapped = [SMALL[2], SMALL[3], SMALL[0], SMALL[1]]
    rc, out, err = _sweep(capsys, store, grid=swapped)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "holds a different sweep: axis order (K_S, freq) in the store, (freq, K_S) here" in err
    _assert_bitwise(before, _arrays(store))          # nothing touched


@pytest.mark.parametrize("extra, words", [
    (["--option", "stopper=contact"], "options.stopper 'reset' in the store, 'contact' here"),
    (["--option", "n_span=10"], "options.n_span 8 in the store, 10 here"),
    (["--joint", "JF3"], "fish.joint.K_S"),
    (["--amplitude", "30"], "gait.amplitude"),
    (["--experiment", "turn"], "experiment 'forward' in the store, 'turn' here"),
    (["--engine", "reference"], "engine 'fast' in the store, 'reference' here"),
])
def test_changed_option_is_refused(tmp_path, capsys, extra, words):
    store = tmp_path / "s.zarr"
    assert _sweep(capsys, store)[0] == 0
    rc, out, err = _sweep(capsys, store, *extra)
    assert rc == 2 and err.count("\n") == 1 and words in err, err


def test_changed_chunk_size_or_grid_is_refused(tmp_path, capsys):
    store = tmp_path / "s.zarr"
    assert _sweep(capsys, store)[0] == 0
    rc, _, err = _sweep(capsys, store, chunk="6")
    assert rc == 2 and "chunk_size 3 in the store, 6 here" in err
    rc, _, err = _sweep(capsys, store, grid=[SMALL[0], SMALL[1], "--grid", "freq=0.5,1.6,2.5"])
    assert rc == 2 and "grid freq: value 1 is 1.5 in the store, 1.6 here" in err


def _complete(capsys, store):
    assert _sweep(capsys, store)[0] == 0
    return _arrays(store)


def test_truncated_chunk_is_named_and_recomputed(tmp_path, capsys, counted):
    store = tmp_path / "s.zarr"
    before = _complete(capsys, store)
    f = store / "speed_m_s" / "c" / "1" / "0"
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    counted.clear()
    rc, out, err = _sweep(capsys, store)
    assert rc == 0, err
    line = next(s for s in err.splitlines() if "speed_m_s/c/1/0" in s)
    assert "chunk file speed_m_s/c/1/0" in line and "recomputing block (1, 0)" in line
    assert len(counted) == 1
    _assert_bitwise(before, _arrays(store))


def test_foreign_chunk_is_named_and_recomputed(tmp_path, capsys, counted):
    store, other = tmp_path / "s.zarr", tmp_path / "other.zarr"
    before = _complete(capsys, store)
    assert _sweep(capsys, other, "--amplitude", "30")[0] == 0    # same shape, other numbers
    shutil.copy(other / "efficiency" / "c" / "2" / "0", store / "efficiency" / "c" / "2" / "0")
    counted.clear()
    rc, out, err = _sweep(capsys, store)
    assert rc == 0, err
    assert ("chunk file efficiency/c/2/0 does not hold what was written (sha256 mismatch"
            in err and "recomputing block (2, 0)" in err)
    assert len(counted) == 1
    _assert_bitwise(before, _arrays(store))


def test_foreign_and_empty_done_markers_are_named_and_recomputed(tmp_path, capsys, counted):
    store, other = tmp_path / "s.zarr", tmp_path / "other.zarr"
    before = _complete(capsys, store)
    assert _sweep(capsys, other, "--amplitude", "30")[0] == 0
    shutil.copy(other / "done" / "block-0-0.json", store / "done" / "block-0-0.json")
    (store / "done" / "block-3-0.json").write_text("")
    counted.clear()
    rc, out, err = _sweep(capsys, store)
    assert rc == 0, err
    assert "done marker done/block-0-0.json belongs to another sweep" in err
    assert "done marker done/block-3-0.json is unreadable (empty)" in err
    assert len(counted) == 2
    _assert_bitwise(before, _arrays(store))


def test_empty_manifest_is_refused(tmp_path, capsys):
    store = tmp_path / "s.zarr"
    _complete(capsys, store)
    (store / "sweep.json").write_text("")
    rc, out, err = _sweep(capsys, store)
    assert rc == 2 and err.count("\n") == 1
    assert "manifest sweep.json is unreadable (it is empty)" in err
    (store / "sweep.json").write_text('{"format": "labriform')
    rc, out, err = _sweep(capsys, store)
    assert rc == 2 and "manifest sweep.json is unreadable (JSONDecodeError" in err


def test_missing_zarr_is_one_line(tmp_path, capsys, monkeypatch):
    import builtins
    real = builtins.__import__

    def no_zarr(name, *a, **kw):
        if name == "zarr" or name.startswith("zarr."):
            raise ImportError("No module named 'zarr'")
        return real(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_zarr)
    rc, out, err = _sweep(capsys, tmp_path / "s.zarr")
    assert rc == 2 and err == ("labriform: error: a store needs zarr: pip install "
                               "'labriform[store]'\n")


def test_store_is_readable_while_the_sweep_runs(tmp_path, monkeypatch):
    """Between blocks the store opens with xarray: finished blocks hold their numbers, the
    rest NaN with status pending."""
    grid = _grid(SMALL)
    seen = []

    def look(done, total):
        if 0 < done < total:
            with xr.open_zarr(tmp_path / "r.zarr") as ds:
                st = ds["status"].values
                seen.append((done, int((st != 1).sum()),
                             bool(np.isnan(ds["speed_m_s"].values[st == 1]).all())))

    so.sweep_to_store(grid, tmp_path / "r.zarr", chunk_size=3, progress=look)
    assert seen == [(3, 3, True), (6, 6, True), (9, 9, True)]


def test_interrupted_initialisation_starts_again(tmp_path, capsys):
    """A store whose manifest was never written (killed while initialising) but whose zarr
    attributes name this very sweep, with no block done, is initialised again."""
    store = tmp_path / "s.zarr"
    _complete(capsys, store)
    (store / "sweep.json").unlink()
    for p in (store / "done").iterdir():
        p.unlink()
    rc, out, err = _sweep(capsys, store)
    assert rc == 0, err
    assert json.loads(out)["status"]["pending"] == 0
