"""The stepped simulation on the fast engine: state arrays and one kernel call per advance.

The kernel and its state layout are :mod:`labriform.engine.fast.stepping`; this module owns
the arrays (allocated once per :class:`~labriform.control.Simulation`) and reads the state out
in SI. The parameter row is ``engine.fast.table.design_table``'s (all its body, fin, joint and
fluid columns; the gait columns are not used: each fin follows its servo schedule).
"""

from __future__ import annotations

import numpy as np

from ..engine.fast import layout as K
from ..engine.fast import stepping as S
from ..engine.fast.etd import EXPM_SCRATCH, N_COEF
from ..engine.fast.loads import N_SERVO, T_SERVO, quad_nodes
from ..engine.fast.table import STEP_SETTINGS, _leggauss, design_table
from ..joint import AT_LIMIT, AT_STOP, FREE
from ..params import Fish, Gait, ModelOptions

__all__ = ["FastBackend"]


class FastBackend:
    """State of ``n`` fish for :func:`labriform.engine.fast.stepping.advance_batch`."""

    def __init__(self, fish: Fish, options: ModelOptions, n: int):
        P, opts = design_table({}, 1, fish=fish, gait=Gait(), options=options,
                               experiment="forward")
        self.prm = np.ascontiguousarray(P[0])
        self.opts = opts
        xs, ws = _leggauss(int(opts[K.O_NSPAN]))
        xc, wc = _leggauss(int(opts[K.O_NCHORD]))
        self.Q = quad_nodes(self.prm, xs, ws, xc, wc)
        lim = options.servo_rate_limit
        self.limit = 0.0 if lim is None else float(lim)
        self.steps = np.array([STEP_SETTINGS["n_power"], STEP_SETTINGS["n_recovery"],
                               STEP_SETTINGS["max_step"]], dtype=float)
        self.n = n
        self.fy = np.zeros((n, 2, 2))
        self.modes = np.full((n, 2), AT_STOP, dtype=np.int64)
        self.Y = np.zeros((n, K.N_BODY))
        self.t = np.zeros(n)
        self.fresh = np.ones(n, dtype=np.int64)
        self.nreset = np.zeros((n, 2))
        self.obs = np.zeros((n, S.N_OBS))
        # scratch, one slice per fish (engine.fast.step.new_work's parts; tmp + the servo block)
        self.W = (np.zeros((n, 2, 2)), np.zeros((n, 1, K.N_BODY)), np.zeros((n, 4, K.N_CH)),
                  np.zeros((n, 4, 2)), np.zeros((n, 1, T_SERVO + 2 * N_SERVO)),
                  np.zeros((n, 4, K.N_BODY)), np.zeros((n, 1, N_COEF)),
                  np.zeros((n,) + EXPM_SCRATCH))
        self.coef = np.zeros((n, N_COEF))
        self.lastH = np.zeros(n)

    def reset(self, idx: np.ndarray, pose: np.ndarray) -> None:
        self.fy[idx] = 0.0
        self.modes[idx] = AT_STOP
        self.Y[idx] = 0.0
        self.Y[idx, K.B_X] = pose[:, 0]
        self.Y[idx, K.B_Y] = pose[:, 1]
        self.Y[idx, K.B_PSI] = pose[:, 2]
        self.t[idx] = 0.0
        self.fresh[idx] = 1
        self.nreset[idx] = 0.0
        self.obs[idx] = 0.0
        self.obs[idx, S.O_G:S.O_G + 2] = 0.5 * np.pi

    def advance(self, sv: np.ndarray, duration: float) -> None:
        S.advance_batch(self.prm, self.opts, self.Q, float(duration), self.limit, self.steps,
                        sv, self.fy, self.modes, self.Y, self.t, self.fresh, self.nreset,
                        self.obs, *self.W, self.coef, self.lastH)

    # state, SI copies
    def time(self) -> np.ndarray:
        return self.t.copy()

    def pose(self) -> np.ndarray:
        return self.Y[:, [K.B_X, K.B_Y, K.B_PSI]].copy()

    def velocity(self) -> np.ndarray:
        return self.obs[:, S.O_VX:S.O_OM + 1].copy()

    def gamma(self) -> tuple[np.ndarray, np.ndarray]:
        return self.obs[:, S.O_G:S.O_G + 2].copy(), self.obs[:, S.O_GD:S.O_GD + 2].copy()

    def feathering(self) -> np.ndarray:
        lam = np.where(self.modes == FREE, self.fy[:, :, 0], 0.0)
        return np.where(self.modes == AT_LIMIT, self.prm[K.P_LMAX], lam)

    def servo_work(self) -> np.ndarray:
        return self.Y[:, [K.B_WORK, K.B_THRUST]].copy()

    def resets(self) -> np.ndarray:
        return self.nreset.copy()
