r"""The pieces the laws are made of: pure CasADi SX expressions, one per equation.

Every estimator of the package (the paper's :class:`~symadapt.law.AdaptiveLaw` and the
comparison laws of :mod:`symadapt.baselines`) and the certainty-equivalence control are
composed from these functions, so an equation is written once. Each function is pure: it
builds an expression from its arguments and keeps nothing.

The estimate vector is ordered as (19): :math:`[\theta_1, \dots, \theta_d, b, D, \varepsilon]` (see
docs/conventions.md); :math:`\theta_0 = [\theta, b]` is the parameter part of (13).
"""

from __future__ import annotations

import casadi as cs


def parameters(estimate: cs.SX, d: int) -> cs.SX:
    r""":math:`\theta_0 = [\theta_1, \dots, \theta_d, b]`, the first d + 1 entries of the estimate (13).

    Parameters
    ----------
    estimate : casadi.SX
        The estimate :math:`[\theta, b, D, \varepsilon, \dots]` (19).
    d : int
        Number of basis functions.

    Returns
    -------
    casadi.SX
        The (d + 1) vector :math:`\theta_0`.
    """
    return estimate[: d + 1]


def with_parameters(estimate: cs.SX, theta0_next: cs.SX, d: int) -> cs.SX:
    r"""The estimate with :math:`\theta_0 = [\theta, b]` replaced and every later entry carried.

    Parameters
    ----------
    estimate : casadi.SX
        The estimate (19), possibly followed by a law's extra state.
    theta0_next : casadi.SX
        The new (d + 1) parameter vector.
    d : int
        Number of basis functions.

    Returns
    -------
    casadi.SX
        ``[theta0_next, estimate[d + 1:]]``.
    """
    return cs.vertcat(theta0_next, estimate[d + 1:])


def identification_error(theta0: cs.SX, chi: cs.SX, y: cs.SX) -> cs.SX:
    r""":math:`\bar e_t = y_t - \theta_{t-1}^T \phi(x_{t-1}) - b_{t-1} u_{t-1} = y_t - \theta_0^T \chi`   (16).

    Works on CasADi SX and DM alike (a DM gives the number).

    Parameters
    ----------
    theta0 : casadi.SX
        :math:`[\theta_{t-1}, b_{t-1}]` (13).
    chi : casadi.SX
        The regressor :math:`\chi_{t-1} = [\phi(x_{t-1}), u_{t-1}]` (18).
    y : casadi.SX
        The measured output :math:`y_t`.

    Returns
    -------
    casadi.SX
        The scalar :math:`\bar e_t`.

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.law import terms
    >>> float(terms.identification_error(cs.DM([0.5, 2.0]), cs.DM([1.0, 0.5]), cs.DM(3.0)))   # 3 - 0.5 - 1
    1.5
    """
    return y - cs.dot(theta0, chi)


def dead_zone_size(eps, D, g: cs.SX) -> cs.SX:
    r""":math:`D_0(t) = \varepsilon_{t-1} + D_{t-1} g_t`   (21).

    Parameters
    ----------
    eps, D : casadi.SX or float
        The current bound estimates (or, for a fixed dead zone, the known bounds (6), (7b)).
    g : casadi.SX
        The known bound :math:`g_t \ge 0` of (7).

    Returns
    -------
    casadi.SX
        The dead-zone size :math:`D_0(t)`.
    """
    return eps + D * g


def dead_zone(ebar: cs.SX, D0: cs.SX, *, printed: bool = False) -> cs.SX:
    r""":math:`f_0 = |\bar e| - D_0` outside the dead zone, else 0 (15), corrected; printed: :math:`D_0 - |\bar e|`.

    Parameters
    ----------
    ebar : casadi.SX
        The identification error (16).
    D0 : casadi.SX
        The dead-zone size (21).
    printed : bool
        Use the sign printed in the paper, :math:`D_0 - |\bar e|` (a non-positive value that moves
        the estimate away from the solution set of (14): erratum E1, docs/errata.md).

    Returns
    -------
    casadi.SX
        The scalar :math:`f_0` (:math:`\ge 0` in the corrected form).

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.law import terms
    >>> float(terms.dead_zone(cs.DM(-1.5), cs.DM(0.7))), float(terms.dead_zone(cs.DM(0.5), cs.DM(0.7)))
    (0.8, 0.0)
    >>> float(terms.dead_zone(cs.DM(-1.5), cs.DM(0.7), printed=True))
    -0.8
    """
    a = cs.fabs(ebar)
    if printed:
        return cs.if_else(a >= D0, D0 - a, 0)  # (15) as printed: non-positive
    return cs.if_else(a >= D0, a - D0, 0)  # (15) corrected: |e| - D0 >= 0, erratum E1


