"""proofs_checks: prove or refute the paper's claims from the package's own CasADi expressions.

    report = proofs_checks.run_all(d=(1, 2, 3), variants=tuple(symadapt.Variant), quick=False)
    print(report.table()); report.ok

Each claim (proofs_checks.claims.CLAIMS, one object each) is checked with the strongest
method that applies: an SMT proof (z3, on the translated expression graph), a refutation
by a counterexample re-evaluated exactly and through the CasADi Function, a numerical
check on samples/trajectories, or "not checkable here" with the reason. Any law can be
checked (:func:`run_claim`): an AdaptiveLaw of any variant, a baseline, a user's own
:class:`symadapt.EstimatorLaw` subclass.

Modules: :mod:`~proofs_checks.evidence` (the evidence types and the claim object, a leaf),
:mod:`~proofs_checks.context` (what a claim is checked on: the law, the model, the limits),
the claim modules (lyapunov, structure, gain_law, guard, identity, sector,
trajectories; they decide for the law, plant or basis they are given and import no claims
table), :mod:`~proofs_checks.claims` (the claim objects, the errata, :func:`run_claim`),
:mod:`~proofs_checks.report` and
:mod:`~proofs_checks.falsifier` (:func:`falsify`: a worst-case search over the admissible
disturbances, IPOPT on the unrolled closed loop; a search, not a proof).
"""

from __future__ import annotations

import os
import sys
import time
from functools import lru_cache
from typing import Callable, Iterable

import symadapt as sa
from symadapt import Variant

from . import floating
from .cache import ProofCache
from .claims import BY_ID, CLAIMS, run_claim
from .context import Context, section5
from .evidence import Claim, Expect, Method, Result, Verdict
from .falsifier import FalsifyResult, falsify
from .on_model import controller_result, model_rows, sector_result, theorem_result
from .report import Report

__all__ = ["CLAIMS", "Claim", "Context", "Expect", "FalsifyResult", "Method", "ProofCache", "Report", "Result",
           "Verdict",
           "controller_result", "model_rows", "sector_result", "theorem_result",
           "falsify", "run_all", "run_claim", "section5"]


def _parse_variants(variants) -> tuple[Variant, ...]:
    if isinstance(variants, Variant):
        return (variants,)
    out = tuple(variants)
    for v in out:
        if not isinstance(v, Variant):
            raise sa.ParameterTypeError("variants", "symadapt.Variant members", v)
    return out


#: the extra sector checks of run_all: (basis builder, argument, expectation)
_EXTRA_BASES = (("linear", 2, Expect.HOLD), ("polynomial", 3, Expect.REFUTE))
#: the dimension-free claims run_all also checks for the baselines whose (27)-type claims apply
#: (:func:`proofs_checks.dimfree.form_of`): a fixed dead zone, for truths within its known bounds
BASELINE_CLAIMS = ("lyapunov-27a-any", "lyapunov-27b-any", "lyapunov-28-any")


@lru_cache(maxsize=None)
def _baseline(name: str) -> sa.EstimatorLaw:
    """The baseline checked by the dimension-free claims (one per process), with the Section 5 bounds."""
    from symadapt.baselines import FixedDeadZone

    m = section5()
    return {"dead-zone": FixedDeadZone(1, eps_bound=m.eps, D_bound=m.D)}[name]


@lru_cache(maxsize=None)
def _law(d: int, variant: Variant) -> sa.AdaptiveLaw:
    """The law checked for (d, variant), one per process: the checks of one law share the
    Functions and translations it caches (laws are immutable)."""
    return sa.AdaptiveLaw(d, variant=variant)


_CUSTOM: dict = {}


def _custom_law(laws: Callable, d: int, variant: Variant) -> sa.EstimatorLaw:
    """``laws(d, variant=variant)``, once per process and arguments (the checks of one law
    share its cached Functions)."""
    key = (laws, d, variant)
    if key not in _CUSTOM:
        law = laws(d, variant=variant)
        if not isinstance(law, sa.EstimatorLaw):
            raise sa.ParameterTypeError("laws", "a callable laws(d, variant=...) returning a symadapt.EstimatorLaw",
                                        law)
        _CUSTOM[key] = law
    return _CUSTOM[key]


#: claims sharing one expensive proof per policy (the floating-point guard; cached per
#: process): in a pool, the first check of each runs alone and passes the proof to the others
_SHARED = {"gain-12-fp64", "gain-12-fp32"}

