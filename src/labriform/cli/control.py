"""``labriform control``: one episode of a closed-loop task under a baseline controller.

Example (the README's trajectory figure)::

    labriform control --task waypoint --controller pd --seed 0 --plot track.png --json

Runs ``labriform/<Task>-v0`` (:mod:`labriform.control.envs`) for one episode from
``reset(seed=SEED)`` and prints what it achieved: task, success, time_s, waypoints_reached,
waypoints_total, path_length_m, energy_j (the servos' work on both fins over the episode).
Needs the control extra (``pip install 'labriform[control]'``: gymnasium). No physics here.
"""

from __future__ import annotations

import json

__all__ = ["register", "run"]

TASK_CHOICES = ("waypoint", "heading", "station")
CONTROLLER_CHOICES = ("pd", "rest")


def register(subparsers) -> None:
    """Add the ``control`` subcommand to the ``labriform`` parser."""
    desc = ("run one closed-loop episode (labriform/Waypoint-v0, Heading-v0, Station-v0) under "
            "a baseline controller and report what it achieved (needs the control extra: pip "
            "install 'labriform[control]')")
    p = subparsers.add_parser("control", help=desc, description=desc)
    p.add_argument("--task", choices=TASK_CHOICES, default="waypoint",
                   help="waypoint (default): four waypoints in a 2 m x 1 m tank within 600 s; "
                        "heading: track a heading that steps every 60 s; station: hold a "
                        "station against a 1 cm/s current")
    p.add_argument("--controller", choices=CONTROLLER_CHOICES, default="pd",
                   help="pd (default): the baseline PD heading loop (one-fin turning) and the "
                        "task's follower on it; rest: both fins rest (a yardstick)")
    p.add_argument("--seed", type=int, default=0,
                   help="reset seed (default 0): draws the start and the targets")
    p.add_argument("--plot", metavar="FILE.png",
                   help="save the episode's figure (track in the tank, heading, commands)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..params import ParameterError
    from .common import PLOT_SUFFIXES, check_output_path, jsonable
    if args.seed < 0:
        raise ParameterError(f"--seed {args.seed} is invalid: must be an integer >= 0")
    if args.plot is not None:
        check_output_path(args.plot, flag="--plot", suffixes=PLOT_SUFFIXES)
    try:
        import gymnasium  # noqa: F401  (the optional extra)
    except ImportError as e:
        raise ParameterError(f"labriform control needs gymnasium ({e}): pip install "
                             "'labriform[control]'") from None
    from ..control.controllers import make_controller
    from ..control.evaluate import make_env, run_episode
    from ..engine.fast.warm import ensure_compiled
    from .simulation import _announce_compile
    # a fresh install compiles the stepping kernels once (~40 s): say so, with progress
    stop = _announce_compile()
    try:
        ensure_compiled("stepping")
    finally:
        stop()
    env = make_env(args.task)
    if args.controller == "pd":
        controller = make_controller(env)
    else:
        import numpy as np

        def controller(obs):
            return -np.ones(4, dtype=np.float32)
    episode = run_episode(env, controller, seed=args.seed)
    env.close()
    summary = episode.summary()
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
    else:
        _print(summary, args)
    if args.plot:
        episode.plot().savefig(args.plot, dpi=120)
        import sys
        print(f"figure written to {args.plot}", file=sys.stderr)
    return 0


def _print(s: dict, args) -> None:
    if s["left_tank"]:
        status = "left the tank"
    elif s["task"] == "waypoint":
        status = "success" if s["success"] else "time out"
    else:   # heading, station: no success state, the episode runs its time
        status = "episode over"
    print(f"labriform control: {s['task']}, controller {args.controller}, seed {args.seed}: "
          f"{status} at {s['time_s']:.1f} s")
    if s["task"] == "waypoint":
        print(f"  waypoints reached   {s['waypoints_reached']} of {s['waypoints_total']}")
    if "mean_abs_heading_error_deg" in s:
        print(f"  mean |heading error| {s['mean_abs_heading_error_deg']:.1f} deg")
    if "max_distance_m" in s:
        print(f"  distance to station  max {100 * s['max_distance_m']:.1f} cm, 95th percentile "
              f"over the second half {100 * s['distance_p95_second_half_m']:.1f} cm")
    print(f"  path length         {s['path_length_m']:.3f} m")
    print(f"  servo work (fins)   {s['energy_j']:.3f} J")
