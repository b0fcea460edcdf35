"""Figs 9–12 (paper section 4.4): the JF1 validation studies over fin-beat frequency.

Fig 9: anchored body, maximum feathering angle per cycle. Fig 10: forward speed (cm/s, BL/s).
Figs 11, 12: turning with the left fin only — turning period and radius. All at amplitude
25 deg with the symmetric sinusoid of eq 32. The paper's measurements are not part of this
copy of the paper, so the figures show the model alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import xarray as xr

from ..params import Gait, ModelOptions, paper_fish
from ..sweep import evaluate
from . import figures as F
from .checks import Claim, Outcome, Results, strictly_monotone
from .common import (AMPLITUDE_DEG, FULL, Progress, Resolution, StudyResult,
                     forward_by_joint, options_text, study_attrs)

__all__ = ["fig09", "fig10", "fig11", "fig12", "turn_sweep", "CLAIMS"]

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


# ------------------------------------------------------------- findings of figs 9–12

def _linear(results: Results) -> Outcome:
    ds = results["fig10"].data
    f, v = ds["freq"].values, ds["speed_m_s"].values
    if f.size < 3:
        return None, "fewer than 3 frequencies", ""
    A = np.vstack([f, np.ones_like(f)]).T
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    res = v - A @ coef
    r2 = 1 - float(np.sum(res**2) / np.sum((v - v.mean())**2))
    ok = r2 >= 0.98
    model = (f"JF1 speed vs. frequency over {f[0]:g}–{f[-1]:g} Hz: linear fit R² = {r2:.4f}, "
             f"slope {100 * coef[0]:.2f} cm/s per Hz, intercept {100 * coef[1]:.2f} cm/s")
    return ok, model, "" if ok else "The model's speed curves strongly over the tested range."


def _monotone_check(key: str, var: str, increasing: bool, label: str, scale, unit: str,
                    reason_fn=None) -> Callable[[Results], Outcome]:
    def check(results: Results):
        ds = results[key].data
        f, y = ds["freq"].values, ds[var].values
        if f.size < 2:
            return None, "fewer than 2 frequencies", ""
        ok = strictly_monotone(y, increasing)
        d = np.diff(y)
        trend = ("rises" if strictly_monotone(y, True) else
                 "falls" if strictly_monotone(y, False) else
                 f"is not monotone (rises on {int(np.sum(d > 0))} of {d.size} intervals)")
        model = (f"{label} {trend} over {f[0]:g}–{f[-1]:g} Hz: {scale * y[0]:.3g} → "
                 f"{scale * y[-1]:.3g} {unit}")
        reason = "" if ok else (reason_fn(ds) if reason_fn else "")
        return ok, model, reason
    return check


def _turn_radius_reason(ds):
    fish = paper_fish("JF1")
    b, rho = fish.body, fish.fluid.rho
    r_inf = math.sqrt(2.0 * b.C_M / (rho * b.S_A * b.C_D * b.c_p))
    r = ds["turning_radius_m"].values
    f = ds["freq"].values
    return (f"In the model both the forward speed and the yaw rate of a one-fin turn grow as "
            f"the square root of the same fin force: body drag ½ρV²S_A C_D balances its "
            f"forward part (eqs 20, 26) and the quadratic yaw damping C_M ω² balances its "
            f"moment about the centre of mass, whose lever arm is the fixed c_p (eqs 19, 22). "
            f"The radius V/ω therefore tends to √(2 C_M / (ρ S_A C_D c_p)) = "
            f"{100 * r_inf:.1f} cm whatever the frequency; the model's radius "
            f"({100 * r[0]:.1f} cm at {f[0]:g} Hz, {100 * r[-1]:.1f} cm at {f[-1]:g} Hz) "
            f"approaches that constant as the stronger strokes make the quadratic terms "
            f"dominate. Nothing in the model makes a faster-beating fin turn wider.")


def _anchored_reason(ds):
    f, y = ds["freq"].values, ds["max_feathering_deg"].values
    i = int(np.nanargmax(y))
    return (f"The model's maximum feathering angle peaks at {y[i]:.1f}° at {f[i]:g} Hz: the "
            f"fin's hydrodynamic moment about the feathering axis no longer outgrows the "
            f"spring and damper there.")


#: the paper's findings on figs 9–12 (sections 4.3, 4.4)
CLAIMS: list[Claim] = [
    Claim(key="8d", section="4.3", source="fig10",
          paper="The relationship between flapping frequency and swimming speed is almost linear "
                "(up to a threshold frequency).",
          check="A straight-line fit of JF1's speed over the tested 0.5–2 Hz has R² ≥ 0.98.",
          test=_linear),
    Claim(key="9", section="4.4", source="fig09",
          paper="The maximum feathering angle of the anchored fin is captured up to 1.5 Hz; "
                "above, the measured angle falls below the model, attributed to the joint's "
                "fabrication limit — i.e. the model's angle keeps growing with frequency.",
          check="The model's maximum feathering angle rises strictly with frequency over the "
                "tested range (the measurements are not in this copy of the paper).",
          test=_monotone_check("fig09", "max_feathering_deg", True, "max feathering angle",
                               1.0, "deg", _anchored_reason)),
    Claim(key="10", section="4.4", source="fig10",
          paper="For the tested frequency range the forward swimming speed increases with the "
                "fin-beat frequency.",
          check="JF1's speed rises strictly with frequency over 0.5–2 Hz.",
          test=_monotone_check("fig10", "speed_m_s", True, "speed", 100.0, "cm/s")),
    Claim(key="11", section="4.4", source="fig11",
          paper="The turning period drops with increasing fin-beat frequency.",
          check="JF1's turning period falls strictly with frequency over 0.5–2 Hz.",
          test=_monotone_check("fig11", "turning_period_s", False, "turning period", 1.0, "s")),
    Claim(key="12", section="4.4", source="fig12",
          paper="The turning radius increases with fin-beat frequency.",
          check="JF1's turning radius rises strictly with frequency over 0.5–2 Hz.",
          test=_monotone_check("fig12", "turning_radius_m", True, "turning radius", 100.0, "cm",
                               _turn_radius_reason)),
]
