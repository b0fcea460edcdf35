"""``labriform swim``: forward swimming of one design (:mod:`labriform.experiments`)."""

from .common import add_simulation_command


def register(subparsers) -> None:
    add_simulation_command(subparsers, "swim")
