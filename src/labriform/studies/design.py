"""The paper's design question (abstract; section 6: "a multi-objective design problem"):
which FLX980 joint, at which fin-beat frequency, trades swimming speed against mechanical
efficiency best?

Two speed–efficiency Pareto fronts (maximise ``speed_m_s`` and ``efficiency``), each under both
readings of the stopper (DESIGN §3 item 6; ``across="stopper=..."``), by
:func:`labriform.optimize.optimize` (NSGA-II on the fast engine, a fixed seed):

* ``depth``: the FLX980 joint's depth 0.3–3 mm (width 4 mm, thickness 1 mm: the paper's; K_S
  from eq 33, K_D = kappa K_S with FLX980's kappa) x frequency 0.5–3 Hz. JF1–JF3 (depth 0.5,
  1, 1.5 mm) are designs of this family;
* ``geometry``: the whole joint — depth 0.3–3 mm, width 2–8 mm, thickness 0.5–2 mm, material
  FLX980 or DM9850 — x frequency 0.5–3 Hz. Through eq 33 depth, width and thickness act only
  through K_S (a fixed material's kappa fixes K_D / K_S), so this front says which K_S and
  kappa are best; many geometries give the same K_S.

JF1–JF3 are evaluated at Table 2's frequencies (0.75–3 Hz) under each reading and marked, each
at the frequency where it comes nearest the depth front. "Nearest" is measured by the *gap*:
the factor by which a design's speed and efficiency would both have to grow for no design of the
front to dominate it, minus one (0: on the front; NaN for a design that does not swim forward).

Amplitude 25 deg and P/R = 1 as in every study. A design is robust when it is Pareto-optimal
under both readings (:attr:`labriform.optimize.Front.robust`). The checks of this section
(:data:`labriform.studies.design_checks.CLAIMS`) read the study's Dataset; they state what the
fronts say about the optimal joint, and whether it holds is the data's to say.
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from ..designspace import UNITS
from ..io import dump_config
from ..params import JF_DEPTHS, JOINTS, Gait, ModelOptions, paper_fish
from ..sweep import evaluate_points
from . import figures as F
from .checks import cm, pct
from .common import (AMPLITUDE_DEG, FULL, TABLE2_FREQS, Progress, Resolution, StudyResult,
                     options_text, stage_progress, study_attrs)

__all__ = ["design_study", "PROBLEMS", "DEPTH_RANGE_MM", "FREQ_RANGE_HZ", "OBJECTIVES", "SEED",
           "MARK_FREQS", "NEAR_FRONT", "TRADE_OFF", "front_gap", "non_dominated_mask"]

#: the two objectives, both maximised
OBJECTIVES = ("max:speed_m_s", "max:efficiency")
#: the ranges of the joint's depth [mm] and of the fin-beat frequency [Hz]
DEPTH_RANGE_MM = (0.3, 3.0)
FREQ_RANGE_HZ = (0.5, 3.0)
_DEPTH = f"depth_mm={DEPTH_RANGE_MM[0]:g}:{DEPTH_RANGE_MM[1]:g}"
_FREQ = f"freq={FREQ_RANGE_HZ[0]:g}:{FREQ_RANGE_HZ[1]:g}"
#: problem -> its design variables (:mod:`labriform.optimize.specs` text forms)
PROBLEMS = {
    "depth": (_DEPTH, _FREQ),
    "geometry": (_DEPTH, "width_mm=2:8", "thickness_mm=0.5:2", _FREQ, "material=FLX980,DM9850"),
}
#: the optimiser's seed (fixed: the same run, the same fronts)
SEED = 0
#: JF1–JF3 are evaluated at Table 2's frequencies [Hz]
MARK_FREQS = TABLE2_FREQS
#: a design is "near the front" when its gap is at most this (5 %)
NEAR_FRONT = 0.05
#: a front over which an objective spreads by at most this fraction of its best value offers no
#: trade-off: the fastest design is then within it of the best efficiency, or the most efficient
#: within it of the best speed. 1 % is twice the fast engine's tolerance against the reference
#: path (0.5 % on efficiency, 0.2 % on speed: DESIGN §4), below which a trade-off is not resolved
TRADE_OFF = 0.01
_JOINTS = ("JF1", "JF2", "JF3")
#: their depths [mm] (section 2)
_JF_DEPTH_MM = {j: 1e3 * JF_DEPTHS[j] for j in _JOINTS}
_STOPPERS = ("reset", "contact")
#: the joint's fixed geometry in the depth problem (the paper's, section 2) [mm]
_BASE_WIDTH_MM, _BASE_THICKNESS_MM = 4.0, 1.0
_METRICS = ("speed_m_s", "efficiency", "max_feathering_deg", "cost_of_transport", "strouhal")


# ---------------------------------------------------------------------------- geometry of fronts

def non_dominated_mask(speed, efficiency) -> np.ndarray:
    """Which of the points (both objectives maximised) no other point dominates."""
    P = np.column_stack([np.asarray(speed, float), np.asarray(efficiency, float)])
    n = P.shape[0]
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        ge = np.all(P >= P[i], axis=1)
        gt = np.any(P > P[i], axis=1)
        keep[i] = not np.any(ge & gt)
    return keep


def front_gap(speed, efficiency, front_speed, front_efficiency) -> np.ndarray:
    """The gap of each point to a front (both objectives maximised): the smallest ``g`` such that
    no front design beats ``(1 + g)`` times the point's speed *and* efficiency, i.e.
    ``max_q min(v_q / v, eta_q / eta) - 1``. ``<= 0``: the point is on or beyond the front;
    NaN where the point's speed or efficiency is not positive (it does not swim forward)."""
    v = np.asarray(speed, float).ravel()
    e = np.asarray(efficiency, float).ravel()
    fv = np.asarray(front_speed, float)
    fe = np.asarray(front_efficiency, float)
    out = np.full(v.size, np.nan)
    ok = np.isfinite(v) & np.isfinite(e) & (v > 0) & (e > 0)
    if fv.size == 0:
        return out.reshape(np.shape(speed))
    for i in np.flatnonzero(ok):
        out[i] = float(np.max(np.minimum(fv / v[i], fe / e[i]))) - 1.0
    return out.reshape(np.shape(speed))


