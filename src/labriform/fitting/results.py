"""What a fit returns: :class:`FitResult` and, from a bootstrap, :class:`BootstrapResult`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class BootstrapResult:
    """Bootstrap of a fit: ``samples`` (n_ok, p) of refitted values, their spread and intervals.

    method : ``"parametric"`` (data resampled as fitted model + sigma * N(0, 1)) or
        ``"residual"`` (fitted model + sigma * resampled normalised residuals).
    std : (p,) standard deviation of the samples; ci68, ci95 : (p, 2) percentile intervals.
    n_failed : replicas whose refit raised or did not converge (excluded).
    """

    method: str
    samples: np.ndarray
    std: np.ndarray
    ci68: np.ndarray
    ci95: np.ndarray
    n_requested: int
    n_failed: int

    def to_dict(self, names: Sequence[str]) -> dict:
        return {"method": self.method, "n": int(self.samples.shape[0]),
                "n_failed": self.n_failed,
                "parameters": {n: {"std": float(self.std[j]),
                                   "ci68": [float(v) for v in self.ci68[j]],
                                   "ci95": [float(v) for v in self.ci95[j]]}
                               for j, n in enumerate(names)}}


@dataclass(frozen=True)
class FitResult:
    """A weighted least-squares fit and its linearised statistics (see the module docstring).

    Arrays: ``values``, ``std``, ``rel_std``, ``lower``, ``upper`` (p,); ``covariance``,
    ``correlation`` (p, p) in natural units; ``y``, ``sigma``, ``prediction``, ``residuals``
    (= prediction - y) and ``normalized`` (= residuals / sigma) (m,). ``std`` is ``inf`` for a
    parameter the data carry no information about.
    """

    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    rel_std: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    log: tuple[bool, ...]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    y: np.ndarray
    sigma: np.ndarray
    prediction: np.ndarray
    residuals: np.ndarray
    normalized: np.ndarray
    chi2: float
    dof: int
    chi2_reduced: float
    chi2_p: float
    absolute_sigma: bool
    singular_values: np.ndarray
    condition: float
    at_bound: tuple[bool, ...]
    identified: tuple[bool, ...]
    warnings: tuple[str, ...]
    success: bool
    message: str
    nfev: int
    n_model_points: int
    elapsed_s: float
    labels: tuple[str, ...] = ()
    bootstrap: BootstrapResult | None = None
    jacobian: np.ndarray = field(default=None, repr=False)  # (m, p) dr/dz at the optimum

    @property
    def identifiable(self) -> bool:
        """True if every parameter is identified (no singular direction, none at a bound)."""
        return all(self.identified)

    def value(self, name: str) -> float:
        return float(self.values[self.names.index(name)])

    def error(self, name: str) -> float:
        return float(self.std[self.names.index(name)])

    def parameters(self) -> dict[str, dict]:
        """``{name: {"value", "std", "rel_std", "identified", "at_bound", "start", "bounds"}}``."""
        out = {}
        for j, n in enumerate(self.names):
            out[n] = {"value": float(self.values[j]), "std": float(self.std[j]),
                      "rel_std": float(self.rel_std[j]), "identified": bool(self.identified[j]),
                      "at_bound": bool(self.at_bound[j]), "start": float(self.start[j]),
                      "bounds": [float(self.lower[j]), float(self.upper[j])],
                      "log": bool(self.log[j])}
        return out

    def residual_table(self) -> list[dict]:
        """One dict per measurement: label, value, sigma, model, residual, normalised residual."""
        labels = self.labels or tuple(str(i) for i in range(self.y.size))
        return [{"label": labels[i], "value": float(self.y[i]), "sigma": float(self.sigma[i]),
                 "model": float(self.prediction[i]), "residual": float(self.residuals[i]),
                 "normalized": float(self.normalized[i])} for i in range(self.y.size)]

    def to_dict(self) -> dict:
        """JSON-ready summary (non-finite floats are left for the caller to map to null)."""
        d = {"parameters": self.parameters(),
             "correlation": [[float(v) for v in row] for row in self.correlation],
             "residuals": self.residual_table(),
             "chi2": self.chi2, "dof": self.dof, "chi2_reduced": self.chi2_reduced,
             "chi2_p": self.chi2_p, "absolute_sigma": self.absolute_sigma,
             "condition_number": self.condition, "identifiable": self.identifiable,
             "warnings": list(self.warnings), "success": self.success,
             "message": self.message, "nfev": self.nfev,
             "n_model_points": self.n_model_points, "elapsed_s": self.elapsed_s}
        if self.bootstrap is not None:
            d["bootstrap"] = self.bootstrap.to_dict(self.names)
        return d


def _fmt(v: float) -> str:
    return f"{v:.3g}"
