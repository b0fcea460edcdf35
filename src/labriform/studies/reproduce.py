"""Run every study of the paper (figs 8–16, Table 2, the model-option comparison, the design
fronts), check the paper's findings, and write figures and data to a folder.

:func:`run_all` computes (no files); :func:`write_outputs` writes ``figNN.png/.svg``,
``figNN.nc``, ``table2.csv``, the design study's knee designs (``design_knee_*.toml``) and
``findings.json``, and returns what the HTML report
(:func:`labriform.report.write_report`, the shell's) embeds and links. Shared sweeps are
computed once: the joint-by-frequency sweep serves figs 10, 13, 14, 15 and Table 2, the turning
sweep figs 11 and 12.

A :class:`ResultWriter` passed as ``run_all(on_result=...)`` writes each study's files as soon
as its stage ends (the CLI's: the paper's figures are drawn beside the segmented fin's first
compile, not after the fin stage), and :func:`write_outputs` then writes only what is left.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .._version import __version__
from ..io import write_netcdf
from ..params import ModelOptions
from .common import (FULL, JF4_ALT, Resolution, StudyResult, forward_by_joint,
                     options_text, stage_progress)
from .design import design_study
from .efficiency import TABLE2_COLUMNS, fig15, fig16, table2
from .figures import save
from .fin import (evaluate_fin_findings, fin_animation, flexibility_study, readings_study,
                  taper_study)
from .findings import (Finding, evaluate_design_findings, evaluate_findings,
                       evaluate_option_findings)
from .joints import fig13, fig14
from .options import options_study
from .rigid import fig08
from .validation import fig09, fig10, fig11, fig12, turn_sweep

__all__ = ["ReproduceRun", "Outputs", "ResultWriter", "run_all", "write_outputs", "write_table2",
           "STAGES", "FIGURE_ORDER", "design_verdict"]

#: report order of the studies
FIGURE_ORDER = ("fig08", "fig09", "fig10", "fig11", "fig12", "fig13", "fig14", "fig15",
                "fig16", "table2", "options", "design", "fin_flex", "fin_taper", "fin_readings")
#: the computing stages, in run order: name -> what it computes
STAGES = {
    "fig08": "rigid joint P/R = 1..5 vs. JF1",
    "joints": "JF1–JF4 forward sweep (figs 10, 13, 14, 15, Table 2)",
    "fig09": "anchored body (fig 9)",
    "turn": "turning sweep (figs 11, 12)",
    "fig16": "efficiency map frequency x K_S (fig 16)",
    "options": "model-option comparison",
    "design": "speed–efficiency Pareto fronts of the joint, both stopper readings",
    "fin": "your own fin: flexibility, planform, the fin's added mass and inertia",
}

#: progress callback of a whole run: (stage name, designs done, designs in the stage)
RunProgress = Callable[[str, int, int], None]


@dataclass
class ReproduceRun:
    """Everything one reproduction computed.

    Attributes
    ----------
    results : dict
        Study key -> :class:`StudyResult`, in :data:`FIGURE_ORDER`.
    findings : list of Finding
        The paper's findings on the default-option studies.
    option_findings : dict
        Option-set label -> the joint findings evaluated on the option study's data.
    design_findings : list of Finding
        What the design study's fronts say about the optimal joint (:data:`.design_checks.CLAIMS`).
    fin_findings : list of Finding
        What the fin study answers (:data:`.fin.FIN_CLAIMS`).
    resolution, options, engine
        What the run used.
    timings : dict
        Stage -> wall time [s]; ``"total"`` for the whole run.
    skipped : dict
        Stage -> why it was not run (the design stage needs pymoo, the ``optimize`` extra).
    """

    results: dict[str, StudyResult]
    findings: list[Finding]
    option_findings: dict[str, list[Finding]]
    resolution: Resolution
    options: ModelOptions
    engine: str
    timings: dict[str, float] = field(default_factory=dict)
    version: str = __version__
    started: str = ""
    design_findings: list[Finding] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)
    fin_findings: list[Finding] = field(default_factory=list)

    @property
    def n_reproduced(self) -> int:
        return sum(f.reproduced is True for f in self.findings)

    @property
    def n_evaluated(self) -> int:
        return sum(f.reproduced is not None for f in self.findings)


def run_all(resolution: Resolution = FULL, *, options: ModelOptions | None = None,
            engine: str = "fast", progress: RunProgress | None = None,
            stages: tuple[str, ...] | None = None,
            animation: Callable[[], tuple[bytes, str]] | None = None,
            on_result: Callable[[str, StudyResult], None] | None = None) -> ReproduceRun:
    """Run every study (or only ``stages``, names of :data:`STAGES`) and check the findings.

    Parameters
    ----------
    resolution : Resolution
        Grid sizes (:data:`labriform.studies.FULL` or :data:`~labriform.studies.QUICK`).
    options : ModelOptions
        The model options of every study except the option comparison, which varies the
        stopper and flow around them.
    engine : {"fast", "reference"}
        Passed to :func:`labriform.evaluate`.
    progress : callable(stage, done, total), optional
        Called as designs finish.
    animation : callable() -> (gif bytes, caption), optional
        The fin study's animation (:func:`labriform.studies.fin.fin_animation`) where the
        caller draws it elsewhere (the CLI, in a child process while the studies run); else
        it is drawn in the fin stage.
    on_result : callable(key, StudyResult), optional
        Called with each study's result once its stage has ended (the result is final: the
        findings only read it), e.g. a :class:`ResultWriter`.
    """
    options = options or ModelOptions()
    stages = tuple(STAGES) if stages is None else tuple(stages)
    unknown = [s for s in stages if s not in STAGES]
    if unknown:
        raise ValueError(f"unknown stage(s) {', '.join(unknown)}; valid: {', '.join(STAGES)}")
    kw = dict(options=options, engine=engine)
    if engine == "fast" and "fin" in stages:
        # the segmented fin's kernels compile (~1 min once per install) in a child while the
        # paper's stages run; the fin stage then loads them from numba's cache
        from ..engine.fast import warm
        if not warm.is_compiled("chain") and not warm.compiling_elsewhere("chain"):
            warm.compile_in_background("chain")
    res: dict[str, StudyResult] = {}
    timings: dict[str, float] = {}
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    t_all = time.perf_counter()

    def prog(stage):
        if progress is None:
            return None
        return lambda i, n: progress(stage, i, n)

    def timed(stage, fn):
        if stage not in stages:
            return
        if progress is not None:
            progress(stage, 0, -1)
        t0 = time.perf_counter()
        before = set(res)
        fn()
        timings[stage] = time.perf_counter() - t0
        if on_result is not None:
            for key in [k for k in res if k not in before]:
                on_result(key, res[key])

    def s_fig08():
        res["fig08"] = fig08(resolution, progress=prog("fig08"), **kw)

    def s_joints():
        data = forward_by_joint(["JF1", "JF2", "JF3", "JF4", JF4_ALT], resolution.joint_freqs(),
                                progress=prog("joints"), **kw)
        for fn in (fig10, fig13, fig14, fig15, table2):
            r = fn(resolution, data=data, **kw)
            res[r.key] = r

    def s_fig09():
        res["fig09"] = fig09(resolution, progress=prog("fig09"), **kw)

    def s_turn():
        data = turn_sweep(resolution, progress=prog("turn"), **kw)
        for fn in (fig11, fig12):
            r = fn(resolution, data=data, **kw)
            res[r.key] = r

    def s_fig16():
        res["fig16"] = fig16(resolution, progress=prog("fig16"), **kw)

    def s_options():
        res["options"] = options_study(resolution, progress=prog("options"), **kw)

    skipped: dict[str, str] = {}

    def s_design():
        import importlib.util
        if importlib.util.find_spec("pymoo") is None:   # the optimiser is an optional extra
            skipped["design"] = ("needs pymoo (the optimiser): pip install "
                                 "'labriform[optimize]'")
            return
        res["design"] = design_study(resolution, progress=prog("design"), **kw)

    def s_fin():
        r_ = resolution
        n_f = len(r_.fin_freqs)
        sizes = [len(r_.fin_moduli) * n_f + n_f + 6 * n_f, len(r_.fin_tapers) * n_f,
                 12 * len(r_.option_freqs)]
        for fn, p in zip((flexibility_study, taper_study, readings_study),
                         stage_progress(prog("fin"), sizes)):
            r = fn(resolution, progress=p, **kw)
            res[r.key] = r
        gif, cap = animation() if animation is not None else fin_animation()
        res["fin_flex"].extra.update(animation_gif=gif, animation_caption=cap)

    for name, fn in (("fig08", s_fig08), ("joints", s_joints), ("fig09", s_fig09),
                     ("turn", s_turn), ("fig16", s_fig16), ("options", s_options),
                     ("design", s_design), ("fin", s_fin)):
        timed(name, fn)
    findings = evaluate_findings(res)
    option_findings = evaluate_option_findings(res)
    design_findings = evaluate_design_findings(res)
    fin_findings = evaluate_fin_findings(res) if "fin" in stages else []
    timings["total"] = time.perf_counter() - t_all
    ordered = {k: res[k] for k in FIGURE_ORDER if k in res}
    return ReproduceRun(ordered, findings, option_findings, resolution, options, engine,
                        timings, started=started, design_findings=design_findings,
                        skipped=skipped, fin_findings=fin_findings)


def write_table2(result: StudyResult, path: Path) -> None:
    """``table2.csv``: columns :data:`TABLE2_COLUMNS`, efficiency as a fraction, SI units."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(TABLE2_COLUMNS)
        for joint, f, eff, st, v in result.extra["rows"]:
            w.writerow([joint, f"{f:g}", _num(eff), _num(st), _num(v)])