def update_direction(chi: cs.SX, ebar: cs.SX, g: cs.SX) -> cs.SX:
    r""":math:`w_t = [\chi_{t-1} \operatorname{sign}(\bar e_t), g_t, 1]`   (17).

    Parameters
    ----------
    chi : casadi.SX
        The regressor (18).
    ebar : casadi.SX
        The identification error (16).
    g : casadi.SX
        The known bound :math:`g_t`.

    Returns
    -------
    casadi.SX
        The (d + 3) direction of the update of :math:`[\theta, b, D, \varepsilon]`.
    """
    return cs.vertcat(chi * cs.sign(ebar), g, 1)


def normalization(chi: cs.SX, g: cs.SX, *, printed: bool = False) -> cs.SX:
    r""":math:`\|w_t\|^2 = 1 + \|\chi_{t-1}\|^2 + g_t^2`, the normalization of (20).

    Parameters
    ----------
    chi : casadi.SX
        The regressor (18).
    g : casadi.SX
        The known bound :math:`g_t`.
    printed : bool
        Use :math:`1 + \|\chi\|^2 + g_t` as printed in (22)-(24) (erratum E2: equal to
        :math:`\|w_t\|^2` only when :math:`g_t` is 0 or 1).

    Returns
    -------
    casadi.SX
        The scalar normalization :math:`N_t` (:math:`\ge 1` for :math:`g_t \ge 0`).

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.law import terms
    >>> chi, g = cs.DM([1.0, 0.5]), cs.DM(2.0)
    >>> float(terms.normalization(chi, g)), float(terms.normalization(chi, g, printed=True))
    (6.25, 4.25)
    """
    chi2 = cs.sumsqr(chi)
    if printed:
        return 1 + chi2 + g  # (22)-(24) as printed, erratum E2
    return 1 + chi2 + g ** 2  # ||w_t||^2 of (20)


def gradient_normalization(chi: cs.SX) -> cs.SX:
    r""":math:`1 + \|\chi_{t-1}\|^2`, the normalization of a plain normalized-gradient update of :math:`\theta_0`.

    Parameters
    ----------
    chi : casadi.SX
        The regressor (18).

    Returns
    -------
    casadi.SX
        The scalar :math:`1 + \|\chi\|^2`.
    """
    return 1 + cs.sumsqr(chi)


def normalized_step(f0: cs.SX, norm2: cs.SX, D0: cs.SX) -> cs.SX:
    r""":math:`f_0 / N_t`, the step length per unit gain of (20), made NaN where :math:`N_t` or :math:`D_0` overflowed.

    With finite inputs, :math:`N_t = 1 + \|\chi\|^2 + g_t^2` or :math:`D_0 = \varepsilon + D g_t` can
    overflow in floating point (:math:`\|\chi\|` or :math:`g_t` above about 1.3e154 in double, 1.8e19
    in float): :math:`f_0 / \infty` would be a silent no-update, and :math:`D_0 = \infty` a silent
    dead zone. The step is

    .. math::

        \frac{f_0}{N_t} + \bigl(h - (s - h)\bigr), \qquad s = N_t + |D_0|, \quad h = s / 2,

    where the bracket is exactly 0 in IEEE arithmetic for every finite :math:`s \ge 1` (:math:`s/2` and
    :math:`s - s/2` are exact; :math:`N_t \ge 1` when :math:`g_t \ge 0`) and NaN when :math:`N_t` or
    :math:`D_0` (or their sum) is infinite (:math:`\infty - \infty`). So the new estimate is non-finite and every
    evaluator reports the
    overflow (``LawStep`` raises, ``simulate`` and the batch path stop the run, the
    generated C returns ``STATUS_OVERFLOW``), with no libm call. In exact arithmetic the
    bracket is 0: the expression is :math:`f_0 / N_t`, with no branch for the solvers to decide.

    Parameters
    ----------
    f0 : casadi.SX
        The dead-zone output (15).
    norm2 : casadi.SX
        The normalization :math:`N_t`.
    D0 : casadi.SX
        The dead-zone size (21).

    Returns
    -------
    casadi.SX
        The scalar step.

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.law import terms
    >>> float(terms.normalized_step(cs.DM(1.0), cs.DM(4.0), cs.DM(0.5)))
    0.25
    >>> float(terms.normalized_step(cs.DM(1.0), cs.DM(float("inf")), cs.DM(0.5)))
    nan
    """
    size = norm2 + cs.fabs(D0)
    half = 0.5 * size
    return f0 / norm2 + (half - (size - half))


