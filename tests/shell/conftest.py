import pytest


@pytest.fixture(autouse=True, scope="session")
def _fast_engine_compiled():
    """The command-line tests run with the fast engine's kernels compiled, so that a command's
    default engine is the fast one whatever ran before (on a fresh install the default answers
    from the reference path's quick setting until they are: tests/engine/test_reference_quick
    covers that path)."""
    from labriform.engine.fast import warm
    warm.ensure_compiled("serial")
