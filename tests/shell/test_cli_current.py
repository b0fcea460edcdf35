"""The command line with an ambient current (DESIGN §7 item 5): read from ``--config``, said in
the header, and under the anchored flow a one-line caveat on stderr that the fins do not see it.
"""
from __future__ import annotations

import json

from labriform.cli import main

NOTE = "the fins do not see the ambient current"


def _run(capsys, *argv):
    rc = main(["swim", "--engine", "fast", *argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_current_from_config_with_the_anchored_flow_caveat(tmp_path, capsys):
    (tmp_path / "c.toml").write_text("[fluid]\ncurrent = [0.0, 0.01]\n[gait]\nfreq_hz = 1.5\n")
    rc, out, err = _run(capsys, "--config", str(tmp_path / "c.toml"))
    assert rc == 0, err
    assert [ln for ln in err.splitlines() if NOTE in ln] and len(err.splitlines()) == 1
    assert "current (0, 1) cm/s, body lift crossflow" in out
    rc, out, err = _run(capsys, "--config", str(tmp_path / "c.toml"), "--json")
    moving = json.loads(out)
    rc, out, err = _run(capsys, "--freq", "1.5", "--json")
    still = json.loads(out)
    assert NOTE not in err and moving["speed_m_s"] != still["speed_m_s"]
    # the relative flow: the fins see the current, no caveat
    rc, out, err = _run(capsys, "--config", str(tmp_path / "c.toml"), "--option",
                        "flow=relative", "--option", "body_lift=paper")
    assert rc == 0 and NOTE not in err, err
    assert "body lift paper" in out
