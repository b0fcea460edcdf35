"""HTML report of a reproduction run: one self-contained page (figures embedded as PNG data
URIs, no scripts, no network), readable in any browser.

Sections: the run's provenance; the paper's findings beside what the model gives, marked
reproduced / not reproduced with the physical reason; every figure with its caption; Table 2;
what the model options change; the paper's design question answered (speed–efficiency Pareto
fronts of the joint, what they say about the optimal joint, the knee design as a config file); a
closing note listing, finding by finding, what the model reproduces and what it does not.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

__all__ = ["render_report", "write_report"]

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#1d2330;
background:#fafbfc;line-height:1.45}
main{max-width:1180px;margin:0 auto;padding:1.5rem 2rem 4rem}
h1{font-size:1.6rem;margin:.2rem 0 .3rem}h2{font-size:1.25rem;margin-top:2.2rem;
border-bottom:2px solid #d8dee8;padding-bottom:.25rem}h3{font-size:1.05rem;margin:1.4rem 0 .4rem}
.meta{color:#4a5568;font-size:.9rem}.meta code{font-size:.85rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.86rem;background:#fff}
th,td{border:1px solid #d8dee8;padding:.3rem .5rem;vertical-align:top;text-align:left}
th{background:#eef2f7}td.num{text-align:right;font-variant-numeric:tabular-nums}
.ok{background:#e3f5e8;color:#135c2a;font-weight:600;white-space:nowrap}
.no{background:#fde8e8;color:#8a1c1c;font-weight:600;white-space:nowrap}
.na{background:#eef0f3;color:#555;white-space:nowrap}
figure{margin:1rem 0 2rem;background:#fff;border:1px solid #e2e8f0;padding:.8rem}
figure img{max-width:100%;height:auto;display:block;margin:0 auto}
figcaption{font-size:.86rem;color:#333;margin-top:.5rem}
.files{font-size:.8rem;color:#555}.summary{font-size:1.05rem;background:#fff;
border-left:4px solid #3b6fb6;padding:.6rem 1rem}
.reason{color:#4a3a10;font-size:.82rem}
nav a{margin-right:.8rem;font-size:.88rem}
.scroll{overflow-x:auto;max-width:100%}
pre.toml{background:#fff;border:1px solid #e2e8f0;padding:.6rem;font-size:.78rem;
overflow-x:auto}details{margin:.4rem 0}
table.findings{width:100%}table.findings td:nth-child(3){width:26%}
table.matrix td{font-size:.8rem;min-width:9rem}
"""


def _e(s) -> str:
    return html.escape(str(s), quote=True)


def _status_cell(reproduced) -> str:
    if reproduced is True:
        return '<td class="ok">reproduced</td>'
    if reproduced is False:
        return '<td class="no">not reproduced</td>'
    return '<td class="na">not evaluated</td>'


def _png_data_uri(fig, png: bytes | None = None) -> str:
    if png is None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=150)
        png = buf.getvalue()
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _fmt(v: float, scale: float = 1.0, digits: int = 3) -> str:
    v = float(v)
    if not math.isfinite(v):
        return "∞" if v > 0 else ("−∞" if v < 0 else "—")
    return f"{v * scale:.{digits}g}"


def _findings_table(findings) -> str:
    rows = []
    for f in findings:
        reason = f'<div class="reason"><b>Why:</b> {_e(f.reason)}</div>' if f.reason else ""
        rows.append(
            f"<tr><td>{_e(f.key)}</td><td>§{_e(f.section)}<br>"
            f'<a href="#{_e(f.source)}">{_e(f.source)}</a></td>'
            f"<td>{_e(f.paper)}</td><td><i>{_e(f.check)}</i><br>{_e(f.model)}{reason}</td>"
            f"{_status_cell(f.reproduced)}</tr>")
    return ('<div class="scroll"><table class="findings"><thead><tr><th>#</th><th>where</th>'
            "<th>the paper finds</th><th>the check, and what the model gives</th>"
            "<th>verdict</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table></div>")


