"""The estimator on recorded data from a plant you did not write: examples/recorded/plant_log.csv.

    python examples/estimate_recorded.py [OUT_DIR]      # default build/examples/recorded

The log (t, y, u; made by examples/recorded/make_data.py) comes from a plant outside symadapt.
The model chosen for it: phi(x) = [1, y_{t-1}, y_{t-2}] (the registry's ``polyc:1:2``), an
unknown gain b > 0, and unmodeled dynamics bounded by a constant, g_t = 1. The paper's law
learns theta, b and the bounds eps, D of what the model does not explain; RLS on the same
data for comparison. The same from the command line:

    symadapt estimate examples/recorded/plant_log.csv --basis polyc:1:2 --g 1 --initial 0,0,0,1,0,0 --out DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import symadapt as sa
from symadapt.baselines.laws import RLS
from symadapt.plotting import figures, save

DATA = Path(__file__).with_name("recorded") / "plant_log.csv"


def main(out: Path) -> int:
    log = np.genfromtxt(DATA, delimiter=",", names=True)
    y, u = log["y"], log["u"]
    g = np.ones_like(y)  # the modelling choice: |Delta_t| <= D * 1
    basis = sa.Basis.polynomial(1, N=2, constant=True)  # [1, y_{t-1}, y_{t-2}]
    initial = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]  # theta = 0, b = 1 (its sign known), D = eps = 0
    out.mkdir(parents=True, exist_ok=True)
    for law in (sa.AdaptiveLaw(basis.d), RLS(basis.d, forgetting=0.995)):
        est = sa.estimate_offline(basis, law, y, u, g, initial, name=f"recorded plant, {law.label} law")
        theta = ", ".join(f"{v:.3f}" for v in est.theta[-1])
        print(f"{law.label:6s} {est.status}: theta = [{theta}], b = {est.b[-1]:.3f}, D = {est.D[-1]:.3f}, "
              f"eps = {est.eps[-1]:.3f}; moved in {int(est.active.sum())} steps")
        est.to_csv(out / f"estimates_{law.label}.csv")
        for name, fig in zip(("data", "parameters", "bounds"), figures(est)):
            save(fig, out / f"{name}_{law.label}.png")
    # what the model explains: the one-step prediction error with the final estimate of the paper's law
    est = sa.estimate_offline(basis, sa.AdaptiveLaw(basis.d), y, u, g, initial)
    print(f"paper law: last 200 steps, max |ebar_t| = {np.abs(est.ebar[-200:]).max():.3f} "
          f"against the dead zone eps + D g = {est.eps[-1] + est.D[-1]:.3f}")
    print(f"wrote estimates and figures to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("build/examples/recorded")))
