"""Shared helpers of the claim modules: the gain a claim needs, witness candidates, and the
finding of an SMT outcome."""

from __future__ import annotations

from typing import Callable

import symadapt as sa

from .evidence import Finding, Method, Verdict, found


def gain_of(law: sa.EstimatorLaw) -> sa.GainPolicy:
    """The gain policy (25) of ``law``, for the claims that are about one.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law; a law that uses a gain policy keeps it in ``law.gain``.

    Returns
    -------
    symadapt.GainPolicy

    Raises
    ------
    symadapt.ValidationError
        Naming ``law`` when it has no gain policy.
    """
    gain = getattr(law, "gain", None)
    if not isinstance(gain, sa.GainPolicy):
        raise sa.ValidationError("law", "a law with a gain policy (25) in law.gain (a symadapt.GainPolicy)",
                                 f"{type(law).__name__} with gain {gain!r}")
    return gain


def gain_range(law: sa.EstimatorLaw) -> tuple[float, float]:
    """(gamma_min, gamma_max) declared by the law's gain policy (25).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (its declared range is read, never its class).

    Returns
    -------
    gamma_min, gamma_max : float

    Raises
    ------
    symadapt.ValidationError
        As :func:`gain_of`.
    """
    g = gain_of(law)
    return float(g.gamma_min), float(g.gamma_max)


def full_state(law: sa.EstimatorLaw, estimate):
    """The law's whole state from estimates [theta, b, D, eps] (19) (one or a (B, d + 3)
    array): the law-specific entries after them take the law's initial values.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.
    estimate : array_like
        Of length d + 3 (last axis).

    Returns
    -------
    numpy.ndarray
        Of length ``law.n_estimate`` (last axis).
    """
    return law.extend_initial(estimate)


def candidate_points(law: sa.EstimatorLaw):
    """Deterministic readable candidate points (estimate, chi, g, y) for counterexamples:
    simple estimates, regressors and bounds, the kind a reader can recompute by hand.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law (the estimate is extended to ``law.n_estimate`` by :func:`full_state`).

    Yields
    ------
    estimate, chi : list of float
        Of lengths ``law.n_estimate`` and d + 1.
    g, y : float
    """
    d = law.d
    for g in (2.0, 3.0, 0.0, 0.5, 1.0, 5.0):
        for u in (0.0, 0.5, 1.0):
            for y in (1.0, 2.0, 10.0):
                for b in (1.0, -1.0):
                    est = [float(x) for x in full_state(law, [0.0] * d + [b, 0.0, 0.0])]
                    chi = [0.0] * d + [u]
                    yield est, chi, g, y


def settle(out, t0: float, *, proved: str, refute: Callable[[dict], tuple[bool, dict]] | None = None) -> Finding:
    """The finding of an SMT outcome (``_prover.Outcome``).

    Parameters
    ----------
    out : _prover.Outcome
        ``unsat`` proves the claim, ``sat`` carries a model, anything else is inconclusive.
    t0 : float
        Start of the check (``time.perf_counter()``).
    proved : str
        The detail of a proof.
    refute : callable, optional
        ``refute(model) -> (confirmed, fields)`` re-checks a z3 model (a dict name -> float)
        independently (through the CasADi Function): the verdict is REFUTED when confirmed,
        INCONCLUSIVE otherwise, with the :class:`Finding` ``fields`` (counterexample,
        margin, detail). Without it a model refutes the claim as it is.

    Returns
    -------
    Finding
    """
    if out.status == "unsat":
        return found(t0, Method.SMT, Verdict.PROVED, detail=proved)
    if out.status == "sat":
        model = {k: float(v) for k, v in out.model.items()}
        if refute is None:
            return found(t0, Method.SMT, Verdict.REFUTED, counterexample=model or None, detail="z3 model")
        confirmed, kw = refute(model)
        return found(t0, Method.SMT, Verdict.REFUTED if confirmed else Verdict.INCONCLUSIVE, **kw)
    return found(t0, Method.SMT, Verdict.INCONCLUSIVE, detail=f"z3 {out.status}")


def z3_abs(x):
    """|x| as a z3 term.

    Parameters
    ----------
    x : z3 arithmetic term

    Returns
    -------
    z3 term
        ``If(x >= 0, x, -x)``.
    """
    import z3

    return z3.If(x >= 0, x, -x)


__all__ = ["candidate_points", "full_state", "gain_of", "gain_range", "settle", "z3_abs"]
