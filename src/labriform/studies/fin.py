"""The fin study (issue 10): what the fin's own shape, flexibility and inertia change.

The paper's section 7 names its first future work "flexible pectoral fins of different shapes".
Three questions, each on the model's own data (DESIGN §7 items 1-4), never tuned toward an
answer:

* **flexibility** (:func:`flexibility_study`, ``fin_flex``): forward speed and mechanical
  efficiency of a segmented flexible fin on JF1 over the fin's Young's modulus ``E_f`` x
  fin-beat frequency, beside the rigid fin under the same (full) inertia; and JF1-JF3 with the
  rigid and with the flexible fin, to see whether flexibility changes which joint is best.
  The dimensionless stiffness is the ratio of the fin's first bending frequency in the water
  it carries to the fin-beat frequency, ``f_1 / f`` with
  ``f_1 = (1.875^2 / 2 pi) sqrt(E_f I / (mu S^4))``, ``I = C h_f^3 / 12`` and
  ``mu = m_p / S`` (the Euler-Bernoulli cantilever with the effective mass per span; for the
  paper's polypropylene fin ~14 Hz, DESIGN §7 item 4);
* **planform** (:func:`taper_study`, ``fin_taper``): trapezoids of the paper's fin area
  ``S C`` over the taper ratio ``C_tip / C_root`` (1: the paper's rectangle), JF1;
* **the fin readings** (:func:`readings_study`, ``fin_readings``): the joint comparison of
  figs 13 and 15 repeated with the fin's added mass distributed by strip theory
  (``fin_added_mass = strip``), with the full rigid-fin inertia (``fin_inertia = full``) and
  both, so that the report can say which of the paper's joint findings hinge on them (the
  six findings that one ``(joint, freq)`` dataset tests; the other 17 read studies this one
  does not repeat).

The findings (:data:`FIN_CLAIMS`) are stated as questions with the check that answers them.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import xarray as xr

from .. import planform, sweep
from ..params import Fish, ModelOptions, paper_fish
from . import figures as F
from .checks import Claim, Finding, cm, pct
from .common import (
    AMPLITUDE_DEG,
    FULL,
    Progress,
    Resolution,
    StudyResult,
    forward_by_joint,
    stage_progress,
    study_attrs,
)

__all__ = [
    "FIN_CLAIMS",
    "FIN_READINGS",
    "STAGE_KEYS",
    "bending_frequency",
    "evaluate_fin_findings",
    "fin_animation",
    "flexibility_study",
    "reading_findings",
    "readings_study",
    "taper_study",
]

#: the study keys one fin stage produces, in report order
STAGE_KEYS = ("fin_flex", "fin_taper", "fin_readings")
#: the fin readings compared (DESIGN §7 items 2-3): label -> options changed from the base
FIN_READINGS = {
    "paper fin (default)": {},
    "strip added mass": {"fin_added_mass": "strip"},
    "full inertia": {"fin_inertia": "full"},
    "strip + full": {"fin_added_mass": "strip", "fin_inertia": "full"},
}
_JOINTS = ("JF1", "JF2", "JF3")
#: a speed difference smaller than this fraction is "no difference" in the checks
_TOL = 0.01


def bending_frequency(fish: Fish, E_f) -> np.ndarray:
    """The fin's first bending frequency in water [Hz] (Euler-Bernoulli cantilever, effective
    mass per span ``m_p / S``), for Young's moduli ``E_f`` [Pa]: see the module docstring."""
    fin = fish.fin
    EI = np.asarray(E_f, dtype=float) * fin.root_chord * fin.h_f ** 3 / 12.0
    mu = fin.m_p / fin.S
    return (1.875 ** 2 / (2 * math.pi)) * np.sqrt(EI / (mu * fin.S ** 4))


def _gait():
    from ..params import Gait
    return Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0)


