"""The assembled model: ``rhs(t, y, p)`` and its force terms ``terms(t, y, p)``.

State vector ``y`` (length 10, SI)::

    y = [X, Y, psi, V_x, V_y, omega, Lambda_L, Lambda_dot_L, Lambda_R, Lambda_dot_R]

World pose (eqs 29–31), body-frame velocities (eqs 23–25), then the feathering angle and rate
of the left and right fins (eq 17). A rigid joint keeps its Lambda entries at 0.

The right fin is the mirror image of the left in the body's x–z plane (DESIGN §2): its loads
are those of a left fin seeing the mirrored body motion ``(V_x, -V_y, -omega)``, mirrored back
(``y`` components and z moments change sign).

Ambient current (DESIGN §7 item 5): ``V_x, V_y`` in the state are the body-frame velocity over
ground; the body's hydrodynamic terms and, under ``flow="relative"``, the fins take the velocity
relative to the water ``v_r = V - R(psi)^T U`` (:func:`water_velocity`), eqs 23-25 hold for
``v_r`` (derivation in :func:`labriform.body.current_transport`), and eqs 29-31 integrate
``V``. Under the anchored flow (the default) the fins do not see the current.

Which fins sit on a stop is a discrete mode that the integrator manages (events at stroke
changes and stopper contact, see :mod:`labriform.engine.reference`); it is part of the
parameters ``p`` (:attr:`Model.modes`), so ``rhs`` stays a pure function of ``(t, y, p)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import body as body_mod
from . import hydro
from .joint import AT_LIMIT, AT_STOP, FREE, feathering_acceleration, net_moment
from .kinematics import fin_point_kinematics, in_power_stroke, servo_angle
from .params import FeatheringJoint, Fish, Gait, ModelOptions, ParameterError

__all__ = ["Model", "FinTerms", "Terms", "rhs", "terms", "fin_terms", "moment_at_stop",
           "fin_centre_velocity", "water_velocity", "N_STATE", "initial_state"]

N_STATE = 10
_LAM = (6, 8)  # index of Lambda for left, right fin


@dataclass(frozen=True)
class Model:
    """Everything ``rhs`` needs: the fish, the two fins' gaits, the model options.

    Attributes
    ----------
    fish : Fish
    gaits : (Gait | None, Gait | None)
        Servo trajectories of the left and right fin; ``None`` is a fin resting at 90 deg.
    options : ModelOptions
    hold_body : bool
        Hold the body still (the anchored experiment of section 4.4).
    modes : (int, int)
        Contact mode of each fin (:data:`labriform.joint.FREE`, ``AT_STOP``, ``AT_LIMIT``);
        managed by the integrator. A rigid joint is always ``AT_STOP``.
    """

    fish: Fish
    gaits: tuple[Gait | None, Gait | None]
    options: ModelOptions = field(default_factory=ModelOptions)
    hold_body: bool = False
    modes: tuple[int, int] = (AT_STOP, AT_STOP)

    def __post_init__(self) -> None:
        lim = self.options.servo_rate_limit
        if lim is not None:
            for side, g in zip(("left", "right"), self.gaits):
                if g is not None and ModelOptions.exceeds_rate_limit(g.peak_rate, lim):
                    raise ParameterError(
                        f"{side} gait is infeasible: peak servo rate "
                        f"{math.degrees(g.peak_rate):.1f} deg/s exceeds servo_rate_limit "
                        f"{math.degrees(lim):.1f} deg/s (lower the frequency, amplitude or P/R)")

    @property
    def flexible(self) -> bool:
        return isinstance(self.fish.joint, FeatheringJoint)

    @property
    def quad(self) -> hydro.Quadrature:
        f = self.fish.fin
        return hydro.quadrature(f.S, f.C, self.options.n_span, self.options.n_chord)

    @property
    def body_lift(self) -> str:
        """The resolved body-lift reading, ``"paper"`` or ``"crossflow"``
        (:meth:`labriform.params.ModelOptions.resolved_body_lift`)."""
        return self.options.resolved_body_lift(self.fish.fluid)

    @property
    def fins_see_current(self) -> bool:
        """Whether the fins' element velocities include the ambient current: only under
        ``flow="relative"`` (the anchored flow ignores the water's motion, DESIGN §3 item 12)."""
        return self.options.flow == "relative" and self.fish.fluid.has_current

    def stop_angle(self, mode: int) -> float:
        """Lambda [rad] of a fin held in ``mode``."""
        if mode == AT_LIMIT:
            return float(self.fish.joint.max_feathering)
        return 0.0


def initial_state() -> np.ndarray:
    """DESIGN §2: body at rest at the origin heading along X, fins vertical on their stoppers."""
    return np.zeros(N_STATE)


@dataclass(frozen=True)
class FinTerms:
    """One fin's kinematics and loads, in the body frame (mirrored back for the right fin).

    gamma, gdot, gddot : servo angle [rad], rate [rad/s], acceleration [rad/s^2]
    Lam, Ldot, Lddot : feathering angle [rad], rate [rad/s], acceleration [rad/s^2]
    loads : hydrodynamic loads :class:`labriform.hydro.FinLoads` (F_hp etc.)
    inertial : ``-m_p a_c`` [N] (3,), the fin's inertial load on the arm (eq 14)
    transmitted : ``F_A1 = F_hp - m_p a_c`` [N] (3,), force on the body (eq 18, item 7)
    moment : z moment of the fin on the body [N m] (eq 19 or the full lever arm)
    joint_moment : ``m . M_hp - K_S Lambda - K_D Lambda_dot`` [N m] (0 for a rigid joint)
    damper_power : ``K_D Lambda_dot^2`` [W]
    """

    gamma: float
    gdot: float
    gddot: float
    Lam: float
    Ldot: float
    Lddot: float
    loads: hydro.FinLoads
    inertial: np.ndarray
    transmitted: np.ndarray
    moment: float
    joint_moment: float
    damper_power: float


@dataclass(frozen=True)
class Terms:
    """All force terms of the model at one instant (body frame, SI).

    fins : (FinTerms, FinTerms) for the left and right fin
    drag : ``(f_x, f_y)`` of body drag + lift [N], eqs 20–21, 26–27
    drag_moment : ``M_D`` [N m], eq 22
    force : total ``(f_x, f_y)`` on the body [N], eqs 26–27
    torque : total ``tau_z`` [N m], eq 28
    """

    fins: tuple[FinTerms, FinTerms]
    drag: tuple[float, float]
    drag_moment: float
    force: tuple[float, float]
    torque: float


def _mirror(v: np.ndarray) -> np.ndarray:
    return np.array([v[0], -v[1], v[2]])


def water_velocity(y: np.ndarray, p: Model) -> tuple[float, float]:
    """``(v_rx, v_ry)`` [m/s]: the body-frame velocity relative to the water, ``V - R(psi)^T U``
    (DESIGN §7 item 5); exactly ``(V_x, V_y)`` of the state without a current."""
    Vx, Vy = float(y[3]), float(y[4])
    fl = p.fish.fluid
    if not fl.has_current:
        return Vx, Vy
    Ubx, Uby = body_mod.current_in_body(float(y[2]), fl.current_x, fl.current_y)
    return Vx - Ubx, Vy - Uby


def _left_frame_motion(y: np.ndarray, side: int, p: Model) -> tuple[tuple[float, float], float]:
    # flow="relative": the body's motion relative to the water (a held body in a current sees
    # the current alone); the anchored flow sees nothing
    if p.options.flow != "relative" or (p.hold_body and not p.fish.fluid.has_current):
        return (0.0, 0.0), 0.0
    vx, vy = water_velocity(y, p)
    if side == 0:
        return (vx, vy), float(y[5])
    return (vx, -vy), -float(y[5])


def _hydro_loads(t: float, gamma: float, gdot: float, Lam: float, Ldot: float, y: np.ndarray,
                 p: Model, side: int) -> hydro.FinLoads:
    """Loads on fin ``side`` expressed in its own (left-equivalent) frame."""
    fish, opt = p.fish, p.options
    base, yaw = _left_frame_motion(y, side, p)
    # on the stopper in still water alpha = 90 deg, where all three aoa readings agree
    if Lam == 0.0 and Ldot == 0.0 and base == (0.0, 0.0) and yaw == 0.0:
        return hydro.locked_loads(gamma, gdot, fish.fin, fish.fluid, fish.body.c_p)
    sign = -1.0 if in_power_stroke(t, p.gaits[side]) else 1.0
    return hydro.fin_loads(gamma, gdot, Lam, Ldot, fish.fin, fish.fluid, p.quad, aoa=opt.aoa,
                           stroke_sign=sign, base_velocity=base, yaw_rate=yaw, c_p=fish.body.c_p)


def moment_at_stop(t: float, y: np.ndarray, p: Model, side: int, mode: int) -> float:
    """Net feathering moment [N m] on fin ``side`` if it sat at rest on the stop of ``mode``.

    Its sign decides whether a fin on a stop is held there (:func:`labriform.joint.held`).
    """
    gamma, gdot, _ = servo_angle(t, p.gaits[side])
    Lam = p.stop_angle(mode)
    loads = _hydro_loads(t, gamma, gdot, Lam, 0.0, y, p, side)
    return net_moment(loads.feather_moment, Lam, 0.0, p.fish.joint)


def fin_centre_velocity(t: float, Lam: float, Ldot: float, p: Model, side: int) -> np.ndarray:
    """Velocity of the fin centre (s = S/2, c = C/2) relative to the body [m/s], body frame.

    Used for the impulse ``-m_p * (jump of v_c)`` on the body at resets and impacts
    (DESIGN §3 item 7).
    """
    fin = p.fish.fin
    gamma, gdot, _ = servo_angle(t, p.gaits[side])
    _, v, _ = fin_point_kinematics(0.5 * fin.S, 0.5 * fin.C, gamma, gdot, Lam, Ldot, fin.l1)
    return v if side == 0 else _mirror(v)


def fin_terms(t: float, y: np.ndarray, p: Model, side: int) -> FinTerms:
    """Kinematics and loads of one fin (eqs 4–19)."""
    fish = p.fish
    fin = fish.fin
    gamma, gdot, gddot = servo_angle(t, p.gaits[side])
    mode = p.modes[side] if p.flexible else AT_STOP
    if mode == FREE:
        Lam, Ldot = float(y[_LAM[side]]), float(y[_LAM[side] + 1])
    else:
        Lam, Ldot = p.stop_angle(mode), 0.0
    loads = _hydro_loads(t, gamma, gdot, Lam, Ldot, y, p, side)
    if p.flexible:
        joint = fish.joint
        jm = net_moment(loads.feather_moment, Lam, Ldot, joint)
        Lddot = feathering_acceleration(loads.feather_moment, Lam, Ldot, joint, fin) if mode == FREE else 0.0
        damper = joint.K_D * Ldot * Ldot
    else:
        jm, Lddot, damper = 0.0, 0.0, 0.0
    # eq 14 / DESIGN item 7: F_A1 = F_hp - m_p a_c, a_c at the fin centre (s = S/2, c = C/2)
    r_c, _, a_c = fin_point_kinematics(0.5 * fin.S, 0.5 * fin.C, gamma, gdot, Lam, Ldot, fin.l1,
                                       gddot, Lddot)
    inertial = -fin.m_p * a_c
    transmitted = loads.force + inertial
    c_p = fish.body.c_p
    if p.options.body_moment == "paper":
        moment = -c_p * float(transmitted[0])  # eq 19: k . (c_p j x F_A1)
    else:
        moment = loads.moment_cm + float(r_c[0] * inertial[1] - (c_p + r_c[1]) * inertial[0])
    if side == 1:
        loads = hydro.FinLoads(_mirror(loads.force), loads.feather_moment, loads.water_power,
                               loads.servo_power, -loads.moment_cm)
        inertial, transmitted, moment = _mirror(inertial), _mirror(transmitted), -moment
    return FinTerms(gamma, gdot, gddot, Lam, Ldot, Lddot, loads, inertial, transmitted, moment,
                    jm, damper)


def terms(t: float, y: np.ndarray, p: Model) -> Terms:
    """Every force term at ``(t, y)``: fins, body drag/lift/moment and their totals (eqs 18–28).

    The body's drag, lift and yaw damping act on the velocity relative to the water
    (:func:`water_velocity`, DESIGN §7 item 5), with the resolved ``body_lift`` reading."""
    fins = (fin_terms(t, y, p, 0), fin_terms(t, y, p, 1))
    Vx, Vy = water_velocity(y, p)
    om = float(y[5])
    dx, dy, md = body_mod.body_loads(Vx, Vy, om, p.fish.body, p.fish.fluid,
                                     p.body_lift == "crossflow")
    fx = fins[0].transmitted[0] + fins[1].transmitted[0] + dx  # eq 26
    fy = fins[0].transmitted[1] + fins[1].transmitted[1] + dy  # eq 27
    tau = fins[0].moment + fins[1].moment + md  # eq 28
    return Terms(fins, (dx, dy), md, (float(fx), float(fy)), float(tau))


def derivative(t: float, y: np.ndarray, p: Model, tm: Terms) -> np.ndarray:
    """``dy/dt`` from precomputed terms (shared by :func:`rhs` and the reference engine).

    With an ambient current (DESIGN §7 item 5) eqs 23-25 give ``dv_r/dt`` (the paper's
    equations in the relative velocity, :func:`labriform.body.current_transport`), and the
    state's ground velocity changes by ``dv_r/dt + d(R^T U)/dt``; eqs 29-31 add ``U`` to
    ``R(psi) v_r``, i.e. integrate ``R(psi) V``."""
    dydt = np.zeros(N_STATE)
    if not p.hold_body:
        Vx, Vy, om, psi = float(y[3]), float(y[4]), float(y[5]), float(y[2])
        fl = p.fish.fluid
        if not fl.has_current:
            dydt[0:3] = body_mod.world_velocity(Vx, Vy, om, psi)  # eqs 29-31
            dydt[3:6] = body_mod.body_acceleration(Vx, Vy, om, tm.force[0], tm.force[1],
                                                   tm.torque, p.fish.body)  # eqs 23-25
        else:
            Ubx, Uby = body_mod.current_in_body(psi, fl.current_x, fl.current_y)
            vx, vy = Vx - Ubx, Vy - Uby
            dX, dY, dpsi = body_mod.world_velocity(vx, vy, om, psi)
            dydt[0:3] = dX + fl.current_x, dY + fl.current_y, dpsi  # eqs 29-31 over ground
            ax, ay, aw = body_mod.body_acceleration(vx, vy, om, tm.force[0], tm.force[1],
                                                    tm.torque, p.fish.body)  # eqs 23-25 in v_r
            tx, ty = body_mod.current_transport(om, Ubx, Uby)
            dydt[3:6] = ax + tx, ay + ty, aw
    for side in (0, 1):
        if p.flexible and p.modes[side] == FREE:
            i = _LAM[side]
            dydt[i] = y[i + 1]
            dydt[i + 1] = tm.fins[side].Lddot  # eq 17
    return dydt


def rhs(t: float, y: np.ndarray, p: Model) -> np.ndarray:
    """Time derivative of the state, ``dy/dt = f(t, y; p)`` (eqs 12–31). See module docstring."""
    return derivative(t, y, p, terms(t, y, p))
