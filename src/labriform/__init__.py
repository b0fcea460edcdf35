"""labriform: simulator and design tool for pectoral-fin robotic fish with feathering joints.

The model of Behbahani & Tan 2016 (Bioinspir. Biomim. 11 036009), with the readings of its gaps
documented in DESIGN.md. The few names most users need are re-exported here.
"""

from ._version import __version__
from .params import (Body, FeatheringJoint, Fin, Fish, Fluid, Gait, ModelOptions,  # noqa: E402
                     ParameterError, RigidJoint, joint_preset, paper_fish)
from .experiments import anchored, forward, turn  # noqa: E402
from .sweep import evaluate, evaluate_points  # noqa: E402
from .measurements import load_measurements  # noqa: E402

__all__ = ["__version__", "Body", "FeatheringJoint", "Fin", "Fish", "Fluid", "Gait",
           "ModelOptions", "ParameterError", "RigidJoint", "joint_preset", "paper_fish",
           "forward", "turn", "anchored", "evaluate", "evaluate_points", "load_measurements"]
