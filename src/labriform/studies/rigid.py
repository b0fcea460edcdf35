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
from .common import (AMPLITUDE_DEG, FULL, SERVO_RATE_LIMIT_DEG_S, Progress, Resolution,
                     StudyResult, options_text, stage_progress, study_attrs)

__all__ = ["fig08", "servo_limited_tp"]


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
