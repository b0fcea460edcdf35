"""Batches of designs on several threads: a compiled batch entry point (``nogil``) run over
blocks of rows at once.

Each design's row of the outputs depends on its own input rows only, so the results do not
depend on the blocks, the chunks or the thread count. This replaces numba's ``prange``
entry points: those compile the whole engine a second time (~8 s per install for the rigid
fin's) and split a batch evenly between threads, so that a block of slow designs (a transient
replayed, a marched protocol) left the other thread idle; here each thread takes
:data:`BLOCKS_PER_THREAD` blocks of a chunk in turn.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

__all__ = ["BLOCKS_PER_THREAD", "run_rows_threaded"]

#: blocks of a chunk per thread
BLOCKS_PER_THREAD = 4


def run_rows_threaded(fn: Callable, rowed: Sequence[np.ndarray], shared: Sequence,
                      out: np.ndarray, *, chunk: int, min_block: int,
                      progress: Callable[[int, int], None] | None = None) -> None:
    """``fn(*(r[i:j] for r in rowed), *shared, out[i:j])`` over every row ``0 .. n``: chunk by
    chunk (``progress(done, n)`` after each), each chunk in blocks of at least ``min_block``
    rows on ``numba.get_num_threads()`` threads (on this thread alone for a chunk of at most
    ``min_block`` rows). ``rowed`` arrays must be C-contiguous (a block is a view)."""
    n = out.shape[0]
    chunk = max(1, int(chunk))
    threads = numba.get_num_threads() if n > min_block else 1
    pool = ThreadPoolExecutor(threads) if threads > 1 else None
    try:
        for a in range(0, n, chunk):
            b = min(n, a + chunk)
            if pool is None or b - a <= min_block:
                fn(*(r[a:b] for r in rowed), *shared, out[a:b])
            else:
                size = max(min_block, math.ceil((b - a) / (BLOCKS_PER_THREAD * threads)))
                jobs = [pool.submit(fn, *(r[i:min(b, i + size)] for r in rowed), *shared,
                                    out[i:min(b, i + size)]) for i in range(a, b, size)]
                for job in jobs:
                    job.result()
            if progress is not None:
                progress(b, n)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