def relaxed_update(estimate: cs.SX, gamma: cs.SX, step: cs.SX, direction: cs.SX) -> cs.SX:
    r""":math:`p_t = p_{t-1} + \gamma_t \, \mathrm{step}_t \, w_t`: the relaxed projection (20), (22)-(24).

    With :math:`\mathrm{step}_t = f_0 / \|w_t\|^2` this is the :math:`\gamma_t`-relaxed orthogonal
    projection of :math:`p_{t-1}` onto the half-space of (14) selected by :math:`\operatorname{sign}(\bar e_t)`.

    Parameters
    ----------
    estimate : casadi.SX
        :math:`p_{t-1}`.
    gamma : casadi.SX
        The relaxation gain :math:`\gamma_t` (25).
    step : casadi.SX
        The scalar step length per unit gain.
    direction : casadi.SX
        The update direction (same length as ``estimate``).

    Returns
    -------
    casadi.SX
        :math:`p_t`.
    """
    return estimate + gamma * step * direction


def certainty_equivalence(theta: cs.SX, b: cs.SX, phi_x: cs.SX, ystar_next: cs.SX, *,
                          b_floor: cs.SX | None = None) -> tuple[cs.SX, cs.SX]:
    r""":math:`u_t = b_t^{-1} [y^*_{t+1} - \theta_t^T \phi(x_t)]`   (11), with its guard.

    The paper's :math:`y^*` is constant; with a moving set-point :math:`u_t` steers :math:`y_{t+1}` to
    its target :math:`y^*_{t+1}`, so that :math:`e_t = y^*_t - y_t = -\bar e_t` (8), (16) holds at every
    :math:`t \ge 1`.

    (11) is undefined at :math:`b_t = 0`. The gain policy (25) keeps :math:`b_t \ne 0` in exact
    arithmetic; in floating point :math:`b_t` can still be 0 (a fixed gain, or :math:`|b_{t-1}|` so small
    that :math:`\rho |b_{t-1}|` underflows). The expression divides by ``if_else(b == 0, 1, b)`` and
    returns the flag ``singular = (b == 0)`` beside u: for every :math:`b \ne 0` the value is (11)
    exactly (``0 + b`` is ``b`` in IEEE arithmetic), and at b = 0 the caller sees the flag
    (the simulators stop the run, the generated C returns STATUS_SINGULAR). The guard is
    proved to act only at b = 0 by the ``controller-11`` claim of proofs_checks.

    With ``b_floor`` = F, a known lower bound of :math:`|b|` (the gain policy's
    :meth:`~symadapt.GainPolicy.accepted_floor`), the divisor is written
    ``b > 0 ? m : (m == 0 ? 1 : -m)``, :math:`m = \max(|b|, F)`, and the flag is ``m == 0``: the same
    values for every b (:math:`m = |b|`; a NaN b stays NaN), in a form whose distance from zero, at
    least F, an interval analysis sees (Frama-C EVA, ``make analyze``).

    Parameters
    ----------
    theta : casadi.SX
        :math:`\theta_t` (d).
    b : casadi.SX
        :math:`b_t`.
    phi_x : casadi.SX
        :math:`\phi(x_t)` (d).
    ystar_next : casadi.SX
        :math:`y^*_{t+1}`, the target of the next output (docs/conventions.md).
    b_floor : casadi.SX, optional
        :math:`F \le |b|` (None: the plain guarded divisor).

    Returns
    -------
    u : casadi.SX
        The control (11).
    singular : casadi.SX
        1 when :math:`b_t = 0` (u is then not (11)), else 0.

    Examples
    --------
    >>> import casadi as cs
    >>> from symadapt.law import terms
    >>> u, singular = terms.certainty_equivalence(cs.DM([0.5]), cs.DM(2.0), cs.DM([1.0]), cs.DM(2.0))
    >>> float(u), float(singular)                  # (2 - 0.5) / 2
    (0.75, 0.0)
    >>> u, singular = terms.certainty_equivalence(cs.DM([0.5]), cs.DM(0.0), cs.DM([1.0]), cs.DM(2.0))
    >>> float(u), float(singular)                  # divided by 1, flagged
    (1.5, 1.0)
    """
    if b_floor is None:
        singular = b == 0
        divisor = cs.if_else(singular, 1, b)
    else:
        a = cs.if_else(b < 0, -b, b)
        m = cs.if_else(a < b_floor, b_floor, a)  # = |b| (|b| >= F); NaN stays NaN
        singular = m == 0  # = (b == 0)
        divisor = cs.if_else(b > 0, m, cs.if_else(singular, 1, -m))
    u = (ystar_next - cs.dot(theta, phi_x)) / divisor  # (11), guarded at b = 0
    return u, singular