# ---------------------------------------------------------------------------- the study

def _across(options: ModelOptions) -> str:
    """The run's own stopper reading first (its fronts are "the default"), then the other."""
    own = options.stopper
    return "stopper=" + ",".join([own] + [s for s in _STOPPERS if s != own])


def _front_columns(result, problem: str) -> tuple[dict, dict]:
    """One problem's fronts (every reading) as flat columns: coordinates (the geometry the depth
    problem holds fixed filled in) and data (metrics, ``robust``, ``knee``: the knee of each
    front flagged)."""
    rows = []
    for f in result.fronts:
        if not f.feasible:
            continue
        n = f.size
        vals = f.values
        knee = np.zeros(n, dtype=np.int8)
        pk = result.pick("knee", front=f)
        i = int(np.flatnonzero([all(_same(vals[v.name][k], pk[v.name]) for v in result.variables)
                                for k in range(n)])[0])
        knee[i] = 1
        cols = {
            "problem": np.array([problem] * n),
            "reading": np.array([f.reading] * n),
            "depth_mm": np.asarray(vals["depth_mm"], float),
            "width_mm": np.asarray(vals.get("width_mm", np.full(n, _BASE_WIDTH_MM)), float),
            "thickness_mm": np.asarray(vals.get("thickness_mm",
                                                np.full(n, _BASE_THICKNESS_MM)), float),
            "material": np.asarray(vals.get("material", np.full(n, "FLX980")), dtype=str),
            "freq": np.asarray(vals["freq"], float),
            "K_S": np.asarray(f.columns["K_S"], float),
            "K_D": np.asarray(f.columns["K_D"], float),
        }
        data = {m: np.asarray(f.metrics[m], float) for m in _METRICS}
        data["robust"] = (np.asarray(f.robust, dtype=np.int8) if f.robust is not None
                          else np.zeros(n, dtype=np.int8))
        data["knee"] = knee
        rows.append((cols, data))
    if not rows:   # no reading has a feasible design: empty columns of the right kinds
        empty = np.zeros(0)
        return ({"problem": empty.astype(str), "reading": empty.astype(str),
                 "depth_mm": empty, "width_mm": empty, "thickness_mm": empty,
                 "material": empty.astype(str), "freq": empty, "K_S": empty, "K_D": empty},
                {**{m: empty for m in _METRICS}, "robust": empty.astype(np.int8),
                 "knee": empty.astype(np.int8)})
    cols = {k: np.concatenate([r[0][k] for r in rows]) for k in rows[0][0]}
    data = {k: np.concatenate([r[1][k] for r in rows]) for k in rows[0][1]}
    return cols, data


def _same(a, b) -> bool:
    return a == b if isinstance(a, str) else bool(np.float64(a) == np.float64(b))


