"""labriform: simulator and design tool for pectoral-fin robotic fish with feathering joints.

The model of Behbahani & Tan 2016 (Bioinspir. Biomim. 11 036009), with the readings of its gaps
documented in DESIGN.md. The few names most users need are re-exported here, imported on first
use (PEP 562), so that ``import labriform.cli`` stays light and the command line can guard its
own imports (Ctrl-C during start-up: one line, exit 130).
"""

from ._version import __version__

#: re-exported name -> the module that defines it
_EXPORTS = {
    **{n: "params" for n in ("Body", "FeatheringJoint", "Fin", "Fish", "Fluid", "Gait",
                             "ModelOptions", "ParameterError", "RigidJoint", "joint_preset",
                             "paper_fish")},
    **{n: "experiments" for n in ("anchored", "forward", "turn")},
    **{n: "sweep" for n in ("evaluate", "evaluate_points")},
    "load_measurements": "measurements",
}

__all__ = ["__version__", "Body", "FeatheringJoint", "Fin", "Fish", "Fluid", "Gait",
           "ModelOptions", "ParameterError", "RigidJoint", "joint_preset", "paper_fish",
           "forward", "turn", "anchored", "evaluate", "evaluate_points", "load_measurements"]


def __getattr__(name: str):
    import importlib
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    try:
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as e:
        if e.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
