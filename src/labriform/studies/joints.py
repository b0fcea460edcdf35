"""Figs 13 and 14 (paper section 5): forward speed of the different joints vs. frequency.

Fig 13 compares the FLX980 joints of depth 0.5, 1 and 1.5 mm (JF1–JF3, K_S from eq 33 with
JF1's E and kappa); fig 14 compares JF1 with the stiffer DM9850 joint JF4 of the same size.
Both extend to 3 Hz, beyond the experimental 2 Hz, as the paper does.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..params import ModelOptions
from . import figures as F
from .common import (AMPLITUDE_DEG, FULL, JF4_ALT, VALIDATION_RANGE_HZ, Progress, Resolution,
                     StudyResult, forward_by_joint, options_text, study_attrs)

__all__ = ["fig13", "fig14", "speed_by_joint_figure"]


def _joint_data(joints, resolution, options, engine, progress, data, objects=None
                ) -> xr.Dataset:
    freqs = np.asarray(resolution.joint_freqs(), dtype=float)
    if data is None:
        objects = objects or {}
        data = forward_by_joint([objects.get(j, j) for j in joints], freqs, options=options,
                                engine=engine, progress=progress)
    return data.sel(joint=list(joints)).copy()


def speed_by_joint_figure(ds: xr.Dataset, title: str):
    """Forward speed (cm/s, BL/s) vs. frequency, one line per joint of ``ds``."""
    fig, ax = F.figure(1, 1, size=(6.0, 4.0))
    a = ax[0][0]
    for j in ds["joint"].values:
        d = ds.sel(joint=j)
        a.plot(ds["freq"], 100 * d["speed_m_s"].values,
               label=f"{j} (K_S = {float(d['K_S']):.3g} N m/rad)",
               **F.JOINT_STYLE.get(str(j), dict(color="C3", ls="--", marker="d", mfc="none")))
    a.axvspan(VALIDATION_RANGE_HZ[1], float(ds["freq"].max()), color="0.93", zorder=0,
              label="beyond the tested 2 Hz")
    a.set(xlabel="fin-beat frequency (Hz)", ylabel="forward speed (cm/s)")
    a.set_ylim(bottom=0)
    F.speed_axis_bl(a)
    a.legend(loc="upper left")
    return F.finish(fig, title)


def _caption(fig_no: int, what: str, ds: xr.Dataset, options: ModelOptions) -> str:
    joints = ", ".join(f"{j} (K_S = {float(ds.sel(joint=j)['K_S']):.3g} N m/rad, K_D = "
                       f"{float(ds.sel(joint=j)['K_D']):.3g} N m s/rad)"
                       for j in ds["joint"].values)
    return (f"Fig {fig_no}. Steady forward speed vs. fin-beat frequency, {what}: {joints}. "
            f"Amplitude {AMPLITUDE_DEG:g} deg, P/R = 1; the shaded band lies beyond the "
            f"paper's experimental limit of 2 Hz. Model: {options_text(options)}.")


def fig13(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None,
          data: xr.Dataset | None = None) -> StudyResult:
    """JF1–JF3 forward speed vs. frequency to 3 Hz. ``data``: a :func:`forward_by_joint`
    Dataset holding these joints at ``resolution.joint_freqs()`` (else computed)."""
    options = options or ModelOptions()
    ds = _joint_data(["JF1", "JF2", "JF3"], resolution, options, engine, progress, data)
    ds.attrs.update(study_attrs("fig13", options, ds.attrs.get("engine", engine)))
    fig = speed_by_joint_figure(ds, "Fig 13 — FLX980 joints of depth 0.5, 1, 1.5 mm (JF1–JF3)")
    return StudyResult("fig13", "Joint depth: JF1–JF3 speed vs. frequency", ds, fig,
                       _caption(13, "FLX980 joints of depth 0.5, 1.0 and 1.5 mm", ds, options))


def fig14(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None,
          data: xr.Dataset | None = None) -> StudyResult:
    """JF1 vs. JF4 forward speed vs. frequency to 3 Hz (``data`` as for :func:`fig13`)."""
    options = options or ModelOptions()
    ds = _joint_data(["JF1", "JF4", JF4_ALT.name], resolution, options, engine, progress, data,
                     objects={JF4_ALT.name: JF4_ALT})
    ds.attrs.update(study_attrs("fig14", options, ds.attrs.get("engine", engine)))
    fig = speed_by_joint_figure(ds, "Fig 14 — joint material: FLX980 (JF1) vs. DM9850 (JF4)")
    return StudyResult("fig14", "Joint material: JF1 vs. JF4 speed vs. frequency", ds, fig,
                       _caption(14, "0.5 mm joints of FLX980 and DM9850 — JF4 as printed "
                                    "(kappa = K_D/K_S = 3.6 s, ten times JF1's) and, dashed, "
                                    "with K_D read as 6.4e-4 N m s (a suspected misprint; "
                                    "not the preset)", ds, options))
