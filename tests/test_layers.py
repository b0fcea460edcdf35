"""The layer contract of DESIGN §1 (import-linter contracts in pyproject.toml) and what it implies.

* every contract holds (``lint-imports``), the layer contract over the whole package;
* once the listed exceptions are taken out of the import graph, no group of modules imports
  itself back (grimp: no import cycle of any length, function-level imports included);
* the one experiment registry (``labriform.designspace.EXPERIMENTS``) is what every layer uses.
"""
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _contracts():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]


def test_import_contracts_hold():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
    if not Path(exe).exists():
        pytest.skip("import-linter is not installed (pip install '.[test]')")
    r = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_layer_contract_covers_the_whole_package():
    (layers,) = [c for c in _contracts() if c["type"] == "layers"]
    assert layers["containers"] == ["labriform"] and layers["exhaustive"] is True
    # every exception says why: a comment above it, or above the group of exceptions it is in
    text = [line.strip() for line in (ROOT / "pyproject.toml").read_text().splitlines()]
    for imp in layers.get("ignore_imports", []):
        i = next(k for k, line in enumerate(text) if line.strip(",").strip('"') == imp) - 1
        while text[i].startswith('"'):
            i -= 1
        assert text[i].startswith("#"), f"exception {imp!r} has no stated reason"


def test_no_import_cycles_once_the_listed_exceptions_are_removed():
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph("labriform", include_external_packages=False, cache_dir=None)
    (layers,) = [c for c in _contracts() if c["type"] == "layers"]
    for imp in layers.get("ignore_imports", []):
        importer, imported = (s.strip() for s in imp.split("->"))
        for a in _expand(graph, importer):
            for b in _expand(graph, imported):
                if graph.direct_import_exists(importer=a, imported=b):
                    graph.remove_import(importer=a, imported=b)
    cycles = []
    for a in sorted(graph.modules):
        for b in sorted(graph.find_modules_directly_imported_by(a)):
            if graph.chain_exists(importer=b, imported=a):
                cycles.append(graph.find_shortest_chain(importer=b, imported=a) + (b,))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def _expand(graph, expr: str) -> list[str]:
    """Modules matched by an import-linter module expression (``a.b``, ``a.*``, ``a.**``)."""
    if expr.endswith(".**"):
        base = expr[:-3]
        return [m for m in graph.modules if m == base or m.startswith(base + ".")]
    if expr.endswith(".*"):
        base = expr[:-2]
        return [m for m in graph.modules if m.rsplit(".", 1)[0] == base]
    return [expr] if expr in graph.modules else []


def test_core_modules_do_not_import_matplotlib():
    code = ("import sys, labriform.model, labriform.engine.reference, labriform.metrics, "
            "labriform.experiments; print('matplotlib' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.strip() == "False", r.stderr


def test_one_experiment_registry():
    from labriform import designspace, experiments
    from labriform.cli import simulation
    from labriform.params import ParameterError
    assert set(experiments.RUNNERS) == set(designspace.EXPERIMENTS)
    for name, e in designspace.EXPERIMENTS.items():
        assert designspace.METRICS[name] == e.metrics
        assert designspace.experiment(name) is e
        for alias in e.aliases:
            assert designspace.experiment(alias) is e
        # each experiment's result type reports exactly the registered metrics
        res_type = experiments.RUNNERS[name].__annotations__["return"]
        assert getattr(experiments, res_type).METRICS == e.metrics
        assert all(k in designspace.UNITS for k in e.metrics)
    assert len({e.code for e in designspace.EXPERIMENTS.values()}) == len(designspace.EXPERIMENTS)
    assert simulation.experiment_spec("swim").name == "forward"
    # what a tank trial can measure is a metric of its experiment
    from labriform import measurements
    for name, qs in measurements.QUANTITIES.items():
        assert set(qs) <= set(designspace.METRICS[measurements.SWEEP_EXPERIMENT[name]])
    with pytest.raises(ParameterError, match="valid choices"):
        designspace.experiment("sprint")
