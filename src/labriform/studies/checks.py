"""The vocabulary of the paper's findings: a registry entry (:class:`Claim`), its verdict
(:class:`Finding`) and the small numeric helpers the checks share.

Each study module keeps the checks of the findings its data test, as a list of :class:`Claim`
beside the study; :mod:`.findings` assembles them into one registry and evaluates it. These
types sit below both so that neither imports the other's caller.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .common import StudyResult

__all__ = ["STATUS", "Finding", "Claim", "Outcome", "Results", "cm", "pct",
           "strictly_monotone", "interior_max", "spearman"]

STATUS = {True: "reproduced", False: "not reproduced", None: "not evaluated"}

#: study key -> its result, as :func:`labriform.studies.run_all` collects them
Results = Mapping[str, StudyResult]
#: what a check returns: (verdict or ``None`` when undecidable, what the model gives, the
#: physical reason where not reproduced)
Outcome = tuple[bool | None, str, str]


@dataclass(frozen=True)
class Finding:
    """One qualitative finding of the paper and what the model makes of it.

    Attributes
    ----------
    key : str
        Short identifier, e.g. ``"13a"``.
    section : str
        Paper section, e.g. ``"5"``.
    source : str
        Figure or table key of the study that tests it, e.g. ``"fig13"``.
    paper : str
        The paper's statement.
    check : str
        How the model data are tested.
    model : str
        What the model gives, with numbers.
    reproduced : bool or None
        The verdict; ``None`` when it could not be evaluated.
    reason : str
        Where not reproduced: the physical reason in the model.
    """

    key: str
    section: str
    source: str
    paper: str
    check: str
    model: str
    reproduced: bool | None
    reason: str = ""

    @property
    def status(self) -> str:
        return STATUS[self.reproduced]

    def as_dict(self) -> dict:
        return {"key": self.key, "section": self.section, "source": self.source,
                "paper": self.paper, "check": self.check, "model": self.model,
                "status": self.status, "reason": self.reason}


@dataclass(frozen=True)
class Claim:
    """One finding of the paper and how the model's study data are checked against it.

    Attributes
    ----------
    key : str
        Short identifier, e.g. ``"13a"``.
    section : str
        Where in the paper, e.g. ``"5"``.
    source : str
        Key of the study whose data the check reads, e.g. ``"fig13"``.
    paper : str
        The paper's statement.
    check : str
        How the model data are tested, in words.
    test : callable
        The check. It returns an :data:`Outcome`: the verdict, what the model gives and, where
        not reproduced, the physical reason in the model. With ``on_dataset`` it takes the
        ``source`` study's Dataset, else the mapping of every study's result.
    on_dataset : bool
        Whether ``test`` reads a ``(joint, freq)`` forward Dataset alone, so it can be rerun
        on the data of each model-option set (the joint findings of figs 13 and 15).
    """

    key: str
    section: str
    source: str
    paper: str
    check: str
    test: Callable[..., Outcome]
    on_dataset: bool = False

    def finding(self, outcome: Outcome, source: str | None = None) -> Finding:
        ok, model, reason = outcome
        return Finding(self.key, self.section, source or self.source, self.paper, self.check,
                       model, ok, reason)

    def evaluate(self, results: Results) -> Finding:
        """The finding on the study results; not evaluated when ``source`` was not run."""
        if self.source not in results:
            return self.finding((None, f"study {self.source} not run", ""))
        arg = results[self.source].data if self.on_dataset else results
        return self.finding(self.test(arg))

    def evaluate_dataset(self, ds: xr.Dataset, source: str | None = None) -> Finding:
        """The finding on one ``(joint, freq)`` Dataset (only for ``on_dataset`` claims)."""
        if not self.on_dataset:
            raise ValueError(f"finding {self.key} reads several studies, not one Dataset")
        return self.finding(self.test(ds), source)


# ---------------------------------------------------------------------------- helpers

def cm(v: float) -> str:
    """A speed [m/s] as ``"1.23 cm/s"``."""
    return f"{100 * v:.2f} cm/s"


def pct(v: float) -> str:
    """A fraction as ``"1.23 %"``."""
    return f"{100 * v:.2f} %"


def strictly_monotone(y: np.ndarray, increasing: bool) -> bool:
    d = np.diff(np.asarray(y, dtype=float))
    return bool(d.size > 0 and np.all(np.isfinite(d)) and (np.all(d > 0) if increasing
                                                           else np.all(d < 0)))


def interior_max(y: np.ndarray, rel: float = 1e-3) -> tuple[bool, int]:
    """Whether ``y`` peaks strictly inside its range: the maximum is not at either end and
    both ends lie below it by more than ``rel`` of the maximum."""
    y = np.asarray(y, dtype=float)
    if y.size < 3 or not np.isfinite(y).all():
        return False, int(np.nanargmax(y)) if np.isfinite(y).any() else -1
    i = int(np.argmax(y))
    tol = rel * abs(y[i])
    return bool(0 < i < y.size - 1 and y[0] < y[i] - tol and y[-1] < y[i] - tol), i


def spearman(x, y) -> float:
    """Spearman rank correlation over the finite pairs (NaN for fewer than 3 or no spread)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return math.nan
    from scipy.stats import rankdata
    rx, ry = rankdata(x[ok]), rankdata(y[ok])   # ties share their average rank
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])
