"""Output files: never written through a symbolic link, a user's file never overwritten without --force.

Each subcommand that writes into ``--out`` (codegen, estimate, paper, campaign) plans its
files before any work (:mod:`symadapt._outputs`): a link at an output name, a file symadapt
did not write there, or one edited since, is refused (exit 2, one line), and with
``--force`` replaced, never followed. The victim a link points to is never touched.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from symadapt import _outputs
from symadapt import codegen as cg
from symadapt.cli import main
from symadapt.errors import ValidationError

RECORDED = Path(__file__).resolve().parent.parent / "examples" / "recorded" / "plant_log.csv"
MODEL = Path(__file__).resolve().parent.parent / "examples" / "model_sinrat.toml"

CAMPAIGN = """
[campaign]
name = "t"
runs = 2
steps = 20
chunk_size = 1
[[plants]]
theta = [-0.5]
b = 4.0
[[scenarios]]
setpoints = [[0, 1.0]]
[[laws]]
kind = "paper"
"""

VICTIM = "the user's own file\n"


def _victim(tmp_path) -> Path:
    victim = tmp_path / "outside" / "victim.txt"
    victim.parent.mkdir()
    victim.write_text(VICTIM)
    return victim


def _argv(command: str, out: Path, tmp_path: Path) -> list[str]:
    if command == "codegen":
        return ["codegen", "--out", str(out)]
    if command == "estimate":
        return ["estimate", str(RECORDED), "--out", str(out), "--g", "1", "--no-plots"]
    if command == "paper":
        return ["paper", "--out", str(out), "--steps", "20"]
    if command == "simulate":
        return ["simulate", "--model", str(MODEL), "--out", str(out), "--steps", "20"]
    cfg = tmp_path / "c.toml"
    cfg.write_text(CAMPAIGN)
    return ["campaign", str(cfg), "--out", str(out), "--executor", "serial", "--no-plots", "--no-progress"]


# one output of each subcommand, as in the reproducers
CASES = [("codegen", "symadapt.c"), ("codegen", "main.c"), ("estimate", "estimates.csv"),
         ("paper", "summary.json"), ("paper", "trajectory.csv"), ("simulate", "summary.json"),
         ("simulate", "trajectory.csv"), ("campaign", "runs.csv"), ("campaign", "tables.md")]


@pytest.mark.parametrize("command,name", CASES)
def test_a_link_at_an_output_name_is_refused_before_any_work_and_the_victim_is_untouched(
        command, name, tmp_path, capsys):
    victim = _victim(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(victim)
    assert main(_argv(command, out, tmp_path)) == 2
    err = capsys.readouterr().err
    assert "--force" in err and name in err and "a symbolic link" in err and "Traceback" not in err, err
    assert err.count("\n") == 1
    assert victim.read_text() == VICTIM
    assert sorted(p.name for p in out.iterdir()) == [name]  # nothing else was written: refused before the work


@pytest.mark.parametrize("command,name", CASES)
def test_force_replaces_the_link_and_never_follows_it(command, name, tmp_path, capsys):
    victim = _victim(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(victim)
    assert main([*_argv(command, out, tmp_path), "--force"]) == 0
    assert victim.read_text() == VICTIM
    assert not (out / name).is_symlink() and (out / name).is_file() and (out / name).read_text() != VICTIM
    manifest = json.loads((out / _outputs.MANIFEST).read_text())
    assert manifest["files"][name] == _outputs.sha256(out / name)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging folder, no temporary left


@pytest.mark.parametrize("command,name", [("estimate", "estimates.csv"), ("paper", "trajectory.csv"),
                                          ("paper", "summary.json"), ("campaign", "runs.csv"),
                                          ("campaign", "tables.md")])
def test_a_users_file_in_out_is_not_overwritten(command, name, tmp_path, capsys):
    out = tmp_path  # as `symadapt paper --out .` in a folder of one's own
    (out / name).write_text(VICTIM)
    assert main(_argv(command, out, tmp_path)) == 2
    err = capsys.readouterr().err
    assert f"output names in {out} " in err and f"received {name} (not written by symadapt)" in err, err
    assert "--force" in err
    assert (out / name).read_text() == VICTIM


@pytest.mark.parametrize("command", ["estimate", "paper", "campaign"])
def test_a_second_run_overwrites_its_own_files_and_an_edited_one_is_refused(command, tmp_path, capsys):
    out = tmp_path / "out"
    argv = _argv(command, out, tmp_path)
    assert main(argv) == 0
    assert main(argv) == 0  # its own, unchanged: overwritten
    manifest = json.loads((out / _outputs.MANIFEST).read_text())["files"]
    edited = sorted(manifest)[0]
    (out / edited).write_text("edited by hand\n")
    capsys.readouterr()
    assert main(argv) == 2
    assert f"received {edited} (changed since symadapt wrote it)" in capsys.readouterr().err
    assert (out / edited).read_text() == "edited by hand\n"


def test_a_linked_tasks_folder_is_refused_before_the_campaign_runs(tmp_path, capsys):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "tasks").symlink_to(elsewhere, target_is_directory=True)
    assert main(_argv("campaign", out, tmp_path)) == 2
    assert "tasks" in capsys.readouterr().err
    assert list(elsewhere.iterdir()) == [] and not (out / "runs.csv").exists()
    assert main([*_argv("campaign", out, tmp_path), "--force"]) == 2  # a link is never used, even with --force
    assert list(elsewhere.iterdir()) == []


def test_a_users_tasks_folder_is_refused_and_a_resumed_one_accepted(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "tasks").mkdir(parents=True)
    (out / "tasks" / "task_0000000.npz").write_text("mine")
    assert main(_argv("campaign", out, tmp_path)) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "tasks" / "task_0000000.npz").read_text() == "mine"
    other = tmp_path / "o2"
    assert main(_argv("campaign", other, tmp_path)) == 0
    assert main([*_argv("campaign", other, tmp_path), "--resume"]) == 0  # its own folder: used


def test_json_path_named_by_the_user_is_replaced_not_followed(tmp_path):
    victim = _victim(tmp_path)
    link = tmp_path / "s.json"
    link.symlink_to(victim)
    out = tmp_path / "out"
    assert main([*_argv("paper", out, tmp_path), "--json", str(link)]) == 0
    assert victim.read_text() == VICTIM
    assert not link.is_symlink() and json.loads(link.read_text())["seed"] == 0
    assert not (tmp_path / _outputs.MANIFEST).exists()  # a named file is not recorded


def test_a_manifest_that_is_not_symadapts_is_refused(tmp_path, capsys):
    victim = _victim(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / _outputs.MANIFEST).symlink_to(victim)
    assert main(_argv("paper", out, tmp_path)) == 2
    assert "not symadapt's manifest" in capsys.readouterr().err
    assert victim.read_text() == VICTIM


# ---- codegen: the manifest records each file's hash (edited files kept) --------------------

def test_codegen_keeps_an_edited_file_and_says_so(tmp_path, capsys):
    out = tmp_path / "gen"
    assert main(["codegen", "--out", str(out)]) == 0
    manifest = json.loads((out / cg.manifest.MANIFEST).read_text())["files"]
    assert manifest["main.c"] == _outputs.sha256(out / "main.c")  # each file with its hash
    mine = (out / "main.c").read_text() + "/* my change */\n"
    (out / "main.c").write_text(mine)
    capsys.readouterr()
    assert main(["codegen", "--out", str(out), "--prefix", "law2"]) == 0
    cap = capsys.readouterr()
    assert f"kept {out / 'main.c'}: edited since it was generated (--force overwrites it)" in cap.err
    assert str(out / "main.c") not in cap.out.split("\n")
    assert (out / "main.c").read_text() == mine  # kept
    assert (out / "law2.c").exists() and "law2" in (out / "Makefile").read_text()  # the others are new
    assert main(["codegen", "--out", str(out), "--prefix", "law2", "--force"]) == 0
    assert "law2_step" in (out / "main.c").read_text()


def test_generate_api_reports_kept_files(tmp_path):
    code = cg.generate(tmp_path, prefix="ab")
    assert code.kept == ()
    code.header.write_text(code.header.read_text() + "\n/* mine */\n")
    again = cg.generate(tmp_path, prefix="ab")
    assert again.kept == (code.header,) and "/* mine */" in code.header.read_text()
    forced = cg.generate(tmp_path, prefix="ab", force=True)
    assert forced.kept == () and "/* mine */" not in code.header.read_text()


def test_a_manifest_of_an_earlier_version_still_counts(tmp_path):
    cg.generate(tmp_path, prefix="ab")
    names = sorted(json.loads((tmp_path / cg.manifest.MANIFEST).read_text())["files"])
    (tmp_path / cg.manifest.MANIFEST).write_text(json.dumps({"generator": "symadapt.codegen", "files": names}))
    (tmp_path / "main.c").write_text("/* changed, but the old manifest has no hashes */\n")
    code = cg.generate(tmp_path, prefix="ab")
    assert code.kept == () and "ab_step" in (tmp_path / "main.c").read_text()


def test_codegen_never_writes_through_a_link(tmp_path):
    victim = _victim(tmp_path)
    cg.generate(tmp_path / "g", prefix="ab")
    (tmp_path / "g" / "ab.c").unlink()
    (tmp_path / "g" / "ab.c").symlink_to(victim)  # `ln -sf victim ab.c` in a generated folder
    with pytest.raises(ValidationError, match=r"out_dir: expected output names in .*received ab\.c \(a symbolic "
                       r"link\)$"):
        cg.generate(tmp_path / "g", prefix="ab")
    assert victim.read_text() == VICTIM
    cg.generate(tmp_path / "g", prefix="ab", force=True)
    assert victim.read_text() == VICTIM and not (tmp_path / "g" / "ab.c").is_symlink()


# ---- the module itself ---------------------------------------------------------------------

def test_atomic_open_leaves_the_old_file_when_the_writer_fails(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError), _outputs.atomic_open(path) as fh:
        fh.write("half")
        raise RuntimeError("disk full")
    assert path.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_status_of_each_kind_of_path(tmp_path):
    plan = _outputs.Outputs()
    assert _outputs.status(tmp_path / "none") == "new"
    (tmp_path / "mine.txt").write_text("x")
    assert _outputs.status(tmp_path / "mine.txt") == "foreign"
    _outputs.write_text(tmp_path / "ours.txt", "y")
    plan.file(tmp_path / "ours.txt", "--out")
    plan.done(tmp_path / "ours.txt")
    assert _outputs.status(tmp_path / "ours.txt") == "ours"
    (tmp_path / "ours.txt").write_text("z")
    assert _outputs.status(tmp_path / "ours.txt") == "edited"
    os.mkfifo(tmp_path / "fifo")
    assert _outputs.status(tmp_path / "fifo") == "foreign"