def flexibility_study(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
                      engine: str = "fast", progress: Progress | None = None) -> StudyResult:
    """Forward speed and efficiency over ``E_f`` x frequency for a flexible JF1 fin, the
    rigid fin beside it, and JF1-JF3 with the rigid and the flexible fin.

    ``data``: ``speed_m_s``, ``efficiency`` over ``(E_f, freq)``; ``rigid_speed_m_s``,
    ``rigid_efficiency`` over ``freq``; ``joint_speed_m_s`` over ``(fin, joint, freq)``
    (``fin`` = rigid, flexible at the paper's modulus); coordinate ``f1_over_f``.
    """
    base = options or ModelOptions()
    flex = replace(base, fin_segments=resolution.fin_segments, fin_inertia="auto")
    rigid = replace(base, fin_segments=0, fin_inertia="full")
    fish = paper_fish("JF1")
    moduli = np.asarray(resolution.fin_moduli, dtype=float)
    freqs = np.asarray(resolution.fin_freqs, dtype=float)
    n_j = len(_JOINTS) * freqs.size
    stages = stage_progress(progress, [moduli.size * freqs.size, freqs.size, n_j, n_j])
    grid = sweep.evaluate({"E_f": moduli, "freq": freqs}, fish=fish, gait=_gait(), options=flex,
                    experiment="forward", engine=engine, progress=stages[0])
    stiff = sweep.evaluate({"freq": freqs}, fish=fish, gait=_gait(), options=rigid,
                     experiment="forward", engine=engine, progress=stages[1])
    joints = [forward_by_joint(list(_JOINTS), freqs, options=o, engine=engine, progress=p,
                               fish=fish)
              for o, p in ((rigid, stages[2]), (flex, stages[3]))]
    f1 = bending_frequency(fish, moduli)
    ds = xr.Dataset(
        {"speed_m_s": grid["speed_m_s"], "efficiency": grid["efficiency"],
         "status": grid["status"],
         "rigid_speed_m_s": ("freq", stiff["speed_m_s"].values, {"units": "m/s"}),
         "rigid_efficiency": ("freq", stiff["efficiency"].values, {"units": "1"}),
         "joint_speed_m_s": (("fin", "joint", "freq"),
                             np.stack([j["speed_m_s"].values for j in joints]),
                             {"units": "m/s"}),
         "joint_efficiency": (("fin", "joint", "freq"),
                              np.stack([j["efficiency"].values for j in joints]),
                              {"units": "1"})},
        coords={"E_f": ("E_f", moduli, {"units": "Pa", "long_name": "fin Young's modulus"}),
                "freq": ("freq", freqs, {"units": "Hz"}),
                "fin": ("fin", ["rigid", f"flexible, E_f = {fish.fin.E_f:g} Pa"]),
                "joint": ("joint", list(_JOINTS)),
                "f1_over_f": (("E_f", "freq"), f1[:, None] / freqs[None, :],
                              {"units": "1", "long_name": "first bending frequency / "
                                                          "fin-beat frequency"})})
    ds.attrs = study_attrs("fin_flex", flex, grid.attrs.get("engine", engine),
                           fin_segments=resolution.fin_segments, h_f=fish.fin.h_f)
    cap = (f"Flexible fin. Forward speed (left) and mechanical efficiency (right) of JF1 with a "
           f"fin of {resolution.fin_segments} segments (DESIGN §7 item 4; thickness "
           f"{1e3 * fish.fin.h_f:g} mm) over its Young's modulus, one line per fin-beat "
           f"frequency; dashed: the rigid fin under the same full inertia. The top axis gives the "
           f"first bending frequency in water f1 (Euler-Bernoulli, effective mass). Amplitude "
           f"{AMPLITUDE_DEG:g} deg, P/R = 1.")
    return StudyResult("fin_flex", "A flexible fin: speed and efficiency over fin stiffness",
                       ds, _plot_flex(ds, fish), cap)


def _plot_flex(ds: xr.Dataset, fish: Fish):
    fig, ax = F.figure(1, 2, size=(9.0, 3.6))
    for k, f in enumerate(ds["freq"].values):
        c = f"C{k % 10}"
        for col, var, scale in ((0, "speed_m_s", 100.0), (1, "efficiency", 100.0)):
            ax[0][col].semilogx(ds["E_f"].values, scale * ds[var].sel(freq=f).values, "o-",
                                color=c, label=f"{f:g} Hz")
            ax[0][col].axhline(scale * float(ds[f"rigid_{var}"].sel(freq=f)), color=c, ls="--",
                               lw=0.9)
    ax[0][0].set_ylabel("speed (cm/s)")
    ax[0][1].set_ylabel("mechanical efficiency (%)")
    for a in ax[0]:
        a.set_xlabel("fin Young's modulus E_f (Pa)")
        a.axvline(fish.fin.E_f, color="0.5", lw=0.8, ls=":")
    ax[0][0].legend(title="f", fontsize=7)
    f1 = lambda e: bending_frequency(fish, e)
    inv = lambda h: (np.asarray(h) / bending_frequency(fish, 1.0)) ** 2
    for a in ax[0]:
        sec = a.secondary_xaxis("top", functions=(f1, inv))
        sec.set_xlabel("first bending frequency f1 (Hz)", fontsize=8)
        sec.set_xscale("log")
    return F.finish(fig, "Speed and efficiency over fin flexibility (JF1)")


