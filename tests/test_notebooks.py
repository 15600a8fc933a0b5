"""Every teaching notebook runs end to end (fast setting: SYMADAPT_NOTEBOOK_FAST=1)."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
# Each notebook must finish within this many CPU seconds in the fast setting (its kernel and
# the processes it waited for: a loaded machine slows the wall clock, not this)
BUDGET_CPU_S = 120
# per cell, only against a hang (wall clock, far above any cell's time under load)
HANG_GUARD_S = 600
# the kernel's CPU seconds (user + system, its own and its finished children's), printed last
_CPU_CELL = "import os as _os\n_t = _os.times()\nprint(_t.user + _t.system + _t.children_user + _t.children_system)"


@pytest.mark.notebooks
@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit notebooks without outputs"
    monkeypatch.setenv("SYMADAPT_NOTEBOOK_FAST", "1")
    nb.cells.append(nbformat.v4.new_code_cell(_CPU_CELL))
    client = nbclient.NotebookClient(nb, timeout=HANG_GUARD_S, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    cpu = float("".join(o.get("text", "") for o in nb.cells[-1].outputs if o.output_type == "stream"))
    assert 0 < cpu < BUDGET_CPU_S, f"{path.name} took {cpu:.1f} s of CPU in the fast setting"


def test_notebooks_state_goals_and_exercises():
    assert len(NOTEBOOKS) >= 2
    for path in NOTEBOOKS:
        text = path.read_text()
        assert "Learning goals" in text and "Exercises" in text and "Hint" in text, path.name
