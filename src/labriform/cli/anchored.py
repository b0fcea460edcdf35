"""``labriform anchored``: the anchored body of one design (:mod:`labriform.experiments`).

With a segmented fin (``--option fin_segments=N``, DESIGN §7 item 4) it also prints the tip's
largest bending deflection over the last cycle
(:attr:`labriform.experiments.AnchoredResult.max_tip_deflection_m`): from the run itself on the
reference path (a metric of its result), otherwise, while the fast engine does not report it,
from the reference path's quick setting, and says so.
"""

import sys

from .simulation import add_simulation_command


def _tip_line(args) -> None:
    """The tip-deflection line where the engine that answered did not report it."""
    from .. import designspace as dsp
    from .. import experiments as ex
    from ..engine.reference import QUICK
    from .common import design_from_args
    fish, gait, options = design_from_args(args, notes=[])   # its notes were printed
    if options.fin_segments == 0 or getattr(args, "json", False):
        return
    if args.engine == "reference" or "max_tip_deflection_m" in dsp.experiment("anchored").metrics:
        return   # printed with the metrics
    res = ex.anchored(fish, gait, options, keep_series=False, **QUICK)
    print(f"  {'max tip deflection':<24} {1000 * res.max_tip_deflection_m:>10.4g} mm "
          f"(reference path, {QUICK['method']} rtol {QUICK['rtol']:g})")
    sys.stdout.flush()


def register(subparsers) -> None:
    add_simulation_command(subparsers, "anchored")
    parser = subparsers.choices["anchored"]
    run = parser.get_default("func")

    def func(args, run=run):
        rc = run(args)
        if rc == 0:
            _tip_line(args)
        return rc

    parser.set_defaults(func=func)