def taper_study(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
                engine: str = "fast", progress: Progress | None = None) -> StudyResult:
    """Forward speed and efficiency of JF1 with trapezoidal fins of the paper's area over the
    taper ratio ``lambda = C_tip / C_root`` x frequency: ``C_root = 2 S C / (S (1 + lambda))``.

    ``data``: ``speed_m_s``, ``efficiency`` over ``(taper, freq)``, coordinates ``C_root``,
    ``C_tip`` per taper ratio.
    """
    base = options or ModelOptions()
    fish0 = paper_fish("JF1")
    fin = fish0.fin
    tapers = np.asarray(resolution.fin_tapers, dtype=float)
    freqs = np.asarray(resolution.fin_freqs, dtype=float)
    c_root = 2.0 * fin.C / (1.0 + tapers)  # equal area S C
    c_tip = tapers * c_root
    fish = replace(fish0, fin=replace(fin, planform="trapezoid"))
    cols = {"C_root": np.repeat(c_root, freqs.size), "C_tip": np.repeat(c_tip, freqs.size),
            "freq": np.tile(freqs, tapers.size)}
    flat = sweep.evaluate_points(cols, fish=fish, gait=_gait(), options=base, experiment="forward",
                           engine=engine, progress=progress)
    shape = (tapers.size, freqs.size)
    ds = xr.Dataset({k: (("taper", "freq"), flat[k].values.reshape(shape), flat[k].attrs)
                     for k in ("speed_m_s", "efficiency", "status")},
                    coords={"taper": ("taper", tapers, {"units": "1",
                                                        "long_name": "C_tip / C_root"}),
                            "freq": ("freq", freqs, {"units": "Hz"}),
                            "C_root": ("taper", c_root, {"units": "m"}),
                            "C_tip": ("taper", c_tip, {"units": "m"})})
    ds.attrs = study_attrs("fin_taper", base, flat.attrs.get("engine", engine),
                           fin_area_m2=fin.S * fin.C)
    fig, ax = F.figure(1, 2, size=(9.0, 3.4))
    for k, f in enumerate(freqs):
        ax[0][0].plot(tapers, 100 * ds["speed_m_s"].sel(freq=f), "o-", color=f"C{k % 10}",
                      label=f"{f:g} Hz")
        ax[0][1].plot(tapers, 100 * ds["efficiency"].sel(freq=f), "o-", color=f"C{k % 10}")
    for a in ax[0]:
        a.axvline(1.0, color="0.5", lw=0.8, ls=":")
        a.set_xlabel("taper ratio C_tip / C_root (1: the paper's rectangle)")
    ax[0][0].set_ylabel("speed (cm/s)")
    ax[0][1].set_ylabel("mechanical efficiency (%)")
    ax[0][0].legend(title="f", fontsize=7)
    F.finish(fig, f"Planform at the paper's fin area ({1e4 * fin.S * fin.C:g} cm²), JF1")
    cap = (f"Planform. Forward speed (left) and mechanical efficiency (right) of JF1 with "
           f"trapezoidal fins of the paper's area (span {100 * fin.S:g} cm) over the taper "
           f"ratio; 0 is a triangle pointing outward, above 1 the fin widens toward the tip. "
           f"The fin's effective mass and inertia are the paper's. Amplitude "
           f"{AMPLITUDE_DEG:g} deg, P/R = 1.")
    return StudyResult("fin_taper", "Fin planform: taper ratio at the paper's fin area", ds,
                       fig, cap)


