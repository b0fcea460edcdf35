"""Global sensitivity analysis: Sobol' indices of a metric over a design space (issue 12).

Which parameters does a metric depend on, and how much? The first-order index ``S1_i`` is the
fraction of the metric's variance that variable ``i`` explains alone,
``Var(E[Y | X_i]) / Var(Y)``; the total index ``ST_i`` also counts every interaction it takes
part in, ``E[Var(Y | X_~i)] / Var(Y)``, so ``ST_i ~ 0`` means the variable can be fixed
anywhere in its range without changing the metric. Both are estimated with SALib: Saltelli's
cross-sampling of a scrambled Sobol' sequence (:func:`SALib.sample.sobol.sample`) and the
Saltelli 2010 / Jansen estimators (:func:`SALib.analyze.sobol.analyze`), with confidence
intervals from a bootstrap over the base samples. SALib comes with the ``optimize`` extra
(``pip install 'labriform[optimize]'``).

The variables are those of ``labriform optimize`` (:func:`labriform.optimize.parse_variable`):
``NAME=LO:HI`` is uniform on ``[LO, HI]``, ``NAME=LO:HI:log`` is log-uniform (uniform in
``log10``), and a categorical ``material=FLX980,DM9850`` is its choice index, uniform on
``[0, k)`` and floored, so that each choice is equally likely (its indices then measure the
effect of the choice). The design columns go through :class:`labriform.optimize.problem.
DesignSpace` (eq 33 for the flexure variables) to the fast engine, one batch.

Example::

    from labriform.sensitivity import sensitivity
    r = sensitivity(["K_S=1e-6:1e-3:log", "freq=0.5:3"], "speed_m_s")
    print(r.table())          # S1 and ST of each variable, with their 95 % half-widths
    r.to_dict()["indices"]["freq"]["ST"]
    r.plot().savefig("sobol.png")

Cost and accuracy
-----------------
``n_base`` base samples (a power of 2, for the balance of the Sobol' sequence) cost
``n_base (D + 2)`` evaluations for ``D`` variables (``n_base (2 D + 2)`` with second-order
indices). The default, :data:`DEFAULT_N_BASE` = 1024, is the smallest of the powers of 2
tried (256 to 4096) at which every index of the Ishigami function (a = 7, b = 0.1) is within
0.05 of its analytic value for each of seeds 0-19 (worst error 0.024, median 0.008; at 512 the
worst is 0.11, a total index, and the median 0.07), and the forward experiment runs its 4096
designs (two variables) in 1-2 s on two cores. The ``±`` columns are
half-widths of the ``confidence`` interval (normal approximation of the bootstrap spread); they
do not include the bias of the failure policy below.

Undefined metrics
-----------------
A design whose metric is undefined (NaN: an invalid parameter, the servo rate limit exceeded,
a failed integration, or a metric that is undefined for that design's status, such as the
Strouhal number of a fish that swims backward) cannot enter the estimators, and no value is
made up for it. A design whose metric *is* defined enters whatever its status: the speed of a
fish swimming backward is a speed. Each base sample is a block of ``D + 2`` designs whose
estimators use one another; a block with an undefined design is dropped whole, and the indices
are those of the remaining blocks. The result reports the designs that failed (by status) and
the blocks dropped. Dropping blocks conditions the input distribution on the region where the
metric is defined, which biases the indices; so more than ``max_failed`` (default 5 %) of the
blocks dropped is refused, with an error saying how many failed and why. Narrow the ranges to
where the metric is defined, or raise ``max_failed`` knowingly.

A metric constant over every sampled design has zero variance: its indices are undefined
(0 / 0), and that is an error too (for example ``max_feathering_deg`` of a rigid joint).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .designspace import STATUS, UNITS, provenance
from .designspace import experiment as experiment_spec
from .optimize.problem import DesignSpace
from .optimize.specs import MAX_VARIABLES, Variable, parse_variable
from .params import Fish, Gait, ModelOptions, ParameterError, paper_fish

__all__ = ["DEFAULT_MAX_FAILED", "DEFAULT_N_BASE", "MAX_EVALUATIONS", "MAX_N_BASE", "MIN_N_BASE",
           "SensitivityResult", "SobolIndices", "check_n_base", "sensitivity", "sobol_indices"]

#: default number of base samples (see the module docstring: Ishigami within 0.05)
DEFAULT_N_BASE = 1024
#: the range of base samples accepted (powers of 2)
MIN_N_BASE, MAX_N_BASE = 8, 2**20
#: the most evaluations one analysis may ask for (as ``labriform optimize``'s budget: 10^7
#: designs is hours on two cores)
MAX_EVALUATIONS = 10_000_000
#: default largest fraction of base samples that may be dropped for an undefined metric
DEFAULT_MAX_FAILED = 0.05
#: bootstrap resamples for the confidence intervals (SALib's default)
DEFAULT_N_RESAMPLES = 100


# --------------------------------------------------------------------------- generic layer
@dataclass(frozen=True, eq=False)
class SobolIndices:
    """Sobol' indices of a function of ``D`` inputs.

    ``S1``, ``ST`` (D,) and their ``S1_conf``, ``ST_conf`` (half-widths of the ``confidence``
    interval); ``S2``, ``S2_conf`` (D, D; upper triangle, NaN elsewhere) or None without
    second order. ``n_evaluations`` points were evaluated, ``n_failed`` of them gave NaN, and
    ``n_dropped`` of the ``n_base`` base samples were left out for it (module docstring).
    ``X``, ``Y``: the evaluated inputs and outputs (``n_evaluations`` rows).
    """

    names: tuple[str, ...]
    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    S2: np.ndarray | None
    S2_conf: np.ndarray | None
    n_base: int
    n_evaluations: int
    n_failed: int
    n_dropped: int
    confidence: float
    seed: int
    X: np.ndarray = field(repr=False)
    Y: np.ndarray = field(repr=False)


def _shown(name: str, value) -> str:
    """``--flag VALUE`` for a command-line flag, ``name = VALUE`` for an argument."""
    return f"{name} {value}" if name.startswith("--") else f"{name} = {value}"


def _integer(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{_shown(name, repr(value))} is invalid: must be an integer in "
                             f"[{lo}, {hi}]")
    if not lo <= int(value) <= hi:
        raise ParameterError(f"{_shown(name, int(value))} is invalid: must be an integer in "
                             f"[{lo}, {hi}]")
    return int(value)


def _fraction(name: str, value, *, open_ends: bool) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    ok = (0.0 < v < 1.0) if open_ends else (0.0 <= v <= 1.0)
    if isinstance(value, bool) or not ok:
        rng = "(0, 1)" if open_ends else "[0, 1]"
        raise ParameterError(f"{_shown(name, repr(value))} is invalid: must be a fraction in "
                             f"{rng}")
    return v


def check_n_base(n_base, n_var: int, calc_second_order: bool = False,
                 *, flag: str = "n_base (--samples)") -> int:
    """``n_base`` checked: an integer power of 2 in [:data:`MIN_N_BASE`, :data:`MAX_N_BASE`]
    whose evaluations (``n_base (D + 2)``, or ``(2 D + 2)``) stay within
    :data:`MAX_EVALUATIONS`. Raises ParameterError naming ``flag``."""
    n = _integer(flag, n_base, MIN_N_BASE, MAX_N_BASE)
    if n & (n - 1):
        lower = 1 << (n.bit_length() - 1)
        raise ParameterError(f"{_shown(flag, n)} is invalid: the Sobol' sequence needs a power "
                             f"of 2 (nearest: {lower} or {2 * lower})")
    per = 2 * n_var + 2 if calc_second_order else n_var + 2
    if n * per > MAX_EVALUATIONS:
        raise ParameterError(f"{_shown(flag, n)} is invalid: with {n_var} variables it takes "
                             f"{n * per} evaluations, more than {MAX_EVALUATIONS}; give at most "
                             f"{1 << ((MAX_EVALUATIONS // per).bit_length() - 1)}")
    return n


def _bounds(bounds) -> np.ndarray:
    try:
        b = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError):
        b = np.empty((0, 0))
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ParameterError(f"bounds = {bounds!r} is invalid: expected one [lo, hi] row per "
                             "input, shape (D, 2)")
    bad = np.flatnonzero(~(np.isfinite(b).all(axis=1) & (b[:, 0] < b[:, 1])))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(f"bounds row {i} = {b[i].tolist()} is invalid: expected finite "
                             "lo < hi")
    return b


def _problem(names: Sequence[str], bounds: np.ndarray) -> dict:
    return {"num_vars": len(names), "names": list(names), "bounds": bounds.tolist()}


def _salib():
    """SALib's Sobol' sampler and analyser (the ``optimize`` extra)."""
    try:
        from SALib.analyze import sobol as sobol_analyze
        from SALib.sample import sobol as sobol_sample
    except ImportError as e:
        raise ParameterError(f"Sobol' sensitivity needs SALib ({e}): pip install "
                             "'labriform[optimize]'") from None
    return sobol_sample, sobol_analyze


def _sample(problem: dict, n_base: int, seed: int, calc_second_order: bool) -> np.ndarray:
    sobol_sample, _ = _salib()
    return sobol_sample.sample(problem, n_base, calc_second_order=calc_second_order,
                               scramble=True, seed=seed)


def _analyze(problem: dict, X: np.ndarray, Y: np.ndarray, *, n_base: int, seed: int,
             calc_second_order: bool, confidence: float, n_resamples: int, max_failed: float,
             what: str = "the function", why: Callable[[np.ndarray], str] | None = None
             ) -> SobolIndices:
    """The indices from the evaluated Saltelli matrix, under the failure policy of the module
    docstring (``why(failed_mask)`` says, for the error, why those evaluations failed)."""
    _, sobol_analyze = _salib()
    D = problem["num_vars"]
    step = 2 * D + 2 if calc_second_order else D + 2
    Y = np.asarray(Y, dtype=float)
    if Y.shape != (X.shape[0],):
        raise ValueError(f"{what} returned shape {Y.shape} for {X.shape[0]} inputs; expected "
                         f"({X.shape[0]},)")
    failed = ~np.isfinite(Y)
    blocks = failed.reshape(n_base, step).any(axis=1)
    n_failed, n_dropped = int(failed.sum()), int(blocks.sum())
    if n_dropped > max_failed * n_base:
        reason = f" ({why(failed)})" if why is not None else ""
        raise ParameterError(
            f"{what} is undefined for {n_failed} of {Y.size} designs "
            f"({100 * n_failed / Y.size:.1f} %){reason}; {n_dropped} of {n_base} base samples "
            f"({100 * n_dropped / n_base:.1f} %) hold one, more than max_failed = "
            f"{100 * max_failed:g} %: narrow the ranges to where it is defined, or raise "
            "max_failed (--max-failed)")
    kept = Y.reshape(n_base, step)[~blocks]
    y = kept.ravel()
    if np.ptp(y) <= 1e-12 * max(1.0, float(np.max(np.abs(y)))):
        raise ParameterError(f"{what} is constant (= {y[0]:.6g}) over every sampled design: "
                             "its variance is 0, so the Sobol' indices are undefined; choose "
                             "a metric that the variables change")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        # SALib draws its bootstrap from the global RNG when seed is 0 ("if seed:"): + 1
        si = sobol_analyze.analyze(problem, y, calc_second_order=calc_second_order,
                                   num_resamples=n_resamples, conf_level=confidence,
                                   seed=seed + 1)
    arr = {k: np.asarray(si[k], dtype=float) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    S2 = np.asarray(si["S2"], dtype=float) if calc_second_order else None
    S2c = np.asarray(si["S2_conf"], dtype=float) if calc_second_order else None
    return SobolIndices(tuple(problem["names"]), arr["S1"], arr["S1_conf"], arr["ST"],
                        arr["ST_conf"], S2, S2c, n_base, int(Y.size), n_failed, n_dropped,
                        confidence, seed, X, Y)


def _common_checks(n_var, n_base, seed, calc_second_order, confidence, n_resamples, max_failed):
    """The run's settings checked; the messages name the argument and the CLI's flag."""
    return (check_n_base(n_base, n_var, calc_second_order),
            _integer("seed (--seed)", seed, 0, 2**32 - 1),
            _fraction("confidence (--confidence)", confidence, open_ends=True),
            _integer("n_resamples", n_resamples, 10, 100_000),
            _fraction("max_failed (--max-failed)", max_failed, open_ends=False))


def sobol_indices(func: Callable[[np.ndarray], np.ndarray], bounds, *,
                  names: Sequence[str] | None = None, n_base: int = DEFAULT_N_BASE,
                  seed: int = 0, calc_second_order: bool = False, confidence: float = 0.95,
                  n_resamples: int = DEFAULT_N_RESAMPLES,
                  max_failed: float = DEFAULT_MAX_FAILED) -> SobolIndices:
    """Sobol' indices of a vectorised ``func(X) -> (n,)`` over independent uniform inputs.

    Parameters
    ----------
    func
        Called once with the whole Saltelli matrix ``X`` (n, D), ``n = n_base (D + 2)`` (or
        ``n_base (2 D + 2)`` with ``calc_second_order``); returns the (n,) outputs. NaN marks a
        failed evaluation (module docstring, "Undefined metrics").
    bounds
        (D, 2): ``[lo, hi]`` of each input, sampled uniformly.
    names
        The inputs' names (default ``x1 .. xD``).
    n_base
        Base samples, a power of 2 in [8, 2^20] (default 1024).
    seed
        Scrambles the Sobol' sequence and seeds the bootstrap: the same seed, the same indices.
    calc_second_order
        Also estimate the pairwise indices ``S2`` (twice the evaluations, nearly).
    confidence
        Level of the intervals whose half-widths are ``S1_conf``, ``ST_conf``.
    n_resamples
        Bootstrap resamples for the intervals.
    max_failed
        The largest fraction of base samples that may be dropped for a NaN output.

    Example: the Ishigami function, ``S1 ~ (0.314, 0.442, 0)``, ``ST ~ (0.558, 0.442, 0.244)``::

        f = lambda X: np.sin(X[:, 0]) + 7 * np.sin(X[:, 1])**2 + 0.1 * X[:, 2]**4 * np.sin(X[:, 0])
        sobol_indices(f, [[-np.pi, np.pi]] * 3).ST
    """
    b = _bounds(bounds)
    D = b.shape[0]
    names = tuple(names) if names is not None else tuple(f"x{i + 1}" for i in range(D))
    if len(names) != D:
        raise ParameterError(f"names has {len(names)} entries for {D} inputs")
    n_base, seed, confidence, n_resamples, max_failed = _common_checks(
        D, n_base, seed, calc_second_order, confidence, n_resamples, max_failed)
    problem = _problem(names, b)
    X = _sample(problem, n_base, seed, calc_second_order)
    return _analyze(problem, X, func(X), n_base=n_base, seed=seed,
                    calc_second_order=calc_second_order, confidence=confidence,
                    n_resamples=n_resamples, max_failed=max_failed)


# --------------------------------------------------------------------------- the model
@dataclass(frozen=True, eq=False)
class SensitivityResult:
    """Sobol' indices of one metric of an experiment over design variables.

    ``variables`` (their specs), ``metric`` and ``experiment``; per variable, in order,
    ``S1``, ``ST`` and their half-widths ``S1_conf``, ``ST_conf`` at ``confidence``;
    ``S2``, ``S2_conf`` (D, D) with second order, else None. ``n_evaluations`` designs ran
    (``n_base`` base samples), ``n_failed`` of them have no value of the metric (``failed``:
    how many per status name) and ``n_dropped`` base samples were left out for it;
    ``elapsed_s`` is the wall time of sampling, evaluation and analysis; ``provenance`` the
    base design, options and version (:func:`labriform.designspace.provenance`).
    """

    variables: tuple[Variable, ...]
    metric: str
    experiment: str
    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    n_evaluations: int
    n_failed: int
    elapsed_s: float
    n_base: int = 0
    n_dropped: int = 0
    failed: dict = field(default_factory=dict)
    seed: int = 0
    confidence: float = 0.95
    S2: np.ndarray | None = None
    S2_conf: np.ndarray | None = None
    provenance: dict = field(default_factory=dict, repr=False)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def unit(self) -> str:
        return UNITS.get(self.metric, "")

    def to_dict(self) -> dict:
        """JSON-ready: ``metric``, ``unit``, ``experiment``, ``variables`` (their specs),
        ``n_base``, ``n_evaluations``, ``n_failed``, ``n_dropped``, ``failed`` (per status),
        ``seed``, ``confidence``, ``elapsed_s``, ``indices`` (variable -> ``S1``, ``S1_conf``,
        ``ST``, ``ST_conf``) and, with second order, ``S2`` (``"a,b"`` -> ``S2``,
        ``S2_conf``). NaN stays NaN here (the CLI writes it as null)."""
        d = {"metric": self.metric, "unit": self.unit, "experiment": self.experiment,
             "variables": [v.text() for v in self.variables], "n_base": self.n_base,
             "n_evaluations": self.n_evaluations, "n_failed": self.n_failed,
             "n_dropped": self.n_dropped, "failed": dict(self.failed), "seed": self.seed,
             "confidence": self.confidence, "elapsed_s": self.elapsed_s,
             "indices": {n: {"S1": float(self.S1[i]), "S1_conf": float(self.S1_conf[i]),
                             "ST": float(self.ST[i]), "ST_conf": float(self.ST_conf[i])}
                         for i, n in enumerate(self.names)}}
        if self.S2 is not None:
            d["S2"] = {f"{a},{b}": {"S2": float(self.S2[i, j]),
                                    "S2_conf": float(self.S2_conf[i, j])}
                       for i, a in enumerate(self.names) for j, b in enumerate(self.names)
                       if j > i}
        return d

    def table(self) -> str:
        """A readable table: one row per variable with ``S1 ± conf`` and ``ST ± conf``."""
        unit = f" [{self.unit}]" if self.unit and self.unit != "1" else ""
        lines = [(f"Sobol' indices of {self.metric}{unit}, {self.experiment} experiment: "
                  f"{self.n_base} base samples, {self.n_evaluations} designs in "
                  f"{self.elapsed_s:.1f} s; ± is the {100 * self.confidence:g} % "
                  "confidence half-width")]
        if self.n_failed:
            why = ", ".join(f"{k} {v}" for k, v in self.failed.items() if v)
            lines.append(f"  {self.n_failed} designs without a value ({why}): "
                         f"{self.n_dropped} of {self.n_base} base samples left out")
        specs = [_range_text(v) for v in self.variables]
        w = max(8, *(len(n) for n in self.names))
        ws = max(5, *(len(s) for s in specs))
        lines.append(f"  {'variable':<{w}}  {'range':<{ws}}  {'S1':>15}  {'ST':>15}")
        for i, n in enumerate(self.names):
            lines.append(f"  {n:<{w}}  {specs[i]:<{ws}}  "
                         f"{_pm(self.S1[i], self.S1_conf[i]):>15}  "
                         f"{_pm(self.ST[i], self.ST_conf[i]):>15}")
        lines.append(f"  {'sum':<{w}}  {'':<{ws}}  {_pm(float(np.sum(self.S1)), None):>15}  "
                     f"{_pm(float(np.sum(self.ST)), None):>15}")
        if self.S2 is not None:
            lines.append("  second order:")
            for i, a in enumerate(self.names):
                for j, b in enumerate(self.names):
                    if j > i:
                        lines.append(f"    {a + ' x ' + b:<{2 * w + 3}}  "
                                     f"{_pm(self.S2[i, j], self.S2_conf[i, j]):>15}")
        return "\n".join(lines)

    def to_xarray(self):
        """A Dataset over ``variable``: ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` (and ``S2``,
        ``S2_conf`` over ``variable`` x ``variable_2``), the run's counts as attributes."""
        import xarray as xr
        names = list(self.names)
        data = {k: ("variable", np.asarray(getattr(self, k), dtype=float))
                for k in ("S1", "S1_conf", "ST", "ST_conf")}
        if self.S2 is not None:
            data["S2"] = (("variable", "variable_2"), self.S2)
            data["S2_conf"] = (("variable", "variable_2"), self.S2_conf)
        coords = {"variable": names, "spec": ("variable", [v.text() for v in self.variables])}
        if self.S2 is not None:
            coords["variable_2"] = names
        d = self.to_dict()
        attrs = {k: d[k] for k in ("metric", "unit", "experiment", "n_base", "n_evaluations",
                                   "n_failed", "n_dropped", "seed", "confidence", "elapsed_s")}
        attrs.update({f"failed_{k}": v for k, v in self.failed.items()})
        attrs["conf_meaning"] = (f"half-width of the {100 * self.confidence:g} % confidence "
                                 "interval (bootstrap over the base samples)")
        attrs.update({k: v for k, v in self.provenance.items() if k not in attrs})
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def plot(self, ax=None):
        """Grouped bars of S1 and ST per variable with their intervals
        (:func:`labriform.plots.plot_sensitivity`); returns the figure."""
        from .plots import plot_sensitivity
        return plot_sensitivity(self.to_dict(), ax=ax)


def _pm(v: float, c: float | None) -> str:
    if not math.isfinite(v):
        return "n/a"
    if c is None:
        return f"{v:.3f}"
    return f"{v:.3f} ± {c:.3f}" if math.isfinite(c) else f"{v:.3f}"


def _range_text(v: Variable) -> str:
    if v.categorical:
        return ",".join(v.choices)
    unit = v.unit
    unit = f" {unit}" if unit and unit not in ("1", "SI") else ""
    return f"{v.lo:g}:{v.hi:g}{' log' if v.log else ''}{unit}"


def _status_text(status: np.ndarray) -> dict:
    """Designs per status name (non-zero counts only, in code order)."""
    return {name: int(np.count_nonzero(status == code))
            for code, (name, _) in sorted(STATUS.items()) if np.any(status == code)}


def sensitivity(variables: Sequence[str | Variable], metric: str, *, fish: Fish | None = None,
                gait: Gait | None = None, options: ModelOptions | None = None,
                experiment: str = "forward", n_base: int = DEFAULT_N_BASE, seed: int = 0,
                calc_second_order: bool = False, confidence: float = 0.95,
                n_resamples: int = DEFAULT_N_RESAMPLES, max_failed: float = DEFAULT_MAX_FAILED,
                engine: str = "fast", progress: Callable[[int, int], None] | None = None
                ) -> SensitivityResult:
    """Sobol' indices of ``metric`` of ``experiment`` over ``variables``.

    Parameters
    ----------
    variables
        Text forms of ``labriform optimize``'s variables (``"K_S=1e-6:1e-3:log"``,
        ``"freq=0.5:3"``, ``"material=FLX980,DM9850"``) or
        :class:`labriform.optimize.Variable`; each is an independent uniform input (in log10
        for ``:log``, the choice index for a categorical one: module docstring).
    metric
        A metric of the experiment (:data:`labriform.designspace.EXPERIMENTS`), in the unit
        its name says.
    fish, gait, options
        The base design the variables vary (default: the paper's JF1 fish, default gait and
        options).
    experiment
        ``forward`` (alias ``swim``), ``turn`` or ``anchored``.
    n_base, seed, calc_second_order, confidence, n_resamples, max_failed
        As :func:`sobol_indices`; ``n_base (D + 2)`` designs are run in one batch.
    engine
        ``fast`` (default) or ``reference`` (about 5 s a design).
    progress
        ``progress(done, total)`` designs, from the engine.

    Returns
    -------
    SensitivityResult
    """
    t0 = time.perf_counter()
    fish = fish or paper_fish("JF1")
    gait = gait or Gait()
    options = options or ModelOptions()
    exp = experiment_spec(experiment)
    if isinstance(variables, (str, Variable)):
        variables = [variables]
    variables = [parse_variable(v) for v in variables]
    if not variables:
        raise ParameterError("give at least one --var NAME=LO:HI")
    if len(variables) > MAX_VARIABLES:
        raise ParameterError(f"--var is given {len(variables)} times: at most {MAX_VARIABLES}")
    if metric not in exp.metrics:
        raise ParameterError(f"--metric {metric!r} is invalid: unknown metric of the "
                             f"{exp.name} experiment; valid metrics: {', '.join(exp.metrics)}")
    space = DesignSpace(variables, fish)
    D = space.n_var
    n_base, seed, confidence, n_resamples, max_failed = _common_checks(
        D, n_base, seed, calc_second_order, confidence, n_resamples, max_failed)
    xl, xu = space.bounds
    problem = _problem([v.name for v in variables], np.column_stack([xl, xu]))
    X = _sample(problem, n_base, seed, calc_second_order)
    from .sweep import evaluate_points
    ds = evaluate_points(space.columns(X), fish=fish, gait=gait, options=options,
                         experiment=exp.name, engine=engine, progress=progress)
    Y = ds[metric].values.astype(float)
    status = ds["status"].values

    def why(failed):
        return ", ".join(f"{k} {v}" for k, v in _status_text(status[failed]).items())

    si = _analyze(problem, X, Y, n_base=n_base, seed=seed, calc_second_order=calc_second_order,
                  confidence=confidence, n_resamples=n_resamples, max_failed=max_failed,
                  what=metric, why=why)
    return SensitivityResult(
        variables=tuple(variables), metric=metric, experiment=exp.name, S1=si.S1,
        S1_conf=si.S1_conf, ST=si.ST, ST_conf=si.ST_conf, n_evaluations=si.n_evaluations,
        n_failed=si.n_failed, elapsed_s=time.perf_counter() - t0, n_base=n_base,
        n_dropped=si.n_dropped, failed=_status_text(status[~np.isfinite(Y)]), seed=seed,
        confidence=confidence, S2=si.S2, S2_conf=si.S2_conf,
        provenance=provenance(fish, gait, options, exp.name, engine))

