"""The evidence types of ``proofs_checks``: what a check establishes and the claim record.

A check decides a claim for one law and returns a :class:`Finding` (method, verdict,
margin, counterexample, time); bound to the :class:`Claim` record it checks, the law's
variant, d and the expectation, it becomes a :class:`Result`, one row of the report.

This module is a leaf: it imports no other module of ``proofs_checks``, so every claim
module, the claims table and the report depend on it and on nothing circular.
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
    r"""What one check established about one law (or plant, or basis).

    Attributes
    ----------
    method : Method
        How the verdict was reached.
    verdict : Verdict
        What was established.
    detail : str
        A short human-readable account (case split, constants, counterexample summary).
    margin : float or None
        Worst margin found (:math:`\ge 0` holds, :math:`< 0` violated), when the check measures one.
    samples : int or None
        Number of samples, runs or steps behind a numerical verdict.
    counterexample : dict or None
        The refuting point, when there is one.
    seconds : float
        Wall time of the check.
    d : int, str or None
        The dimensions the finding is about when not the law's: the :math:`d` where the graph of a
        law was checked for a claim for every :math:`d` ("1-5,8"), "any" for a verdict about every
        :math:`d`.
    """

    method: Method
    verdict: Verdict
    detail: str = ""
    margin: float | None = None
    samples: int | None = None
    counterexample: dict[str, Any] | None = None
    seconds: float = 0.0
    d: int | str | None = None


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
    """One claim checked for one law variant (and dimension :math:`d` where it applies).

    The identifying fields (claim, equations, statement) come from the :class:`Claim`
    record, the others from the :class:`Finding` (see :meth:`Claim.result`).

    Attributes
    ----------
    claim, equations, statement : str
        The claim id, its equation numbers (comma-joined) and statement.
    variant : str
        The law variant (or label), "section 5 plant" or "basis NAME".
    d : int, str or None
        The dimension checked; "any" for a claim proved for every :math:`d`.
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
class EveryD:
    """The form of a per-step claim for every :math:`d` (:mod:`proofs_checks.dimfree`).

    Attributes
    ----------
    addendum : str
        Appended to the claim's statement in the row of its every-d twin.
    scalar : object
        The statement over the scalars the update depends on: a
        :class:`proofs_checks.lyapunov.Decrease` or :data:`proofs_checks.dimfree.PROJECTION`.
    """

    addendum: str
    scalar: Any = field(repr=False)


@dataclass(frozen=True, eq=False)
class Claim:
    """One claim of the paper: what it says, what it stands on, how it is decided.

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
        Checked for each :math:`d` (SMT) rather than once (trajectories of the :math:`d = 1` plant, bases).
    expect : Mapping
        Variant -> :class:`Expect`; variants missing are not run for this claim by ``run_all``.
    check : callable
        ``check(claim, context) -> Finding``: decides the claim in a
        :class:`proofs_checks.context.Context` (the law, its model, the limits);
        :meth:`~proofs_checks.evidence.Claim.prove` calls it.
    subjects : tuple of str
        What a row of the claim can be about (:data:`proofs_checks.context.SUBJECTS`), the
        first by default: the law, the model's plant, a basis.
    premises : tuple of Claim
        The claims a reduction stands on, by object (empty for a claim decided directly);
        the check receives their results through :func:`proofs_checks.claims.premise`.
    every_d : EveryD or None
        The claim's form for every :math:`d`, if it has one (its row:
        :meth:`~proofs_checks.evidence.Claim.twin`).
    of : Claim or None
        For the every-:math:`d` twin: the per-:math:`d` claim it generalizes.
    runs : bool
        The check simulates closed-loop runs whose number and length follow the context's
        ``quick`` (so ``quick`` is part of what its finding depends on); False for a check
        that does not read it (a proof on the law's graph, the plant's expression, a basis).
    """

    id: str
    equations: tuple[str, ...]
    statement: str
    code: str
    per_d: bool
    expect: Mapping[Variant, Expect]
    check: Callable[[Claim, Any], Finding] = field(repr=False)
    subjects: tuple[str, ...] = ("law",)
    premises: tuple[Claim, ...] = ()
    every_d: EveryD | None = None
    of: Claim | None = None
    runs: bool = True

    def prove(self, context) -> Finding:
        """Decide the claim in ``context`` (a :class:`proofs_checks.context.Context`).

        Parameters
        ----------
        context : proofs_checks.context.Context

        Returns
        -------
        Finding
        """
        return self.check(self, context)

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

    def result(self, finding: Finding, context) -> Result:
        """Bind a finding to this claim: one row, its variant and d columns from what
        ``context`` is about (a finding's own ``d`` first: the :math:`d` of an every-:math:`d` proof).

        Parameters
        ----------
        finding : Finding
            What the check established.
        context : proofs_checks.context.Context
            The law, model and subject of the row, and its expectation.

        Returns
        -------
        Result
        """
        variant, d = context.columns()
        values = {f.name: getattr(finding, f.name) for f in fields(Finding) if f.name != "d"}
        return Result(claim=self.id, equations=",".join(self.equations), statement=self.statement,
                      variant=variant, d=d if finding.d is None else finding.d, expected=context.expected, **values)

    def twin(self, check: Callable[[Claim, Any], Finding]) -> Claim:
        """The claim's every-d twin ``ID-any``: the statement with :attr:`every_d`'s addendum,
        decided by ``check`` (once, not per :math:`d`), the same expectations.

        Parameters
        ----------
        check : callable
            ``check(twin, context) -> Finding`` (the twin's :attr:`of` is this claim).

        Returns
        -------
        Claim

        Raises
        ------
        ValueError
            The claim has no every-d form.
        """
        if self.every_d is None:
            raise ValueError(f"{self.id} has no form for every d")
        return Claim(f"{self.id}-any", self.equations, self.statement + self.every_d.addendum, self.code,
                     per_d=False, expect=self.expect, check=check, of=self, runs=False)


__all__ = ["FAILING", "HOLDING", "Claim", "EveryD", "Expect", "Finding", "Method", "Result", "Verdict", "found",
           "variant_name"]
