"""The claim registry: one entry per claim id, with its equations, statement, the claim
family (module), the code it checks, and the expected verdict per law variant.

``run_all`` (proofs_checks/__init__.py) walks this table; docs/equations.md is checked
against it by tests/test_proofs_equations_doc.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from symadapt import Variant

from .report import Expect

C, PDZ, PN, P = Variant.CORRECTED, Variant.PRINTED_DEAD_ZONE, Variant.PRINTED_NORMALIZATION, Variant.PRINTED


@dataclass(frozen=True)
class Claim:
    id: str
    equations: tuple[str, ...]
    statement: str
    module: str
    code: str
    """Where the checked expression lives in the package."""
    per_d: bool
    """Checked for each d (SMT) rather than once (trajectories of the d = 1 plant, bases)."""
    expect: dict = field(default_factory=dict)
    """Variant -> Expect; variants missing are not run for this claim."""

    def expected(self, variant: Variant) -> Expect:
        return self.expect.get(variant, Expect.INFO)


_H, _R, _I = Expect.HOLD, Expect.REFUTE, Expect.INFO
ALL_HOLD = {C: _H, PDZ: _H, PN: _H, P: _H}

CLAIMS: tuple[Claim, ...] = (
    Claim(
        "sector-5",
        ("(5)", "(C1)", "(C2)"),
        "||phi(x)|| <= k1||x|| + k0; growth exponent",
        "sector",
        "symadapt/basis.py Basis.expr",
        per_d=False,
        expect={C: _H},
    ),
    Claim(
        "compat-14",
        ("(3)", "(4)", "(6)", "(7)", "(14)"),
        "true theta~0 satisfies (14) when (6),(7) hold",
        "structure",
        "symadapt/plant.py Plant.output_expression",
        per_d=False,
        expect={C: _H},
    ),
    Claim(
        "bound-10",
        ("(8)", "(9)", "(10)"),
        "known theta, b: |e_t| <= eps + D g_t",
        "structure",
        "symadapt/controller.py control_expression",
        per_d=False,
        expect={C: _H},
    ),
    Claim(
        "projection-20",
        ("(13)", "(16)", "(17)", "(19)", "(20)", "(21)", "(22)", "(23)", "(24)"),
        "update = gamma-relaxed orthogonal projection onto the (14) half-space at time t",
        "structure",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
    ),
    Claim(
        "lyapunov-27a",
        ("(26)", "(27)"),
        "V_t - V_{t-1} <= -gamma_t(2-gamma_t) f0^2/N_t",
        "lyapunov",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
    ),
    Claim(
        "lyapunov-27b",
        ("(25)", "(27)"),
        "V_t - V_{t-1} <= -gamma_min(2-gamma_max) f0^2/N_t",
        "lyapunov",
        "symadapt/law.py + symadapt/gain.py",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
    ),
    Claim(
        "lyapunov-28",
        ("(28)",),
        "V_t <= V_{t-1}",
        "lyapunov",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _R, P: _R},
    ),
    Claim(
        "lyapunov-identity",
        ("(26)", "(27)"),
        "exact identity for V_t - V_{t-1} (sympy); implies (27a) when the extra terms vanish",
        "identity",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
    ),
    Claim(
        "lyapunov-exact",
        ("(17)", "(27)", "(28)"),
        "(27a) <=> ||w||^2 <= N_t; (28) <=> gamma||w||^2 <= 2N_t",
        "lyapunov",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PN: _H},
    ),
    Claim(
        "gain-25",
        ("(25)",),
        "0 < gamma_min <= gamma_t <= gamma_max < 2",
        "gain_policy",
        "symadapt/gain.py SingularityAvoidingGain.expression",
        per_d=True,
        expect=ALL_HOLD,
    ),
    Claim(
        "gain-12",
        ("(11)", "(12)"),
        "b_{t-1} != 0 -> |b_t| >= rho|b_{t-1}|, b_t != 0",
        "gain_policy",
        "symadapt/gain.py SingularityAvoidingGain.expression",
        per_d=True,
        expect=ALL_HOLD,
    ),
    Claim(
        "gain-uniform",
        ("(12)",),
        "along Monte Carlo runs |b_t| >= rho |b_{t-1}| and b_t != 0 (observed); min |b_t| reported "
        "(no uniform bound guaranteed)",
        "gain_policy",
        "symadapt/simulate.py simulate_batch",
        per_d=False,
        expect={C: _H},
    ),
    Claim(
        "gain-no-uniform",
        ("(12)", "(25)"),
        "the policy alone gives a uniform bound |b_t| >= c > 0 (refuted by an input sequence)",
        "gain_policy",
        "symadapt/gain.py SingularityAvoidingGain.expression",
        per_d=False,
        expect={C: _R},
    ),
    Claim(
        "lemma-a-step",
        ("(15)", "(23)", "(24)"),
        "D_t >= D_{t-1}, eps_t >= eps_{t-1}",
        "structure",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _H, P: _R},
    ),
    Claim(
        "lemma-a",
        ("(23)", "(24)", "Lemma a)"),
        "D_t, eps_t non-decreasing, bounded by D*+sqrt(V_0), eps*+sqrt(V_0)",
        "trajectories",
        "symadapt/simulate.py simulate_batch",
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
    ),
    Claim(
        "lemma-b",
        ("(29)", "Lemma b)"),
        "sum f0^2/N_t <= V_0/(gamma_min(2-gamma_max))",
        "trajectories",
        "symadapt/simulate.py simulate_batch",
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
    ),
    Claim(
        "traj-28",
        ("(28)",),
        "V_t <= V_{t-1} along runs (G = 1 and G = 3)",
        "trajectories",
        "symadapt/simulate.py",
        per_d=False,
        expect={C: _H, PDZ: _R, PN: _I, P: _R},
    ),
    Claim(
        "ktl-30",
        ("(30)", "(35)"),
        "f0^2/N_t -> 0, in the quantitative form #{t: f0^2/N_t > eta} <= V_0/(gamma_min(2-gamma_max) eta)",
        "trajectories",
        "symadapt/simulate.py",
        per_d=False,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
    ),
    Claim(
        "ktl-34",
        ("(32)", "(33)", "(34)"),
        "||chi_{t-1}|| <= C5 max|f0| + C6 (and C3 max|e| + C4); fitted C do not grow with the horizon",
        "trajectories",
        "symadapt/simulate.py",
        per_d=False,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
    ),
    Claim(
        "ultimate-step",
        ("(15)", "(21)", "(31)"),
        "|ebar| - eps' - D' g <= f0 for eps' >= eps, D' >= D",
        "structure",
        "symadapt/law.py AdaptiveLaw.expressions",
        per_d=True,
        expect={C: _H, PDZ: _R, PN: _H, P: _R},
    ),
    Claim(
        "ultimate-31",
        ("(31)", "(11)", "(16)"),
        "limsup_t (|e_t| - eps_inf - D_inf g_t) <= 0 (well-posed (31)); checked on the last quarter with eps_T, D_T",
        "trajectories",
        "symadapt/simulate.py",
        per_d=False,
        expect={C: _H, PDZ: _I, PN: _I, P: _I},
    ),
)

BY_ID = {c.id: c for c in CLAIMS}

# Equations without a check of their own, with the reason (docs/equations.md lists them)
NOT_CHECKED = {
    "(1)": "plant definition: symadapt/plant.py Plant.output_expression (used by compat-14, bound-10)",
    "(2)": "model definition: symadapt/basis.py, symadapt/plant.py (theta^T phi)",
    "(11)": "control law: symadapt/controller.py control_expression (used by bound-10 and every trajectory)",
    "(18)": "regressor definition: symadapt/controller.py ClosedLoop.step_function (used by trajectories)",
}


@dataclass(frozen=True)
class Erratum:
    """One inconsistency of the printed paper (DESIGN.md section 4) and the checks that
    settle it: (claim id, variant value) pairs whose verdicts are quoted as evidence."""

    id: str
    title: str
    resolution: str
    evidence: tuple[tuple[str, str], ...]


ERRATA: tuple[Erratum, ...] = (
    Erratum(
        "E1",
        "dead-zone sign (15): printed D0 - |e| <= 0",
        "use f0 = |e| - D0 (projection reading of (14)/(20))",
        (
            ("projection-20", "corrected"),
            ("projection-20", "printed-dead-zone"),
            ("lemma-a-step", "printed-dead-zone"),
            ("lyapunov-28", "printed-dead-zone"),
            ("traj-28", "printed-dead-zone"),
        ),
    ),
    Erratum(
        "E2",
        "normalization: (20) ||w||^2 = 1+||chi||^2+g^2 vs (22)-(24) 1+||chi||^2+g",
        "use ||w||^2; the printed form satisfies (27) iff g_t <= 1 and (28) iff "
        "gamma(1+||chi||^2+g^2) <= 2(1+||chi||^2+g)",
        (
            ("lyapunov-27a", "corrected"),
            ("lyapunov-27a", "printed-normalization"),
            ("lyapunov-28", "printed-normalization"),
            ("lyapunov-exact", "printed-normalization"),
        ),
    ),
    Erratum(
        "E3",
        "(31) has t on both sides of a limsup",
        "check limsup_t (|e_t| - eps_inf - D_inf g_t) <= 0",
        (("ultimate-step", "corrected"), ("ultimate-31", "corrected"), ("ktl-30", "corrected")),
    ),
    Erratum(
        "E4",
        "the proof divides by b_t; no gamma_t rule is given",
        "SingularityAvoidingGain: |b_t| >= rho|b_{t-1}| proved; a uniform bound is not implied (an input "
        "sequence drives |b_t| to 1e-12); min |b_t| on closed-loop runs observed only",
        (
            ("gain-25", "corrected"),
            ("gain-12", "corrected"),
            ("gain-no-uniform", "corrected"),
            ("gain-uniform", "corrected"),
        ),
    ),
)
