"""``labriform anchored``: the anchored body of one design (:mod:`labriform.experiments`).

With a segmented fin (``--option fin_segments=N``, DESIGN §7 item 4) it also prints the tip's
largest bending deflection over the last cycle (``max_tip_deflection_m``; the reference
path's :attr:`labriform.experiments.AnchoredResult.max_tip_deflection_m`, the fast engine's
segmented fin reports the same metric).
"""

from .simulation import add_simulation_command


def register(subparsers) -> None:
    add_simulation_command(subparsers, "anchored")
