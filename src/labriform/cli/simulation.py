"""The runner of the three simulation commands (``swim``, ``turn``, ``anchored``), which differ
only in the experiment they run (:data:`labriform.designspace.EXPERIMENTS`).

The fast engine is the default (it covers every option; agreement with the reference path is
stated and tested in :mod:`labriform.engine.fast`); ``--engine reference`` runs the scipy
path, ``--check`` runs both and prints their difference, and ``--plot`` draws the reference
path's time series whatever the engine. On a fresh install (the fast engine's kernels not yet
in numba's cache) the default answers at once from the reference path's quick setting
(:data:`labriform.engine.reference.QUICK`) while the kernels compile in a background process
for the next command, and says so on stderr; ``--engine fast`` waits for the compile, which
is announced, never silent.
"""

from __future__ import annotations

import inspect
import math
import sys
import threading
import time

from ..designspace import STATUS, STATUS_CODES
from ..designspace import experiment as experiment_spec
from ..params import ParameterError
from .common import add_design_arguments, design_from_args, print_metrics

__all__ = ["add_simulation_command", "header"]


def _fin_text(fin, options) -> str:
    """The fin's options (DESIGN §7 items 1-4) in a few words; empty for the paper's fin."""
    parts = []
    if fin.planform == "trapezoid":
        parts.append(f"trapezoid {100 * fin.C_root:g} -> {100 * fin.C_tip:g} cm")
    elif fin.planform == "ellipse":
        parts.append(f"ellipse (root {100 * fin.C_root:g} cm)")
    elif fin.planform == "table":
        parts.append(f"chord table ({len(fin.chord_table)} points)")
    if fin.areal_density > 0:
        parts.append(f"{fin.areal_density:g} kg/m^2")
    if options.fin_segments:
        parts.append(f"{options.fin_segments} segments, E_f = {fin.E_f:.3g} Pa, "
                     f"h_f = {1000 * fin.h_f:g} mm")
    if options.fin_added_mass != "none":
        parts.append(f"{options.fin_added_mass} added mass")
    if options.resolved_fin_inertia() != "paper" and not options.fin_segments:
        parts.append(f"{options.resolved_fin_inertia()} inertia")
    return ", ".join(parts)


def header(fish, gait, options, what: str) -> str:
    j = fish.joint
    js = getattr(j, "name", "custom")
    if hasattr(j, "K_S"):
        js += f" (K_S = {j.K_S:.3g} N m, K_D = {j.K_D:.3g} N m s)"
    text = (f"{what}: joint {js}, f = {gait.frequency:g} Hz, amplitude = "
            f"{math.degrees(gait.amplitude):g} deg, P/R = {gait.pr:g}; stopper {options.stopper}, "
            f"aoa {options.aoa}, flow {options.flow}, body moment {options.body_moment}")
    fin_text = _fin_text(fish.fin, options)
    if fin_text:  # the paper's fin says nothing (the line stays as it always was)
        text += f"; fin {fin_text}"
    fl = fish.fluid
    if fl.has_current or options.body_lift != "auto":
        # the current in cm/s (an edge unit) and the body-lift reading it resolved to
        text += (f"; current ({100 * fl.current_x:g}, {100 * fl.current_y:g}) cm/s, body lift "
                 f"{options.resolved_body_lift(fl)}")
    return text


