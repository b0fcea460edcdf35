"""The segmented flexible fin under ``flow = "relative"`` (DESIGN §3 item 12, §7 item 4): which
designs take the relative flow's own entry point (:func:`.flexfin.run_pair_rows`, compiled on
first use), and the straight run in still water that one chain marches with the body's surge.

Kept apart from :func:`.flexfin.run_rows` (the anchored flow's entry point, whose compile the
report waits for): the relative march cost 2.7 s of that compile (34.6 s against 37.3 s, two
alternating runs each, a 2-core machine; numba's code generation of a kernel grows with the
tree of kernels it calls).
"""

from __future__ import annotations

import numpy as np

from .chain import G_N
from .chainmarch import chain_setup, chain_state, relative_march
from .jit import kernel
from .layout import EXP_ANCHORED, EXP_TURN, FLOW_RELATIVE, O_EXPERIMENT, O_FLOW, P_UX, P_UY

__all__ = ["pair_needed", "relative_entry", "run_relative"]


@kernel(_nrt=False)
def pair_needed(prm, opts):
    """Whether a design needs both fins' chains with the body (:mod:`.chainpair`): the
    relative flow in a turn or a current, where the two fins' flows differ."""
    return opts[O_FLOW] == FLOW_RELATIVE and (opts[O_EXPERIMENT] == EXP_TURN
                                              or prm[P_UX] != 0.0 or prm[P_UY] != 0.0)


@kernel(_nrt=False)
def relative_entry(prm, opts):
    """Whether a design is :func:`.flexfin.run_pair_rows`'s: the relative flow, but for the
    anchored experiment in still water (the anchored flow's: a held body, the fins see nothing
    more). Its marches (:func:`.chainmarch.relative_march`, :func:`.chainpair.pair_march`)
    are kept out of :func:`.flexfin.run_rows` (module notes)."""
    return opts[O_FLOW] == FLOW_RELATIVE and (opts[O_EXPERIMENT] != EXP_ANCHORED
                                              or prm[P_UX] != 0.0 or prm[P_UY] != 0.0)


@kernel
def run_relative(prm, G, opts, out):
    """The forward run under ``flow = "relative"`` in still water (the mirrored pair): the fins
    see the body's surge, so the body is marched with the chain, stage by stage, through the
    whole protocol (no orbit of the fin alone exists; :func:`.chainmarch.relative_march`)."""
    for k in range(out.shape[0]):
        out[k] = np.nan
    N = int(G[G_N])
    ws, sysd, coefs = chain_setup(G, prm)
    q, qd, q1, qd1, Fst, mode, acc, track = chain_state(N)
    relative_march(G, prm, opts, ws, sysd, coefs, q, qd, q1, qd1, Fst, mode, acc, track, out)
