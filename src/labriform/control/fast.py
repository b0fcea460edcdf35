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
from ..engine.fast.loads import quad_nodes_fin
from ..engine.fast.table import STEP_SETTINGS, _leggauss, design_table
from ..engine.fast.warm import ensure_compiled
from ..joint import AT_STOP
from ..params import Fish, Gait, ModelOptions

__all__ = ["SERIAL_MAX", "FastBackend"]

#: batches up to this many fish run on the calling thread (a parallel launch costs more than
#: it saves there); the same compiled per-fish code, the same numbers (tested)
SERIAL_MAX = 8


class FastBackend:
    """State of ``n`` fish for :func:`labriform.engine.fast.stepping.advance_batch`."""

    def __init__(self, fish: Fish, options: ModelOptions, n: int):
        # every process runs numba's cached code (engine.fast.warm: bitwise across processes)
        ensure_compiled("stepping")
        P, opts = design_table({}, 1, fish=fish, gait=Gait(), options=options,
                               experiment="forward")
        self.prm = np.ascontiguousarray(P[0])
        fl = fish.fluid
        self.U = (float(getattr(fl, "current_x", 0.0)), float(getattr(fl, "current_y", 0.0)))
        self.opts = opts
        xs, ws = _leggauss(int(opts[K.O_NSPAN]))
        xc, wc = _leggauss(int(opts[K.O_NCHORD]))
        self.Q = quad_nodes_fin(self.prm, xs, ws, xc, wc)  # any planform (DESIGN §7 item 1)
        lim = options.servo_rate_limit
        self.limit = 0.0 if lim is None else float(lim)
        self.steps = np.array([STEP_SETTINGS["n_power"], STEP_SETTINGS["n_recovery"],
                               STEP_SETTINGS["max_step"]], dtype=float)
        self.n = n
        self.fy = np.zeros((n, 2, 2))
        self.modes = np.full((n, 2), AT_STOP, dtype=np.int64)
        self.Y = np.zeros((n, K.N_BODY))
        self.clock = np.zeros((n, S.N_CLOCK))
        self.fresh = np.ones(n, dtype=np.int64)
        self.nreset = np.zeros((n, 2))
        self.obs = np.zeros((n, S.N_OBS))
        # scratch, one slice per fish (engine.fast.step.new_work's parts, tmp + the servo block)
        self.W = S.new_scratch(n)

    def _current_in_body(self, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ambient current in the body frame, ``R(psi)^T U`` [m/s] (DESIGN §7 item 5)."""
        c, s = np.cos(psi), np.sin(psi)
        return self.U[0] * c + self.U[1] * s, -self.U[0] * s + self.U[1] * c

    def reset(self, idx: np.ndarray, pose: np.ndarray, ground: bool = True) -> None:
        self.fy[idx] = 0.0
        self.modes[idx] = AT_STOP
        self.Y[idx] = 0.0
        self.obs[idx, S.O_VX:S.O_VY + 1] = 0.0
        self.Y[idx, K.B_X] = pose[:, 0]
        self.Y[idx, K.B_Y] = pose[:, 1]
        self.Y[idx, K.B_PSI] = pose[:, 2]
        if ground and (self.U[0] != 0.0 or self.U[1] != 0.0):
            # at rest over ground in a current: v_r = -R(psi)^T U, momenta m v_r
            ubx, uby = self._current_in_body(pose[:, 2])
            self.Y[idx, K.B_PX] = -self.prm[K.P_MX] * ubx
            self.Y[idx, K.B_PY] = -self.prm[K.P_MY] * uby
            self.obs[idx, S.O_VX] = -ubx
            self.obs[idx, S.O_VY] = -uby
        self.clock[idx] = 0.0
        self.fresh[idx] = 1
        self.nreset[idx] = 0.0
        self.obs[idx, S.O_OM:] = 0.0
        self.obs[idx, S.O_G:S.O_G + 2] = 0.5 * np.pi
        self.obs[idx, S.O_X:S.O_PSI + 1] = pose

    def advance(self, sv: np.ndarray, duration: float) -> None:
        run = S.advance_serial if self.n <= SERIAL_MAX else S.advance_batch
        run(self.prm, self.opts, self.Q, float(duration), self.limit, self.steps,
                        sv, self.fy, self.modes, self.Y, self.clock, self.fresh, self.nreset,
                        self.obs, *self.W)

    # state, SI copies
    def time(self) -> np.ndarray:
        return self.clock[:, S.CL_T].copy()

    def pose(self) -> np.ndarray:
        return self.obs[:, S.O_X:S.O_PSI + 1].copy()

    def velocity(self) -> np.ndarray:
        v = self.obs[:, S.O_VX:S.O_OM + 1].copy()
        if self.U[0] != 0.0 or self.U[1] != 0.0:
            ubx, uby = self._current_in_body(self.obs[:, S.O_PSI])   # over ground: v_r + R^T U
            v[:, 0] += ubx
            v[:, 1] += uby
        return v

    def path_length(self) -> np.ndarray:
        return self.obs[:, S.O_ARC].copy()

    def gamma(self) -> tuple[np.ndarray, np.ndarray]:
        return self.obs[:, S.O_G:S.O_G + 2].copy(), self.obs[:, S.O_GD:S.O_GD + 2].copy()

    def feathering(self) -> np.ndarray:
        return self.obs[:, S.O_LAM:S.O_LAM + 2].copy()

    def servo_work(self) -> np.ndarray:
        return self.obs[:, S.O_W:S.O_W + 2].copy()

    def resets(self) -> np.ndarray:
        return self.nreset.copy()