def _announce_compile():
    """Start a stderr notice that appears if loading the fast engine takes more than 1.5 s
    (numba compiling rather than loading its cache), with elapsed seconds; returns a stopper."""
    done = threading.Event()
    t0 = time.perf_counter()

    def run():
        if done.wait(1.5):
            return
        tty = sys.stderr.isatty()
        print("compiling the fast engine (once per install, about a minute)...", end="" if tty else "\n",
              file=sys.stderr, flush=True)
        while not done.wait(5.0 if tty else 15.0):
            s = f" {time.perf_counter() - t0:.0f} s"
            print(s if tty else f"  still compiling ({s.strip()})", end="" if tty else "\n",
                  file=sys.stderr, flush=True)
        print(f" done ({time.perf_counter() - t0:.0f} s)" if tty else
              f"compiled in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)

    th = threading.Thread(target=run, daemon=True)
    th.start()

    def stop():
        done.set()
        th.join(timeout=1.0)
    return stop


def _fast_ready() -> bool:
    """True if the fast engine can answer without compiling (or must compile here: no
    writable cache); False if its kernels are not compiled yet (a fresh install)."""
    from ..engine import kernel_cache as kc  # light: numba is not imported for this
    return kc.is_compiled("serial") or not kc.cache_writable("serial")


def _compile_for_next_time() -> None:
    """Start the background compile of the fast engine's kernels, unless one is running."""
    from ..engine import kernel_cache as kc
    if not kc.is_compiled("serial") and not kc.compiling_elsewhere("serial"):
        kc.compile_in_background("serial")


def _fast(fish, gait, options, experiment):
    """Metrics and status name of one design on the fast engine (ParameterError if refused)."""
    import numpy as np
    stop = _announce_compile()
    try:
        from ..engine import fast
        out = fast.evaluate_points({}, 1, fish=fish, gait=gait, options=options,
                                   experiment=experiment)
    finally:
        stop()
    code = int(np.asarray(out.pop("status"))[0])
    if code == STATUS_CODES["infeasible_servo"]:
        # the reference path's refusal, with its message (labriform.model.Model)
        from ..model import Model
        Model(fish, (gait, None), options)
        raise ParameterError(STATUS[code][1])
    if code == STATUS_CODES["invalid_parameter"]:
        raise ParameterError("a parameter or gait value is outside its valid range")
    metrics = {k: float(v[0]) for k, v in out.items()}
    from ..designspace import metric_status
    if code == STATUS_CODES["ok"]:
        code = int(metric_status(experiment, {k: np.array([v]) for k, v in metrics.items()})[0])
    return metrics, STATUS[code][0]


def _print(metrics, as_json, head, status, extra=None):
    if "status" in inspect.signature(print_metrics).parameters:
        print_metrics(metrics, as_json, head, extra=extra, status=status)
    else:
        print_metrics(metrics, as_json, head, extra=extra)


def _simulate(args, experiment: str):
    from .. import experiments as ex
    command, experiment = experiment, experiment_spec(experiment).name
    fish, gait, options = design_from_args(args)
    caveat = ex.current_caveat(fish, options)
    if caveat:   # DESIGN §7 item 5: say it on every run it applies to
        print(f"labriform: note: {caveat}", file=sys.stderr)
    res = None
    engine = args.engine
    if engine is None:        # default: the fast engine, unless its kernels are not compiled
        # (a segmented fin compiles instead: its reference path takes minutes, not seconds)
        engine = ("fast" if (args.check or _fast_ready() or options.fin_segments > 0)
                  else "quick")
    if engine == "quick":
        # a fresh install: answer now from the reference path's quick setting while the fast
        # engine's kernels compile in the background, for the next command
        from ..engine.reference import QUICK
        print("labriform: note: the fast engine's kernels are not compiled yet: they compile "
              "in the background after this answer (once per install, about a minute); this answer is "
              "from the reference path "
              f"({QUICK['method']}, rtol {QUICK['rtol']:g}), within the engines' agreement",
              file=sys.stderr)
        res = ex.run(experiment, fish, gait, options, keep_series=bool(args.plot), **QUICK)
        metrics = res.metrics()
        import numpy as np

        from ..designspace import metric_status
        code = int(metric_status(experiment, {k: np.array([v]) for k, v in metrics.items()})[0])
        status = STATUS[code][0]
    elif engine == "reference":
        res = ex.run(experiment, fish, gait, options, keep_series=bool(args.plot))
        metrics = res.metrics()
        status = "ok"
        import numpy as np

        from ..designspace import metric_status
        code = int(metric_status(experiment, {k: np.array([v]) for k, v in metrics.items()})[0])
        status = STATUS[code][0]
    else:
        metrics, status = _fast(fish, gait, options, experiment)
    extra = None
    if args.check:
        if engine == "fast":
            ref = ex.run(experiment, fish, gait, options, keep_series=bool(args.plot))
            res = ref
            other = ref.metrics()
            label = "reference"
        else:
            other, _ = _fast(fish, gait, options, experiment)
            label = "fast"
        diff = {}
        for k, v in metrics.items():
            o = other.get(k, math.nan)
            # angles [deg] absolute, everything else relative (as the engines' agreement is stated)
            diff[k] = (o - v if k.endswith("_deg") or not (math.isfinite(v) and v != 0)
                       else (o - v) / abs(v))
        extra = {f"check_{label}": other, "check_difference": diff}
        if not args.json:
            print(f"check: the {label} engine differs by (relative; deg for angles)",
                  file=sys.stderr)
            for k, v in metrics.items():
                o = other.get(k, math.nan)
                print(f"  {k:<24} {o:>12.6g}  {diff[k]:+.2e}", file=sys.stderr)
    _print(metrics, args.json, header(fish, gait, options, command), status, extra)
    if args.plot:
        if res is None:
            res = ex.run(experiment, fish, gait, options)
        res.plot().savefig(args.plot, dpi=120)
        print(f"figure written to {args.plot}", file=sys.stderr)
    if engine == "quick":   # after the answer, so that the compile does not slow it down
        _compile_for_next_time()
    return 0


def add_simulation_command(sub, name: str) -> None:
    """Register one of the simulation commands (``swim``, ``turn``, ``anchored``)."""
    help_ = experiment_spec(name).description
    p = sub.add_parser(name, help=help_, description=help_)
    add_design_arguments(p)
    p.add_argument("--engine", choices=("fast", "reference"), default=None,
                   help="fast: the compiled batched kernel (the default; agrees with the "
                        "reference within 0.2 %% on speed; on a fresh install, until its "
                        "kernels are compiled in the background, the default answers from the "
                        "reference path's quick setting instead, and says so); reference: "
                        "scipy solve_ivp with events")
    p.add_argument("--check", action="store_true",
                   help="also run the other engine and print the difference")
    p.add_argument("--plot", metavar="FILE.png",
                   help="also save the result's figure (the reference path's time series)")
    p.set_defaults(func=lambda a, n=name: _simulate(a, n))
