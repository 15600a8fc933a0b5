"""The claim registry: one :class:`~proofs_checks.evidence.Claim` record per claim id, with
its equations, statement, the code it checks, the expected verdict per law variant and the
check that decides it; the errata of the printed paper; :func:`run_claim`.

``run_all`` (proofs_checks/__init__.py) walks :data:`CLAIMS`; docs/equations.md is checked
against it by tests/test_proofs_equations_doc.py. The claim modules know nothing of this
table: each check receives its claim record and builds its result from it.
"""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial
from typing import Callable

import symadapt as sa
from symadapt import Variant

from . import (
    _limits,
    _smt,
    controller,
    dimfree,
    floating,
    gain_policy,
    identity,
    lyapunov,
    reductions,
    structure,
    theorem,
    trajectories,
)
from .errata import ERRATA, Erratum  # noqa: F401 (re-exported)
from .evidence import Claim, Context, Expect, Finding, Result, Verdict, variant_name
from .falsifier import check_worst_V
from .sector import sector_constants

C, PDZ, PN, P = Variant.CORRECTED, Variant.PRINTED_DEAD_ZONE, Variant.PRINTED_NORMALIZATION, Variant.PRINTED
_H, _R, _I = Expect.HOLD, Expect.REFUTE, Expect.INFO
ALL_HOLD = {C: _H, PDZ: _H, PN: _H, P: _H}
#: the variant column of the claims about the Section 5 plant rather than a law
PLANT = "section 5 plant"


# -- adapters: (claim, law, ctx) -> Result over the claim modules' findings ------------------
def _on_law(fn: Callable[..., Finding], *, timed: bool = True):
    """The check of a claim decided on the law's own Function: ``fn(law[, timeout_ms=])``."""

    def check(claim: Claim, law, ctx: Context) -> Result:
        finding = fn(law, timeout_ms=ctx.timeout_ms) if timed else fn(law)
        return claim.law_result(finding, law, ctx)

    return check


def _on_runs(fn: Callable[[trajectories.Runs], Finding]):
    """The check of a trajectory claim: ``fn`` on the law's simulated runs (timed with them)."""

    def check(claim: Claim, law, ctx: Context) -> Result:
        t0 = time.perf_counter()
        runs, steps = ((trajectories.QUICK_RUNS, trajectories.QUICK_STEPS) if ctx.quick
                       else (trajectories.TRAJ_RUNS, trajectories.TRAJ_STEPS))
        finding = fn(trajectories.simulate_runs(law, runs=runs, steps=steps))
        return claim.law_result(replace(finding, seconds=time.perf_counter() - t0), law, ctx)

    return check


def _reduced(fn: Callable[[trajectories.Runs], Finding]):
    """The check of a trajectory claim decided by reduction to the per-step proofs
    (:func:`proofs_checks.reductions.reduce`), the runs' ``fn`` as the cross-check."""

    def check(claim: Claim, law, ctx: Context) -> Result:
        t0 = time.perf_counter()
        runs, steps = ((trajectories.QUICK_RUNS, trajectories.QUICK_STEPS) if ctx.quick
                       else (trajectories.TRAJ_RUNS, trajectories.TRAJ_STEPS))
        finding = reductions.reduce(claim.id, law, fn(trajectories.simulate_runs(law, runs=runs, steps=steps)),
                                    timeout_ms=ctx.timeout_ms)
        return claim.law_result(replace(finding, seconds=time.perf_counter() - t0), law, ctx)

    return check


def _any_d(kind: str):
    """The check of a dimension-free claim (:func:`proofs_checks.dimfree.check`): a proved row's d column
    lists the d where the law's graph was checked ("1-5,8"); any other verdict is about "any" d."""

    def check(claim: Claim, law, ctx: Context) -> Result:
        finding, dims = dimfree.check_dims(kind, law, timeout_ms=ctx.timeout_ms)
        d = dimfree.dims_label(dims) if dims else "any"
        return claim.result(finding, variant=variant_name(law), d=d, expected=ctx.expected)

    return check


