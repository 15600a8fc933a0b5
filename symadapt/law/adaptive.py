r"""The adaptive law (15)-(24) of the paper: an adjustable dead zone learning :math:`\varepsilon` and :math:`D`.

With estimate :math:`p = [\theta_1, \dots, \theta_d, b, D, \varepsilon]` (19), regressor
:math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18), known bound :math:`g_t` and output :math:`y_t`,
one step is

.. math::

    \begin{aligned}
    \bar e_t &= y_t - \theta_{t-1}^T \phi(x_{t-1}) - b_{t-1} u_{t-1} && (16) \\
    D_0(t) &= \varepsilon_{t-1} + D_{t-1} g_t && (21) \\
    f_0 &= |\bar e_t| - D_0(t) \text{ if } |\bar e_t| \ge D_0(t), \text{ else } 0
        && (15) \text{, corrected} \\
    w_t &= [\chi_{t-1} \operatorname{sign}(\bar e_t), g_t, 1] && (17) \\
    p_t &= p_{t-1} + \gamma_t \, \frac{f_0}{\|w_t\|^2} \, w_t && (20), (22)\text{-}(24)
    \end{aligned}

composed from :mod:`symadapt.law.terms`. This is the law written once; every other form
(numeric step, batch simulation, C, proof objects, python-control systems) is derived from
:meth:`AdaptiveLaw.expressions`.

The printed paper differs in two places, kept as selectable :class:`Variant` members:
(15) prints :math:`D_0 - |e|` (a non-positive value, so the update moves away from the
solution set of (14)), and (22)-(24) print the normalization :math:`1 + \|\chi\|^2 + g_t`
instead of :math:`\|w_t\|^2 = 1 + \|\chi\|^2 + g_t^2`. See docs/errata.md and proofs_checks.
"""

from __future__ import annotations

import enum

import casadi as cs

from .. import _validate as v
from ..gain import GainPolicy, check_gain
from . import terms
from .protocol import EstimatorLaw


class Variant(enum.Enum):
    """Which form of (15) and (22)-(24) the law uses."""

    CORRECTED = "corrected"
    r""":math:`f_0 = |\bar e| - D_0` and the normalization :math:`\|w\|^2 = 1 + \|\chi\|^2 + g^2` (the default)."""
    PRINTED_DEAD_ZONE = "printed-dead-zone"
    r""":math:`f_0 = D_0 - |\bar e|` as printed in (15); normalization corrected."""
    PRINTED_NORMALIZATION = "printed-normalization"
    r"""Normalization :math:`1 + \|\chi\|^2 + g` as printed in (22)-(24); dead zone corrected."""
    PRINTED = "printed"
    """Both printed forms."""

    @property
    def printed_dead_zone(self) -> bool:
        """True for the variants with the printed sign of (15)."""
        return self in (Variant.PRINTED_DEAD_ZONE, Variant.PRINTED)

    @property
    def printed_normalization(self) -> bool:
        """True for the variants with the printed normalization of (22)-(24)."""
        return self in (Variant.PRINTED_NORMALIZATION, Variant.PRINTED)


