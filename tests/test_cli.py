"""The command line end to end, in a temporary folder."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from symadapt.cli import main

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_paper_command_writes_everything(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--seed", "2", "--json", str(tmp_path / "s.json")]) == 0
    text = capsys.readouterr().out
    assert "V_t never increased: True" in text and "min |b_t|" in text
    for name in ("fig1.png", "fig2.png", "fig3.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads((tmp_path / "s.json").read_text())
    assert summary["seed"] == 2 and summary["variant"] == "corrected" and summary["V_never_increased"]
    assert summary["tail_error_within_bound"] is True
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) == 102 and rows[0].startswith("t,y,u,ystar,e,g,theta,b,D,eps")


@pytest.mark.parametrize("variant", ["printed", "printed-dead-zone"])
def test_printed_variant_shows_what_happens(tmp_path, capsys, variant):
    assert main(["paper", "--out", str(tmp_path), "--variant", variant, "--steps", "60"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["V_never_increased"] is False
    assert "V_t never increased: False" in capsys.readouterr().out


def test_help_and_errors(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--help"])
    assert exc.value.code == 0
    assert "--variant" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--out", "x", "--variant", "nonsense"])
    assert exc.value.code == 2
    assert main([]) == 2


def test_console_script_installed(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "symadapt.cli", "paper", "--out", str(tmp_path), "--steps", "10"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "completed 10 steps" in proc.stdout
