"""Closed-loop control (DESIGN §7.6): a stepped simulation of any number of fish and, behind
the ``control`` extra, Gymnasium environments and baseline controllers.

The core (numpy only, no gymnasium)::

    from labriform.control import Simulation
    sim = Simulation(n=256)                      # the paper's fish and model; engine="fast"
    sim.command(frequency=[[2.0, 1.0]], amplitude=0.44)   # per fin (left, right): Hz, rad
    info = sim.advance()                         # one control period (0.5 s) for all fish
    sim.pose, sim.velocity, sim.gamma, sim.feathering, sim.servo_work, info.lengthened

Commands take effect at each fin's next stroke reversal, the servo never jumps, a resting fin
told to beat starts as at t = 0 (:mod:`labriform.servo`); ``engine="reference"`` runs the same
fish on the reference path (:mod:`.reference`), and :func:`replay` runs a command timeline on
either. Modules: :mod:`.sim` (:class:`Simulation`, :class:`StepInfo`), :mod:`.commands`
(validation), :mod:`.fast` (the batched kernel's arrays,
:mod:`labriform.engine.fast.stepping`), :mod:`.reference`, :mod:`.replay`.
"""

from .commands import Commands
from .replay import Command, Trajectory, replay
from .sim import ENGINES, Simulation, StepInfo

__all__ = ["Simulation", "Commands", "StepInfo", "ENGINES", "replay", "Command", "Trajectory"]
