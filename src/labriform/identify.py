"""Parameter identification from tank measurements (paper section 4.2), with uncertainty.

The fish-specific layer over the generic fitter :mod:`labriform.fitting` (bounded weighted
least squares, :class:`~labriform.fitting.FitResult`, its statistics and identifiability
warnings; those names are re-exported here). :class:`MeasurementModel` is the labriform model
as a function of named parameters (``K_S``, ``C_D``, ...): the predictions of a
:class:`~labriform.measurements.MeasurementSet`, each model evaluation one batched
:func:`labriform.sweep.evaluate_points` call per (experiment, joint) group, covering every
parameter vector of a Jacobian at once. :func:`identify` fits it and returns an
:class:`Identification`, whose :meth:`~Identification.curves` computes the data vs model
curves that :func:`labriform.plots.plot_identification` draws.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr

from .designspace import GAIT_NAMES
from .fitting import (CORR_LIMIT, DEFAULT_BOUND_FACTOR, FD_STEP, REL_STD_LIMIT,
                      BootstrapResult, FitResult, fit, predict)
from .measurements import Measurement, MeasurementSet
from .params import (JOINTS, PARAMETER_NAMES, FeatheringJoint, Fish, Gait, Joint, ModelOptions,
                     ParameterError, RigidJoint, paper_fish)

__all__ = ["FD_STEP", "REL_STD_LIMIT", "CORR_LIMIT", "FitResult", "BootstrapResult", "fit",
           "predict", "MeasurementModel", "Identification", "identify", "measurement_sigma",
           "model_joint", "fitted_fish", "parse_names", "DEFAULT_BOUND_FACTOR"]


def parse_names(spec: str | Sequence[str]) -> tuple[str, ...]:
    """Validate fit parameter names (``"K_S,K_D"`` or a list); raise ParameterError."""
    items = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else list(spec)
    items = [s for s in items if s]
    if not items:
        raise ParameterError("no parameters to fit: give names such as K_S,K_D or C_D,C_L,C_M")
    out = []
    for n in items:
        if n in GAIT_NAMES:
            raise ParameterError(f"cannot fit {n!r}: the gait (freq_hz, amplitude_deg, pr) is "
                                 "given per measurement row")
        if n not in PARAMETER_NAMES:
            raise ParameterError(f"unknown parameter {n!r}; valid names: "
                                 f"{', '.join(sorted(PARAMETER_NAMES))}")
        if n in out:
            raise ParameterError(f"parameter {n!r} is named twice")
        out.append(n)
    return tuple(out)


def model_joint(label: str, base: Fish) -> Joint:
    """The joint the model uses for measurement rows labelled ``label``.

    The base fish's joint if its name matches the label (e.g. a config file written by an
    earlier fit); else the preset of that name (``JF1``..``JF4``, ``rigid``, any case); else
    the base fish's joint (the user's own joint, described in the config's ``[joint]``).
    """
    j = base.joint
    if getattr(j, "name", "").casefold() == label.casefold():
        return j
    for name, preset in JOINTS.items():
        if name.casefold() == label.casefold():
            return preset
    return j


@dataclass(frozen=True)
class _Group:
    experiment: str                  # sweep name: forward | turn | anchored
    joint: str
    fish: Fish
    conditions: np.ndarray           # (c, 3): freq [Hz], amplitude [deg], pr
    rows: np.ndarray                 # measurement indices in this group
    cond_index: np.ndarray           # condition of each of those rows
    quantities: tuple[str, ...]      # quantity of each of those rows

    @property
    def by_quantity(self) -> dict[str, np.ndarray]:
        """Quantity -> bool mask over this group's rows (computed once per group)."""
        cache = self.__dict__.get("_by_quantity")
        if cache is None:
            q = np.array(self.quantities)
            cache = {name: q == name for name in dict.fromkeys(self.quantities)}
            object.__setattr__(self, "_by_quantity", cache)
        return cache


