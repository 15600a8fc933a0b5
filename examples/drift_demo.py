"""Parameter drift without a dead zone: 1e6 steps, Section 5 plant, y* = 0, v_t the 10-bit
PRBS of amplitude 0.5 (bounded, the regressor is not persistently exciting), Delta = 0.

    python examples/drift_demo.py [OUT_DIR]      # writes drift.png and frozen_poles.png

Prints the running max of ||[theta_t, b_t]|| at t = 1e3 .. 1e6 for each law.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import symadapt as sa
from symadapt.baselines import linearized as lz
from symadapt.baselines.laws import RLS, FixedDeadZone, NormalizedGradient, SigmaModification
from symadapt.campaign.signals import prbs_period
from symadapt.longrun import simulate_long

T = 1_000_000
INIT = [1.5, 0.5, 0.0, 0.0]


def main(out: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    out.mkdir(parents=True, exist_ok=True)
    plant = sa.Plant(theta=[-0.5], b=4.0, basis=sa.Basis.paper())
    v = 0.5 * np.take(prbs_period(10), np.arange(17, 17 + T + 1), mode="wrap")
    z = np.zeros(T + 1)
    sc = sa.Scenario(ystar=z, v=v, Delta=z, g=z, eps_bound=0.5, D_bound=0.0, name="regulation")
    laws = {
        "paper (15)-(25)": sa.AdaptiveLaw(1),
        "normalized gradient (no dead zone)": NormalizedGradient(1),
        "fixed dead zone (true eps)": FixedDeadZone(1, eps_bound=0.5, D_bound=0.0),
        "sigma-modification 0.01": SigmaModification(1, reference=INIT[:2], sigma=0.01),
        "RLS": RLS(1),
    }
    fig, ax = plt.subplots(figsize=(7, 4))
    print(f"{'law':<36} " + " ".join(f"{'t=1e' + str(k):>9}" for k in range(3, 7)))
    grad_traj = None
    for name, law in laws.items():
        res = simulate_long(plant, law, sc, INIT, segment=100_000, every=1000)
        run_max = res.running_max_norm()
        style = dict(lw=2.5, ls="--", zorder=5) if isinstance(law, sa.AdaptiveLaw) else dict(lw=1.2)
        ax.loglog(res.t_end, run_max, label=name, **style)
        print(f"{name:<36} " + " ".join(f"{run_max[10 ** k // 1000 - 1]:9.3g}" for k in range(3, 7)))
        if isinstance(law, NormalizedGradient):
            grad_traj = res
    t = np.array([1e4, 1e6])
    ax.loglog(t, 16.2 * np.sqrt(t / 1e5), "k:", lw=0.8, label="~ sqrt(t)")
    ax.set_xlabel("t")
    ax.set_ylabel(r"$\max_{s \leq t} \, \|[\theta_s, b_s]\|$")
    # plain numbers on the norm axis, which spans little more than a decade: 2, 3, 5, 10, 20, ...
    plain = FuncFormatter(lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "1235" else "")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain)
    ax.set_title("drift under a bounded PRBS disturbance, y* = 0 (not PE)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "drift.png", dpi=110)
    plt.close(fig)
    # frozen-parameter poles with the Section 5 run's estimate trajectory
    ex = sa.paper_example()
    res = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    lz.plot_frozen_poles(ex.plant, np.linspace(-2, 3, 120), np.linspace(0.1, 6, 120), ystar=1.0,
                         path=out / "frozen_poles.png", trajectory=res.estimate[:, :2])
    print(f"wrote {out / 'drift.png'}, {out / 'frozen_poles.png'}")
    return 0 if grad_traj is not None else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("build/drift")))
