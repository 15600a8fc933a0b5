"""Print the Markdown tables of docs/results.md from a `symadapt compare` output directory.

    symadapt compare --runs 100 --steps 300 --out build/compare
    python examples/results_tables.py build/compare
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

DETAIL = [("rms_e", "RMS e"), ("tail_max_e", "tail max e"), ("tail_ratio", "tail / (eps_T + D_T g_t) (31)"),
          ("tail_ratio_true", "tail / (eps + D g_t) (10)"), ("final_param_error", "final param err"),
          ("max_norm", "max norm"), ("min_abs_b", "min abs b"), ("max_abs_u", "max abs u"),
          ("V_increases", "V increases")]


def main(out: Path) -> int:
    print((out / "tables.md").read_text().split("\n**plant b=+4**: rms_e")[0])
    cells = json.loads((out / "summary.json").read_text())["cells"]
    laws = list(dict.fromkeys(c["law"] for c in cells))
    for plant, scen in (("b=+4", "section5"), ("b=+0.2", "section5")):
        print(f"\n**plant {plant}, scenario {scen}**: medians over the runs of each cell (diverged runs "
              "excluded; '-' = all runs diverged, or the ratio (31) is undefined: the law learns no eps, D)\n")
        print("| law | " + " | ".join(h for _, h in DETAIL) + " |")
        print("|---|" + "---|" * len(DETAIL))
        for law in laws:
            (c,) = [x for x in cells if x["plant"] == plant and x["scenario"] == scen and x["law"] == law]
            vals = ["-" if c[k]["median"] is None else f"{c[k]['median']:.3g}" for k, _ in DETAIL]
            print(f"| {law} | " + " | ".join(vals) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "build/compare")))
