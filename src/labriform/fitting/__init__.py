"""Generic bounded, weighted nonlinear least squares with linearised and bootstrap statistics.

:func:`fit` fits any model given as a function of a parameter vector
(``scipy.optimize.least_squares``, trust-region reflective, bounded, with positive parameters
in log space) and returns a :class:`FitResult`: fitted values, linearised standard errors and
correlations from the Jacobian at the optimum, residuals, reduced chi-square, identifiability
warnings and, optionally, bootstrap intervals (:class:`BootstrapResult`). :func:`predict`
propagates the fit's covariance to other predictions of the same parameters. Nothing here
knows about fish (the labriform model as such a function is
:class:`labriform.identify.MeasurementModel`), so the statistics are tested against cheap
analytic models (``tests/analysis/test_fitting.py``).

Statistics (notation: ``r_i = (f_i(x) - y_i) / sigma_i``, ``z`` the internal coordinates,
``z = log x`` for a log-space parameter, ``z = x / scale`` otherwise):

* covariance ``C_z = (J^T J)^-1`` with ``J = dr/dz`` at the optimum by central differences
  (step :data:`FD_STEP` in ``z``: 2 % of a log-space parameter, well above the fast engine's
  ~1e-4 relative accuracy); with ``absolute_sigma=False`` (no stds given) it is scaled by
  ``chi2_reduced``, as ``scipy.optimize.curve_fit`` does. Natural-unit errors follow by the
  delta method, ``std(x) = x std(z)`` for log-space parameters; the correlation matrix is the
  same in both coordinates.
* ``chi2_reduced = sum r_i^2 / (m - p)``; with honest stds it should be near 1.
* A parameter is reported as *not identified* (``identified`` False, a warning, and a
  standard error that is infinite or large rather than a confident-looking number) when the
  Jacobian is singular in its direction, its relative standard error exceeds
  :data:`REL_STD_LIMIT`, or it ends at a bound. Correlations above :data:`CORR_LIMIT` are
  warned about: the data then determine a combination of parameters better than either one.
"""

from .least_squares import fit, predict
from .results import BootstrapResult, FitResult
from .settings import (CHI2_P_LIMIT, CORR_LIMIT, DEFAULT_BOUND_FACTOR, FD_STEP, REL_STD_LIMIT,
                       SINGULAR_RTOL, BatchModel)

__all__ = ["FD_STEP", "REL_STD_LIMIT", "CORR_LIMIT", "SINGULAR_RTOL", "DEFAULT_BOUND_FACTOR",
           "CHI2_P_LIMIT", "BatchModel", "FitResult", "BootstrapResult", "fit", "predict"]
