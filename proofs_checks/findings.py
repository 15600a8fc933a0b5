"""The findings of this process: one bounded cache of decided claims, and the premises of a claim.

:func:`decide` is ``claim.prove(context)`` through :data:`FINDINGS`, keyed by the claim object,
the subject of the row, the law's identity (:func:`proofs_checks.cache.law_identity`), the model,
the z3 budget and, for a claim whose check simulates runs, ``quick``. A reduction and the
Theorem read their premises through :func:`premise`, so a premise shared by several rows is
proved once per process. What z3 gave up on is never kept.
"""

from __future__ import annotations

import os
from dataclasses import replace

from ._memo import Memo
from .context import Context
from .evidence import Claim, Expect, Finding, Result, Verdict

#: the findings of this process, by claim, subject, law, model and limits
FINDINGS = Memo()


def _key(claim: Claim, ctx: Context):
    """The memo key of ``claim`` in ``ctx``, or None when the law's identity cannot be stated
    (:func:`proofs_checks.cache.law_identity`): then the claim is decided afresh each time."""
    from .cache import law_identity

    law = law_identity(ctx.law)
    if law is None:
        return None
    basis = None if ctx.basis is None else (ctx.basis.name, ctx.basis.function.serialize())
    return (claim, ctx.subject, basis, law, ctx.model, ctx.timeout_ms, ctx.quick if claim.runs else None,
            os.environ.get("SYMADAPT_Z3_WALL_S"))


def decide(claim: Claim, ctx: Context) -> Finding:
    """``claim.prove(ctx)``, through :data:`FINDINGS`.

    Parameters
    ----------
    claim : Claim
    ctx : Context

    Returns
    -------
    Finding
    """
    return FINDINGS.get(_key(claim, ctx), lambda: claim.prove(ctx),
                        keep=lambda f: f.verdict is not Verdict.INCONCLUSIVE)


def premise(claim: Claim, ctx: Context) -> Result:
    """The result of a premise of a reduction or of the Theorem: ``claim`` about its own first
    subject (the law, or the model's plant), for the law and model of ``ctx``, expected
    nothing (a premise's verdict is read, not judged), through the one bounded cache.

    Parameters
    ----------
    claim : Claim
        The premise.
    ctx : Context
        The context of the claim that stands on it.

    Returns
    -------
    Result
    """
    sub = replace(ctx, subject=claim.subjects[0], expected=Expect.INFO, basis=None)
    return claim.result(decide(claim, sub), sub)


def premises(claim: Claim, ctx: Context) -> dict[str, Result]:
    """:func:`premise` of each of ``claim.premises``, by id.

    Parameters
    ----------
    claim : Claim
        The claim whose premises are read.
    ctx : Context
        Its context.

    Returns
    -------
    dict
        Claim id -> Result.
    """
    return {p.id: premise(p, ctx) for p in claim.premises}


__all__ = ["FINDINGS", "Memo", "decide", "premise", "premises"]
