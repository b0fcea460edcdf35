"""Figs 13 and 14 (paper section 5): forward speed of the different joints vs. frequency.

Fig 13 compares the FLX980 joints of depth 0.5, 1 and 1.5 mm (JF1–JF3, K_S from eq 33 with
JF1's E and kappa); fig 14 compares JF1 with the stiffer DM9850 joint JF4 of the same size.
Both extend to 3 Hz, beyond the experimental 2 Hz, as the paper does.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import xarray as xr

from ..params import ModelOptions
from . import figures as F
from .checks import Claim, Outcome, Results, cm, interior_max, pct
from .common import (AMPLITUDE_DEG, FULL, JF4_ALT, VALIDATION_RANGE_HZ, Progress, Resolution,
                     StudyResult, forward_by_joint, options_text, study_attrs)

__all__ = ["fig13", "fig14", "speed_by_joint_figure", "JointCheck", "rank_check", "peak_check",
           "CLAIMS"]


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


# ------------------------------------------------------------- findings: figs 13, 14
# The joint-ranking checks read one (joint, freq) forward Dataset, so fig 15's findings
# (:mod:`.efficiency`) and the model-option study reuse them.

def _best(ds: xr.Dataset, var: str, joints) -> list[str]:
    """Name of the joint with the largest ``var`` at each frequency of ``ds``."""
    sub = ds[var].sel(joint=list(joints)).transpose("joint", "freq").values
    safe = np.where(np.isfinite(sub), sub, -np.inf)
    return [str(joints[i]) for i in np.argmax(safe, axis=0)]


def _feathering_note(ds: xr.Dataset, joints=("JF1", "JF3")) -> str:
    """Max feathering angle of two joints at the lowest and highest frequency."""
    f = ds["freq"].values
    parts = []
    for j in joints:
        if j in ds["joint"].values:
            m = ds["max_feathering_deg"].sel(joint=j).values
            parts.append(f"{j} {m[0]:.0f}° at {f[0]:g} Hz and {m[-1]:.0f}° at {f[-1]:g} Hz")
    return "; ".join(parts)


def _softer_wins_reason(ds: xr.Dataset, what: str) -> str:
    """Why, with the reset stopper, the most flexible joint wins at every frequency."""
    opt = ds.attrs.get("option_stopper", "reset")
    note = _feathering_note(ds)
    if opt == "reset":
        return (f"With the stopper read as a reset (fin put back on the stopper at the start of "
                f"every power stroke), the power stroke is identical for every joint: the fin "
                f"is vertical and rigid whatever K_S. The joint acts only in the recovery "
                f"stroke, where a softer joint feathers further (max feathering {note}) and so "
                f"drags less. Nothing in this reading penalises softness — no late return onto "
                f"the stopper, no fabrication limit on the angle — so the most flexible joint "
                f"has the higher {what} at every frequency; a stiffer joint cannot win.")
    return (f"Under stopper = {opt} the softer joint still feathers further in the recovery "
            f"stroke (max feathering {note}), and the cost of a late return onto the stopper "
            f"does not outweigh that gain on this grid, so the most flexible joint keeps the "
            f"higher {what}.")


def _no_peak_reason(ds: xr.Dataset, var: str) -> str:
    flow = ds.attrs.get("option_flow", "anchored")
    base = ("The quasi-steady blade-element loads grow with the square of the fin's speed, so "
            "thrust grows with frequency while the body's drag grows with the square of its "
            "speed: speed rises about in proportion to frequency")
    if var == "speed_m_s":
        extra = (", and with the reset stopper more feathering at higher frequency only lowers "
                 "the recovery drag further. ") if ds.attrs.get("option_stopper") == "reset" \
            else ". "
        tail = ("With flow = anchored the fin's thrust does not even feel the body's speed. "
                if flow == "anchored" else "")
        return (base + extra + tail + "Nothing in the model saturates below 3 Hz — no "
                "servo rate limit in the model runs (as in the paper), no fabrication limit on "
                "feathering, no fin flexibility — so there is no optimal frequency.")
    return ("Mechanical efficiency is W_b / W_T with W_b = ½ ρ V³ S_A C_D T0 and W_T growing "
            "as the cube of the fin's speed, so η scales as (V/f)³, i.e. as St⁻³ (eq 38). "
            "The model's V/f rises with frequency (more feathering, less recovery drag), so η "
            "rises monotonically and has no interior maximum on the grid.")


#: a check of the joint findings: a ``(joint, freq)`` forward Dataset -> :data:`Outcome`
JointCheck = Callable[[xr.Dataset], Outcome]


def rank_check(var: str, winner: str, rivals, low: bool, split: float | None, what: str
               ) -> JointCheck:
    """Whether ``winner`` has the largest ``var`` of ``rivals``: at every grid frequency above
    (``low=False``) or below (``low=True``) ``split`` [Hz], or with ``split=None`` at the
    highest (lowest) frequency alone. ``what`` names ``var`` in the texts."""
    def check(ds: xr.Dataset):
        joints = [j for j in rivals if j in ds["joint"].values]
        if winner not in joints or len(joints) < 2:
            return None, "joints missing from the data", ""
        f = ds["freq"].values
        best = _best(ds, var, joints)
        if split is None:
            sel = [0] if low else [f.size - 1]
        else:
            sel = [i for i, x in enumerate(f) if (x < split if low else x > split)]
        if not sel:
            return None, f"no frequency {'below' if low else 'above'} {split:g} Hz on the grid", ""
        wins = [f[i] for i in sel if best[i] == winner]
        losers = sorted({best[i] for i in sel if best[i] != winner})
        ok = len(wins) == len(sel)
        scale = cm if var == "speed_m_s" else pct
        i_end = sel[0] if low else sel[-1]
        vals = ", ".join(f"{j} {scale(float(ds[var].sel(joint=j).values[i_end]))}"
                         for j in joints)
        if split is not None:
            model = (f"{winner} has the highest {what} at {len(wins)} of {len(sel)} "
                     f"frequencies {'below' if low else 'above'} {split:g} Hz; at "
                     f"{f[i_end]:g} Hz: {vals}")
        else:
            model = f"at {f[i_end]:g} Hz the highest {what} is {best[i_end]}'s: {vals}"
        if not ok:
            model += f" (best there: {', '.join(losers)})"
        order = [str(j) for j in ds["K_S"].sel(joint=joints).to_series()
                 .sort_values().index]
        reason = ""
        if not ok:
            softest = order[0]
            if all(best[i] == softest for i in range(f.size)):
                reason = _softer_wins_reason(ds, what)
            else:
                cross = [f"{f[i]:g}" for i in range(1, f.size) if best[i] != best[i - 1]]
                reason = (f"The ranking changes at {', '.join(cross) or 'no'} Hz in the model, "
                          f"not where the paper puts it.")
        return ok, model, reason
    return check


def peak_check(var: str, joints, what: str) -> JointCheck:
    """Whether ``var`` of each of ``joints`` peaks strictly inside the frequency grid."""
    def check(ds: xr.Dataset):
        joints_ = [j for j in joints if j in ds["joint"].values]
        f = ds["freq"].values
        if f.size < 3 or not joints_:
            return None, "fewer than 3 frequencies on the grid", ""
        parts, oks = [], []
        for j in joints_:
            y = ds[var].sel(joint=j).values
            ok, i = interior_max(y)
            oks.append(ok)
            parts.append(f"{j}: maximum at {f[i]:g} Hz" + ("" if ok else
                                                           " (the end of the grid)"))
        ok = all(oks)
        model = f"{what} over {f[0]:g}–{f[-1]:g} Hz — " + "; ".join(parts)
        return ok, model, "" if ok else _no_peak_reason(ds, var)
    return check


def _jf1_fastest(results: Results) -> Outcome:
    ds = results["fig13"].data
    extra = results.get("fig14")
    f = ds["freq"].values
    m = (f >= VALIDATION_RANGE_HZ[0] - 1e-9) & (f <= VALIDATION_RANGE_HZ[1] + 1e-9)
    tops = {str(j): float(np.nanmax(ds["speed_m_s"].sel(joint=j).values[m]))
            for j in ds["joint"].values}
    if extra is not None and "JF4" in extra.data["joint"].values:
        e = extra.data
        fm = (e["freq"].values >= VALIDATION_RANGE_HZ[0] - 1e-9) & \
             (e["freq"].values <= VALIDATION_RANGE_HZ[1] + 1e-9)
        tops["JF4"] = float(np.nanmax(e["speed_m_s"].sel(joint="JF4").values[fm]))
    best = max(tops, key=tops.get)
    ok = best == "JF1"
    model = ("top speed within the tested 0.5–2 Hz: "
             + ", ".join(f"{j} {cm(v)}" for j, v in tops.items()))
    return ok, model, "" if ok else _softer_wins_reason(ds, "speed")


def _fig14(low: bool):
    def check(results: Results):
        ds = results["fig14"].data
        f = ds["freq"].values
        a = ds["speed_m_s"].sel(joint="JF1").values
        b = ds["speed_m_s"].sel(joint="JF4").values
        i = 0 if low else f.size - 1
        ok = bool(a[i] > b[i]) if low else bool(b[i] > a[i])
        cross = [f"{f[k]:g}" for k in range(1, f.size) if (a[k] > b[k]) != (a[k - 1] > b[k - 1])]
        model = (f"at {f[i]:g} Hz: JF1 {cm(a[i])}, JF4 {cm(b[i])}; the curves cross at "
                 f"{', '.join(cross) + ' Hz' if cross else 'no grid frequency'}")
        lam4 = float(np.nanmax(ds["max_feathering_deg"].sel(joint="JF4").values))
        model += f"; JF4 feathers at most {lam4:.1f}° on the grid"
        alt = [j for j in ds["joint"].values if str(j).startswith("JF4 (")]
        if alt:
            c = ds["speed_m_s"].sel(joint=alt[0]).values
            model += f"; with K_D = 6.4e-4 (suspected misprint) JF4 gives {cm(c[i])}"
        reason = ""
        if not ok:
            lam = float(np.nanmax(ds["max_feathering_deg"].sel(joint="JF4").values))
            reason = (f"JF4's printed K_D = 0.0064 N m s (kappa = 3.6 s, ten times JF1's) damps "
                      f"the joint so hard that the fin barely feathers (at most {lam:.1f}° on the "
                      f"grid): with the symmetric stroke a non-feathering fin pushes as much "
                      f"water forward in the recovery as backward in the power stroke, so JF4 "
                      f"makes almost no net thrust at any frequency.")
            if alt:
                c = ds["speed_m_s"].sel(joint=alt[0]).values
                reason += (f" Read as 6.4e-4, JF4 reaches {cm(float(np.nanmax(c)))} — "
                           f"{'above' if np.nanmax(c) > np.nanmax(a) else 'still below'} JF1's "
                           f"{cm(float(np.nanmax(a)))} — but the preset keeps the printed value.")
        return ok, model, reason
    return check


#: the paper's findings on figs 13 and 14 (sections 4.2, 5)
CLAIMS: list[Claim] = [
    Claim(key="4.2", section="4.2", source="fig13",
          paper="Among the joints of section 2, JF1 results in the highest forward speed in the "
                "tested frequency range.",
          check="JF1's top speed over 0.5–2 Hz exceeds that of JF2, JF3 (and JF4).",
          test=_jf1_fastest),
    Claim(key="13a", section="5", source="fig13",
          paper="JF1 (least flexible of JF1–JF3) is the fastest at higher fin-beat frequencies "
                "(above 1.75 Hz).",
          check="At every grid frequency above 1.75 Hz, JF1 has the highest speed of JF1–JF3.",
          test=rank_check("speed_m_s", "JF1", ("JF1", "JF2", "JF3"), low=False, split=1.75,
                          what="speed"),
          on_dataset=True),
    Claim(key="13b", section="5", source="fig13",
          paper="For lower frequencies JF3 (most flexible) outperforms the other two: the more "
                "flexible joint is better at low frequency.",
          check="At every grid frequency below 1.75 Hz, JF3 has the highest speed of JF1–JF3.",
          test=rank_check("speed_m_s", "JF3", ("JF1", "JF2", "JF3"), low=True, split=1.75,
                          what="speed"),
          on_dataset=True),
    Claim(key="13c", section="5", source="fig13",
          paper="The forward speed drops after reaching an optimal frequency, for each joint "
                "(model extended to 3 Hz).",
          check="Each of JF1–JF3 has its speed maximum strictly inside the frequency grid "
                "(to 3 Hz).",
          test=peak_check("speed_m_s", ("JF1", "JF2", "JF3"), "speed"),
          on_dataset=True),
    Claim(key="14a", section="5", source="fig14",
          paper="JF1 outperforms JF4 at lower frequencies.",
          check="At the lowest grid frequency JF1 is faster than JF4.",
          test=_fig14(low=True)),
    Claim(key="14b", section="5", source="fig14",
          paper="JF4 starts to outperform JF1 at higher frequencies.",
          check="At the highest grid frequency (3 Hz) JF4 is faster than JF1.",
          test=_fig14(low=False)),
]