def _table2(result) -> str:
    ds = result.data
    joints = [str(j) for j in ds["joint"].values]
    head = "".join(f'<th colspan="3">{_e(j)}</th>' for j in joints)
    sub = "".join("<th>η (%)</th><th>St</th><th>V (cm/s)</th>" for _ in joints)
    rows = []
    for f in ds["freq"].values:
        cells = []
        for j in joints:
            d = ds.sel(joint=j, freq=f)
            cells += [f'<td class="num">{_fmt(d["efficiency"], 100)}</td>',
                      f'<td class="num">{_fmt(d["strouhal"])}</td>',
                      f'<td class="num">{_fmt(d["speed_m_s"], 100)}</td>']
        rows.append(f'<tr><td class="num">{f:g}</td>' + "".join(cells) + "</tr>")
    return (f'<div class="scroll"><table id="table2-values"><thead><tr><th rowspan="2">f (Hz)'
            f"</th>{head}</tr><tr>{sub}</tr></thead><tbody>" + "".join(rows)
            + "</tbody></table></div>")


def _findings_matrix(per: dict) -> str:
    """Label -> findings (the same keys under each label) as a matrix: a row per finding, a
    column per label (the option sets, the fin readings)."""
    labels = list(per)
    first = per[labels[0]]
    head = "".join(f"<th>{_e(lb)}</th>" for lb in labels)
    rows = []
    for f0 in first:
        cells = []
        for lb in labels:
            f = next(x for x in per[lb] if x.key == f0.key)
            cls = {True: "ok", False: "no", None: "na"}[f.reproduced]
            cells.append(f'<td class="{cls}" title="{_e(f.model)}">{f.status}'
                         f'<div class="reason" style="font-weight:400">{_e(f.model)}</div></td>')
        rows.append(f"<tr><td>{_e(f0.key)}</td><td>{_e(f0.paper)}</td>{''.join(cells)}</tr>")
    return ('<div class="scroll"><table class="matrix"><thead><tr><th>#</th>'
            "<th>the paper finds</th>" + head + "</tr></thead><tbody>" + "".join(rows)
            + "</tbody></table></div>")


def _option_matrix(run) -> str:
    return _findings_matrix(run.option_findings) if run.option_findings else ""


