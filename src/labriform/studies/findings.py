"""The paper's qualitative findings (sections 4.3–6), each checked against the study data.

Every finding is a statement of the paper, a programmatic check on the model's study data, what
the model gives (with numbers), the verdict — reproduced or not — and, where it is not, the
physical reason in the model. The checks compare curves; they never adjust the model
(DESIGN §3 item 11). A check whose study is missing, or whose grid is too coarse to decide,
is reported as not evaluated.

The reasons are derived from quantities in the study data (speeds, feathering angles,
efficiencies, Strouhal numbers), stated for the options the studies ran with.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .common import SERVO_RATE_LIMIT_DEG_S, VALIDATION_RANGE_HZ, StudyResult

__all__ = ["Finding", "FINDINGS", "evaluate_findings", "JOINT_FINDINGS",
           "evaluate_joint_findings", "STATUS"]

STATUS = {True: "reproduced", False: "not reproduced", None: "not evaluated"}


@dataclass(frozen=True)
class Finding:
    """One qualitative finding of the paper and what the model makes of it.

    Attributes
    ----------
    key : str
        Short identifier, e.g. ``"13a"``.
    section : str
        Paper section, e.g. ``"5"``.
    source : str
        Figure or table key of the study that tests it, e.g. ``"fig13"``.
    paper : str
        The paper's statement.
    check : str
        How the model data are tested.
    model : str
        What the model gives, with numbers.
    reproduced : bool or None
        The verdict; ``None`` when it could not be evaluated.
    reason : str
        Where not reproduced: the physical reason in the model.
    """

    key: str
    section: str
    source: str
    paper: str
    check: str
    model: str
    reproduced: bool | None
    reason: str = ""

    @property
    def status(self) -> str:
        return STATUS[self.reproduced]

    def as_dict(self) -> dict:
        return {"key": self.key, "section": self.section, "source": self.source,
                "paper": self.paper, "check": self.check, "model": self.model,
                "status": self.status, "reason": self.reason}


# ---------------------------------------------------------------------------- helpers

def _cm(v: float) -> str:
    return f"{100 * v:.2f} cm/s"


def _pct(v: float) -> str:
    return f"{100 * v:.2f} %"


def _hz(f: float) -> str:
    return f"{f:g} Hz"


def _strictly_monotone(y: np.ndarray, increasing: bool) -> bool:
    d = np.diff(np.asarray(y, dtype=float))
    return bool(d.size > 0 and np.all(np.isfinite(d)) and (np.all(d > 0) if increasing
                                                           else np.all(d < 0)))


def _interior_max(y: np.ndarray, rel: float = 1e-3) -> tuple[bool, int]:
    """Whether ``y`` peaks strictly inside its range: the maximum is not at either end and
    both ends lie below it by more than ``rel`` of the maximum."""
    y = np.asarray(y, dtype=float)
    if y.size < 3 or not np.isfinite(y).all():
        return False, int(np.nanargmax(y)) if np.isfinite(y).any() else -1
    i = int(np.argmax(y))
    tol = rel * abs(y[i])
    return bool(0 < i < y.size - 1 and y[0] < y[i] - tol and y[-1] < y[i] - tol), i


def _spearman(x, y) -> float:
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return math.nan
    from scipy.stats import rankdata
    rx, ry = rankdata(x[ok]), rankdata(y[ok])   # ties share their average rank
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def _best(ds: xr.Dataset, var: str, joints) -> list[str]:
    """Name of the joint with the largest ``var`` at each frequency of ``ds``."""
    sub = ds[var].sel(joint=list(joints)).transpose("joint", "freq").values
    safe = np.where(np.isfinite(sub), sub, -np.inf)
    return [str(joints[i]) for i in np.argmax(safe, axis=0)]


def _freq_list(fs) -> str:
    fs = list(fs)
    if not fs:
        return "none"
    if len(fs) > 6:
        return f"{fs[0]:g}–{fs[-1]:g} Hz ({len(fs)} points)"
    return ", ".join(f"{f:g}" for f in fs) + " Hz"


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


# ---------------------------------------------------------------------------- joint findings
# (functions of a forward_by_joint Dataset, reused on the model-option study)

JointCheck = Callable[[xr.Dataset], tuple[bool | None, str, str]]


def _rank_check(var: str, winner: str, rivals, low: bool, split: float | None, what: str
                ) -> JointCheck:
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
        scale = _cm if var == "speed_m_s" else _pct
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


def _peak_check(var: str, joints, what: str) -> JointCheck:
    def check(ds: xr.Dataset):
        joints_ = [j for j in joints if j in ds["joint"].values]
        f = ds["freq"].values
        if f.size < 3 or not joints_:
            return None, "fewer than 3 frequencies on the grid", ""
        parts, oks = [], []
        for j in joints_:
            y = ds[var].sel(joint=j).values
            ok, i = _interior_max(y)
            oks.append(ok)
            parts.append(f"{j}: maximum at {f[i]:g} Hz" + ("" if ok else
                                                           " (the end of the grid)"))
        ok = all(oks)
        model = f"{what} over {f[0]:g}–{f[-1]:g} Hz — " + "; ".join(parts)
        return ok, model, "" if ok else _no_peak_reason(ds, var)
    return check


#: (key, section, source, paper statement, check description, check function)
JOINT_FINDINGS: list[tuple[str, str, str, str, str, JointCheck]] = [
    ("13a", "5", "fig13",
     "JF1 (least flexible of JF1–JF3) is the fastest at higher fin-beat frequencies "
     "(above 1.75 Hz).",
     "At every grid frequency above 1.75 Hz, JF1 has the highest speed of JF1–JF3.",
     _rank_check("speed_m_s", "JF1", ("JF1", "JF2", "JF3"), low=False, split=1.75,
                 what="speed")),
    ("13b", "5", "fig13",
     "For lower frequencies JF3 (most flexible) outperforms the other two: the more "
     "flexible joint is better at low frequency.",
     "At every grid frequency below 1.75 Hz, JF3 has the highest speed of JF1–JF3.",
     _rank_check("speed_m_s", "JF3", ("JF1", "JF2", "JF3"), low=True, split=1.75,
                 what="speed")),
    ("13c", "5", "fig13",
     "The forward speed drops after reaching an optimal frequency, for each joint (model "
     "extended to 3 Hz).",
     "Each of JF1–JF3 has its speed maximum strictly inside the frequency grid (to 3 Hz).",
     _peak_check("speed_m_s", ("JF1", "JF2", "JF3"), "speed")),
    ("15a", "6", "fig15",
     "JF3 has the highest efficiency at lower frequencies.",
     "At the lowest grid frequency JF3 has the highest mechanical efficiency of JF1–JF3.",
     _rank_check("efficiency", "JF3", ("JF1", "JF2", "JF3"), low=True, split=None,
                 what="efficiency")),
    ("15b", "6", "fig15",
     "JF1 is the most efficient at higher frequencies.",
     "At the highest grid frequency (3 Hz) JF1 has the highest mechanical efficiency of "
     "JF1–JF3.",
     _rank_check("efficiency", "JF1", ("JF1", "JF2", "JF3"), low=False, split=None,
                 what="efficiency")),
    ("15c", "6", "fig15",
     "Each joint has a maximum efficiency at a certain frequency.",
     "Each of JF1–JF3 has its efficiency maximum strictly inside the frequency grid.",
     _peak_check("efficiency", ("JF1", "JF2", "JF3"), "efficiency")),
]


def evaluate_joint_findings(ds: xr.Dataset, source_key: str | None = None) -> list[Finding]:
    """The joint-comparison findings on one ``(joint, freq)`` forward Dataset."""
    out = []
    for key, sec, src, paper, check, fn in JOINT_FINDINGS:
        ok, model, reason = fn(ds)
        out.append(Finding(key, sec, source_key or src, paper, check, model, ok, reason))
    return out


# ---------------------------------------------------------------------------- other findings

Results = Mapping[str, StudyResult]
Check = Callable[[Results], tuple[bool | None, str, str]]


def _need(results: Results, *keys):
    missing = [k for k in keys if k not in results]
    return missing


def _fig8_low(results: Results):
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


def _fig8_high(results: Results):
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
             f"{fmax:.2f} Hz and {_cm(vmax)}; JF1 beats that top rigid speed from "
             f"{cross:.2f} Hz on (JF1 at 1.3 Hz: {_cm(float(np.interp(1.3, np.sort(f), s[np.argsort(f)])))})."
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


def _fig8_rigid_pr1(results: Results):
    ds = results["fig08"].data
    cases = [c for c in ds["case"].values if c != "JF1" and float(ds["pr"].sel(case=c)) == 1.0]
    if not cases:
        return None, "P/R = 1 not in the grid", ""
    v = ds["speed_m_s"].sel(case=cases[0]).values
    jf = ds["speed_m_s"].sel(case="JF1").values
    worst = float(np.nanmax(np.abs(v)))
    ok = worst < 0.05 * float(np.nanmax(np.abs(jf)))
    model = (f"rigid P/R = 1: |speed| ≤ {_cm(worst)} over the grid, vs. JF1 up to "
             f"{_cm(float(np.nanmax(jf)))}")
    return ok, model, "" if ok else "The symmetric rigid stroke produces net thrust in the model."


def _linear(results: Results):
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
                    reason_fn=None) -> Check:
    def check(results: Results):
        ds = results[key].data
        f, y = ds["freq"].values, ds[var].values
        if f.size < 2:
            return None, "fewer than 2 frequencies", ""
        ok = _strictly_monotone(y, increasing)
        d = np.diff(y)
        trend = ("rises" if _strictly_monotone(y, True) else
                 "falls" if _strictly_monotone(y, False) else
                 f"is not monotone (rises on {int(np.sum(d > 0))} of {d.size} intervals)")
        model = (f"{label} {trend} over {f[0]:g}–{f[-1]:g} Hz: {scale * y[0]:.3g} → "
                 f"{scale * y[-1]:.3g} {unit}")
        reason = "" if ok else (reason_fn(ds) if reason_fn else "")
        return ok, model, reason
    return check


def _turn_radius_reason(ds):
    from ..params import paper_fish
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


def _jf1_fastest(results: Results):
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
             + ", ".join(f"{j} {_cm(v)}" for j, v in tops.items()))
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
        model = (f"at {f[i]:g} Hz: JF1 {_cm(a[i])}, JF4 {_cm(b[i])}; the curves cross at "
                 f"{', '.join(cross) + ' Hz' if cross else 'no grid frequency'}")
        lam4 = float(np.nanmax(ds["max_feathering_deg"].sel(joint="JF4").values))
        model += f"; JF4 feathers at most {lam4:.1f}° on the grid"
        alt = [j for j in ds["joint"].values if str(j).startswith("JF4 (")]
        if alt:
            c = ds["speed_m_s"].sel(joint=alt[0]).values
            model += f"; with K_D = 6.4e-4 (suspected misprint) JF4 gives {_cm(c[i])}"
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
                reason += (f" Read as 6.4e-4, JF4 reaches {_cm(float(np.nanmax(c)))} — "
                           f"{'above' if np.nanmax(c) > np.nanmax(a) else 'still below'} JF1's "
                           f"{_cm(float(np.nanmax(a)))} — but the preset keeps the printed value.")
        return ok, model, reason
    return check


def _fig16_low_interior(results: Results):
    ds = results["fig16"].data
    eff = ds["efficiency"].transpose("K_S", "freq").values
    ks, f = ds["K_S"].values, ds["freq"].values
    if ks.size < 3:
        return None, "fewer than 3 values of K_S", ""
    ok, i = _interior_max(eff[:, 0])
    model = (f"at {f[0]:g} Hz the efficiency is largest at K_S = {ks[i]:.3g} N m/rad "
             f"({_pct(eff[i, 0])}) of {ks.min():.2g}–{ks.max():.2g}")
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
    plateau = (f" Toward K_S → 0 the efficiency levels off at {_pct(float(np.nanmax(eff[i0])))} "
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


def _fig16_trend(results: Results):
    ds = results["fig16"].data
    kopt, f = ds["K_S_opt"].values, ds["freq"].values
    ks = ds["K_S"].values
    if f.size < 3 or ks.size < 3:
        return None, "grid too coarse", ""
    lo_band = (float(ds["K_S_opt_lo"].values[0]), float(ds["K_S_opt_hi"].values[0]))
    hi_band = (float(ds["K_S_opt_lo"].values[-1]), float(ds["K_S_opt_hi"].values[-1]))
    rho = _spearman(f, kopt)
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


def _fig16_optimum(results: Results):
    ds = results["fig16"].data
    m, ks = ds["max_efficiency"].values, ds["K_S"].values
    if ks.size < 3:
        return None, "fewer than 3 values of K_S", ""
    ok, i = _interior_max(m)
    model = (f"max. efficiency over frequency peaks at K_S = {ks[i]:.3g} N m/rad "
             f"({_pct(m[i])}); at the ends: {_pct(m[0])} (K_S = {ks[0]:.2g}), {_pct(m[-1])} "
             f"(K_S = {ks[-1]:.2g})")
    reason = ""
    if not ok:
        reason = ("The maximum lies at the end of the K_S grid. " + (
            _soft_limit_reason(ds) if i == 0 else "Stiffer is more efficient on this grid."))
    return ok, model, reason


def _table_corr(results: Results):
    ds = results["table2"].data
    parts, oks = [], []
    for j in ds["joint"].values:
        rho = _spearman(ds["strouhal"].sel(joint=j).values, ds["efficiency"].sel(joint=j).values)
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


def _table_argmax(results: Results):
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


def _table_range(results: Results):
    ds = results["table2"].data
    s = ds["strouhal"].values
    lo = float(np.nanmin(s))
    ok = bool(lo > 0.6)
    return ok, f"St over Table 2: {lo:.2f}–{float(np.nanmax(s)):.2f}", "" if ok else (
        "The model swims fast enough to bring St into the biological range.")


#: (key, section, source, studies needed, paper statement, check description, check)
FINDINGS: list[tuple[str, str, str, tuple[str, ...], str, str, Check]] = [
    ("8a", "4.3", "fig08", ("fig08",),
     "With a rigid joint the strokes must differ (P/R ≠ 1) to produce net thrust; symmetric "
     "rowing (P/R = 1) with a rigid joint does not propel the fish.",
     "Rigid P/R = 1 gives |speed| below 5 % of JF1's top speed at every grid point.",
     _fig8_rigid_pr1),
    ("8b", "4.3", "fig08", ("fig08",),
     "For lower fin-beat frequencies the rigid joint cases outperform the flexible feathering "
     "joint.",
     "Below 1.3 Hz, within the servo's 200 deg/s, compare each rigid gait (P/R ≥ 2) with JF1 at "
     "the same frequency (interpolated): the rigid gait is faster at most points.",
     _fig8_low),
    ("8c", "4.3", "fig08", ("fig08",),
     "The flexible feathering joint outperforms the rigid joint at higher frequencies (1.3 Hz "
     "and above); the rigid curves end at the servo limit of 200 deg/s.",
     "At every grid frequency ≥ 1.3 Hz JF1 is faster than the fastest rigid gait the servo "
     "allows.",
     _fig8_high),
    ("8d", "4.3", "fig10", ("fig10",),
     "The relationship between flapping frequency and swimming speed is almost linear (up to a "
     "threshold frequency).",
     "A straight-line fit of JF1's speed over the tested 0.5–2 Hz has R² ≥ 0.98.",
     _linear),
    ("9", "4.4", "fig09", ("fig09",),
     "The maximum feathering angle of the anchored fin is captured up to 1.5 Hz; above, the "
     "measured angle falls below the model, attributed to the joint's fabrication limit — "
     "i.e. the model's angle keeps growing with frequency.",
     "The model's maximum feathering angle rises strictly with frequency over the tested range "
     "(the measurements are not in this copy of the paper).",
     _monotone_check("fig09", "max_feathering_deg", True, "max feathering angle", 1.0, "deg",
                     _anchored_reason)),
    ("10", "4.4", "fig10", ("fig10",),
     "For the tested frequency range the forward swimming speed increases with the fin-beat "
     "frequency.",
     "JF1's speed rises strictly with frequency over 0.5–2 Hz.",
     _monotone_check("fig10", "speed_m_s", True, "speed", 100.0, "cm/s")),
    ("11", "4.4", "fig11", ("fig11",),
     "The turning period drops with increasing fin-beat frequency.",
     "JF1's turning period falls strictly with frequency over 0.5–2 Hz.",
     _monotone_check("fig11", "turning_period_s", False, "turning period", 1.0, "s")),
    ("12", "4.4", "fig12", ("fig12",),
     "The turning radius increases with fin-beat frequency.",
     "JF1's turning radius rises strictly with frequency over 0.5–2 Hz.",
     _monotone_check("fig12", "turning_radius_m", True, "turning radius", 100.0, "cm",
                     _turn_radius_reason)),
    ("4.2", "4.2", "fig13", ("fig13",),
     "Among the joints of section 2, JF1 results in the highest forward speed in the tested "
     "frequency range.",
     "JF1's top speed over 0.5–2 Hz exceeds that of JF2, JF3 (and JF4).",
     _jf1_fastest),
    ("14a", "5", "fig14", ("fig14",),
     "JF1 outperforms JF4 at lower frequencies.",
     "At the lowest grid frequency JF1 is faster than JF4.",
     _fig14(low=True)),
    ("14b", "5", "fig14", ("fig14",),
     "JF4 starts to outperform JF1 at higher frequencies.",
     "At the highest grid frequency (3 Hz) JF4 is faster than JF1.",
     _fig14(low=False)),
    ("16a", "6", "fig16", ("fig16",),
     "At lower frequencies the fish is more efficient with more flexible joints, up to a "
     "certain optimal stiffness.",
     "At the lowest map frequency, efficiency vs. K_S peaks strictly inside the K_S grid.",
     _fig16_low_interior),
    ("16b", "6", "fig16", ("fig16",),
     "The K_S of maximum efficiency increases with frequency: flexible joints are more "
     "efficient at low frequency, stiffer ones at high frequency.",
     "K_S of maximum efficiency is non-decreasing in frequency and larger at the top than at "
     "the bottom of the grid.",
     _fig16_trend),
    ("16c", "6", "fig16", ("fig16",),
     "There is an optimal spring constant for maximum efficiency; stiffer or more flexible "
     "joints are less efficient.",
     "The maximum efficiency over frequency, as a function of K_S, peaks strictly inside the "
     "K_S grid.",
     _fig16_optimum),
    ("T2a", "6", "table2", ("table2",),
     "Efficiency and Strouhal number are consistently negatively correlated.",
     "For each of JF1–JF3 the rank correlation of efficiency with St over Table 2 is negative.",
     _table_corr),
    ("T2b", "6", "table2", ("table2",),
     "For each joint, at the frequency of maximum efficiency the Strouhal number is the lowest.",
     "For each of JF1–JF3 the arg-max of efficiency equals the arg-min of St in Table 2.",
     _table_argmax),
    ("T2c", "6", "table2", ("table2",),
     "The Strouhal numbers are above the biological range 0.05–0.6 (pectoral fins alone swim "
     "slowly).",
     "Every St of Table 2 is above 0.6.",
     _table_range),
]

#: where each joint finding is evaluated in the main table
_JOINT_SOURCES = {"13a": "fig13", "13b": "fig13", "13c": "fig13", "15a": "fig15",
                  "15b": "fig15", "15c": "fig15"}
#: the order of the main table
ORDER = ("8a", "8b", "8c", "8d", "9", "10", "11", "12", "4.2", "13a", "13b", "13c", "14a",
         "14b", "15a", "15b", "15c", "16a", "16b", "16c", "T2a", "T2b", "T2c")


def evaluate_findings(results: Results) -> list[Finding]:
    """Every finding of :data:`FINDINGS` and :data:`JOINT_FINDINGS` on the study results.

    ``results`` maps study keys (``"fig08"``, ..., ``"table2"``) to :class:`StudyResult`;
    a finding whose study is missing is returned as not evaluated.
    """
    out: dict[str, Finding] = {}
    for key, sec, src, need, paper, check, fn in FINDINGS:
        missing = _need(results, *need)
        if missing:
            out[key] = Finding(key, sec, src, paper, check, f"study {', '.join(missing)} not run",
                               None)
            continue
        ok, model, reason = fn(results)
        out[key] = Finding(key, sec, src, paper, check, model, ok, reason)
    for key, sec, src, paper, check, fn in JOINT_FINDINGS:
        src = _JOINT_SOURCES[key]
        if src not in results:
            out[key] = Finding(key, sec, src, paper, check, f"study {src} not run", None)
            continue
        ok, model, reason = fn(results[src].data)
        out[key] = Finding(key, sec, src, paper, check, model, ok, reason)
    return [out[k] for k in ORDER if k in out]
