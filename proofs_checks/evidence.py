"""The evidence types of ``proofs_checks``: what a check establishes and the claim record.

A check decides a claim for one law and returns a :class:`Finding` (method, verdict,
margin, counterexample, time); bound to the :class:`Claim` record it checks, the law's
variant, d and the expectation, it becomes a :class:`Result`, one row of the report.

This module is a leaf: it imports no other module of ``proofs_checks``, so every claim
module, the registry and the report depend on it and on nothing circular.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Callable, Mapping

from symadapt import Variant


class Verdict(enum.Enum):
    """What a check established."""

    PROVED = "proved"
    """SMT proof (z3, nonlinear real arithmetic or IEEE-754 floating point), exact symbolic
    identity, or a reduction to such proofs whose every scalar step is z3-checked."""
    REFUTED = "refuted"
    """A counterexample, re-evaluated exactly (rationals) and through the CasADi Function."""
    HOLDS_NUMERICALLY = "holds numerically"
    """No violation on N samples / M trajectories plus an adversarial search."""
    VIOLATED_NUMERICALLY = "violated numerically"
    """A violation observed on samples or trajectories (not an exact counterexample)."""
    INCONCLUSIVE = "inconclusive"
    """The solver timed out or returned unknown."""
    NOT_CHECKABLE = "not checkable here"


class Method(enum.Enum):
    """How a verdict was reached."""

    SMT = "SMT (z3)"
    SYMBOLIC = "exact algebra (sympy)"
    WITNESS = "constructed witness, exact + CasADi re-check"
    REDUCTION = "reduction to proved per-step claims"
    """Induction or telescoping from per-step claims proved by z3, each scalar step z3-checked."""
    FLOAT = "SMT (z3 floating point)"
    """z3's IEEE-754 theory on the exact operation sequence of a subgraph."""
    FLOAT_SEARCH = "floating-point search (binary64 / binary32), re-evaluated"
    """The law's graph evaluated in IEEE binary64 or binary32 on points directed at underflow and
    at random exponents; a point found is re-evaluated and compared exactly."""
    DIMFREE = "SMT (z3), scalar reduction + graph structure"
    """A claim for every d: z3 on a statement over the scalars the update depends on, and z3
    on the law's graph at each checked d that it is of that scalar form."""
    SAMPLING = "random samples + adversarial search"
    TRAJECTORY = "closed-loop trajectories"
    NONE = "none"


class Expect(enum.Enum):
    """What the check must report for the run to pass (exit code of ``symadapt check``)."""

    HOLD = "hold"
    """proved or holds numerically"""
    REFUTE = "refute"
    """a refutation (counterexample or observed violation) must be found"""
    INFO = "info"
    """reported, never fails the run"""


HOLDING = (Verdict.PROVED, Verdict.HOLDS_NUMERICALLY)
FAILING = (Verdict.REFUTED, Verdict.VIOLATED_NUMERICALLY)


@dataclass(frozen=True)
class Finding:
    """What one check established about one law (or plant, or basis).

    Attributes
    ----------
    method : Method
        How the verdict was reached.
    verdict : Verdict
        What was established.
    detail : str
        A short human-readable account (case split, constants, counterexample summary).
    margin : float or None
        Worst margin found (>= 0 holds, < 0 violated), when the check measures one.
    samples : int or None
        Number of samples, runs or steps behind a numerical verdict.
    counterexample : dict or None
        The refuting point, when there is one.
    seconds : float
        Wall time of the check.
    """

    method: Method
    verdict: Verdict
    detail: str = ""
    margin: float | None = None
    samples: int | None = None
    counterexample: dict[str, Any] | None = None
    seconds: float = 0.0


def found(t0: float, method: Method, verdict: Verdict, **kw) -> Finding:
    """A :class:`Finding` whose time is measured from ``t0`` (a ``time.perf_counter()`` value).

    Parameters
    ----------
    t0 : float
        Start of the check.
    method, verdict : Method, Verdict
        As :class:`Finding`.
    **kw
        The other :class:`Finding` fields (detail, margin, samples, counterexample).

    Returns
    -------
    Finding
    """
    return Finding(method=method, verdict=verdict, seconds=time.perf_counter() - t0, **kw)


