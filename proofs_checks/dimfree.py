r"""(20), (27a), (27b), (28) for every :math:`d` at once: a scalar reduction, and the structure of the law's
graph.

The update of the paper's law is :math:`p_t = p + \kappa w` with :math:`w = [s \chi, g, 1]`,
:math:`s = \operatorname{sign}(\bar e)`, :math:`p = [\tilde\theta_0, D, \varepsilon]` (19). With
:math:`\delta = \text{truth} - p`, in any inner-product space (any :math:`d`),

.. math::

    \begin{aligned}
    V_t - V_{t-1} &= \|\delta - \kappa w\|^2 - \|\delta\|^2 = -2 \kappa \langle w, \delta \rangle
        + \kappa^2 \|w\|^2, \\
    \langle w, \delta \rangle &= s (\bar e - n) + g (D^* - D) + (\varepsilon^* - \varepsilon), \qquad
    \|w\|^2 = s^2 \|\chi\|^2 + g^2 + 1,
    \end{aligned}

where :math:`n = y - \chi^T \tilde\theta_0^*` is the disturbance the truth implies
(:math:`|n| \le \varepsilon^* + D^* g`) and
:math:`\chi^T (\tilde\theta_0^* - \tilde\theta_0) = (y - n) - (y - \bar e)`. If :math:`\kappa`, :math:`f_0`,
:math:`D_0` and :math:`N_t` are functions of the scalars :math:`(\bar e, \|\chi\|^2, g, D, \varepsilon, \gamma)`
only, every claim is a statement over about ten real numbers, whatever :math:`d`: :func:`prove_scalar`
decides it with z3 (split by :math:`\operatorname{sign}(\bar e)` :math:`\times` dead zone, coverage
proved). That is the *scalar theorem* of a
:class:`ScalarForm`.

It is about the law only through the *structural step* (:func:`check_structure`): z3
proves, on the translated Function of the law at a given :math:`d` (its free-:math:`\gamma` twin, with the
agreement lemma of :mod:`proofs_checks._agree` that it is the law at its own :math:`\gamma_t` and
:math:`\gamma_t` is in the declared range), that for every input with :math:`g \ge 0`

.. math::

    \begin{aligned}
    &\bar e = y - \tilde\theta_0^T \chi, \quad f_0, D_0, \mathit{norm2} = \text{the form's scalar functions}, \\
    &\mathit{estimate\_next}[{:}d+3] = p + \kappa(\bar e, \|\chi\|^2, g, D, \varepsilon, \gamma)\, w
        \quad \text{(component by component)},
    \end{aligned}

every divisor nonzero. So the law's graph at that :math:`d` *is* the scalar form composed with
those inner products; the scalar theorem then gives the claim at that d. What is assumed,
not machine-checked: the bilinearity of the Euclidean inner product (the two identities
above), and, for a d whose structure was not checked, that the law's code builds the same
form there (the structure is checked at the dimensions :data:`DIMS`, 1 to 5, and at the
law's own :math:`d`; any other :math:`d` takes one call of :func:`check`, ``dims=``, about a second at
:math:`d = 20`).

A law of the form :class:`ScalarForm` ``bounds=False`` (:class:`~symadapt.baselines.FixedDeadZone`)
moves :math:`\tilde\theta_0` only, :math:`w = s \chi`, :math:`D` and :math:`\varepsilon` carried, with the dead
zone of its known bounds: its claims are for truths within those bounds (:math:`\varepsilon^* \le \varepsilon`,
:math:`D^* \le D` of the law).

When the scalar theorem is not proved, or the graph is not of the form, the claim is
decided per :math:`d` (:mod:`proofs_checks.lyapunov`, :func:`proofs_checks.structure.check_projection`)
at the law's :math:`d`: a counterexample there refutes "for every :math:`d`"; a proof there does not prove
it (NOT_CHECKABLE, with the reason).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from types import SimpleNamespace

from symadapt import EstimatorLaw, ValidationError, Variant

from . import _agree, _lawterms, _prover
from ._common import gain_range, z3_abs
from ._memo import Memo
from .evidence import Finding, Method, Verdict, found

#: the dimensions the structural step is checked at (besides the law's own d); a proved row
#: lists the d where it was checked (its d column), never "every d"
DIMS = (1, 2, 3, 4, 5, 8)


@dataclass(frozen=True)
class Projection:
    r"""(20) over the scalars: :math:`\kappa = \gamma \max(|\bar e| - D_0, 0)/\|w\|^2` (:data:`PROJECTION`).

    Attributes
    ----------
    claim : str
        The id of the per-:math:`d` claim it generalizes.
    """

    claim: str = "projection-20"


#: the scalar statement of (20)
PROJECTION = Projection()


def statement_of(statement):
    """``statement`` as a scalar statement object: :data:`PROJECTION` or a
    :class:`proofs_checks.lyapunov.Decrease`, given as itself or by its claim id.

    Raises
    ------
    symadapt.ValidationError
        Neither (naming ``statement``).
    """
    from . import lyapunov

    if isinstance(statement, (Projection, lyapunov.Decrease)):
        return statement
    if statement == PROJECTION.claim:
        return PROJECTION
    if statement in lyapunov.DECREASES:
        return lyapunov.DECREASES[statement]
    raise ValidationError("statement", f"PROJECTION, a lyapunov.Decrease or one of {sorted(KINDS)}", statement)


#: the claims with a dimension-free form, by the per-d claim they generalize
KINDS = ("projection-20", "lyapunov-27a", "lyapunov-27b", "lyapunov-28")


@dataclass(frozen=True)
class ScalarForm:
    r"""The scalar form of an update :math:`p_t = p + \kappa w` (see the module docstring).

    Attributes
    ----------
    name : str
        For the detail of a finding.
    bounds : bool
        True: :math:`w = [s \chi, g, 1]` moves :math:`[\tilde\theta_0, D, \varepsilon]` (the paper's law); False:
        :math:`w = s \chi` moves :math:`\tilde\theta_0`, :math:`D` and :math:`\varepsilon` are carried (a fixed dead
        zone).
    printed_dead_zone, printed_normalization : bool
        The printed forms of (15) and (22)-(24) (:class:`symadapt.Variant`).
    known : tuple of float or None
        :math:`(\varepsilon, D)` of a fixed dead zone (``bounds=False``); None:
        :math:`D_0 = \varepsilon_{t-1} + D_{t-1} g`.
    """

    name: str
    bounds: bool = True
    printed_dead_zone: bool = False
    printed_normalization: bool = False
    known: tuple[float, float] | None = None

    def D0(self, S):
        r""":math:`D_0(t)` (21): :math:`\varepsilon + D g`, of the estimate or of the known bounds.

        Parameters
        ----------
        S : namespace
            The scalars as z3 terms: ``e`` (:math:`\bar e`), ``X`` (:math:`\|\chi\|^2`), ``g``, ``D``, ``eps``,
            ``gamma`` (and ``n``, ``Ds``, ``es`` for the truth).

        Returns
        -------
        z3 term
        """
        if self.known is not None:
            return _prover.rational(self.known[0]) + _prover.rational(self.known[1]) * S.g
        return S.eps + S.D * S.g

    def f0(self, S):
        r""":math:`f_0` (15): :math:`|\bar e| - D_0` if :math:`|\bar e| \ge D_0`, else 0 (printed:
        :math:`D_0 - |\bar e|`).

        Parameters
        ----------
        S : namespace
            The scalars as z3 terms: ``e`` (:math:`\bar e`), ``X`` (:math:`\|\chi\|^2`), ``g``, ``D``, ``eps``,
            ``gamma`` (and ``n``, ``Ds``, ``es`` for the truth).

        Returns
        -------
        z3 term
        """
        import z3

        a, D0 = z3_abs(S.e), self.D0(S)
        return z3.If(a >= D0, D0 - a if self.printed_dead_zone else a - D0, 0)

    def N(self, S):
        r"""The normalization: :math:`1 + \|\chi\|^2 + g^2` (printed: :math:`+ g`; a fixed dead zone:
        :math:`1 + \|\chi\|^2`).

        Parameters
        ----------
        S : namespace
            The scalars as z3 terms: ``e`` (:math:`\bar e`), ``X`` (:math:`\|\chi\|^2`), ``g``, ``D``, ``eps``,
            ``gamma`` (and ``n``, ``Ds``, ``es`` for the truth).

        Returns
        -------
        z3 term
        """
        if not self.bounds:
            return 1 + S.X
        return 1 + S.X + (S.g if self.printed_normalization else S.g * S.g)

    def kappa(self, S):
        r"""The step :math:`\kappa = \gamma f_0 / N` along :math:`w`.

        Parameters
        ----------
        S : namespace
            The scalars as z3 terms: ``e`` (:math:`\bar e`), ``X`` (:math:`\|\chi\|^2`), ``g``, ``D``, ``eps``,
            ``gamma`` (and ``n``, ``Ds``, ``es`` for the truth).

        Returns
        -------
        z3 term
        """
        return S.gamma * self.f0(S) / self.N(S)

    def inner(self, S):
        r""":math:`\langle w, \delta \rangle` and :math:`\|w\|^2` in the scalars (the module docstring).

        Parameters
        ----------
        S : namespace
            The scalars as z3 terms: ``e`` (:math:`\bar e`), ``X`` (:math:`\|\chi\|^2`), ``g``, ``D``, ``eps``,
            ``gamma`` (and ``n``, ``Ds``, ``es`` for the truth).

        Returns
        -------
        tuple of z3 terms
        """
        s = _sign(S.e)
        if not self.bounds:
            return s * (S.e - S.n), s * s * S.X
        return s * (S.e - S.n) + S.g * (S.Ds - S.D) + (S.es - S.eps), s * s * S.X + S.g * S.g + 1

    def truth(self, S):
        r"""Hypotheses on the truth: :math:`D^*, \varepsilon^* \ge 0`, :math:`|n| \le \varepsilon^* + D^* g` (within the
        known bounds for a fixed dead zone).

        Parameters
        ----------
        S : namespace
            The scalars as z3 terms: ``e`` (:math:`\bar e`), ``X`` (:math:`\|\chi\|^2`), ``g``, ``D``, ``eps``,
            ``gamma`` (and ``n``, ``Ds``, ``es`` for the truth).

        Returns
        -------
        list of z3 terms
        """
        hyps = [S.Ds >= 0, S.es >= 0, S.n <= S.es + S.Ds * S.g, -S.n <= S.es + S.Ds * S.g]
        if self.known is not None:
            hyps += [S.es <= _prover.rational(self.known[0]), S.Ds <= _prover.rational(self.known[1])]
        return hyps


def _sign(x):
    import z3

    return z3.If(x > 0, 1, z3.If(x < 0, -1, 0))


def form_of(law: EstimatorLaw) -> ScalarForm | None:
    """The scalar form a law states: the paper's law by its :class:`symadapt.Variant`, a
    :class:`~symadapt.baselines.FixedDeadZone` by its known bounds; None for any other law.

    The form is what is *stated*; :func:`check_structure` checks that the law's graph is it.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.

    Returns
    -------
    ScalarForm or None
    """
    from symadapt.baselines import FixedDeadZone

    if isinstance(law, FixedDeadZone):
        return ScalarForm(f"fixed dead zone (eps = {law.eps_bound:g}, D = {law.D_bound:g})", bounds=False,
                          known=(law.eps_bound, law.D_bound))
    variant = getattr(law, "variant", None)
    if isinstance(variant, Variant):
        return ScalarForm(f"adaptive law ({variant.value})", printed_dead_zone=variant.printed_dead_zone,
                          printed_normalization=variant.printed_normalization)
    return None


def _scalars():
    import z3

    names = "e n X g D eps Ds es gamma"
    return SimpleNamespace(**dict(zip(names.split(), z3.Reals(names), strict=True)))


def _cases(form: ScalarForm, S):
    import z3

    act = z3_abs(S.e) >= form.D0(S)
    return [(S.e > 0, act), (S.e < 0, act), (S.e == 0,), (z3.Not(act),)]


_SCALAR = Memo()


def prove_scalar(statement, form: ScalarForm, gmin: float, gmax: float, *,
                 timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> _prover.Outcome:
    r"""The scalar theorem of ``statement`` for ``form``, :math:`\gamma \in [g_{\min}, g_{\max}]` (cached).

    (27a): :math:`dV \le -\gamma (2 - \gamma) f_0^2 / N` and :math:`N > 0`; (27b):
    :math:`dV \le -g_{\min} (2 - g_{\max}) f_0^2 / N`; (28): :math:`dV \le 0`, with
    :math:`dV = -2 \kappa \langle w, \delta \rangle + \kappa^2 \|w\|^2`, for every :math:`\bar e`, :math:`n`,
    :math:`\|\chi\|^2 \ge 0`, :math:`g \ge 0`, :math:`D`, :math:`\varepsilon` and admissible :math:`D^*`,
    :math:`\varepsilon^*`: the right-hand side is the :class:`~proofs_checks.lyapunov.Decrease`'s own. (20):
    :math:`\kappa = \gamma \max(|\bar e| - D_0, 0) / \|w\|^2` (the relaxed projection onto
    :math:`\{q : w^T q \ge s y\}`: :math:`w^T p = s (y - \bar e) + g D + \varepsilon`, so
    :math:`s y - w^T p = |\bar e| - D_0`), for :math:`D, \varepsilon \ge 0` (a form with ``bounds``).

    Parameters
    ----------
    statement : Projection, proofs_checks.lyapunov.Decrease or str
        :data:`PROJECTION` or a decrease (:data:`proofs_checks.lyapunov.DECREASES`), or its
        claim id (one of :data:`KINDS`).
    form : ScalarForm
    gmin, gmax : float
        The declared range of :math:`\gamma_t`.
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    _prover.Outcome
        Split by :math:`\operatorname{sign}(\bar e)` :math:`\times` dead zone, coverage proved.
    """
    import z3

    statement = statement_of(statement)
    key = (statement, form, gmin, gmax, timeout_ms)
    if key in _SCALAR:
        return _SCALAR[key]
    S = _scalars()
    R = _prover.rational
    hyps = [S.X >= 0, S.g >= 0, S.gamma >= R(gmin), S.gamma <= R(gmax)]
    K, f0, N = form.kappa(S), form.f0(S), form.N(S)
    wd, w2 = form.inner(S)
    if statement is PROJECTION:
        if not form.bounds:
            raise ValidationError("statement", "a claim of a form that moves [theta0, D, eps]", statement.claim)
        viol = z3_abs(S.e) - form.D0(S)
        claim = K == S.gamma * z3.If(viol > 0, viol, 0) / w2
        hyps += [S.D >= 0, S.eps >= 0]
    else:
        dV = -2 * K * wd + K * K * w2
        claim = z3.And(dV <= statement.rhs(S.gamma, f0, N, R(gmin) * (2 - R(gmax))), N > 0)
        hyps += form.truth(S)
    out = _prover.prove(hyps, claim, cases=_cases(form, S), timeout_ms=timeout_ms,
                     variables=[S.e, S.n, S.X, S.g, S.D, S.eps, S.Ds, S.es, S.gamma])
    _SCALAR[key] = out
    return out


_STRUCTURE = Memo()


def check_structure(law: EstimatorLaw, form: ScalarForm, *,
                    timeout_ms: int = _prover.QUERY_TIMEOUT_MS) -> _prover.Outcome:
    r"""The structural step: the law's graph at its :math:`d` is ``form`` composed with the inner products.

    On the law's free-:math:`\gamma` twin (:func:`proofs_checks._lawterms.law_terms`,
    :math:`y = \bar e + \chi^T \tilde\theta_0` with :math:`\bar e` a variable), z3 proves for every input with
    :math:`g \ge 0`: the law's ``ebar`` is :math:`y - \tilde\theta_0^T \chi`; its ``f0``, ``D0``, ``norm2`` are
    the form's functions of :math:`(\bar e, \|\chi\|^2, g, D, \varepsilon)`; every entry of
    ``estimate_next[:d + 3]`` is :math:`p + \kappa w` with the form's :math:`\kappa` and
    :math:`w = [s \chi, g, 1]` (or :math:`[s \chi, 0, 0]`); no divisor vanishes. Split by
    :math:`\operatorname{sign}(\bar e)` :math:`\times` dead zone, coverage proved. Cached by the law's graph.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law whose gain policy can be replaced by a free :math:`\gamma_t`.
    form : ScalarForm
        The form it states (:func:`form_of`).
    timeout_ms : int
        z3 per-query timeout.

    Returns
    -------
    _prover.Outcome
        "unsat": the structure holds; "sat": a model of the law's inputs where it does not.

    Raises
    ------
    symadapt.ValidationError
        The law does not take :math:`\gamma_t` once from ``law.gain`` (naming ``law``).
    """
    import z3

    key = (law.casadi_function().serialize(), form, timeout_ms)
    if key in _STRUCTURE:
        return _STRUCTURE[key]
    T = _lawterms.law_terms(law, free_gamma=True, ebar_variable=True)
    d, o = law.d, T.out
    e = T.inputs[len(T.est) + len(T.chi) + 1]
    S = SimpleNamespace(e=e, X=sum(c * c for c in T.chi), g=T.g, D=T.est[d + 1], eps=T.est[d + 2], gamma=T.gamma_in)
    s, K = _sign(e), form.kappa(S)
    w = [s * c for c in T.chi] + ([T.g, z3.RealVal(1)] if form.bounds else [z3.RealVal(0)] * 2)
    same = [o["ebar"] == e, o["f0"] == form.f0(S), o["D0"] == form.D0(S), o["norm2"] == form.N(S)]
    same += [q == p + K * wi for q, p, wi in zip(T.p_next, T.p, w, strict=True)]
    out = _prover.prove([T.g >= 0] + T.side, z3.And(*same, T.defined()), cases=_cases(form, S), timeout_ms=timeout_ms,
                     variables=T.inputs)
    _STRUCTURE[key] = out
    return out


def at_dimension(law: EstimatorLaw, d: int) -> EstimatorLaw | None:
    """The same law (class, attributes, gain) with another :math:`d`, or None if it cannot be built.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
    d : int

    Returns
    -------
    symadapt.EstimatorLaw or None
        :meth:`~symadapt.EstimatorLaw.copy_with` ``(d=d)`` (a shallow copy without its
        cached Functions); None when its Function cannot be built at that d (a law with
        :math:`d`-sized attributes).
    """
    if d == law.d:
        return law
    twin = law.copy_with(d=d)
    try:
        twin.casadi_function()
    except Exception:  # noqa: BLE001 (any failure: that d is not checked, and the detail says so)
        return None
    return twin


def _per_d(statement, law: EstimatorLaw, timeout_ms: int) -> Finding:
    """The per-:math:`d` claim ``statement`` generalizes, at the law's :math:`d`."""
    from . import lyapunov, structure

    if statement is PROJECTION:
        return structure.check_projection(law, timeout_ms=timeout_ms)
    return lyapunov.check(statement, law, timeout_ms=timeout_ms)