def readings_study(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
                   engine: str = "fast", progress: Progress | None = None) -> StudyResult:
    """The joint comparison (JF1-JF3 over frequency, figs 13 and 15) under each of the fin
    readings :data:`FIN_READINGS`: dims ``(reading, joint, freq)``."""
    base = options or ModelOptions()
    freqs = list(resolution.option_freqs)
    stages = stage_progress(progress, [len(_JOINTS) * len(freqs)] * len(FIN_READINGS))
    parts = [forward_by_joint(list(_JOINTS), freqs, options=replace(base, **kw),
                              engine=engine, progress=p)
             for kw, p in zip(FIN_READINGS.values(), stages)]
    engines = sorted({p.attrs.get("engine", engine) for p in parts})
    ds = xr.concat(parts, dim="reading", coords="minimal", compat="override",
                   combine_attrs="drop")
    ds = ds.assign_coords(reading=("reading", list(FIN_READINGS)))
    ds.attrs = study_attrs("fin_readings", base, ",".join(engines))
    fig, ax = F.figure(2, len(FIN_READINGS), size=(3.0 * len(FIN_READINGS), 5.4))
    for c, label in enumerate(FIN_READINGS):
        sub = ds.sel(reading=label)
        for j in _JOINTS:
            st = F.JOINT_STYLE[j]
            ax[0][c].plot(sub["freq"], 100 * sub["speed_m_s"].sel(joint=j), label=j, **st)
            ax[1][c].plot(sub["freq"], 100 * sub["efficiency"].sel(joint=j), **st)
        ax[0][c].set_title(label, fontsize=9)
        ax[1][c].set_xlabel("fin-beat frequency (Hz)")
    ax[0][0].set_ylabel("speed (cm/s)")
    ax[1][0].set_ylabel("mechanical efficiency (%)")
    ax[0][0].legend(fontsize=7)
    ymax = max(a.get_ylim()[1] for a in ax[0])
    for a in ax[0]:
        a.set_ylim(top=ymax)
    F.finish(fig, "The joint comparison under the fin readings")
    cap = ("Fin readings. Forward speed (top, one scale) and mechanical efficiency (bottom) of "
           "JF1–JF3 vs. frequency with the paper's lumped fin (eq 17 as printed), with the fin's "
           "added mass distributed by strip theory (DESIGN §7 item 2), with the rigid fin's full "
           "inertia (item 3: the moments of the turning servo axis) and with both. Amplitude "
           f"{AMPLITUDE_DEG:g} deg, P/R = 1.")
    return StudyResult("fin_readings", "What the fin's added mass and inertia readings change",
                       ds, fig, cap)


#: the animated fin of the report: a soft flexible JF1 fin (near the study's optimum at 2 Hz)
ANIMATION = {"E_f": 2.15e8, "fin_segments": 2, "freq": 2.0, "n_cycles": 2, "frames": 16}


def fin_animation() -> tuple[bytes, str]:
    """A GIF of the flexible JF1 fin over one cycle (:data:`ANIMATION`) from the reference
    path's anchored run (the frames from the model's own kinematics,
    :mod:`labriform.animation`), and its caption. The run takes the reference path's quick
    setting (:data:`labriform.engine.reference.QUICK`, LSODA at rtol 1e-5): a picture, whose
    frames lie within 1.2 um of an rtol-1e-8 run's (measured) on a 50 mm fin, in half the time
    (2.5 s instead of 5.2 s of the report's 90-s budget)."""
    import tempfile
    from pathlib import Path

    from .. import animation
    from ..engine.reference import QUICK
    from ..params import Gait
    a = ANIMATION
    fish = paper_fish("JF1")
    fish = replace(fish, fin=replace(fish.fin, E_f=a["E_f"]))
    gait = Gait.from_deg(a["freq"], AMPLITUDE_DEG, 1.0)
    opts = ModelOptions(fin_segments=a["fin_segments"])
    frames = animation.anchored_frames(fish, gait, opts, a["frames"], fins="left",
                                       n_cycles=a["n_cycles"], **QUICK)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "fin.gif"
        animation.write_animation(frames, path, fps=8.0, dpi=70.0)
        data = path.read_bytes()
    nth = {1: "1st", 2: "2nd", 3: "3rd"}.get(a["n_cycles"], f"{a['n_cycles']}th")
    cap = (f"The left fin of JF1 over its {nth} cycle from rest at {a['freq']:g} Hz "
           f"(amplitude {AMPLITUDE_DEG:g} deg), a flexible fin of {a['fin_segments']} segments "
           f"with E_f = {a['E_f']:.3g} Pa (first bending frequency "
           f"{float(bending_frequency(fish, a['E_f'])):.1f} Hz), body anchored: the servo sweep, "
           f"the feathering on the joint and the span's bending, in the body frame; drawn from "
           f"the reference path's series (labriform animate draws any fin).")
    return data, cap


