"""``labriform turn``: turning with one fin of one design (:mod:`labriform.experiments`)."""

from .simulation import add_simulation_command


def register(subparsers) -> None:
    add_simulation_command(subparsers, "turn")
