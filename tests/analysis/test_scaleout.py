"""Sweeps into a Zarr store: blocks, resume without recomputing, the same numbers in memory, on
Dask, and while the sweep runs; block shapes and identity differences."""
import numpy as np
import pytest
import xarray as xr

import labriform as lf
from labriform import designspace as dsp
from labriform.params import ParameterError

pytest.importorskip("zarr")
from labriform import scaleout as so  # noqa: E402
from labriform.scaleout import StoreError, block_shape, sweep_to_store  # noqa: E402

GRID = {"K_S": np.geomspace(1e-5, 1e-3, 6), "freq": [0.8, 1.6, 3.0]}
OPTS = lf.ModelOptions(servo_rate_limit=np.radians(200))   # 3 Hz is infeasible: NaN + status


class Stop(Exception):
    pass


def _same(a, b):
    assert list(a.data_vars) == list(b.data_vars)
    for k in b.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values)
    np.testing.assert_array_equal(a["status"].values, b["status"].values)
    assert a["status"].dtype == np.int8


def test_block_shape():
    assert block_shape((100, 100), 2000) == (20, 100)
    assert block_shape((100, 200), 50) == (1, 50)
    assert block_shape((3, 4, 5), 1000) == (3, 4, 5)
    assert block_shape((10, 10), (4, 20)) == (4, 10)
    for bad in (0, -1, (2,), (0, 2), "x", 2.5):
        with pytest.raises(ParameterError, match="chunk_size"):
            block_shape((10, 10), bad)


def test_store_matches_memory_and_resumes_without_recomputing(tmp_path, monkeypatch):
    calls = []
    real = so._evaluate_block

    def counting(cols, *a, **kw):
        calls.append(len(cols["freq"]))
        return real(cols, *a, **kw)

    monkeypatch.setattr(so, "_evaluate_block", counting)

    def stop_after_two_blocks(done, total):
        if done >= 6:
            raise Stop

    kw = dict(options=OPTS, chunk_size=3)          # blocks of 1 x 3: 6 blocks
    with pytest.raises(Stop):
        sweep_to_store(GRID, tmp_path / "s.zarr", progress=stop_after_two_blocks, **kw)
    assert len(calls) == 2
    # readable meanwhile: 2 blocks done, the rest NaN and pending
    part = xr.open_zarr(tmp_path / "s.zarr")
    st = part["status"].values
    assert (st[2:] == dsp.STATUS_CODES["pending"]).all() and (st[:2] != 1).all()
    assert np.isnan(part["speed_m_s"].values[2:]).all()
    calls.clear()
    lines = []
    ds = sweep_to_store(GRID, tmp_path / "s.zarr", report=lines.append, **kw)
    assert calls == [3] * 4                        # only the 4 missing blocks
    assert any("resuming, 2 of 6 blocks" in s for s in lines)
    ref = lf.evaluate(GRID, options=OPTS)
    _same(ds, ref)
    assert ds.speed_m_s.dims == ("K_S", "freq")
    assert (ds.status.values[:, 2] == dsp.STATUS_CODES["infeasible_servo"]).all()
    assert ds.attrs["labriform_sweep_hash"] == so.identity_hash(
        so.sweep_identity({k: np.asarray(v, float) for k, v in GRID.items()}, lf.paper_fish(),
                          lf.Gait(), OPTS, "forward", "fast", (1, 3), 3))


def test_in_process_progress_and_n_d_blocks(tmp_path):
    grid = {"K_S": [1e-4, 2e-4, 3e-4], "freq": [0.8, 1.2], "pr": [1.0, 1.5]}
    seen = []
    ds = sweep_to_store(grid, tmp_path / "b.zarr", chunk_size=(2, 1, 2),
                        progress=lambda d, n: seen.append((d, n)))
    assert seen[0] == (0, 12) and seen[-1] == (12, 12)
    assert sorted(p.name for p in (tmp_path / "b.zarr" / "done").iterdir()) == [
        f"block-{i}-{j}-0.json" for i in range(2) for j in range(2)]
    _same(ds, lf.evaluate(grid))


def test_store_refuses_a_different_sweep(tmp_path):
    sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr")
    with pytest.raises(StoreError, match=r"different sweep: grid freq: \[1.0\] in the store, "
                                         r"\[2.0\] here"):
        sweep_to_store({"freq": [2.0]}, tmp_path / "s.zarr")
    with pytest.raises(StoreError, match="experiment 'forward' in the store, 'anchored' here"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr", experiment="anchored")
    with pytest.raises(StoreError, match="engine 'fast' in the store, 'reference' here"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr", engine="reference")
    with pytest.raises(StoreError, match="fish.joint.K_S"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr", fish=lf.paper_fish("JF2"))
    with pytest.raises(StoreError, match="gait.amplitude"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr", gait=lf.Gait.from_deg(1, 30, 1))


def test_identity_records_version_and_names_it(tmp_path, monkeypatch):
    sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr")
    monkeypatch.setattr(so.identity, "__version__", "9.9.9")  # the version the identity records
    with pytest.raises(StoreError, match="labriform_version '.*' in the store, '9.9.9' here"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "s.zarr")


def test_not_a_store_is_refused(tmp_path):
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "notes.txt").write_text("mine")
    with pytest.raises(StoreError, match="not a labriform sweep store"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "d")
    assert (tmp_path / "d" / "notes.txt").read_text() == "mine"
    (tmp_path / "f").write_text("x")
    with pytest.raises(StoreError, match="is a file"):
        sweep_to_store({"freq": [1.0]}, tmp_path / "f")


def test_dask_cluster_gives_the_same_numbers(tmp_path):
    distributed = pytest.importorskip("distributed")
    grid = {"freq": [0.8, 1.6, 3.0], "K_S": [1e-4, 3e-4]}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ds = sweep_to_store(grid, tmp_path / "d.zarr", scheduler=client, options=OPTS,
                            chunk_size=2)
        # and by address, resuming a store that an in-process run left half done
        def stop(done, total):
            if done >= 2:
                raise Stop
        with pytest.raises(Stop):
            sweep_to_store(grid, tmp_path / "e.zarr", options=OPTS, chunk_size=2, progress=stop)
        e = sweep_to_store(grid, tmp_path / "e.zarr", scheduler=cluster.scheduler_address,
                           options=OPTS, chunk_size=2)
    ref = lf.evaluate(grid, options=OPTS)
    _same(ds, ref)
    _same(e, ref)
