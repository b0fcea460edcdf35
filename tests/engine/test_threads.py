"""Batches on several threads (:mod:`labriform.engine.fast.threads`): every row is computed
exactly once, by its own rows, in blocks of at least ``min_block`` rows, whatever the chunk
and the thread count; progress after each chunk."""
import threading

import numba
import numpy as np
import pytest

from labriform.engine.fast.threads import run_rows_threaded


def _make_recorder():
    calls = []
    lock = threading.Lock()

    def fn(a, b, scale, out):
        with lock:
            calls.append((len(a), threading.get_ident()))
        out[:, 0] = scale * a + b
        out[:, 1] += 1.0                 # counts how often a row was written

    return fn, calls


@pytest.mark.parametrize("n, chunk, min_block", [(1, 1024, 4), (4, 1024, 4), (5, 1024, 4),
                                                 (103, 1024, 4), (103, 10, 4), (1000, 256, 1)])
def test_every_row_once_by_its_own_rows(n, chunk, min_block):
    rng = np.random.default_rng(n)
    a, b = rng.normal(size=n), rng.normal(size=n)
    out = np.zeros((n, 2))
    fn, calls = _make_recorder()
    seen = []
    run_rows_threaded(fn, (a, b), (3.0,), out, chunk=chunk, min_block=min_block,
                      progress=lambda d, t: seen.append((d, t)))
    np.testing.assert_array_equal(out[:, 0], 3.0 * a + b)
    np.testing.assert_array_equal(out[:, 1], 1.0)
    assert sum(k for k, _ in calls) == n
    assert seen == [(min(n, c + chunk), n) for c in range(0, n, chunk)]
    # blocks: none smaller than min_block but a chunk's last; a chunk above min_block is
    # spread over the threads
    n_chunks = -(-n // chunk)
    assert sum(k < min_block for k, _ in calls) <= n_chunks
    if numba.get_num_threads() > 1 and min(chunk, n) > min_block:
        assert len(calls) > n_chunks
    if n <= min_block:
        assert len(calls) == 1


def test_a_small_batch_stays_on_the_calling_thread():
    out = np.zeros((3, 2))
    fn, calls = _make_recorder()
    run_rows_threaded(fn, (np.ones(3), np.zeros(3)), (1.0,), out, chunk=1024, min_block=4)
    assert calls == [(3, threading.get_ident())]


def test_an_error_in_a_block_reaches_the_caller():
    def fn(a, out):
        if a[0] > 50:
            raise ValueError("bad block")
        out[:, 0] = a

    with pytest.raises(ValueError, match="bad block"):
        run_rows_threaded(fn, (np.arange(100.0),), (), np.zeros((100, 1)), chunk=1024,
                          min_block=4)
