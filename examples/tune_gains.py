"""Tune the waypoint follower's gains with a batch of candidates in ONE vector environment.

Every candidate (kp, kd) of a grid runs on the same tuning seeds, all side by side: with G
candidates and S seeds the native vector environment holds G x S fish and each step advances
them all in one call of the batched kernel. The controllers take their gains as arrays, one per
fish (``HeadingPD(kp=array, kd=array)``), so the whole batch is one controller too. A
candidate's score is its mean time to reach all four waypoints of ``labriform/Waypoint-v0``,
an unfinished episode counting 600 s plus 150 s per waypoint missed. Tune on seeds other than
the ones you report (the README's figures use seeds 0..19; this example tunes on 100..)::

    python examples/tune_gains.py [--seeds 8] [--first-seed 100] [--kp 1,2,4] [--kd 1,5,10]

Needs the control extra: ``pip install 'labriform[control]'``.
"""

from __future__ import annotations

import argparse
import itertools
import time

import gymnasium as gym
import numpy as np

import labriform.control.envs  # noqa: F401  (registers the ids)
from labriform.control.controllers import HeadingPD, WaypointFollower

MISS_PENALTY_S = 150.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8, help="tuning seeds per candidate")
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--kp", default="1,2,4", help="candidate kp [1/rad], comma-separated")
    ap.add_argument("--kd", default="1,5,10", help="candidate kd [s/rad], comma-separated")
    ap.add_argument("--max-steps", type=int, default=None,
                    help="cut episodes short (default: the 1200 steps of 600 s)")
    args = ap.parse_args(argv)
    grid = list(itertools.product([float(v) for v in args.kp.split(",")],
                                  [float(v) for v in args.kd.split(",")]))
    G, S = len(grid), args.seeds
    seeds = [args.first_seed + i for i in range(S)]
    kw = {} if args.max_steps is None else {"max_episode_steps": args.max_steps}
    envs = gym.make_vec("labriform/Waypoint-v0", num_envs=G * S,
                        vectorization_mode="vector_entry_point", **kw)
    names = envs.unwrapped.obs_names
    kp = np.repeat([g[0] for g in grid], S)    # fish g*S .. g*S+S-1 try candidate g
    kd = np.repeat([g[1] for g in grid], S)
    controller = WaypointFollower(heading=HeadingPD(kp=kp, kd=kd, obs_names=names),
                                  obs_names=names)
    obs, info = envs.reset(seed=seeds * G)     # the same seeds for every candidate
    done = np.zeros(G * S, dtype=bool)
    t_end = np.zeros(G * S)
    reached = np.zeros(G * S, dtype=int)
    t0 = time.perf_counter()
    while not done.all():
        obs, _, terminated, truncated, info = envs.step(controller(obs))
        live = ~done                            # record each fish's first episode only
        t_end[live] = info["t"][live]
        reached[live] = info["waypoints_reached"][live]
        done |= terminated | truncated
    wall = time.perf_counter() - t0
    envs.close()
    success = reached == 4
    score = np.where(success, t_end, 600.0 + MISS_PENALTY_S * (4 - reached))
    print(f"{G} candidates x {S} seeds = {G * S} fish in one vector environment: "
          f"{wall:.1f} s of wall time")
    print(f"{'kp':>5} {'kd':>5} {'success':>8} {'mean score [s]':>15}")
    scores = score.reshape(G, S).mean(axis=1)
    for g, (p, d) in enumerate(grid):
        print(f"{p:>5g} {d:>5g} {success.reshape(G, S)[g].sum():>5}/{S:<2} {scores[g]:>15.1f}")
    best = int(np.argmin(scores))
    print(f"best: kp = {grid[best][0]:g}, kd = {grid[best][1]:g} (mean score "
          f"{scores[best]:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