#: the checks' expected CPU seconds (a cold ``symadapt check``, every claim measured one by
#: one): the pool starts the longest first, so no long check is left for the end while the
#: other worker idles. Only the schedule depends on it, never a result or the report's order;
#: a check not listed counts as :data:`_SHORT_S`
_EXPECTED_S = {"gain-12-fp64": 48.0, "theorem-1": 12.0, "gain-12-fp32": 13.0, "worst-28": 4.0,
               "ultimate-31": 3.0, "controller-11": 1.5, "gain-12": 1.0, "lyapunov-exact": 1.0,
               "fit-34": 0.8, "lemma-b": 0.7, "gain-nearest": 0.6}
_SHORT_S = 0.2


def _expected_s(job: tuple) -> float:
    """The expected CPU seconds of one check of :func:`run_all` (:data:`_EXPECTED_S`; the
    SMT queries grow with d, so a larger d breaks the ties first)."""
    if job[0] == "claim":
        return _EXPECTED_S.get(job[1], _SHORT_S) * (1.0 + 0.01 * job[3])
    if job[0] == "baseline":
        return 0.5
    return _SHORT_S


def _check(job: tuple, primer: bool = False, seeds: dict | None = None):
    """One check of :func:`run_all`, described by picklable values (runs in a worker process).

    ``seeds``: proofs of the floating-point guard already found by another worker (the same
    cache entries this process would compute); ``primer``: also return this process's.
    """
    if seeds:
        floating._CACHE.update(seeds)
    if job[0] == "claim":
        _, claim_id, variant, k, quick, timeout_ms, laws = job
        law = _law(k, variant) if laws is None else _custom_law(laws, k, variant)
        res = run_claim(BY_ID[claim_id], law, quick=quick, timeout_ms=timeout_ms)
        return (res, dict(floating._CACHE)) if primer else res
    if job[0] == "baseline":
        _, claim_id, name, timeout_ms = job
        return run_claim(BY_ID[claim_id], _baseline(name), expected=Expect.HOLD, timeout_ms=timeout_ms)
    _, builder, arg, expected = job
    return sector_result(getattr(sa.Basis, builder)(arg), expected)


def _cache_key(job: tuple) -> str | None:
    """The proof-cache key of one check of :func:`run_all` (:func:`proofs_checks.cache.key`),
    or None when the check cannot be cached (:func:`proofs_checks.cache.law_identity`)."""
    from . import cache

    if job[0] == "claim":
        _, claim_id, variant, k, quick, timeout_ms, laws = job
        law = _law(k, variant) if laws is None else _custom_law(laws, k, variant)
        subject = cache.law_identity(law)
        check = ("claim", claim_id, variant.value, k, quick, timeout_ms)
    elif job[0] == "baseline":
        _, claim_id, name, timeout_ms = job
        subject = cache.law_identity(_baseline(name))
        check = ("baseline", claim_id, name, timeout_ms)
    else:
        _, builder, arg, expected = job
        basis = getattr(sa.Basis, builder)(arg)
        subject = (basis.name, basis.function.serialize())
        check = ("sector", builder, arg, expected.value)
    return None if subject is None else cache.key(check, subject)


