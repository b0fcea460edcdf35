"""Which fast driver answers a case: the rigid fin's kernels (:mod:`.table`) or the segmented
fin's (:mod:`.flexfin`, DESIGN §7 item 4). The package's :func:`supports` and
:func:`evaluate_points` are these (``labriform.engine.fast``); each driver keeps its own."""

from __future__ import annotations

from . import flexfin, table

__all__ = ["evaluate_points", "supports"]


def supports(fish, options, experiment: str) -> bool:
    """Whether the fast engine covers this case: the rigid fin's every planform, added mass and
    inertia (:func:`.table.supports`), and the segmented fin where :func:`.flexfin.supports`
    says so (every experiment, stopper and flow)."""
    if options.fin_segments > 0:
        return flexfin.supports(fish, options, experiment)
    return table.supports(fish, options, experiment)


def evaluate_points(cols, n: int, *, fish, gait, options, experiment: str, **kw):
    """The experiment's metrics of ``n`` designs on the driver of their fin
    (:func:`.table.evaluate_points`, :func:`.flexfin.evaluate_points`; the same contract)."""
    driver = flexfin if options.fin_segments > 0 else table
    return driver.evaluate_points(cols, n, fish=fish, gait=gait, options=options,
                                  experiment=experiment, **kw)