def _monte_carlo(claim: Claim, law, ctx: Context) -> Result:
    runs, steps = ((gain_policy.MC_QUICK_RUNS, gain_policy.MC_QUICK_STEPS) if ctx.quick
                   else (gain_policy.MC_RUNS, gain_policy.MC_STEPS))
    return claim.law_result(gain_policy.observed_min_b(law, runs=runs, steps=steps), law, ctx)


def _worst(claim: Claim, law, ctx: Context) -> Result:
    return claim.law_result(check_worst_V(law, quick=ctx.quick), law, ctx)


def _compat(claim: Claim, law, ctx: Context) -> Result:
    ex = sa.paper_example(seed=0)
    s = ex.scenario
    finding = structure.check_compat_bounds(ex.plant, eps_bound=s.eps_bound, D_bound=s.D_bound, eps=s.eps_bound,
                                            D=s.D_bound, timeout_ms=ctx.timeout_ms)
    return claim.result(finding, variant=PLANT, d=ex.plant.d, expected=ctx.expected)


def _plant_law(law) -> sa.EstimatorLaw:
    """The law of a claim about the Section 5 plant (d = 1): the law given, never another."""
    if law.d != 1:
        raise sa.ValidationError("law", "a d = 1 law (the claim is about the Section 5 plant)", f"d = {law.d}")
    return law


def _bound10(claim: Claim, law, ctx: Context) -> Result:
    ex = sa.paper_example(seed=0)
    s = ex.scenario
    finding = structure.check_bound10(ex.plant, _plant_law(law), eps=s.eps_bound, D=s.D_bound,
                                      timeout_ms=ctx.timeout_ms)
    return claim.result(finding, variant=PLANT, d=ex.plant.d, expected=ctx.expected)


def _bound32(claim: Claim, law, ctx: Context) -> Result:
    ex = sa.paper_example(seed=0)
    s = ex.scenario
    finding = structure.check_bound32(ex.plant, eps=s.eps_bound, D=s.D_bound, timeout_ms=ctx.timeout_ms)
    return claim.result(finding, variant=PLANT, d=ex.plant.d, expected=ctx.expected)


def _assumptions(claim: Claim, law, ctx: Context) -> Result:
    ex = sa.paper_example(seed=0)
    s = ex.scenario
    finding = structure.check_assumptions(_plant_law(law), ex.plant, eps=s.eps_bound, D=s.D_bound,
                                          timeout_ms=ctx.timeout_ms)
    return claim.law_result(finding, law, ctx)


def _sector_result(claim: Claim, basis: sa.Basis, expected: Expect) -> Result:
    finding = sector_constants(basis).evidence
    return claim.result(finding, variant=f"basis {basis.name}", d=basis.d, expected=expected)


def _sector(claim: Claim, law, ctx: Context) -> Result:
    return _sector_result(claim, sa.paper_example(seed=0).plant.basis, ctx.expected)


def _theorem(claim: Claim, law, ctx: Context) -> Result:
    finding = theorem.check_section5(_plant_law(law), row=partial(run_claim, timeout_ms=ctx.timeout_ms),
                                     quick=ctx.quick, timeout_ms=ctx.timeout_ms)
    return claim.law_result(finding, law, ctx)


_LAW = "symadapt/law/adaptive.py AdaptiveLaw.expressions"
_GAIN = "symadapt/gain.py GainPolicy.expression (the law's policy)"
_RUNS = "symadapt/simulation.py simulate_batch"
_ANY = ("; for every d: z3 on the scalars (ebar, n, ||chi||^2, g, D, eps, D*, eps*, gamma), the law's graph "
        "checked to be p + kappa w at d = 1-5, 8 and its own d (the d column lists them; other d not checked)")
_GUARD = "symadapt/gain.py SingularityAvoidingGain.accepts, GainPolicy.guard; symadapt/law/adaptive.py"

