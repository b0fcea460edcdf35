"""Fast batched engine (numba). Placeholder until the kernel lands: supports() is False, so
:func:`labriform.sweep.evaluate_points` falls back to the reference path."""


def supports(fish, options, experiment) -> bool:
    return False


def evaluate_points(cols, n, *, fish, gait, options, experiment, progress=None):
    raise NotImplementedError
