"""The assembled model: ``rhs(t, y, p)`` and its force terms ``terms(t, y, p)``.

State vector ``y`` (length 10, SI) of the paper's fin::

    y = [X, Y, psi, V_x, V_y, omega, Lambda_L, Lambda_dot_L, Lambda_R, Lambda_dot_R]

World pose (eqs 29–31), body-frame velocities (eqs 23–25), then the feathering angle and rate
of the left and right fins (eq 17). A rigid joint keeps its Lambda entries at 0.

Any other fin (DESIGN §7 items 2-4: strip added mass, the full inertia, N segments; not the
paper's fin subsystem, :attr:`labriform.params.ModelOptions.paper_fin`) is the Lagrangian fin of
:mod:`labriform.fin`, and each fin carries ``(q, q_dot)`` with ``q = (Lambda, theta_1..theta_N)``
(length 2 (N + 1); N = 0 is exactly the layout above)::

    y = [X, Y, psi, V_x, V_y, omega, q_L, q_dot_L, q_R, q_dot_R]      (6 + 4 (N + 1))

(:attr:`Model.n_state`, :meth:`Model.lam_index`, :meth:`Model.ldot_index`). A rigid joint
holds Lambda = 0 and leaves the bending free.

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
from dataclasses import dataclass, field, replace

import numpy as np

from . import body as body_mod
from . import fin as fin_mod
from . import hydro
from . import planform
from .joint import AT_LIMIT, AT_STOP, FREE, net_moment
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
        if self.general_fin:
            # refuse, before any work, a fin whose mass cannot carry the chosen readings
            planform.check_fin_options(self.fish.fin, self.fish.fluid.rho, self.options)
            self.fin_geometry

    @property
    def flexible(self) -> bool:
        return isinstance(self.fish.joint, FeatheringJoint)

    @property
    def mirror_gaits(self) -> bool:
        """Both fins beat the same gait (the right servo is the left one's mirror image)."""
        g0, g1 = self.gaits
        return g0 is not None and (g0 is g1 or g0 == g1)

    @property
    def quad(self) -> hydro.Quadrature:
        """The blade-element rule over the fin's planform (:func:`labriform.planform.quadrature`;
        the rectangle's is :func:`labriform.hydro.quadrature` itself)."""
        f = self.fish.fin
        return planform.quadrature(f, self.options.n_span, self.options.n_chord)

    @property
    def general_fin(self) -> bool:
        """Whether the fins are the Lagrangian fin of :mod:`labriform.fin` (anything but the
        paper's fin subsystem: strip added mass, the full inertia or segments)."""
        return not self.options.paper_fin

    @property
    def n_q(self) -> int:
        """Generalised coordinates per fin, ``N + 1`` (Lambda and the N bending angles)."""
        return self.options.fin_segments + 1

    @property
    def n_state(self) -> int:
        """Length of the state vector, ``6 + 4 (N + 1)`` (10 for a rigid fin)."""
        return 6 + 4 * self.n_q

    def lam_index(self, side: int) -> int:
        """Index of fin ``side``'s Lambda in the state (its q block starts there)."""
        return 6 + 2 * self.n_q * side

    def ldot_index(self, side: int) -> int:
        """Index of fin ``side``'s Lambda_dot in the state (its q_dot block starts there)."""
        return self.lam_index(side) + self.n_q

    @property
    def fin_geometry(self):
        """The discretised Lagrangian fin (:func:`labriform.fin.geometry`)."""
        o = self.options
        return fin_mod.geometry(self.fish.fin, self.fish.fluid.rho, o.n_span, o.n_chord,
                                o.fin_segments, o.resolved_fin_inertia(), o.fin_added_mass)

    @property
    def fin_mass(self) -> tuple[float, float]:
        """The fin's effective ``(m_p, I_p)`` [kg, kg m^2] (DESIGN §7 item 1: as given, or from
        the areal density; :func:`labriform.planform.effective_mass`)."""
        return planform.effective_mass(self.fish.fin, self.fish.fluid.rho)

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


def initial_state(n: int = N_STATE) -> np.ndarray:
    """DESIGN §2: body at rest at the origin heading along X, fins vertical on their stoppers
    (and unbent); ``n`` the state's length (:attr:`Model.n_state`)."""
    return np.zeros(n)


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
    damper_power : ``K_D Lambda_dot^2`` [W] (plus the hinges' ``sum d_j theta_dot_j^2``)
    general : the Lagrangian fin's :class:`labriform.fin.FinState` (None for the paper's fin),
        with ``qdd`` (the generalised accelerations), the full servo power (inertia
        included), the energies; ``inertial`` then includes the strip water's reaction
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
    general: fin_mod.FinState | None = None

    @property
    def servo_power(self) -> float:
        """The servo's power [W]: against the water (the paper's fin), or the Lagrangian fin's
        whole servo torque times gamma_dot (its inertia and water included)."""
        return self.loads.servo_power if self.general is None else self.general.servo_power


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
        if fish.fin.planform == "rectangle":
            return hydro.locked_loads(gamma, gdot, fish.fin, fish.fluid, fish.body.c_p)
        return _locked_planform_loads(gamma, gdot, fish)
    sign = -1.0 if in_power_stroke(t, p.gaits[side]) else 1.0
    return hydro.fin_loads(gamma, gdot, Lam, Ldot, fish.fin, fish.fluid, p.quad, aoa=opt.aoa,
                           stroke_sign=sign, base_velocity=base, yaw_rate=yaw, c_p=fish.body.c_p)


def _locked_planform_loads(gamma: float, gdot: float, fish: Fish) -> hydro.FinLoads:
    """Closed-form loads of a fin of any planform held on its stopper in the anchored flow
    (eqs 4-7 with the local chord, DESIGN §7 item 1; :func:`labriform.planform.locked_terms_of`
    with the planform's ``Q2, Q3, Q2cc``)."""
    ig = planform.integrals(fish.fin)
    Fx, Fy, feather, water, moment_cm = planform.locked_terms_of(
        math.cos(gamma), math.sin(gamma), gdot, fish.fluid.rho, fish.fin.C_n_max, ig.Q2, ig.Q3,
        ig.Q2cc, fish.body.c_p)
    return hydro.FinLoads(np.array([Fx, Fy, 0.0]), feather, water, water, moment_cm)


def moment_at_stop(t: float, y: np.ndarray, p: Model, side: int, mode: int) -> float:
    """Net feathering moment [N m] on fin ``side`` if it sat at rest on the stop of ``mode``.

    Its sign decides whether a fin on a stop is held there (:func:`labriform.joint.held`).
    For the Lagrangian fin it is the constraint moment along Lambda (inertia, water and the
    bending included; :func:`labriform.fin.evaluate`).
    """
    if p.general_fin:
        return _general_state(t, y, p, side, mode).constraint
    gamma, gdot, _ = servo_angle(t, p.gaits[side])
    Lam = p.stop_angle(mode)
    loads = _hydro_loads(t, gamma, gdot, Lam, 0.0, y, p, side)
    return net_moment(loads.feather_moment, Lam, 0.0, p.fish.joint)


def fin_centre_velocity(t: float, Lam: float, Ldot: float, p: Model, side: int) -> np.ndarray:
    """Velocity of the fin centre (s = S/2, c = C/2; the area centroid of another planform,
    :func:`labriform.planform.fin_centre`) relative to the body [m/s], body frame.

    Used for the impulse ``-m_p * (jump of v_c)`` on the body at resets and impacts
    (DESIGN §3 item 7).
    """
    fin = p.fish.fin
    gamma, gdot, _ = servo_angle(t, p.gaits[side])
    s_c, c_c = planform.fin_centre(fin)
    _, v, _ = fin_point_kinematics(s_c, c_c, gamma, gdot, Lam, Ldot, fin.l1)
    return v if side == 0 else _mirror(v)


def fin_q(y: np.ndarray, p: Model, side: int, mode: int) -> tuple[np.ndarray, np.ndarray]:
    """``(q, q_dot)`` of fin ``side`` (left-equivalent), Lambda at its stop where held."""
    i, j, n = p.lam_index(side), p.ldot_index(side), p.n_q
    q = np.array(y[i:i + n], dtype=float)
    qd = np.array(y[j:j + n], dtype=float)
    if mode != FREE:
        q[0], qd[0] = p.stop_angle(mode), 0.0
    return q, qd


def _general_state(t: float, y: np.ndarray, p: Model, side: int, mode: int,
                   qdd=None) -> fin_mod.FinState:
    """The Lagrangian fin ``side`` (:func:`labriform.fin.evaluate`) in its left-equivalent
    frame, Lambda held where ``mode`` is not FREE (and always for a rigid joint)."""
    fish, opt = p.fish, p.options
    gamma, gdot, gddot = servo_angle(t, p.gaits[side])
    if not p.flexible:
        mode = AT_STOP
    q, qd = fin_q(y, p, side, mode)
    base, yaw = _left_frame_motion(y, side, p)
    sign = -1.0 if in_power_stroke(t, p.gaits[side]) else 1.0
    j = fish.joint
    K_S, K_D = (j.K_S, j.K_D) if p.flexible else (0.0, 0.0)
    return fin_mod.evaluate(p.fin_geometry, gamma, gdot, gddot, q, qd, rho=fish.fluid.rho,
                            C_n_max=fish.fin.C_n_max, aoa=opt.aoa, stroke_sign=sign, base=base,
                            yaw=yaw, c_p=fish.body.c_p, K_S=K_S, K_D=K_D,
                            lam_free=(mode == FREE), qdd=qdd)


def _general_fin_terms(t: float, y: np.ndarray, p: Model, side: int) -> FinTerms:
    """:func:`fin_terms` of the Lagrangian fin (DESIGN §7 items 2-4, :mod:`labriform.fin`)."""
    gamma, gdot, gddot = servo_angle(t, p.gaits[side])
    mode = p.modes[side] if p.flexible else AT_STOP
    st = _general_state(t, y, p, side, mode)
    q, qd = fin_q(y, p, side, mode)
    loads = hydro.FinLoads(st.F_hp, st.feather_moment, st.water_power, st.hydro_servo_power,
                           0.0)
    inertial = st.inertial + st.water_force
    transmitted = st.transmitted
    if p.options.body_moment == "paper":
        moment = -p.fish.body.c_p * float(transmitted[0])  # eq 19
    else:
        moment = st.moment_cm
    jm = st.joint_moment if (p.flexible and mode == FREE) else 0.0
    if side == 1:
        loads = hydro.FinLoads(_mirror(loads.force), loads.feather_moment, loads.water_power,
                               loads.servo_power, 0.0)
        inertial, transmitted, moment = _mirror(inertial), _mirror(transmitted), -moment
    return FinTerms(gamma, gdot, gddot, float(q[0]), float(qd[0]), float(st.qdd[0]), loads,
                    inertial, transmitted, moment, jm, st.damper_power, st)


def fin_terms(t: float, y: np.ndarray, p: Model, side: int) -> FinTerms:
    """Kinematics and loads of one fin (eqs 4–19)."""
    if p.general_fin:
        return _general_fin_terms(t, y, p, side)
    fish = p.fish
    fin = fish.fin
    gamma, gdot, gddot = servo_angle(t, p.gaits[side])
    mode = p.modes[side] if p.flexible else AT_STOP
    if mode == FREE:
        Lam, Ldot = float(y[_LAM[side]]), float(y[_LAM[side] + 1])
    else:
        Lam, Ldot = p.stop_angle(mode), 0.0
    loads = _hydro_loads(t, gamma, gdot, Lam, Ldot, y, p, side)
    m_p, I_p = p.fin_mass
    if p.flexible:
        joint = fish.joint
        jm = net_moment(loads.feather_moment, Lam, Ldot, joint)
        Lddot = jm / I_p if mode == FREE else 0.0  # eq 17 (joint.feathering_acceleration)
        damper = joint.K_D * Ldot * Ldot
    else:
        jm, Lddot, damper = 0.0, 0.0, 0.0
    # eq 14 / DESIGN item 7: F_A1 = F_hp - m_p a_c, a_c at the fin centre (s = S/2, c = C/2;
    # the area centroid for another planform, DESIGN §7 item 1)
    s_c, c_c = planform.fin_centre(fin)
    r_c, _, a_c = fin_point_kinematics(s_c, c_c, gamma, gdot, Lam, Ldot, fin.l1, gddot, Lddot)
    inertial = -m_p * a_c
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


def _mirror_pair(y: np.ndarray, p: Model) -> bool:
    """Whether the right fin's inputs are the left fin's, mirrored: the same gait and contact
    mode, the same feathering state, and no sway or yaw relative to the water where the fins
    see the body. :func:`fin_terms` computes the right fin in its own (left-equivalent) frame,
    so it would then repeat the left fin's computation with the same arguments."""
    if p.general_fin or not p.mirror_gaits:
        return False
    if p.flexible and (p.modes[0] != p.modes[1] or y[_LAM[0]] != y[_LAM[1]]
                       or y[_LAM[0] + 1] != y[_LAM[1] + 1]):
        return False
    base, yaw = _left_frame_motion(y, 0, p)
    return base[1] == 0.0 and yaw == 0.0


def _mirrored(ft: FinTerms) -> FinTerms:
    """The right fin's terms from the same computation in its own frame (``ft``, the left
    fin's), mirrored back into the body frame as :func:`fin_terms` does for ``side = 1``."""
    ld = ft.loads
    return replace(ft, loads=hydro.FinLoads(_mirror(ld.force), ld.feather_moment, ld.water_power,
                                            ld.servo_power, -ld.moment_cm),
                   inertial=_mirror(ft.inertial), transmitted=_mirror(ft.transmitted),
                   moment=-ft.moment)


def terms(t: float, y: np.ndarray, p: Model) -> Terms:
    """Every force term at ``(t, y)``: fins, body drag/lift/moment and their totals (eqs 18–28).

    The body's drag, lift and yaw damping act on the velocity relative to the water
    (:func:`water_velocity`, DESIGN §7 item 5), with the resolved ``body_lift`` reading.
    Where the right fin's inputs are the left's mirrored (:func:`_mirror_pair`: a straight
    run with both fins on the same gait) its terms are the left fin's computation mirrored,
    not that computation repeated (the same numbers: ``tests/core/test_model.py``)."""
    left = fin_terms(t, y, p, 0)
    fins = (left, _mirrored(left) if _mirror_pair(y, p) else fin_terms(t, y, p, 1))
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
    dydt = np.zeros(p.n_state)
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
    if p.general_fin:
        n = p.n_q
        for side in (0, 1):
            i, j = p.lam_index(side), p.ldot_index(side)
            dydt[i:i + n] = y[j:j + n]
            dydt[j:j + n] = tm.fins[side].general.qdd  # M(q) q_ddot = rhs (labriform.fin)
            if not (p.flexible and p.modes[side] == FREE):
                dydt[i] = dydt[j] = 0.0  # Lambda held
        return dydt
    for side in (0, 1):
        if p.flexible and p.modes[side] == FREE:
            i = _LAM[side]
            dydt[i] = y[i + 1]
            dydt[i + 1] = tm.fins[side].Lddot  # eq 17
    return dydt


def rhs(t: float, y: np.ndarray, p: Model) -> np.ndarray:
    """Time derivative of the state, ``dy/dt = f(t, y; p)`` (eqs 12–31). See module docstring."""
    return derivative(t, y, p, terms(t, y, p))
