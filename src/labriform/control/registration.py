"""Registers the environments' ids with Gymnasium (idempotent; imported by :mod:`.envs`).

Each id has the single environment as ``entry_point`` and the native batched vector
environment as ``vector_entry_point`` (``gymnasium.make_vec(id, num_envs=N)`` returns it);
``max_episode_steps`` is the task's episode time over the 0.5-s control period (the
environments also truncate there themselves, so both ways of making them agree).
"""

from __future__ import annotations

__all__ = ["ENV_IDS", "register_envs"]

#: id -> (task name, class name suffix, max episode steps)
ENV_IDS = {
    "labriform/Heading-v0": ("Heading", 600),
    "labriform/Waypoint-v0": ("Waypoint", 1200),
    "labriform/Station-v0": ("Station", 600),
}


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` not registered yet."""
    import gymnasium
    for env_id, (name, steps) in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=f"labriform.control.envs:{name}Env",
                           vector_entry_point=f"labriform.control.vector:{name}VectorEnv",
                           max_episode_steps=steps)