def _option_speeds(result) -> str:
    ds = result.data
    f = ds["freq"].values
    picks = sorted({float(f[0]), float(f[len(f) // 2]), float(f[-1])})
    head = "".join(f"<th>{_e(j)} at {x:g} Hz</th>" for j in ds["joint"].values for x in picks)
    rows = []
    for opt in ds["option"].values:
        cells = []
        for j in ds["joint"].values:
            for x in picks:
                d = ds.sel(option=opt, joint=j, freq=x)
                cells.append(f'<td class="num">{_fmt(d["speed_m_s"], 100)} cm/s<br>'
                             f'η {_fmt(d["efficiency"], 100)} %</td>')
        rows.append(f"<tr><td>{_e(opt)}</td>{''.join(cells)}</tr>")
    return ('<div class="scroll"><table><thead><tr><th>stopper, flow</th>' + head
            + "</tr></thead><tbody>" + "".join(rows) + "</tbody></table></div>")


def _joint_dynamics() -> str:
    """The joints' own time scales (eq 17 without the water): why the stopper reading matters."""
    from .flexure import damping_ratio, natural_frequency
    from .params import JOINTS, paper_fish

    I_p = paper_fish("JF1").fin.I_p
    rows, fn, zeta = [], [], []
    for name in ("JF1", "JF2", "JF3", "JF4"):
        j = JOINTS[name]
        if name != "JF4":
            fn.append(natural_frequency(j.K_S, I_p))
            zeta.append(damping_ratio(j.K_S, j.K_D, I_p))
        rows.append(f"<tr><td>{name}</td><td class=\"num\">{j.K_S:.3g}</td>"
                    f"<td class=\"num\">{j.K_D:.3g}</td>"
                    f"<td class=\"num\">{natural_frequency(j.K_S, I_p):.2f}</td>"
                    f"<td class=\"num\">{damping_ratio(j.K_S, j.K_D, I_p):.2f}</td>"
                    f"<td class=\"num\">{j.kappa:.3g}</td></tr>")
    return ("<p>Under the <i>contact</i> reading the fin has to swing back onto its stopper by "
            "itself before the power stroke, through its spring and damper. The joints' own "
            f"time scales (fin inertia I_p = {I_p:.3g} kg m², no water):</p>"
            '<div class="scroll"><table><thead><tr><th>joint</th><th>K_S (N m/rad)</th>'
            "<th>K_D (N m s/rad)</th><th>natural frequency √(K_S/I_p)/2π (Hz)</th>"
            "<th>damping ratio K_D/(2√(K_S I_p))</th><th>κ = K_D/K_S (s)</th></tr></thead>"
            "<tbody>" + "".join(rows) + "</tbody></table></div>"
            f"<p>The FLX980 joints' natural frequencies ({min(fn):.2f}–{max(fn):.2f} Hz) lie in "
            f"or near the studied band (0.5–3 Hz) and their damping ratios are "
            f"{min(zeta):.2f}–{max(zeta):.2f}, so whether the fin is back on its stopper when the "
            "power stroke starts depends on the beat frequency: that is why the contact curves are not "
            "monotone and can turn negative (a fin that starts the power stroke feathered pushes "
            "less water back than it pushed forward in the recovery). With the reset reading "
            "this return costs nothing, which is what lets the softest joint win everywhere.</p>")


def _figure(key: str, r, files, pngs) -> str:
    img = ""
    if r.figure is not None:
        img = (f'<img src="{_png_data_uri(r.figure, (pngs or {}).get(key))}" '
               f'alt="{_e(r.title)}" '
               f'id="img-{_e(key)}">')
    links = ""
    if files and key in files:
        links = ('<div class="files">files: ' + ", ".join(
            f'<a href="{_e(p)}">{_e(p)}</a>' for p in files[key]) + "</div>")
    return (f'<figure id="{_e(key)}"><h3>{_e(key)} — {_e(r.title)}</h3>{img}'
            f"<figcaption>{_e(r.caption)}</figcaption>{links}</figure>")


def _verdict_cell(holds) -> str:
    if holds is True:
        return '<td class="ok">holds</td>'
    if holds is False:
        return '<td class="no">does not hold</td>'
    return '<td class="na">not evaluated</td>'


def _design_findings_table(findings) -> str:
    rows = []
    for f in findings:
        reason = f'<div class="reason"><b>Why:</b> {_e(f.reason)}</div>' if f.reason else ""
        where = "beyond the paper" if f.section == "beyond" else f"§{_e(f.section)}"
        rows.append(f"<tr><td>{_e(f.key)}</td><td>{where}</td><td>{_e(f.paper)}</td>"
                    f"<td><i>{_e(f.check)}</i><br>{_e(f.model)}{reason}</td>"
                    f"{_verdict_cell(f.reproduced)}</tr>")
    return ('<div class="scroll"><table class="findings"><thead><tr><th>#</th><th>where</th>'
            "<th>the statement</th><th>the check, and what the fronts give</th>"
            "<th>verdict</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table></div>")


def _design_row_text(d, problem: str) -> str:
    geo = (f"depth {_fmt(d['depth_mm'])} mm" if problem == "depth" else
           f"{_e(d['material'].values)} {_fmt(d['depth_mm'])} × {_fmt(d['width_mm'])} × "
           f"{_fmt(d['thickness_mm'])} mm")
    return (f"{geo}, K_S {_fmt(d['K_S'])}, {_fmt(d['freq'])} Hz<br>"
            f"{_fmt(d['speed_m_s'], 100)} cm/s, η {_fmt(d['efficiency'], 100)} %")


def _design_fronts(result) -> str:
    """Per problem and reading: the front's size, its fastest, most efficient and knee designs,
    and how many designs are robust."""
    import numpy as np
    ds = result.data
    rows = []
    for problem in dict.fromkeys(str(p) for p in ds["problem"].values):
        for reading in ds["mark_reading"].values:
            sel = [i for i in range(ds.sizes["design"])
                   if ds["problem"].values[i] == problem and ds["reading"].values[i] == reading]
            if not sel:
                rows.append(f"<tr><td>{_e(problem)}</td><td>{_e(reading)}</td>"
                            '<td colspan="5">no feasible design</td></tr>')
                continue
            f = ds.isel(design=sel)
            iv = int(np.argmax(f["speed_m_s"].values))
            ie = int(np.argmax(f["efficiency"].values))
            ik = int(np.argmax(f["knee"].values))
            rows.append(
                f"<tr><td>{_e(problem)}</td><td>{_e(reading)}</td>"
                f'<td class="num">{len(sel)}</td>'
                f"<td>{_design_row_text(f.isel(design=iv), problem)}</td>"
                f"<td>{_design_row_text(f.isel(design=ie), problem)}</td>"
                f"<td>{_design_row_text(f.isel(design=ik), problem)}</td>"
                f'<td class="num">{int(f["robust"].sum())}</td></tr>')
    return ('<div class="scroll"><table><thead><tr><th>problem</th><th>reading</th>'
            "<th>designs on the front</th><th>fastest</th><th>most efficient</th>"
            "<th>knee</th><th>robust</th></tr></thead><tbody>" + "".join(rows)
            + "</tbody></table></div>")


def _design_marks(result) -> str:
    """JF1–JF3: the gap to each reading's depth front at the frequency nearest it."""
    ds = result.data
    readings = list(ds["mark_reading"].values)
    head = "".join(f"<th>{_e(r)}</th>" for r in readings)
    rows = []
    for j in ds["joint"].values:
        cells = []
        for r in readings:
            d = ds.sel(mark_reading=r, joint=j)
            g = d["mark_gap"].values
            if not any(math.isfinite(x) for x in g):
                cells.append("<td>does not swim forward at Table 2's frequencies</td>")
                continue
            k = min((x, i) for i, x in enumerate(g) if math.isfinite(x))[1]
            cells.append(f"<td>{_fmt(d['mark_freq'].values[k])} Hz: gap "
                         f"{_fmt(g[k], 100)} % (geometry front "
                         f"{_fmt(d['mark_gap_geometry'].values[k], 100)} %)<br>"
                         f"{_fmt(d['mark_speed_m_s'].values[k], 100)} cm/s, η "
                         f"{_fmt(d['mark_efficiency'].values[k], 100)} %</td>")
        rows.append(f"<tr><td>{_e(j)} (depth {_fmt(ds['joint_depth_mm'].sel(joint=j))} mm, "
                    f"K_S {_fmt(ds['joint_K_S'].sel(joint=j))})</td>{''.join(cells)}</tr>")
    return ('<div class="scroll"><table><thead><tr><th>joint</th>' + head
            + "</tr></thead><tbody>" + "".join(rows) + "</tbody></table></div>")


def _design_section(run, files, pngs) -> str:
    if "design" not in run.results:
        why = getattr(run, "skipped", {}).get("design", "")
        return f"<p>(not run{': ' + _e(why) if why else ''})</p>"
    r = run.results["design"]
    out = [
        "<p>The paper closes its section 6 with joint design as “an interesting, "
        "multi-objective design problem that involves consideration of the joint stiffness, "
        "dimension, and the frequency of fin operation”. Here the model answers it: the Pareto "
        "front of forward speed and mechanical efficiency (both maximised) over the FLX980 "
        "joint's depth x frequency (the family JF1–JF3 belong to), and over the whole joint "
        "geometry and material x frequency, each computed under both readings of the stopper. "
        "A design is <i>robust</i> when it is Pareto-optimal under both. The statements below "
        "are checked on the fronts; the verdict is the check's.</p>",
        _design_findings_table(run.design_findings),
        _figure("design", r, files, pngs),
        "<h3>The fronts</h3>", _design_fronts(r),
        "<h3>The paper's joints beside the fronts</h3>",
        "<p>The gap is the factor by which a joint's speed and efficiency would both have to "
        "grow, minus one, for no design of the front to dominate it (0 or below: on the "
        "front), at the one of Table 2's frequencies where it is smallest.</p>",
        _design_marks(r)]
    tomls = r.extra.get("knee_toml", {})
    if tomls:
        out.append("<h3>The knee design as a config file</h3><p>The knee of each reading's "
                   "front over the full geometry (the design nearest the ideal point, objectives "
                   "scaled over the front), as <code>labriform swim --config</code> reads it:</p>")
        for k, (reading, text) in enumerate(tomls.items()):
            open_ = " open" if k == 0 else ""
            out.append(f"<details{open_}><summary>{_e(reading)}</summary>"
                       f'<pre class="toml">{_e(text)}</pre></details>')
    return "".join(out)


def _reading_matrix(result) -> str:
    """The joint findings (figs 13, 15) under each fin reading, as the option matrix."""
    from .studies.fin import reading_findings
    return _findings_matrix(reading_findings(result))


def _fin_section(run, files, pngs) -> str:
    keys = [k for k in ("fin_flex", "fin_taper", "fin_readings") if k in run.results]
    if not keys:
        why = getattr(run, "skipped", {}).get("fin", "")
        return f"<p>(not run{': ' + _e(why) if why else ''})</p>"
    out = [
        "<p>The paper's section 7 names its first future work: “extend the current work to "
        "flexible pectoral fins of different shapes”. The model's fin options (DESIGN §7 items "
        "1–4) answer the questions below on the model's own data; every option defaults to the "
        "paper's fin, so nothing above moved. <b>Flexible fin</b>: a chain of rigid segments "
        "joined by bending hinges (E_f I / ds, the root's doubled), equations of motion by "
        "Lagrange. <b>Planform</b>: trapezoids of the paper's fin area. <b>Fin readings</b>: the "
        "paper's m_p and I_p include the water the fin carries, lumped at the fin centre; "
        "<i>strip</i> distributes that water by strip theory along the fin's normal (the solid "
        "fin is m_p − m_a, I_p − I_a); <i>full</i> keeps the rigid fin but writes its rotation "
        "by Lagrange with the servo turning the feathering axis, which adds to eq 17 moments "
        "driven by the servo's acceleration and the square of its rate (m_p (C/2) r_c γ̈ is "
        "about 3e-4 N m at 2 Hz, several times K_S Λ); the fin readings' figure and matrix "
        "show what that changes in speed, efficiency and the paper's joint findings. The "
        "verdicts are the checks'.</p>",
        _design_findings_table(getattr(run, "fin_findings", [])),
    ]
    anim = run.results[keys[0]].extra.get("animation_gif") if keys else None
    if anim:
        import base64
        out.append('<figure id="fin-animation"><h3>The fin over one cycle</h3>'
                   f'<img alt="animation of the fin over one cycle" '
                   f'src="data:image/gif;base64,{base64.b64encode(anim).decode()}">'
                   f"<figcaption>{_e(run.results[keys[0]].extra.get('animation_caption', ''))}"
                   "</figcaption></figure>")
    for k in keys:
        out.append(_figure(k, run.results[k], files, pngs))
        if k == "fin_readings":
            out.append("<p>The joint findings of figs 13 and 15 under each fin reading:</p>"
                       + _reading_matrix(run.results[k]))
    return "".join(out)


def _closing(run) -> str:
    yes = [f for f in run.findings if f.reproduced is True]
    no = [f for f in run.findings if f.reproduced is False]
    na = [f for f in run.findings if f.reproduced is None]

    def items(fs, with_reason):
        return "".join(f"<li><b>{_e(f.key)}</b> (§{_e(f.section)}, {_e(f.source)}): "
                       f"{_e(f.paper)}" + (f' <span class="reason">— {_e(f.reason)}</span>'
                                             if with_reason and f.reason else "") + "</li>"
                       for f in fs)
    out = [f"<p>Of {run.n_evaluated} findings evaluated, the model reproduces "
           f"{run.n_reproduced} and does not reproduce {len(no)}.</p>"]
    out.append(f"<h3>Reproduced ({len(yes)})</h3><ul>{items(yes, False)}</ul>")
    out.append(f"<h3>Not reproduced ({len(no)})</h3><ul>{items(no, True)}</ul>")
    if na:
        out.append(f"<h3>Not evaluated ({len(na)})</h3><ul>{items(na, False)}</ul>")
    out.append("<p>The model was not adjusted toward any finding (DESIGN §3 item 11): every "
               "parameter is the paper's (Table 1, sections 4.2 and 5) and every reading of a "
               "gap in the paper is a documented model option, whose effect the previous "
               "section shows. Absolute values (speeds, efficiencies) are the model's own; the "
               "paper's measurements and Table 2 values are not part of this copy of the "
               "paper and were not used.</p>")
    return "".join(out)


def render_report(run, *, files: dict[str, list[str]] | None = None,
                  pngs: dict[str, bytes] | None = None, command: str = "") -> str:
    """The report of a :class:`labriform.studies.ReproduceRun` as one HTML string.

    ``files``: study key -> file names written beside the report (linked); ``pngs``: study key
    -> PNG bytes already rendered (else each figure is rendered here).
    """
    from .studies.common import options_text

    figs = [k for k in run.results if k not in ("options", "design")
            and not k.startswith("fin_")]
    nav = "".join(f'<a href="#{_e(k)}">{_e(k)}</a>' for k in figs)
    timing = ", ".join(f"{k} {v:.1f} s" for k, v in run.timings.items() if k != "total")
    wall = run.timings.get("total", float("nan")) + run.timings.get("write", 0.0)
    parts = [
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        "<title>labriform — reproduction of Behbahani &amp; Tan 2016</title>"
        f"<style>{_CSS}</style></head><body><main>",
        "<h1>Reproducing Behbahani &amp; Tan 2016 with labriform</h1>",
        "<p class=\"meta\">Bio-inspired flexible joints with passive feathering for robotic fish "
        "pectoral fins, <i>Bioinspir. Biomim.</i> 11 036009 (2016), sections 4–6.</p>",
        f"<p class=\"meta\">labriform {_e(run.version)} · started {_e(run.started)} · run time "
        f"{wall:.1f} s ({_e(timing)}) · engine "
        f"{_e(run.engine)} · resolution {_e(run.resolution.name)}"
        + (f" · command <code>{_e(command)}</code>" if command else "") + "</p>",
        f"<p class=\"meta\">Model options of every study (except the option comparison): "
        f"{_e(options_text(run.options))}.</p>",
        f"<nav>{nav}<a href=\"#findings\">findings</a><a href=\"#options\">model options</a>"
        f"<a href=\"#design-question\">the optimal joint</a>"
        f"<a href=\"#your-fin\">your own fin</a>"
        f"<a href=\"#closing\">closing note</a></nav>",
        f"<p class=\"summary\">The model reproduces <b>{run.n_reproduced} of "
        f"{run.n_evaluated}</b> qualitative findings of the paper's sections 4.3–6 "
        f"(details below, and the closing note).</p>",
        "<h2 id=\"findings\">1. The paper's findings beside the model</h2>",
        "<p>Each finding is checked programmatically on the study data below; the verdict is "
        "the check's, and where the model does not reproduce a finding the physical reason in "
        "the model is given.</p>",
        _findings_table(run.findings),
        "<h2>2. Figures</h2>",
    ]
    for k in figs:
        parts.append(_figure(k, run.results[k], files, pngs))
        if k == "table2":
            parts.append("<h3>Table 2 — values</h3>" + _table2(run.results[k]))
    parts.append("<h2 id=\"options\">3. What the model options change</h2>")
    if "options" in run.results:
        r = run.results["options"]
        parts.append(
            "<p>Two readings of the paper change its answers (DESIGN §3 items 6 and 12). "
            "<b>Stopper</b>: <i>reset</i> takes the paper's “Λ = 0 during the power stroke” "
            "literally — the fin is put back on its stopper at every power stroke; "
            "<i>contact</i> keeps the one-sided stopper all cycle, so a soft or heavily damped "
            "fin may start the power stroke still feathered. <b>Flow</b>: <i>anchored</i> is "
            "the paper's assumption that the blade elements do not feel the body's motion; "
            "<i>relative</i> uses the velocity relative to the water. The joint findings of "
            "figs 13 and 15, evaluated under each combination:</p>")
        parts.append(_option_matrix(run))
        parts.append("<p>Speed and efficiency at three frequencies:</p>" + _option_speeds(r))
        parts.append(_joint_dynamics())
        parts.append(_figure("options", r, files, pngs))
    else:
        parts.append("<p>(not run)</p>")
    parts.append("<h2 id=\"design-question\">4. The paper's question: the optimal joint</h2>")
    parts.append(_design_section(run, files, pngs))
    parts.append("<h2 id=\"your-fin\">5. Beyond the paper: your own fin</h2>")
    parts.append(_fin_section(run, files, pngs))
    parts.append("<h2 id=\"closing\">6. Closing note: what the model reproduces</h2>")
    parts.append(_closing(run))
    parts.append("</main></body></html>")
    return "\n".join(parts)


def write_report(run, path: str | Path, *, files: dict[str, list[str]] | None = None,
                 pngs: dict[str, bytes] | None = None, command: str = "") -> Path:
    """Write :func:`render_report` to ``path`` (UTF-8); returns the path."""
    path = Path(path)
    path.write_text(render_report(run, files=files, pngs=pngs, command=command),
                    encoding="utf-8")
    return path
