"""The claims of the paper, one :class:`~proofs_checks.evidence.Claim` object each, and :func:`run_claim`.

Each claim holds its equations, statement, where the checked code lives, the expectation per
law variant, its premises (other claims, by object), its form for every d where it has one
(its ``ID-any`` twin, :meth:`~proofs_checks.evidence.Claim.twin`) and its check
``check(claim, context) -> Finding``. The :class:`~proofs_checks.context.Context` carries the
law, the model (plant, bounds, initial estimate; the Section 5 example by default), the
subject of the row and the limits: the plant claims read the plant from it, so the same
object decides ``compat-14`` on Section 5 and on a user's model.

``run_all`` (proofs_checks/__init__.py) walks :data:`CLAIMS`; docs/equations.md is checked
against it by tests/test_proofs_equations_doc.py. A reduction and the Theorem take their
premises through :func:`proofs_checks.findings.premise`: the one bounded cache of findings,
keyed by the claim, the law's identity, the model and the limits, so a premise shared by
several rows is proved once per process.
"""

from __future__ import annotations

from dataclasses import replace

import symadapt as sa
from symadapt import Variant

from . import _limits, _prover, checks, dimfree, floating, gain_law, identity, lyapunov, structure, trajectories
from .context import SUBJECTS, Context, section5
from .errata import ERRATA, Erratum  # noqa: F401 (re-exported)
from .evidence import Claim, EveryD, Expect, Result, Verdict
from .findings import FINDINGS, decide, premise, premises  # noqa: F401 (FINDINGS, premises re-exported)

C, PDZ, PN, P = Variant.CORRECTED, Variant.PRINTED_DEAD_ZONE, Variant.PRINTED_NORMALIZATION, Variant.PRINTED
_H, _R, _I = Expect.HOLD, Expect.REFUTE, Expect.INFO
ALL_HOLD = {C: _H, PDZ: _H, PN: _H, P: _H}
#: the claims about the Section 5 example's own runs or law, which do not apply to another model
SECTION5_ONLY = ("gain-uniform", "gain-no-uniform", "assume-g", "lemma-a", "lemma-b", "traj-28", "worst-28",
                 "ratio-30", "fit-34", "ultimate-31")

_LAW = "symadapt/law/adaptive.py AdaptiveLaw.expressions"
_GAIN = "symadapt/gain.py GainPolicy.expression (the law's policy)"
_RUNS = "symadapt/simulation.py simulate_batch"
_ANY = ("; for every d: z3 on the scalars (ebar, n, ||chi||^2, g, D, eps, D*, eps*, gamma), the law's graph "
        "checked to be p + kappa w at d = 1-5, 8 and its own d (the d column lists them; other d not checked)")
_GUARD = "symadapt/gain.py SingularityAvoidingGain.accepts, GainPolicy.guard; symadapt/law/adaptive.py"


