"""``labriform design``: a joint's K_S and K_D from material and geometry (eq 33,
:mod:`labriform.flexure`) and the swimming metrics of the paper's robot fitted with it.

``design --material FLX980 --depth-mm 1.0``.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..params import FeatheringJoint, ParameterError
from .common import add_design_arguments, design_from_args, jsonable, print_metrics

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``design`` subcommand."""
    d = subparsers.add_parser(
        "design", help="joint stiffness from material and geometry (eq 33) and the swimming "
                       "metrics with that joint",
        description="K_S = E d h^3 / (12 l), K_D = kappa K_S, with E and kappa of the material "
                    "back-computed from the paper's identified joints (FLX980 from JF1, DM9850 "
                    "from JF4); then forward swimming of the paper's robot with that joint.")
    d.add_argument("--material", default="FLX980", help="FLX980 (default) or DM9850")
    d.add_argument("--depth-mm", type=float, default=0.5,
                   help="joint depth l [mm] (paper: 0.5, 1.0, 1.5; default 0.5)")
    d.add_argument("--width-mm", type=float, default=4.0, help="joint width d [mm] (default 4)")
    d.add_argument("--thickness-mm", type=float, default=1.0,
                   help="joint thickness h [mm] (default 1)")
    add_design_arguments(d)
    d.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="fast: batched kernel (default); reference: scipy solve_ivp")
    d.add_argument("--no-swim", action="store_true", help="only the joint, no simulation")
    d.set_defaults(func=_run_design)



def _run_design(args) -> int:
    from .. import flexure

    if getattr(args, "joint", None):
        raise ParameterError("design: --joint is not used here; the joint is designed from "
                             "--material and --depth-mm")
    for name in ("depth_mm", "width_mm", "thickness_mm"):
        v = getattr(args, name)
        if v is None or not math.isfinite(v) or v <= 0:
            raise ParameterError(f"--{name.replace('_', '-')} = {v!r} is invalid: must be a "
                                 "finite number > 0 (mm)")
    try:
        material = {m.upper(): m for m in flexure.MATERIALS}.get(str(args.material).upper(),
                                                                args.material)
        jd = flexure.joint_design(material, args.depth_mm * 1e-3, args.width_mm * 1e-3,
                                 args.thickness_mm * 1e-3)
    except ValueError as e:
        raise ParameterError(str(e)) from None
    fish, gait, options = design_from_args(args)
    name = jd.paper_joint or f"{jd.material.name} {args.depth_mm:g} mm"
    fish = replace(fish, joint=FeatheringJoint(K_S=jd.K_S, K_D=jd.K_D, name=name))
    joint_info = jd.as_dict()
    if args.json:
        out = {"joint": joint_info}
        if not args.no_swim:
            out["gait"] = {"freq_hz": gait.frequency,
                           "amplitude_deg": math.degrees(gait.amplitude), "pr": gait.pr}
            out["metrics"] = _swim(fish, gait, options, args.engine)
        import json
        print(json.dumps(jsonable(out), indent=2))
        return 0
    m = jd.material
    print(f"joint: {m.name}, depth l = {args.depth_mm:g} mm, width d = {args.width_mm:g} mm, "
          f"thickness h = {args.thickness_mm:g} mm"
          + (f"  (= paper joint {jd.paper_joint})" if jd.paper_joint else ""))
    print(f"  {'E (back-computed)':<24} {m.E / 1e6:>10.4g} MPa")
    print(f"  {'kappa = K_D/K_S':<24} {m.kappa:>10.4g} s")
    print(f"  {'K_S = E d h^3 / (12 l)':<24} {jd.K_S:>10.4g} N m/rad")
    print(f"  {'K_D = kappa K_S':<24} {jd.K_D:>10.4g} N m s/rad")
    print(f"  material source: {m.source}")
    if not args.no_swim:
        metrics = _swim(fish, gait, options, args.engine)
        print_metrics(metrics, False,
                      f"swim: f = {gait.frequency:g} Hz, amplitude = "
                      f"{math.degrees(gait.amplitude):g} deg, P/R = {gait.pr:g}; stopper "
                      f"{options.stopper}, flow {options.flow}, aoa {options.aoa}")
    return 0


def _swim(fish, gait, options, engine: str) -> dict:
    from ..designspace import METRICS
    from ..sweep import evaluate_points
    ds = evaluate_points({}, fish=fish, gait=gait, options=options, experiment="forward",
                         engine=engine)
    return {k: float(ds[k].values[0]) for k in METRICS["forward"]}
