"""Flexure (eq 33): torsional stiffness of the flexible feathering joint from material and geometry.

Behbahani & Tan 2016, section 5, eq 33::

    K_S = E d h^3 / (12 l),        K_D = kappa K_S

with ``E`` the Young's modulus of the flexible material [Pa], ``d`` the joint width [m], ``h``
its thickness [m] and ``l`` its depth (the gap opposite the stopper) [m]. ``kappa`` [s] is the
damping-to-stiffness ratio of the material, assumed independent of geometry (paper section 5).

The paper does not print E or kappa. The material presets below are *back-computed* from the
joints the paper identified (section 4.2 and 5): FLX980 from JF1 (depth 0.5 mm,
K_S = 1.31e-4 N m, K_D = 4.64e-5 N m s) and DM9850 from JF4 (depth 0.5 mm, K_S = 0.0018 N m,
K_D = 0.0064 N m s), with the paper's width 4 mm and thickness 1 mm. They reproduce those joints
exactly by construction and are not independent measurements of the materials.

This module is pure (floats in, floats out) and imports nothing from the rest of labriform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "JOINT_WIDTH",
    "JOINT_THICKNESS",
    "Material",
    "MATERIALS",
    "FLX980",
    "DM9850",
    "spring_constant",
    "material_preset",
    "joint_coefficients",
    "depth_for_spring_constant",
    "PAPER_JOINTS",
    "paper_joint_coefficients",
    "JointDesign",
    "joint_design",
    "natural_frequency",
    "damping_ratio",
]

JOINT_WIDTH = 4.0e-3  # m — joint width d, paper section 2 ("all joints have width of 4 mm")
JOINT_THICKNESS = 1.0e-3  # m — joint thickness h, paper section 2 ("thickness of 1 mm")


def _positive(name: str, value: float, unit: str) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} = {value!r} is invalid: must be a finite number > 0 ({unit})")
    return value


def spring_constant(E: float, depth: float, width: float = JOINT_WIDTH,
                    thickness: float = JOINT_THICKNESS) -> float:
    """Torsional spring constant of a rectangular flexure, eq 33.

    Parameters
    ----------
    E : float
        Young's modulus of the flexible material [Pa].
    depth : float
        Joint depth ``l`` [m].
    width, thickness : float
        Joint width ``d`` and thickness ``h`` [m] (paper: 4 mm and 1 mm).

    Returns
    -------
    float
        ``K_S = E d h^3 / (12 l)`` [N m / rad].
    """
    E = _positive("E", E, "Pa")
    depth = _positive("depth", depth, "m")
    width = _positive("width", width, "m")
    thickness = _positive("thickness", thickness, "m")
    return E * width * thickness**3 / (12.0 * depth)


@dataclass(frozen=True)
class Material:
    """A flexible joint material for eq 33.

    Attributes
    ----------
    name : str
        Printer material name.
    E : float
        Young's modulus [Pa] — back-computed from a paper joint (see module docstring).
    kappa : float
        Damping-to-stiffness ratio ``K_D / K_S`` [s] — back-computed likewise.
    source : str
        Where the numbers come from.
    """

    name: str
    E: float
    kappa: float
    source: str = ""

    def __post_init__(self) -> None:
        _positive(f"Material({self.name}).E", self.E, "Pa")
        _positive(f"Material({self.name}).kappa", self.kappa, "s")

    @classmethod
    def from_joint(cls, name: str, K_S: float, K_D: float, depth: float,
                   width: float = JOINT_WIDTH, thickness: float = JOINT_THICKNESS,
                   source: str = "") -> "Material":
        """Back-compute E and kappa from an identified joint by inverting eq 33."""
        K_S = _positive("K_S", K_S, "N m")
        K_D = _positive("K_D", K_D, "N m s")
        E = 12.0 * depth * K_S / (width * thickness**3)
        return cls(name=name, E=E, kappa=K_D / K_S, source=source)


# Behbahani & Tan 2016, section 4.2: JF1 (FLX980, depth 0.5 mm) K_S = 1.31e-4 N m, K_D = 4.64e-5 N m s
FLX980 = Material.from_joint(
    "FLX980", K_S=1.31e-4, K_D=4.64e-5, depth=0.5e-3,
    source="back-computed from JF1 (paper section 4.2) with eq 33, d = 4 mm, h = 1 mm, l = 0.5 mm")
# Behbahani & Tan 2016, section 5: JF4 (DM9850, depth 0.5 mm) K_S = 0.0018 N m, K_D = 0.0064 N m s
DM9850 = Material.from_joint(
    "DM9850", K_S=0.0018, K_D=0.0064, depth=0.5e-3,
    source="back-computed from JF4 as printed (paper section 5) with eq 33, d = 4 mm, h = 1 mm, "
           "l = 0.5 mm; its kappa is ten times FLX980's, possibly a misprint of K_D = 6.4e-4")

MATERIALS: dict[str, Material] = {m.name: m for m in (FLX980, DM9850)}


def material_preset(material: Material | str) -> Material:
    """A :class:`Material` itself, or the preset of that name (``"FLX980"``, ``"DM9850"``)."""
    if isinstance(material, Material):
        return material
    try:
        return MATERIALS[material]
    except (KeyError, TypeError):
        raise ValueError(f"unknown material {material!r}; valid choices: "
                         f"{', '.join(MATERIALS)}") from None


def joint_coefficients(material: Material | str, depth: float, width: float = JOINT_WIDTH,
                       thickness: float = JOINT_THICKNESS) -> tuple[float, float]:
    """``(K_S, K_D)`` of a joint of the given material and geometry (eq 33, ``K_D = kappa K_S``).

    ``material`` is a :class:`Material` or the name of a preset (``"FLX980"``, ``"DM9850"``).
    """
    material = material_preset(material)
    K_S = spring_constant(material.E, depth, width, thickness)
    return K_S, material.kappa * K_S


def depth_for_spring_constant(material: Material | str, K_S: float, width: float = JOINT_WIDTH,
                              thickness: float = JOINT_THICKNESS) -> float:
    """Joint depth ``l`` [m] that gives the spring constant ``K_S`` [N m] (eq 33 inverted)."""
    material = material_preset(material)
    K_S = _positive("K_S", K_S, "N m")
    width = _positive("width", width, "m")
    thickness = _positive("thickness", thickness, "m")
    return material.E * width * thickness**3 / (12.0 * K_S)


#: The paper's four printed joints (section 2): name -> (material, depth [m]); all have the
#: width 4 mm and thickness 1 mm of :data:`JOINT_WIDTH`, :data:`JOINT_THICKNESS`.
PAPER_JOINTS: dict[str, tuple[str, float]] = {
    "JF1": ("FLX980", 0.5e-3),
    "JF2": ("FLX980", 1.0e-3),
    "JF3": ("FLX980", 1.5e-3),
    "JF4": ("DM9850", 0.5e-3),
}


def paper_joint_coefficients(name: str) -> tuple[float, float]:
    """``(K_S, K_D)`` of the paper joint ``name`` (``"JF1"``..``"JF4"``) from its geometry, eq 33.

    JF1 and JF4 give back the identified values exactly (the materials are back-computed from
    them); JF2 and JF3 are the paper's eq-33 predictions (section 5).
    """
    try:
        material, depth = PAPER_JOINTS[name]
    except KeyError:
        raise ValueError(f"unknown paper joint {name!r}; valid choices: "
                         f"{', '.join(PAPER_JOINTS)}") from None
    return joint_coefficients(material, depth)


@dataclass(frozen=True)
class JointDesign:
    """A flexible joint designed from material and geometry (eq 33), all SI.

    Attributes
    ----------
    material : Material
    depth, width, thickness : float
        Joint depth ``l``, width ``d`` and thickness ``h`` [m].
    K_S : float
        Spring constant [N m / rad].
    K_D : float
        Damper constant ``kappa K_S`` [N m s / rad].
    paper_joint : str or None
        The name of the paper joint (``"JF1"``..``"JF4"``) with this material and geometry, if any.
    """

    material: Material
    depth: float
    width: float
    thickness: float
    K_S: float
    K_D: float
    paper_joint: str | None = None

    def as_dict(self) -> dict[str, float | str | None]:
        """Plain SI values for JSON and tables."""
        return {"material": self.material.name, "E_pa": self.material.E,
                "kappa_s": self.material.kappa, "depth_m": self.depth, "width_m": self.width,
                "thickness_m": self.thickness, "K_S": self.K_S, "K_D": self.K_D,
                "paper_joint": self.paper_joint}


def joint_design(material: Material | str, depth: float, width: float = JOINT_WIDTH,
                 thickness: float = JOINT_THICKNESS) -> JointDesign:
    """Design a joint: eq 33 for ``K_S``, ``K_D = kappa K_S``, and which paper joint it is."""
    material = material_preset(material)
    K_S, K_D = joint_coefficients(material, depth, width, thickness)  # validates the geometry
    depth, width, thickness = float(depth), float(width), float(thickness)
    match = None
    for name, (mat, d) in PAPER_JOINTS.items():
        if (mat == material.name and math.isclose(d, depth, rel_tol=1e-9)
                and math.isclose(width, JOINT_WIDTH, rel_tol=1e-9)
                and math.isclose(thickness, JOINT_THICKNESS, rel_tol=1e-9)):
            match = name
    return JointDesign(material, depth, width, thickness, K_S, K_D, match)


def natural_frequency(K_S: float, I_p: float) -> float:
    """Undamped natural frequency of the fin on its joint, ``sqrt(K_S / I_p) / (2 pi)`` [Hz].

    ``I_p`` is the fin's effective feathering inertia [kg m^2] (Table 1: 3.32e-6); the
    hydrodynamic moment is left out, so this is the joint's own time scale (eq 17 with
    ``M_hp = 0``).
    """
    K_S = _positive("K_S", K_S, "N m")
    I_p = _positive("I_p", I_p, "kg m^2")
    return math.sqrt(K_S / I_p) / (2.0 * math.pi)


def damping_ratio(K_S: float, K_D: float, I_p: float) -> float:
    """Damping ratio ``K_D / (2 sqrt(K_S I_p))`` of the joint (eq 17 with ``M_hp = 0``) [1].

    Above 1 the fin creeps back to its stopper without overshoot, with the slow time
    constant tending to ``K_D / K_S = kappa`` as the ratio grows.
    """
    K_S = _positive("K_S", K_S, "N m")
    I_p = _positive("I_p", I_p, "kg m^2")
    K_D = float(K_D)
    if not math.isfinite(K_D) or K_D < 0:
        raise ValueError(f"K_D = {K_D!r} is invalid: must be a finite number >= 0 (N m s)")
    return K_D / (2.0 * math.sqrt(K_S * I_p))