def _pool(jobs: int):
    """A process pool of ``jobs`` workers: forked where the platform can (the workers start
    with this process's imports), spawned elsewhere."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") and "fork" in methods else "spawn")
    return ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)


def run_all(
    *,
    d: Iterable[int] = (1, 2, 3),
    variants: Iterable[Variant] = tuple(Variant),
    quick: bool = False,
    claims: Iterable[str] | None = None,
    progress: Callable[[Result, int, int], None] | None = None,
    extra_bases: bool = True,
    baselines: bool = True,
    timeout_ms: int | None = None,
    jobs: int | None = None,
    laws: Callable | None = None,
    cache: ProofCache | None = None,
) -> Report:
    """Check every registered claim for each variant (and each d for per-step claims).

    Parameters
    ----------
    d : int or iterable of int
        Dimensions of the per-step (``per_d``) claims.
    variants : Variant or iterable of Variant
        Law variants; a claim runs for the variants its record expects something of.
    quick : bool
        Shorter trajectories and Monte Carlo runs.
    claims : iterable of str, optional
        Only these claim ids.
    progress : callable, optional
        ``progress(result, k, n)``, called after each check (in the order checks finish;
        k counts them).
    extra_bases : bool
        Add the sector check of a linear and a cubic basis (the cubic must be refuted: (C2)).
    baselines : bool
        Add the dimension-free claims of :data:`BASELINE_CLAIMS` for the fixed dead zone
        (``FixedDeadZone`` with the Section 5 bounds; variant column "dead-zone", expected to hold).
    timeout_ms : int, optional
        The z3 per-query budget (nominal ms; enforced as z3's deterministic resource limit
        ``_limits.RLIMIT_PER_MS x timeout_ms``, so a verdict does not depend on the load).
    jobs : int, optional
        Worker processes the checks are spread over (default: every core; 1 runs them in
        this process, one after the other). The report lists the results in the same
        order whatever ``jobs``.
    laws : callable, optional
        The laws checked: ``laws(d, variant=variant)`` returns the law of each (d, variant)
        row (a subclass of ``AdaptiveLaw``, the law with another gain policy:
        ``functools.partial(symadapt.AdaptiveLaw, gain=...)``); default
        ``symadapt.AdaptiveLaw(d, variant=variant)``. With ``jobs`` > 1 it must be picklable
        (a class or a function of an importable module). The expectations are the
        claims' for the law's variant.
    cache : ProofCache, optional
        Answer each check found in it from it (the same claim, law graph, parameters, code
        and solver versions: :mod:`proofs_checks.cache`) and store every new conclusive
        result; default none (every check runs). ``Report.cached`` counts the answers.

    Returns
    -------
    Report

    Raises
    ------
    symadapt.ValidationError
        A bad d or ``jobs``, or an unknown claim id.
    symadapt.ParameterTypeError
        ``variants`` not Variant members, ``laws`` not callable or returning something else than a law.
    """
    ds = tuple(sa._validate.positive_int("d", k) for k in ((d,) if isinstance(d, int) else d))
    vs = _parse_variants(variants)
    workers = (os.cpu_count() or 1) if jobs is None else sa._validate.positive_int("jobs", jobs)
    if laws is not None and not callable(laws):
        raise sa.ParameterTypeError("laws", "a callable laws(d, variant=...) returning a symadapt.EstimatorLaw", laws)
    wanted = None if claims is None else set(claims)
    if wanted is not None:
        unknown = sorted(wanted - set(BY_ID))
        if unknown:
            raise sa.ValidationError("claims", f"claim ids among {sorted(BY_ID)}", unknown)
    todo = [("claim", c.id, v, k, quick, timeout_ms, laws) for c in CLAIMS if wanted is None or c.id in wanted
            for v in vs if v in c.expect
            for k in (ds if c.per_d else (1,))]
    if extra_bases and (wanted is None or "sector-5" in wanted):
        todo += [("sector", builder, arg, e) for builder, arg, e in _EXTRA_BASES]
    if baselines:
        todo += [("baseline", cid, "dead-zone", timeout_ms) for cid in BASELINE_CLAIMS
                 if wanted is None or cid in wanted]
    n = len(todo)
    report = Report()
    t0 = time.perf_counter()
    results: list = [None] * n
    keys = [_cache_key(job) for job in todo] if cache is not None else [None] * n
    done = 0
    for i, name in enumerate(keys):
        hit = None if name is None else cache.get(name)
        if hit is not None:
            results[i] = hit
            done += 1
            if progress:
                progress(hit, done, n)
    report.cached = done
    misses = [i for i in range(n) if results[i] is None]

    def record(i, res):
        nonlocal done
        results[i] = res
        if keys[i] is not None:
            cache.put(keys[i], res)
        done += 1
        if progress:
            progress(res, done, n)

    if workers == 1 or len(misses) <= 1:
        for i in misses:
            record(i, _check(todo[i]))
    else:
        from concurrent.futures import FIRST_COMPLETED, wait

        # the longest first (:data:`_EXPECTED_S`): the long checks start early, the short ones fill in
        order = sorted(misses, key=lambda i: (-_expected_s(todo[i]), i))
        shared = [i for i in order if todo[i][0] == "claim" and todo[i][1] in _SHARED]
        primers = {todo[i][1]: i for i in reversed(shared)}  # the first check of each shared claim
        later = [i for i in shared if i not in primers.values()]
        first = [*primers.values(), *(i for i in order if i not in shared)]
        with _pool(min(workers, len(misses))) as pool:
            futures = {pool.submit(_check, todo[i], i in primers.values()): i for i in first}
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    i = futures[f]
                    res = f.result()
                    if i in primers.values():
                        res, seeds = res
                        for k in (k for k in later if todo[k][1] == todo[i][1]):
                            nf = pool.submit(_check, todo[k], False, seeds)
                            futures[nf] = k
                            pending.add(nf)
                    record(i, res)
    report.results.extend(results)
    report.seconds = time.perf_counter() - t0
    return report
