"""``labriform design``: a joint's K_S and K_D from material and geometry (eq 33,
:mod:`labriform.flexure`) and the swimming metrics of the paper's robot fitted with it.

``design --material FLX980 --depth-mm 1.0``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..designspace import STATUS, bound, format_value, metric_status, valid_mask
from ..params import FeatheringJoint, ParameterError
from .common import add_design_arguments, design_from_args, jsonable, print_metrics

__all__ = ["register", "GEOMETRY"]


class _Geometry:
    """The valid range of a joint dimension [mm] (eq 33): 0.05-50 mm, the joints a 3-D
    printer makes for a fin this size (the paper's: depth 0.5-1.5, width 4, thickness 1)."""

    def __init__(self, flag: str, lo: float = 0.05, hi: float = 50.0):
        self.flag, self.lo, self.hi = flag, lo, hi

    def check(self, v) -> float:
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        if not (math.isfinite(x) and self.lo <= x <= self.hi):
            shown = v if isinstance(v, str) and v and " " not in v else format_value(v)
            raise ParameterError(f"{self.flag} {shown} is invalid: must be a number in "
                                 f"[{self.lo:g}, {self.hi:g}] mm")
        return x


#: joint geometry flags -> their range
GEOMETRY = {"depth_mm": _Geometry("--depth-mm"), "width_mm": _Geometry("--width-mm"),
            "thickness_mm": _Geometry("--thickness-mm")}


def register(subparsers) -> None:
    """Add the ``design`` subcommand."""
    d = subparsers.add_parser(
        "design", help="joint stiffness from material and geometry (eq 33) and the swimming "
                       "metrics with that joint",
        description="K_S = E d h^3 / (12 l), K_D = kappa K_S, with E and kappa of the material "
                    "back-computed from the paper's identified joints (FLX980 from JF1, DM9850 "
                    "from JF4); then forward swimming of the paper's robot with that joint.")
    d.add_argument("--material", default="FLX980", help="FLX980 (default) or DM9850")
    d.add_argument("--depth-mm", default=0.5,
                   help="joint depth l [mm] (paper: 0.5, 1.0, 1.5; default 0.5)")
    d.add_argument("--width-mm", default=4.0, help="joint width d [mm] (default 4)")
    d.add_argument("--thickness-mm", default=1.0,
                   help="joint thickness h [mm] (default 1)")
    add_design_arguments(d)
    d.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="fast: batched kernel (default); reference: scipy solve_ivp")
    d.add_argument("--no-swim", action="store_true", help="only the joint, no simulation")
    d.set_defaults(func=_run_design)



def _run_design(args) -> int:
    from .. import flexure

    if getattr(args, "joint", None) is not None:
        raise ParameterError("design: --joint is not used here; the joint is designed from "
                             "--material and --depth-mm")
    for name, b in GEOMETRY.items():
        setattr(args, name, b.check(getattr(args, name)))
    try:
        material = {m.upper(): m for m in flexure.MATERIALS}.get(str(args.material).upper(),
                                                                args.material)
        jd = flexure.joint_design(material, args.depth_mm * 1e-3, args.width_mm * 1e-3,
                                 args.thickness_mm * 1e-3)
    except ValueError as e:
        raise ParameterError(str(e)) from None
    for k in ("K_S", "K_D"):  # the designed joint must lie in the bounds table too
        if not valid_mask(k, getattr(jd, k)):
            raise ParameterError(f"design: --depth-mm {args.depth_mm:g}, --width-mm "
                                 f"{args.width_mm:g}, --thickness-mm {args.thickness_mm:g} give "
                                 f"{k} = {getattr(jd, k):.4g}, outside its valid range "
                                 f"({bound(k).range_text()})")
    fish, gait, options = design_from_args(args)
    name = jd.paper_joint or f"{jd.material.name} {args.depth_mm:g} mm"
    fish = replace(fish, joint=FeatheringJoint(K_S=jd.K_S, K_D=jd.K_D, name=name))
    joint_info = jd.as_dict()
    if args.json:
        out = {"joint": joint_info}
        if not args.no_swim:
            out["gait"] = {"freq_hz": gait.frequency,
                           "amplitude_deg": math.degrees(gait.amplitude), "pr": gait.pr}
            out["metrics"], out["status"] = _swim(fish, gait, options, args.engine)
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
        metrics, status = _swim(fish, gait, options, args.engine)
        print_metrics(metrics, False, status=status, header=
                      f"swim: f = {gait.frequency:g} Hz, amplitude = "
                      f"{math.degrees(gait.amplitude):g} deg, P/R = {gait.pr:g}; stopper "
                      f"{options.stopper}, flow {options.flow}, aoa {options.aoa}")
    return 0


def _swim(fish, gait, options, engine: str) -> dict:
    from ..designspace import METRICS
    from ..sweep import evaluate_points
    ds = evaluate_points({}, fish=fish, gait=gait, options=options, experiment="forward",
                         engine=engine)
    metrics = {k: float(ds[k].values[0]) for k in METRICS["forward"]}
    if "status" in ds:
        code = int(np.asarray(ds["status"].values).ravel()[0])
    else:
        code = int(metric_status("forward", {k: np.array([v]) for k, v in metrics.items()})[0])
    return metrics, STATUS[code][0]
