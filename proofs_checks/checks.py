"""How each claim of :mod:`proofs_checks.claims` is decided: its check, ``check(claim, context) -> Finding``.

A check reads what it needs from the :class:`~proofs_checks.context.Context` (the law, the
model's plant and true bounds, the basis of the row, the z3 budget, ``quick``) and calls the
claim module that decides it (lyapunov, structure, gain_law, controller, ...); a reduction
and the Theorem read their premises through :func:`proofs_checks.findings.premises`. The claim
modules know nothing of claims or contexts: they take a law, a plant or a basis.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable

import symadapt as sa

from . import dimfree, gain_law, guard, reductions, structure, theorem, trajectories
from .context import Context
from .evidence import Claim, Finding, Method, Verdict, found
from .falsifier import check_worst_V
from .findings import premises
from .sector import sector_constants


def on_law(fn: Callable[..., Finding], *, timed: bool = True):
    """The check of a claim decided on the law's own Function: ``fn(law[, timeout_ms=])``."""

    def check(claim: Claim, ctx: Context) -> Finding:
        return fn(ctx.law, timeout_ms=ctx.timeout_ms) if timed else fn(ctx.law)

    return check


def _section5(claim: Claim, ctx: Context) -> None:
    """Refuse a model other than Section 5 for a claim of :data:`SECTION5_ONLY`."""
    if not ctx.is_section5:
        raise sa.ValidationError("model", f"the Section 5 example ({claim.id} is about its runs or law)",
                                 f"a model of the plant {ctx.plant.name}")


def _runs(ctx: Context) -> trajectories.Runs:
    runs, steps = ((trajectories.QUICK_RUNS, trajectories.QUICK_STEPS) if ctx.quick
                   else (trajectories.TRAJ_RUNS, trajectories.TRAJ_STEPS))
    return trajectories.simulate_runs(ctx.law, runs=runs, steps=steps)


def on_runs(fn: Callable[[trajectories.Runs], Finding]):
    """The check of a trajectory claim: ``fn`` on the law's simulated runs (timed with them)."""

    def check(claim: Claim, ctx: Context) -> Finding:
        _section5(claim, ctx)
        t0 = time.perf_counter()
        return replace(fn(_runs(ctx)), seconds=time.perf_counter() - t0)

    return check


def reduced(fn: Callable[[trajectories.Runs], Finding]):
    """The check of a trajectory claim decided by reduction to its premises
    (:func:`proofs_checks.reductions.reduce`), the runs' ``fn`` as the cross-check."""

    def check(claim: Claim, ctx: Context) -> Finding:
        _section5(claim, ctx)
        t0 = time.perf_counter()
        finding = reductions.reduce(claim.id, ctx.law, fn(_runs(ctx)), premises(claim, ctx),
                                    timeout_ms=ctx.timeout_ms)
        return replace(finding, seconds=time.perf_counter() - t0)

    return check


def every_d(twin: Claim, ctx: Context) -> Finding:
    """The check of an every-:math:`d` twin (:func:`proofs_checks.dimfree.check`): a proved finding's
    :math:`d` lists the :math:`d` where the law's graph was checked ("1-5,8"); any other verdict is about
    "any" :math:`d`."""
    finding, dims = dimfree.check_dims(twin.of.every_d.scalar, ctx.law, timeout_ms=ctx.timeout_ms)
    return replace(finding, d=dimfree.dims_label(dims) if dims else "any")


def monte_carlo(claim: Claim, ctx: Context) -> Finding:
    r"""``gain-uniform`` on the Section 5 runs: :math:`\min_t |b_t|` and :math:`\min_t |b_t| / |b_{t-1}|` on Monte
    Carlo runs (:func:`proofs_checks.gain_law.observed_min_b`; fewer, shorter runs with ``quick``)."""
    _section5(claim, ctx)
    runs, steps = ((gain_law.MC_QUICK_RUNS, gain_law.MC_QUICK_STEPS) if ctx.quick
                   else (gain_law.MC_RUNS, gain_law.MC_STEPS))
    return gain_law.observed_min_b(ctx.law, runs=runs, steps=steps)