_COORD_ATTRS = {
    "problem": {"long_name": "design problem: depth (x frequency) or geometry (depth, width, "
                             "thickness, material x frequency)"},
    "reading": {"long_name": "model reading the front was computed under"},
    "depth_mm": {"units": "mm", "long_name": "joint depth l (eq 33)"},
    "width_mm": {"units": "mm", "long_name": "joint width d (eq 33)"},
    "thickness_mm": {"units": "mm", "long_name": "joint thickness h (eq 33)"},
    "material": {"long_name": "joint material"},
    "freq": {"units": "Hz", "long_name": "fin-beat frequency"},
    "K_S": {"units": "N m/rad", "long_name": "spring constant (eq 33)"},
    "K_D": {"units": "N m s/rad", "long_name": "damping coefficient K_D = kappa K_S"},
}


def _marks(options_by_reading: dict, engine: str) -> xr.Dataset:
    """JF1–JF3 at :data:`MARK_FREQS` under each reading: dims ``(mark_reading, joint,
    mark_freq)``."""
    fr = np.asarray(MARK_FREQS, float)
    ks = np.repeat([JOINTS[j].K_S for j in _JOINTS], fr.size)
    kd = np.repeat([JOINTS[j].K_D for j in _JOINTS], fr.size)
    ff = np.tile(fr, len(_JOINTS))
    out = {m: [] for m in _METRICS}
    for opts in options_by_reading.values():
        ds = evaluate_points({"K_S": ks, "K_D": kd, "freq": ff}, fish=paper_fish("JF1"),
                             gait=Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0), options=opts,
                             experiment="forward", engine=engine)
        for m in _METRICS:
            out[m].append(ds[m].values.reshape(len(_JOINTS), fr.size))
    dims = ("mark_reading", "joint", "mark_freq")
    return xr.Dataset({f"mark_{m}": (dims, np.array(v), {"units": UNITS.get(m, "")})
                       for m, v in out.items()},
                      coords={"mark_reading": list(options_by_reading), "joint": list(_JOINTS),
                              "mark_freq": ("mark_freq", fr, {"units": "Hz"}),
                              "joint_K_S": ("joint", [JOINTS[j].K_S for j in _JOINTS],
                                            {"units": "N m/rad"}),
                              "joint_depth_mm": ("joint", [_JF_DEPTH_MM[j] for j in _JOINTS],
                                                 {"units": "mm"})})


