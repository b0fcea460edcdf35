"""Layouts shared by the fast engine's kernels: table columns, option codes, outputs, scratch.

Everything a kernel indexes by number is named here: the per-design parameter row
(:data:`PARAM_NAMES`), the integer option vector, the output row (:data:`OUT_NAMES`), the
forcing channels of one integration stage, the momentum-form body state, and the offsets into
the per-design scratch vector ``tmp`` (:data:`N_TMP` floats, see :func:`scratch_layout`).
Numba reads module-level integers as compile-time constants, so naming them costs nothing.
"""

from __future__ import annotations

from ...kinematics import IDLE, POWER, RECOVERY

__all__ = ["PARAM_NAMES", "N_PARAM", "N_OPT", "OUT_NAMES", "N_OUT", "POWER", "RECOVERY", "IDLE",
           "scratch_layout"]

# ----------------------------------------------------------------------------------------------
# the per-design parameter row
PARAM_NAMES = ("rho", "C_n_max", "S", "C", "l1", "m_p", "I_p", "K_S", "K_D", "lam_max",
               "flexible", "m_x", "m_y", "J_z", "S_A", "C_D", "C_L", "C_M", "c_p", "mass",
               "freq", "amplitude", "pr", "T0", "T_p", "T_R", "valid", "k_settle", "n_p", "n_r",
               "status", "current_x", "current_y", "lift_crossflow")
(P_RHO, P_CN, P_S, P_C, P_L1, P_MP, P_IP, P_KS, P_KD, P_LMAX, P_FLEX, P_MX, P_MY, P_JZ, P_SA,
 P_CD, P_CL, P_CM, P_CP, P_MASS, P_FREQ, P_AMP, P_PR, P_T0, P_TP, P_TR, P_OK, P_K, P_NP,
 P_NR, P_STATUS, P_UX, P_UY, P_LIFT) = range(len(PARAM_NAMES))
#: ``status`` column: the design table's verdict, a :data:`labriform.designspace.STATUS` code
#: (ok, invalid_parameter, infeasible_servo); ``valid`` is 1 exactly where it is ok
#:
#: Ambient current (DESIGN §7 item 5): ``current_x``, ``current_y`` (``P_UX``, ``P_UY``) are
#: the current ``U`` [m/s] in the WORLD frame (``Fluid.current_x``, ``Fluid.current_y``; 0 in
#: still water), and ``lift_crossflow`` (``P_LIFT``) is 1.0 where eq 21's lift takes the
#: ``body_lift = "crossflow"`` reading, 0.0 for the paper's -- already resolved from
#: ``"auto"`` per design by :func:`.table.design_table`. With a current the body state's
#: momenta ``P_x, P_y, H`` (``B_PX`` ..) are those of the velocity RELATIVE TO THE WATER
#: (``m_x v_rx + sum m_p v_cx`` ...): eqs 23-25 hold for ``v_r`` unchanged
#: (:func:`labriform.body.current_transport`), the fins under ``flow="relative"`` see ``v_r``
#: as they are, and only the kinematics add ``U`` (:func:`.step.body_rhs`). A kernel that sets
#: a current writes these two columns (and ``lift_crossflow``) and nothing else.
N_PARAM = len(PARAM_NAMES)

# the integer option vector
(O_STOPPER, O_AOA, O_FLOW, O_MOMENT, O_EXPERIMENT, O_NCYCLES, O_NSPAN, O_NCHORD,
 O_METHOD, O_ORBIT_MAXCYC) = range(10)
N_OPT = 10
STOPPER_RESET, STOPPER_CONTACT = 0, 1
AOA_PAPER, AOA_SIGNED, AOA_3D = 0, 1, 2
FLOW_ANCHORED, FLOW_RELATIVE = 0, 1
MOMENT_PAPER, MOMENT_FULL = 0, 1
EXP_FORWARD, EXP_TURN, EXP_ANCHORED = 0, 1, 2
METHOD_AUTO, METHOD_INTEGRATE = 0, 1  # auto: periodic shortcut where exact; integrate: always march

# the output row
OUT_NAMES = ("speed", "fin_work", "thrust", "max_lambda", "dpsi", "arc", "duration", "path",
             "lambda_cycle", "newton_iters", "fin_cycles")
(R_SPEED, R_WORK, R_THRUST, R_LMAX, R_DPSI, R_ARC, R_DUR, R_PATH, R_LAMC, R_NEWTON,
 R_FINCYC) = range(len(OUT_NAMES))
