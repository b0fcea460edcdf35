"""What the model's readings of the paper change: the stopper and the flow options.

DESIGN §3 items 6 and 12: the paper's "Lambda = 0 during the power stroke" is read by default
as a reset of the fin onto its stopper at each power stroke (``stopper="reset"``); the other
reading keeps the one-sided stopper all cycle long, so a slow fin may enter the power stroke
still feathered (``"contact"``). The paper's anchored-body assumption ignores the body's motion
in the blade-element velocities (``flow="anchored"``); ``"relative"`` uses the velocity relative
to the water. This study repeats the joint comparison of figs 13 and 15 (JF1–JF3) under the
four combinations, so the report can show which findings hinge on a reading.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import xarray as xr

from ..params import ModelOptions
from . import figures as F
from .checks import Claim, Finding
from .common import (AMPLITUDE_DEG, FULL, Progress, Resolution, StudyResult, forward_by_joint,
                     options_text, stage_progress, study_attrs)

__all__ = ["OPTION_SETS", "option_sets", "options_study", "by_option", "option_findings"]

#: the combinations compared: label -> (stopper, flow)
OPTION_SETS = {
    "reset, anchored (default)": ("reset", "anchored"),
    "contact, anchored": ("contact", "anchored"),
    "reset, relative": ("reset", "relative"),
    "contact, relative": ("contact", "relative"),
}
_JOINTS = ("JF1", "JF2", "JF3")


def option_sets(base: ModelOptions | None = None) -> dict[str, ModelOptions]:
    """The :data:`OPTION_SETS` applied to ``base`` (its other options kept)."""
    base = base or ModelOptions()
    return {k: replace(base, stopper=s, flow=fl) for k, (s, fl) in OPTION_SETS.items()}


def options_study(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
                  engine: str = "fast", progress: Progress | None = None,
                  joints=_JOINTS) -> StudyResult:
    """Forward speed and efficiency of ``joints`` vs. frequency under each option set.

    ``data``: dims ``(option, joint, freq)``; coordinates ``stopper``, ``flow`` per option.
    """
    sets = option_sets(options)
    freqs = list(resolution.option_freqs)
    stages = stage_progress(progress, [len(joints) * len(freqs)] * len(sets))
    parts = []
    for (label, opt), prog in zip(sets.items(), stages):
        parts.append(forward_by_joint(list(joints), freqs, options=opt, engine=engine,
                                      progress=prog))
    engines = sorted({p.attrs.get("engine", engine) for p in parts})
    ds = xr.concat(parts, dim="option", coords="minimal", compat="override",
                   combine_attrs="drop")
    ds = ds.assign_coords(option=("option", list(sets)),
                          stopper=("option", [o.stopper for o in sets.values()]),
                          flow=("option", [o.flow for o in sets.values()]))
    base = options or ModelOptions()
    ds.attrs = study_attrs("options", base, ",".join(engines))
    for k in ("option_stopper", "option_flow"):
        ds.attrs.pop(k, None)
    fig = _plot(ds)
    cap = ("Model options. Forward speed (top) and mechanical efficiency (bottom) of JF1–JF3 vs. "
           "fin-beat frequency under the two readings of the stopper (reset at each power "
           "stroke / one-sided contact all cycle) and of the flow (anchored body / velocity "
           f"relative to the water). Speed panels share one scale; each efficiency panel has its "
           f"own. Amplitude {AMPLITUDE_DEG:g} deg, P/R = 1. Other options: "
           f"{options_text(base).split(', ', 2)[2]}.")
    return StudyResult("options", "What the stopper and flow readings change", ds, fig, cap)


def _plot(ds: xr.Dataset):
    n = ds.sizes["option"]
    fig, ax = F.figure(2, n, size=(3.1 * n, 5.6))
    f = ds["freq"].values
    vmax = np.nanmax(100 * ds["speed_m_s"].values) if np.isfinite(ds["speed_m_s"]).any() else 1
    emax = np.nanmax(100 * ds["efficiency"].values) if np.isfinite(ds["efficiency"]).any() else 1
    for i, opt in enumerate(ds["option"].values):
        for j in ds["joint"].values:
            d = ds.sel(option=opt, joint=j)
            st = F.JOINT_STYLE.get(str(j), {})
            ax[0][i].plot(f, 100 * d["speed_m_s"].values, label=str(j), **st)
            ax[1][i].plot(f, 100 * d["efficiency"].values, label=str(j), **st)
        ax[0][i].set(title=f"stopper {ds['stopper'].values[i]}, flow {ds['flow'].values[i]}",
                     ylim=(min(0, np.nanmin(100 * ds["speed_m_s"].values)), 1.1 * vmax))
        # efficiency differs by orders of magnitude between readings: each panel its own scale
        e = 100 * ds["efficiency"].sel(option=opt).values
        top = np.nanmax(e) if np.isfinite(e).any() and np.nanmax(e) > 0 else emax
        ax[1][i].set(xlabel="fin-beat frequency (Hz)", ylim=(0, 1.1 * top))
    ax[0][0].set_ylabel("forward speed (cm/s)")
    ax[1][0].set_ylabel("mechanical efficiency (%)")
    ax[0][0].legend(loc="upper left")
    return F.finish(fig, "Model options — stopper and flow readings, JF1–JF3")


# ------------------------------------------------------------- findings per option set

def by_option(ds: xr.Dataset) -> dict[str, xr.Dataset]:
    """The option study's data split by option set: label -> a ``(joint, freq)`` Dataset whose
    ``option_stopper`` / ``option_flow`` attributes name that set's readings (the joint checks'
    reasons read them)."""
    out = {}
    for label in ds["option"].values:
        sub = ds.sel(option=label)
        sub.attrs = dict(ds.attrs, option_stopper=str(sub["stopper"].values),
                         option_flow=str(sub["flow"].values))
        out[str(label)] = sub
    return out


def option_findings(result: StudyResult, claims: Sequence[Claim]) -> dict[str, list[Finding]]:
    """The one-Dataset ``claims`` (the joint findings of figs 13 and 15) evaluated on the data of
    each option set of :func:`options_study`: label -> findings, with source ``"options"``."""
    return {label: [c.evaluate_dataset(sub, result.key) for c in claims]
            for label, sub in by_option(result.data).items()}