def design_study(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
                 engine: str = "fast", progress: Progress | None = None,
                 seed: int = SEED) -> StudyResult:
    """The speed–efficiency Pareto fronts of the FLX980 joint (see the module docstring).

    ``data``: dim ``design`` (every front's designs: coordinates ``problem``, ``reading``, the
    joint's ``depth_mm``, ``width_mm``, ``thickness_mm``, ``material``, ``freq``, ``K_S``,
    ``K_D``; the forward metrics, ``robust`` and ``knee`` flags) and dims ``(mark_reading,
    joint, mark_freq)`` (JF1–JF3 at Table 2's frequencies: ``mark_*`` metrics, ``mark_gap``
    to the depth front and ``mark_gap_geometry`` to the geometry front of the same reading).
    ``extra``: ``results`` (problem -> :class:`labriform.optimize.OptimizationResult`),
    ``knee_toml`` (reading -> the geometry front's knee as a config file).
    """
    from ..optimize import optimize
    options = options or ModelOptions()
    across = _across(options)
    gait = Gait.from_deg(1.0, AMPLITUDE_DEG, 1.0)
    budgets = {"depth": resolution.design_budget, "geometry": resolution.geometry_budget}
    stages = stage_progress(progress, [2 * b for b in budgets.values()])
    results = {}
    for (problem, variables), prog in zip(PROBLEMS.items(), stages):
        results[problem] = optimize(
            list(variables), list(OBJECTIVES), fish=paper_fish("JF1"), gait=gait,
            options=options, experiment="forward", across=across,
            budget=budgets[problem], pop_size=resolution.design_pop, seed=seed,
            engine=engine, progress=prog)
        if prog is not None:   # the optimiser may stop short of its budget: the stage is done
            prog(2 * budgets[problem], 2 * budgets[problem])
    readings = {f.reading: f.options for f in results["depth"].fronts}
    parts = [_front_columns(results[p], p) for p in PROBLEMS]
    cols = {k: np.concatenate([p[0][k] for p in parts]) for k in parts[0][0]}
    data = {k: np.concatenate([p[1][k] for p in parts]) for k in parts[0][1]}
    ds = xr.Dataset(
        {**{m: ("design", v, {"units": UNITS.get(m, "")}) for m, v in data.items()
            if m in _METRICS},
         "robust": ("design", data["robust"], {"long_name": "Pareto-optimal under every "
                                               "stopper reading", "flag_values": "0 1"}),
         "knee": ("design", data["knee"], {"long_name": "the knee of its front (nearest the "
                                           "ideal point, objectives scaled over the front)",
                                           "flag_values": "0 1"})},
        coords={k: ("design", v, _COORD_ATTRS.get(k, {})) for k, v in cols.items()})
    ds = ds.merge(_marks(readings, engine))
    gaps = {p: np.full(ds["mark_speed_m_s"].shape, np.nan) for p in PROBLEMS}
    for r_i, reading in enumerate(readings):
        for p in PROBLEMS:
            sel = (ds["problem"].values == p) & (ds["reading"].values == reading)
            gaps[p][r_i] = front_gap(ds["mark_speed_m_s"].values[r_i],
                                     ds["mark_efficiency"].values[r_i],
                                     ds["speed_m_s"].values[sel], ds["efficiency"].values[sel])
    dims = ("mark_reading", "joint", "mark_freq")
    ds["mark_gap"] = (dims, gaps["depth"], {
        "units": "1", "long_name": "gap to the depth front: the factor speed and efficiency "
                                   "would both have to grow by, minus one"})
    ds["mark_gap_geometry"] = (dims, gaps["geometry"], {
        "units": "1", "long_name": "gap to the geometry front of the same reading"})
    ks_range = {p: _k_s_range(results[p]) for p in PROBLEMS}
    ds.attrs.update(study_attrs(
        "design", options, engine, objectives=" ".join(OBJECTIVES),
        readings=" ".join(readings), seed=seed, pop_size=resolution.design_pop,
        **{f"variables_{p}": " ".join(v) for p, v in PROBLEMS.items()},
        **{f"budget_{p}": budgets[p] for p in PROBLEMS},
        **{f"n_evaluations_{p}": results[p].n_evaluations for p in PROBLEMS},
        **{f"K_S_min_{p}": ks_range[p][0] for p in PROBLEMS},
        **{f"K_S_max_{p}": ks_range[p][1] for p in PROBLEMS},
        **{f"hypervolume_{p}": " ".join(repr(f.hypervolume) for f in results[p].fronts)
           for p in PROBLEMS}))
    for k in ("option_stopper",):   # varied across the fronts: not provenance
        ds.attrs.pop(k, None)
    knee_toml = {}
    geo = results["geometry"]
    for f in geo.fronts:
        if not f.feasible:
            continue
        pk = geo.pick("knee", front=f)
        fish, g = geo.picked_fish_gait(pk)
        shown = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                          for k, v in pk.items() if k in ("depth_mm", "width_mm",
                                                          "thickness_mm", "material", "freq"))
        header = (f"labriform reproduce, design study: the knee of the {f.reading} front over "
                  f"{' '.join(PROBLEMS['geometry'])} (seed {seed})\n{shown}\n"
                  f"speed {cm(pk['speed_m_s'])}, mechanical efficiency {pct(pk['efficiency'])}")
        knee_toml[f.reading] = dump_config(fish, g, f.options, header=header)
    fig = _plot(ds)
    budget_txt = ", ".join(f"{p} {budgets[p]}" for p in PROBLEMS)
    cap = ("The paper's design question. Pareto fronts of forward speed and mechanical "
           "efficiency (both maximised) under the two stopper readings (panels a, b; each panel "
           "its own scale): over the FLX980 joint's depth 0.3–3 mm (width 4 mm, thickness 1 mm) "
           "x frequency 0.5–3 Hz (depth front, line), and over the whole joint — depth 0.3–3 mm, "
           "width 2–8 mm, thickness 0.5–2 mm, FLX980 or DM9850 — x frequency (geometry front, "
           "squares). Rings: robust designs (Pareto-optimal under both readings). JF1–JF3 at "
           "Table 2's frequencies (0.75–3 Hz, thin lines), the star at the frequency nearest the "
           "depth front (smallest gap: the factor both objectives would have to grow by). (c) The "
           "fronts' designs in frequency x K_S (eq 33), JF1–JF3's K_S dotted. NSGA-II (pymoo) "
           f"on the fast engine, seed {seed}, population {resolution.design_pop}, at most "
           f"{budget_txt} designs per reading: each front is the best the optimiser found "
           f"within its budget, not a proven optimum. Amplitude {AMPLITUDE_DEG:g} deg, P/R = 1. "
           f"Model: {options_text(options).split(', ', 1)[1]}.")
    return StudyResult("design", "The optimal joint: speed–efficiency Pareto fronts", ds, fig,
                       cap, extra={"results": results, "knee_toml": knee_toml})


