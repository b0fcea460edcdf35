"""Fig 8 (paper section 4.3): rigid joint with asymmetric strokes vs. the flexible joint JF1.

The rigid joint needs a power stroke faster than the recovery stroke to make net thrust; P/R is
the power-stroke speed over the recovery-stroke speed (DESIGN §3 item 14), so with power-stroke
time ``T_p`` the cycle lasts ``T_p (1 + P/R)`` and the effective fin-beat frequency is
``1 / (T_p (1 + P/R))``. JF1 runs the symmetric sinusoid (P/R = 1). The paper's servos top out at
200 deg/s (section 4.1); the model runs without that limit (as the paper's model runs) and the
study marks where each gait would exceed it.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..params import Gait, ModelOptions, paper_fish
from ..sweep import evaluate_points
from . import figures as F
from .checks import Claim, Outcome, Results, cm
from .common import (AMPLITUDE_DEG, FULL, SERVO_RATE_LIMIT_DEG_S, Progress, Resolution,
                     StudyResult, options_text, stage_progress, study_attrs)

__all__ = ["fig08", "servo_limited_tp", "CLAIMS"]


def servo_limited_tp(amplitude_deg: float = AMPLITUDE_DEG,
                     rate_limit_deg_s: float = SERVO_RATE_LIMIT_DEG_S) -> float:
    """Shortest power-stroke time [s] the servo can run: peak rate ``pi gamma_A / T_p`` (the
    half-cosine stroke of DESIGN §3 item 14; eq 32 for P/R = 1) equal to the rate limit."""
    return math.pi * amplitude_deg / rate_limit_deg_s


def fig08(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None) -> StudyResult:
    """Forward speed of the rigid joint (P/R in ``resolution.prs``) and of JF1 vs. ``T_p``.

    Returns
    -------
    StudyResult
        ``data`` has dims ``(case, T_p)``: cases ``rigid P/R=k`` and ``JF1``; the forward
        metrics, the effective frequency ``freq`` [Hz], the servo's peak rate
        ``peak_rate_deg_s`` and ``servo_feasible`` (1 where the gait respects 200 deg/s).
    """
    options = options or ModelOptions()
    tp = np.asarray(resolution.tp, dtype=float)
    prs = np.asarray(resolution.prs, dtype=float)
    base_gait = Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0)
    p_rigid, p_flex = stage_progress(progress, [prs.size * tp.size, tp.size])
    pr_col = np.repeat(prs, tp.size)
    tp_col = np.tile(tp, prs.size)
    rigid = evaluate_points({"freq": 1.0 / (tp_col * (1.0 + pr_col)), "pr": pr_col},
                            fish=paper_fish("rigid"), gait=base_gait, options=options,
                            engine=engine, progress=p_rigid)
    flex = evaluate_points({"freq": 1.0 / (2.0 * tp)}, fish=paper_fish("JF1"), gait=base_gait,
                           options=options, engine=engine, progress=p_flex)
    cases = [f"rigid P/R={p:g}" for p in prs] + ["JF1"]
    case_pr = np.concatenate([prs, [1.0]])
    shape = (prs.size, tp.size)
    data = {}
    for k in rigid.data_vars:
        arr = np.vstack([rigid[k].values.reshape(shape), flex[k].values[None, :]])
        data[k] = (("case", "T_p"), arr, rigid[k].attrs)
    freq = 1.0 / (tp[None, :] * (1.0 + case_pr[:, None]))
    peak = np.degrees(math.pi * math.radians(AMPLITUDE_DEG) / tp)[None, :].repeat(len(cases), 0)
    data["freq"] = (("case", "T_p"), freq, {"units": "Hz", "long_name": "effective fin-beat "
                                                                         "frequency"})
    data["peak_rate_deg_s"] = (("case", "T_p"), peak, {"units": "deg/s"})
    data["servo_feasible"] = (("case", "T_p"),
                              (peak <= SERVO_RATE_LIMIT_DEG_S * (1 + 1e-9)).astype(np.int8),
                              {"units": "1", "long_name": f"peak servo rate <= "
                                                          f"{SERVO_RATE_LIMIT_DEG_S:g} deg/s"})
    ds = xr.Dataset(data, coords={
        "case": ("case", cases),
        "T_p": ("T_p", tp, {"units": "s", "long_name": "power-stroke time"}),
        "pr": ("case", case_pr, {"units": "1", "long_name": "P/R"}),
        "joint": ("case", ["rigid"] * prs.size + ["JF1"]),
    })
    ds.attrs.update(study_attrs("fig08", options, rigid.attrs.get("engine", engine),
                                servo_rate_limit_deg_s=SERVO_RATE_LIMIT_DEG_S))
    fig = _plot(ds)
    caption = (f"Fig 8. Forward speed with the rigid joint (P/R = "
               f"{', '.join(f'{p:g}' for p in prs)}) and the flexible joint JF1 (P/R = 1), "
               f"(a) vs. power-stroke time T_p and (b) vs. effective fin-beat frequency "
               f"1/(T_p + T_R). Amplitude {AMPLITUDE_DEG:g} deg. Solid: within the servo's "
               f"{SERVO_RATE_LIMIT_DEG_S:g} deg/s (T_p >= {servo_limited_tp():.3f} s), the "
               f"limit marked by a cross and the shaded band; dotted: beyond it (the model "
               f"itself has no rate limit). Model: {options_text(options)}.")
    return StudyResult("fig08", "Rigid joint (P/R = 1..5) vs. flexible joint JF1", ds, fig,
                       caption)


def _plot(ds: xr.Dataset):
    fig, ax = F.figure(1, 2, size=(10.0, 4.0))
    a, b = ax[0]
    tlim = servo_limited_tp()
    a.axvspan(0, tlim, color="0.88", zorder=0, label=f"beyond {SERVO_RATE_LIMIT_DEG_S:g} deg/s")
    tp = ds["T_p"].values
    for i, case in enumerate(ds["case"].values):
        style = F.JOINT_STYLE["JF1"] if case == "JF1" else dict(marker=".", color=f"C{i + 1}")
        v = 100 * ds["speed_m_s"].values[i]
        f = ds["freq"].values[i]
        ok = ds["servo_feasible"].values[i].astype(bool)
        (line,) = a.plot(tp, v, label=case, **style)
        c = line.get_color()
        b.plot(f[ok], v[ok], color=c, marker=style["marker"], label=case)
        if (~ok).any():
            # beyond the rate limit: dotted, joined to the last feasible point
            j = np.flatnonzero(~ok)
            j = np.concatenate([j, [j.max() + 1]]) if j.max() + 1 < ok.size else j
            b.plot(f[j], v[j], color=c, ls=":", lw=1.0)
            if ok.any():
                k = np.flatnonzero(ok)[np.argmax(f[ok])]
                b.plot(f[k], v[k], "x", color="k", ms=7, mew=1.5)
    a.set(xlabel="power-stroke time $T_p$ (s)", ylabel="forward speed (cm/s)",
          title="(a) speed vs. power-stroke time", xlim=(0, tp.max() * 1.02))
    b.set(xlabel="effective fin-beat frequency (Hz)", ylabel="forward speed (cm/s)",
          title="(b) speed vs. effective frequency (x: servo limit)")
    a.legend(loc="best")
    F.speed_axis_bl(b)
    return F.finish(fig, "Fig 8 — rigid joint with asymmetric strokes vs. flexible joint JF1")


# ------------------------------------------------------------- findings of fig 8

def _fig8_low(results: Results) -> Outcome:
    ds = results["fig08"].data
    jf = ds.sel(case="JF1")
    jf_f, jf_v = jf["freq"].values, jf["speed_m_s"].values
    order = np.argsort(jf_f)
    jf_f, jf_v = jf_f[order], jf_v[order]
    n = wins = 0
    best_ratio = []
    for case in ds["case"].values:
        if case == "JF1" or float(ds["pr"].sel(case=case)) <= 1.0:
            continue
        d = ds.sel(case=case)
        f, v, ok = d["freq"].values, d["speed_m_s"].values, d["servo_feasible"].values > 0
        m = ok & (f < 1.3) & (f >= jf_f.min()) & (f <= jf_f.max()) & np.isfinite(v)
        ref = np.interp(f[m], jf_f, jf_v)
        n += int(m.sum())
        wins += int(np.sum(v[m] > ref))
        best_ratio += list(v[m] / np.where(ref > 0, ref, np.nan))
    if n == 0:
        return None, "no rigid gait below 1.3 Hz within the servo limit on the grid", ""
    ok = wins > n / 2
    r = np.nanmedian(best_ratio) if best_ratio else math.nan
    model = (f"Within the servo limit and below 1.3 Hz, a rigid gait (P/R ≥ 2) is faster than "
             f"JF1 at the same frequency at {wins} of {n} grid points (median speed ratio "
             f"rigid/JF1 {r:.2f}).")
    reason = "" if ok else (
        "In the model the feathering JF1 recovers with less drag than the slow rigid recovery "
        "stroke saves, at these frequencies.")
    return ok, model, reason


def _fig8_high(results: Results) -> Outcome:
    ds = results["fig08"].data
    jf = ds.sel(case="JF1")
    rig = ds.sel(case=[c for c in ds["case"].values
                       if c != "JF1" and float(ds["pr"].sel(case=c)) > 1.0])
    feas = rig["servo_feasible"].values > 0
    v = rig["speed_m_s"].values
    if not feas.any():
        return None, "no rigid gait within the servo limit on the grid", ""
    vmax = float(np.nanmax(np.where(feas, v, np.nan)))
    fmax = float(np.nanmax(np.where(feas, rig["freq"].values, np.nan)))
    f, s = jf["freq"].values, jf["speed_m_s"].values
    hi = f >= 1.3
    if not hi.any():
        return None, "no JF1 frequency of 1.3 Hz or more on the grid", ""
    beats = s > vmax
    ok = bool(np.all(beats[hi]))
    above = np.sort(f[beats])
    cross = float(above[0]) if above.size else math.nan
    # the same-frequency comparison, beyond the servo limit (the model has no limit)
    same = []
    for case in rig["case"].values:
        d = rig.sel(case=case)
        if float(d["pr"]) <= 1:
            continue
        ff, vv = d["freq"].values, d["speed_m_s"].values
        m = (ff >= 1.3) & np.isfinite(vv)
        if m.any():
            jv = np.interp(ff[m], np.sort(f), s[np.argsort(f)])
            same.append(f"{case}: JF1 faster at {int(np.sum(jv > vv[m]))}/{int(m.sum())}")
    model = (f"Within {SERVO_RATE_LIMIT_DEG_S:g} deg/s the rigid joint reaches at most "
             f"{fmax:.2f} Hz and {cm(vmax)}; JF1 beats that top rigid speed from "
             f"{cross:.2f} Hz on (JF1 at 1.3 Hz: {cm(float(np.interp(1.3, np.sort(f), s[np.argsort(f)])))})."
             + (f" Without the servo limit, at equal frequency ≥ 1.3 Hz: {'; '.join(same)}."
                if same else ""))
    reason = ""
    if not ok:
        lam = float(jf["max_feathering_deg"].values[np.argmin(np.abs(f - 1.3))])
        cut = 1.0 - math.cos(math.radians(lam))**2
        reason = (f"In the model JF1 feathers little at moderate frequency ({lam:.0f}° at most "
                  f"near 1.3 Hz): the recovery drag along the stroke falls roughly as cos²Λ, so "
                  f"feathering removes only about {100 * cut:.0f} % of it at the peak angle and "
                  f"the recovery stroke nearly cancels the power stroke. A rigid recovery at "
                  f"P/R times lower speed instead carries about 1/(P/R) of the power stroke's "
                  f"impulse (quadratic drag, P/R times longer). So JF1 overtakes the best rigid "
                  f"gait the servo allows only at {cross:.2f} Hz, not at 1.3 Hz; qualitatively "
                  f"the flexible joint does win at the high frequencies the rigid one cannot "
                  f"reach.")
    return ok, model, reason


def _fig8_rigid_pr1(results: Results) -> Outcome:
    ds = results["fig08"].data
    cases = [c for c in ds["case"].values if c != "JF1" and float(ds["pr"].sel(case=c)) == 1.0]
    if not cases:
        return None, "P/R = 1 not in the grid", ""
    v = ds["speed_m_s"].sel(case=cases[0]).values
    jf = ds["speed_m_s"].sel(case="JF1").values
    worst = float(np.nanmax(np.abs(v)))
    ok = worst < 0.05 * float(np.nanmax(np.abs(jf)))
    model = (f"rigid P/R = 1: |speed| ≤ {cm(worst)} over the grid, vs. JF1 up to "
             f"{cm(float(np.nanmax(jf)))}")
    return ok, model, "" if ok else "The symmetric rigid stroke produces net thrust in the model."


#: the paper's findings on fig 8 (section 4.3)
CLAIMS: list[Claim] = [
    Claim(key="8a", section="4.3", source="fig08",
          paper="With a rigid joint the strokes must differ (P/R ≠ 1) to produce net thrust; "
                "symmetric rowing (P/R = 1) with a rigid joint does not propel the fish.",
          check="Rigid P/R = 1 gives |speed| below 5 % of JF1's top speed at every grid point.",
          test=_fig8_rigid_pr1),
    Claim(key="8b", section="4.3", source="fig08",
          paper="For lower fin-beat frequencies the rigid joint cases outperform the flexible "
                "feathering joint.",
          check="Below 1.3 Hz, within the servo's 200 deg/s, compare each rigid gait (P/R ≥ 2) "
                "with JF1 at the same frequency (interpolated): the rigid gait is faster at most "
                "points.",
          test=_fig8_low),
    Claim(key="8c", section="4.3", source="fig08",
          paper="The flexible feathering joint outperforms the rigid joint at higher frequencies "
                "(1.3 Hz and above); the rigid curves end at the servo limit of 200 deg/s.",
          check="At every grid frequency ≥ 1.3 Hz JF1 is faster than the fastest rigid gait the "
                "servo allows.",
          test=_fig8_high),
]
