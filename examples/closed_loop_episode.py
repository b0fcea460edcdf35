"""One closed-loop episode: the baseline controller on a labriform environment, its figure.

Runs ``labriform/Waypoint-v0`` (or Heading-v0 / Station-v0) from ``reset(seed=SEED)`` under
the baseline controller (``labriform.control.controllers.make_controller``: the PD heading
loop with one-fin turning, and the waypoint follower or station keeper on it), prints what the
episode achieved and saves its figure: the track in the tank with the waypoints, the heading
and its target, the fins' amplitudes over time (0: the fin rests). With ``--frame`` it also
saves the environment's own ``render()`` frame (an RGB array) at the episode's end. The same
as ``labriform control --task waypoint --seed 0 --plot track.png``, written out::

    python examples/closed_loop_episode.py [--task waypoint] [--seed 0] [--plot episode.png]
                                           [--frame frame.png]

Needs the control extra: ``pip install 'labriform[control]'``.
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import labriform.control.envs  # noqa: F401  (registers labriform/Heading-v0, ...)
from labriform.control.controllers import make_controller
from labriform.control.evaluate import run_episode


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", choices=("waypoint", "heading", "station"), default="waypoint")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", default="closed_loop_episode.png", help="the episode's figure")
    ap.add_argument("--frame", help="also save the environment's render() frame here")
    args = ap.parse_args(argv)

    env = gym.make(f"labriform/{args.task.capitalize()}-v0", render_mode="rgb_array")
    controller = make_controller(env)          # obs -> action in [-1, 1]^4
    episode = run_episode(env, controller, seed=args.seed)
    s = episode.summary()
    print(f"{args.task}, seed {args.seed}: success {s['success']} at {s['time_s']:.1f} s of "
          f"simulated time, path {s['path_length_m']:.2f} m, servo work {s['energy_j']:.3f} J")
    if args.task == "waypoint":
        print(f"waypoints reached: {s['waypoints_reached']} of {s['waypoints_total']}")
    fig = episode.plot()
    fig.savefig(args.plot, dpi=120)
    print(f"figure written to {args.plot}")
    if args.frame:
        import matplotlib.image as mpimg
        mpimg.imsave(args.frame, env.render())
        print(f"render() frame written to {args.frame}")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
