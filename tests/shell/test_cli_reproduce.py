"""``labriform reproduce`` and ``labriform design`` from the command line."""

from __future__ import annotations

import csv
import json

import pytest

from labriform.cli import main
from labriform.studies import QUICK


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory):
    """``labriform reproduce --quick --out DIR`` run once: (dir, rc, stdout, stderr)."""
    import contextlib
    import io
    out = tmp_path_factory.mktemp("reproduce") / "report"
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        rc = main(["reproduce", "--quick", "--out", str(out)])
    return out, rc, so.getvalue(), se.getvalue()


def test_reproduce_quick_writes_everything(quick_out):
    out, rc, stdout, stderr = quick_out
    assert rc == 0
    assert stdout.strip() == f"{out}/index.html"
    for k in range(8, 17):
        for ext in ("png", "svg", "nc"):
            assert (out / f"fig{k:02d}.{ext}").stat().st_size > 1000, (k, ext)
    for name in ("table2.csv", "table2.nc", "options.png", "options.nc", "design.png",
                 "design.nc", "design_knee_reset.toml", "design_knee_contact.toml",
                 "findings.json", "index.html", "fin_flex.png", "fin_taper.nc", "fin_readings.svg",
                 "fin_flex_animation.gif"):
        assert (out / name).stat().st_size > 0, name
    # progress on stderr: every stage announced and finished
    for stage in ("fig08", "joints", "fig09", "turn", "fig16", "options", "design", "fin"):
        assert f"] {stage}: " in stderr
    assert "reproduces" in stderr
    page = (out / "index.html").read_text()
    assert page.count("data:image/png;base64,") == 15   # the paper's 12, the fin study's 3
    assert page.count("data:image/gif;base64,") == 1
    assert "labriform reproduce --out" in page and "--quick" in page
    f = json.loads((out / "findings.json").read_text())
    assert f["resolution"] == "quick" and len(f["findings"]) == 23
    assert [x["key"] for x in f["design_findings"]] == ["D1", "D2", "D3", "D4", "D5"]
    assert [x["key"] for x in f["fin_findings"]] == ["F1", "F2", "F3", "F4", "F5"]
    assert {x["status"] for x in f["design_findings"]} <= {"holds", "does not hold",
                                                            "not evaluated"}
    assert {x["status"] for x in f["findings"]} <= {"reproduced", "not reproduced",
                                                     "not evaluated"}


def _table2(out):
    with open(out / "table2.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["joint", "freq_hz", "efficiency", "strouhal", "speed_m_s"]
    return {(r["joint"], float(r["freq_hz"])): r for r in rows}


def test_table2_csv_matches_labriform_swim(quick_out, capsys):
    out = quick_out[0]
    rows = _table2(out)
    assert len(rows) == 3 * len(QUICK.table_freqs)
    capsys.readouterr()
    # same engine as `labriform swim --engine fast`: identical numbers
    assert main(["swim", "--engine", "fast", "--joint", "JF3", "--freq", "2", "--json"]) == 0
    fast = json.loads(capsys.readouterr().out)
    row = rows[("JF3", 2.0)]
    for k in ("efficiency", "strouhal", "speed_m_s"):
        assert float(row[k]) == pytest.approx(fast[k], rel=1e-12), k
    # and the reference path of `labriform swim` (default engine) within the fast-path tolerance
    # of issue 3 (speed and Strouhal 0.2 %, efficiency 0.5 %)
    assert main(["swim", "--joint", "JF1", "--freq", "1", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    row = rows[("JF1", 1.0)]
    assert float(row["speed_m_s"]) == pytest.approx(ref["speed_m_s"], rel=2e-3)
    assert float(row["efficiency"]) == pytest.approx(ref["efficiency"], rel=5e-3)
    assert float(row["strouhal"]) == pytest.approx(ref["strouhal"], rel=2e-3)


@pytest.mark.parametrize("argv, word", [
    (["reproduce"], "--out"),
    (["reproduce", "--out", "x", "--option", "bogus=1"], "bogus"),
    (["reproduce", "--out", "x", "--option", "stopper"], "KEY=VALUE"),
    (["design", "--material", "rubber"], "FLX980"),
    (["design", "--depth-mm", "0"], "--depth-mm"),
    (["design", "--thickness-mm", "-1"], "--thickness-mm"),
    (["design", "--joint", "JF1"], "--material"),
])
def test_usage_errors_exit_2_with_one_line(argv, word, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("labriform: error:") and word in err and "\n" not in err
    assert not (tmp_path / "x").exists()


def test_design_prints_the_joint(capsys):
    assert main(["design", "--material", "FLX980", "--depth-mm", "1.0", "--no-swim"]) == 0
    out = capsys.readouterr().out
    assert "paper joint JF2" in out and "6.55e-05" in out and "2.32e-05" in out
    assert main(["design", "--material", "DM9850", "--depth-mm", "0.5", "--no-swim",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)["joint"]
    assert d["paper_joint"] == "JF4"
    assert d["K_S"] == pytest.approx(0.0018) and d["K_D"] == pytest.approx(0.0064)
    # eq 33 by hand for a geometry of no paper joint: 196500 * 5e-3 * (0.8e-3)^3 / (12 * 2e-3)
    assert main(["design", "--depth-mm", "2", "--width-mm", "5", "--thickness-mm", "0.8",
                 "--no-swim", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)["joint"]
    assert d["paper_joint"] is None
    assert d["K_S"] == pytest.approx(196_500 * 5e-3 * 0.8e-3**3 / (12 * 2e-3), rel=1e-9)


def test_design_swims_with_the_designed_joint(capsys):
    assert main(["design", "--material", "FLX980", "--depth-mm", "1.5", "--freq", "1.5",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["gait"]["freq_hz"] == 1.5
    # depth 1.5 mm is JF3: the same numbers as swimming with the JF3 preset
    assert main(["swim", "--engine", "fast", "--joint", "JF3", "--freq", "1.5", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    for k in ("speed_m_s", "efficiency", "strouhal"):
        assert d["metrics"][k] == pytest.approx(ref[k], rel=1e-9), k
    assert main(["design", "--depth-mm", "1.5", "--freq", "1.5"]) == 0
    text = capsys.readouterr().out
    assert "K_S = E d h^3 / (12 l)" in text and "speed" in text and "cm/s" in text
