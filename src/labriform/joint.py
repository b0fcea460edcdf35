"""Feathering joint: torsion spring, damper and the mechanical stopper (eqs 14–17).

Equation of motion (eq 17 with DESIGN §3 item 5)::

    I_p Lambda_ddot = m . M_hp - K_S Lambda - K_D Lambda_dot

As printed, eq 17 reads ``M_hp + M_(S+D) = -I_p Lambda_ddot``, which with eq 16's restoring
spring ``-K_S Lambda`` would push the fin away from rest. Lambda is a right-hand rotation about
``+m`` (``dp/dLambda = -n``), so the moment that accelerates Lambda is ``+m . M_hp`` and the
spring and damper oppose it; this is the only stable reading and the one implemented.

Stopper (DESIGN §3 item 6): Lambda >= 0 is a one-sided constraint. A fin on the stop stays
there while the net moment pushes it on (:func:`held`); an impact is perfectly inelastic
(:func:`impact`). With ``stopper="reset"`` (default) the fin is in addition set to
Lambda = Lambda_dot = 0 at the start of every power stroke and held until the recovery starts.
The optional upper stop ``max_feathering`` (fabrication limit, section 4.4) works the same way.

Units: rad, rad/s, N m, kg m^2.

:func:`held` and :func:`feathering_moment` take plain numbers; the fast engine compiles them
from this source (:mod:`labriform.engine.fast.jit`).
"""

from __future__ import annotations

from .params import FeatheringJoint, Fin

__all__ = ["FREE", "AT_STOP", "AT_LIMIT", "feathering_acceleration", "net_moment",
           "feathering_moment", "held",
           "impact_energy", "joint_energy", "HOLD_TOL"]

# discrete contact modes of one fin
FREE = 0  #: feathering freely, Lambda > 0 (or leaving the stop)
AT_STOP = 1  #: held on the stopper at Lambda = 0
AT_LIMIT = 2  #: held on the optional upper stop at Lambda = max_feathering

#: N m — a held fin lifts off only once the net moment exceeds this. It keeps a fin whose moment
#: is identically zero (a resting fin in still water) on its stop instead of chattering, and is
#: eight orders below the moments of the paper's fins (~1e-5 N m).
HOLD_TOL = 1e-13


def net_moment(feather_moment: float, Lam: float, Ldot: float, joint: FeatheringJoint) -> float:
    """``m . M_hp - K_S Lambda - K_D Lambda_dot`` [N m]: the moment accelerating Lambda (eq 17)."""
    return feathering_moment(feather_moment, Lam, Ldot, joint.K_S, joint.K_D)


def feathering_moment(feather_moment: float, Lam: float, Ldot: float, K_S: float,
                      K_D: float) -> float:
    """:func:`net_moment` on plain floats: ``K_S`` [N m/rad], ``K_D`` [N m s/rad] (eqs 16–17)."""
    return feather_moment - K_S * Lam - K_D * Ldot


def feathering_acceleration(feather_moment: float, Lam: float, Ldot: float,
                            joint: FeatheringJoint, fin: Fin) -> float:
    """``Lambda_ddot`` [rad/s^2] of a free fin, eq 17 (DESIGN §3 item 5)."""
    return net_moment(feather_moment, Lam, Ldot, joint) / fin.I_p


def held(mode: int, moment_at_stop: float) -> bool:
    """Whether a fin on a stop stays there: the net moment at rest pushes it onto the stop.

    ``moment_at_stop`` is :func:`net_moment` evaluated with the fin at the stop and at rest.
    On the stopper (Lambda = 0) the fin is held while that moment is <= 0; on the upper stop
    while it is >= 0.
    """
    if mode == AT_STOP:
        return moment_at_stop <= HOLD_TOL
    if mode == AT_LIMIT:
        return moment_at_stop >= -HOLD_TOL
    return False


def impact_energy(Ldot: float, fin: Fin) -> float:
    """Kinetic energy [J] lost in a perfectly inelastic impact on a stop, ``1/2 I_p Lambda_dot^2``."""
    return 0.5 * fin.I_p * Ldot * Ldot


def joint_energy(Lam: float, Ldot: float, joint: FeatheringJoint, fin: Fin) -> float:
    """Feathering kinetic plus spring energy ``1/2 I_p Lambda_dot^2 + 1/2 K_S Lambda^2`` [J]."""
    return 0.5 * fin.I_p * Ldot * Ldot + 0.5 * joint.K_S * Lam * Lam
