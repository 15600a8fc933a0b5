"""``symadapt paper``: the Section 5 example, Figures 1-3, trajectory CSV and summary JSON."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from .. import _outputs
from ..law import Variant
from ..paper import paper_example
from ..plotting import paper_figures
from ..results import SimulationResult
from ..simulation import simulate
from ._io import bounded_int, force_arg, non_negative_int, plan_outputs

# Tail length over which the ultimate bound (31) is compared, as in the summary.
TAIL = 20
# A V_t increase smaller than this (relative to V_0) is rounding, not an increase.
V_TOL = 1e-12
#: the largest --steps: the run, its CSV and its figures are held in memory (about 0.6 GB and two
#: minutes at 10**6 steps; 10**8 took 10 GB)
MAX_STEPS = 1_000_000
#: the files written into --out
OUTPUTS = ("fig1.png", "fig2.png", "fig3.png", "trajectory.csv", "summary.json")


def configure(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``symadapt paper`` to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("--out", required=True, type=Path,
                   help="directory for fig1-3.png, trajectory.csv, summary.json (required)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the PRBS start state and delta_t (default 0)")
    p.add_argument("--steps", type=bounded_int(MAX_STEPS), default=100,
                   help=f"horizon T, at most {MAX_STEPS} (default 100, as in the paper)")
    p.add_argument("--variant", choices=[v.value for v in Variant], default=Variant.CORRECTED.value,
                   help="law variant (default: corrected)")
    p.add_argument("--json", type=Path, default=None,
                   help="also write the summary JSON here (default: only DIR/summary.json)")
    force_arg(p)


def summarize(result: SimulationResult) -> dict:
    """The numbers the command prints: final estimates, tail error vs (31), min |b_t|, V_t.

    Parameters
    ----------
    result : SimulationResult
        A run of the Section 5 example.

    Returns
    -------
    dict
        The fields of ``summary.json`` that describe the run.
    """
    n = len(result.t)
    tail = slice(max(1, n - TAIL), n)
    eps_inf, D_inf = float(result.eps[-1]), float(result.D[-1])
    err = np.abs(result.e[tail])
    bound = eps_inf + D_inf * result.g[tail]
    out = {
        "status": result.status,
        "diverged_at": result.diverged_at,
        "steps": result.T,
        "final_estimate": {"theta": result.theta[-1].tolist(), "b": float(result.b[-1]),
                           "D": D_inf, "eps": eps_inf},
        "true_vector": None if result.true_vector is None else result.true_vector.tolist(),
        "tail_steps": int(err.size),
        "tail_max_abs_error": float(err.max()) if err.size else None,
        "tail_max_bound_eps_inf_plus_D_inf_g": float(bound.max()) if err.size else None,
        "tail_error_within_bound": bool(np.all(err <= bound)) if err.size else None,
        "min_abs_b": float(np.min(np.abs(result.b))),
    }
    if result.V is not None:
        tol = V_TOL * max(1.0, float(result.V[0]))
        out.update(V_0=float(result.V[0]), V_final=float(result.V[-1]),
                   V_increases=result.V_increases(tol), V_never_increased=result.V_increases(tol) == 0)
    return out


def run(args) -> int:
    """Run ``symadapt paper`` with parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments added by :func:`configure`.

    Returns
    -------
    int
        The exit code: 0 on success, 2 for a bad argument or input (one line on stderr).
    """
    variant = Variant(args.variant)
    t0 = time.perf_counter()
    plan, out = plan_outputs(args.out, OUTPUTS, force=getattr(args, "force", False),
                             json=args.json)  # checked before the computation
    ex = paper_example(seed=args.seed, steps=args.steps, variant=variant)
    result = simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    with plan.staged(out) as stage:  # drawn there, then moved into place: a link at a name is replaced
        figs = [plan.install(f, out / f.name) for f in paper_figures(result, stage)]
        trajectory = plan.install(result.to_csv(stage / "trajectory.csv"), out / "trajectory.csv")
    summary = dict(summarize(result), variant=variant.value, seed=args.seed,
                   figures=[str(f) for f in figs], trajectory=str(trajectory))
    text = json.dumps(summary, indent=2)
    written = [*figs, trajectory, _outputs.write_text(out / "summary.json", text)]
    if args.json is not None:
        _outputs.write_text(args.json, text)
    plan.done(*written)
    print_summary(summary, time.perf_counter() - t0,
                  f"Section 5 example, variant {summary['variant']}, seed {summary['seed']}: {summary['status']}")
    return 0


def print_summary(s: dict, seconds: float, title: str) -> None:
    """Print a run's summary (:func:`summarize` with ``figures`` and ``trajectory``) under ``title``.

    Parameters
    ----------
    s : dict
        The summary.
    seconds : float
        The time the command took.
    title : str
        The first line.
    """
    fe = s["final_estimate"]
    th = ", ".join(f"{v:.4f}" for v in fe["theta"])
    print(title)
    if s["true_vector"]:
        tv = s["true_vector"]
        print(f"  true      theta = {', '.join(f'{v:.4f}' for v in tv[:-3])}, b = {tv[-3]:.4f}, "
              f"D = {tv[-2]:.4f}, eps = {tv[-1]:.4f}")
    print(f"  estimated theta = {th}, b = {fe['b']:.4f}, D = {fe['D']:.4f}, eps = {fe['eps']:.4f}")
    if s["tail_max_abs_error"] is not None:
        verdict = "within" if s["tail_error_within_bound"] else "NOT within"
        print(f"  last {s['tail_steps']} steps: max |e_t| = {s['tail_max_abs_error']:.4g}, "
              f"{verdict} eps_inf + D_inf g_t (max {s['tail_max_bound_eps_inf_plus_D_inf_g']:.4g})  (31)")
    print(f"  min |b_t| = {s['min_abs_b']:.4g}  (12)")
    if "V_never_increased" in s:
        print(f"  V_t never increased: {s['V_never_increased']} ({s['V_increases']} increases; "
              f"V_0 = {s['V_0']:.4g}, V_T = {s['V_final']:.4g})  (27)-(28)")
    print(f"  wrote {', '.join(Path(f).name for f in s['figures'])}, trajectory.csv, summary.json "
          f"to {Path(s['trajectory']).parent}  ({seconds:.2f} s)")
