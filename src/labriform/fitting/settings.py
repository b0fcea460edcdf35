"""The fitter's settings: finite-difference step, identifiability limits, default bounds."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: finite-difference step in internal coordinates (log space: 2 % of the value)
FD_STEP = 0.02
#: relative standard error above which a parameter counts as not identified (100 %)
REL_STD_LIMIT = 1.0
#: |correlation| above which a pair of parameters is warned about
CORR_LIMIT = 0.99
#: singular values below this fraction of the largest are treated as zero (no information)
SINGULAR_RTOL = 1e-9
#: default bounds of a log-space parameter: start / factor .. start * factor
DEFAULT_BOUND_FACTOR = 1e3
#: chi-square p-value below which the fit is reported as inconsistent with the stds
CHI2_P_LIMIT = 1e-3
#: a model prediction that is NaN (a design that cannot run) costs this normalised residual
_NAN_RESIDUAL = 1e6

BatchModel = Callable[[np.ndarray], np.ndarray]