class AdaptiveLaw(EstimatorLaw):
    r"""The estimator (15)-(24) for a d-dimensional basis, with the gain policy (25).

    The state is the estimate :math:`[\theta_1, \dots, \theta_d, b, D, \varepsilon]` (19), length d + 3 (no extra
    state). The certainty-equivalence control (11) is the default
    :meth:`~symadapt.law.EstimatorLaw.control`.

    Parameters
    ----------
    d : int
        Number of basis functions; the estimate has length d + 3.
    variant : Variant
        Corrected (default) or one of the printed forms.
    gain : GainPolicy
        The :math:`\gamma_t` policy (25); default ``SingularityAvoidingGain()``.

    Raises
    ------
    ParameterTypeError
        ``d`` not an integer, ``variant`` not a Variant, ``gain`` not a GainPolicy.
    ValidationError
        ``d < 1``.

    Examples
    --------
    >>> import symadapt as sa
    >>> law = sa.AdaptiveLaw(1)
    >>> st = law.step([0.5, 2.0, 0.3, 0.1], [1.0, 0.5], 2.0, 3.0)
    >>> round(st.ebar, 12), round(st.D0, 12), round(st.f0, 12)     # (16), (21), (15)
    (1.5, 0.7, 0.8)
    """

    label = "paper"

    def __init__(self, d: int, *, variant: Variant = Variant.CORRECTED, gain: GainPolicy | None = None):
        self.d = v.positive_int("d", d)
        self.variant = v.enum_member("variant", variant, Variant)
        self.gain = check_gain(gain)

    def __repr__(self):
        """``AdaptiveLaw(d=..., variant=Variant...., gain=...)`` with the gain's :meth:`~GainPolicy.describe`."""
        return f"AdaptiveLaw(d={self.d}, variant=Variant.{self.variant.name}, gain={self.gain.describe()})"

    @property
    def function_name(self) -> str:
        """Name of the step Function: ``"adaptive_law_update"`` (fixed, not derived from :attr:`label`)."""
        return "adaptive_law_update"

    def dead_zone_size(self, estimate: cs.SX, g: cs.SX) -> cs.SX:
        r""":math:`D_0(t) = \varepsilon_{t-1} + D_{t-1} g_t` (21), read from the estimate's D and eps entries.

        Parameters
        ----------
        estimate : casadi.SX
            The estimate :math:`[\theta, b, D, \varepsilon]` (19).
        g : casadi.SX
            :math:`g_t`.

        Returns
        -------
        casadi.SX
            The scalar dead-zone size.
        """
        d = self.d
        return terms.dead_zone_size(estimate[d + 2], estimate[d + 1], g)

    def expressions(self, estimate: cs.SX, chi: cs.SX, g: cs.SX, y: cs.SX) -> dict[str, cs.SX]:
        r""":math:`p_t = p_{t-1} + \gamma_t f_0(\bar e_t, D_0(t)) / \|w_t\|^2 \, w_t`   (20), (22)-(24), with its
        diagnostics.

        :math:`\bar e_t` (16), :math:`D_0(t)` (21), :math:`f_0` (15) and the normalization
        (:math:`\|w_t\|^2` of (20), or :math:`1 + \|\chi\|^2 + g_t` as printed in (22)-(24)) follow
        :attr:`variant`; :math:`w_t` is (17). :math:`\gamma_t` is the gain policy's expression of
        :math:`b_{t-1}` and :math:`c_t = (f_0 / N_t) \operatorname{sign}(\bar e_t) u_{t-1}`, the
        b-increment per unit gain; the policy also sees :math:`b_t(\gamma)` as this update computes it,
        and its :meth:`~symadapt.GainPolicy.guard` applies to the computed :math:`b_t` (the
        floating-point guarantee of :class:`~symadapt.SingularityAvoidingGain`). The step is
        :func:`~symadapt.law.terms.normalized_step`: an overflow of :math:`N_t` or :math:`D_0` gives a
        non-finite estimate.

        Parameters
        ----------
        estimate : casadi.SX
            :math:`p_{t-1} = [\theta_{t-1}, b_{t-1}, D_{t-1}, \varepsilon_{t-1}]` (19).
        chi : casadi.SX
            :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18).
        g : casadi.SX
            :math:`g_t`.
        y : casadi.SX
            :math:`y_t`.

        Returns
        -------
        dict of str to casadi.SX
            ``estimate_next`` (:math:`p_t`), ``gamma``, ``ebar``, ``f0``, ``D0``, ``active``
            (:math:`f_0 \ne 0`) and ``norm2``.

        Raises
        ------
        ParameterTypeError, ShapeError
            The gain policy's expression is not one scalar (see
            :meth:`~symadapt.gain.GainPolicy.gamma_expression`).
        """
        d, variant = self.d, self.variant
        ebar = terms.identification_error(terms.parameters(estimate, d), chi, y)  # (16)
        D0 = self.dead_zone_size(estimate, g)  # (21)
        f0 = terms.dead_zone(ebar, D0, printed=variant.printed_dead_zone)  # (15)
        w = terms.update_direction(chi, ebar, g)  # (17)
        norm2 = terms.normalization(chi, g, printed=variant.printed_normalization)  # (20) / (22)
        step = terms.normalized_step(f0, norm2, D0)  # f0 / N_t (NaN where N_t or D0 overflowed)
        b_prev = estimate[d]
        c = step * w[d]  # b_t(gamma) = b_{t-1} + gamma c_t

        def b_next(gamma):  # b_t(gamma) with the same operations as the update below
            return terms.relaxed_update(b_prev, gamma, step, w[d])

        gamma = self.gain.gamma_expression(b_prev, c, b_next)  # (25)
        update = terms.relaxed_update(estimate, gamma, step, w)  # (20), (22)-(24)
        # the policy's exact floating-point test on the b_t this graph computes (b_{t-1} kept
        # where it fails; in exact arithmetic it never does, see SingularityAvoidingGain)
        estimate_next = cs.vertcat(update[:d], self.gain.guard(b_prev, update[d]), update[d + 1:])
        return dict(estimate_next=estimate_next, gamma=gamma, ebar=ebar, f0=f0, D0=D0, active=f0 != 0,
                    norm2=norm2)

    def control_floor(self, estimate: cs.SX) -> cs.SX | None:
        """The policy's :meth:`~symadapt.GainPolicy.accepted_floor` of :math:`b_{t-1}` (:math:`b_t` is stored by its
        guard)."""
        return self.gain.accepted_floor(estimate[self.d])