def design_verdict(f: Finding) -> dict:
    """A design finding as a dict: its statement is the model's to hold, so the verdict reads
    holds / does not hold (not reproduced)."""
    d = f.as_dict()
    d["status"] = {True: "holds", False: "does not hold", None: "not evaluated"}[f.reproduced]
    return d


def _num(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else ("inf" if v > 0 else
                                                    "-inf" if v < 0 else "nan")


@dataclass(frozen=True)
class Outputs:
    """What :func:`write_outputs` wrote, for the report to link and embed.

    Attributes
    ----------
    folder : Path
        The output folder.
    files : dict
        Study key -> names of the files written for it (relative to ``folder``).
    pngs : dict
        Study key -> the bytes of its PNG figure (embedded by the report without re-rendering).
    """

    folder: Path
    files: dict[str, list[str]]
    pngs: dict[str, bytes]


class ResultWriter:
    """Writes studies' files into ``out`` (created if needed) one result at a time, as
    ``run_all(on_result=...)`` hands them over; :func:`write_outputs` with ``writer=`` then
    writes the rest. ``seconds``: the time spent writing so far."""

    def __init__(self, out: str | Path):
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.files: dict[str, list[str]] = {}
        self.pngs: dict[str, bytes] = {}
        self.seconds = 0.0

    def __call__(self, key: str, r: StudyResult) -> None:
        t0 = time.perf_counter()
        out = self.out
        written = []
        if r.figure is not None:
            paths, self.pngs[key] = save(r.figure, out / key)
            written += [Path(p).name for p in paths]
        write_netcdf(r.data, out / f"{key}.nc")
        written.append(f"{key}.nc")
        if key == "table2":
            write_table2(r, out / "table2.csv")
            written.append("table2.csv")
        if "animation_gif" in r.extra:
            (out / f"{key}_animation.gif").write_bytes(r.extra["animation_gif"])
            written.append(f"{key}_animation.gif")
        for reading, text in r.extra.get("knee_toml", {}).items():
            name = f"{key}_knee_{reading.partition('=')[2] or 'default'}.toml"
            (out / name).write_text(text, encoding="utf-8")
            written.append(name)
        self.files[key] = written
        self.seconds += time.perf_counter() - t0


def write_outputs(run: ReproduceRun, out: str | Path, *,
                  writer: ResultWriter | None = None) -> Outputs:
    """Write every figure (PNG, SVG), dataset (netCDF), ``table2.csv`` and ``findings.json`` to
    ``out`` (created if needed); with ``writer`` (a :class:`ResultWriter` on the same folder,
    which wrote some results already) only the results it has not written. The HTML report is
    the shell's: :func:`labriform.report.write_report` takes the returned :class:`Outputs`."""
    if writer is None:
        writer = ResultWriter(out)
    elif writer.out.resolve() != Path(out).resolve():
        raise ValueError(f"the writer writes into {writer.out}, not {out}")
    for key, r in run.results.items():
        if key not in writer.files:
            writer(key, r)
    out = writer.out
    files = {k: writer.files[k] for k in run.results}
    pngs = {k: writer.pngs[k] for k in run.results if k in writer.pngs}
    run.timings["write"] = writer.seconds
    (out / "findings.json").write_text(json.dumps({
        "labriform_version": run.version, "resolution": run.resolution.name,
        "engine": run.engine, "options": options_text(run.options),
        "findings": [f.as_dict() for f in run.findings],
        "option_findings": {k: [f.as_dict() for f in v] for k, v in run.option_findings.items()},
        "design_findings": [design_verdict(f) for f in run.design_findings],
        "fin_findings": [design_verdict(f) for f in run.fin_findings],
        "skipped": run.skipped, "timings_s": run.timings}, indent=2, ensure_ascii=False))
    return Outputs(out, files, pngs)
