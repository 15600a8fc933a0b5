"""The rows about a model of the user's: its basis and its plant, beside the claims about its law.

``symadapt check --model FILE`` runs the claims about the model's law through
:func:`proofs_checks.run_all` at the law's d and variant, then these rows on the model itself
(:func:`model_rows`): ``sector-5`` and ``controller-11`` on its basis, ``compat-14``,
``bound-10``, ``bound-32`` and ``theorem-1`` on its plant. Each is the claim object of
:mod:`proofs_checks.claims` run with the model in its context (:func:`proofs_checks.run_claim`
``model=``), so a row reads like the claim's rows on the Section 5 example and is decided by the
same check.
"""

from __future__ import annotations

from typing import Iterator

import symadapt as sa

from .claims import BY_ID, run_claim
from .evidence import Expect, Result

#: the claims with a row on the model itself, and what each row is about
ROWS = ("sector-5", "controller-11", "compat-14", "bound-10", "bound-32", "theorem-1")
_SUBJECT = {"sector-5": "basis", "controller-11": "basis", "compat-14": "plant", "bound-10": "plant",
            "bound-32": "plant", "theorem-1": "law"}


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
    from .context import section5

    return run_claim("sector-5", section5().law, basis=basis, expected=expected)


def controller_result(basis: sa.Basis, law: sa.EstimatorLaw, *, timeout_ms: int | None = None) -> Result:
    r"""The ``controller-11`` result of ``law`` on a basis of the user's (a model file's).

    (i)-(iii) on the controller's free step (every basis) and (iv) :math:`\phi` defined for every :math:`x`
    (:func:`proofs_checks.guard.check_guard` with ``basis``).

    Parameters
    ----------
    basis : symadapt.Basis
        The basis (its :math:`d` is the law's).
    law : symadapt.EstimatorLaw
        The law.
    timeout_ms : int, optional
        z3 per-query budget (default the checker's).

    Returns
    -------
    Result
        With the variant column "basis NAME" and the claim's expectation for the law's variant.
    """
    return run_claim("controller-11", law, subject="basis", basis=basis, timeout_ms=timeout_ms)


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
        The z3 per-query budget (default ``_prover.QUERY_TIMEOUT_MS``).

    Returns
    -------
    Result
        With the variant column of the model's law and its :math:`d`.
    """
    return run_claim("theorem-1", _law_of(model), model=model, quick=quick, expected=expected, timeout_ms=timeout_ms)


def plant_results(model: sa.Model, *, claims=("compat-14", "bound-10", "bound-32"),
                  timeout_ms: int | None = None) -> Iterator[Result]:
    r"""``compat-14``, ``bound-10``, ``bound-32`` on a model's own plant (its output expression, its
    true bounds :math:`\varepsilon` and :math:`D` of (6), (7b); (10) with the model's law's control hook).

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
    for cid in claims:
        yield run_claim(cid, _law_of(model), model=model, expected=Expect.HOLD, timeout_ms=timeout_ms)


def _law_of(model) -> sa.EstimatorLaw:
    if not isinstance(model, sa.Model):
        raise sa.ParameterTypeError("model", "a symadapt.Model (symadapt.load_model)", model)
    return model.law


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
        One row per claim wanted, in the order above. ``sector-5`` is reported (expected
        nothing): a basis outside (5) is a finding about the model, not a failure of the check;
        the plant rows are expected to hold; ``theorem-1`` gets the claim's expectation for the
        law's variant.
    """
    law = _law_of(model)
    expected = {"sector-5": Expect.INFO, "compat-14": Expect.HOLD, "bound-10": Expect.HOLD, "bound-32": Expect.HOLD}
    for cid in ROWS:
        if claims is None or cid in claims:
            yield run_claim(BY_ID[cid], law, model=model, subject=_SUBJECT[cid], expected=expected.get(cid),
                            quick=quick, timeout_ms=timeout_ms)
