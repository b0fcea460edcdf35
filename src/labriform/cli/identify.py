"""``labriform identify``: fit model parameters to tank measurements (paper section 4.2).

Parses, loads, calls :func:`labriform.identify.identify`, prints and saves; nothing else.

``--out FITTED.toml`` writes the base model with the fitted values, and the fit's covariance
as an ``[uncertainty]`` section (names, log, values, covariance in the fit's coordinates: ln x
for parameters fitted in log space; floats by ``repr``, so they read back bitwise; see
:class:`labriform.uncertainty.ParameterUncertainty`). ``--config`` accepts the file, and
commands that simulate ignore the section; ``labriform optimize --uncertainty FITTED.toml``
reads it to optimise over the fitted parameters' spread. A fit that leaves a parameter
undetermined (infinite standard error) writes no ``[uncertainty]``, and says why.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys

from .._version import __version__

__all__ = ["register", "run"]

_EPILOG = """\
examples (the bundled synthetic data set, labriform/data/paper_synthetic.csv):
  # stage 1: body coefficients from rigid-joint P/R = 2 forward and turning runs
  labriform identify DATA.csv --joint rigid --select pr=2 --fit C_D,C_L,C_M --out body.toml
  # stage 2: joint K_S, K_D from JF1 forward speeds at 1, 1.5, 2 Hz, on the fitted body
  labriform identify DATA.csv --joint JF1 --select experiment=forward --fit K_S,K_D \
      --config body.toml --out fitted.toml
  # then simulate with the fitted model
  labriform swim --config fitted.toml --freq 1.25
  # fitted.toml carries the fit's covariance as [uncertainty] (machine-readable; ignored
  # by swim); design against that spread:
  labriform optimize --uncertainty fitted.toml ...