N_OUT = len(OUT_NAMES)
#: how a design was computed (output ``path``)
PATH_STEADY, PATH_TRANSIENT, PATH_MARCH, PATH_INVALID = 0.0, 1.0, 2.0, 3.0
#: the relative flow's forward run by its section map (:mod:`.coupled`)
PATH_SECTION = 4.0
#: output ``fin_cycles`` (contact stopper, anchored flow): the cycles marched from rest until the
#: fin's state at a cycle start repeated (its periodic orbit, of the fin-beat period); NaN where
#: the fin was not on such an orbit in time and the whole protocol was marched

# forcing channels of one stage (summed over fins, body frame): fin hydro force and moment,
# the fins' momenta (w = m_p v_c and its moment), water power, thrust
F_FX, F_FY, F_M, F_WX, F_WY, F_WH, F_PW, F_TH = range(8)
N_CH = 8
#: channels stored per stage in a forcing table (the body needs no power or thrust)
N_TAB_CH = 6
#: columns of a forcing-table row: ``[h, F(stage 0..3, channels 0..5)]``
N_TAB = 1 + 4 * N_TAB_CH
# body state (momentum form) and running integrals
B_PX, B_PY, B_H, B_X, B_Y, B_PSI, B_WORK, B_THRUST, B_ARC, B_PSIINT = range(10)
N_BODY = 10

# ----------------------------------------------------------------------------------------------
# the scratch vector ``tmp`` of one design (fins i = 0, 1)
#: cos/sin of gamma and Lambda of fin i at the current stage: ``tmp[T_TRIG + 4 i + K_*]``
T_TRIG = 0
K_CG, K_SG, K_CL, K_SL = range(4)
#: (gamma, gamma_dot, Lambda, Lambda_dot) of fin i for a stop-moment evaluation:
#: ``tmp[T_KIN + 4 i + J_*]`` (written by ``store_fin_kin``)
T_KIN = 16
J_G, J_GD, J_L, J_LD = range(4)
#: servo rate gamma_dot of fin i at the current stage: ``tmp[T_GD + i]``
T_GD = 24
#: stage state of the fins (Lambda, Lambda_dot) and of the body, inside a step
T_LAM = 40
T_LD = 42
T_YS = 44                      # N_BODY floats
#: the ETDRK4 stage-2 state ``a`` of fin i: ``tmp[T_A + 2 i + (0, 1)]``
T_A = 54
#: the body state interpolated inside a step (lift-off bisection), N_BODY floats
T_YI = 64
#: one fin's loads: ``tmp[T_LOADS + L_*]``, then the eight quadrature sums ``tmp[T_SUMS + S_*]``
T_LOADS = 80
L_FX, L_FY, L_FEATHER, L_POWER, L_MCM = range(5)
N_LOADS = 5
T_SUMS = T_LOADS + N_LOADS
S_1, S_R, S_C, S_RR, S_RC, S_CC, S_CN, S_V2 = range(8)
N_SUMS = 8
#: length of ``tmp``
N_TMP = 112

#: the parts of one design's scratch tuple (``step.new_work``)
W_FY, W_Y, W_F, W_N, W_TMP, W_G, W_COEF, W_EXPM = range(8)


def scratch_layout() -> dict[str, tuple[int, int]]:
    """``{region: (start, stop)}`` of ``tmp``; used by the tests to prove no two regions overlap."""
    return {"trig": (T_TRIG, T_TRIG + 8), "kin": (T_KIN, T_KIN + 8), "gd": (T_GD, T_GD + 2),
            "gdd": (26, 28),
            "lam": (T_LAM, T_LAM + 2), "ld": (T_LD, T_LD + 2), "ys": (T_YS, T_YS + N_BODY),
            "a": (T_A, T_A + 4), "yi": (T_YI, T_YI + N_BODY),
            "loads": (T_LOADS, T_LOADS + N_LOADS), "sums": (T_SUMS, T_SUMS + N_SUMS)}

# appended by the extrapolated transient (.periodic, .turning): output ``settle_replayed``, the
# settling cycles the body was replayed over before the window start was predicted (K where it
# was replayed to the window; 0 on the steady path; NaN where the body was not replayed)
OUT_NAMES = OUT_NAMES + ("settle_replayed",)
R_REPLAY = len(OUT_NAMES) - 1
N_OUT = len(OUT_NAMES)
#: ``O_METHOD`` value (appended): the shortcuts, with every transient replayed in full to the
#: window start (no extrapolated transient): the twin the tests compare METHOD_AUTO with
METHOD_REPLAY = 2