def _k_s_range(result) -> tuple[float, float]:
    """The smallest and largest K_S the problem's variables reach (eq 33 at the box's corners)."""
    from ..optimize.problem import DesignSpace
    space = DesignSpace(result.variables, result.fish)
    xl, xu = space.bounds
    corners = np.array(np.meshgrid(*[(a, b - (1e-9 if v.categorical else 0.0))
                                     for a, b, v in zip(xl, xu, result.variables)]))
    X = corners.reshape(len(xl), -1).T
    ks = space.columns(X)["K_S"]
    return float(ks.min()), float(ks.max())


# ---------------------------------------------------------------------------- figure

def _plot(ds: xr.Dataset):
    fig, ax = F.figure(1, 3, size=(13.0, 4.2))
    readings = list(ds["mark_reading"].values)
    style = {"depth": dict(color="C0", marker="o", ms=3.5, lw=1.0, ls="-"),
             "geometry": dict(color="C1", marker="s", ms=3.5, lw=0, ls="none")}
    for a, reading, tag in zip(ax[0][:2], readings, "ab"):
        for p, st in style.items():
            sel = (ds["problem"].values == p) & (ds["reading"].values == reading)
            v, e = 100 * ds["speed_m_s"].values[sel], 100 * ds["efficiency"].values[sel]
            o = np.argsort(v)
            a.plot(v[o], e[o], label=f"{p} front ({sel.sum()})", **st)
            rob = ds["robust"].values[sel] == 1
            if rob.any():
                a.plot(v[rob], e[rob], "o", mfc="none", mec="k", ms=8, lw=0)
        for j in ds["joint"].values:
            d = ds.sel(mark_reading=reading, joint=j)
            js = F.JOINT_STYLE[str(j)]
            v, e = d["mark_speed_m_s"].values, d["mark_efficiency"].values
            fwd = (v > 0) & (e > 0)   # a joint that does not swim forward is left out
            a.plot(100 * np.where(fwd, v, np.nan), 100 * np.where(fwd, e, np.nan),
                   color=js["color"], lw=0.7, alpha=0.45, marker=js["marker"], ms=2.5)
            g = d["mark_gap"].values
            if np.isfinite(g).any():
                k = int(np.nanargmin(g))
                x, y = 100 * d["mark_speed_m_s"].values[k], 100 * d["mark_efficiency"].values[k]
                a.plot([x], [y], "*", ms=11, color=js["color"], mec="k", mew=0.5)
                a.annotate(f"{j} {float(ds['mark_freq'][k]):g} Hz", (x, y),
                           textcoords="offset points", xytext=(4, -9), fontsize=7)
        a.set(xlabel="forward speed (cm/s)", ylabel="mechanical efficiency (%)",
              title=f"({tag}) {reading}")
        a.set_xlim(left=0)
        a.set_ylim(bottom=0)
        a.legend(loc="best", fontsize=7)
    c = ax[0][2]
    for r_i, reading in enumerate(readings):
        for p, mk in (("depth", "o"), ("geometry", "s")):
            sel = (ds["problem"].values == p) & (ds["reading"].values == reading)
            c.plot(ds["freq"].values[sel], ds["K_S"].values[sel], mk, ms=3.5,
                   color=f"C{2 * r_i + 2}", mfc="none" if p == "geometry" else None,
                   label=f"{reading}, {p}")
    for j in ds["joint"].values:
        c.axhline(float(ds["joint_K_S"].sel(joint=j)), color="0.5", ls=":", lw=0.8)
        c.text(0.5, float(ds["joint_K_S"].sel(joint=j)), f" {j}", fontsize=7, va="bottom")
    c.set(yscale="log", xlabel="fin-beat frequency (Hz)", ylabel="spring constant K_S (N m/rad)",
          title="(c) the fronts' designs", xlim=(0.4, 3.1))
    c.legend(loc="best", fontsize=7)
    return F.finish(fig, "The optimal joint — speed–efficiency Pareto fronts, FLX980 joint x "
                         "frequency, both stopper readings")
