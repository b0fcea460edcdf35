"""Entry points of the compiled engine: one design, a batch.

One design is one row of a parameter table (:data:`.layout.PARAM_NAMES`); a batch is evaluated
by :func:`run_serial`, a loop over designs with no work shared between designs, so a design's
result is bitwise the same whatever batch or chunk it is part of. It releases the GIL
(``nogil``): :func:`.table.run_table` runs blocks of a batch on several threads at once. (A
``prange`` entry point did the same and cost a second compile of the whole engine, ~8 s per
install, for no speed.)
"""

from __future__ import annotations

import numpy as np

from .etd import EXPM_SCRATCH, N_COEF, etd_coefficients
from .jit import kernel
from .coupled import relative_forward
from .layout import (EXP_ANCHORED, EXP_FORWARD, EXP_TURN, FLOW_ANCHORED, METHOD_AUTO,
                     METHOD_INTEGRATE,
                     N_OUT,
                     O_EXPERIMENT, O_FLOW, O_METHOD, O_ORBIT_MAXCYC, O_STOPPER, P_IP, P_KD, P_KS, P_NP, P_NR,
                     P_LIFT, P_OK, P_TP, P_TR, P_UX, P_UY, PATH_INVALID, R_PATH,
                     STOPPER_RESET)
from .loads import quad_nodes_fin
from .march import march
from .orbit import contact_orbit
from .periodic import anchored_periodic, forward_periodic
from .turning import turn_periodic

__all__ = ["run_design", "run_serial"]


@kernel
def run_design(prm, opts, xs, ws, xc, wc, out):
    """Evaluate one design (a parameter row) into ``out`` (:data:`OUT_NAMES`)."""
    for k in range(N_OUT):
        out[k] = np.nan
    if prm[P_OK] != 1.0:
        out[R_PATH] = PATH_INVALID
        return
    Q = quad_nodes_fin(prm, xs, ws, xc, wc)
    a21 = -prm[P_KS] / prm[P_IP]
    a22 = -prm[P_KD] / prm[P_IP]
    coef_p = np.zeros(N_COEF)
    coef_r = np.zeros(N_COEF)
    scratch = np.zeros(EXPM_SCRATCH)
    etd_coefficients(a21, a22, 0.5 * prm[P_TP] / (int(prm[P_NP]) // 2), coef_p, scratch)
    etd_coefficients(a21, a22, prm[P_TR] / int(prm[P_NR]), coef_r, scratch)
    exp = opts[O_EXPERIMENT]
    # the shortcuts' body replays assume still water (straight-line symmetry from rest: a
    # current across the heading drives sway and a transient of its own; a held body under the
    # relative flow sees it) and the turning replay writes the paper's lift: with an ambient
    # current, or the crossflow lift in a turn, the design is marched (exact, slower)
    # (routing per design: the columns current_x, current_y, lift_crossflow of .layout)
    current = prm[P_UX] != 0.0 or prm[P_UY] != 0.0
    if exp == EXP_ANCHORED and opts[O_FLOW] == FLOW_ANCHORED:
        current = False      # a held body with blind fins: the current changes nothing at all
    shortcut = (opts[O_METHOD] != METHOD_INTEGRATE and not current
                and not (exp == EXP_TURN and prm[P_LIFT] != 0.0))
    periodic = (shortcut and opts[O_STOPPER] == STOPPER_RESET
                and (opts[O_FLOW] == FLOW_ANCHORED or exp == EXP_ANCHORED))
    if not periodic:
        # contact stopper, anchored flow: the fin's own periodic orbit where a march from rest
        # reaches one of the fin-beat period in time (.orbit), the whole protocol where not
        if (shortcut and opts[O_FLOW] == FLOW_ANCHORED
                and exp != EXP_ANCHORED
                and contact_orbit(prm, opts, Q, coef_p, coef_r, out, opts[O_ORBIT_MAXCYC])):
            return
        # relative flow, reset stopper, forward, still water: the body's one-dimensional
        # section map (.coupled), where its interpolants are believed; the march where not
        if (shortcut and opts[O_METHOD] == METHOD_AUTO and exp == EXP_FORWARD
                and opts[O_STOPPER] == STOPPER_RESET
                and relative_forward(prm, opts, Q, coef_p, coef_r, out)):
            return
        march(prm, opts, Q, coef_p, coef_r, out)
    elif exp == EXP_FORWARD:
        forward_periodic(prm, opts, Q, coef_p, coef_r, out)
    elif exp == EXP_TURN:
        turn_periodic(prm, opts, Q, coef_p, coef_r, out)
    else:
        anchored_periodic(prm, opts, Q, coef_p, coef_r, out)


@kernel(nogil=True)
def run_serial(params, opts, xs, ws, xc, wc, out):
    """Evaluate every design (row of ``params``) into the rows of ``out``, on the calling
    thread, without the GIL."""
    for d in range(params.shape[0]):
        run_design(params[d], opts, xs, ws, xc, wc, out[d])
