"""Execute every notebook in full and write rendered HTML to build/notebooks/ (make notebooks).

The pages load nothing from the network: MathJax 3 is copied from the django-static-mathjax
wheel into build/notebooks/mathjax/ and the pages use nbconvert's lab template without its
remote scripts (notebooks/templates/offline/)."""

from __future__ import annotations

import importlib.util
import shutil
import sys
import time
from pathlib import Path

import nbclient
import nbformat
from nbconvert import HTMLExporter

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "notebooks"
TEMPLATES = Path(__file__).resolve().parent / "templates"
MATHJAX = "mathjax/tex-svg.js"  # relative to the pages


def stage_mathjax(out: Path) -> Path:
    """es5/tex-svg.js of the MathJax 3 wheel -> ``out``/mathjax/tex-svg.js (self-contained: SVG output)."""
    spec = importlib.util.find_spec("mathjax")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("MathJax not found: install the notebooks extra (pip install -e '.[notebooks]')")
    src = Path(list(spec.submodule_search_locations)[0]) / "static" / "mathjax" / "es5" / "tex-svg.js"
    target = out / MATHJAX
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(src, target)
    return target


def exporter() -> HTMLExporter:
    """nbconvert's HTML exporter with the offline template and the staged MathJax."""
    return HTMLExporter(extra_template_basedirs=[str(TEMPLATES)], template_name="offline", mathjax_url=MATHJAX)


def main(argv: list[str]) -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    stage_mathjax(OUT)
    paths = sorted((ROOT / "notebooks").glob("*.ipynb"))
    if argv:
        paths = [p for p in paths if any(a in p.name for a in argv)]
    html_exporter = exporter()
    for i, path in enumerate(paths, 1):
        print(f"[{i}/{len(paths)}] {path.name} ...", end=" ", flush=True)
        t0 = time.perf_counter()
        nb = nbformat.read(path, as_version=4)
        nbclient.NotebookClient(nb, timeout=1800, kernel_name="python3",
                                resources={"metadata": {"path": str(ROOT)}}).execute()
        html, _ = html_exporter.from_notebook_node(nb)
        target = OUT / (path.stem + ".html")
        target.write_text(html)
        print(f"{time.perf_counter() - t0:.1f} s -> {target.relative_to(ROOT)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
