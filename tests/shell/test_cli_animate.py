"""``labriform animate`` (issue 10, must show 7): the file holds the stated number of frames, and
every bad input is one line on stderr naming the flag, the value and the valid range, exit 2,
before any work (the style of ``test_bad_inputs.py``; the command's own cases live here)."""

from __future__ import annotations

import json
import os

import pytest
from PIL import Image

from labriform.cli import main


def test_animate_writes_the_stated_frame_count(tmp_path, capsys):
    out = tmp_path / "fin.gif"
    rc = main(["animate", "--joint", "JF1", "--freq", "2", "--frames", "4", "--dpi", "25",
               "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    lines = cap.out.splitlines()
    assert len(lines) == 1 and "4 frames" in lines[0] and str(out) in lines[0], cap.out
    with Image.open(out) as im:
        assert im.n_frames == 4
        assert im.size == (160, 120)               # 6.4 x 4.8 in at 25 dpi


def test_animate_json_left_fin_and_config(tmp_path, capsys):
    cfg = tmp_path / "fin.toml"
    cfg.write_text('[fin]\nplanform = "trapezoid"\nC_root = 0.025\nC_tip = 0.012\n')
    out = tmp_path / "left.gif"
    rc = main(["animate", "--config", str(cfg), "--freq", "2.5", "--pr", "1.5", "--fins",
               "left", "--frames", "3", "--cycles", "2", "--fps", "5", "--dpi", "20",
               "--out", str(out), "--json", "--option", "stopper=contact"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    info = json.loads(cap.out)
    assert info["frames"] == 3 and info["fins"] == "left" and info["path"] == str(out)
    assert info["period_s"] == pytest.approx(0.4)
    # two cycles of 0.4 s from t = 0: the last whole one from a power-stroke start,
    # t = 0.4 - T_p / 2 with T_p = 0.4 / 2.5
    assert info["t_start_s"] == pytest.approx(0.4 - 0.08)
    with Image.open(out) as im:
        assert im.n_frames == 3
        assert im.info["duration"] == 200          # 5 frames per second


class WorkStarted(Exception):
    pass


@pytest.fixture
def no_work(monkeypatch):
    def sentinel(*a, **k):
        raise WorkStarted("the computation started before the input was refused")
    import labriform.animation
    import labriform.experiments
    for mod, name in ((labriform.experiments, "anchored"), (labriform.experiments, "run"),
                      (labriform.animation, "anchored_frames"),
                      (labriform.animation, "write_animation")):
        monkeypatch.setattr(mod, name, sentinel)


#: (id, argv after "animate", needles of the one stderr line); {d}: the case's folder
CASES = [
    ("frames-0", ["--frames", "0"], ["--frames '0'", "2 to 1000"]),
    ("frames-1", ["--frames", "1"], ["--frames '1'", "2 to 1000"]),
    ("frames-big", ["--frames", "1001"], ["--frames '1001'", "2 to 1000"]),
    ("frames-float", ["--frames", "2.5"], ["--frames '2.5'", "integer"]),
    ("frames-text", ["--frames", "abc"], ["--frames 'abc'", "2 to 1000"]),
    ("frames-empty", ["--frames", ""], ["--frames ''", "2 to 1000"]),
    ("frames-neg", ["--frames", "-5"], ["--frames '-5'", "2 to 1000"]),
    ("frames-fullwidth", ["--frames", "２４"], ["--frames", "2 to 1000"]),
    ("frames-twice", ["--frames", "4", "--frames", "5"], ["--frames given twice"]),
    # each in range, but a GIF of them would hold ~55 GB of frames in memory
    ("progress-value", ["--progress=yes"], ["--progress"]),
    ("gif-memory", ["--frames", "1000", "--dpi", "600"],
     ["--frames 1000 with --dpi 600", "at most 38 frames", ".mp4"]),
    ("cycles-0", ["--cycles", "0"], ["--cycles '0'", "1 to 100"]),
    ("cycles-big", ["--cycles", "101"], ["--cycles '101'", "1 to 100"]),
    ("cycles-float", ["--cycles", "1.5"], ["--cycles '1.5'", "integer"]),
    ("fps-0", ["--fps", "0"], ["--fps '0'", "[1, 100]"]),
    ("fps-big", ["--fps", "1000"], ["--fps '1000'", "[1, 100]"]),
    ("fps-nan", ["--fps", "nan"], ["--fps 'nan'", "[1, 100]"]),
    ("fps-text", ["--fps", "fast"], ["--fps 'fast'", "[1, 100]"]),
    ("dpi-small", ["--dpi", "5"], ["--dpi '5'", "[20, 600]"]),
    ("dpi-inf", ["--dpi", "inf"], ["--dpi 'inf'", "[20, 600]"]),
    ("dpi-text", ["--dpi", "hi"], ["--dpi 'hi'", "[20, 600]"]),
    ("fins-right", ["--fins", "right"], ["--fins", "'right'", "left", "both"]),
    ("out-folder", ["--out", "{d}"], ["--out", "folder"]),
    ("out-slash", ["--out", "{d}/x/"], ["--out", "folder"]),
    ("out-missing-folder", ["--out", "{d}/nope/fin.gif"], ["--out", "does not exist"]),
    ("out-png", ["--out", "{d}/fin.png"], ["--out", "'.png'", "gif, mp4"]),
    ("out-no-suffix", ["--out", "{d}/fin"], ["--out", "(no suffix)", "gif, mp4"]),
    ("out-empty", ["--out", ""], ["--out ''", "file path"]),
    ("out-mp4-without-ffmpeg", ["--out", "{d}/fin.mp4"], ["--out", "ffmpeg", ".gif"]),
    ("freq-nan", ["--freq", "nan"], ["--freq nan", "[0.05, 20] Hz"]),
    ("freq-big", ["--freq", "40"], ["--freq 40", "[0.05, 20] Hz"]),
    ("amplitude-big", ["--amplitude", "180"], ["--amplitude 180"]),
    ("pr-zero", ["--pr", "0"], ["--pr 0"]),
    ("joint-bad", ["--joint", "JF9"], ["--joint JF9", "JF1, JF2, JF3, JF4, rigid"]),
    ("option-bad", ["--option", "stopper=glue"], ["stopper", "glue", "reset, contact"]),
    ("option-no-equals", ["--option", "stopper"], ["--option 'stopper'", "KEY=VALUE"]),
    ("segments-big", ["--option", "fin_segments=1000000"], ["fin_segments", "1000000"]),
    ("config-missing", ["--config", "{d}/none.toml"], ["none.toml"]),
    ("json-value", ["--json=yes"], ["--json"]),
]


@pytest.mark.parametrize("argv, needles", [pytest.param(a, n, id=i) for i, a, n in CASES])
def test_bad_input(argv, needles, tmp_path, capsys, monkeypatch, no_work):
    import labriform.plots
    # the refusal of .mp4 where ffmpeg is missing, whether or not this machine has it
    monkeypatch.setattr(labriform.plots, "animation_writer_available",
                        lambda suffix: suffix == ".gif")
    monkeypatch.chdir(tmp_path)
    rc = main(["animate", *(a.replace("{d}", str(tmp_path)) for a in argv)])
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert rc == 2, (rc, cap.err)
    assert len(lines) == 1, cap.err
    assert "Traceback" not in cap.err
    for n in needles:
        assert n.replace("{d}", str(tmp_path)) in lines[0], (n, lines[0])
    assert not os.path.exists(tmp_path / "fin.gif")


def test_every_animate_flag_has_a_bad_case():
    from labriform.cli import build_parser
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    flags = {s for a in sub.choices["animate"]._actions for s in a.option_strings
             if s not in ("-h", "--help")}
    used = {a.split("=")[0] for _, argv, _ in CASES for a in argv if a.startswith("--")}
    assert flags <= used, sorted(flags - used)


def test_a_gif_too_big_for_memory_is_refused_before_drawing(tmp_path):
    """The API's refusal (the CLI's is a bad-input case above): the frames' count and the dpi
    that would hold more than GIF_MEMORY_LIMIT, before a figure is made; the default dpi
    allows the most frames the CLI takes."""
    import types

    import labriform.plots as plots
    assert plots.gif_memory(1000, 100.0) <= plots.GIF_MEMORY_LIMIT
    too_many = plots.GIF_MEMORY_LIMIT // plots.gif_memory(1, 300.0) + 1
    assert plots.gif_memory(too_many - 1, 300.0) <= plots.GIF_MEMORY_LIMIT
    frames = types.SimpleNamespace(n_frames=too_many)   # nothing else is read before refusing
    with pytest.raises(ValueError, match=f"frames {too_many} with dpi 300 is invalid.*at most "
                                         f"{too_many - 1} frames"):
        plots.animate_fins(frames, tmp_path / "a.gif", dpi=300.0)
    assert not (tmp_path / "a.gif").exists()


def test_progress_shows_a_bar_of_the_frames(tmp_path, capsys):
    out = tmp_path / "fin.gif"
    rc = main(["animate", "--frames", "4", "--dpi", "25", "--cycles", "1", "--progress",
               "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "animate: [" in cap.err and "4/4 frames" in cap.err, cap.err
    assert "done before" not in cap.err, cap.err         # every frame is this run's
    assert cap.err.rstrip().endswith(f"animate: writing {out}"), cap.err
    assert len(cap.out.splitlines()) == 1                # stdout: the one result line