class MeasurementModel:
    """Model predictions of the measurements ``data`` as a function of named parameters.

    ``model(X)`` with ``X`` (k, p) (columns in the order of ``names``, SI units) returns the
    predictions (k, m) of the m measurements: for each (experiment, joint) group one
    :func:`~labriform.sweep.evaluate_points` call with k x (number of distinct gaits) designs.
    Rows labelled with a joint use :func:`model_joint` of the base fish. Joint parameters
    (``K_S``, ``K_D``, ``max_feathering``) belong to the one flexible joint of the data: rows
    of a rigid joint may come too (they take the body parameters only), rows of a second
    flexible joint may not. ``allow_unused=True`` (for predictions) accepts joint parameters
    that no row depends on (all rows rigid).
    """

    def __init__(self, data: MeasurementSet, names: Sequence[str], *, fish: Fish | None = None,
                 options: ModelOptions | None = None, engine: str = "fast",
                 joints: Mapping[str, Joint] | None = None, allow_unused: bool = False):
        self.data = data
        self.names = parse_names(names)
        self.fish = fish or paper_fish("JF1")
        self.options = options or ModelOptions()
        self.engine = engine
        if len(data) == 0:
            raise ParameterError(f"{data.source}: no measurements to fit")
        labels = data.joints
        self.joints = {lab: (joints or {}).get(lab) or model_joint(lab, self.fish)
                       for lab in labels}
        joint_params = [n for n in self.names if PARAMETER_NAMES[n] == "joint"]
        flexible = [lab for lab in labels if not isinstance(self.joints[lab], RigidJoint)]
        if joint_params:
            if len(flexible) > 1:
                raise ParameterError(f"{', '.join(joint_params)} belong to one joint but the "
                                     f"data hold several ({', '.join(flexible)}): select one "
                                     "joint's rows (--joint)")
            if not flexible and not allow_unused:
                raise ParameterError(f"{', '.join(joint_params)} do not apply to the rigid "
                                     f"joint of the rows labelled {', '.join(labels)!r}")
        #: the fitted names each joint label's model runs take (rigid rows: no joint ones)
        self._names_for = {lab: tuple(n for n in self.names if lab in flexible
                                      or PARAMETER_NAMES[n] != "joint") for lab in labels}
        groups: dict[tuple[str, str], list[int]] = {}
        for i, mm in enumerate(data):
            groups.setdefault((mm.sweep_experiment, mm.joint), []).append(i)
        self.groups: list[_Group] = []
        for (exp, lab), rows in groups.items():
            conds: dict[tuple[float, float, float], int] = {}
            idx = []
            for i in rows:
                mm = data[i]
                idx.append(conds.setdefault((mm.freq_hz, mm.amplitude_deg, mm.pr), len(conds)))
            gfish = replace(self.fish, joint=self.joints[lab])
            self.groups.append(_Group(exp, lab, gfish, np.array(list(conds), dtype=float),
                                      np.array(rows), np.array(idx),
                                      tuple(data[i].quantity for i in rows)))

    @property
    def n_conditions(self) -> int:
        """Number of distinct model runs one parameter vector needs (all groups)."""
        return sum(len(g.conditions) for g in self.groups)

    def start(self, given: Mapping[str, float] | None = None) -> np.ndarray:
        """The start of the fitted parameters: ``given`` values, else the base model's (joint
        ones: of the flexible joint)."""
        out = []
        for n in self.names:
            if given and n in given:
                out.append(float(given[n]))
                continue
            f = next((g.fish for g in self.groups if n in self._names_for[g.joint]),
                     self.groups[0].fish)
            v = f.get(n) if PARAMETER_NAMES[n] != "joint" or hasattr(f.joint, n) else None
            if v is None:
                raise ParameterError(f"{n} has no value in the base model (e.g. an unset "
                                     f"max_feathering): give a start value (--start {n}=...)")
            out.append(float(v))
        return np.array(out)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        from .sweep import evaluate_points
        X = np.atleast_2d(np.asarray(X, dtype=float))
        k = X.shape[0]
        out = np.full((k, len(self.data)), np.nan)
        for g in self.groups:
            c = len(g.conditions)
            cols = {n: np.repeat(X[:, j], c) for j, n in enumerate(self.names)
                    if n in self._names_for[g.joint]}
            cols["freq"] = np.tile(g.conditions[:, 0], k)
            cols["amplitude"] = np.tile(g.conditions[:, 1], k)
            cols["pr"] = np.tile(g.conditions[:, 2], k)
            ds = evaluate_points(cols, fish=g.fish, gait=Gait(), options=self.options,
                                 experiment=g.experiment, engine=self.engine)
            for q, sel in g.by_quantity.items():
                vals = np.asarray(ds[q].values, dtype=float).reshape(k, c)
                out[:, g.rows[sel]] = vals[:, g.cond_index[sel]]
        return out

    def predict_conditions(self, X: np.ndarray, conditions: Sequence[Measurement]) -> np.ndarray:
        """Predictions (k, q) of other measurement conditions (values ignored) with the same
        parameters: a new :class:`MeasurementModel` on those rows."""
        other = MeasurementModel(MeasurementSet(tuple(conditions), "<prediction>"), self.names,
                                 fish=self.fish, options=self.options, engine=self.engine,
                                 joints=self.joints, allow_unused=True)
        return other(X)


