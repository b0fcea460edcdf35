"""Closed-loop control (DESIGN §7.6): a stepped simulation of any number of fish and, behind
the ``control`` extra, Gymnasium environments and baseline controllers."""

from .commands import Commands
from .replay import Command, Trajectory, replay
from .sim import ENGINES, Simulation, StepInfo

__all__ = ["Simulation", "Commands", "StepInfo", "ENGINES", "replay", "Command", "Trajectory"]