def _decided_per_d(t0, statement, law: EstimatorLaw, why: str, timeout_ms: int) -> Finding:
    """``statement`` at the law's :math:`d`: a refutation refutes every :math:`d`; anything else leaves it
    unproved."""
    f = _per_d(statement, law, timeout_ms)
    if f.verdict is Verdict.REFUTED:
        return found(t0, f.method, Verdict.REFUTED, margin=f.margin, counterexample=f.counterexample,
                     detail=f"{why}; refuted at d = {law.d}: {f.detail}")
    return found(t0, Method.DIMFREE, Verdict.NOT_CHECKABLE,
                 detail=f"{why}; at d = {law.d} alone: {f.verdict.value} (not a proof for every d)")


def dims_label(dims) -> str:
    """The :math:`d` column of a proved dimension-free row: the :math:`d` where the graph was checked
    ("1-5,8")."""
    ds, out, i = sorted(set(dims)), [], 0
    while i < len(ds):
        j = i
        while j + 1 < len(ds) and ds[j + 1] == ds[j] + 1:
            j += 1
        out.append(str(ds[i]) if j - i < 2 else f"{ds[i]}-{ds[j]}")
        if j - i == 1:
            out.append(str(ds[j]))
        i = j + 1
    return ",".join(out)


def check_dims(statement, law: EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS,
               dims=DIMS) -> tuple[Finding, tuple[int, ...]]:
    """:func:`~proofs_checks.dimfree.check` and the :math:`d` at which the law's graph was checked (empty unless
    PROVED)."""
    found_ = check(statement, law, timeout_ms=timeout_ms, dims=dims, _checked=(out := []))
    return found_, tuple(out) if found_.verdict is Verdict.PROVED else ()