def measurement_sigma(data: MeasurementSet) -> tuple[np.ndarray, bool, list[str]]:
    """The sigmas a fit weights by: ``(sigma (m,), absolute, notes)``.

    * every row has a std: those, absolute (chi-square tests the fit);
    * no row has one: relative weights ``sigma_i = |y_i|`` (floored at 1e-3 of the largest
      |y| of that quantity), not absolute — the errors are estimated from the scatter;
    * some rows lack one: those get ``|y_i|`` times the median relative std of the rows of the
      same quantity that have one (of all rows if none), absolute, with a note naming them.
    """
    y = data.values
    s = data.stds
    have = np.isfinite(s)
    notes: list[str] = []
    qty = np.array([mm.quantity for mm in data])
    # per quantity (one pass over the distinct quantities: O(m), not O(m^2) on 10^5 rows)
    floor = np.empty(y.shape)
    for q in dict.fromkeys(qty):
        sel = qty == q
        floor[sel] = 1e-3 * max(float(np.max(np.abs(y[sel]))), 1e-300)
    mag = np.maximum(np.abs(y), floor)
    if have.all():
        return s.copy(), True, notes
    if not have.any():
        notes.append("no standard deviations given: rows weighted by 1/|value| (relative "
                     "errors); the standard errors are estimated from the scatter "
                     "(scaled by chi2_reduced)")
        return mag, False, notes
    sig = s.copy()
    for q in dict.fromkeys(qty):
        ref = have & (qty == q)
        if not ref.any():
            ref = have
        relstd = float(np.median(s[ref] / np.maximum(np.abs(y[ref]), floor[ref])))
        fill = ~have & (qty == q)
        sig[fill] = relstd * mag[fill]
    rows = ", ".join(str(data[i].row) for i in np.flatnonzero(~have))
    notes.append(f"rows {rows} give no std: they are weighted with the median relative std of "
                 "the rows that do")
    return sig, True, notes


