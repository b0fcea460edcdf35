"""Figs 9–12 (paper section 4.4): the JF1 validation studies over fin-beat frequency.

Fig 9: anchored body, maximum feathering angle per cycle. Fig 10: forward speed (cm/s, BL/s).
Figs 11, 12: turning with the left fin only — turning period and radius. All at amplitude
25 deg with the symmetric sinusoid of eq 32. The paper's measurements are not part of this
copy of the paper, so the figures show the model alone.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..params import Gait, ModelOptions, paper_fish
from ..sweep import evaluate
from . import figures as F
from .common import (AMPLITUDE_DEG, FULL, Progress, Resolution, StudyResult,
                     forward_by_joint, options_text, study_attrs)

__all__ = ["fig09", "fig10", "fig11", "fig12", "turn_sweep"]

_GAIT = Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0)


def _caption_tail(options: ModelOptions) -> str:
    return f"JF1, amplitude {AMPLITUDE_DEG:g} deg, P/R = 1. Model: {options_text(options)}."


def fig09(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None) -> StudyResult:
    """Anchored body: maximum feathering angle per cycle vs. frequency (JF1).

    ``data``: dim ``freq`` [Hz]; ``max_feathering_deg`` [deg], ``mean_thrust_n`` [N].
    """
    options = options or ModelOptions()
    ds = evaluate({"freq": list(resolution.validation_freqs)}, fish=paper_fish("JF1"),
                  gait=_GAIT, options=options, experiment="anchored", engine=engine,
                  progress=progress)
    ds.attrs.update(study_attrs("fig09", options, ds.attrs.get("engine", engine), joint="JF1"))
    fig, ax = F.figure(1, 1, size=(5.6, 3.8))
    a = ax[0][0]
    a.plot(ds["freq"], ds["max_feathering_deg"], label="model, JF1", **F.JOINT_STYLE["JF1"])
    a.axvline(1.5, color="0.5", ls="--", lw=0.8,
              label="1.5 Hz: paper's model–measurement match ends")
    a.set(xlabel="fin-beat frequency (Hz)", ylabel="max feathering angle (deg)",
          title="anchored body, recovery-stroke maximum")
    a.set_ylim(bottom=0)
    a.legend(loc="best")
    F.finish(fig, "Fig 9 — max feathering angle vs. fin-beat frequency (anchored, JF1)")
    cap = ("Fig 9. Maximum feathering angle per cycle with the body anchored, vs. fin-beat "
           "frequency. " + _caption_tail(options))
    return StudyResult("fig09", "Anchored body: max feathering angle vs. frequency (JF1)", ds,
                       fig, cap)


def fig10(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None,
          data: xr.Dataset | None = None) -> StudyResult:
    """JF1 forward speed vs. frequency in cm/s and BL/s.

    ``data`` may be a :func:`forward_by_joint` Dataset holding JF1 at the validation
    frequencies (reused by :func:`labriform.studies.reproduce.run_all`); otherwise computed.
    """
    options = options or ModelOptions()
    freqs = np.asarray(resolution.validation_freqs, dtype=float)
    if data is None:
        data = forward_by_joint(["JF1"], freqs, options=options, engine=engine,
                                progress=progress)
    ds = data.sel(joint="JF1").sel(freq=freqs).copy()
    ds.attrs.update(study_attrs("fig10", options, data.attrs.get("engine", engine),
                                joint="JF1"))
    fig, ax = F.figure(1, 1, size=(5.6, 3.8))
    a = ax[0][0]
    a.plot(freqs, 100 * ds["speed_m_s"].values, label="model, JF1", **F.JOINT_STYLE["JF1"])
    a.set(xlabel="fin-beat frequency (Hz)", ylabel="forward speed (cm/s)",
          title="forward swimming, steady speed")
    a.set_ylim(bottom=0)
    F.speed_axis_bl(a)
    a.legend(loc="upper left")
    F.finish(fig, "Fig 10 — forward speed vs. fin-beat frequency (JF1)")
    cap = ("Fig 10. Steady forward speed (mean over 10 cycles after 30 s) vs. fin-beat "
           "frequency, in cm/s (left) and body lengths per second (right). "
           + _caption_tail(options))
    return StudyResult("fig10", "Forward speed vs. frequency (JF1)", ds, fig, cap)


def turn_sweep(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
               engine: str = "fast", progress: Progress | None = None) -> xr.Dataset:
    """Turning with the left fin only (JF1) over the validation frequencies: dim ``freq``."""
    options = options or ModelOptions()
    ds = evaluate({"freq": list(resolution.validation_freqs)}, fish=paper_fish("JF1"),
                  gait=_GAIT, options=options, experiment="turn", engine=engine,
                  progress=progress)
    ds.attrs.update(study_attrs("turn_sweep", options, ds.attrs.get("engine", engine),
                                joint="JF1"))
    return ds


def _turn_figure(key: str, var: str, scale: float, ylabel: str, title: str,
                 resolution, options, engine, progress, data) -> StudyResult:
    options = options or ModelOptions()
    ds = data if data is not None else turn_sweep(resolution, options=options, engine=engine,
                                                  progress=progress)
    ds = ds.copy()
    ds.attrs["study"] = key
    fig, ax = F.figure(1, 1, size=(5.6, 3.8))
    a = ax[0][0]
    a.plot(ds["freq"], scale * ds[var].values, label="model, JF1 (left fin only)",
           **F.JOINT_STYLE["JF1"])
    a.set(xlabel="fin-beat frequency (Hz)", ylabel=ylabel, title="turning with the left fin")
    a.set_ylim(bottom=0)
    a.legend(loc="best")
    F.finish(fig, f"Fig {int(key[3:])} — {title} vs. fin-beat frequency (JF1)")
    cap = (f"Fig {int(key[3:])}. {title[0].upper() + title[1:]} when turning with the left fin "
           f"only (the right fin rests on its stopper at 90 deg), over 10 cycles after 30 s, "
           f"vs. fin-beat frequency. " + _caption_tail(options))
    return StudyResult(key, f"{title[0].upper() + title[1:]} vs. frequency (JF1)", ds, fig, cap)


def fig11(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None,
          data: xr.Dataset | None = None) -> StudyResult:
    """Turning period vs. frequency (JF1); ``data`` may be a :func:`turn_sweep` Dataset."""
    return _turn_figure("fig11", "turning_period_s", 1.0, "turning period (s)",
                        "turning period", resolution, options, engine, progress, data)


def fig12(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None,
          data: xr.Dataset | None = None) -> StudyResult:
    """Turning radius vs. frequency (JF1); ``data`` may be a :func:`turn_sweep` Dataset."""
    return _turn_figure("fig12", "turning_radius_m", 100.0, "turning radius (cm)",
                        "turning radius", resolution, options, engine, progress, data)