def check(statement, law: EstimatorLaw, *, timeout_ms: int = _prover.QUERY_TIMEOUT_MS, dims=DIMS,
          _checked: list | None = None) -> Finding:
    """Prove ``statement`` at every :math:`d` where the law's graph is checked: the scalar theorem (every
    :math:`d`), the agreement lemma and the structure (at ``dims`` and the law's own :math:`d`).

    Parameters
    ----------
    statement : Projection, proofs_checks.lyapunov.Decrease or str
        The scalar statement (:func:`statement_of`): the per-:math:`d` claim generalized.
    law : symadapt.EstimatorLaw
        A law with a gain policy and a scalar form (:func:`form_of`).
    timeout_ms : int
        z3 per-query timeout.
    dims : iterable of int
        The dimensions the structure is checked at, besides the law's own :math:`d`.

    Returns
    -------
    Finding
        PROVED (method ``Method.DIMFREE``) when the scalar theorem, the agreement lemma and
        the structure at every :math:`d` of ``dims`` and the law's :math:`d` are proved (the claim then holds
        at those :math:`d`; at a :math:`d` whose graph was not checked it is assumed, not proved: a law's code
        could differ there); REFUTED by a counterexample of the per-:math:`d` claim; NOT_CHECKABLE (no scalar form, or
        not of it) or INCONCLUSIVE otherwise.

    Raises
    ------
    symadapt.ValidationError
        A law without a gain policy (naming ``law``).
    """
    statement = statement_of(statement)
    t0 = time.perf_counter()
    gmin, gmax = gain_range(law)
    form = form_of(law)
    if form is None:
        return found(t0, Method.DIMFREE, Verdict.NOT_CHECKABLE,
                     detail=f"no scalar form stated for {type(law).__name__} (the paper's law, FixedDeadZone)")
    if statement is PROJECTION and not form.bounds:
        return found(t0, Method.DIMFREE, Verdict.NOT_CHECKABLE, detail=f"{form.name}: (20) is about [theta0, D, eps]")
    if getattr(statement, "uses_range", False) and not gmin * (2 - gmax) > 0:
        return _decided_per_d(t0, statement, law, f"gamma_min(2-gamma_max) = {gmin * (2 - gmax):g} <= 0", timeout_ms)
    scalar = prove_scalar(statement, form, gmin, gmax, timeout_ms=timeout_ms)
    if scalar.status != "unsat":
        return _decided_per_d(t0, statement, law, f"scalar theorem of the {form.name}: z3 {scalar.status}", timeout_ms)
    checked, skipped = [], []
    for k in sorted({law.d, *dims}):
        lk = at_dimension(law, k)
        if lk is None:
            skipped.append(k)
            continue
        cut = _agree.gamma_cut(lk, timeout_ms=timeout_ms)
        if cut is None or not cut.holds:
            return _decided_per_d(t0, statement, lk, f"agreement lemma at d = {k}: {cut.detail if cut else 'no gain'}",
                                  timeout_ms)
        try:
            st = check_structure(lk, form, timeout_ms=timeout_ms)
        except ValidationError as exc:
            return _decided_per_d(t0, statement, lk, f"structure not checkable: {exc}", timeout_ms)
        if st.status != "unsat":
            return _decided_per_d(t0, statement, lk, f"the graph at d = {k} is not the {form.name}'s form "
                                  f"p + kappa w (z3 {st.status})", timeout_ms)
        checked.append(k)
    if _checked is not None:
        _checked.extend(checked)
    what = "within the known bounds (eps* <= eps, D* <= D), V on theta0; " if not form.bounds else ""
    skip = f"; not buildable at d = {', '.join(map(str, skipped))}" if skipped else ""
    return found(t0, Method.DIMFREE, Verdict.PROVED,
                 detail=f"proved at d = {dims_label(checked)}: scalar theorem of the {form.name} for every d "
                 f"({what}9 scalars, 4-case split, coverage proved) and the graph p + kappa(ebar, ||chi||^2, g, D, "
                 f"eps, gamma) w at d = {', '.join(map(str, checked))} (z3 on its Function) + agreement lemma; "
                 f"other d: not checked{skip}")


__all__ = ["DIMS", "KINDS", "PROJECTION", "Projection", "ScalarForm", "at_dimension", "check", "check_dims",
           "check_structure", "dims_label",
           "form_of", "prove_scalar", "statement_of"]
