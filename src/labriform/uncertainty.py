"""The uncertainty of fitted parameters, as a fit leaves it and a config file carries it.

:class:`ParameterUncertainty` holds fitted values (SI units) and their covariance in the fit's
own coordinates: ``z_j = ln x_j`` for a parameter fitted in log space (``log[j]``), ``z_j = x_j``
otherwise. In those coordinates the linearised fit is a normal distribution, so
:meth:`ParameterUncertainty.sample` draws ``z ~ N(z_hat, C_z)`` and maps back (``x = exp z``
for log parameters: every draw is positive). The natural-unit covariance a fit reports relates
to it by ``C_x = C_z * outer(g, g)`` with ``g_j = x_j`` for log parameters and 1 otherwise
(``dx/dln x = x``).

``labriform identify --out`` writes it as the ``[uncertainty]`` section of the fitted config
(:meth:`ParameterUncertainty.to_toml_lines`); :func:`labriform.io.load_config` reads it back
bitwise. Data layer: imports numpy and :mod:`labriform.params` only (a fit result is read by
duck typing, so nothing here depends on :mod:`labriform.fitting`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .params import PARAMETER_NAMES, ParameterError

__all__ = ["PSD_RTOL", "SYMMETRY_RTOL", "ParameterUncertainty", "UncertaintyError"]

#: the largest asymmetry accepted, relative to the largest covariance entry
SYMMETRY_RTOL = 1e-12
#: the most negative eigenvalue accepted, relative to the largest eigenvalue magnitude
PSD_RTOL = 1e-12


class UncertaintyError(ParameterError):
    """An invalid :class:`ParameterUncertainty` field: ``field`` names it, ``problem`` says
    what is wrong (so that a config reader can restate it with the file and section)."""

    def __init__(self, field: str, problem: str):
        super().__init__(f"ParameterUncertainty.{field} is invalid: {problem}")
        self.field = field
        self.problem = problem


def _num(v: float) -> str:
    return f"{float(v):.6g}"


@dataclass(frozen=True, eq=False)
class ParameterUncertainty:
    """Fitted parameters and their covariance in fit coordinates (see the module docstring).

    Parameters
    ----------
    names : (p,) distinct flat parameter names (:data:`labriform.params.PARAMETER_NAMES`).
    values : (p,) fitted values, SI units; > 0 where ``log``.
    log : (p,) True where the parameter was fitted as ``ln x``.
    covariance : (p, p) covariance of the fit coordinates ``z`` (``ln x`` where ``log``, else
        ``x`` in SI units): finite, symmetric within :data:`SYMMETRY_RTOL` of its largest entry,
        positive semi-definite within :data:`PSD_RTOL` (a zero variance is allowed).
    source : where it came from (a file, a fit); free text, not compared.

    The arrays are copied and made read-only. Equality is bitwise on names, log, values and
    covariance.
    """

    names: tuple[str, ...]
    values: np.ndarray
    log: tuple[bool, ...]
    covariance: np.ndarray
    source: str = ""

    def __post_init__(self):
        names = self.names
        if isinstance(names, str) or not isinstance(names, Sequence) or \
                not all(isinstance(n, str) for n in names):
            raise UncertaintyError("names", "must be a sequence of parameter names")
        names = tuple(names)
        if not names:
            raise UncertaintyError("names", "must name at least one parameter")
        for n in names:
            if n not in PARAMETER_NAMES:
                raise UncertaintyError("names", f"{n!r} is not a parameter name; valid names: "
                                       f"{', '.join(sorted(PARAMETER_NAMES))}")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise UncertaintyError("names", f"{', '.join(map(repr, dup))} given twice")
        p = len(names)
        log = self.log
        if isinstance(log, (str, bytes)) or not isinstance(log, Sequence | np.ndarray) or \
                not all(isinstance(v, bool | np.bool_) for v in log):
            raise UncertaintyError("log", "must be a sequence of booleans, one per name")
        log = tuple(bool(v) for v in log)
        if len(log) != p:
            raise UncertaintyError("log", f"must have one boolean per name ({p} names, "
                                   f"{len(log)} booleans)")
        try:
            values = np.array(self.values, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise UncertaintyError("values", "must be numbers, one per name") from None
        if values.shape != (p,):
            raise UncertaintyError("values", f"must have one number per name ({p} names, "
                                   f"shape {values.shape})")
        if not np.all(np.isfinite(values)):
            raise UncertaintyError("values", "must be finite numbers")
        for j in range(p):
            if log[j] and not values[j] > 0:
                raise UncertaintyError("values", f"{names[j]} = {float(values[j])!r} must be "
                                       "> 0: it is fitted in log space (log = true)")
        try:
            cov = np.array(self.covariance, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise UncertaintyError("covariance", f"must be a {p} x {p} array of numbers (one "
                                   "row and one column per name)") from None
        if cov.shape != (p, p):
            raise UncertaintyError("covariance", f"must be a {p} x {p} array of numbers (one "
                                   f"row and one column per name), not shape {cov.shape}")
        if not np.all(np.isfinite(cov)):
            raise UncertaintyError("covariance", "must be finite numbers")
        scale = float(np.max(np.abs(cov)))
        asym = np.abs(cov - cov.T)
        if asym.max() > SYMMETRY_RTOL * scale:
            a, b = np.unravel_index(int(np.argmax(asym)), asym.shape)
            raise UncertaintyError("covariance", f"must be symmetric: covariance[{a}][{b}] = "
                                   f"{float(cov[a, b])!r} but covariance[{b}][{a}] = "
                                   f"{float(cov[b, a])!r}")
        if np.any(np.diag(cov) < 0):
            j = int(np.argmin(np.diag(cov)))
            raise UncertaintyError("covariance", f"the variance of {names[j]} is negative "
                                   f"({float(cov[j, j])!r})")
        eig = np.linalg.eigvalsh(cov)
        emax = float(np.max(np.abs(eig)))
        if eig.min() < -PSD_RTOL * emax:
            raise UncertaintyError("covariance", "must be positive semi-definite: its smallest "
                                   f"eigenvalue is {_num(eig.min())} (largest {_num(eig.max())})")
        values.flags.writeable = False
        cov.flags.writeable = False
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "log", log)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "covariance", cov)
        object.__setattr__(self, "source", str(self.source))

    def __eq__(self, other):
        if not isinstance(other, ParameterUncertainty):
            return NotImplemented
        return (self.names == other.names and self.log == other.log
                and np.array_equal(self.values, other.values)
                and np.array_equal(self.covariance, other.covariance))

    __hash__ = None

    # ------------------------------------------------------------------------------ building
    @classmethod
    def from_fit(cls, fit, source: str = "") -> ParameterUncertainty:
        """From a fit result with ``names``, ``values``, ``covariance`` (natural units) and
        ``log`` (e.g. :class:`labriform.fitting.FitResult`): ``C_z = C_x / outer(g, g)``.

        If the fit also reports ``std`` and one is infinite (a direction the data say nothing
        about, where the fit's pseudo-inverse covariance is zero, not large), it is refused:
        the file would otherwise claim that parameter is known exactly.
        """
        names = tuple(fit.names)
        values = np.asarray(fit.values, dtype=float)
        log = tuple(bool(v) for v in fit.log)
        std = getattr(fit, "std", None)
        if std is not None:
            bad = [n for n, s in zip(names, np.asarray(std, dtype=float)) if not np.isfinite(s)]
            if bad:
                raise UncertaintyError("covariance", f"the data do not determine "
                                       f"{', '.join(bad)} (infinite standard error): no "
                                       "covariance describes that")
        cov_x = np.asarray(fit.covariance, dtype=float)
        g = np.where(log, values, 1.0) if len(log) == values.size else np.ones(values.size)
        with np.errstate(invalid="ignore", divide="ignore"):
            cov_z = cov_x / np.outer(g, g)
        return cls(names, values, log, cov_z, source)

    # ------------------------------------------------------------------------------ using
    @property
    def std(self) -> np.ndarray:
        """(p,) standard errors in natural (SI) units, linearised (delta method):
        ``sqrt(C_z[j, j]) * x_j`` for a log parameter, ``sqrt(C_z[j, j])`` otherwise."""
        g = np.where(self.log, self.values, 1.0)
        return np.sqrt(np.diag(self.covariance)) * g

    @property
    def natural_covariance(self) -> np.ndarray:
        """(p, p) linearised covariance in natural (SI) units, ``C_z * outer(g, g)``."""
        g = np.where(self.log, self.values, 1.0)
        return self.covariance * np.outer(g, g)

    def sample(self, n: int, seed: int) -> dict[str, np.ndarray]:
        """``n`` draws of the parameters: ``{name: (n,) array}`` in SI units.

        ``z ~ N(z_hat, C_z)`` in fit coordinates (``z_hat = ln x`` for log parameters), drawn
        as ``z_hat + (eps * sqrt(lambda)) @ V.T`` from the eigendecomposition ``C_z = V
        diag(lambda) V^T`` (no Cholesky, so a singular covariance, e.g. a zero variance, is
        fine; eigenvalues within the PSD tolerance below 0 count as 0), with ``eps`` standard
        normal from ``numpy.random.default_rng(seed)``; mapped back with ``exp`` for log
        parameters (every draw > 0). The same ``n`` and ``seed`` give the same draws.
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ParameterError(f"sample: n = {n!r} is invalid: must be a positive integer")
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ParameterError(f"sample: seed = {seed!r} is invalid: must be an integer >= 0")
        log = np.asarray(self.log, dtype=bool)
        mean = np.where(log, np.log(np.where(log, self.values, 1.0)), self.values)
        lam, V = np.linalg.eigh(self.covariance)
        factor = V * np.sqrt(np.clip(lam, 0.0, None))
        eps = np.random.default_rng(int(seed)).standard_normal((int(n), len(self.names)))
        z = mean + eps @ factor.T
        x = np.where(log, np.exp(np.where(log, z, 0.0)), z)
        return {name: np.ascontiguousarray(x[:, j]) for j, name in enumerate(self.names)}

    # ------------------------------------------------------------------------------ writing
    def to_toml_lines(self) -> list[str]:
        """The ``[uncertainty]`` section, floats by ``repr`` (they read back bitwise)."""
        def arr(vals):
            return "[" + ", ".join(repr(float(v)) for v in vals) + "]"
        lines = ["[uncertainty]",
                 ("# covariance of the fitted parameters in the fit's coordinates: ln(x) where "
                  "log = true, x (SI units) otherwise; values in SI units")]
        if self.source:
            lines.append(f"# from {' '.join(self.source.split())}")
        lines += ["names = [" + ", ".join(f'"{n}"' for n in self.names) + "]",
                  "log = [" + ", ".join("true" if v else "false" for v in self.log) + "]",
                  f"values = {arr(self.values)}",
                  "covariance = ["]
        lines += [f"    {arr(row)}," for row in self.covariance]
        lines.append("]")
        return lines
