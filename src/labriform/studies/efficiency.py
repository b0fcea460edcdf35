"""Fig 15, fig 16 and Table 2 (paper section 6): mechanical efficiency of forward swimming.

Mechanical efficiency is eq 34–37 as implemented in :mod:`labriform.metrics` (DESIGN §3 item
11: the integrand is the power the fin delivers to the water). Fig 16 varies the spring constant
K_S of a FLX980-like joint at JF1's kappa (K_D = kappa K_S, paper section 5) over a dense
frequency x K_S grid. Table 2 lists efficiency and Strouhal number (eq 38) of JF1–JF3.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..params import Gait, ModelOptions, joint_preset, paper_fish
from ..sweep import evaluate
from . import figures as F
from .checks import Claim, Outcome, Results, interior_max, pct, spearman
from .common import (AMPLITUDE_DEG, FULL, Progress, Resolution, StudyResult, forward_by_joint,
                     options_text, study_attrs)
from .joints import peak_check, rank_check

__all__ = ["fig15", "fig16", "table2", "TABLE2_COLUMNS", "efficiency_map_summary", "CLAIMS"]

#: relative tolerance of the near-optimal K_S band of fig 16(b)
NEAR_OPTIMAL = 1e-3
#: columns of table2.csv, in order
TABLE2_COLUMNS = ("joint", "freq_hz", "efficiency", "strouhal", "speed_m_s")
_FLX = ("JF1", "JF2", "JF3")


def _flx_data(resolution, options, engine, progress, data) -> xr.Dataset:
    if data is None:
        data = forward_by_joint(list(_FLX), resolution.joint_freqs(), options=options,
                                engine=engine, progress=progress)
    return data.sel(joint=list(_FLX)).copy()


def fig15(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None,
          data: xr.Dataset | None = None) -> StudyResult:
    """Mechanical efficiency (blue) and forward speed (red) vs. frequency, one panel per joint
    JF1–JF3. ``data``: a :func:`forward_by_joint` Dataset with these joints (else computed)."""
    options = options or ModelOptions()
    ds = _flx_data(resolution, options, engine, progress, data)
    ds.attrs.update(study_attrs("fig15", options, ds.attrs.get("engine", engine)))
    fig, ax = F.figure(1, 3, size=(11.0, 3.6))
    f = ds["freq"].values
    emax = np.nanmax(100 * ds["efficiency"].values) if np.isfinite(ds["efficiency"]).any() else 1
    vmax = np.nanmax(100 * ds["speed_m_s"].values) if np.isfinite(ds["speed_m_s"]).any() else 1
    for a, j in zip(ax[0], _FLX):
        d = ds.sel(joint=j)
        a.plot(f, 100 * d["efficiency"].values, color="tab:blue", marker="o",
               label="mechanical efficiency")
        a.set(xlabel="fin-beat frequency (Hz)", title=f"{j} (K_S = {float(d['K_S']):.3g} N m/rad)",
              ylim=(0, 1.1 * emax))
        a.set_ylabel("mechanical efficiency (%)", color="tab:blue")
        a.tick_params(axis="y", colors="tab:blue")
        b = a.twinx()
        b.plot(f, 100 * d["speed_m_s"].values, color="tab:red", marker="s", label="speed")
        b.set_ylabel("forward speed (cm/s)", color="tab:red")
        b.tick_params(axis="y", colors="tab:red", labelsize=8)
        b.set_ylim(0, 1.1 * vmax)
        b.grid(False)
    h1, l1 = ax[0][0].get_legend_handles_labels()
    h2, l2 = b.get_legend_handles_labels()
    ax[0][0].legend(h1 + h2, l1 + l2, loc="upper left")
    F.finish(fig, "Fig 15 — mechanical efficiency and forward speed, JF1–JF3")
    cap = ("Fig 15. Mechanical efficiency (eqs 34–37, blue, left axis) and steady forward speed "
           "(red, right axis) vs. fin-beat frequency for the FLX980 joints JF1–JF3. Amplitude "
           f"{AMPLITUDE_DEG:g} deg, P/R = 1. Model: {options_text(options)}.")
    return StudyResult("fig15", "Mechanical efficiency and speed vs. frequency, JF1–JF3", ds,
                       fig, cap)


def efficiency_map_summary(ds: xr.Dataset) -> xr.Dataset:
    """Add fig 16(b) and (c) to an efficiency map with dims ``(K_S, freq)``.

    Adds ``K_S_opt`` (freq): the K_S of maximum efficiency at each frequency, with
    ``K_S_opt_lo``/``K_S_opt_hi`` the range of K_S within 0.1 % of that maximum;
    ``efficiency_opt`` (freq): that efficiency; ``max_efficiency`` (K_S): the best efficiency
    over the frequencies for each K_S; ``freq_opt`` (K_S): the frequency where it occurs.
    """
    eff = ds["efficiency"].transpose("K_S", "freq").values
    ks = ds["K_S"].values
    fr = ds["freq"].values
    safe = np.where(np.isfinite(eff), eff, -np.inf)
    i_ks = np.argmax(safe, axis=0)
    i_f = np.argmax(safe, axis=1)
    col_ok = np.isfinite(eff).any(axis=0)
    row_ok = np.isfinite(eff).any(axis=1)
    out = ds.copy()
    out["K_S_opt"] = ("freq", np.where(col_ok, ks[i_ks], np.nan),
                      {"units": "N m/rad", "long_name": "K_S of maximum efficiency"})
    out["efficiency_opt"] = ("freq", np.where(col_ok, eff[i_ks, np.arange(fr.size)], np.nan),
                             {"units": "1"})
    out["max_efficiency"] = ("K_S", np.where(row_ok, eff[np.arange(ks.size), i_f], np.nan),
                             {"units": "1", "long_name": "maximum efficiency over frequency"})
    out["freq_opt"] = ("K_S", np.where(row_ok, fr[i_f], np.nan), {"units": "Hz"})
    # the near-optimal band: every K_S within 0.1 % of the best at that frequency (the arg-max
    # alone is arbitrary on a plateau)
    best = np.where(col_ok, safe.max(axis=0), np.nan)
    near = np.isfinite(eff) & (eff >= best - NEAR_OPTIMAL * np.abs(best))
    lo = np.array([ks[near[:, k]].min() if near[:, k].any() else np.nan for k in range(fr.size)])
    hi = np.array([ks[near[:, k]].max() if near[:, k].any() else np.nan for k in range(fr.size)])
    out["K_S_opt_lo"] = ("freq", lo, {"units": "N m/rad", "long_name": "smallest K_S within "
                                      "0.1 % of the maximum efficiency"})
    out["K_S_opt_hi"] = ("freq", hi, {"units": "N m/rad", "long_name": "largest K_S within "
                                      "0.1 % of the maximum efficiency"})
    return out


def fig16(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
          engine: str = "fast", progress: Progress | None = None) -> StudyResult:
    """Efficiency over frequency x K_S (a), the K_S of maximum efficiency vs. frequency (b),
    and the maximum efficiency vs. K_S (c). K_D = kappa K_S with JF1's kappa.

    ``data``: dims ``(K_S, freq)``; the forward metrics and the summaries of
    :func:`efficiency_map_summary`.
    """
    options = options or ModelOptions()
    ds = evaluate({"K_S": list(resolution.map_ks), "freq": list(resolution.map_freqs)},
                  fish=paper_fish("JF1"), gait=Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0),
                  options=options, experiment="forward", engine=engine, progress=progress)
    kappa = joint_preset("JF1").kappa
    for k in ("K_S", "K_D", "joint"):   # the base joint's values: varied here, not provenance
        ds.attrs.pop(k, None)
    ds = efficiency_map_summary(ds)
    ds.attrs.update(study_attrs("fig16", options, ds.attrs.get("engine", engine),
                                kappa_s=kappa))
    fig = _plot16(ds)
    cap = ("Fig 16. Mechanical efficiency of a FLX980 joint (K_D = kappa K_S, kappa = "
           f"{kappa:.3g} s from JF1) over fin-beat frequency and spring constant K_S: (a) the "
           f"map ({ds.sizes['freq']} frequencies x {ds.sizes['K_S']} values of K_S, log-spaced), "
           "with JF1–JF3 marked; (b) the K_S of maximum efficiency at each frequency; (c) the "
           "maximum efficiency over frequency for each K_S. Amplitude "
           f"{AMPLITUDE_DEG:g} deg, P/R = 1. Model: {options_text(options)}.")
    return StudyResult("fig16", "Efficiency over frequency and spring constant", ds, fig, cap)


def _plot16(ds: xr.Dataset):
    fig, ax = F.figure(1, 3, size=(12.0, 3.9))
    a, b, c = ax[0]
    f = ds["freq"].values
    ks = ds["K_S"].values
    eff = 100 * ds["efficiency"].transpose("K_S", "freq").values
    if f.size > 1 and ks.size > 1:
        m = a.pcolormesh(f, ks, np.ma.masked_invalid(eff), shading="nearest", cmap="viridis")
        levels = np.linspace(np.nanmin(eff), np.nanmax(eff), 8)[1:-1] if np.isfinite(eff).any() \
            else []
        if len(levels) and np.ptp(levels) > 0:
            cs = a.contour(f, ks, eff, levels=levels, colors="w", linewidths=0.6)
            a.clabel(cs, fmt="%.1f", fontsize=7)
        fig.colorbar(m, ax=a, label="mechanical efficiency (%)")
    for j in ("JF1", "JF2", "JF3"):
        a.axhline(joint_preset(j).K_S, color="w", ls=":", lw=0.8)
        a.text(f.min(), joint_preset(j).K_S, f" {j}", color="w", fontsize=7, va="bottom")
    a.plot(f, ds["K_S_opt"].values, "r.-", lw=1, label="max over K_S")
    a.set(yscale="log", xlabel="fin-beat frequency (Hz)", ylabel="spring constant K_S (N m/rad)",
          title="(a) efficiency map")
    a.legend(loc="lower right")
    b.fill_between(f, ds["K_S_opt_lo"].values, ds["K_S_opt_hi"].values, color="C3", alpha=0.2,
                   label="within 0.1 % of the maximum")
    b.plot(f, ds["K_S_opt"].values, "o-", color="C3", label="arg-max")
    b.legend(loc="upper left")
    b.set(yscale="log", xlabel="fin-beat frequency (Hz)",
          ylabel="K_S of max. efficiency (N m/rad)", title="(b) optimal K_S vs. frequency",
          ylim=(ks.min() / 1.5, ks.max() * 1.5))
    c.plot(ks, 100 * ds["max_efficiency"].values, "o-", color="C0")
    for j in ("JF1", "JF2", "JF3"):
        c.axvline(joint_preset(j).K_S, color="0.5", ls=":", lw=0.8)
        c.text(joint_preset(j).K_S, 0, j, rotation=90, fontsize=7, va="bottom", ha="right")
    c.set(xscale="log", xlabel="spring constant K_S (N m/rad)",
          ylabel="max. efficiency over frequency (%)", title="(c) max. efficiency vs. K_S")
    c.set_ylim(bottom=0)
    return F.finish(fig, "Fig 16 — mechanical efficiency vs. frequency and joint stiffness")


def table2(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
           engine: str = "fast", progress: Progress | None = None,
           data: xr.Dataset | None = None) -> StudyResult:
    """Efficiency and Strouhal number (eq 38) of JF1–JF3 at ``resolution.table_freqs``.

    ``data``: dims ``(joint, freq)`` with ``efficiency`` (fraction), ``strouhal`` and
    ``speed_m_s``; the figure plots efficiency against Strouhal number. ``extra["rows"]`` holds
    the rows of ``table2.csv`` (:data:`TABLE2_COLUMNS`).
    """
    options = options or ModelOptions()
    ds = _flx_data(resolution, options, engine, progress, data)
    ds = ds.sel(freq=list(resolution.table_freqs))[["efficiency", "strouhal", "speed_m_s"]]
    ds.attrs.update(study_attrs("table2", options, ds.attrs.get("engine", engine)))
    rows = [(str(j), float(fz), float(ds["efficiency"].sel(joint=j, freq=fz)),
             float(ds["strouhal"].sel(joint=j, freq=fz)),
             float(ds["speed_m_s"].sel(joint=j, freq=fz)))
            for j in ds["joint"].values for fz in ds["freq"].values]
    fig, ax = F.figure(1, 1, size=(5.6, 3.8))
    a = ax[0][0]
    for j in ds["joint"].values:
        d = ds.sel(joint=j)
        a.plot(d["strouhal"].values, 100 * d["efficiency"].values, label=str(j),
               **F.JOINT_STYLE[str(j)])
    a.axvspan(0.05, 0.6, color="tab:green", alpha=0.12, label="biological range 0.05–0.6")
    a.set(xlabel="Strouhal number St = f A / V (1)", ylabel="mechanical efficiency (%)",
          title="Table 2 as a plot: efficiency vs. Strouhal number")
    a.set_xlim(left=0)
    a.set_ylim(bottom=0)
    a.legend(loc="best")
    F.finish(fig, "Table 2 — mechanical efficiency vs. Strouhal number, JF1–JF3")
    cap = ("Table 2. Mechanical efficiency (eqs 34–37) and Strouhal number St = f A / V_mean "
           "(eq 38, A = 2 S sin(gamma_A)) of JF1–JF3 at "
           f"{', '.join(f'{x:g}' for x in resolution.table_freqs)} Hz, from the same engine "
           f"and run as figs 13 and 15. Model: {options_text(options)}.")
    return StudyResult("table2", "Mechanical efficiency and Strouhal number, JF1–JF3", ds, fig,
                       cap, extra={"rows": rows})


# ------------------------------------------------------------- findings: figs 15, 16, Table 2

def _fig16_low_interior(results: Results) -> Outcome:
    ds = results["fig16"].data
    eff = ds["efficiency"].transpose("K_S", "freq").values
    ks, f = ds["K_S"].values, ds["freq"].values
    if ks.size < 3:
        return None, "fewer than 3 values of K_S", ""
    ok, i = interior_max(eff[:, 0])
    model = (f"at {f[0]:g} Hz the efficiency is largest at K_S = {ks[i]:.3g} N m/rad "
             f"({pct(eff[i, 0])}) of {ks.min():.2g}–{ks.max():.2g}")
    reason = "" if ok else (_soft_limit_reason(ds) if i == 0 else
                            "The stiffest joint on the grid is the most efficient at this "
                            "frequency.")
    return ok, model, reason


def _soft_limit_reason(ds: xr.Dataset) -> str:
    """Why efficiency only grows as K_S falls, ending on a plateau (reset stopper)."""
    ks = ds["K_S"].values
    lam = ds["max_feathering_deg"].transpose("K_S", "freq").values if "max_feathering_deg" \
        in ds else None
    eff = ds["efficiency"].transpose("K_S", "freq").values
    i0 = int(np.argmin(ks))
    plateau = (f" Toward K_S → 0 the efficiency levels off at {pct(float(np.nanmax(eff[i0])))} "
               f"(K_S = {ks[i0]:.2g} N m/rad" + (f", the fin then feathering up to "
                                                 f"{float(np.nanmax(lam[i0])):.0f}°"
                                                 if lam is not None else "") + "): a free fin "
               "is the best the model can do, so there is no optimum stiffness to find.")
    if ds.attrs.get("option_stopper", "reset") == "reset":
        return ("With the stopper read as a reset the power stroke is the same whatever K_S "
                "(the fin is put back on the stopper, vertical, at its start), and a softer "
                "joint only feathers further in the recovery stroke, dragging less: efficiency "
                "rises monotonically as K_S falls." + plateau)
    return "Efficiency rises monotonically as K_S falls on this grid." + plateau


def _fig16_trend(results: Results) -> Outcome:
    ds = results["fig16"].data
    kopt, f = ds["K_S_opt"].values, ds["freq"].values
    ks = ds["K_S"].values
    if f.size < 3 or ks.size < 3:
        return None, "grid too coarse", ""
    lo_band = (float(ds["K_S_opt_lo"].values[0]), float(ds["K_S_opt_hi"].values[0]))
    hi_band = (float(ds["K_S_opt_lo"].values[-1]), float(ds["K_S_opt_hi"].values[-1]))
    rho = spearman(f, kopt)
    # the optimum must move up clearly: the near-optimal bands (within 0.1 % of the best) at
    # the lowest and highest frequency do not overlap, and the arg-max trend is positive
    ok = bool(hi_band[0] > lo_band[1] and rho > 0)
    at_min = bool(lo_band[0] == ks.min() and hi_band[0] == ks.min())
    model = (f"K_S of maximum efficiency: {kopt[0]:.3g} N m/rad at {f[0]:g} Hz, {kopt[-1]:.3g} "
             f"at {f[-1]:g} Hz (Spearman ρ = {rho:.2f}); within 0.1 % of the best: "
             f"{lo_band[0]:.2g}–{lo_band[1]:.2g} at {f[0]:g} Hz, {hi_band[0]:.2g}–"
             f"{hi_band[1]:.2g} at {f[-1]:g} Hz")
    reason = "" if ok else (
        ("At every frequency the most flexible K_S on the grid is (within 0.1 %) the most "
         "efficient, so the optimum does not move with frequency. " if at_min else
         "The optimum does not move clearly toward stiffer joints. ") + _soft_limit_reason(ds))
    return ok, model, reason


def _fig16_optimum(results: Results) -> Outcome:
    ds = results["fig16"].data
    m, ks = ds["max_efficiency"].values, ds["K_S"].values
    if ks.size < 3:
        return None, "fewer than 3 values of K_S", ""
    ok, i = interior_max(m)
    model = (f"max. efficiency over frequency peaks at K_S = {ks[i]:.3g} N m/rad "
             f"({pct(m[i])}); at the ends: {pct(m[0])} (K_S = {ks[0]:.2g}), {pct(m[-1])} "
             f"(K_S = {ks[-1]:.2g})")
    reason = ""
    if not ok:
        reason = ("The maximum lies at the end of the K_S grid. " + (
            _soft_limit_reason(ds) if i == 0 else "Stiffer is more efficient on this grid."))
    return ok, model, reason


def _table_corr(results: Results) -> Outcome:
    ds = results["table2"].data
    parts, oks = [], []
    for j in ds["joint"].values:
        rho = spearman(ds["strouhal"].sel(joint=j).values, ds["efficiency"].sel(joint=j).values)
        parts.append(f"{j} ρ = {rho:.2f}")
        oks.append(rho < 0 if math.isfinite(rho) else None)
    if any(o is None for o in oks):
        return None, "; ".join(parts), ""
    ok = all(oks)
    st, eff = ds["strouhal"].values.ravel(), ds["efficiency"].values.ravel()
    m = np.isfinite(st) & np.isfinite(eff) & (st > 0) & (eff > 0)
    slope = ""
    if m.sum() >= 3:
        b = np.polyfit(np.log(st[m]), np.log(eff[m]), 1)[0]
        slope = f"; all joints pooled, d ln η / d ln St = {b:.2f}"
    return ok, "Spearman correlation of efficiency with St: " + "; ".join(parts) + slope, \
        "" if ok else "Efficiency and St rise together for some joint in the model."


def _table_argmax(results: Results) -> Outcome:
    ds = results["table2"].data
    parts, oks = [], []
    f = ds["freq"].values
    for j in ds["joint"].values:
        e = ds["efficiency"].sel(joint=j).values
        s = ds["strouhal"].sel(joint=j).values
        ie, is_ = int(np.nanargmax(e)), int(np.nanargmin(s))
        oks.append(ie == is_)
        parts.append(f"{j}: max efficiency at {f[ie]:g} Hz, min St at {f[is_]:g} Hz")
    ok = all(oks)
    return ok, "; ".join(parts), "" if ok else (
        "Efficiency is not a function of St alone in the model: the fin work per cycle also "
        "depends on how far the fin feathers.")


def _table_range(results: Results) -> Outcome:
    ds = results["table2"].data
    s = ds["strouhal"].values
    lo = float(np.nanmin(s))
    ok = bool(lo > 0.6)
    return ok, f"St over Table 2: {lo:.2f}–{float(np.nanmax(s)):.2f}", "" if ok else (
        "The model swims fast enough to bring St into the biological range.")


#: the paper's findings on figs 15, 16 and Table 2 (section 6)
CLAIMS: list[Claim] = [
    Claim(key="15a", section="6", source="fig15",
          paper="JF3 has the highest efficiency at lower frequencies.",
          check="At the lowest grid frequency JF3 has the highest mechanical efficiency of "
                "JF1–JF3.",
          test=rank_check("efficiency", "JF3", ("JF1", "JF2", "JF3"), low=True, split=None,
                          what="efficiency"),
          on_dataset=True),
    Claim(key="15b", section="6", source="fig15",
          paper="JF1 is the most efficient at higher frequencies.",
          check="At the highest grid frequency (3 Hz) JF1 has the highest mechanical efficiency "
                "of JF1–JF3.",
          test=rank_check("efficiency", "JF1", ("JF1", "JF2", "JF3"), low=False, split=None,
                          what="efficiency"),
          on_dataset=True),
    Claim(key="15c", section="6", source="fig15",
          paper="Each joint has a maximum efficiency at a certain frequency.",
          check="Each of JF1–JF3 has its efficiency maximum strictly inside the frequency grid.",
          test=peak_check("efficiency", ("JF1", "JF2", "JF3"), "efficiency"),
          on_dataset=True),
    Claim(key="16a", section="6", source="fig16",
          paper="At lower frequencies the fish is more efficient with more flexible joints, up to "
                "a certain optimal stiffness.",
          check="At the lowest map frequency, efficiency vs. K_S peaks strictly inside the K_S "
                "grid.",
          test=_fig16_low_interior),
    Claim(key="16b", section="6", source="fig16",
          paper="The K_S of maximum efficiency increases with frequency: flexible joints are more "
                "efficient at low frequency, stiffer ones at high frequency.",
          check="K_S of maximum efficiency is non-decreasing in frequency and larger at the top "
                "than at the bottom of the grid.",
          test=_fig16_trend),
    Claim(key="16c", section="6", source="fig16",
          paper="There is an optimal spring constant for maximum efficiency; stiffer or more "
                "flexible joints are less efficient.",
          check="The maximum efficiency over frequency, as a function of K_S, peaks strictly "
                "inside the K_S grid.",
          test=_fig16_optimum),
    Claim(key="T2a", section="6", source="table2",
          paper="Efficiency and Strouhal number are consistently negatively correlated.",
          check="For each of JF1–JF3 the rank correlation of efficiency with St over Table 2 is "
                "negative.",
          test=_table_corr),
    Claim(key="T2b", section="6", source="table2",
          paper="For each joint, at the frequency of maximum efficiency the Strouhal number is "
                "the lowest.",
          check="For each of JF1–JF3 the arg-max of efficiency equals the arg-min of St in "
                "Table 2.",
          test=_table_argmax),
    Claim(key="T2c", section="6", source="table2",
          paper="The Strouhal numbers are above the biological range 0.05–0.6 (pectoral fins "
                "alone swim slowly).",
          check="Every St of Table 2 is above 0.6.",
          test=_table_range),
]
