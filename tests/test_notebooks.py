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


def _render_module():
    """notebooks/render.py as a module (make notebooks' renderer)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("symadapt_notebooks_render", NOTEBOOKS[0].parent / "render.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def render_offline(out: Path) -> list[Path]:
    """Every notebook (as committed, without outputs: its text and math) rendered as make
    notebooks renders it, with MathJax staged beside the pages in ``out``."""
    pytest.importorskip("nbconvert")
    pytest.importorskip("mathjax")
    nbformat = pytest.importorskip("nbformat")
    render = _render_module()
    render.stage_mathjax(out)
    exporter = render.exporter()
    pages = []
    for path in NOTEBOOKS:
        html, _ = exporter.from_notebook_node(nbformat.read(path, as_version=4))
        pages.append(out / f"{path.stem}.html")
        pages[-1].write_text(html)
    return pages


def test_rendered_html_loads_nothing_from_the_network(tmp_path):
    import re

    for page in render_offline(tmp_path):
        html = page.read_text()
        sources = re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)\s*=\s*[\"']([^\"']*)", html)
        remote = [s for s in sources if re.match(r"^(?:[a-z]+:)?//", s)]
        assert remote == [], f"{page.name} loads {remote}"
        imports = re.findall(r"import\s*\(?\s*[\"'](https?://[^\"']+)", html)  # an ES module fetched by a script
        assert imports == [], f"{page.name} imports {imports}"
        assert "mathjax/tex-svg.js" in sources, f"{page.name} does not load the staged MathJax"
    assert (tmp_path / "mathjax" / "tex-svg.js").stat().st_size > 100_000