# ----------------------------------------------------------------------------------------------
# the fin options of issue 10 (DESIGN §7 items 1-3), appended so every index above is unchanged
#: appended parameter columns (:func:`.table.design_table` fills them from
#: :mod:`labriform.planform`; the paper's fin has ``planform = 0``, ``s_cen2 = S``,
#: ``c_cen2 = C`` and zeros elsewhere, and its kernels take exactly the paper's branches):
#:
#: ``planform``: :data:`PLAN_RECTANGLE` .. :data:`PLAN_TABLE`; ``C_root``, ``C_tip`` [m];
#: ``Q2f, Q3f, Q2ccf``: the planform integrals ``int c (l1+s)^2 ds``, ``int c (l1+s)^3 ds``,
#: ``int (l1+s)^2 c^2/2 ds`` of the power stroke's closed form
#: (:func:`labriform.planform.locked_terms_of`); ``s_cen2, c_cen2``: twice the area centroid
#: ``(s_c, c_c)`` [m] (the fin-centre kernel takes the centre at half of each, so the rectangle's
#: ``(S, C)`` gives eq 14's ``(S/2, C/2)`` exactly); ``gam_D`` [kg m^2], ``gam_J`` [kg m^2]: the
#: feathering equation's servo-axis forcing ``-gam_D gamma_ddot cos L + gam_J gamma_dot^2 sin L
#: cos L`` (:func:`.loads.axis_moment`); ``strip_A1`` [kg m], ``strip_A2h`` [kg m]: the strip
#: water's momentum along n, ``-(gamma_dot cos L strip_A1 + Lambda_dot strip_A2h)``;
#: ``strip_E`` [kg m^2], ``strip_D`` [kg m^2]: its angular impulse about the servo axis,
#: ``cos L (gamma_dot cos L strip_E + Lambda_dot strip_D)`` (:func:`.loads.strip_momentum`);
#: ``strip_B4`` [kg m^2]: ``int rho pi c^4/16 ds``, for the water's moment on the body under
#: ``body_moment = "full"`` (:func:`.loads.strip_moment_correction`); ``spin_ss``, ``spin_cc``,
#: ``spin_sc`` [kg m^2]: the solid plate's second moments about its centre of mass,
#: ``sigma int int (s - s_c)^2, (c - c_c)^2, (s - s_c)(c - c_c) dA`` (``fin_inertia = "full"``
#: only, else 0), for its spin's angular momentum about the body's z under ``body_moment =
#: "full"`` (:func:`.loads.plate_spin`).
#: ``n_table``: the number of points of a ``table`` planform, whose ``(s_k, c_k)`` [m] follow the
#: named columns, ``prm[N_PARAM + 2 k], prm[N_PARAM + 2 k + 1]`` (a table is fixed per map, so
#: every row of a map has the same width); 0 for the other planforms.
#: The column ``m_p`` is the mass carried at the area centroid: the effective ``m_p`` (paper's
#: lumped reading) or the solid ``m_p - m_a`` (``fin_added_mass = "strip"``); ``I_p`` is always
#: the total feathering inertia (solid + water), so the ETD linear part is unchanged.
PARAM_NAMES = PARAM_NAMES + ("planform", "C_root", "C_tip", "Q2f", "Q3f", "Q2ccf", "s_cen2",
                             "c_cen2", "gam_D", "gam_J", "strip_A1", "strip_A2h", "strip_E",
                             "strip_D", "strip_B4", "spin_ss", "spin_cc", "spin_sc",
                             "n_table")
(P_PLAN, P_CROOT, P_CTIP, P_Q2F, P_Q3F, P_Q2CCF, P_SC2, P_CC2, P_GD, P_GJ, P_SA1, P_SA2H,
 P_SE, P_SD, P_SB4, P_JSS, P_JCC, P_JSC, P_NTABLE) = range(N_PARAM, len(PARAM_NAMES))
N_PARAM = len(PARAM_NAMES)
PLAN_RECTANGLE, PLAN_TRAPEZOID, PLAN_ELLIPSE, PLAN_TABLE = 0, 1, 2, 3
#: appended options: ``fin_added_mass`` (:data:`FINADD_NONE`, :data:`FINADD_STRIP`) and the
#: resolved ``fin_inertia`` (:data:`FININ_PAPER`, :data:`FININ_FULL`)
O_FINADD, O_FININERTIA = N_OPT, N_OPT + 1
N_OPT = N_OPT + 2
FINADD_NONE, FINADD_STRIP = 0, 1
FININ_PAPER, FININ_FULL = 0, 1
#: gamma_ddot of fin i at the current stage: ``tmp[T_GDD + i]`` (free slots of the scratch)
T_GDD = 26
