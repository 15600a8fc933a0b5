"""The example of docs/your_own_plant.md (the README's "Your own plant" section) runs as printed."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parent.parent / "docs" / "your_own_plant.md"


def test_your_own_plant_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) == 1 and len(blocks[0].strip().splitlines()) <= 16
    exec(compile(blocks[0], str(DOC), "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("True")  # tracks y* = 2 at the end
    assert out[1] == "estimated over 299 steps True"  # the replay of the log gives the same estimates