#: The claim ``sector-5``, (5), (C1), (C2) (a :class:`~proofs_checks.evidence.Claim`).
SECTOR = Claim(
    "sector-5",
    ("(5)", "(C1)", "(C2)"),
    "||phi(x)|| <= k1||x|| + k0; growth exponent",
    "symadapt/basis.py Basis.expr",
    per_d=False,
    expect={C: _H},
    check=checks.sector,
    subjects=("basis",),
    runs=False,
)
#: The claim ``compat-14``, (3), (4), (6), (7), (14) (a :class:`~proofs_checks.evidence.Claim`).
COMPAT = Claim(
    "compat-14",
    ("(3)", "(4)", "(6)", "(7)", "(14)"),
    "true theta~0 satisfies (14) when (6),(7) hold; close to a tautology ((14) is (3) with (6), (7) "
    "substituted): what is checked is the plant's own output expression, with g_t >= 0 and delta_t <= D",
    "symadapt/plant.py Plant.output_expression",
    per_d=False,
    expect={C: _H},
    check=checks.on_plant(checks.compat),
    subjects=("plant",),
    runs=False,
)
#: The claim ``bound-10``, (8), (9), (10) (a :class:`~proofs_checks.evidence.Claim`).
BOUND_10 = Claim(
    "bound-10",
    ("(8)", "(9)", "(10)"),
    "known theta, b: |e_t| <= eps + D g_t for every t (well-posed (10)); close to a tautology (with (9), "
    "e_t = -(v_t + Delta_t)): what is checked is the law's control hook at the true parameters",
    "symadapt/controller.py control_expression",
    per_d=False,
    expect={C: _H},
    check=checks.on_plant(checks.bound10),
    subjects=("plant",),
    runs=False,
)
#: The claim ``controller-11``, (11), (12) (a :class:`~proofs_checks.evidence.Claim`).
CONTROLLER = Claim(
    "controller-11",
    ("(11)", "(12)"),
    "the guard of (11) acts only at b_t = 0: singular iff b_t = 0, else u_t b_t = y* - theta_t^T phi(x_t); "
    "divisors nonzero (Controller step and init Functions); with actuator limits (lo, hi, du_max) = "
    "(-2, 3, 0.5): u_t = clip((11), max(lo, u_{t-1} - du_max), min(hi, u_{t-1} + du_max))",
    "symadapt/law/terms.py certainty_equivalence; symadapt/controller.py Controller",
    per_d=True,
    expect=ALL_HOLD,
    check=checks.controller_11,
    subjects=("law", "basis"),
    runs=False,
)
#: The claim ``projection-20``, (13), (16), (17), (19), (20), (21), (22), (23), (24)
#: (a :class:`~proofs_checks.evidence.Claim`).
PROJECTION = Claim(
    "projection-20",
    ("(13)", "(16)", "(17)", "(19)", "(20)", "(21)", "(22)", "(23)", "(24)"),
    "update = gamma-relaxed orthogonal projection onto the (14) half-space at time t",
    _LAW,
    per_d=True,
    expect={C: _H, PDZ: _R, PN: _R, P: _R},
    check=checks.on_law(structure.check_projection),
    every_d=EveryD(", for every d: kappa = gamma max(|ebar| - D0, 0)/||w||^2 over the scalars, and the law's graph "
                   "checked to be p + kappa w at d = 1-5, 8 and its own d", dimfree.PROJECTION),
    runs=False,
)


def _decrease(form: lyapunov.Decrease, equations: tuple, code: str = _LAW) -> Claim:
    """The claim of one form of the Lyapunov decrease (:class:`proofs_checks.lyapunov.Decrease`):
    z3 on the law's graph per :math:`d`, its scalar theorem for every :math:`d`."""
    return Claim(form.claim, equations, str(form), code, per_d=True, expect={C: _H, PDZ: _R, PN: _R, P: _R},
                 check=checks.on_law(lambda law, timeout_ms: lyapunov.check(form, law, timeout_ms=timeout_ms)),
                 every_d=EveryD(_ANY, form), runs=False)