def fitted_fish(fish: Fish, names: Sequence[str], values: Sequence[float],
                joint_label: str | None = None) -> Fish:
    """``fish`` with the fitted values applied (joint renamed to ``joint_label`` if a joint
    parameter was fitted, so that :func:`model_joint` finds it again)."""
    f = fish.replace(**{n: float(v) for n, v in zip(names, values)})
    if joint_label and any(PARAMETER_NAMES[n] == "joint" for n in names) and \
            isinstance(f.joint, FeatheringJoint):
        f = replace(f, joint=replace(f.joint, name=joint_label))
    return f


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`: the fit, the data, the model and the fitted fish."""

    fit: FitResult
    data: MeasurementSet
    model: MeasurementModel
    fish: Fish
    options: ModelOptions
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        d = self.fit.to_dict()
        for row, mm in zip(d["residuals"], self.data):
            row.update({"row": mm.row, "experiment": mm.experiment, "joint": mm.joint,
                        "freq_hz": mm.freq_hz, "amplitude_deg": mm.amplitude_deg, "pr": mm.pr,
                        "quantity": mm.quantity})
        d["notes"] = list(self.notes)
        return d

    def curves(self, n_curve: int = 25) -> xr.Dataset:
        """The data vs the fitted model, as :func:`labriform.plots.plot_identification` draws it.

        One *series* per (experiment, quantity, joint, amplitude, P/R), listed panel by panel
        (a panel per (experiment, quantity), in the data's order). Values in the measurements'
        units (SI, angles in deg as measured).

        Returns
        -------
        xarray.Dataset
            ``measurement`` (m,): ``value``, ``sigma``, ``model`` (the fitted prediction),
            ``freq_hz``, ``series_index`` and the coordinate ``label``; ``series``: the
            coordinates ``experiment``, ``quantity``, ``joint``, ``amplitude_deg``, ``pr``;
            ``(series, point)`` (``point``: ``n_curve``): ``curve_freq_hz``, ``curve_model``
            and ``curve_std``, the model over the series' frequency range and its linearised
            +-1 std (:func:`~labriform.fitting.predict`), NaN for a series with one frequency
            or one the fast engine does not run; ``parameter``: ``fitted_value`` and
            ``fitted_std`` (SI). Attribute ``chi2_reduced``.
        """
        from .engine import fast
        fit, data, model = self.fit, self.data, self.model
        panels = dict.fromkeys((mm.experiment, mm.quantity) for mm in data)
        series = [s for exp, qty in panels for s in dict.fromkeys(
            (exp, qty, mm.joint, mm.amplitude_deg, mm.pr) for mm in data
            if (mm.experiment, mm.quantity) == (exp, qty))]
        key = {s: k for k, s in enumerate(series)}
        of_row = np.array([key[(mm.experiment, mm.quantity, mm.joint, mm.amplitude_deg, mm.pr)]
                           for mm in data])
        freq = np.array([mm.freq_hz for mm in data])
        curve = np.full((3, len(series), n_curve), np.nan)   # freq, model, std
        for k, (exp, qty, joint, amp, pr) in enumerate(series):
            ii = np.flatnonzero(of_row == k)
            f = freq[ii]
            gfish = next(g.fish for g in model.groups if g.joint == joint)
            sweep_exp = data[int(ii[0])].sweep_experiment
            if len(set(f)) > 1 and n_curve and fast.supports(gfish, model.options, sweep_exp):
                grid = np.linspace(f.min(), f.max(), n_curve)
                rows = [Measurement(exp, joint, float(g), amp, pr, qty, 0.0) for g in grid]
                val, std = predict(fit, lambda X, r=rows: model.predict_conditions(X, r),
                                   vectorized=True)
                curve[:, k] = grid, val, std
        return xr.Dataset(
            {"value": ("measurement", fit.y), "sigma": ("measurement", fit.sigma),
             "model": ("measurement", fit.prediction), "freq_hz": ("measurement", freq),
             "series_index": ("measurement", of_row),
             "curve_freq_hz": (("series", "point"), curve[0]),
             "curve_model": (("series", "point"), curve[1]),
             "curve_std": (("series", "point"), curve[2]),
             "fitted_value": ("parameter", np.asarray(fit.values, dtype=float)),
             "fitted_std": ("parameter", np.asarray(fit.std, dtype=float))},
            coords={"label": ("measurement", [mm.label() for mm in data]),
                    "parameter": list(fit.names),
                    **{name: ("series", [s[j] for s in series]) for j, name in
                       enumerate(("experiment", "quantity", "joint", "amplitude_deg", "pr"))}},
            attrs={"chi2_reduced": float(fit.chi2_reduced)})

    def plot(self, fig=None, n_curve: int = 25):
        """Data (error bars) vs the fitted model: :meth:`curves` drawn by
        :func:`labriform.plots.plot_identification` (the documented delegation of a result's
        ``plot()`` to the shell)."""
        from . import plots
        return plots.plot_identification(self.curves(n_curve), fig=fig)


def identify(data: MeasurementSet, names: str | Sequence[str], *, fish: Fish | None = None,
             options: ModelOptions | None = None, start: Mapping[str, float] | None = None,
             bounds: Mapping[str, tuple[float, float]] | None = None, engine: str = "fast",
             bootstrap: int = 0, seed: int | None = 0, fd_step: float = FD_STEP,
             joints: Mapping[str, Joint] | None = None) -> Identification:
    """Fit the named model parameters to tank measurements (paper section 4.2).

    Parameters
    ----------
    data
        the measurements (:func:`labriform.measurements.load_measurements`).
    names
        parameters to fit, e.g. ``"K_S,K_D"`` or ``("C_D", "C_L", "C_M")``
        (:data:`labriform.params.PARAMETER_NAMES`; SI units). All are fitted in log space.
    fish, options
        the base model (default: the paper's robot, default options); parameters not fitted
        keep its values. Rows use :func:`model_joint` of their label.
    start, bounds
        per-name start value (default: the base model's) and ``(lo, hi)`` (default
        start / 1e3 .. start * 1e3).
    engine
        ``"fast"`` (batched kernel, falls back to the reference path) or ``"reference"``.

    Returns
    -------
    Identification
        ``.fit`` (:class:`FitResult`, labelled by measurement), ``.fish`` (the base fish with
        the fitted values, for :func:`labriform.io.write_config`).
    """
    model = MeasurementModel(data, names, fish=fish, options=options, engine=engine,
                             joints=joints)
    names = model.names
    for n in start or {}:
        if n not in names:
            raise ParameterError(f"start value for {n!r}, which is not fitted "
                                 f"(fitted: {', '.join(names)})")
    x0 = model.start(start)
    bnds = []
    for n in names:
        b = (bounds or {}).get(n)
        bnds.append(None if b is None else (float(b[0]), float(b[1])))
    for n in bounds or {}:
        if n not in names:
            raise ParameterError(f"bounds for {n!r}, which is not fitted "
                                 f"(fitted: {', '.join(names)})")
    sigma, absolute, notes = measurement_sigma(data)
    base_j = model.fish.joint
    own = isinstance(base_j, FeatheringJoint) and base_j.name.casefold() not in \
        {k.casefold() for k in JOINTS}
    for lab, j in model.joints.items():
        if own and j is not base_j and not (joints and lab in joints):
            desc = (f"K_S = {j.K_S:.4g} N m, K_D = {j.K_D:.4g} N m s"
                    if isinstance(j, FeatheringJoint) else "rigid")
            notes.append(f"rows labelled {lab!r} use the {j.name} preset joint ({desc}), not "
                         f"the base model's joint {getattr(model.fish.joint, 'name', '')!r}")
    extra = []
    if model.n_conditions * 1 < len(names):
        extra.append(f"only {model.n_conditions} distinct measured condition(s) for "
                     f"{len(names)} parameters")
    res = fit(model, data.values, sigma, names=names, x0=x0, bounds=bnds, log=True,
              absolute_sigma=absolute, vectorized=True, fd_step=fd_step,
              labels=[mm.label() for mm in data], bootstrap=bootstrap, seed=seed,
              extra_warnings=extra)
    flexible = [lab for lab in data.joints if not isinstance(model.joints[lab], RigidJoint)]
    label = data.joints[0] if len(data.joints) == 1 else (
        flexible[0] if len(flexible) == 1 and any(PARAMETER_NAMES[n] == "joint"
                                                  for n in names) else None)
    base = replace(model.fish, joint=model.joints[label]) if label else model.fish
    return Identification(res, data, model, fitted_fish(base, names, res.values, label),
                          model.options, tuple(notes))
