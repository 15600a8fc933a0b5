"""The errata of the printed paper, and the claims whose verdicts settle them.

The report (:mod:`proofs_checks.report`) quotes, for each erratum, the verdicts of its
evidence claims from the run; docs/errata.md states them with the numbers.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Erratum:
    """One inconsistency of the printed paper and the checks that settle it.

    Attributes
    ----------
    id, title, resolution : str
        The erratum, what the paper prints, and what symadapt does instead.
    evidence : tuple of (str, str)
        (claim id, variant value) pairs whose verdicts are quoted as evidence.
    """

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
            ("worst-28", "printed-normalization"),
        ),
    ),
    Erratum(
        "E3",
        "(31) has t on both sides of a limsup",
        "check limsup_t (|e_t| - eps_inf - D_inf g_t) <= 0",
        (("ultimate-step", "corrected"), ("ultimate-31", "corrected"), ("ratio-30", "corrected"),
         ("theorem-1", "corrected")),
    ),
    Erratum(
        "E4",
        "(25): 'such a choice is always possible' is true but no gamma_t rule is given",
        "b_t is linear in gamma, so at most one gamma zeroes it; (32) bounds u through the plant inverted with the "
        "true b, so the Key Technical Lemma needs b_t != 0 for all t, not inf |b_t| > 0. SingularityAvoidingGain: "
        "|b_t| >= rho|b_{t-1}| proved (exact arithmetic, and IEEE binary64/binary32 as implemented); no uniform "
        "bound is implied (an input sequence drives |b_t| to 1e-12); the control (11) is guarded and flags "
        "b_t = 0, the guard proved to act at b_t = 0 only",
        (
            ("gain-25", "corrected"),
            ("gain-12", "corrected"),
            ("gain-12-fp64", "corrected"),
            ("gain-12-fp32", "corrected"),
            ("gain-nearest", "corrected"),
            ("controller-11", "corrected"),
            ("gain-no-uniform", "corrected"),
            ("gain-uniform", "corrected"),
        ),
    ),
    Erratum(
        "E5",
        "g_t >= 0 and delta_t >= 0 are used but never stated ((7) bounds ||g_t||_inf only)",
        "assume g_t >= 0 (checked at every entry point); without it lemma-a-step and compat-14 are refuted. "
        "delta_t >= 0 follows from (7a) wherever g_t > 0 and is not needed (compat-14 proved without it)",
        (("assume-g", "corrected"), ("lemma-a-step", "corrected"), ("compat-14", "section 5 plant")),
    ),
    Erratum(
        "E6",
        "(32): coefficient 1 on max|y_tau|",
        "the plant (3) inverted with the true b gives |u_{t-1}| <= (|y_t| + |theta||phi| + eps + D g_t)/|b|: the "
        "coefficient is 1/|b|; the printed 1 fails whenever |b| < 1",
        (("bound-32", "section 5 plant"),),
    ),
    Erratum(
        "E7",
        "the Lemma lists (A1) and (A3); its proof uses (A2), not (A1)",
        "the Lemma needs (A2) and (A3) (the true vector satisfies (14): compat-14); the sector condition (A1) enters "
        "only the Theorem ((33), (34))",
        (("compat-14", "section 5 plant"), ("lyapunov-28", "corrected")),
    ),
    Erratum(
        "E8",
        "(10) has t on both sides: ||e_t||_inf <= eps + g_t D",
        "read as |e_t| <= eps + D g_t for every t (what bound-10 checks), as (31) is read in E3",
        (("bound-10", "section 5 plant"),),
    ),
    Erratum(
        "E9",
        "D_0 names both the initial estimate D_0 (Theorem) and the dead-zone size D_0(t) (21)",
        "symadapt writes D0(t) (the ``D0`` output) for (21) and D_0 = estimate[d + 1] at t = 0 for the initial "
        "estimate",
        (),
    ),
    Erratum(
        "E10",
        "Section 5 prints '+ u_t' where the disturbance v_t belongs",
        "the example plant uses v_t (the PRBS of the text; u_t is not known at time t)",
        (),
    ),
    Erratum(
        "E11",
        "(15) is stated for D_0 > 0, but the paper's own example starts at D_0 = eps_0 = 0, so D_0(1) = 0",
        "f0 is defined for D_0(t) >= 0 (f0 = |ebar| at D_0(t) = 0); the per-step claims are proved for every "
        "estimate D, eps, D_0(t) = 0 included",
        (("projection-20", "corrected"), ("lyapunov-28", "corrected"), ("lemma-a-step", "corrected")),
    ),
    Erratum(
        "E12",
        "the Theorem's proof cites the Key Technical Lemma without its constants; its bound is per trajectory",
        "theorem-1: M_t = max|e_tau| rises above an explicit A at most K = V_0/(gamma_min(2 - gamma_max) eta) "
        "times; (33) with 1/|b| (E6) and max|x_0| in c1; sup|e_t| finite on every trajectory, not uniform "
        "(gain-no-uniform); (35) proved",
        (("theorem-1", "corrected"), ("gain-no-uniform", "corrected")),
    ),
)