def reading_findings(result: StudyResult) -> dict[str, list[Finding]]:
    """The joint findings (figs 13, 15) on each fin reading's data: label -> findings."""
    from .findings import JOINT_CLAIMS
    out = {}
    for label in result.data["reading"].values:
        sub = result.data.sel(reading=label)
        sub.attrs = dict(result.data.attrs)
        out[str(label)] = [c.evaluate_dataset(sub, result.key) for c in JOINT_CLAIMS]
    return out


# ------------------------------------------------------------------------------ findings
def _interior_optimum(speed: np.ndarray) -> tuple[bool, int]:
    """Whether the largest value lies inside the grid, above both ends by more than _TOL."""
    v = np.asarray(speed, dtype=float)
    if not np.all(np.isfinite(v)) or v.size < 3:
        return False, -1
    k = int(np.argmax(v))
    ends = max(v[0], v[-1])
    return bool(0 < k < v.size - 1 and v[k] > ends + _TOL * abs(ends)), k


def _optimum(ds: xr.Dataset):
    """(optimum per frequency (bool), its index, its E_f) of the flexibility grid."""
    out = [_interior_optimum(ds["speed_m_s"].sel(freq=f).values) for f in ds["freq"].values]
    return out


def _check_optimum(results):
    ds = results["fin_flex"].data
    opt = _optimum(ds)
    n = sum(o for o, _ in opt)
    where = ", ".join(f"{f:g} Hz: E_f = {ds['E_f'].values[k]:.3g} Pa (f1/f = "
                      f"{float(ds['f1_over_f'].values[k, i]):.2g}), "
                      f"{cm(float(ds['speed_m_s'].values[k, i]))}"
                      for i, (f, (o, k)) in enumerate(zip(ds["freq"].values, opt)) if o)
    model = (f"an interior speed optimum at {n} of {len(opt)} frequencies"
             + (f" ({where})" if where else ""))
    reason = "" if n == len(opt) else (
        "where there is none, the speed changes monotonically over the stiffness range: "
        "the fin either still gains from stiffening at the stiffest modulus or is already "
        "rigid-like there")
    return n == len(opt), model, reason


def _check_moves(results):
    ds = results["fin_flex"].data
    opt = [(f, k) for f, (o, k) in zip(ds["freq"].values, _optimum(ds)) if o]
    if len(opt) < 2:
        return None, f"interior optima at {len(opt)} frequencies: too few to compare", ""
    e = [float(ds["E_f"].values[k]) for _, k in opt]
    ratio = [float(ds["f1_over_f"].sel(freq=f).values[k]) for f, k in opt]
    moves = bool(len(set(e)) > 1)
    model = (f"optimal E_f from {min(e):.3g} to {max(e):.3g} Pa over "
             f"{opt[0][0]:g}-{opt[-1][0]:g} Hz; f1/f at the optimum "
             f"{min(ratio):.2g}-{max(ratio):.2g}")
    return moves, model, "" if moves else "the same grid modulus is optimal at every frequency"


def _best_joint(sub: xr.DataArray) -> list[str]:
    v = sub.values
    return [str(sub["joint"].values[int(np.nanargmax(v[:, i]))]) if np.any(np.isfinite(v[:, i]))
            else "none" for i in range(v.shape[1])]


def _check_best_joint(results):
    ds = results["fin_flex"].data
    rigid = _best_joint(ds["joint_speed_m_s"].isel(fin=0))
    flex = _best_joint(ds["joint_speed_m_s"].isel(fin=1))
    changed = [f"{f:g} Hz ({a} -> {b})" for f, a, b in zip(ds["freq"].values, rigid, flex)
               if a != b]
    model = ("fastest joint, rigid -> flexible fin: " + ", ".join(
        f"{f:g} Hz {a}{'' if a == b else ' -> ' + b}"
        for f, a, b in zip(ds["freq"].values, rigid, flex)))
    return bool(changed), model, "" if changed else (
        "the paper's fin bends little at its modulus: the joint's feathering dominates")


