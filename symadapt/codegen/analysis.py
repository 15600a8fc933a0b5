"""The input domain of the generated C and its Frama-C EVA harness (``make analyze``).

:data:`DOMAIN` is the box of inputs over which ``make analyze`` runs Frama-C's EVA
(abstract interpretation, sound for every input in the box) on the generated step: the
generated header documents it, and :func:`harness_body` writes the harness ``analysis.c``
from the same numbers, so the two cannot disagree. :data:`EVA_OPTIONS` are the analysis
options the generated ``analyze.sh`` passes (docs/checks.md, "Runtime-error-free C").
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from .options import Precision, What


@dataclass(frozen=True)
class Range:
    """One input of the domain: ``lo <= value <= hi``, or ``lo <= |value| <= hi`` when ``both_signs``.

    Attributes
    ----------
    lo, hi : float
        The bounds (finite, ``lo <= hi``).
    both_signs : bool
        The value is in [lo, hi] or in [-hi, -lo] (for b: never 0).
    """

    lo: float
    hi: float
    both_signs: bool = False

    def text(self, name: str) -> str:
        """The range as the header states it, e.g. ``D in [0, 1000]``, ``|b| in [0.001, 1000] (either sign)``."""
        box = f"[{self.lo:g}, {self.hi:g}]"
        return f"|{name}| in {box} (either sign)" if self.both_signs else f"{name} in {box}"


#: The analysed inputs (the state fields, the step's arguments; x and u are the controller's
#: past outputs and last control, ystar_next its reference; chi the update law's regressor).
DOMAIN: dict[str, Range] = {
    "theta": Range(-1e3, 1e3),
    "b": Range(1e-3, 1e3, both_signs=True),
    "D": Range(0.0, 1e3),
    "eps": Range(0.0, 1e3),
    "g": Range(0.0, 1e3),
    "chi": Range(-1e6, 1e6),
    "y": Range(-1e6, 1e6),
    "x": Range(-1e6, 1e6),
    "u": Range(-1e6, 1e6),
    "ystar_next": Range(-1e6, 1e6),
}

#: The float controller's outputs x, y: EVA bounds a basis term such as x^3 / (1 + x^2) by
#: x^3 (it does not relate the numerator and the denominator), and the update then squares
#: and multiplies that bound; over |y| <= 1e6 the bounds pass FLT_MAX (the values do not), so
#: the float controller is analysed, and its header documents, |x|, |y| <= 300.
FLOAT_CONTROLLER: dict[str, Range] = {"x": Range(-300.0, 300.0), "y": Range(-300.0, 300.0)}
#: why, as the float controller's header states it
FLOAT_WHY = ("x_i, y narrower than the double build's [-1e6, 1e6]: EVA bounds a basis term such as x^3 / (1 + x^2) "
             "by x^3, and over the wider range the float step's bounds (not its values) pass FLT_MAX "
             "(docs/codegen.md)")


def _phi_bound(basis, xmax: float) -> float | None:
    r"""A bound on :math:`|\phi_i(x)|` over :math:`|x_j| \le` ``xmax``, else None: in closed form for
    the Section 5 basis (:math:`|x^3 / (1 + x^2)| \le |x|`) and the linear one (:math:`\phi(x) = x`),
    recognized by their graph (the serialized Function), not their name; for any other basis by
    interval arithmetic on its graph (:func:`symadapt.codegen.intervals.sup_abs`: sound, not tight;
    None where it finds no finite bound, e.g. :math:`e^x` over :math:`|x| \le 10^6`)."""
    from ..basis import Basis
    from .intervals import sup_abs

    text = basis.function.serialize()
    refs = [Basis.paper()] + ([Basis.linear(basis.N)] if basis.N >= 1 else [])
    if any(text == ref.function.serialize() for ref in refs):
        return float(xmax)
    return sup_abs(basis.function, xmax)


def control_bound(law, basis, domain: dict[str, Range], largest: float = sys.float_info.max) -> float | None:
    r"""A bound :math:`U` on :math:`|u_t|` of the paper's controller over ``domain``, whatever :math:`u_{t-1}`; None
    where unknown.

    :math:`u_t = (y^*_{t+1} - \theta_t^T \phi(x_t)) / b_t` (11), written with the divisor :math:`\pm\max(|b_t|, F)`,
    :math:`F` = the policy's floor of :math:`b_{t-1}` (:meth:`~symadapt.GainPolicy.accepted_floor`), so
    :math:`|u_t| \le (Y^* + d \Theta \Phi) / F_\mathrm{min}` with :math:`F_\mathrm{min}` the floor at the smallest
    :math:`|b|` of the domain,
    :math:`\Phi = \sup |\phi_i|` over the x box (:func:`_phi_bound`) and :math:`\Theta` a bound on :math:`|\theta_t|`:
    with
    :math:`\gamma < 2`, :math:`0 \le f_0 \le |\bar e|` (:math:`D_0 \ge 0` on the domain) and :math:`N_t \ge 1 +
    \|\chi\|^2`, each term of
    :math:`|\theta_{t,i} - \theta_i| = \gamma f_0 |\phi_i| / N_t` is at most (:math:`2a/(1 + a^2) \le 1`)

    .. math::

        |\Delta \theta_i| \le |y| + (d + 1) \max|\theta| + \max|b|,

    independent of :math:`u_{t-1}` (the :math:`u_{t-1}^2` of :math:`N_t` absorbs the :math:`b u_{t-1}` of :math:`\bar
    e`). The bound
    holds for ``AdaptiveLaw`` itself (either variant; not a subclass, which may change the
    update) with a policy that has a floor; it is raised by 1 % and rounded up to two digits
    (the rounding of the computed :math:`u_t` is far below that).
    """
    import casadi as cs

    from ..law.adaptive import AdaptiveLaw

    if type(law) is not AdaptiveLaw or basis is None:
        return None
    phi = _phi_bound(basis, max(abs(domain["x"].lo), abs(domain["x"].hi)))
    b = cs.SX.sym("b")
    floor = law.gain.accepted_floor(b)
    if phi is None or floor is None:
        return None
    f_min = float(cs.Function("floor", [b], [floor])(domain["b"].lo))
    if not f_min > 0:
        return None
    d = law.d
    top = max(abs(domain["theta"].lo), abs(domain["theta"].hi))
    theta = top + domain["y"].hi + (d + 1) * top + domain["b"].hi
    bound = (max(abs(domain["ystar_next"].lo), domain["ystar_next"].hi) + d * theta * phi) / f_min * 1.01
    if not bound < largest / 10:  # beyond the precision's range: no bound its arithmetic can use
        return None
    digits = 10.0 ** (int(f"{bound:e}".split("e")[1]) - 1)
    return float(-(-bound // digits) * digits)


def domain_of(what: What, precision: Precision, *, law=None, basis=None, limits=None) -> dict[str, Range]:
    """The analysed domain of a build: :data:`DOMAIN`, with :data:`FLOAT_CONTROLLER` for the float controller,
    and for the controller :math:`u_{t-1}` in the range :math:`u_t` can take (:func:`u_range`)."""
    dom = dict(DOMAIN, **FLOAT_CONTROLLER) if what is What.CONTROLLER and precision is Precision.FLOAT else dict(DOMAIN)
    if what is What.CONTROLLER:
        dom["u"] = u_range(dom, law=law, basis=basis, limits=limits, largest=_largest(precision))[0]
    return dom


def _largest(precision: Precision) -> float:
    """The largest finite value of ``precision``."""
    return 3.4028234663852886e38 if precision is Precision.FLOAT else sys.float_info.max


def u_range(domain: dict[str, Range], *, law=None, basis=None, limits=None,
            largest: float = sys.float_info.max) -> tuple[Range, str]:
    """The range of :math:`u_{t-1}` and why: the actuator limits [lo, hi] when both are finite (:math:`u_t` is
    clipped to them), else :math:`[-U, U]` with :math:`U` = :func:`control_bound` (the domain is then closed under
    one step for u), else the assumed :math:`[-10^6, 10^6]` (not closed: no bound known for this law or basis)."""
    if limits is not None and abs(limits.lo) < float("inf") and abs(limits.hi) < float("inf"):
        return Range(float(limits.lo), float(limits.hi)), "the actuator limits: u_t is clipped to them"
    U = None if law is None else control_bound(law, basis, domain, largest)
    if U is not None:
        return Range(-U, U), ("every u_t the control (11) can give from this domain, so u_(t-1) stays in it "
                              "(closed under one step; bound in docs/checks.md)")
    return DOMAIN["u"], "assumed: no bound on u_t is known for this law or basis (not closed under a step)"


#: Frama-C options of ``analyze.sh``: EVA with its precision level 4 (loop unrolling and
#: state splitting), and the equality domain, which keeps the relation between a comparison
#: and the value it selects (CasADi writes ``if_else(c, x, y)`` as ``(c?x:0) + (!c?y:0)``).
#: Non-finite floating-point values are alarms (Frama-C's default ``-warn-special-float
#: non-finite``), as are signed overflow, invalid memory accesses and uninitialized reads.
EVA_OPTIONS = ("-eva", "-eva-precision", "4", "-eva-domains", "equality", "-warn-special-float", "non-finite",
               "-eva-no-show-progress")


#: What ``make analyze`` reports for the paper's law (generated README).
RESULT = {
    What.UPDATE: "For this update law (the paper's, with its default policy) EVA reports no alarm, double and "
                 "float: the policy's quotient gamma0 = -b/c divides by c with its magnitude raised to "
                 "q |b| (SingularityAvoidingGain.select), so it stays bounded (docs/checks.md).",
    What.CONTROLLER: "For the controller it reports no alarm either, double and float (the float build over "
                     "|x_i|, |y| <= 300): the control's division u_t = (...)/b_t (11) is written "
                     "+-max(|b_t|, F) with the policy's floor F = fl(rho_test |b_(t-1)|) <= |b_t| "
                     "(GainPolicy.accepted_floor; docs/checks.md).",
}
RESULT_OTHER = "For a law other than the paper's, the result depends on the law: run it."


def inputs(what: What) -> tuple[str, ...]:
    """The names of :data:`DOMAIN` a build of ``what`` reads."""
    common = ("theta", "b", "D", "eps", "g", "y")
    return common + (("x", "u", "ystar_next") if what is What.CONTROLLER else ("chi",))


#: what the header says of the estimate's part of the domain (theta, b, D, eps)
ESTIMATE_WHY = ("theta_i, b, D, eps: one step from this box can leave it (theta_t moves by up to |y| + (d + 1) "
                "max|theta| + max|b|, and the policy alone can drive |b_t| below any level: gain-no-uniform); "
                "along every closed-loop run of a plant whose true [theta, b, D, eps] satisfies (14), V_t <= V_0 "
                "(traj-28), so the estimate stays within sqrt(V_0) of the truth and in this box when that ball "
                "is (then |b_t| >= |b*| - sqrt(V_0)): symadapt.codegen.analysis.estimate_stays_in")


def estimate_stays_in(truth, initial, domain: dict[str, Range] | None = None) -> tuple[bool, str]:
    """Whether every closed-loop estimate from ``initial`` stays in the domain's estimate box.

    Along a run of a plant whose true vector p* = [theta*, b*, D*, eps*] satisfies (14) at every
    step (``compat-14``), V_t = ||p* - p_t||^2 <= V_0 at every t in exact arithmetic
    (``traj-28``: ``lyapunov-28`` at each step), so every p_t is in the ball of radius
    sqrt(V_0) about p*, and D_t, eps_t are non-decreasing (``lemma-a-step``: from D_0, eps_0 up to
    D* + sqrt(V_0), eps* + sqrt(V_0), Lemma a)). When those lie in the box of theta_i, D, eps and the b-interval
    [b* - sqrt(V_0), b* + sqrt(V_0)] lies in one sign's part of the b range (away from 0 by the
    domain's lower bound), every estimate of the run is in the analysed domain. The bound is
    about the estimate; the run's y, x and u have their own ranges.

    Parameters
    ----------
    truth : array_like
        p* (length d + 3): ``plant.true_extended(eps, D)``.
    initial : array_like
        The initial estimate p_0 (its first d + 3 entries are used).
    domain : dict, optional
        The domain (default :data:`DOMAIN`).

    Returns
    -------
    stays : bool
        True when the ball is in the box (a run's estimates stay in the domain).
    why : str
        sqrt(V_0) and the first field whose ball interval leaves the box, or the b interval.

    Raises
    ------
    symadapt.ShapeError
        ``initial`` shorter than ``truth``.
    symadapt.NonFiniteError
        A value that is not finite.

    Examples
    --------
    >>> estimate_stays_in([-0.5, 4.0, 1.0, 0.5], [-0.4, 3.5, 0.8, 0.4])[0]
    True
    >>> estimate_stays_in([-0.5, 4.0, 1.0, 0.5], [1.5, 0.5, 0.0, 0.0])  # the paper's start: b may cross 0
    (False, 'sqrt(V_0) = 4.183: b in [-0.1833, 8.183] reaches |b| < 0.001')
    """
    import numpy as np

    from .. import _validate as v
    from ..errors import ShapeError

    p = v.finite_array("truth", truth, shape=(None,))
    q = v.finite_array("initial", initial, shape=(None,))
    n = p.shape[0]
    if n < 4 or q.shape[0] < n:
        raise ShapeError("initial", f"an estimate of length >= {n} (the truth's [theta, b, D, eps])",
                         f"length {q.shape[0]}")
    dom = DOMAIN if domain is None else domain
    r = float(np.sqrt(np.sum((p - q[:n]) ** 2)))
    head = f"sqrt(V_0) = {r:.4g}"
    d = n - 3
    for i, (name, field) in enumerate([(f"theta_{k + 1}", "theta") for k in range(d)] + [("D", "D"), ("eps", "eps")]):
        k = i if i < d else i + 1
        # D_t, eps_t are non-decreasing (lemma-a-step): from D_0, eps_0 up to D* + sqrt(V_0), eps* + sqrt(V_0)
        lo, hi = (p[k] - r if i < d else q[k]), p[k] + r
        if lo < dom[field].lo or hi > dom[field].hi:
            return False, f"{head}: {name} in [{lo:.4g}, {hi:.4g}] leaves {dom[field].text(field)}"
    b, rb = p[d], dom["b"]
    lo, hi = b - r, b + r
    if min(abs(lo), abs(hi)) < rb.lo or lo <= 0 <= hi:
        return False, f"{head}: b in [{lo:.4g}, {hi:.4g}] reaches |b| < {rb.lo:g}"
    if max(abs(lo), abs(hi)) > rb.hi:
        return False, f"{head}: b in [{lo:.4g}, {hi:.4g}] leaves {rb.text('b')}"
    return True, f"{head}: the ball about the truth is in the box, |b_t| >= {min(abs(lo), abs(hi)):.4g}"


def domain_lines(what: What, precision: Precision, *, law=None, basis=None, limits=None,
                 example=None) -> list[str]:
    """The domain of a build as comment lines for the generated header (without comment markers).

    ``example``: the plant, initial estimate and (eps, D) the controller example runs, for the
    line that says whether its estimates stay in the domain (:func:`estimate_stays_in`)."""
    names = {"theta": "theta_i", "chi": "chi_i", "x": "x_i"}
    dom = domain_of(what, precision, law=law, basis=basis, limits=limits)
    lines = [dom[n].text(names.get(n, n)) for n in inputs(what)]
    if what is What.CONTROLLER:
        why = u_range(dom, law=law, basis=basis, limits=limits, largest=_largest(precision))[1]
        lines[inputs(what).index("u")] += f": {why}"
    if what is What.CONTROLLER and precision is Precision.FLOAT:
        lines.append(FLOAT_WHY)
    lines.append(ESTIMATE_WHY)
    if example is not None:
        eps, D = example["bounds"]
        stays, why = estimate_stays_in(example["plant"].true_extended(eps, D), example["initial"], dom)
        lines.append(f"the example's run: its estimates {'stay' if stays else 'may leave'} in the box ({why})")
    return lines


def _literal(x: float, precision: Precision) -> str:
    text = repr(float(x))
    return text + "f" if precision is Precision.FLOAT else text


def _draw(name: str, precision: Precision, domain: dict[str, Range]) -> str:
    """A C expression for a value of input ``name`` (a Frama-C interval, or one of two)."""
    fn = "Frama_C_float_interval" if precision is Precision.FLOAT else "Frama_C_double_interval"
    r = domain[name]
    lo, hi = _literal(r.lo, precision), _literal(r.hi, precision)
    if r.both_signs:
        return f"(Frama_C_nondet(0, 1) ? {fn}({lo}, {hi}) : {fn}(-{hi}, -{lo}))"
    return f"{fn}({lo}, {hi})"


def harness_body(prefix: str, what: What, precision: Precision, n_extra: int, extra_init: list[float],
                 domain: dict[str, Range] | None = None, *, law=None, basis=None, limits=None) -> str:
    """The statements of the harness' ``main`` that fill ``prev`` (and ``chi``) from the domain.

    Parameters
    ----------
    prefix : str
        The C prefix.
    what : What
        The update law or the controller.
    precision : Precision
        The literal and interval types.
    n_extra : int
        The law's extra state entries.
    extra_init : list of float
        Their values (the law's initial state: a point, not a range).
    domain : dict, optional
        Ranges replacing those of :func:`domain_of` (a test widens one to see the analysis fail).
    law, basis, limits : optional
        The controller's law, basis and actuator limits (the range of :math:`u_{t-1}`, :func:`u_range`).

    Returns
    -------
    str
        C statements, indented by four spaces, each line ending with a newline.
    """
    dom = dict(domain_of(what, precision, law=law, basis=basis, limits=limits), **(domain or {}))
    P = prefix.upper()
    lines = [f"for (i = 0; i < {P}_D; ++i) {{", f"    prev.theta[i] = {_draw('theta', precision, dom)};", "}",
             f"prev.b = {_draw('b', precision, dom)};", f"prev.D = {_draw('D', precision, dom)};",
             f"prev.eps = {_draw('eps', precision, dom)};"]
    lines += [f"prev.extra[{i}] = {_literal(v, precision)};" for i, v in enumerate(extra_init[:n_extra])]
    if what is What.CONTROLLER:
        lines += [f"for (i = 0; i < {P}_N; ++i) {{", f"    prev.x[i] = {_draw('x', precision, dom)};", "}",
                  f"prev.u = {_draw('u', precision, dom)};"]
    else:
        lines += [f"for (i = 0; i < {P}_NCHI; ++i) {{", f"    chi[i] = {_draw('chi', precision, dom)};", "}"]
    lines += [f"{name} = {_draw(name, precision, dom)};" for name in ("g", "y") + (
        ("ystar_next",) if what is What.CONTROLLER else ())]
    return "".join(f"    {line}\n" for line in lines)
