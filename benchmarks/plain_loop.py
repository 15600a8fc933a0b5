"""The Section 5 closed loop written again in plain Python, as a python-control ``nlsys``.

The benchmark's second python-control baseline: python-control stepping an update function
that does plain float arithmetic (no CasADi call), so "x times python-control" is also
measured against what a python-control user would write by hand. This is an independent
copy of the loop kept on purpose, outside the package: plant (3) with the Section 5
basis, the corrected law (15)-(24) with the singularity-avoiding gain (25) as its docstring
states it in exact arithmetic (nominal gain when |b_t| >= rho_test |b_{t-1}|, else the
nearer edge of the forbidden interval, clamped; b_{t-1} kept where the computed b_t fails
the test), and the control (11). :func:`cross_check` compares it with ``symadapt.simulate``:
the two evaluate the same formulas in a different order (the package's step guards
overflow and bounds its quotient), so they agree to rounding, not bit for bit
(:data:`RTOL`).
"""

from __future__ import annotations

import math

import control
import numpy as np

#: relative agreement with symadapt.simulate required of the plain loop (y, u and the
#: estimate over the run, relative to each signal's largest magnitude): rounding of a few
#: dozen operations per step, carried along the run
RTOL = 1e-9


def plain_nlsys(plant, law, *, name: str = "plain_closed_loop") -> control.NonlinearIOSystem:
    """The Section 5 loop as a python-control system whose update is plain Python.

    States ``theta, b, D, eps, y, u`` (the estimate, y_t = x_t, u_t); inputs ``ystar, v,
    Delta, g`` at the time of the step (the layout of :func:`symadapt.interop.to_nlsys`,
    so :func:`symadapt.interop.closed_loop_inputs` and ``closed_loop_initial_state`` drive
    it); outputs ``y, u`` then the estimate.

    Parameters
    ----------
    plant : symadapt.Plant
        The Section 5 plant (d = 1, N = 1, phi(y) = y^3 / (1 + y^2)); only theta and b are read.
    law : symadapt.AdaptiveLaw
        The corrected law with a SingularityAvoidingGain; only the gain's numbers are read.

    Returns
    -------
    control.NonlinearIOSystem
        dt = 1.
    """
    theta_true, b_true = float(plant.theta[0]), float(plant.b)
    pol = law.gain
    nominal, gmin, gmax = float(pol.nominal), float(pol.gamma_min), float(pol.gamma_max)
    rho_test, rho_sel = float(pol.rho_test), float(pol.rho_select)

    def phi(y):
        return y * y * y / (1.0 + y * y)

    def passes(b_prev, b_next):
        return abs(b_next) >= rho_test * abs(b_prev) and b_next != 0.0

    def update(t, xs, us, params):
        theta, b, D, eps, y_prev, u_prev = xs
        ystar, v, Delta, g = us
        p_prev = phi(y_prev)
        y = theta_true * p_prev + b_true * u_prev + v + Delta  # plant (3)
        ebar = y - (theta * p_prev + b * u_prev)  # (16)
        D0 = eps + D * g  # (21)
        f0 = abs(ebar) - D0 if abs(ebar) >= D0 else 0.0  # (15), corrected
        s = math.copysign(1.0, ebar) if ebar != 0.0 else 0.0
        w = (p_prev * s, u_prev * s, g, 1.0)  # (17)
        step = f0 / (1.0 + p_prev * p_prev + u_prev * u_prev + g * g)  # f0 / ||w||^2 (20)
        c = step * w[1]  # b_t(gamma) = b_{t-1} + gamma c
        gamma = nominal
        if not passes(b, b + nominal * c):  # the nearer admissible edge of the forbidden interval (25)
            gamma0 = -b / c
            lo, hi = gamma0 * (1.0 - rho_sel), gamma0 * (1.0 + rho_sel)
            take_lo = lo >= gmin and (hi > gmax or nominal - lo <= hi - nominal)
            gamma = min(max(lo if take_lo else hi, gmin), gmax)
        new = [p + gamma * step * wi for p, wi in zip((theta, b, D, eps), w)]  # (20), (22)-(24)
        if not passes(b, new[1]):
            new[1] = b  # the guard: b_{t-1} kept
        u = (ystar - new[0] * phi(y)) / new[1]  # (11)
        return [*new, y, u]

    def output(t, xs, us, params):
        return [xs[4], xs[5], *xs[:4]]

    return control.nlsys(update, output, inputs=["ystar", "v", "Delta", "g"],
                         outputs=["y", "u", "theta", "b", "D", "eps"],
                         states=["theta", "b", "D", "eps", "y", "u"], dt=1, name=name)


def plain_response(plant, law, scenario, initial, system=None):
    """``control.input_output_response`` of :func:`plain_nlsys` over t = 0..T.

    Parameters
    ----------
    plant, law
        As :func:`plain_nlsys`.
    scenario : symadapt.Scenario
        The signals.
    initial : array_like
        The initial estimate [theta, b, D, eps].
    system : control.NonlinearIOSystem, optional
        A :func:`plain_nlsys` to reuse.

    Returns
    -------
    control.TimeResponseData
        Outputs y, u, theta, b, D, eps.
    """
    from symadapt import interop

    sys_ = system if system is not None else plain_nlsys(plant, law)
    x0 = interop.closed_loop_initial_state(plant, law, initial, scenario=scenario)  # [estimate, x, u_0]
    return control.input_output_response(sys_, T=np.arange(scenario.T + 1), U=interop.closed_loop_inputs(scenario),
                                         X0=x0)


def cross_check(plant, law, scenario, initial) -> float:
    """The largest relative difference between :func:`plain_response` and ``symadapt.simulate``.

    Parameters
    ----------
    plant, law, scenario, initial
        The run (it must complete).

    Returns
    -------
    float
        max over y, u and the four estimate entries of max_t |plain - simulate| / max_t |simulate|.

    Raises
    ------
    AssertionError
        The difference exceeds :data:`RTOL`.
    """
    import symadapt as sa

    ref = sa.simulate(plant, law, scenario, initial)
    out = plain_response(plant, law, scenario, initial).outputs
    pairs = [(out[0], ref.y), (out[1], ref.u)] + [(out[2 + k], ref.estimate[:, k]) for k in range(4)]
    worst = max(float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)) for a, b in pairs)
    assert worst <= RTOL, f"the plain-Python loop differs from symadapt.simulate by {worst:.3e} (> {RTOL:g})"
    return worst