#: The claim ``lyapunov-27a``, (26), (27) (a :class:`~proofs_checks.evidence.Claim`).
LYAPUNOV_27A = _decrease(lyapunov.DECREASE_27A, ("(26)", "(27)"))
#: The claim ``lyapunov-27b``, (25), (27) (a :class:`~proofs_checks.evidence.Claim`).
LYAPUNOV_27B = _decrease(lyapunov.DECREASE_27B, ("(25)", "(27)"), "symadapt/law/adaptive.py + symadapt/gain.py")
#: The claim ``lyapunov-28``, (28) (a :class:`~proofs_checks.evidence.Claim`).
LYAPUNOV_28 = _decrease(lyapunov.DECREASE_28, ("(28)",))
#: The claim ``lyapunov-identity``, (26), (27) (a :class:`~proofs_checks.evidence.Claim`).
IDENTITY = Claim(
    "lyapunov-identity",
    ("(26)", "(27)"),
    "exact identity for V_t - V_{t-1} (sympy); implies (27a) when the extra terms vanish",
    _LAW,
    per_d=True,
    expect={C: _H, PDZ: _I, PN: _I, P: _I},
    check=checks.on_law(identity.check_identity, timed=False),
    runs=False,
)
#: The claim ``lyapunov-exact``, (17), (27), (28) (a :class:`~proofs_checks.evidence.Claim`).
EXACT = Claim(
    "lyapunov-exact",
    ("(17)", "(27)", "(28)"),
    "(27a) <=> ||w||^2 <= N_t; (28) <=> gamma||w||^2 <= 2N_t",
    _LAW,
    per_d=True,
    expect={C: _H, PN: _H},
    check=checks.on_law(lyapunov.check_exact_condition),
    runs=False,
)
#: The claim ``gain-25``, (25) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_25 = Claim(
    "gain-25",
    ("(25)",),
    "the declared 0 < gamma_min <= gamma_max < 2, and gamma_min <= gamma_t <= gamma_max: on the law, and on the "
    "policy alone at its parameters and over its declared parameter domain",
    _GAIN,
    per_d=True,
    expect=ALL_HOLD,
    check=checks.on_law(gain_law.check_range),
    runs=False,
)
#: The claim ``gain-12``, (11), (12) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_12 = Claim(
    "gain-12",
    ("(11)", "(12)"),
    "b_{t-1} != 0 -> |b_t| >= rho|b_{t-1}|, b_t != 0: on the law, and on the policy alone (its guard "
    "never acting) at its parameters and over its declared parameter domain",
    _GAIN,
    per_d=True,
    expect=ALL_HOLD,
    check=checks.on_law(gain_law.check_b_ratio),
    runs=False,
)
#: The claim ``gain-nearest``, (25) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_NEAREST = Claim(
    "gain-nearest",
    ("(25)",),
    "gamma_t is the admissible gain nearest to nominal: no gamma in [gamma_min, gamma_max] with "
    "|b_{t-1} + gamma c_t| >= r |b_{t-1}| (r the declared selection ratio) is nearer; the law feeds its policy "
    "b_{t-1}, c_t",
    _GAIN,
    per_d=True,
    expect=ALL_HOLD,
    check=checks.on_law(gain_law.check_nearest),
    runs=False,
)
#: The claim ``gain-12-fp64``, (12) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_FP64 = Claim(
    "gain-12-fp64",
    ("(12)",),
    "IEEE binary64 (CasADi, double C): every finite b_{t-1} != 0 (subnormal included), any other input -> "
    "b_t != 0 and |b_t| >= rho|b_{t-1}| exactly; z3 floating point on the guard's operations, structure "
    "checked on the law's graph (a law without the guard: its graph searched in the format)",
    _GUARD,
    per_d=True,
    expect=ALL_HOLD,
    check=checks.on_law(lambda law: floating.check(law, precision="fp64"), timed=False),
    runs=False,
)
#: The claim ``gain-12-fp32``, (12) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_FP32 = Claim(
    "gain-12-fp32",
    ("(12)",),
    "IEEE binary32 (float C build): the same as gain-12-fp64 with the guard's constants rounded to float",
    _GUARD,
    per_d=True,
    expect=ALL_HOLD,
    check=checks.on_law(lambda law: floating.check(law, precision="fp32"), timed=False),
    runs=False,
)
#: The claim ``gain-uniform``, (12) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_UNIFORM = Claim(
    "gain-uniform",
    ("(12)",),
    "along Monte Carlo runs |b_t| >= rho |b_{t-1}| and b_t != 0 (observed); min |b_t| reported "
    "(no uniform bound guaranteed)",
    _RUNS,
    per_d=False,
    expect={C: _H},
    check=checks.monte_carlo,
)
#: The claim ``gain-no-uniform``, (12), (25) (a :class:`~proofs_checks.evidence.Claim`).
GAIN_NO_UNIFORM = Claim(
    "gain-no-uniform",
    ("(12)", "(25)"),
    "the policy alone gives a uniform bound |b_t| >= c > 0 (refuted by an input sequence)",
    _GAIN,
    per_d=False,
    expect={C: _R},
    check=checks.on_law(gain_law.no_uniform_bound, timed=False),
    runs=False,
)
#: The claim ``assume-g``, (7), (15), (23), (24) (a :class:`~proofs_checks.evidence.Claim`).
ASSUME_G = Claim(
    "assume-g",
    ("(7)", "(15)", "(23)", "(24)"),
    "the results hold without g_t >= 0 (which the paper never states): refuted (lemma-a-step, compat-14); "
    "delta_t >= 0 is not needed",
    "symadapt/law/adaptive.py; symadapt/plant.py Plant.output_expression",
    per_d=False,
    expect={C: _R},
    check=checks.assumptions,
    runs=False,
)
#: The claim ``lemma-a-step``, (15), (23), (24) (a :class:`~proofs_checks.evidence.Claim`).
LEMMA_A_STEP = Claim(
    "lemma-a-step",
    ("(15)", "(23)", "(24)"),
    "D_t >= D_{t-1}, eps_t >= eps_{t-1}",
    _LAW,
    per_d=True,
    expect={C: _H, PDZ: _R, PN: _H, P: _R},
    check=checks.on_law(structure.check_monotone),
    runs=False,
)
#: The claim ``lemma-a``, (23), (24), Lemma a) (a :class:`~proofs_checks.evidence.Claim`).
LEMMA_A = Claim(
    "lemma-a",
    ("(23)", "(24)", "Lemma a)"),
    "D_t, eps_t non-decreasing and bounded by D*+sqrt(V_0), eps*+sqrt(V_0): by induction from compat-14, "
    "lemma-a-step, lyapunov-28 (exact arithmetic); convergence follows (bounded monotone sequences; not "
    "machine-checked); runs as cross-check",
    _RUNS,
    per_d=False,
    expect={C: _H, PDZ: _R, PN: _I, P: _R},
    check=checks.reduced(trajectories.check_lemma_a),
    premises=(COMPAT, LEMMA_A_STEP, LYAPUNOV_28),
)
#: The claim ``lemma-b``, (29), Lemma b) (a :class:`~proofs_checks.evidence.Claim`).
LEMMA_B = Claim(
    "lemma-b",
    ("(29)", "Lemma b)"),
    "sum_{t<=N} f0^2/N_t <= V_0/(gamma_min(2-gamma_max)) for every N: telescoping (27b) (compat-14, "
    "lyapunov-27b, gain-25); runs as cross-check",
    _RUNS,
    per_d=False,
    expect={C: _H, PDZ: _R, PN: _I, P: _R},
    check=checks.reduced(trajectories.check_lemma_b),
    premises=(COMPAT, LYAPUNOV_27B, GAIN_25),
)
#: The claim ``traj-28``, (28) (a :class:`~proofs_checks.evidence.Claim`).
TRAJ_28 = Claim(
    "traj-28",
    ("(28)",),
    "V_t <= V_{t-1} at every step of every trajectory: lyapunov-28 at each step (compat-14); runs (G = 1 "
    "and G = 3) as cross-check",
    _RUNS,
    per_d=False,
    expect={C: _H, PDZ: _R, PN: _I, P: _R},
    check=checks.reduced(trajectories.check_V_traj),
    premises=(COMPAT, LYAPUNOV_28),
)
#: The claim ``worst-28``, (28) (a :class:`~proofs_checks.evidence.Claim`).
WORST_28 = Claim(
    "worst-28",
    ("(28)",),
    "V_t <= V_{t-1} on the worst admissible closed-loop run a search finds (Section 5 plant, G = 3, b_0 = 4; "
    "Monte Carlo, then IPOPT on the loop unrolled from its step Function, every optimum re-simulated): a "
    "search, not a proof",
    "proofs_checks/falsifier.py falsify",
    per_d=False,
    expect={C: _H, PDZ: _R, PN: _R, P: _R},
    check=checks.worst_run,
)
#: The claim ``ratio-30``, (29), (30) (a :class:`~proofs_checks.evidence.Claim`).
RATIO_30 = Claim(
    "ratio-30",
    ("(29)", "(30)"),
    "f0^2/N_t -> 0 in the form #{t <= N: f0^2/N_t > eta} <= V_0/(gamma_min(2-gamma_max) eta) for every eta, N: "
    "from (29) by induction; says nothing about (35) f0 -> 0",
    _RUNS,
    per_d=False,
    expect={C: _H, PDZ: _I, PN: _I, P: _I},
    check=checks.reduced(trajectories.check_ratio),
    premises=(COMPAT, LYAPUNOV_27B, GAIN_25),
)
#: The claim ``fit-34``, (32), (33), (34) (a :class:`~proofs_checks.evidence.Claim`).
FIT_34 = Claim(
    "fit-34",
    ("(32)", "(33)", "(34)"),
    "a finite-run fit, not a proof: smallest C5, C6 (C3, C4) with ||chi_{t-1}|| <= C5 max|f0| + C6 "
    "(C3 max|e| + C4) on T/2 and T; C6 = 0 fits; says nothing about t -> inf",
    _RUNS,
    per_d=False,
    expect={C: _I, PDZ: _I, PN: _I, P: _I},
    check=checks.on_runs(trajectories.check_linear_bound),
)
#: The claim ``bound-32``, (3), (32) (a :class:`~proofs_checks.evidence.Claim`).
BOUND_32 = Claim(
    "bound-32",
    ("(3)", "(32)"),
    "per step |b||u_{t-1}| <= |y_t| + sum|theta_i||phi_i(x_{t-1})| + eps + D g_t (coefficient 1/|b| on "
    "max|y|); the printed coefficient 1 fails for |b| < 1 whatever C1, C2",
    "symadapt/plant.py Plant.output_expression",
    per_d=False,
    expect={C: _H},
    check=checks.on_plant(checks.bound32),
    subjects=("plant",),
    runs=False,
)
#: The claim ``ultimate-step``, (15), (21), (31) (a :class:`~proofs_checks.evidence.Claim`).
ULTIMATE_STEP = Claim(
    "ultimate-step",
    ("(15)", "(21)", "(31)"),
    "|ebar| - eps' - D' g <= f0 for eps' >= eps, D' >= D",
    _LAW,
    per_d=True,
    expect={C: _H, PDZ: _R, PN: _H, P: _R},
    check=checks.on_law(structure.check_ultimate_step),
    runs=False,
)
#: The claim ``ultimate-31``, (31), (11), (16), (35) (a :class:`~proofs_checks.evidence.Claim`).
ULTIMATE_31 = Claim(
    "ultimate-31",
    ("(31)", "(11)", "(16)", "(35)"),
    "(35) => (31): if f0_t -> 0 then limsup_t (|e_t| - eps_inf - D_inf g_t) <= 0 (well-posed (31)); from "
    "ultimate-step, lemma-a-step, controller-11; (35) itself is not proved; tail excess on runs reported",
    _RUNS,
    per_d=False,
    expect={C: _H, PDZ: _I, PN: _I, P: _I},
    check=checks.reduced(trajectories.check_ultimate),
    premises=(ULTIMATE_STEP, LEMMA_A_STEP, CONTROLLER),
)
#: The claim ``theorem-1``, Theorem, (31), (33), (35) (a :class:`~proofs_checks.evidence.Claim`).
THEOREM = Claim(
    "theorem-1",
    ("Theorem", "(31)", "(33)", "(35)"),
    "y_t, u_t bounded on every trajectory: M_t = max|e_tau| rises above A at most K = V_0/(k eta) times "
    "(explicit A, K); (35) f0_t -> 0 and (31); every inference z3 over scalars from proved rows "
    "(proofs_checks/theorem.py); A, K checked on Monte Carlo and falsifier runs; the bound is per trajectory",
    "proofs_checks/theorem.py; symadapt/law/adaptive.py; symadapt/plant.py",
    per_d=False,
    expect={C: _H, PDZ: _R, PN: _I, P: _R},
    check=checks.theorem_1,
    premises=(CONTROLLER, GAIN_12, GAIN_25, ULTIMATE_STEP, LEMMA_A_STEP, LYAPUNOV_27B, LYAPUNOV_28, COMPAT,
              BOUND_32),
)

