"""Fig 15, fig 16 and Table 2 (paper section 6): mechanical efficiency of forward swimming.

Mechanical efficiency is eq 34–37 as implemented in :mod:`labriform.metrics` (DESIGN §3 item
11: the integrand is the power the fin delivers to the water). Fig 16 varies the spring constant
K_S of a FLX980-like joint at JF1's kappa (K_D = kappa K_S, paper section 5) over a dense
frequency x K_S grid. Table 2 lists efficiency and Strouhal number (eq 38) of JF1–JF3.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..params import Gait, ModelOptions, joint_preset, paper_fish
from ..sweep import evaluate
from . import figures as F
from .common import (AMPLITUDE_DEG, FULL, Progress, Resolution, StudyResult, forward_by_joint,
                     options_text, study_attrs)

__all__ = ["fig15", "fig16", "table2", "TABLE2_COLUMNS", "efficiency_map_summary"]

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
