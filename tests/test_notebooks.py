"""Every teaching notebook runs end to end (fast setting: SYMADAPT_NOTEBOOK_FAST=1)."""

from __future__ import annotations

import resource
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
# CPU seconds (the kernel and everything it ran) a notebook may take in the fast setting: a budget
# in CPU time, which a loaded machine does not change; the wall clock only guards against a hang.
CPU_BUDGET_S = 600
HANG_S = 1800


@pytest.mark.notebooks
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit notebooks without outputs"
    monkeypatch.setenv("SYMADAPT_NOTEBOOK_FAST", "1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    client = nbclient.NotebookClient(nb, timeout=HANG_S, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # shuts the kernel down and reaps it: its CPU time is counted in RUSAGE_CHILDREN
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert 0 < cpu < CPU_BUDGET_S, f"{path.name} took {cpu:.1f} s of CPU in the fast setting"
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors


def test_notebooks_state_goals_and_exercises():
    assert len(NOTEBOOKS) >= 2
    for path in NOTEBOOKS:
        text = path.read_text()
        assert "Learning goals" in text and "Exercises" in text and "Hint" in text, path.name
