"""The rows about a model of the user's: its basis and its plant, beside the claims about its law.

``symadapt check --model FILE`` runs the claims about the model's law through
:func:`proofs_checks.run_all` at the law's d and variant, then these rows on the model itself:
``sector-5`` and ``controller-11`` on its basis, ``compat-14``, ``bound-10``, ``bound-32`` and
``theorem-1`` on its plant (:func:`model_rows`). Each returns a :class:`~proofs_checks.evidence.Result` of the
registry's claim, so a row reads like the claim's rows on the Section 5 example.
"""

from __future__ import annotations

from functools import partial
from typing import Iterator

import symadapt as sa

from . import _smt, controller, structure, theorem
from .evidence import Expect, Result, variant_name
from .registry import BY_ID, _sector_result, run_claim

#: the claims with a row on the model itself (beside, for controller-11, its row on the law)
ROWS = ("sector-5", "controller-11", "compat-14", "bound-10", "bound-32", "theorem-1")


def sector_result(basis: sa.Basis, expected: Expect) -> Result:
    """The ``sector-5`` result of one basis (:func:`proofs_checks.sector.sector_constants`).

    Parameters
    ----------
    basis : symadapt.Basis
        The basis checked.
    expected : Expect
        What the verdict must be (a cubic basis must be refuted: (C2)).

    Returns
    -------
    Result
        With the variant column "basis NAME".
    """
    return _sector_result(BY_ID["sector-5"], basis, expected)


def controller_result(basis: sa.Basis, law: sa.EstimatorLaw, *, timeout_ms: int | None = None) -> Result:
    """The ``controller-11`` result of ``law`` on a basis of the user's (a model file's).

    (i)-(iii) on the controller's free step (every basis) and (iv) phi defined for every x
    (:func:`proofs_checks.controller.check_guard` with ``basis``).

    Parameters
    ----------
    basis : symadapt.Basis
        The basis (its d is the law's).
    law : symadapt.EstimatorLaw
        The law.
    timeout_ms : int, optional
        z3 per-query budget (default the checker's).

    Returns
    -------
    Result
        With the variant column "basis NAME" and the claim's expectation for the law's variant.
    """
    claim = BY_ID["controller-11"]
    extra = {} if timeout_ms is None else {"timeout_ms": timeout_ms}
    finding = controller.check_guard(law, basis=basis, **extra)
    return claim.result(finding, variant=f"basis {basis.name}", d=law.d, expected=claim.expected(law))


def theorem_result(model: sa.Model, expected: Expect, *, quick: bool = False, timeout_ms: int | None = None) -> Result:
    """The ``theorem-1`` result of a model's law on its plant (:func:`proofs_checks.theorem.check_model`).

    Parameters
    ----------
    model : symadapt.Model
        The model (plant, law, initial estimate, bounds, signals).
    expected : Expect
        What the verdict must be.
    quick : bool
        Fewer, shorter runs and a shorter search.
    timeout_ms : int, optional
        The z3 per-query budget (default ``_smt.QUERY_TIMEOUT_MS``).

    Returns
    -------
    Result
        With the variant column of the model's law and its d.
    """
    budget = timeout_ms or _smt.QUERY_TIMEOUT_MS
    finding = theorem.check_model(model, row=partial(run_claim, timeout_ms=budget), quick=quick, timeout_ms=budget)
    return BY_ID["theorem-1"].result(finding, variant=variant_name(model.law), d=model.law.d, expected=expected)


def plant_results(model: sa.Model, *, claims=("compat-14", "bound-10", "bound-32"),
                  timeout_ms: int | None = None) -> Iterator[Result]:
    """``compat-14``, ``bound-10``, ``bound-32`` on a model's own plant (its output expression, its
    true bounds eps and D of (6), (7b); (10) with the model's law's control hook).

    Parameters
    ----------
    model : symadapt.Model
        The model.
    claims : sequence of str
        Which of the three.
    timeout_ms : int, optional
        The z3 per-query budget.

    Yields
    ------
    Result
        With the variant column "plant NAME" and the claim's expectation (hold).
    """
    budget = timeout_ms or _smt.QUERY_TIMEOUT_MS
    plant, eps, D = model.plant, model.eps, model.D
    checks = {
        "compat-14": lambda: structure.check_compat_bounds(plant, eps_bound=eps, D_bound=D, eps=eps, D=D,
                                                           timeout_ms=budget),
        "bound-10": lambda: structure.check_bound10(plant, model.law, eps=eps, D=D, timeout_ms=budget),
        "bound-32": lambda: structure.check_bound32(plant, eps=eps, D=D, timeout_ms=budget),
    }
    for cid in claims:
        claim = BY_ID[cid]
        yield claim.result(checks[cid](), variant=f"plant {plant.name}", d=plant.d, expected=Expect.HOLD)


def model_rows(model: sa.Model, *, claims=None, quick: bool = False, timeout_ms: int | None = None) -> Iterator[Result]:
    """The rows on ``model`` itself: ``sector-5`` and ``controller-11`` on its basis, ``compat-14``,
    ``bound-10``, ``bound-32`` and ``theorem-1`` on its plant.

    Parameters
    ----------
    model : symadapt.Model
        The model.
    claims : sequence of str, optional
        Only the rows of these claim ids (default all of :data:`ROWS`).
    quick : bool
        Fewer, shorter runs for ``theorem-1``.
    timeout_ms : int, optional
        The z3 per-query budget.

    Yields
    ------
    Result
        One row per claim wanted, in the order above.
    """
    def wanted(cid):
        return claims is None or cid in claims

    if wanted("sector-5"):
        yield sector_result(model.plant.basis, Expect.INFO)
    if wanted("controller-11"):
        yield controller_result(model.plant.basis, model.law, timeout_ms=timeout_ms)
    yield from plant_results(model, claims=[c for c in ("compat-14", "bound-10", "bound-32") if wanted(c)],
                             timeout_ms=timeout_ms)
    if wanted("theorem-1"):
        yield theorem_result(model, BY_ID["theorem-1"].expected(model.law), quick=quick, timeout_ms=timeout_ms)
