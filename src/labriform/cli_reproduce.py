"""``labriform reproduce`` and ``labriform design`` subcommands (loaded by :mod:`labriform.cli`).

``reproduce --out DIR`` runs every study of the paper (figs 8–16, Table 2, the model-option
comparison) and writes figures, data, ``table2.csv`` and the HTML report ``DIR/index.html``;
progress goes to stderr. ``design --material FLX980 --depth-mm 1.0`` computes a joint's K_S and
K_D by eq 33 and the swimming metrics of the paper's robot fitted with it.
"""

from __future__ import annotations

import math
import shlex
import sys
import time
from dataclasses import replace

from .params import FeatheringJoint, ParameterError

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``reproduce`` and ``design`` subcommands."""
    from .cli import add_design_arguments

    p = subparsers.add_parser(
        "reproduce", help="regenerate every result of the paper (figs 8-16, Table 2) and an "
                          "HTML report of which findings the model reproduces",
        description="Run all of the paper's studies with the fast engine and write DIR/fig08.png "
                    "... fig16.png (and .svg), each study's data as netCDF, DIR/table2.csv, "
                    "DIR/findings.json and the report DIR/index.html.")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids (a preview in seconds; findings on few points)")
    p.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="fast: batched kernel (default); reference: scipy, very slow")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="model option for every study, e.g. stopper=contact (repeatable); the "
                        "option comparison varies stopper and flow around these")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=_run_reproduce)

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


# ---------------------------------------------------------------------------- reproduce

class _StderrProgress:
    """Progress lines on stderr: each stage's start, every ~10 % and its end."""

    def __init__(self, stream=None):
        from .studies.reproduce import STAGES
        self.stages = STAGES
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.last: dict[str, int] = {}

    def __call__(self, stage: str, done: int, total: int) -> None:
        el = time.perf_counter() - self.t0
        if total < 0:
            print(f"[{el:6.1f} s] {stage}: {self.stages.get(stage, '')}", file=self.stream,
                  flush=True)
            return
        step = max(1, total // 10)
        if done == total or done - self.last.get(stage, 0) >= step:
            self.last[stage] = done
            print(f"[{el:6.1f} s] {stage}: {done}/{total} designs", file=self.stream,
                  flush=True)


def _run_reproduce(args) -> int:
    from .io import apply_option
    from .params import ModelOptions
    from .studies import FULL, QUICK, run_all, write_outputs

    options = ModelOptions()
    for item in args.option:
        if "=" not in item:
            raise ParameterError(f"--option {item!r} is invalid: expected KEY=VALUE, e.g. "
                                 "stopper=contact")
        k, v = (s.strip() for s in item.split("=", 1))
        options = apply_option(options, k, v)
    resolution = QUICK if args.quick else FULL
    progress = None if args.quiet else _StderrProgress()
    t0 = time.perf_counter()
    run = run_all(resolution, options=options, engine=args.engine, progress=progress)
    command = " ".join(["labriform reproduce --out", shlex.quote(str(args.out))]
                       + (["--quick"] if args.quick else [])
                       + ([f"--engine {args.engine}"] if args.engine != "fast" else [])
                       + [f"--option {shlex.quote(o)}" for o in args.option])
    write_outputs(run, args.out, command=command)
    el = time.perf_counter() - t0
    if not args.quiet:
        print(f"[{el:6.1f} s] wrote {args.out}/index.html — the model reproduces "
              f"{run.n_reproduced} of {run.n_evaluated} findings", file=sys.stderr)
    print(f"{args.out}/index.html")
    return 0


# ---------------------------------------------------------------------------- design

def _run_design(args) -> int:
    from . import design
    from .cli import design_from_args, jsonable, print_metrics

    if getattr(args, "joint", None):
        raise ParameterError("design: --joint is not used here; the joint is designed from "
                             "--material and --depth-mm")
    for name in ("depth_mm", "width_mm", "thickness_mm"):
        v = getattr(args, name)
        if v is None or not math.isfinite(v) or v <= 0:
            raise ParameterError(f"--{name.replace('_', '-')} = {v!r} is invalid: must be a "
                                 "finite number > 0 (mm)")
    try:
        material = {m.upper(): m for m in design.MATERIALS}.get(str(args.material).upper(),
                                                                args.material)
        jd = design.joint_design(material, args.depth_mm * 1e-3, args.width_mm * 1e-3,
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
    from .sweep import METRICS, evaluate_points
    ds = evaluate_points({}, fish=fish, gait=gait, options=options, experiment="forward",
                         engine=engine)
    return {k: float(ds[k].values[0]) for k in METRICS["forward"]}