def worst_run(claim: Claim, ctx: Context) -> Finding:
    """``worst-28`` on the Section 5 plant: the falsifier's worst run of ``v-increase``
    (:func:`proofs_checks.falsifier.check_worst_V`; the smaller search with ``quick``)."""
    _section5(claim, ctx)
    return check_worst_V(ctx.law, quick=ctx.quick)


def on_plant(fn: Callable[[Context], Finding]):
    """The check of a claim about the model's plant (its output expression and true bounds);
    not checkable when z3 cannot take the plant's expression."""

    def check(claim: Claim, ctx: Context) -> Finding:
        from symadapt.symbolic import UnsupportedOperationError

        t0 = time.perf_counter()
        try:
            return fn(ctx)
        except UnsupportedOperationError as exc:
            return found(t0, Method.NONE, Verdict.NOT_CHECKABLE, detail=f"the plant's expression: {exc}")

    return check


def compat(ctx: Context) -> Finding:
    """``compat-14`` on the model's plant: the true vector satisfies (14) within the model's true bounds
    (:func:`proofs_checks.structure.check_compat_bounds`)."""
    eps, D = ctx.bounds
    return structure.check_compat_bounds(ctx.plant, eps_bound=eps, D_bound=D, eps=eps, D=D, timeout_ms=ctx.timeout_ms)


def bound10(ctx: Context) -> Finding:
    """``bound-10`` on the model's plant: the control (9) at the true parameters meets (10), with the
    control hook of the law checked (:func:`proofs_checks.structure.check_bound10`)."""
    eps, D = ctx.bounds
    return structure.check_bound10(ctx.plant, ctx.plant_law(), eps=eps, D=D, timeout_ms=ctx.timeout_ms)


def bound32(ctx: Context) -> Finding:
    """``bound-32`` on the model's plant: (32) per step with the coefficient the plant gives
    (:func:`proofs_checks.structure.check_bound32`)."""
    eps, D = ctx.bounds
    return structure.check_bound32(ctx.plant, eps=eps, D=D, timeout_ms=ctx.timeout_ms)


def assumptions(claim: Claim, ctx: Context) -> Finding:
    r"""``assume-g`` on the Section 5 plant: what fails without :math:`g_t \ge 0`
    (:func:`proofs_checks.structure.check_assumptions`)."""
    _section5(claim, ctx)
    eps, D = ctx.bounds
    return structure.check_assumptions(ctx.plant_law(), ctx.plant, eps=eps, D=D, timeout_ms=ctx.timeout_ms)


def sector(claim: Claim, ctx: Context) -> Finding:
    """``sector-5`` on the basis of the row: the constants of (5) and their evidence
    (:func:`proofs_checks.sector.sector_constants`)."""
    return sector_constants(ctx.the_basis).evidence


def controller_11(claim: Claim, ctx: Context) -> Finding:
    r"""controller-11 on the free step (every basis), and on a basis: with (iv), :math:`\phi` defined for
    every :math:`x`."""
    if ctx.subject == "basis":
        return guard.check_guard(ctx.law, basis=ctx.the_basis, timeout_ms=ctx.timeout_ms)
    return guard.check_guard(ctx.law, timeout_ms=ctx.timeout_ms)


def theorem_1(claim: Claim, ctx: Context) -> Finding:
    """theorem-1 on the context's model (its own runs and scenario; the paper's on Section 5),
    its premises through :func:`~proofs_checks.findings.premises` (timed with them)."""
    t0 = time.perf_counter()
    rows = premises(claim, ctx)
    if ctx.is_section5:
        out = theorem.check_section5(ctx.plant_law(), rows=rows, model=ctx.model, quick=ctx.quick,
                                     timeout_ms=ctx.timeout_ms)
    else:
        out = theorem.check_model(ctx.model_of_law(), rows=rows, quick=ctx.quick, timeout_ms=ctx.timeout_ms)
    return replace(out, seconds=time.perf_counter() - t0)


__all__ = ["assumptions", "bound10", "bound32", "compat", "controller_11", "every_d", "monte_carlo", "on_law",
           "on_plant", "on_runs", "reduced", "sector", "theorem_1", "worst_run"]
