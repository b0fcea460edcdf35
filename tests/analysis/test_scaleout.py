"""Chunked sweeps resume after an interruption without losing finished points; Dask gives the
same numbers as in-process."""
import numpy as np
import pytest

import labriform as lf
from labriform.params import ParameterError
from labriform.scaleout import sweep_to_store

GRID = {"freq": [0.8, 1.2, 1.6], "K_S": [1e-4, 2e-4]}
KW = dict(experiment="anchored", engine="reference", chunk_size=2)


class Stop(Exception):
    pass


def test_interrupted_sweep_resumes_without_recomputing(tmp_path, monkeypatch):
    import labriform.scaleout as so
    calls = []
    real = so._evaluate_chunk

    def counting(cols, *a):
        calls.append(len(cols["freq"]))
        return real(cols, *a)

    monkeypatch.setattr(so, "_evaluate_chunk", counting)

    def stop_after_two(done, total):
        if done >= 4:
            raise Stop

    with pytest.raises(Stop):
        sweep_to_store(GRID, tmp_path / "s", progress=stop_after_two, **KW)
    assert sorted(p.name for p in (tmp_path / "s").glob("chunk-*.nc")) == ["chunk-00000.nc", "chunk-00001.nc"]
    calls.clear()
    ds = sweep_to_store(GRID, tmp_path / "s", **KW)
    assert calls == [2]  # only the missing chunk was computed
    ref = lf.evaluate(GRID, experiment="anchored", engine="reference")
    for k in ref.data_vars:
        np.testing.assert_array_equal(ds[k].values, ref[k].values)
    assert ds.max_feathering_deg.dims == ("freq", "K_S")


def test_store_refuses_a_different_sweep(tmp_path):
    sweep_to_store({"freq": [1.0]}, tmp_path / "s", **KW)
    with pytest.raises(ParameterError, match="different sweep"):
        sweep_to_store({"freq": [2.0]}, tmp_path / "s", **KW)


def test_dask_cluster_gives_the_same_numbers(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ds = sweep_to_store({"freq": [0.8, 1.6]}, tmp_path / "d", scheduler=client,
                            experiment="anchored", engine="reference", chunk_size=1)
    ref = lf.evaluate({"freq": [0.8, 1.6]}, experiment="anchored", engine="reference")
    for k in ref.data_vars:
        np.testing.assert_array_equal(ds[k].values, ref[k].values)


def test_cli_sweep_store_resumes_and_matches(tmp_path, capsys):
    import json

    from labriform.cli import main
    args = ["sweep", "--grid", "freq=0.8,1.6", "--grid", "K_S=1e-4,3e-4", "--json",
            "--store", str(tmp_path / "st"), "--chunk-size", "3", "--out", str(tmp_path / "a.nc")]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert len(list((tmp_path / "st").glob("chunk-*.nc"))) == 2
    (tmp_path / "st" / "chunk-00001.nc").unlink()  # as if interrupted before the last chunk
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["metrics"] == first["metrics"]
    assert main(["sweep", "--grid", "freq=1", "--scheduler", "tcp://x:1"]) == 2
    assert "--scheduler needs --store" in capsys.readouterr().err
