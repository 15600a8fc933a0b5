"""Write plant_log.csv: a log of a plant that is not a symadapt model (the data of examples/estimate_recorded.py).

    python examples/recorded/make_data.py [PATH]      # default: plant_log.csv next to this file

The "lab" plant below is simulated with plain NumPy, outside symadapt, and is not in the span
of the basis the estimation example fits (a constant and two lags): the tanh term is model
mismatch, which the estimator's dead zone has to absorb. The log holds what a data logger
records, t, y and u, rounded to 6 decimals. u is an identification experiment: random levels
held for 10 to 30 steps. Seeded: the file is the same on every run.

    y_t = 0.2 + 0.6 y_{t-1} + 0.3 tanh(y_{t-1}) - 0.1 y_{t-2} + 1.5 u_{t-1} + v_t,   |v_t| <= 0.05
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

STEPS = 800
SEED = 12


def lab_plant(steps: int = STEPS, seed: int = SEED) -> tuple[np.ndarray, np.ndarray]:
    """The recorded outputs y_0..y_T and inputs u_0..u_T of the lab plant (y_{-1} = y_0 = 0)."""
    rng = np.random.default_rng(seed)
    u = np.empty(steps + 1)
    t = 0
    while t <= steps:  # random levels held for 10 to 30 steps
        hold = int(rng.integers(10, 31))
        u[t:t + hold] = rng.uniform(-0.6, 0.6)
        t += hold
    y = np.zeros(steps + 1)
    for t in range(1, steps + 1):
        y_prev2 = y[t - 2] if t >= 2 else 0.0
        y[t] = (0.2 + 0.6 * y[t - 1] + 0.3 * np.tanh(y[t - 1]) - 0.1 * y_prev2 + 1.5 * u[t - 1]
                + rng.uniform(-0.05, 0.05))
    return np.round(y, 6), np.round(u, 6)


def main(path: Path) -> int:
    y, u = lab_plant()
    with path.open("w") as fh:
        fh.write("t,y,u\n")
        for t, (yt, ut) in enumerate(zip(y, u)):
            fh.write(f"{t},{yt:.6f},{ut:.6f}\n")
    print(f"wrote {path} ({len(y)} rows: t, y, u)")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("plant_log.csv")))
