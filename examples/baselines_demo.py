"""Fixed-gain linearized baselines against the adaptive law on the Section 5 example.

    python examples/baselines_demo.py [OUT_DIR]      # writes fixed_gain.png

Designs (pole placement, LQR with integral action, deadbeat) on the linearization at y* = 1
of the nominal model = the initial estimates (theta = 1.5, b = 0.5), and the LQR design on
the true model (oracle), all simulated on the true plant (theta = -0.5, b = 4) with the
Section 5 signals; the paper's law starts from the same nominal model.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import symadapt as sa
from symadapt.baselines import linearized as lz

THRESHOLD = 1e6  # |y| beyond this counts as diverged (the campaign default)


def main(out: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    ex = sa.paper_example(seed=0)
    runs = {"paper's law (adaptive)": ex.law}
    for design in lz.Design:
        runs[f"{design.value} (nominal model)"] = lz.design_controller(design, ex.plant, y_op=1.0, theta=[1.5],
                                                                      b=0.5)
    runs["lqr-integral (true model, oracle)"] = lz.design_controller(lz.Design.LQR_INTEGRAL, ex.plant, y_op=1.0)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ex.scenario.ystar, "k--", lw=1, label="y*")
    for name, law in runs.items():
        res = sa.simulate(ex.plant, law, ex.scenario, ex.initial)
        big = np.flatnonzero(np.abs(res.y) > THRESHOLD)  # as the campaigns count divergence
        if res.diverged_at is None and big.size == 0:
            status, tail = "ok", np.max(np.abs(res.e[-40:]))
        else:
            status = f"diverged at t = {res.diverged_at if big.size == 0 else int(big[0])}"
            tail = float("nan")
        print(f"{name:<36} {status:<22} tail max |e| {tail:.3g}")
        # diverging runs are drawn until they leave the axes (|y| > 15), then marked with x
        off = np.flatnonzero(np.abs(res.y) > 15) if status != "ok" else np.array([], dtype=int)
        n = res.y.size if off.size == 0 else int(off[0]) + 1
        (line,) = ax.plot(res.t[:n], np.clip(res.y[:n], -10, 15), lw=1.2, label=f"{name}: {status}")
        if off.size:
            ax.plot(res.t[n - 1], np.clip(res.y[n - 1], -10, 15), "x", ms=9, color=line.get_color())
    ax.set_ylim(-10, 15)  # the adaptive transient at t = 1..3 leaves the axes too (clipped)
    ax.set_xlabel("t")
    ax.set_ylabel("y_t")
    ax.set_title("Section 5 plant: fixed gains designed on the initial model vs adaptive")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "fixed_gain.png", dpi=110)
    plt.close(fig)
    print(f"wrote {out / 'fixed_gain.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("build/baselines")))