#: every claim, in the order of the report (each every-d twin after its claim)
CLAIMS: tuple[Claim, ...] = (
    SECTOR, COMPAT, BOUND_10, CONTROLLER,
    PROJECTION, PROJECTION.twin(checks.every_d),
    LYAPUNOV_27A, LYAPUNOV_27A.twin(checks.every_d),
    LYAPUNOV_27B, LYAPUNOV_27B.twin(checks.every_d),
    LYAPUNOV_28, LYAPUNOV_28.twin(checks.every_d),
    IDENTITY, EXACT, GAIN_25, GAIN_12, GAIN_NEAREST, GAIN_FP64, GAIN_FP32, GAIN_UNIFORM, GAIN_NO_UNIFORM, ASSUME_G,
    LEMMA_A_STEP, LEMMA_A, LEMMA_B, TRAJ_28, WORST_28, RATIO_30, FIT_34, BOUND_32, ULTIMATE_STEP, ULTIMATE_31,
    THEOREM,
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
    model: sa.Model | None = None,
    subject: str | None = None,
    basis: sa.Basis | None = None,
    quick: bool = False,
    expected: Expect | None = None,
    timeout_ms: int | None = None,
) -> Result:
    r"""Check one claim for one law (any law, including deliberately broken ones), in one model.

    Parameters
    ----------
    claim : Claim or str
        The claim object or its id.
    law : symadapt.EstimatorLaw
        The law checked: an AdaptiveLaw of any variant, a baseline, a user's own law.
    model : symadapt.Model, optional
        Where the claims about a plant read the plant, its basis and its true bounds :math:`(\varepsilon, D)`
        from: a model of the user's (:func:`symadapt.load_model`); default the Section 5 example
        (:func:`proofs_checks.context.section5`). The claims of :data:`SECTION5_ONLY` are about
        that example's runs and refuse another model.
    subject : str, optional
        What the row is about, one of the claim's ``subjects`` (default its first): "law",
        "plant" or "basis" (``controller-11`` on a basis adds (iv), :math:`\phi` defined for every :math:`x`).
    basis : symadapt.Basis, optional
        For a row about a basis: this basis instead of the model's plant's.
    quick : bool
        Shorter trajectories and Monte Carlo runs.
    expected : Expect, optional
        What the verdict must be; default the claim's expectation for the law's
        variant (Expect.INFO for a law without a variant).
    timeout_ms : int, optional
        The z3 per-query budget (default ``_prover.QUERY_TIMEOUT_MS``), enforced as the
        deterministic resource limit ``rlimit = _limits.RLIMIT_PER_MS * timeout_ms``: the verdict
        does not depend on the machine's load.

    Returns
    -------
    Result

    Raises
    ------
    symadapt.ValidationError
        An unknown claim id (naming ``claim``), a subject the claim is not about (naming
        ``subject``); a claim about a gain policy for a law without one, or a trajectory
        claim for :math:`d \ne 1` (naming ``law``); a claim about the Section 5 runs with another
        model (naming ``model``).
    symadapt.ParameterTypeError
        ``law`` is not an EstimatorLaw, ``model`` not a symadapt.Model, ``basis`` not a Basis.
    """
    if isinstance(claim, str):
        if claim not in BY_ID:
            raise sa.ValidationError("claim", f"one of {sorted(BY_ID)}", claim)
        claim = BY_ID[claim]
    if not isinstance(claim, Claim):
        raise sa.ParameterTypeError("claim", "a proofs_checks Claim or a claim id", claim)
    if not isinstance(law, sa.EstimatorLaw):
        raise sa.ParameterTypeError("law", "a symadapt.EstimatorLaw (an AdaptiveLaw, a baseline, your own)", law)
    if model is not None and not isinstance(model, sa.Model):
        raise sa.ParameterTypeError("model", "a symadapt.Model (symadapt.load_model, symadapt.Model(...))", model)
    if basis is not None and not isinstance(basis, sa.Basis):
        raise sa.ParameterTypeError("basis", "a symadapt.Basis", basis)
    subject = claim.subjects[0] if subject is None else subject
    if subject not in claim.subjects:
        raise sa.ValidationError("subject", f"one of {list(claim.subjects)} (what {claim.id} is about)", subject)
    ctx = Context(law=law, model=section5() if model is None else model,
                  timeout_ms=timeout_ms or _prover.QUERY_TIMEOUT_MS, quick=quick,
                  expected=claim.expected(law) if expected is None else expected, subject=subject, basis=basis)
    _limits.take_stops()
    result = claim.result(decide(claim, ctx), ctx)
    stops = _limits.take_stops()
    if stops and result.verdict is Verdict.INCONCLUSIVE:  # say which limit stopped it, and how to raise it
        how = (f"per query: rlimit {_limits.rlimit(ctx.timeout_ms)}; raise it with symadapt check --rlimit N or "
               "run_claim(..., timeout_ms=N / RLIMIT_PER_MS), the wall-clock guard with --timeout S")
        result = replace(result, detail=f"{result.detail}; z3 stopped undecided: {', '.join(stops)} ({how})")
    return result


__all__ = ["ALL_HOLD", "BY_ID", "CLAIMS", "ERRATA", "FINDINGS", "NOT_CHECKED", "SECTION5_ONLY",
           "SUBJECTS", "premise", "premises", "run_claim"]