CLAIMS: tuple[Claim, ...] = (
    Claim(
        "sector-5",
        ("(5)", "(C1)", "(C2)"),
        "||phi(x)|| <= k1||x|| + k0; growth exponent",
        "symadapt/basis.py Basis.expr",
        per_d=False,
        expect={C: _H},
        check=_sector,
    ),
    Claim(
        "compat-14",
        ("(3)", "(4)", "(6)", "(7)", "(14)"),
        "true theta~0 satisfies (14) when (6),(7) hold; close to a tautology ((14) is (3) with (6), (7) "
        "substituted): what is checked is the plant's own output expression, with g_t >= 0 and delta_t <= D",
        "symadapt/plant.py Plant.output_expression",
        per_d=False,
        expect={C: _H},
        check=_compat,
    ),
    Claim(
        "bound-10",
        ("(8)", "(9)", "(10)"),
        "known theta, b: |e_t| <= eps + D g_t for every t (well-posed (10)); close to a tautology (with (9), "
        "e_t = -(v_t + Delta_t)): what is checked is the law's control hook at the true parameters",
        "symadapt/controller.py control_expression",
        per_d=False,
        expect={C: _H},
        check=_bound10,
    ),
    Claim(
        "controller-11",
        ("(11)", "(12)"),
        "the guard of (11) acts only at b_t = 0: singular iff b_t = 0, else u_t b_t = y* - theta_t^T phi(x_t); "
        "divisors nonzero (Controller step and init Functions); with actuator limits (lo, hi, du_max) = "
        "(-2, 3, 0.5): u_t = clip((11), max(lo, u_{t-1} - du_max), min(hi, u_{t-1} + du_max))",
        "symadapt/law/terms.py certainty_equivalence; symadapt/controller.py Controller",
        per_d=True,
        expect=ALL_HOLD,
        check=_on_law(controller.check_guard),
    ),
    Claim(
        "projection-20",
        ("(13)", "(16)", "(17)", "(19)", "(20)", "(21)", "(22)", "(23)", "(24)"),
        "update = gamma-relaxed orthogonal projection onto the (14) half-space at time t",
        _LAW,
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_on_law(structure.check_projection),
    ),
    Claim(
        "projection-20-any",
        ("(13)", "(16)", "(17)", "(19)", "(20)", "(21)", "(22)", "(23)", "(24)"),
        "update = gamma-relaxed orthogonal projection onto the (14) half-space at time t, for every d: kappa = gamma "
        "max(|ebar| - D0, 0)/||w||^2 over the scalars, and the law's graph checked to be p + kappa w at d = 1-5, 8 and "
        "its own d",
        _LAW,
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_any_d("projection-20"),
    ),
    Claim(
        "lyapunov-27a",
        ("(26)", "(27)"),
        "V_t - V_{t-1} <= -gamma_t(2-gamma_t) f0^2/N_t",
        _LAW,
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_on_law(partial(lyapunov.check, "lyapunov-27a")),
    ),
    Claim(
        "lyapunov-27a-any",
        ("(26)", "(27)"),
        "V_t - V_{t-1} <= -gamma_t(2-gamma_t) f0^2/N_t" + _ANY,
        _LAW,
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_any_d("lyapunov-27a"),
    ),
    Claim(
        "lyapunov-27b",
        ("(25)", "(27)"),
        "V_t - V_{t-1} <= -gamma_min(2-gamma_max) f0^2/N_t",
        "symadapt/law/adaptive.py + symadapt/gain.py",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_on_law(partial(lyapunov.check, "lyapunov-27b")),
    ),
    Claim(
        "lyapunov-27b-any",
        ("(25)", "(27)"),
        "V_t - V_{t-1} <= -gamma_min(2-gamma_max) f0^2/N_t" + _ANY,
        "symadapt/law/adaptive.py + symadapt/gain.py",
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_any_d("lyapunov-27b"),
    ),
    Claim(
        "lyapunov-28",
        ("(28)",),
        "V_t <= V_{t-1}",
        _LAW,
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_on_law(partial(lyapunov.check, "lyapunov-28")),
    ),
    Claim(
        "lyapunov-28-any",
        ("(28)",),
        "V_t <= V_{t-1}" + _ANY,
        _LAW,
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_any_d("lyapunov-28"),
    ),
    Claim(
        "lyapunov-identity",
        ("(26)", "(27)"),
        "exact identity for V_t - V_{t-1} (sympy); implies (27a) when the extra terms vanish",
        _LAW,
        per_d=True,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
        check=_on_law(identity.check_identity, timed=False),
    ),
    Claim(
        "lyapunov-exact",
        ("(17)", "(27)", "(28)"),
        "(27a) <=> ||w||^2 <= N_t; (28) <=> gamma||w||^2 <= 2N_t",
        _LAW,
        per_d=True,
        expect={C: _H, PN: _H},
        check=_on_law(lyapunov.check_exact_condition),
    ),
    Claim(
        "gain-25",
        ("(25)",),
        "the declared 0 < gamma_min <= gamma_max < 2, and gamma_min <= gamma_t <= gamma_max: on the law, and on the "
        "policy alone at its parameters and over its declared parameter domain",
        _GAIN,
        per_d=True,
        expect=ALL_HOLD,
        check=_on_law(gain_policy.check_range),
    ),
    Claim(
        "gain-12",
        ("(11)", "(12)"),
        "b_{t-1} != 0 -> |b_t| >= rho|b_{t-1}|, b_t != 0: on the law, and on the policy alone (its guard "
        "never acting) at its parameters and over its declared parameter domain",
        _GAIN,
        per_d=True,
        expect=ALL_HOLD,
        check=_on_law(gain_policy.check_b_ratio),
    ),
    Claim(
        "gain-nearest",
        ("(25)",),
        "gamma_t is the admissible gain nearest to nominal: no gamma in [gamma_min, gamma_max] with "
        "|b_{t-1} + gamma c_t| >= r |b_{t-1}| (r the declared selection ratio) is nearer; the law feeds its policy "
        "b_{t-1}, c_t",
        _GAIN,
        per_d=True,
        expect=ALL_HOLD,
        check=_on_law(gain_policy.check_nearest),
    ),
    Claim(
        "gain-12-fp64",
        ("(12)",),
        "IEEE binary64 (CasADi, double C): every finite b_{t-1} != 0 (subnormal included), any other input -> "
        "b_t != 0 and |b_t| >= rho|b_{t-1}| exactly; z3 floating point on the guard's operations, structure "
        "checked on the law's graph (a law without the guard: its graph searched in the format)",
        _GUARD,
        per_d=True,
        expect=ALL_HOLD,
        check=_on_law(partial(floating.check, precision="fp64"), timed=False),
    ),
    Claim(
        "gain-12-fp32",
        ("(12)",),
        "IEEE binary32 (float C build): the same as gain-12-fp64 with the guard's constants rounded to float",
        _GUARD,
        per_d=True,
        expect=ALL_HOLD,
        check=_on_law(partial(floating.check, precision="fp32"), timed=False),
    ),
    Claim(
        "gain-uniform",
        ("(12)",),
        "along Monte Carlo runs |b_t| >= rho |b_{t-1}| and b_t != 0 (observed); min |b_t| reported "
        "(no uniform bound guaranteed)",
        _RUNS,
        per_d=False,
        expect={C: _H},
        check=_monte_carlo,
    ),
    Claim(
        "gain-no-uniform",
        ("(12)", "(25)"),
        "the policy alone gives a uniform bound |b_t| >= c > 0 (refuted by an input sequence)",
        _GAIN,
        per_d=False,
        expect={C: _R},
        check=_on_law(gain_policy.no_uniform_bound, timed=False),
    ),
    Claim(
        "assume-g",
        ("(7)", "(15)", "(23)", "(24)"),
        "the results hold without g_t >= 0 (which the paper never states): refuted (lemma-a-step, compat-14); "
        "delta_t >= 0 is not needed",
        "symadapt/law/adaptive.py; symadapt/plant.py Plant.output_expression",
        per_d=False,
        expect={C: _R},
        check=_assumptions,
    ),
    Claim(
        "lemma-a-step",
        ("(15)", "(23)", "(24)"),
        "D_t >= D_{t-1}, eps_t >= eps_{t-1}",
        _LAW,
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _H, P: _R},
        check=_on_law(structure.check_monotone),
    ),
    Claim(
        "lemma-a",
        ("(23)", "(24)", "Lemma a)"),
        "D_t, eps_t non-decreasing and bounded by D*+sqrt(V_0), eps*+sqrt(V_0): by induction from compat-14, "
        "lemma-a-step, lyapunov-28 (exact arithmetic); convergence follows (bounded monotone sequences; not "
        "machine-checked); runs as cross-check",
        _RUNS,
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
        check=_reduced(trajectories.check_lemma_a),
    ),
    Claim(
        "lemma-b",
        ("(29)", "Lemma b)"),
        "sum_{t<=N} f0^2/N_t <= V_0/(gamma_min(2-gamma_max)) for every N: telescoping (27b) (compat-14, "
        "lyapunov-27b, gain-25); runs as cross-check",
        _RUNS,
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
        check=_reduced(trajectories.check_lemma_b),
    ),
    Claim(
        "traj-28",
        ("(28)",),
        "V_t <= V_{t-1} at every step of every trajectory: lyapunov-28 at each step (compat-14); runs (G = 1 "
        "and G = 3) as cross-check",
        _RUNS,
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
        check=_reduced(trajectories.check_V_traj),
    ),
    Claim(
        "worst-28",
        ("(28)",),
        "V_t <= V_{t-1} on the worst admissible closed-loop run a search finds (Section 5 plant, G = 3, b_0 = 4; "
        "Monte Carlo, then IPOPT on the loop unrolled from its step Function, every optimum re-simulated): a "
        "search, not a proof",
        "proofs_checks/falsifier.py falsify",
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
        check=_worst,
    ),
    Claim(
        "ratio-30",
        ("(29)", "(30)"),
        "f0^2/N_t -> 0 in the form #{t <= N: f0^2/N_t > eta} <= V_0/(gamma_min(2-gamma_max) eta) for every eta, N: "
        "from (29) by induction; says nothing about (35) f0 -> 0",
        _RUNS,
        per_d=False,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
        check=_reduced(trajectories.check_ratio),
    ),
    Claim(
        "fit-34",
        ("(32)", "(33)", "(34)"),
        "a finite-run fit, not a proof: smallest C5, C6 (C3, C4) with ||chi_{t-1}|| <= C5 max|f0| + C6 "
        "(C3 max|e| + C4) on T/2 and T; C6 = 0 fits; says nothing about t -> inf",
        _RUNS,
        per_d=False,
        expect={C: _I, PDZ: _I, PN: _I, P: _I},
        check=_on_runs(trajectories.check_linear_bound),
    ),
    Claim(
        "bound-32",
        ("(3)", "(32)"),
        "per step |b||u_{t-1}| <= |y_t| + sum|theta_i||phi_i(x_{t-1})| + eps + D g_t (coefficient 1/|b| on "
        "max|y|); the printed coefficient 1 fails for |b| < 1 whatever C1, C2",
        "symadapt/plant.py Plant.output_expression",
        per_d=False,
        expect={C: _H},
        check=_bound32,
    ),
    Claim(
        "ultimate-step",
        ("(15)", "(21)", "(31)"),
        "|ebar| - eps' - D' g <= f0 for eps' >= eps, D' >= D",
        _LAW,
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _H, P: _R},
        check=_on_law(structure.check_ultimate_step),
    ),
    Claim(
        "ultimate-31",
        ("(31)", "(11)", "(16)", "(35)"),
        "(35) => (31): if f0_t -> 0 then limsup_t (|e_t| - eps_inf - D_inf g_t) <= 0 (well-posed (31)); from "
        "ultimate-step, lemma-a-step, controller-11; (35) itself is not proved; tail excess on runs reported",
        _RUNS,
        per_d=False,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
        check=_reduced(trajectories.check_ultimate),
    ),
    Claim(
        "theorem-1",
        ("Theorem", "(31)", "(33)", "(35)"),
        "y_t, u_t bounded on every trajectory: M_t = max|e_tau| rises above A at most K = V_0/(k eta) times "
        "(explicit A, K); (35) f0_t -> 0 and (31); every inference z3 over scalars from proved rows "
        "(proofs_checks/theorem.py); A, K checked on Monte Carlo and falsifier runs; the bound is per trajectory",
        "proofs_checks/theorem.py; symadapt/law/adaptive.py; symadapt/plant.py",
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
        check=_theorem,
    ),
)