Exit status 2 on a bad measurement file (every problem listed with its row and column),
an unknown parameter name, or bad options."""


def register(subparsers) -> None:
    """Add the ``identify`` subcommand."""
    from .common import add_design_arguments
    p = subparsers.add_parser(
        "identify", help="fit model parameters to tank measurements, with uncertainty",
        description="Weighted nonlinear least squares of named model parameters to measured "
                    "speeds, turning radii and periods and feathering angles (paper section "
                    "4.2), using the fast engine: fitted values with standard errors and "
                    "correlations, residuals, reduced chi-square and a warning for anything "
                    "the data cannot identify.",
        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("data", metavar="DATA.csv",
                   help="measurements: columns experiment,joint,freq_hz,amplitude_deg,pr,"
                        "quantity,value[,std] (see labriform.measurements)")
    p.add_argument("--fit", required=True, metavar="NAMES",
                   help="comma-separated parameters to fit, e.g. K_S,K_D or C_D,C_L,C_M "
                        "(SI units; fitted in log space). K_S alone keeps the joint's "
                        "kappa = K_D/K_S, so K_D scales with it")
    add_design_arguments(p, gait=False)
    p.add_argument("--select", action="append", default=[], metavar="COLUMN=V1[,V2...]",
                   help="use only the rows whose COLUMN (experiment, joint, freq_hz, "
                        "amplitude_deg, pr, quantity) is one of the values, e.g. pr=2 or "
                        "experiment=forward,turning (repeatable: all must hold)")
    p.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                   help="start value of a fitted parameter (default: the config's or "
                        "preset's value; repeatable)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a fitted parameter (default start/1000 .. start*1000; "
                        "repeatable)")
    p.add_argument("--out", metavar="FITTED.toml",
                   help="write the base model with the fitted values as a config file that "
                        "--config accepts, with the fit's covariance as an [uncertainty] "
                        "section (for optimize --uncertainty)")
    p.add_argument("--plot", metavar="FILE.png", help="plot data (error bars) vs fitted model")
    p.add_argument("--bootstrap", type=int, default=0, metavar="N",
                   help="also N bootstrap refits for confidence intervals (default 0: none)")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    p.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="model runs: fast batched kernel (default; falls back to the "
                        "reference path where unsupported) or reference")
    p.set_defaults(func=run)
    for action in p._actions:  # --joint selects the rows here, as well as the model joint
        if action.dest == "joint":
            action.help = ("use the rows of this joint (any label in the file's joint column); "
                           "the model joint is the config's if its name matches, else the "
                           "preset of that name (JF1..JF4, rigid), else the config's")


def _pairs(items, what: str, parse) -> dict:
    """``NAME=VALUE`` (``--start``) or ``NAME=LO:HI`` (``--bounds``) items, each value checked
    against :data:`labriform.designspace.BOUNDS` (fitted in log space: > 0)."""
    from ..designspace import bound
    from ..params import ParameterError
    out = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"--{what} {item!r} is invalid: expected NAME=" +
                                 ("VALUE" if what == "start" else "LO:HI"))
        k, v = (s.strip() for s in item.split("=", 1))
        if k in out:
            raise ParameterError(f"--{what} {item!r}: {k} is given twice")
        try:
            b = bound(k)
        except ParameterError as e:
            raise ParameterError(f"--{what} {item!r}: {e}") from None
        try:
            out[k] = parse(v, b)
        except ValueError:
            expect = ("VALUE" if what == "start" else "LO:HI with LO < HI")
            raise ParameterError(f"--{what} {item!r} is invalid: expected NAME={expect}, "
                                 f"positive (fitted in log space) and {b.range_text()}") from None
    return out


def _select(data, specs, source):
    """The rows matching every ``COLUMN=V1[,V2...]`` of ``specs``."""
    from ..measurements import COLUMNS, MeasurementSet
    from ..params import ParameterError
    for spec in specs:
        col, _, vals = (x.strip() for x in spec.partition("="))
        if col not in COLUMNS[:-2] or not vals:
            raise ParameterError(f"--select {spec!r} is invalid: expected COLUMN=V1[,V2...] with "
                                 f"COLUMN one of {', '.join(COLUMNS[:-2])}")
        want = [v.strip() for v in vals.split(",") if v.strip()]
        if col in ("freq_hz", "amplitude_deg", "pr"):
            try:
                nums = [float(v) for v in want]
            except ValueError:
                raise ParameterError(f"--select {spec!r} is invalid: {col} values must be "
                                     "numbers") from None
            keep = [m for m in data if any(math.isclose(getattr(m, col), v, rel_tol=1e-6)
                                           for v in nums)]
        else:
            keep = [m for m in data if getattr(m, col).casefold() in
                    {v.casefold() for v in want}]
        if not keep:
            raise ParameterError(f"{source}: no rows left after --select {spec!r}")
        data = MeasurementSet(tuple(keep), data.source)
    return data


def _bounds(v: str, b) -> tuple[float, float]:
    parts = v.split(":")
    if len(parts) != 2:
        raise ValueError
    lo, hi = (float(s) for s in parts)
    if not (0 < lo < hi) or not (b.mask(lo) and b.mask(hi)):
        raise ValueError
    return lo, hi


def _start(v: str, b) -> float:
    x = float(v)
    if not (x > 0 and b.mask(x)):
        raise ValueError
    return x


#: --bootstrap and --seed ranges: refits cost a fit each; numpy seeds are 32-bit
MAX_BOOTSTRAP = 10_000
MAX_SEED = 2**32 - 1


def _count(args, name: str, hi: int) -> int:
    from ..params import ParameterError
    v = getattr(args, name)
    if not 0 <= v <= hi:
        raise ParameterError(f"--{name} {v} is invalid: must be an integer in [0, {hi}]")
    return v


def run(args) -> int:
    """Run ``labriform identify``; returns the exit status."""
    from .common import design_from_args, jsonable
    from ..identify import identify, parse_names
    from ..io import write_config
    from ..measurements import load_measurements
    from ..params import ParameterError
    names = parse_names(args.fit)
    start = _pairs(args.start, "start", _start)
    bounds = _pairs(args.bounds, "bounds", _bounds)
    _count(args, "bootstrap", MAX_BOOTSTRAP)
    _count(args, "seed", MAX_SEED)
    from .common import PLOT_SUFFIXES, check_output_path
    if args.out is not None:
        check_output_path(args.out, flag="--out")
    if args.plot is not None:
        check_output_path(args.plot, flag="--plot", suffixes=PLOT_SUFFIXES)
    data = load_measurements(args.data)
    if args.joint:
        sel = data.select(joint=args.joint)
        if not len(sel):
            raise ParameterError(f"{args.data}: no rows of joint {args.joint!r}; the file holds "
                                 f"{', '.join(data.joints)}")
        data = sel
    data = _select(data, args.select, args.data)
    # --joint selects rows and the model joint by label (identify.model_joint), so it must
    # not replace the config's joint with a preset unconditionally
    dargs = copy.copy(args)
    dargs.joint = None
    fish, _, options = design_from_args(dargs)
    result = identify(data, names, fish=fish, options=options, start=start, bounds=bounds,
                      engine=args.engine, bootstrap=args.bootstrap, seed=args.seed)
    fit = result.fit
    if args.json:
        print(json.dumps(jsonable(result.to_dict()), indent=2))
        for w in fit.warnings:
            print(f"labriform: warning: {w}", file=sys.stderr)
    else:
        _print_report(result, args)
    if args.out:
        unc, why = _uncertainty(fit)
        header = _toml_header(result, args)
        if unc is None:
            header += f"\nno [uncertainty] section: {why}"
        write_config(args.out, result.fish, None, result.options, header, uncertainty=unc)
        print(f"fitted model written to {args.out}"
              + (" (with its [uncertainty])" if unc is not None else
                 f" without [uncertainty]: {why}"), file=sys.stderr)
    if args.plot:
        fig = result.plot()
        fig.savefig(args.plot, dpi=120)
        print(f"figure written to {args.plot}", file=sys.stderr)
    return 0


def _uncertainty(fit):
    """``(ParameterUncertainty, "")`` of ``fit``, or ``(None, why)`` where the fit has no
    covariance that describes it (an undetermined parameter, no error estimate)."""
    from ..uncertainty import ParameterUncertainty, UncertaintyError
    try:
        return ParameterUncertainty.from_fit(fit), ""
    except UncertaintyError as e:
        return None, e.problem


def _num(v: float, digits: int = 4) -> str:
    if v is None or not math.isfinite(v):
        return "inf" if v == math.inf else "nan"
    return f"{v:.{digits}g}"


def _print_report(result, args, file=None) -> None:
    file = file or sys.stdout
    fit, data = result.fit, result.data
    counts: dict[str, int] = {}
    for m in data:
        counts[f"{m.experiment} {m.quantity}"] = counts.get(f"{m.experiment} {m.quantity}", 0) + 1
    print(f"identify: {len(data)} measurements from {args.data} (joint "
          f"{', '.join(data.joints)}: " + ", ".join(f"{k} x{v}" for k, v in counts.items())
          + f"); fitting {', '.join(fit.names)}; {result.model.n_conditions} model conditions, "
          f"{fit.nfev} batched model evaluations"
          + (" (with the bootstrap)" if fit.bootstrap is not None else "")
          + f", {fit.elapsed_s:.1f} s", file=file)
    print("\nparameters (SI units; std = linearised standard error)", file=file)
    print(f"  {'name':<8} {'value':>11} {'std':>10} {'rel.':>8}   {'start':>10}  note", file=file)
    for j, n in enumerate(fit.names):
        rel = fit.rel_std[j]
        note = "NOT IDENTIFIED" if not fit.identified[j] else ""
        if fit.at_bound[j]:
            note = (note + ", at bound").lstrip(", ")
        rel_s = f"{100 * rel:.3g} %" if math.isfinite(rel) else "inf"
        print(f"  {n:<8} {_num(fit.values[j]):>11} {_num(fit.std[j], 2):>10} {rel_s:>8}   "
              f"{_num(fit.start[j], 3):>10}  {note}", file=file)
    if fit.bootstrap is not None:
        b = fit.bootstrap
        print(f"\nbootstrap ({b.method}, {b.samples.shape[0]} refits, {b.n_failed} failed)",
              file=file)
        print(f"  {'name':<8} {'std':>10} {'68 % interval':>24} {'95 % interval':>24}", file=file)
        for j, n in enumerate(fit.names):
            print(f"  {n:<8} {_num(b.std[j], 2):>10} "
                  f"{'[' + _num(b.ci68[j, 0]) + ', ' + _num(b.ci68[j, 1]) + ']':>24} "
                  f"{'[' + _num(b.ci95[j, 0]) + ', ' + _num(b.ci95[j, 1]) + ']':>24}", file=file)
    if len(fit.names) > 1:
        print("\ncorrelation", file=file)
        print("  " + " " * 8 + "".join(f"{n:>9}" for n in fit.names), file=file)
        for j, n in enumerate(fit.names):
            print(f"  {n:<8}" + "".join(f"{fit.correlation[j, k]:>9.3f}"
                                        if math.isfinite(fit.correlation[j, k]) else f"{'nan':>9}"
                                        for k in range(len(fit.names))), file=file)
    print("\nresiduals (normalised = (model - value) / std)", file=file)
    print(f"  {'row':>4} {'experiment':<10} {'joint':<6} {'f [Hz]':>7} {'amp':>5} {'P/R':>4} "
          f"{'quantity':<20} {'value':>10} {'std':>9} {'model':>10} {'norm.':>7}", file=file)
    for i, m in enumerate(data):
        print(f"  {m.row:>4} {m.experiment:<10} {m.joint:<6} {m.freq_hz:>7.4g} "
              f"{m.amplitude_deg:>5.3g} {m.pr:>4.3g} {m.quantity:<20} {_num(m.value):>10} "
              f"{_num(fit.sigma[i], 3):>9} {_num(fit.prediction[i]):>10} "
              f"{fit.normalized[i]:>7.2f}", file=file)
    p = f", p = {fit.chi2_p:.3g}" if math.isfinite(fit.chi2_p) else ""
    print(f"\nchi2 = {fit.chi2:.4g}, dof = {fit.dof}, chi2_reduced = {_num(fit.chi2_reduced)}{p}"
          + ("" if fit.absolute_sigma else " (errors scaled by it: no stds given)"), file=file)
    for n in result.notes:
        print(f"note: {n}", file=file)
    for w in fit.warnings:
        print(f"WARNING: {w}", file=file)
    if not fit.warnings:
        print("all parameters identified; no warnings", file=file)


def _toml_header(result, args) -> str:
    fit = result.fit
    lines = [f"fitted by labriform {__version__} identify from {args.data} "
             f"({len(result.data)} rows, joint {', '.join(result.data.joints)})"]
    for j, n in enumerate(fit.names):
        lines.append(f"{n} = {fit.values[j]:.6g} +- {_num(fit.std[j], 2)} "
                     f"({'identified' if fit.identified[j] else 'NOT IDENTIFIED'})")
    lines.append(f"chi2_reduced = {_num(fit.chi2_reduced)} (dof {fit.dof})")
    lines += [f"WARNING: {w}" for w in fit.warnings]
    return "\n".join(lines)


