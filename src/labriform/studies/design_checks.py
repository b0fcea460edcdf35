"""What the design study's fronts say about the optimal joint: the statements D1-D5 and the
checks that read :func:`labriform.studies.design.design_study`'s Dataset (kept apart from the
paper's 23 findings, :mod:`labriform.studies.findings`). Whether a statement holds is the
data's to say; nothing here is tuned toward a verdict.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .checks import Claim, Outcome, Results, cm, pct, spearman
from .design import (_JF_DEPTH_MM, _JOINTS, DEPTH_RANGE_MM, FREQ_RANGE_HZ, NEAR_FRONT,
                     TRADE_OFF)

__all__ = ["CLAIMS"]


def _front(ds: xr.Dataset, problem: str, reading: str | None = None) -> xr.Dataset:
    reading = reading or str(ds["mark_reading"].values[0])
    sel = (ds["problem"].values == problem) & (ds["reading"].values == reading)
    return ds.isel(design=np.flatnonzero(sel))


def _readings(ds: xr.Dataset) -> tuple[str, str]:
    r = [str(x) for x in ds["mark_reading"].values]
    return r[0], r[1]


def _spread(f: xr.Dataset, m: str) -> float:
    """How far ``m`` spreads over a front, as a fraction of its best value there."""
    v = f[m].values
    return float(np.ptp(v) / np.max(np.abs(v))) if v.size and np.max(np.abs(v)) > 0 else 0.0


def _single_point(f: xr.Dataset) -> bool:
    """No trade-off: some objective spreads by at most :data:`TRADE_OFF` over the front (the
    objectives peak at the same design, up to that)."""
    return f.sizes["design"] <= 1 or min(_spread(f, "speed_m_s"),
                                         _spread(f, "efficiency")) <= TRADE_OFF


def _design_text(f: xr.Dataset, i: int, problem: str) -> str:
    d = f.isel(design=i)
    geo = (f"depth {float(d['depth_mm']):.2f} mm" if problem == "depth" else
           f"{str(d['material'].values)} {float(d['depth_mm']):.2f} x "
           f"{float(d['width_mm']):.2f} x {float(d['thickness_mm']):.2f} mm (depth x width x "
           "thickness)")
    return (f"{geo}, K_S = {float(d['K_S']):.3g} N m/rad, {float(d['freq']):.2f} Hz: "
            f"{cm(float(d['speed_m_s']))}, {pct(float(d['efficiency']))}")


def _extremes(f: xr.Dataset, problem: str) -> str:
    if f.sizes["design"] == 0:
        return "no feasible design"
    iv, ie = int(np.argmax(f["speed_m_s"].values)), int(np.argmax(f["efficiency"].values))
    spread = (f"speed spreads {_spread(f, 'speed_m_s'):.2%}, efficiency "
              f"{_spread(f, 'efficiency'):.2%} over it")
    if _single_point(f):
        return (f"{f.sizes['design']} design(s), in effect one ({spread}): "
                f"{_design_text(f, iv, problem)}")
    return (f"{f.sizes['design']} designs ({spread}), from the fastest "
            f"({_design_text(f, iv, problem)}) to the most efficient "
            f"({_design_text(f, ie, problem)})")


def _at_bound(value: float, lo: float, hi: float, log: bool = False, rel: float = 0.02) -> str:
    """``"lower"``/``"upper"`` if ``value`` lies within ``rel`` of the range of a bound."""
    t = (lambda x: math.log10(x)) if log else (lambda x: x)
    span = t(hi) - t(lo)
    if t(value) - t(lo) <= rel * span:
        return "lower"
    if t(hi) - t(value) <= rel * span:
        return "upper"
    return ""


def _trade_off(results: Results) -> Outcome:
    ds = results["design"].data
    own, other = _readings(ds)
    f = _front(ds, "depth", own)
    if f.sizes["design"] == 0:
        return None, f"no feasible design under {own}", ""
    single = _single_point(f)
    ok = not single
    g = _front(ds, "depth", other)
    model = (f"{own}: {_extremes(f, 'depth')}. ({other}: {_extremes(g, 'depth')}.)")
    reason = ""
    if not ok:
        d = f.isel(design=0)
        where = [f"{b} {w}" for w, b in (
            ("depth", _at_bound(float(d["depth_mm"]), *DEPTH_RANGE_MM)),
            ("frequency", _at_bound(float(d["freq"]), *FREQ_RANGE_HZ))) if b]
        reason = ("The objectives peak at the same design: the front is a single point in "
                  "effect, so there is no trade-off to make" + (
                      f" — and it lies at the {' and '.join(where)} bound of the design box "
                      "(speed and efficiency still rising there)" if where else "") + ".")
        if own == "stopper=reset":
            reason += (" With the stopper read as a reset the power stroke does not depend on the "
                       "joint (the fin is put back on its stopper at its start), and a softer "
                       "joint only feathers further in the recovery, dragging less: softer is "
                       "faster and more efficient at once.")
        if g.sizes["design"] and not _single_point(g):
            reason += (f" Under {other} the front does offer a trade-off (model column, and "
                       "D3): there the fin must swing back onto its stopper through its own "
                       "spring and damper before each power stroke.")
    return ok, model, reason


def _optimal_stiffness(results: Results) -> Outcome:
    ds = results["design"].data
    own, other = _readings(ds)
    lo, hi = float(ds.attrs["K_S_min_geometry"]), float(ds.attrs["K_S_max_geometry"])

    def one(reading):
        f = _front(ds, "geometry", reading)
        if f.sizes["design"] == 0:
            return None, "no feasible design"
        i = int(np.argmax(f["efficiency"].values))
        ks = float(f["K_S"].values[i])
        b = _at_bound(ks, lo, hi, log=True, rel=0.05)
        return not b, (f"most efficient: {_design_text(f, i, 'geometry')}" +
                       (f", at the {b} end of the K_S the box reaches" if b else
                        ", inside the K_S the box reaches"))
    ok, text = one(own)
    ok2, text2 = one(other)
    model = (f"K_S over the geometry box: {lo:.3g}–{hi:.3g} N m/rad. {own}: {text}. "
             f"({other}: {text2}.)")
    reason = "" if ok is not False else (
        "The most efficient joint is the softest the geometry allows (the lower end of its K_S "
        "range): under this reading there is no optimal stiffness inside the range" +
        (", the stopper reset making the fin's return to the stopper free" if
         own == "stopper=reset" else "") + "." +
        (f" Under {other} the optimum is inside the range." if ok2 else ""))
    return ok, model, reason


def _stiffer_faster(results: Results) -> Outcome:
    ds = results["design"].data
    own, other = _readings(ds)

    def one(reading):
        f = _front(ds, "depth", reading)
        if f.sizes["design"] < 3 or _single_point(f):
            return None, f"{reading}: no trade-off (the front is one design in effect)"
        rho = spearman(f["freq"].values, f["K_S"].values)
        iv, ie = int(np.argmax(f["speed_m_s"].values)), int(np.argmax(f["efficiency"].values))
        fe, fv = float(f["freq"].values[ie]), float(f["freq"].values[iv])
        kse, ksv = float(f["K_S"].values[ie]), float(f["K_S"].values[iv])
        ok = bool(rho > 0 and fe < fv and kse < ksv)
        return ok, (f"{reading}: along the front Spearman ρ(frequency, K_S) = {rho:.2f}; most "
                    f"efficient K_S = {kse:.3g} at {fe:.2f} Hz, fastest K_S = {ksv:.3g} at "
                    f"{fv:.2f} Hz")
    ok, text = one(own)
    text2 = one(other)[1]
    model = f"{text}. ({text2}.)"
    reason = ""
    if ok is None:
        return None, model, ""
    if not ok:
        reason = "Along the front the stiffness does not rise with frequency."
    return ok, model, reason


def _robust(results: Results) -> Outcome:
    ds = results["design"].data
    own, other = _readings(ds)
    parts, ok = [], None
    for reading in (own, other):
        f = _front(ds, "depth", reading)
        n, k = f.sizes["design"], int(f["robust"].values.sum())
        parts.append(f"{k} of {n} {reading} designs")
        if reading == own:
            ok = bool(k > 0) if n else None
    g = [_front(ds, "geometry", r) for r in (own, other)]
    geo = ", ".join(f"{int(x['robust'].values.sum())} of {x.sizes['design']} {r}"
                    for x, r in zip(g, (own, other)))
    rob = _front(ds, "depth", own)
    rob = rob.isel(design=np.flatnonzero(rob["robust"].values == 1))
    which = ""
    if rob.sizes["design"]:
        which = (f"; robust: depth {rob['depth_mm'].values.min():.2f}–"
                 f"{rob['depth_mm'].values.max():.2f} mm at {rob['freq'].values.min():.2f}–"
                 f"{rob['freq'].values.max():.2f} Hz")
    model = (f"depth fronts: robust (Pareto-optimal under both readings) {' and '.join(parts)}"
             f"{which}; geometry fronts: {geo}")
    reason = "" if ok is not False else (
        "The readings disagree on the optimal joint: every design of one reading's front is "
        "dominated under the other. Which joint is best hinges on how the stopper is read "
        "(DESIGN §3 item 6).")
    return ok, model, reason


def _jf1_near(results: Results) -> Outcome:
    ds = results["design"].data
    own, other = _readings(ds)

    def best(reading, joint):
        g = ds["mark_gap"].sel(mark_reading=reading, joint=joint).values
        if not np.isfinite(g).any():
            return math.nan, math.nan
        k = int(np.nanargmin(g))
        return float(g[k]), float(ds["mark_freq"].values[k])
    parts = []
    for reading in (own, other):
        items = []
        for j in _JOINTS:
            g, fz = best(reading, j)
            items.append(f"{j} {g:+.1%} at {fz:g} Hz" if math.isfinite(g) else
                         f"{j}: does not swim forward")
        parts.append(f"{reading}: " + ", ".join(items))
    g1, f1 = best(own, "JF1")
    if not math.isfinite(g1):
        return None, "; ".join(parts), ""
    ok = bool(g1 <= NEAR_FRONT)
    model = ("smallest gap to the depth front over Table 2's frequencies — " + "; ".join(parts))
    gaps = {j: best(own, j)[0] for j in _JOINTS}
    nearest = min((j for j in _JOINTS if math.isfinite(gaps[j])), key=gaps.get)
    reason = "" if ok else (
        f"JF1 would need {g1:.1%} more speed and efficiency at once (at {f1:g} Hz) for no front "
        "design to dominate it" + (f"; of the paper's joints {nearest} (depth "
                                   f"{_JF_DEPTH_MM[nearest]:g} mm) comes nearest, "
                                   f"{gaps[nearest]:+.1%}" if nearest != "JF1" else "") + ".")
    return ok, model, reason


#: what the design fronts say about the optimal joint; verdicts on the run's own stopper reading
#: (the default: reset), with the other reading's answer alongside
CLAIMS: list[Claim] = [
    Claim(key="D1", section="abstract, 6", source="design",
          paper="Joint design trades swimming speed against mechanical efficiency: choosing the "
                "joint's depth and the fin-beat frequency is a multi-objective design problem.",
          check="The speed–efficiency front over FLX980 depth 0.3–3 mm x 0.5–3 Hz offers a "
                f"trade-off: each objective spreads by more than {TRADE_OFF:.0%} of its best "
                "value over it (else the objectives peak at the same design, in effect).",
          test=_trade_off),
    Claim(key="D2", section="6", source="design",
          paper="There is an optimal joint stiffness for efficiency: stiffer or more flexible "
                "joints are less efficient (fig 16c), whatever the joint's geometry.",
          check="On the front over the full geometry (depth, width, thickness, material x "
                "frequency) the most efficient design's K_S lies inside the K_S range the "
                "geometry reaches, more than 5 % of its log-range from either end.",
          test=_optimal_stiffness),
    Claim(key="D3", section="6", source="design",
          paper="Flexible joints are the efficient choice at low frequency, stiffer ones at high "
                "frequency (fig 16b): the optimal joint stiffens with frequency.",
          check="Along the depth front K_S rises with frequency (Spearman ρ > 0), and the most "
                "efficient design is softer and slower-beating than the fastest.",
          test=_stiffer_faster),
    Claim(key="D4", section="beyond", source="design",
          paper="(Beyond the paper.) The optimal joint does not hinge on how the stopper is "
                "read: some designs are Pareto-optimal under both readings.",
          check="At least one design of the depth front is robust: no design of the other "
                "reading's front dominates it when both are run under that reading.",
          test=_robust),
    Claim(key="D5", section="beyond", source="design",
          paper="(Beyond the paper.) JF1, the joint the paper validates its model with, is a "
                "near-optimal design.",
          check=f"At one of Table 2's frequencies JF1's gap to the depth front is at most "
                f"{NEAR_FRONT:.0%} (its speed and efficiency would both have to grow by at most "
                f"{NEAR_FRONT:.0%} for no front design to dominate it).",
          test=_jf1_near),
]