BY_ID = {c.id: c for c in CLAIMS}

# Equations without a check of their own, with the reason (docs/equations.md lists them)
NOT_CHECKED = {
    "(1)": "plant definition: symadapt/plant.py Plant.output_expression (used by compat-14, bound-10)",
    "(2)": "model definition: symadapt/basis.py, symadapt/plant.py (theta^T phi)",
    "(18)": "regressor definition: symadapt/controller.py Controller.expressions (used by trajectories)",
}


def run_claim(
    claim: Claim | str,
    law: sa.EstimatorLaw,
    *,
    quick: bool = False,
    expected: Expect | None = None,
    timeout_ms: int | None = None,
) -> Result:
    """Check one claim for one law (any law, including deliberately broken ones).

    Parameters
    ----------
    claim : Claim or str
        The claim record or its id.
    law : symadapt.EstimatorLaw
        The law checked: an AdaptiveLaw of any variant, a baseline, a user's own law.
    quick : bool
        Shorter trajectories and Monte Carlo runs.
    expected : Expect, optional
        What the verdict must be; default the registry's expectation for the law's
        variant (Expect.INFO for a law without a variant).
    timeout_ms : int, optional
        The z3 per-query budget (default ``_smt.QUERY_TIMEOUT_MS``), enforced as the
        deterministic resource limit ``rlimit = _limits.RLIMIT_PER_MS x timeout_ms``: the verdict
        does not depend on the machine's load.

    Returns
    -------
    Result

    Raises
    ------
    symadapt.ValidationError
        An unknown claim id (naming ``claim``); a claim about a gain policy for a law
        without one, or a trajectory claim for d != 1 (naming ``law``).
    symadapt.ParameterTypeError
        ``law`` is not an EstimatorLaw.
    """
    if isinstance(claim, str):
        if claim not in BY_ID:
            raise sa.ValidationError("claim", f"one of {sorted(BY_ID)}", claim)
        claim = BY_ID[claim]
    if not isinstance(law, sa.EstimatorLaw):
        raise sa.ParameterTypeError("law", "a symadapt.EstimatorLaw (an AdaptiveLaw, a baseline, your own)", law)
    ctx = Context(timeout_ms=timeout_ms or _smt.QUERY_TIMEOUT_MS, quick=quick,
                  expected=claim.expected(law) if expected is None else expected)
    _limits.take_stops()
    result = claim.check(claim, law, ctx)
    stops = _limits.take_stops()
    if stops and result.verdict is Verdict.INCONCLUSIVE:  # say which limit stopped it, and how to raise it
        how = (f"per query: rlimit {_limits.rlimit(ctx.timeout_ms)}; raise it with symadapt check --rlimit N or "
               "run_claim(..., timeout_ms=N / RLIMIT_PER_MS), the wall-clock guard with --timeout S")
        result = replace(result, detail=f"{result.detail}; z3 stopped undecided: {', '.join(stops)} ({how})")
    return result
