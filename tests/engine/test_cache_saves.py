"""numba's cache saves are serialised (:func:`labriform.engine.fast.jit._serialise_cache_saves`):
overloads of one function saved at the same moment (two compiles side by side) each keep
their own data. Without the lock this test loses most of them (measured: 119 of 160)."""
import threading

from numba.core import caching

import labriform.engine.fast.jit  # noqa: F401  (installs the lock)


def test_simultaneous_saves_of_one_function_keep_every_overload(tmp_path):
    assert getattr(caching.IndexDataCacheFile.save, "labriform_locked", False)
    n = 8
    for trial in range(5):
        f = caching.IndexDataCacheFile(str(tmp_path), f"fn{trial}", "stamp")
        barrier = threading.Barrier(n)

        def save(i, f=f, barrier=barrier):
            barrier.wait()
            f.save(("sig", i), ("code", i, b"x" * 100_000))

        threads = [threading.Thread(target=save, args=(i,)) for i in range(n)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for i in range(n):
            got = f.load(("sig", i))
            assert got is not None and got[1] == i, (trial, i)
