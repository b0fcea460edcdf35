"""The stepped simulation: any number of fish advanced by a control period (DESIGN §7 item 6).

:class:`Simulation` keeps the state of ``n`` fish (one :class:`~labriform.params.Fish` and one
:class:`~labriform.params.ModelOptions` for all), takes per-fin commands
(:meth:`Simulation.command`, validated by :class:`~labriform.control.commands.Commands`) that
take effect at each fin's next stroke reversal (:mod:`labriform.servo`), and advances all fish
at once (:meth:`Simulation.advance`): ``engine="fast"`` in one call of the compiled batched
kernel (:mod:`labriform.engine.fast.stepping`), ``engine="reference"`` fish by fish on the
reference path (:mod:`labriform.control.reference`, the yardstick). Every fish is evaluated
independently and deterministically: on the fast engine a fish's numbers are bitwise the same
whatever ``n`` and whatever the other fish do.

Every fish starts at t = 0 at rest at pose (0, 0, 0) with both fins resting at 90 deg on their
stoppers. A command given to a fish just reset (before its first advance) starts its fins as
the experiments do at t = 0 (DESIGN §2: body at rest, fins moving), so a constant command from
a reset reproduces :func:`labriform.experiments.forward` / ``turn``; a fin started later
conserves the fish's momentum (DESIGN §3 item 7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import servo as sv_mod
from ..params import Fish, ModelOptions, ParameterError
from ..servo import (IDLE, N_SV, SV_KIND, SV_NLEN, SV_PA, SV_PEND, SV_PREST, SV_PTP, SV_PTR,
                     SV_XTIME)
from .commands import Commands

__all__ = ["ENGINES", "Simulation", "StepInfo"]

ENGINES = ("fast", "reference")


@dataclass(frozen=True)
class StepInfo:
    """What happened to each fish during one :meth:`Simulation.advance` (``(n, ...)`` arrays,
    column 0 the left fin, 1 the right).

    lengthened : (n, 2) int
        Transition half-strokes lengthened by the servo rate limit (DESIGN §7 item 6) that
        started during this advance.
    extra_time : (n, 2) float [s]
        How much longer those half-strokes take than commanded.
    servo_work : (n, 2) float [J]
        Work of each servo on its fin during this advance, ``int -gamma_dot tau_z dt`` with
        ``tau_z`` the hydrodynamic moment about the servo axis (``labriform.hydro.fin_loads``;
        the reference path's accumulator ``servo_work``).
    resets : (n, 2) int
        Stopper resets (the reset stopper at a power stroke's start, DESIGN §3 item 6) during
        this advance.
    t : (n,) float [s]
        Each fish's time since its reset, after the advance.
    """

    lengthened: np.ndarray
    extra_time: np.ndarray
    servo_work: np.ndarray
    resets: np.ndarray
    t: np.ndarray


class Simulation:
    """``n`` fish under per-fin gait commands (module notes; the API of issue 11).

    Parameters
    ----------
    fish : Fish, optional
        One fish for all (default: the paper's, ``Fish()``).
    n : int
        Number of fish.
    options : ModelOptions, optional
        The model's readings (default: the paper's model).
    engine : ``"fast"`` | ``"reference"``
    control_period : float
        Default duration of :meth:`advance` [s].

    State (read-only copies, SI): :attr:`t`, :attr:`pose`, :attr:`velocity`, :attr:`gamma`,
    :attr:`gamma_dot`, :attr:`feathering`, :attr:`servo_work`, :attr:`beating`.
    """

    def __init__(self, fish: Fish | None = None, n: int = 1, options: ModelOptions | None = None,
                 *, engine: str = "fast", control_period: float = 0.5):
        if engine not in ENGINES:
            raise ParameterError(f"engine = {engine!r} is invalid: valid choices are "
                                 f"{', '.join(ENGINES)}")
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ParameterError(f"n = {n!r} is invalid: must be an integer >= 1")
        cp = float(control_period)
        if not (np.isfinite(cp) and cp > 0):
            raise ParameterError(f"control_period = {control_period!r} is invalid: must be a "
                                 "finite number > 0 (s)")
        self.fish = Fish() if fish is None else fish
        self.options = ModelOptions() if options is None else options
        if self.options.fin_segments > 0:  # the stepping kernels carry the rigid fin only
            raise ParameterError(f"fin_segments = {self.options.fin_segments} is invalid for the "
                                 "closed-loop simulation: it steps the rigid fin only "
                                 "(fin_segments = 0; every planform, added mass and inertia)")
        self.n = int(n)
        self.engine = engine
        self.control_period = cp
        self._sv = np.zeros((self.n, 2, N_SV))
        if engine == "fast":
            from .fast import FastBackend
            self._be = FastBackend(self.fish, self.options, self.n)
        else:
            from .reference import ReferenceBackend
            self._be = ReferenceBackend(self.fish, self.options, self.n)
        self.reset()

    # ------------------------------------------------------------------------------------------
    def _index(self, index) -> np.ndarray:
        if index is None:
            return np.arange(self.n)
        idx = np.asarray(index).reshape(-1)
        if idx.dtype == bool:
            if idx.size != self.n:
                raise ParameterError(f"index: a boolean mask must have {self.n} entries")
            return np.flatnonzero(idx)
        if not np.issubdtype(idx.dtype, np.integer) or (idx.size and (
                idx.min() < 0 or idx.max() >= self.n)):
            raise ParameterError(f"index = {index!r} is invalid: must be fish indices in "
                                 f"[0, {self.n - 1}]")
        return idx.astype(np.int64)

    def reset(self, pose=None, index=None, *, at_rest: str = "ground") -> None:
        """Put the fish of ``index`` (default: all) at rest at ``pose`` ((k, 3) [X m, Y m, psi
        rad], default 0), fins resting at 90 deg on their stoppers, time and accumulators 0,
        pending commands dropped. Other fish are untouched.

        ``at_rest``: in an ambient current (DESIGN §7 item 5), ``"ground"`` (default) starts
        the fish at rest over ground, ``"water"`` at rest relative to the water (drifting with
        the current); the same in still water."""
        if at_rest not in ("ground", "water"):
            raise ParameterError(f"at_rest = {at_rest!r} is invalid: valid choices are ground, "
                                 "water")
        idx = self._index(index)
        k = idx.size
        if pose is None:
            p = np.zeros((k, 3))
        else:
            try:
                p = np.array(np.broadcast_to(np.asarray(pose, dtype=float), (k, 3)))
            except (TypeError, ValueError):
                raise ParameterError(f"pose = {pose!r} is invalid: must be numbers "
                                     f"broadcastable to ({k}, 3) [X m, Y m, psi rad]") from None
            if not np.isfinite(p).all():
                raise ParameterError(f"pose = {pose!r} is invalid: must be finite numbers")
        for f in idx:
            for i in range(2):
                s = self._sv[f, i]
                s[:] = 0.0
                sv_mod.rest_state(s, 0.0)
        self._be.reset(idx, p, at_rest == "ground")

    def command(self, frequency, amplitude, pr=1.0, rest=False, index=None, *,
                fins=None) -> Commands:
        """Command the fins of the fish in ``index`` (default: all); arrays broadcastable to
        ``(k, 2)`` (column 0 the left fin). Validated (:class:`Commands`); takes effect at each
        fin's next stroke reversal (a resting fin told to beat starts at the next advance, as at
        t = 0). ``fins`` (0, 1 or None for both) commands one fin only: the other keeps its
        command (its column is still validated). Returns the validated command."""
        idx = self._index(index)
        c = Commands.of(frequency, amplitude, pr, rest, k=idx.size, options=self.options,
                        index=idx)
        if fins is None:
            cols = [0, 1]
        elif fins in (0, 1) and not isinstance(fins, bool):
            cols = [int(fins)]
        else:
            raise ParameterError(f"fins = {fins!r} is invalid: must be 0 (left), 1 (right) "
                                 "or None (both)")
        s = self._sv
        for i in cols:
            s[idx, i, SV_PEND] = 1.0
            s[idx, i, SV_PREST] = c.rest[:, i]
            s[idx, i, SV_PA] = np.where(c.rest[:, i], 0.0, c.amplitude[:, i])
            s[idx, i, SV_PTP] = np.where(c.rest[:, i], 1.0, c.T_p[:, i])
            s[idx, i, SV_PTR] = np.where(c.rest[:, i], 1.0, c.T_R[:, i])
        return c

    def advance(self, duration: float | None = None) -> StepInfo:
        """Advance all fish by ``duration`` [s] (default :attr:`control_period`)."""
        d = self.control_period if duration is None else float(duration)
        if not (np.isfinite(d) and d > 0):
            raise ParameterError(f"duration = {duration!r} is invalid: must be a finite number "
                                 "> 0 (s)")
        nlen0 = self._sv[:, :, SV_NLEN].copy()
        xt0 = self._sv[:, :, SV_XTIME].copy()
        w0 = self._be.servo_work()
        r0 = self._be.resets()
        self._be.advance(self._sv, d)
        return StepInfo(lengthened=(self._sv[:, :, SV_NLEN] - nlen0).astype(np.int64),
                        extra_time=self._sv[:, :, SV_XTIME] - xt0,
                        servo_work=self._be.servo_work() - w0,
                        resets=(self._be.resets() - r0).astype(np.int64),
                        t=self._be.time())

    # ------------------------------------------------------------------------------------------
    @property
    def t(self) -> np.ndarray:
        """(n,) time since each fish's reset [s]."""
        return self._be.time()

    @property
    def pose(self) -> np.ndarray:
        """(n, 3) X, Y [m] (world frame), psi [rad] (not wrapped)."""
        return self._be.pose()

    @property
    def velocity(self) -> np.ndarray:
        """(n, 3) V_x, V_y [m/s] (body frame, over ground), omega [rad/s]."""
        return self._be.velocity()

    @property
    def gamma(self) -> np.ndarray:
        """(n, 2) servo angles [rad], each fin in its own (mirrored) convention: 90 deg points
        the fin straight out, increasing is the power stroke (DESIGN §2)."""
        return self._be.gamma()[0]

    @property
    def gamma_dot(self) -> np.ndarray:
        """(n, 2) servo rates [rad/s] (as :attr:`gamma`)."""
        return self._be.gamma()[1]

    @property
    def feathering(self) -> np.ndarray:
        """(n, 2) feathering angles Lambda [rad]."""
        return self._be.feathering()

    @property
    def servo_work(self) -> np.ndarray:
        """(n, 2) each servo's work on its fin since the reset [J] (see :class:`StepInfo`)."""
        return self._be.servo_work()

    @property
    def path_length(self) -> np.ndarray:
        """(n,) path length over ground since the reset [m] (``int |V| dt``)."""
        return self._be.path_length()

    @property
    def beating(self) -> np.ndarray:
        """(n, 2) bool: the fin's servo is moving (not resting at 90 deg)."""
        return self._sv[:, :, SV_KIND] != IDLE

    @property
    def servo_state(self) -> np.ndarray:
        """(n, 2, N_SV) copy of each fin's servo state (:data:`labriform.servo.SV_NAMES`)."""
        return self._sv.copy()
