r"""z3 terms of a law's step (for the paper's law (15)-(24)), translated from its CasADi graph.

:func:`law_terms` translates ``law.casadi_function()`` (the Function the simulator,
the batch path and the generated C use) into z3 terms over fresh real variables, together
with the true extended vector :math:`[\theta^*, b^*, D^*, \varepsilon^*]` (19) and the admissibility
hypotheses of (3), (6), (7): :math:`g \ge 0`, :math:`D^* \ge 0`, :math:`\varepsilon^* \ge 0` and
:math:`|y - \chi^T \tilde\theta_0^*| \le \varepsilon^* + D^* g`.

The claims about the law are proved on its own Function, gain policy subgraph included.
With ``free_gamma=True`` the policy's subgraph is replaced by a free variable :math:`\gamma` (the
rest of the graph is the law's own code, built by ``law.expressions``); this is used where
:math:`\gamma` is itself quantified over, as in the exact condition of
``lyapunov.check_exact_condition`` ("for every :math:`\gamma \in (0, 2)`"), and, through the
agreement lemma of :mod:`proofs_checks._agree`, to prove the per-step claims faster.
:func:`casadi_eval` re-evaluates the same Function in double precision. The prover these
terms go to is :mod:`proofs_checks._prover`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as cs
import numpy as np

from symadapt import EstimatorLaw, GainPolicy, ValidationError
from symadapt.law import with_gain
from symadapt.law.protocol import EXPRESSION_KEYS
from symadapt.symbolic import to_z3

from ._common import gain_of


class _FreeGain(GainPolicy):
    """A gain whose expression is a free symbol (only for proofs), declaring the range of the
    policy it stands in for; it records the arguments the law passes to it and has no guard."""

    def __init__(self, symbol: cs.SX, like: GainPolicy):
        self._symbol = symbol
        self.gamma_min, self.gamma_max, self.nominal = like.gamma_min, like.gamma_max, like.nominal
        self.seen: list[tuple[cs.SX, cs.SX]] = []

    def select(self, b_prev, c, b_next):
        self.seen.append((cs.SX(b_prev), cs.SX(c)))
        return self._symbol

    def expression(self, b_prev, c):
        return self.select(b_prev, c, None)


def free_gamma_law(law: EstimatorLaw) -> tuple[EstimatorLaw, cs.SX]:
    r"""The law itself (its own class and expressions) with :math:`\gamma_t` a free symbol.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        A law with a gain policy (25).

    Returns
    -------
    twin : symadapt.EstimatorLaw
        :func:`symadapt.law.with_gain` of ``law`` with the free gain.
    symbol : casadi.SX
        The free :math:`\gamma_t`.

    Raises
    ------
    symadapt.ValidationError
        Naming ``law`` when it has no gain policy.
    """
    sym = cs.SX.sym("gamma_free")
    try:
        twin = with_gain(law, _FreeGain(sym, gain_of(law)))
    except AttributeError as exc:  # a read-only gain attribute
        raise ValidationError("law", "a law whose gain policy can be replaced (attribute 'gain')",
                              f"{type(law).__name__}: {exc}") from None
    return twin, sym


def law_function(law: EstimatorLaw, *, free_gamma: bool) -> cs.Function:
    r"""The law's Function (estimate, chi, g, y) -> :data:`EXPRESSION_KEYS`.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law.
    free_gamma : bool
        Replace the gain policy's subgraph by an extra input ``gamma_in``.

    Returns
    -------
    casadi.Function
        With ``free_gamma`` also the outputs ``policy_b`` and ``policy_c``: the :math:`b_{t-1}`
        and :math:`c_t` the law passed to its policy.

    Raises
    ------
    symadapt.ValidationError
        ``free_gamma`` for a law without a gain policy, or whose expressions do not take
        :math:`\gamma_t` from ``law.gain`` exactly once and report it as ``gamma``.
    """
    if not free_gamma:
        return law.casadi_function()
    twin, sym = free_gamma_law(law)
    s = twin.symbols
    out = twin.expressions(**s)
    seen = twin.gain.seen
    # the law must take gamma_t from its policy, once, and report it: otherwise the free
    # symbol would not stand for the law's gamma_t (a law reading another policy object)
    if len(seen) != 1 or not cs.is_equal(cs.SX(out["gamma"]), sym, 2) or not cs.depends_on(
            cs.SX(out["estimate_next"]), sym):
        raise ValidationError("law", "a law whose expressions take gamma_t once from law.gain (gamma_expression) "
                              "and report it as the gamma output", f"{type(law).__name__} (gain called "
                              f"{len(seen)} times)")
    b_seen, c_seen = seen[0]
    return cs.Function(
        "law_update_free_gamma",
        [s["estimate"], s["chi"], s["g"], s["y"], sym],
        [out[k] for k in EXPRESSION_KEYS] + [b_seen, c_seen],
        ["estimate", "chi", "g", "y", "gamma_in"],
        list(EXPRESSION_KEYS) + ["policy_b", "policy_c"],
    )


@dataclass
class LawTerms:
    r"""The z3 terms of one step of a law (see :func:`law_terms`).

    Attributes
    ----------
    d : int
        Number of basis functions.
    est : list
        The state at :math:`t - 1`: :math:`[\theta, b, D, \varepsilon]` (19), then the law's extra entries.
    chi : list
        :math:`\chi_{t-1}` (18).
    g, y
        :math:`g_t` and :math:`y_t` (:math:`y_t` an expression of ``ebar_var`` with ``ebar_variable``).
    gamma_in
        The free :math:`\gamma_t`, or None.
    true : list
        The true extended vector :math:`[\theta^*, b^*, D^*, \varepsilon^*]` (19).
    out : dict
        The translated outputs (:data:`EXPRESSION_KEYS`; vectors as lists).
    divisors, side : list
        Every divisor of the graph, and the side conditions of the translation.
    inputs : list
        The free variables of the step (state, regressor, g, y or ebar_var, gamma).
    """

    d: int
    est: list
    chi: list
    g: Any
    y: Any
    gamma_in: Any | None
    true: list
    out: dict
    divisors: list
    side: list
    inputs: list

    @property
    def p(self) -> list:
        r"""The extended estimate :math:`[\theta, b, D, \varepsilon]` (19) at :math:`t - 1` (the first :math:`d + 3`
        entries)."""
        return self.est[: self.d + 3]

    @property
    def p_next(self) -> list:
        """The extended estimate (19) at :math:`t`."""
        return self.out["estimate_next"][: self.d + 3]

    @property
    def theta0_true(self):
        r""":math:`[\theta^*, b^*]` (13)."""
        return self.true[: self.d + 1]

    @property
    def Dstar(self):
        """:math:`D^*` of (7)."""
        return self.true[self.d + 1]

    @property
    def epsstar(self):
        r""":math:`\varepsilon^*` of (6)."""
        return self.true[self.d + 2]

    def noise(self):
        r"""The disturbance the true vector implies.

        Returns
        -------
        z3 term
            :math:`y_t - \chi^T \tilde\theta_0^* = v_t + \Delta_t` (3).
        """
        return self.y - sum(c * t for c, t in zip(self.chi, self.theta0_true, strict=True))

    def admissible(self):
        r"""The hypotheses of an admissible truth: (3), (6), (7), the true vector explains
        :math:`y_t` within :math:`\varepsilon^* + D^* g_t`.

        Returns
        -------
        list of z3 terms
            :math:`g \ge 0`, :math:`D^* \ge 0`, :math:`\varepsilon^* \ge 0`,
            :math:`|\mathit{noise}| \le \varepsilon^* + D^* g`.
        """
        n = self.noise()
        B = self.epsstar + self.Dstar * self.g
        return [self.g >= 0, self.Dstar >= 0, self.epsstar >= 0, n <= B, -n <= B]

    def V(self, p):
        r"""The Lyapunov function (26).

        Parameters
        ----------
        p : list of z3 terms
            A state; its first :math:`d + 3` entries (the extended estimate (19)) are used.

        Returns
        -------
        z3 term
            :math:`\|\mathit{true} - p_{[:d + 3]}\|^2`.
        """
        return sum((a - b) * (a - b) for a, b in zip(self.true, p[: self.d + 3], strict=True))

    def defined(self):
        """Definedness: every division of the translated graph has a nonzero divisor (so the
        real-number semantics of the proof is the CasADi evaluation's, with no inf/NaN).

        Returns
        -------
        z3 term
            The conjunction of ``divisor != 0`` (True without divisions).
        """
        import z3

        return z3.And(*[dv != 0 for dv in self.divisors]) if self.divisors else z3.BoolVal(True)

    def variables(self):
        """The step's free variables followed by the true vector (the order of a model).

        Returns
        -------
        list of z3 terms
        """
        return self.inputs + self.true

    def inputs_at(self, model: dict) -> tuple[list, list, float, float]:
        """The Function's inputs at a z3 model.

        Parameters
        ----------
        model : dict
            Variable name -> float (from :func:`prove` with ``variables=self.inputs``).

        Returns
        -------
        estimate, chi : list of float
        g, y : float
            :math:`y` from ``ebar_var`` under the change of variables.
        """
        est = [model[str(v)] for v in self.est]
        chi = [model[str(v)] for v in self.chi]
        y = model["y"] if "y" in model else model["ebar_var"] + float(np.dot(chi, est[: self.d + 1]))
        return est, chi, model["g"], y


def law_terms(law: EstimatorLaw, *, free_gamma: bool, ebar_variable: bool = False) -> LawTerms:
    r"""Translate the law's Function into z3 terms over fresh real variables.

    Parameters
    ----------
    law : symadapt.EstimatorLaw
        Any law; the state has ``law.n_estimate`` entries (extra state after
        :math:`[\theta, b, D, \varepsilon]` gets variables ``extra1..``).
    free_gamma : bool
        :math:`\gamma_t` a free variable ``gamma`` instead of the policy's subgraph (see
        :func:`law_function`).
    ebar_variable : bool
        Re-express :math:`y_t` as :math:`y = e + \chi^T \tilde\theta_0` with a fresh variable :math:`e`
        (``ebar_var``): a change of variables, exact (every term is the same function, written so that
        :math:`\operatorname{sign}(\bar e_t)` is the sign of a variable), which the nonlinear solver handles much
        faster. ``LawTerms.y`` is then that expression.

    Returns
    -------
    LawTerms

    Raises
    ------
    symadapt.ValidationError
        ``free_gamma`` for a law without a gain policy.
    """
    import z3

    d = law.d
    f = law_function(law, free_gamma=free_gamma)
    est = [z3.Real(f"theta{i + 1}") for i in range(d)] + [z3.Real("b"), z3.Real("D"), z3.Real("eps")]
    est += [z3.Real(f"extra{i + 1}") for i in range(law.n_estimate - d - 3)]
    chi = [z3.Real(f"phi{i + 1}") for i in range(d)] + [z3.Real("u")]
    g, y = z3.Real("g"), z3.Real("y")
    true = [z3.Real(f"theta{i + 1}_true") for i in range(d)] + [
        z3.Real("b_true"),
        z3.Real("D_true"),
        z3.Real("eps_true"),
    ]
    inputs = {"estimate": est, "chi": chi, "g": [g], "y": [y]}
    gin = None
    if free_gamma:
        gin = z3.Real("gamma")
        inputs["gamma_in"] = [gin]
    tr = to_z3(f, inputs)
    outs, divs, side = tr.outputs, tr.divisors, tr.side_conditions
    free = est + chi + [g, y]
    if ebar_variable:
        e = z3.Real("ebar_var")
        yv = e + sum(c * q for c, q in zip(chi, est[: d + 1], strict=True))
        sub = (y, yv)
        outs = {k: [z3.substitute(x, sub) for x in v] for k, v in outs.items()}
        divs = [z3.substitute(x, sub) for x in divs]
        side = [z3.substitute(x, sub) for x in side]
        y = yv
        free = est + chi + [g, e]
    out = {k: (v if len(v) > 1 else v[0]) for k, v in outs.items()}
    return LawTerms(d=d, est=est, chi=chi, g=g, y=y, gamma_in=gin, true=true, out=out, divisors=divs, side=side,
                    inputs=free + ([gin] if gin is not None else []))


def casadi_eval(law: EstimatorLaw, est, chi, g, y) -> dict[str, np.ndarray]:
    """Re-evaluate the law's own CasADi Function (double precision).

    Parameters
    ----------
    law : symadapt.EstimatorLaw
    est, chi : array_like
        State (``law.n_estimate``) and regressor (:math:`d + 1`).
    g, y : float

    Returns
    -------
    dict
        Output name -> flat array.
    """
    res = law.casadi_function()(estimate=np.asarray(est, float), chi=np.asarray(chi, float), g=float(g), y=float(y))
    return {k: np.array(v).ravel() for k, v in res.items()}