def _check_taper(results):
    ds = results["fin_taper"].data
    k1 = int(np.argmin(np.abs(ds["taper"].values - 1.0)))
    best = []
    for f in ds["freq"].values:
        v = ds["speed_m_s"].sel(freq=f).values
        best.append((f, float(ds["taper"].values[int(np.nanargmax(v))]),
                     float(np.nanmax(v)), float(v[k1])))
    holds = bool(all(b == ds["taper"].values[k1] or m <= r * (1 + _TOL) for _, b, m, r in best))
    model = "; ".join(f"{f:g} Hz: fastest at taper {b:g} ({cm(m)}, rectangle {cm(r)})"
                      for f, b, m, r in best)
    if holds:
        return holds, model, ""
    # the power stroke's thrust scales with int c (l1 + s)^2 ds (eqs 4-7 with the local chord)
    lam = max(best, key=lambda x: x[2] / x[3])[1]
    fin = paper_fish("JF1").fin
    q2 = [planform.integrals(replace(fin, planform="trapezoid", C_root=2 * fin.C / (1 + t),
                                     C_tip=2 * fin.C * t / (1 + t))).Q2 for t in (lam, 1.0)]
    return holds, model, (
        f"at equal area the taper-{lam:g} fin carries {q2[0] / q2[1]:.2f} x the rectangle's "
        f"int c (l1 + s)^2 ds, the power stroke's thrust moment (eqs 4-7): chord nearer the "
        f"tip sweeps faster")


def _check_readings(results):
    if "fin_readings" not in results:
        return None, "study fin_readings not run", ""
    per = reading_findings(results["fin_readings"])
    labels = list(per)
    base = {f.key: f.reproduced for f in per[labels[0]]}
    changed = [f"{f.key} under {lb}" for lb in labels[1:] for f in per[lb]
               if f.reproduced != base[f.key]]
    ds = results["fin_readings"].data
    diffs = []
    for lb in labels[1:]:
        rel = (ds["speed_m_s"].sel(reading=lb) / ds["speed_m_s"].sel(reading=labels[0]) - 1)
        diffs.append(f"{lb}: speed {pct(float(np.nanmin(rel)))} to {pct(float(np.nanmax(rel)))}")
    model = ("verdicts changed: " + (", ".join(changed) if changed else "none")
             + "; " + "; ".join(diffs))
    return bool(changed), model, ""


FIN_CLAIMS: tuple[Claim, ...] = (
    Claim("F1", "beyond", "fin_flex",
          "Does an optimal fin flexibility appear? (a flexible JF1 fin swims fastest at an "
          "intermediate stiffness)",
          "at every frequency, the speed over E_f peaks inside the grid, above both the "
          "stiffest and the most flexible fin by more than 1 %", _check_optimum),
    Claim("F2", "beyond", "fin_flex",
          "Does the optimal flexibility move with frequency?",
          "the modulus of the interior optimum differs between frequencies", _check_moves),
    Claim("F3", "beyond", "fin_flex",
          "Does a flexible fin change which joint is best? (JF1-JF3, the paper's "
          "polypropylene fin bending vs. the same fin rigid)",
          "the fastest joint differs at some frequency", _check_best_joint),
    Claim("F4", "beyond", "fin_taper",
          "At the paper's fin area, is the paper's rectangle the fastest trapezoid?",
          "at every frequency no taper ratio beats the rectangle by more than 1 %",
          _check_taper),
    Claim("F5", "beyond", "fin_readings",
          "Do the fin's added mass (strip theory) or its full inertia change any of the "
          "paper's joint findings (figs 13, 15)?",
          "a verdict of findings 13a-15c differs from the paper fin's under a reading",
          _check_readings),
)


def evaluate_fin_findings(results) -> list[Finding]:
    """The fin findings (:data:`FIN_CLAIMS`) on the fin study; not evaluated where a study
    was not run."""
    return [c.evaluate(results) for c in FIN_CLAIMS]
