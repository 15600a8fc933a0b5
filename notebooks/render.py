"""Execute every notebook in full and write rendered HTML to build/notebooks/ (make notebooks)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import nbclient
import nbformat
from nbconvert import HTMLExporter

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "build" / "notebooks"


def main(argv: list[str]) -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    paths = sorted((ROOT / "notebooks").glob("*.ipynb"))
    if argv:
        paths = [p for p in paths if any(a in p.name for a in argv)]
    exporter = HTMLExporter()
    for i, path in enumerate(paths, 1):
        print(f"[{i}/{len(paths)}] {path.name} ...", end=" ", flush=True)
        t0 = time.perf_counter()
        nb = nbformat.read(path, as_version=4)
        nbclient.NotebookClient(nb, timeout=1800, kernel_name="python3",
                                resources={"metadata": {"path": str(ROOT)}}).execute()
        html, _ = exporter.from_notebook_node(nb)
        target = OUT / (path.stem + ".html")
        target.write_text(html)
        print(f"{time.perf_counter() - t0:.1f} s -> {target.relative_to(ROOT)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
