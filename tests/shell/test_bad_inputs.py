"""Must show 2 of issue 9: a corpus of bad and odd inputs against the command line.

Every bad case must exit 2 with exactly one line on stderr that names the field, the value and
(where there is one) the valid range, with no traceback, and before any work starts (the model
entry points are replaced by a sentinel that fails the case if reached). Odd but valid inputs
(a BOM, CRLF, spaces, values at the bounds) must give the right result. ``test_coverage``
holds the corpus against the parsers: every flag of every command, every TOML key and every
CSV column must be touched by at least one case, so a new flag without a case fails.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields

import pytest

from labriform import designspace as dsp
from labriform.cli import build_parser, main
from labriform.io import OPTION_KEYS, UNCERTAINTY_KEYS, load_config
from labriform.measurements import COLUMNS, load_measurements
from labriform.params import Body, Fin, Fluid


class WorkStarted(Exception):
    """Raised by the sentinel model entry points: a bad input reached the computation."""


@pytest.fixture
def no_work(monkeypatch):
    def sentinel(*a, **k):
        raise WorkStarted("the computation started before the input was refused")
    import labriform.experiments
    import labriform.identify
    import labriform.studies
    import labriform.sweep
    for mod, name in ((labriform.sweep, "evaluate"), (labriform.sweep, "evaluate_points"),
                      (labriform.experiments, "run"), (labriform.studies, "run_all"),
                      (labriform.identify, "identify")):
        monkeypatch.setattr(mod, name, sentinel)


@dataclass(frozen=True)
class Case:
    id: str
    argv: tuple            # may hold {d} (the case folder) and {NAME} (a file of FILES)
    needles: tuple = ()    # each must appear in the one stderr line
    kind: str = "flag"     # flag | grid | toml | csv | store | path
    xfail: str = ""        # a known failure in a file this corpus' owner does not own
    real: bool = False     # run the real entry points (the check lives inside them)


#: files the cases use, by name: text or bytes
FILES: dict[str, str | bytes] = {"ok.toml": "[gait]\nfreq_hz = 1.5\n",
                                 "ok.csv": "experiment,joint,freq_hz,amplitude_deg,pr,quantity,"
                                           "value,std\nforward,JF1,1,25,1,speed_m_s,0.007,0.0004\n"}
CASES: list[Case] = []


def add(id, argv, *needles, kind="flag", xfail="", real=False):
    CASES.append(Case(id, tuple(argv), tuple(needles), kind, xfail, real))


def rng(name):
    return dsp.bound(name).range_text()


# ---------------------------------------------------------------- simulation flags
for cmd in ("swim", "turn", "anchored"):
    for flag, name in (("--freq", "freq"), ("--amplitude", "amplitude"), ("--pr", "pr")):
        b = dsp.bound(name)
        for v in ("nan", "inf", "-inf", "-0", "1e-300", "1e300", "abc", "", f"{b.lo / 2:g}",
                  f"{b.hi * 2:g}", "1,5", "0x10", "１"):
            if cmd != "swim" and v not in ("nan", "", f"{b.hi * 2:g}"):
                continue
            add(f"{cmd}{flag}={v!r}", [cmd, flag, v], flag, rng(name))
    add(f"{cmd}-joint-bad", [cmd, "--joint", "JF9"], "--joint JF9", "JF1, JF2, JF3, JF4, rigid")
    add(f"{cmd}-joint-empty", [cmd, "--joint", ""], "--joint ''", "rigid")
    add(f"{cmd}-engine-bad", [cmd, "--engine", "gpu"], "--engine", "'gpu'", "fast")
    add(f"{cmd}-json-value", [cmd, "--json=yes"], "--json", "yes")
    add(f"{cmd}-check-value", [cmd, "--check=yes"], "--check", "yes")
    add(f"{cmd}-plot-dir", [cmd, "--plot", "{d}"], "--plot", "folder")
    add(f"{cmd}-config-missing", [cmd, "--config", "{d}/none.toml"], "none.toml", "not found")
    add(f"{cmd}-option-noeq", [cmd, "--option", "flow"], "--option 'flow'", "KEY=VALUE")
add("swim-freq-twice", ["swim", "--freq", "1", "--freq", "2"], "--freq", "twice", "'1'", "'2'")
add("swim-abbrev", ["swim", "--fr", "2"], "--fr")
add("swim-unknown-flag", ["swim", "--bogus"], "--bogus")
add("swim-joint-lower", ["swim", "--joint", "jf1"], "--joint jf1", "JF1")
add("swim-joint-unicode", ["swim", "--joint", "ＪＦ１"], "--joint", "JF1")
for key, bad in (("stopper", "glue"), ("stopper", ""), ("aoa", "4d"), ("flow", "RELATIVE"),
                 ("body_moment", "half"), ("n_span", "3.7"), ("n_span", "0"), ("n_span", "257"),
                 ("n_span", "1e9"), ("n_chord", "-1"), ("n_chord", "x"),
                 ("servo_rate_limit_deg_s", "-5"), ("servo_rate_limit_deg_s", "0"),
                 ("servo_rate_limit_deg_s", "nan"), ("servo_rate_limit", "inf"),
                 ("servo_rate_limit", "1e300"), ("body_lift", "sideways"),
                 ("body_lift", "Crossflow")):
        b = dsp.BOUNDS.get(key)
        add(f"swim-option-{key}={bad!r}", ["swim", "--option", f"{key}={bad}"],
            f"--option {key}={bad}", b.range_text() if b else "valid choices are")
add("swim-option-unknown", ["swim", "--option", "colour=red"], "'colour'", "stopper")
add("swim-plot-suffix", ["swim", "--plot", "{d}/fig.txt"], "--plot", "'.txt'", "png")
add("swim-plot-nofolder", ["swim", "--plot", "{d}/no/fig.png"], "--plot", "does not exist",
    kind="path")
add("swim-plot-empty", ["swim", "--plot", ""], "--plot ''", kind="path")
add("swim-plot-unwritable", ["swim", "--plot", "/proc/fig.png"], "--plot", "not writable",
    kind="path")
add("swim-plot-parent-file", ["swim", "--plot", "{ok.toml}/fig.png"], "--plot", "not a folder",
    kind="path")

# ---------------------------------------------------------------- sweep flags and grids
for spec, needles in (
        ("freq=-1:2:5", ("freq = -1.0", rng("freq"))),
        ("freq=0:2:5", ("freq = 0.0", rng("freq"))),
        ("freq=1e-300,1", ("freq = 1e-300", rng("freq"))),
        ("freq=1e6,1", ("freq = 1000000.0", rng("freq"))),
        ("amplitude=0,10", ("amplitude = 0.0", rng("amplitude"))),
        ("amplitude=90", ("amplitude = 90.0", rng("amplitude"))),
        ("mass=-1,1", ("mass = -1.0", rng("mass"))),
        ("pr=0,1", ("pr = 0.0", rng("pr"))),
        ("K_S=-1e-4,1e-4", ("K_S = -0.0001", rng("K_S"))),
        ("K_D=2", ("K_D = 2.0", rng("K_D"))),
        ("C_D=nan", ("C_D=nan",)),
        ("rho=inf", ("rho=inf",)),
        ("max_feathering=0,1", ("max_feathering = 0.0", rng("max_feathering"))),
        ("S=0.5:2:3", ("S = 2.0", rng("S"))),
        ("freq=0.5:2:100000000", ("100000000", "at most")),
        ("freq=0.5:2:0", ("freq=0.5:2:0", "num")),
        ("freq=0.5:2:2.5", ("freq=0.5:2:2.5", "num")),
        ("freq=0.5:2", ("freq=0.5:2", "start:stop:num")),
        ("freq=1:1:3", ("repeat",)),
        ("freq=1,1", ("repeat",)),
        ("freq=1,,2", ("freq=1,,2",)),
        ("freq=", ("freq=",)),
        ("freq", ("'freq'", "name=")),
        ("colour=1,2", ("'colour'", "valid names")),
        ("K_S=-1e-5:1e-3:3:log", ("log",)),
        ("freq=1:2:3:cubic", ("cubic",)),
        ("=1,2", ("'=1,2'",))):
    add(f"grid-{spec!r}", ["sweep", "--grid", spec], spec.split("=")[0] or "=1,2", *needles,
        kind="grid")
add("grid-memory", ["sweep", "--grid", "freq=0.1:10:10000", "--grid", "K_S=1e-6:1e-2:10000"],
    "1e+08 designs", "GiB", "limit", kind="grid", real=True)
add("grid-missing", ["sweep"], "--grid")
add("grid-twice", ["sweep", "--grid", "freq=1,2", "--grid", "freq_hz=1,2"], "freq", "already")
add("sweep-experiment", ["sweep", "--grid", "freq=1,2", "--experiment", "fly"], "--experiment",
    "'fly'", "forward")
add("sweep-engine", ["sweep", "--grid", "freq=1,2", "--engine", "gpu"], "--engine", "'gpu'")
add("sweep-out-dir", ["sweep", "--grid", "freq=1,2", "--out", "{d}"], "--out", "folder",
    kind="path")
add("sweep-out-nofolder", ["sweep", "--grid", "freq=1,2", "--out", "{d}/no/map.nc"], "--out",
    "does not exist", kind="path")
add("sweep-out-empty", ["sweep", "--grid", "freq=1,2", "--out", ""], "--out ''", kind="path")
add("sweep-store-file", ["sweep", "--grid", "freq=1,2", "--store", "{ok.toml}"], "--store",
    "is a file", kind="store")
add("sweep-store-unwritable", ["sweep", "--grid", "freq=1,2", "--store", "/proc/map.zarr"],
    "--store", "not writable", kind="store")
add("sweep-store-under-file", ["sweep", "--grid", "freq=1,2", "--store", "{ok.toml}/map.zarr"],
    "--store", "is a file", kind="store")
add("sweep-chunk-size-0", ["sweep", "--grid", "freq=1,2", "--store", "{d}/s.zarr",
                           "--chunk-size", "0"], "--chunk-size", "0", kind="store")
add("sweep-chunk-size-text", ["sweep", "--grid", "freq=1,2", "--chunk-size", "many"],
    "--chunk-size", "'many'")
add("sweep-scheduler-no-store", ["sweep", "--grid", "freq=1,2", "--scheduler", "tcp://x:1"],
    "--scheduler", "--store")
add("sweep-progress-value", ["sweep", "--grid", "freq=1,2", "--progress=1"], "--progress")
add("sweep-json-value", ["sweep", "--grid", "freq=1,2", "--json=1"], "--json")
add("sweep-freq-flag", ["sweep", "--grid", "K_S=1e-4,2e-4", "--freq", "-1"], "--freq -1",
    rng("freq"))
add("sweep-amplitude-flag", ["sweep", "--grid", "K_S=1e-4,2e-4", "--amplitude", "100"],
    "--amplitude 100", rng("amplitude"))
add("sweep-pr-flag", ["sweep", "--grid", "K_S=1e-4,2e-4", "--pr", "0"], "--pr 0", rng("pr"))
add("sweep-joint-flag", ["sweep", "--grid", "K_S=1e-4,2e-4", "--joint", "JF0"], "--joint JF0")
add("sweep-option-flag", ["sweep", "--grid", "K_S=1e-4,2e-4", "--option", "aoa=2d"],
    "aoa=2d", "valid choices")
add("sweep-config-flag", ["sweep", "--grid", "K_S=1e-4,2e-4", "--config", "{d}"], "config file",
    "not a regular file")

# ---------------------------------------------------------------- optimize (issue 12)
OPT = ["optimize", "--var", "K_S=1e-6:1e-3:log", "--objective", "max:speed_m_s"]
for id, argv, needles in (
        ("unknown-var", ["--var", "K_Z=1:2"], ("'K_Z'", "valid names")),
        ("var-lo-hi", ["--var", "freq=3:1"], ("freq=3:1", "below")),
        ("var-equal", ["--var", "freq=1:1"], ("freq=1:1", "below")),
        ("var-log-zero", ["--var", "K_D=0:1e-3:log"], ("K_D=0:1e-3:log", "LO > 0")),
        ("var-out-of-bounds", ["--var", "freq=0.01:3"], ("freq", rng("freq"))),
        ("var-nan", ["--var", "freq=nan:3"], ("'nan'", "finite")),
        ("var-form", ["--var", "freq"], ("--var 'freq'", "NAME=LO:HI")),
        ("var-text", ["--var", "freq=a:b"], ("'a'", "not a number")),
        ("var-count", ["--var", "n_span=1:8"], ("n_span",)),
        ("var-twice", ["--var", "K_S=1e-5:1e-4"], ("K_S", "twice")),
        ("var-material", ["--var", "material=FLX980,steel"], ("'steel'", "FLX980")),
        ("var-depth-and-ks", ["--var", "depth_mm=0.2:2"], ("K_S", "depth_mm", "one of them")),
        ("var-depth-bounds", ["--var", "depth_mm=0:2"], ("depth_mm", "mm")),
        ("unknown-metric", ["--objective", "max:speed"], ("'speed'", "speed_m_s")),
        ("objective-form", ["--objective", "speed_m_s"], ("'speed_m_s'", "max:METRIC")),
        ("objective-quantile", ["--objective", "max:efficiency@q0"], ("q0", "[1, 99]")),
        ("objective-needs-draws", ["--objective", "max:efficiency@q05"],
         ("@q05", "--uncertainty")),
        ("objective-twice", ["--objective", "max:speed_m_s"], ("speed_m_s", "twice")),
        ("constraint-form", ["--constraint", "max_feathering_deg=45"],
         ("max_feathering_deg=45", "METRIC<=VALUE")),
        ("constraint-metric", ["--constraint", "feathering<=45"], ("'feathering'",)),
        ("constraint-value", ["--constraint", "max_feathering_deg<=lots"], ("'lots'",)),
        ("constraint-inf", ["--constraint", "max_feathering_deg<=inf"], ("'inf'", "finite")),
        ("budget-zero", ["--budget", "0"], ("--budget", "[1,")),
        ("budget-huge", ["--budget", "100000000000"], ("--budget", "10000000")),
        ("budget-text", ["--budget", "many"], ("--budget", "'many'")),
        ("pop-size-one", ["--pop-size", "1"], ("--pop-size", "[2,")),
        ("seed-negative", ["--seed", "-1"], ("--seed", "[0,")),
        ("samples-zero", ["--samples", "0"], ("--samples", "[2,")),
        ("experiment", ["--experiment", "fly"], ("--experiment", "'fly'")),
        ("across-form", ["--across", "stopper"], ("--across 'stopper'", "OPTION=v1,v2")),
        ("across-option", ["--across", "colour=red,blue"], ("'colour'", "stopper")),
        ("across-value", ["--across", "stopper=reset,soft"], ("soft", "contact")),
        ("across-twice", ["--across", "stopper=reset,reset"], ("twice",)),
        ("reference-form", ["--reference", "speed_m_s"], ("--reference 'speed_m_s'",)),
        ("reference-missing", ["--reference", "efficiency=0"], ("--reference", "speed_m_s")),
        ("pick-rule", ["--pick", "best"], ("--pick 'best'", "knee")),
        ("pick-out-dir", ["--pick-out", "{d}"], ("--pick-out", "folder")),
        ("out-nofolder", ["--out", "{d}/no/front.nc"], ("--out", "does not exist")),
        ("plot-suffix", ["--plot", "{d}/front.txt"], ("--plot", "'.txt'")),
        ("uncertainty-missing", ["--uncertainty", "{d}/none.toml"], ("none.toml", "not found")),
        ("uncertainty-no-section", ["--uncertainty", "{ok.toml}"], ("[uncertainty]",)),
        ("progress-value", ["--progress=1"], ("--progress",)),
        ("json-value", ["--json=1"], ("--json",)),
        ("freq-flag", ["--freq", "-1"], ("--freq -1", rng("freq"))),
        ("amplitude-flag", ["--amplitude", "100"], ("--amplitude 100",)),
        ("pr-flag", ["--pr", "0"], ("--pr 0",)),
        ("joint-flag", ["--joint", "JF0"], ("--joint JF0",)),
        ("joint-rigid-flexure", ["--joint", "rigid", "--var", "kappa=0.1:1"],
         ("kappa", "feathering joint")),
        ("option-flag", ["--option", "aoa=2d"], ("aoa",)),
        ("config-flag", ["--config", "{d}"], ("config file",))):
    add(f"optimize-{id}", OPT + list(argv), *needles)
add("optimize-var-missing", ["optimize", "--objective", "max:speed_m_s"], "--var")
add("optimize-objective-missing", ["optimize", "--var", "freq=1:2"], "--objective")

# ---------------------------------------------------------------- sensitivity (issue 12)
SEN = ["sensitivity", "--var", "freq=0.5:3", "--metric", "speed_m_s"]
for id, argv, needles in (
        ("unknown-var", ["--var", "K_Z=1:2"], ("'K_Z'",)),
        ("var-lo-hi", ["--var", "K_S=1e-3:1e-6"], ("below",)),
        ("var-twice", ["--var", "freq=1:2"], ("freq", "twice")),
        ("metric", ["--metric", "speed"], ("'speed'",)),
        ("metric-of-other-experiment", ["--experiment", "turn"], ("speed_m_s",)),
        ("samples-not-power", ["--samples", "1000"], ("--samples", "power of 2")),
        ("samples-text", ["--samples", "lots"], ("--samples",)),
        ("seed-negative", ["--seed", "-1"], ("--seed",)),
        ("second-order-value", ["--second-order=1"], ("--second-order",)),
        ("confidence", ["--confidence", "1.5"], ("--confidence",)),
        ("max-failed", ["--max-failed", "2"], ("--max-failed",)),
        ("experiment", ["--experiment", "fly"], ("--experiment", "'fly'")),
        ("plot-suffix", ["--plot", "{d}/s.txt"], ("--plot", "'.txt'")),
        ("out-nofolder", ["--out", "{d}/no/s.nc"], ("--out", "does not exist")),
        ("progress-value", ["--progress=1"], ("--progress",)),
        ("json-value", ["--json=1"], ("--json",)),
        ("freq-flag", ["--freq", "-1"], ("--freq -1",)),
        ("amplitude-flag", ["--amplitude", "100"], ("--amplitude 100",)),
        ("pr-flag", ["--pr", "0"], ("--pr 0",)),
        ("joint-flag", ["--joint", "JF0"], ("--joint JF0",)),
        ("option-flag", ["--option", "aoa=2d"], ("aoa",)),
        ("config-flag", ["--config", "{d}"], ("config file",))):
    add(f"sensitivity-{id}", SEN + list(argv), *needles)
add("sensitivity-var-missing", ["sensitivity", "--metric", "speed_m_s"], "--var")
add("sensitivity-metric-missing", ["sensitivity", "--var", "freq=1:2"], "--metric")

# ---------------------------------------------------------------- control (issue 11)
for id, argv, needles in (
        ("task", ["--task", "fly"], ("--task", "'fly'", "waypoint")),
        ("controller", ["--controller", "lqr"], ("--controller", "'lqr'", "pd")),
        ("seed-negative", ["--seed", "-1"], ("--seed -1", ">= 0")),
        ("seed-text", ["--seed", "abc"], ("--seed", "'abc'")),
        ("seed-float", ["--seed", "1e99"], ("--seed", "'1e99'")),
        ("plot-suffix", ["--plot", "{d}/track.txt"], ("--plot", "'.txt'")),
        ("plot-nofolder", ["--plot", "{d}/no/track.png"], ("--plot", "does not exist")),
        ("json-value", ["--json=1"], ("--json",))):
    add(f"control-{id}", ["control"] + list(argv), *needles)

# ---------------------------------------------------------------- reproduce
add("reproduce-out-missing", ["reproduce"], "--out")
add("reproduce-out-file", ["reproduce", "--quick", "--out", "{ok.toml}"], "--out", "is a file",
    kind="path")
add("reproduce-out-empty", ["reproduce", "--out", ""], "--out ''", kind="path")
add("reproduce-option", ["reproduce", "--out", "{d}/r", "--option", "stopper=glue"],
    "stopper=glue", "valid choices")
add("reproduce-option-noeq", ["reproduce", "--out", "{d}/r", "--option", "x"], "'x'",
    "KEY=VALUE")
add("reproduce-engine", ["reproduce", "--out", "{d}/r", "--engine", "gpu"], "--engine", "'gpu'")
add("reproduce-quick-value", ["reproduce", "--out", "{d}/r", "--quick=1"], "--quick")
add("reproduce-quiet-value", ["reproduce", "--out", "{d}/r", "--quiet=yes"], "--quiet")

# ---------------------------------------------------------------- design
for flag in ("--depth-mm", "--width-mm", "--thickness-mm"):
    for v in ("0", "-1", "nan", "1e-300", "1e300", "abc", ""):
        add(f"design{flag}={v!r}", ["design", flag, v], flag, "[0.05, 50] mm")
add("design-material", ["design", "--material", "steel"], "steel", "FLX980")
add("design-joint", ["design", "--joint", "JF1"], "--joint")
add("design-joint-empty", ["design", "--joint", ""], "--joint")
add("design-engine", ["design", "--engine", "gpu"], "--engine", "'gpu'")
add("design-no-swim-value", ["design", "--no-swim=1"], "--no-swim")
add("design-freq", ["design", "--freq", "25"], "--freq 25", rng("freq"))
add("design-amplitude", ["design", "--amplitude", "-3"], "--amplitude -3", rng("amplitude"))
add("design-pr", ["design", "--pr", "11"], "--pr 11", rng("pr"))
add("design-option", ["design", "--option", "flow=water"], "flow=water", "valid choices")
add("design-config", ["design", "--config", "{d}/none.toml"], "none.toml", "not found")
add("design-json-value", ["design", "--json=no"], "--json")

# ---------------------------------------------------------------- identify flags
ID = ["identify", "{ok.csv}", "--fit", "K_S"]
add("identify-data-missing", ["identify", "{d}/none.csv", "--fit", "K_S"], "none.csv",
    "not found")
add("identify-data-dir", ["identify", "{d}", "--fit", "K_S"], "not a regular file")
add("identify-fit-missing", ["identify", "{ok.csv}"], "--fit")
add("identify-fit-unknown", ["identify", "{ok.csv}", "--fit", "K_Q"], "'K_Q'", "valid names")
add("identify-fit-gait", ["identify", "{ok.csv}", "--fit", "freq"], "'freq'", "gait")
add("identify-fit-empty", ["identify", "{ok.csv}", "--fit", ","], "no parameters")
add("identify-fit-twice", ["identify", "{ok.csv}", "--fit", "K_S,K_S"], "'K_S'", "twice")
add("identify-select-col", ID + ["--select", "colour=red"], "colour=red", "experiment")
add("identify-select-num", ID + ["--select", "freq_hz=fast"], "freq_hz=fast", "numbers")
add("identify-select-none", ID + ["--select", "pr=7"], "pr=7", "no rows")
add("identify-start-neg", ID + ["--start", "K_S=-1"], "K_S=-1", rng("K_S"))
add("identify-start-nan", ID + ["--start", "K_S=nan"], "K_S=nan", rng("K_S"))
add("identify-start-big", ID + ["--start", "K_S=1e300"], "K_S=1e300", rng("K_S"))
add("identify-start-noeq", ID + ["--start", "K_S"], "'K_S'", "NAME=VALUE")
add("identify-start-unknown", ID + ["--start", "K_Q=1"], "K_Q", "valid names")
add("identify-bounds-order", ID + ["--bounds", "K_S=1e-3:1e-5"], "K_S=1e-3:1e-5", "LO < HI")
add("identify-bounds-zero", ID + ["--bounds", "K_S=0:1e-3"], "K_S=0:1e-3", "positive")
add("identify-bounds-form", ID + ["--bounds", "K_S=1e-3"], "K_S=1e-3", "LO:HI")
add("identify-bounds-big", ID + ["--bounds", "K_S=1e-5:1e9"], "K_S=1e-5:1e9", rng("K_S"))
add("identify-bootstrap-neg", ID + ["--bootstrap", "-1"], "--bootstrap -1", "[0, 10000]")
add("identify-bootstrap-big", ID + ["--bootstrap", "1000000000"], "--bootstrap", "[0, 10000]")
add("identify-bootstrap-text", ID + ["--bootstrap", "many"], "--bootstrap", "'many'")
add("identify-seed-neg", ID + ["--seed", "-1"], "--seed -1", "[0, 4294967295]")
add("identify-seed-float", ID + ["--seed", "1.5"], "--seed", "'1.5'")
add("identify-engine", ID + ["--engine", "gpu"], "--engine", "'gpu'")
add("identify-out-dir", ID + ["--out", "{d}"], "--out", "folder", kind="path")
add("identify-out-nofolder", ID + ["--out", "{d}/no/fit.toml"], "--out", "does not exist",
    kind="path")
add("identify-plot-suffix", ID + ["--plot", "{d}/fit.toml"], "--plot", "'.toml'", kind="path")
add("identify-joint-absent", ID + ["--joint", "JF3"], "JF3", "JF1")
add("identify-option", ID + ["--option", "n_chord=0"], "n_chord=0", rng("n_chord"))
add("identify-config", ID + ["--config", "{d}/none.toml"], "none.toml", "not found")
add("identify-json-value", ID + ["--json=1"], "--json")
add("identify-gait-flag", ID + ["--freq", "1"], "--freq")

# ---------------------------------------------------------------- TOML files
#: Fluid's current_x, current_y are one TOML key, [fluid] current = [U_x, U_y] (cases below)
#: Fin's planform and chord_table are a choice and a table (cases below), not numbers
TOML_KEYS = {"body": [f.name for f in fields(Body)],
             "fin": [f.name for f in fields(Fin) if f.name not in ("planform", "chord_table")],
             "fluid": [f.name for f in fields(Fluid) if not f.name.startswith("current_")],
             "joint": ["K_S", "K_D"], "gait": ["freq_hz", "amplitude_deg", "pr"]}


def toml_case(id, text, *needles, cmd="swim"):
    name = f"{id}.toml"
    FILES[name] = text
    add(f"toml-{id}", [cmd, "--config", "{" + name + "}"], name, *needles, kind="toml")


for section, keys in TOML_KEYS.items():
    for key in keys:
        b = dsp.bound(key)
        low = "-1.0" if b.lo <= 0 else f"{b.lo / 10:g}"
        toml_case(f"{section}-{key}-low", f"[{section}]\n{key} = {low}\n", f"{key} = {low}",
                  f"[{section}]", b.range_text())
        toml_case(f"{section}-{key}-text", f'[{section}]\n{key} = "1"\n', f"{key} = '1'",
                  b.range_text())
    toml_case(f"{section}-unknown", f"[{section}]\nbogus = 1\n", "'bogus'", f"[{section}]",
              "valid keys")
for value, shown in (("nan", "nan"), ("inf", "inf"), ("-inf", "-inf"), ("-0.0", "-0.0"),
                     ("true", "true"), ("[1.0]", "an array"), ("{ a = 1 }", "a table"),
                     ("1e400", "inf"), ("30", "30")):
    toml_case(f"gait-freq-{value}", f"[gait]\nfreq_hz = {value}\n", f"freq_hz = {shown}",
              rng("freq"))
# the ambient current (DESIGN §7 item 5): an array of two numbers, each in the bounds' range
for id, value, shown in (("big", "[2.0, 0.0]", "[2.0, 0.0]"), ("neg", "[0.0, -1.5]", "[0.0, -1.5]"),
                         ("nan", "[nan, 0.0]", "[nan, 0.0]"), ("inf", "[0.0, inf]", "[0.0, inf]"),
                         ("short", "[0.1]", "[0.1]"), ("long", "[0.1, 0.2, 0.3]", "[0.1, 0.2, 0.3]"),
                         ("empty", "[]", "[]"), ("scalar", "0.1", "0.1"),
                         ("text", '"0.1, 0"', "current = '0.1, 0'"),
                         ("text-item", '["0.1", 0.0]', "['0.1', 0.0]"),
                         ("bool", "[true, 0.0]", "[true, 0.0]"), ("table", "{ x = 0.1 }", "a table"),
                         ("nested", "[[0.1], [0.0]]", "an array")):
    toml_case(f"fluid-current-{id}", f"[fluid]\ncurrent = {value}\n", shown, "current",
              "[fluid]", "two numbers", rng("current"))
toml_case("fluid-current-xkey", "[fluid]\ncurrent_x = 0.1\n", "'current_x'", "[fluid]",
          "current, rho")
toml_case("joint-maxfeather", "[joint]\nmax_feathering_deg = 500\n",
          "max_feathering_deg = 500 in [joint] is invalid: must be a number in (0, 90] deg")
toml_case("joint-maxfeather-zero", "[joint]\nmax_feathering_deg = 0\n", "max_feathering_deg = 0",
          "(0, 90] deg")
toml_case("joint-preset-bad", '[joint]\npreset = "JF7"\n', "preset = 'JF7'", "JF1")
toml_case("joint-preset-number", "[joint]\npreset = 1\n", "preset = 1", "string")
toml_case("joint-top-bad", 'joint = "JF0"\n', "joint = 'JF0'", "JF1")
toml_case("joint-top-number", "joint = 3\n", "joint = 3", "preset name")
toml_case("joint-type-bad", '[joint]\ntype = "springy"\n', "type = 'springy'", "rigid")
toml_case("joint-type-number", "[joint]\ntype = 1\n", "type = 1", "string")
toml_case("joint-rigid-ks", '[joint]\ntype = "rigid"\nK_S = 1e-4\n', "rigid", "K_S")
toml_case("joint-name-number", "[joint]\nname = 5\n", "name = 5", "string")
toml_case("joint-name-empty", '[joint]\nname = ""\n', "name = ''", "string")
toml_case("joint-unknown-stiffness", "[joint]\nstiffness = 1\n", "'stiffness'", "valid keys")
for key in OPTION_KEYS:
    b = dsp.BOUNDS.get(key)
    if b is None:  # a choice
        toml_case(f"options-{key}-bad", f'[options]\n{key} = "bogus"\n', f"{key} = 'bogus'",
                  "valid choices")
        toml_case(f"options-{key}-bool", f"[options]\n{key} = true\n", f"{key} = true",
                  "valid choices")
    else:
        toml_case(f"options-{key}-bool", f"[options]\n{key} = true\n", f"{key} = true",
                  b.range_text())
        toml_case(f"options-{key}-neg", f"[options]\n{key} = -3\n", f"{key} = -3",
                  b.range_text())
toml_case("options-n_span-float", "[options]\nn_span = 3.7\n", "n_span = 3.7", rng("n_span"))
toml_case("options-n_span-whole-float", "[options]\nn_span = 3.0\n", "n_span = 3.0",
          rng("n_span"))
toml_case("options-n_span-text", '[options]\nn_span = "8"\n', "n_span = '8'", rng("n_span"))
toml_case("options-unknown", "[options]\ncolour = 1\n", "'colour'", "stopper")
# your own fin (issue 10, must show 6): planforms, chord tables, the flexible fin, strip
TAB = '[fin]\nplanform = "table"\nchord_table = '
toml_case("fin-planform-bad", '[fin]\nplanform = "wing"\n', "planform = 'wing'", "[fin]",
          "rectangle, trapezoid, ellipse, table")
toml_case("fin-planform-number", "[fin]\nplanform = 3\n", "planform = 3", "valid choices")
toml_case("fin-table-decreasing", TAB + "[[0.0, 0.02], [0.02, 0.01], [0.01, 0.01], "
          "[0.035, 0.01]]\n", "s = 0.01 (point 3)", "strictly increasing", "[fin]")
toml_case("fin-table-short-span", TAB + "[[0.0, 0.02], [0.03, 0.01]]\n", "[0.0, 0.03]",
          "[0, 0.035] m")
toml_case("fin-table-late-start", TAB + "[[0.005, 0.02], [0.035, 0.01]]\n", "[0.005, 0.035]",
          "[0, 0.035] m")
toml_case("fin-table-negative-chord", TAB + "[[0.0, 0.02], [0.035, -0.01]]\n",
          "c = -0.01 (point 2)", rng("C_tip"))
toml_case("fin-table-one-point", TAB + "[[0.0, 0.02]]\n", "chord_table", "2 to 1000")
toml_case("fin-table-text-item", TAB + '[[0.0, "0.02"], [0.035, 0.01]]\n', "point 1",
          "pair of numbers")
toml_case("fin-table-not-array", TAB + "0.02\n", "chord_table = 0.02", "[s, c] pairs")
toml_case("fin-table-nan", TAB + "[[0.0, nan], [0.035, 0.01]]\n", "c = nan (point 1)",
          rng("C_tip"))
toml_case("fin-table-without-table", '[fin]\nplanform = "table"\n', "planform = 'table'",
          "needs chord_table")
toml_case("fin-table-on-rectangle", "[fin]\nchord_table = [[0.0, 0.02], [0.035, 0.01]]\n",
          "chord_table", "planform 'table' only")
toml_case("fin-ctip-on-rectangle", "[fin]\nC_tip = 0.01\n", "C_tip", "'rectangle'",
          "planform 'trapezoid' only")
toml_case("fin-ctip-negative", '[fin]\nplanform = "trapezoid"\nC_tip = -0.005\n',
          "C_tip = -0.005", rng("C_tip"))
toml_case("fin-ef-zero", "[fin]\nE_f = 0.0\n", "E_f = 0.0", rng("E_f"))
toml_case("fin-ef-negative", "[fin]\nE_f = -2e9\n", "E_f = -2000000000.0", rng("E_f"))
toml_case("fin-segments-huge", "[options]\nfin_segments = 1000000\n", "fin_segments = 1000000",
          rng("fin_segments"))
toml_case("fin-segments-float", "[options]\nfin_segments = 4.5\n", "fin_segments = 4.5",
          rng("fin_segments"))
toml_case("fin-strip-light", '[fin]\nm_p = 0.005\n[options]\nfin_added_mass = "strip"\n',
          "m_p = 0.005 kg", "fin_added_mass=strip", "must be >", "m_a")
toml_case("fin-strip-inertia", '[fin]\nI_p = 1e-6\n[options]\nfin_added_mass = "strip"\n',
          "I_p = 1e-06 kg m^2", "fin_added_mass=strip", "I_a")
toml_case("fin-paper-inertia-segments",
          '[options]\nfin_inertia = "paper"\nfin_segments = 4\n', "fin_inertia = 'paper'",
          "fin_segments = 4", "auto, full")
for v in ("-1", "1000000", "2.5", "x"):
    add(f"swim-option-fin_segments={v}", ["swim", "--option", f"fin_segments={v}"],
        f"fin_segments={v}", rng("fin_segments"))
add("swim-option-fin_added_mass-bad", ["swim", "--option", "fin_added_mass=lumped"],
    "fin_added_mass=lumped", "none, strip")
add("swim-option-fin_inertia-bad", ["swim", "--option", "fin_inertia=rigid"],
    "fin_inertia=rigid", "auto, paper, full")
add("swim-option-strip-light", ["swim", "--config", "{light-fin.toml}", "--option",
                                "fin_added_mass=strip"], "m_p = 0.005 kg", "m_a")
FILES["light-fin.toml"] = "[fin]\nm_p = 0.005\n"
# [uncertainty] (identify --out writes it): types, shape, symmetry, PSD, names, keys, log values
UNC = {"names": '["C_D", "C_L"]', "log": "[true, false]", "values": "[0.5, 4.2]",
       "covariance": "[[0.01, 0.002], [0.002, 0.3]]"}


def unc_text(**kw):
    return "[uncertainty]\n" + "".join(f"{k} = {v}\n" for k, v in {**UNC, **kw}.items()
                                       if v is not None)


for id, kw, needles in (
        ("covariance-ragged", {"covariance": "[[0.01, 0.002], [0.002]]"}, ("2 x 2", "2 rows")),
        ("covariance-size", {"covariance": "[[0.01]]"}, ("2 x 2", "1 rows of 1 numbers")),
        ("covariance-3x3", {"covariance": "[[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]"},
         ("2 x 2", "3 rows of 3")),
        ("covariance-flat", {"covariance": "[0.01, 0.3]"}, ("arrays of numbers",)),
        ("covariance-text", {"covariance": '[["a", 0.0], [0.0, 0.3]]'}, ("arrays of numbers",)),
        ("covariance-bool", {"covariance": "[[true, 0.0], [0.0, 0.3]]"}, ("arrays of numbers",)),
        ("covariance-number", {"covariance": "0.01"}, ("covariance = 0.01", "arrays")),
        ("covariance-asym", {"covariance": "[[0.01, 0.002], [0.003, 0.3]]"},
         ("symmetric", "covariance[0][1] = 0.002", "covariance[1][0] = 0.003")),
        ("covariance-not-psd", {"covariance": "[[0.01, 0.1], [0.1, 0.3]]"},
         ("positive semi-definite", "smallest eigenvalue")),
        ("covariance-neg-var", {"covariance": "[[-0.01, 0.0], [0.0, 0.3]]"}, ("negative",)),
        ("covariance-nan", {"covariance": "[[nan, 0.0], [0.0, 0.3]]"}, ("finite",)),
        ("names-unknown", {"names": '["C_D", "C_Q"]'}, ("'C_Q'", "valid names")),
        ("names-twice", {"names": '["C_D", "C_D"]'}, ("'C_D'", "twice")),
        ("names-number", {"names": "[1, 2]"}, ("names = an array", "strings")),
        ("names-empty", {"names": "[]", "log": "[]", "values": "[]", "covariance": "[]"},
         ("at least one",)),
        ("log-number", {"log": "[1, 0]"}, ("log = an array", "booleans")),
        ("log-short", {"log": "[true]"}, ("one boolean per name",)),
        ("values-neg-log", {"values": "[-0.5, 4.2]"}, ("C_D = -0.5", "> 0", "log space")),
        ("values-zero-log", {"values": "[0, 4.2]"}, ("C_D = 0.0", "> 0")),
        ("values-text", {"values": '["0.5", 4.2]'}, ("numbers",)),
        ("values-short", {"values": "[0.5]"}, ("one number per name",)),
        ("values-inf", {"values": "[0.5, inf]"}, ("finite",)),
        ("missing-covariance", {"covariance": None}, ("has no covariance", "needs all of"))):
    key = id.split("-")[0]
    shown = () if key == "missing" else (f"{key} = ",)
    toml_case(f"uncertainty-{id}", unc_text(**kw), *shown, "[uncertainty]", *needles)
toml_case("uncertainty-unknown", unc_text() + "std = [0.1, 0.5]\n", "'std'", "[uncertainty]",
          "valid keys", "names, log, values, covariance")
toml_case("uncertainty-value", "uncertainty = 3\n", "uncertainty = 3", "[uncertainty] table")
toml_case("uncertainty-other-command", unc_text(covariance="[[0.01, 0.1], [0.1, 0.3]]"),
          "positive semi-definite", cmd="design")
toml_case("section-unknown", "[wing]\nspan = 1\n", "'wing'", "valid")
toml_case("section-value", "body = 3\n", "body = 3", "[body] table")
toml_case("options-value", "options = 3\n", "options = 3", "[options] table")
toml_case("syntax", "[gait\nfreq_hz = 1\n", "not valid TOML")
toml_case("duplicate-key", "[gait]\nfreq_hz = 1\nfreq_hz = 2\n", "not valid TOML")
toml_case("nested-deep", "a = " + "[" * 5000 + "]" * 5000 + "\n", "TOML")
FILES["latin1.toml"] = "[joint]\nname = \"caf\xe9\"\n".encode("latin-1")
add("toml-latin1", ["swim", "--config", "{latin1.toml}"], "latin1.toml", "not UTF-8",
    kind="toml")
FILES["binary.toml"] = bytes(range(256)) * 4
add("toml-binary", ["swim", "--config", "{binary.toml}"], "binary.toml", kind="toml")
FILES["nul.toml"] = b"[gait]\x00\nfreq_hz = 1\n"
add("toml-nul", ["swim", "--config", "{nul.toml}"], "nul.toml", kind="toml")
add("toml-devnull-dir", ["swim", "--config", "/dev/zero"], "/dev/zero", "not a regular file",
    kind="toml")
FILES["big.toml"] = "# " + "x" * (2 << 20) + "\n"
add("toml-huge", ["swim", "--config", "{big.toml}"], "big.toml", "MiB", kind="toml")

# ---------------------------------------------------------------- CSV files (identify)
HEADER = ",".join(COLUMNS)


def csv_case(id, text, *needles, fit="K_S"):
    name = f"{id}.csv"
    FILES[name] = text
    add(f"csv-{id}", ["identify", "{" + name + "}", "--fit", fit], name, *needles, kind="csv")


ROW = dict(experiment="forward", joint="JF1", freq_hz="1", amplitude_deg="25", pr="1",
           quantity="speed_m_s", value="0.007", std="0.0004")


def row(**kw):
    return ",".join({**ROW, **kw}[c] for c in COLUMNS)


for col, bads in (("experiment", ("flying", "")), ("joint", ("",)),
                  ("freq_hz", ("-1", "0", "nan", "x", "")), ("amplitude_deg", ("90", "0", "inf")),
                  ("pr", ("0", "-2", "")), ("quantity", ("speed", "turning_radius_m")),
                  ("value", ("", "nan", "1e999", "abc")), ("std", ("-1", "0", "inf"))):
    for bad in bads:
        csv_case(f"{col}-{bad or 'empty'}", f"{HEADER}\n{row(**{col: bad})}\n", f"'{col}'")
csv_case("missing-column", "experiment,joint,freq_hz,amplitude_deg,pr,quantity\nforward,JF1,1,25,"
         "1,speed_m_s\n", "missing column 'value'")
csv_case("unknown-column", f"{HEADER},colour\n{row()},red\n", "'colour'", "valid columns")
csv_case("misspelt-std", HEADER.replace("std", "sd") + f"\n{row()}\n", "'sd'")
csv_case("duplicate-column", f"{HEADER},value\n{row()},1\n", "'value'", "twice")
csv_case("short-row", f"{HEADER}\nforward,JF1,1\n", "3 fields", "expected 8")
csv_case("empty", "", "no header")
csv_case("header-only", f"{HEADER}\n", "no measurements")
csv_case("many-columns", ",".join(f"c{i}" for i in range(10**6)) + "\n", "unknown column",
         "more")
csv_case("huge-field", f"{HEADER}\n" + '"' + "x" * 200_000 + '"' + ",JF1,1,25,1,speed_m_s,1,\n",
         "CSV")
FILES["nul.csv"] = f"{HEADER}\n{row()}\x00\n"
add("csv-nul", ["identify", "{nul.csv}", "--fit", "K_S"], "nul.csv", kind="csv")
FILES["latin1.csv"] = f"{HEADER}\n{row(joint='caf' + chr(233))}\n".encode("latin-1")
add("csv-latin1", ["identify", "{latin1.csv}", "--fit", "K_S"], "latin1.csv", "not UTF-8",
    kind="csv")


# ---------------------------------------------------------------- running the cases
@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad_inputs")
    for name, content in FILES.items():
        p = d / name
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8", newline="")
    return d


def expand(argv, d):
    out = []
    for a in argv:
        a = a.replace("{d}", str(d))
        for name in FILES:
            a = a.replace("{" + name + "}", str(d / name))
        out.append(a)
    return out


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id, marks=[pytest.mark.xfail(
    reason=c.xfail, strict=False)] if c.xfail else []) for c in CASES])
def test_bad_input(case, folder, capsys, request):
    if not case.real:
        request.getfixturevalue("no_work")
    rc = main(expand(case.argv, folder))
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert rc == 2, (rc, cap.err)
    assert len(lines) == 1, cap.err
    assert "Traceback" not in cap.err
    for n in case.needles:
        assert expand([n], folder)[0] in lines[0], (n, lines[0])


# ---------------------------------------------------------------- odd but valid inputs
def swim_json(capsys, *argv):
    assert main(["swim", "--engine", "fast", "--json", *argv]) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("argv", [["--freq", "0.05"], ["--freq", "20"], ["--amplitude", "0.5"],
                                  ["--amplitude", "85"], ["--pr", "0.1"], ["--pr", "10"],
                                  ["--freq", " 2 "], ["--freq", "+2"], ["--freq", "2e0"]])
def test_values_at_the_bounds_and_spaced_run(argv, capsys):
    out = swim_json(capsys, *argv)
    assert out["status"] in dsp.STATUS_CODES
    assert all(v is None or math.isfinite(v) for k, v in out.items() if k != "status")


def test_spaced_flag_value_is_the_value(capsys):
    assert swim_json(capsys, "--freq", " 2 ") == swim_json(capsys, "--freq", "2")


@pytest.mark.parametrize("variant", ["bom", "crlf", "spaces", "bom+crlf"])
def test_config_bom_crlf_spaces_read_as_plain(variant, tmp_path):
    text = "[gait]\nfreq_hz = 1.5\n[joint]\npreset = \"JF2\"\n[options]\nn_span = 12\n"
    raw = text
    if "crlf" in variant:
        raw = raw.replace("\n", "\r\n")
    if variant == "spaces":
        raw = raw.replace(" = ", "   =   ").replace("\n", "   \n")
    data = raw.encode()
    if "bom" in variant:
        data = b"\xef\xbb\xbf" + data
    (tmp_path / "a.toml").write_text(text)
    (tmp_path / "b.toml").write_bytes(data)
    assert load_config(tmp_path / "a.toml") == load_config(tmp_path / "b.toml")


@pytest.mark.parametrize("variant", ["bom", "crlf", "spaces", "comments"])
def test_csv_bom_crlf_spaces_read_as_plain(variant, tmp_path):
    text = f"{HEADER}\n{row()}\n{row(freq_hz='2', value='0.01')}\n"
    raw = {"bom": "\ufeff" + text, "crlf": text.replace("\n", "\r\n"),
           "spaces": text.replace(",", " , "), "comments": "# note\n\n" + text}[variant]
    (tmp_path / "a.csv").write_text(text)
    (tmp_path / "b.csv").write_bytes(raw.encode())
    a, b = load_measurements(tmp_path / "a.csv"), load_measurements(tmp_path / "b.csv")
    assert [(m.condition, m.value, m.std) for m in a] == [(m.condition, m.value, m.std) for m in b]


def test_config_values_at_bounds_load(tmp_path):
    lines = []
    for section, keys in TOML_KEYS.items():
        lines.append(f"[{section}]")
        # the rectangle's keys here; the trapezoid's root and tip chords below
        lines += [f"{k} = {dsp.bound(k).hi!r}" for k in keys if k not in ("C_root", "C_tip")]
    (tmp_path / "hi.toml").write_text("\n".join(lines) + "\n[options]\nn_span = 256\n"
                                      "fin_segments = 64\nfin_added_mass = \"strip\"\n")
    cfg = load_config(tmp_path / "hi.toml")
    assert cfg.fish.body.mass == dsp.BOUNDS["mass"].hi and cfg.options.n_span == 256
    assert cfg.options.fin_segments == 64 and cfg.fish.fin.E_f == dsp.BOUNDS["E_f"].hi
    (tmp_path / "trap.toml").write_text('[fin]\nplanform = "trapezoid"\nC_root = 1.0\n'
                                        "C_tip = 0.0\n")
    fin = load_config(tmp_path / "trap.toml").fish.fin
    assert (fin.planform, fin.C_root, fin.C_tip) == ("trapezoid", 1.0, 0.0)


def test_grid_values_at_bounds_accepted():
    for name in ("freq", "amplitude", "pr", "K_S", "mass"):
        b = dsp.BOUNDS[name]
        _, v = dsp.parse_grid(f"{name}={b.lo!r},{b.hi!r}")
        assert v.tolist() == [b.lo, b.hi]


def test_config_joint_name_kept_with_same_joint_flag(tmp_path, capsys):
    (tmp_path / "fitted.toml").write_text('[joint]\nname = "JF1"\nK_S = 3e-4\nK_D = 1e-4\n')
    a = swim_json(capsys, "--config", str(tmp_path / "fitted.toml"), "--joint", "JF1")
    b = swim_json(capsys, "--config", str(tmp_path / "fitted.toml"))
    c = swim_json(capsys, "--joint", "JF1")
    assert a == b and a["speed_m_s"] != c["speed_m_s"]


def test_flag_replacing_config_value_says_so(tmp_path, capsys):
    (tmp_path / "c.toml").write_text('[gait]\nfreq_hz = 1.5\n[options]\nstopper = "reset"\n')
    assert main(["swim", "--engine", "fast", "--json", "--config", str(tmp_path / "c.toml"),
                 "--freq", "2", "--option", "stopper=contact"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "--freq 2 (was freq_hz = 1.5)" in err[0] and "stopper" in err[0]


# ---------------------------------------------------------------- the corpus itself
def _flags(parser):
    out = {}
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        out[name] = {s for a in p._actions for s in a.option_strings if s not in ("-h", "--help")}
        out[name] |= {f"<{a.dest}>" for a in p._actions if not a.option_strings}
    return out


def test_coverage():
    assert len(CASES) >= 150, len(CASES)
    assert len({c.id for c in CASES}) == len(CASES), "case ids must be unique"
    flags = _flags(build_parser())
    for cmd, want in flags.items():
        if cmd == "animate":  # its own corpus: tests/shell/test_cli_animate.py
            continue
        used = set()
        for c in CASES:
            if c.argv and c.argv[0] == cmd:
                used |= {a.split("=")[0] for a in c.argv[1:] if a.startswith("--")}
                used |= {f"<{a}>" for a in ("data",) if len(c.argv) > 1}
                used |= {"<command>"}
        missing = sorted(f for f in want - used if f != "<command>")
        assert not missing, f"{cmd}: flags without a bad-input case: {missing}"
    toml_text = "\n".join(v for k, v in FILES.items() if k.endswith(".toml")
                          and isinstance(v, str))
    keys = {f"[{s}] {k}" for s, ks in TOML_KEYS.items() for k in ks}
    keys |= {"[fluid] current"}
    keys |= {f"[joint] {k}" for k in ("max_feathering_deg", "name", "preset", "type")}
    keys |= {f"[options] {k}" for k in OPTION_KEYS}
    keys |= {f"[uncertainty] {k}" for k in UNCERTAINTY_KEYS}
    missing = sorted(k for k in keys if f"\n{k.split('] ')[1]} =" not in "\n" + toml_text)
    assert not missing, f"TOML keys without a bad-input case: {missing}"
    csv_needles = {n for c in CASES if c.kind == "csv" for n in c.needles}
    missing = [col for col in COLUMNS if not any(f"'{col}'" in n for n in csv_needles)]
    assert not missing, f"CSV columns without a bad-input case: {missing}"
    kinds = {c.kind for c in CASES}
    assert kinds >= {"flag", "grid", "toml", "csv", "store", "path"}


# ---------------------------------------------------------------- signals and pipes
@pytest.mark.parametrize("delay", [0.02, 0.1, 0.3, 0.8])
def test_ctrl_c_at_any_moment_is_one_line_and_130(delay):
    import signal
    import subprocess
    import sys
    import time
    p = subprocess.Popen([sys.executable, "-m", "labriform", "swim", "--engine", "fast"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    if p.returncode == 0:  # finished before the signal: nothing to check
        return
    if p.returncode == -2 and not err:  # before the interpreter installed its handler: the
        return                          # default action, which the shell reports as 130
    frames = [ln.split('"')[1] for ln in err.splitlines() if ln.lstrip().startswith('File "')]
    ours = [f for f in frames if "/labriform/" in f
            and not f.endswith(("/labriform/__init__.py", "/labriform/_version.py"))]
    if p.returncode in (1, -2) and err.rstrip().endswith("KeyboardInterrupt") and not ours:
        # the interpreter's own start-up (site, runpy, the package's two-line __init__ that
        # runpy runs before __main__) was interrupted: CPython, not labriform, reports that
        return
    # exit 130, or death by SIGINT after the line (both read as 130 by a shell)
    assert p.returncode in (130, -2) and err.splitlines() == ["labriform: interrupted"], err


def test_closed_pipe_ends_quietly_with_141():
    import subprocess
    import sys
    r = subprocess.run(f"{sys.executable} -m labriform swim --engine fast | true; "
                       "echo \" ${PIPESTATUS[0]}\"", shell=True, executable="/bin/bash",
                       capture_output=True, text=True, timeout=120)
    assert r.stdout.split()[-1] == "141" and "Traceback" not in r.stderr, r.stderr


def test_ctrl_c_swallowed_by_an_extension_import_still_reads_as_interrupted(monkeypatch, capsys):
    """numpy's C import under Ctrl-C raises ImportError, not KeyboardInterrupt: the CLI's SIGINT
    watcher tells the two apart; an ImportError with no signal is a broken install (exit 1)."""
    import signal

    from labriform import cli

    def interrupted_import():
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass  # what PyCapsule_Import does with it
        raise ImportError('PyCapsule_Import could not import module "datetime"')

    monkeypatch.setattr(cli, "build_parser", interrupted_import)
    assert cli.main(["swim"]) == cli.EXIT_INTERRUPT
    assert capsys.readouterr().err.splitlines() == ["labriform: interrupted"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored

    def broken_import():
        raise ImportError("libfoo.so: cannot open shared object file\n")

    monkeypatch.setattr(cli, "build_parser", broken_import)
    assert cli.main(["swim"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("labriform: failed: import failed") \
        and "libfoo.so" in err[0], err