@dataclass(frozen=True)
class Result:
    """One claim checked for one law variant (and dimension d where it applies).

    The identifying fields (claim, equations, statement) come from the :class:`Claim`
    record, the others from the :class:`Finding` (see :meth:`Claim.result`).

    Attributes
    ----------
    claim, equations, statement : str
        The claim id, its equation numbers (comma-joined) and statement.
    variant : str
        The law variant (or label), "section 5 plant" or "basis NAME".
    d : int, str or None
        The dimension checked; "any" for a claim proved for every d.
    method, verdict, detail, margin, samples, counterexample, seconds
        As :class:`Finding`.
    expected : Expect
        What the verdict must be for :attr:`ok`.
    """

    claim: str
    equations: str
    statement: str
    variant: str
    d: int | str | None
    method: Method
    verdict: Verdict
    expected: Expect = Expect.INFO
    detail: str = ""
    margin: float | None = None
    """Worst margin found (>= 0 holds, < 0 violated), when the check measures one."""
    samples: int | None = None
    counterexample: dict[str, Any] | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        """True when the verdict is what ``expected`` asks for (always for Expect.INFO)."""
        if self.expected is Expect.HOLD:
            return self.verdict in HOLDING
        if self.expected is Expect.REFUTE:
            return self.verdict in FAILING
        return True

    def as_dict(self) -> dict[str, Any]:
        """The result as JSON-ready values.

        Returns
        -------
        dict
            Every field (enums by value, a non-finite margin as text) and ``ok``.
        """
        out = asdict(self)
        out["method"] = self.method.value
        out["verdict"] = self.verdict.value
        out["expected"] = self.expected.value
        out["ok"] = self.ok
        if out["margin"] is not None and not math.isfinite(out["margin"]):
            out["margin"] = str(out["margin"])
        return out


@dataclass(frozen=True)
class Context:
    """How a claim is checked: run length, solver timeout and the expected outcome.

    Attributes
    ----------
    timeout_ms : int
        The z3 per-query budget, enforced as the deterministic resource limit
        ``_limits.RLIMIT_PER_MS x timeout_ms``; a query that reaches it makes the claim
        inconclusive (the row says which limit stopped it).
    quick : bool
        Shorter trajectories and Monte Carlo runs.
    expected : Expect
        What the verdict must be for the run to pass.
    """

    timeout_ms: int
    quick: bool = False
    expected: Expect = Expect.INFO


def variant_name(law) -> str:
    """The variant column of a law's results: its :class:`symadapt.Variant` value, or its
    ``label`` for a law without one (a baseline, a user's law).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.

    Returns
    -------
    str
    """
    variant = getattr(law, "variant", None)
    return variant.value if isinstance(variant, Variant) else str(law.label)


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and how it is checked.

    Attributes
    ----------
    id : str
        The claim id (``symadapt check --claim``).
    equations : tuple of str
        The paper's equation numbers the claim is about, e.g. ``("(26)", "(27)")``.
    statement : str
        The claim in words and formulas.
    code : str
        Where the checked expression lives in the package.
    per_d : bool
        Checked for each d (SMT) rather than once (trajectories of the d = 1 plant, bases).
    expect : Mapping
        Variant -> :class:`Expect`; variants missing are not run for this claim by ``run_all``.
    check : callable
        ``check(claim, law, ctx) -> Result``: decides the claim for ``law`` with the
        :class:`Context` ``ctx``.
    """

    id: str
    equations: tuple[str, ...]
    statement: str
    code: str
    per_d: bool
    expect: Mapping[Variant, Expect]
    check: Callable[[Claim, Any, Context], Result] = field(compare=False, repr=False)

    def expected(self, subject) -> Expect:
        """The expectation for a :class:`symadapt.Variant` or for a law.

        Parameters
        ----------
        subject : Variant or symadapt.EstimatorLaw
            A variant, or a law (its ``variant``; a law without one gets Expect.INFO).

        Returns
        -------
        Expect
        """
        variant = subject if isinstance(subject, Variant) else getattr(subject, "variant", None)
        if not isinstance(variant, Variant):
            return Expect.INFO
        return self.expect.get(variant, Expect.INFO)

    def result(self, finding: Finding, *, variant: str, d: int | str | None, expected: Expect) -> Result:
        """Bind a finding to this claim.

        Parameters
        ----------
        finding : Finding
            What the check established.
        variant : str
            The variant column (a law variant, "section 5 plant", "basis NAME").
        d : int, str or None
            The dimension the finding is for ("any": every d).
        expected : Expect
            What the verdict must be.

        Returns
        -------
        Result
        """
        values = {f.name: getattr(finding, f.name) for f in fields(Finding)}
        return Result(claim=self.id, equations=",".join(self.equations), statement=self.statement,
                      variant=variant, d=d, expected=expected, **values)

    def law_result(self, finding: Finding, law, ctx: Context) -> Result:
        """:meth:`result` for a finding about ``law`` (its variant name and d).

        Parameters
        ----------
        finding : Finding
            What the check established.
        law : symadapt.EstimatorLaw
            The law checked.
        ctx : Context
            Carries the expectation.

        Returns
        -------
        Result
        """
        return self.result(finding, variant=variant_name(law), d=law.d, expected=ctx.expected)


__all__ = ["FAILING", "HOLDING", "Claim", "Context", "Expect", "Finding", "Method", "Result", "Verdict", "found",
           "variant_name"]
