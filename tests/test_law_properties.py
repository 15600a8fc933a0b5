"""Property tests (hypothesis, seeded "ci" profile with 2000 examples) of the corrected law:
the Lyapunov decrease (27) when the true bounds hold, monotone D_t and eps_t, gamma_t in
[gamma_min, gamma_max], and |b_t| >= rho |b_{t-1}|."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import symadapt as sa

GAINS = [sa.SingularityAvoidingGain(), sa.SingularityAvoidingGain(nominal=1.8, gamma_min=0.2, gamma_max=1.95,
                                                                    rho=0.7),
         sa.SingularityAvoidingGain(nominal=0.7, gamma_min=0.1, gamma_max=1.9, rho=0.3),
         sa.FixedGain(1.0), sa.FixedGain(0.3), sa.FixedGain(1.99)]
N_AVOID = 3  # the first N_AVOID policies promise |b_t| >= rho |b_{t-1}|
LAWS = {(d, i): sa.AdaptiveLaw(d, gain=g) for d in (1, 2, 3) for i, g in enumerate(GAINS)}

# Tolerance of (27) in floating point: the identity V_t - V_{t-1} = ... involves terms of
# size |p|^2, so rounding is relative to the squared norms involved.
REL_TOL = 1e-9

real = st.floats(-50, 50, allow_nan=False)
pos = st.floats(0, 10, allow_nan=False)


@st.composite
def law_cases(draw):
    d = draw(st.sampled_from([1, 2, 3]))
    gi = draw(st.integers(0, len(GAINS) - 1))
    theta0_true = np.array(draw(st.lists(real, min_size=d + 1, max_size=d + 1)))
    D_true, eps_true = draw(pos), draw(pos)
    est = np.array(draw(st.lists(real, min_size=d + 1, max_size=d + 1)) + [draw(pos), draw(pos)])
    if abs(est[d]) < 1e-6:  # b_0 != 0; tiny b would test underflow of rho |b|, not the policy
        est[d] = 1.0
    chi = np.array(draw(st.lists(real, min_size=d + 1, max_size=d + 1)))
    g = draw(st.floats(0, 5))
    frac = draw(st.floats(-1, 1))
    noise = frac * (eps_true + D_true * g)  # |v + Delta| <= eps + D g   (6), (7)
    y = float(chi @ theta0_true + noise)
    true = np.concatenate([theta0_true, [D_true, eps_true]])
    return d, gi, est, chi, g, y, true


@given(law_cases())
def test_lyapunov_decrease_27(case):
    d, gi, est, chi, g, y, true = case
    step = LAWS[(d, gi)].step(est, chi, g, y)
    V0 = np.sum((true - est) ** 2)
    V1 = np.sum((true - step.estimate) ** 2)
    bound = -step.gamma * (2 - step.gamma) * step.f0 ** 2 / step.norm2
    scale = 1 + np.sum(true ** 2) + np.sum(est ** 2)
    assert V1 - V0 <= bound + REL_TOL * scale


@given(law_cases())
def test_bounds_nondecreasing_and_gamma_in_range(case):
    d, gi, est, chi, g, y, _ = case
    law = LAWS[(d, gi)]
    step = law.step(est, chi, g, y)
    assert step.estimate[d + 1] >= est[d + 1]  # D_t >= D_{t-1}
    assert step.estimate[d + 2] >= est[d + 2]  # eps_t >= eps_{t-1}
    assert law.gain.gamma_min <= step.gamma <= law.gain.gamma_max


@st.composite
def singular_cases(draw):
    """Inputs for which a chosen gamma in [gamma_min, gamma_max] would put b_t on zero."""
    d = draw(st.sampled_from([1, 2, 3]))
    gi = draw(st.sampled_from(range(N_AVOID)))
    gain = GAINS[gi]
    est = np.array(draw(st.lists(real, min_size=d + 1, max_size=d + 1)) + [draw(pos), draw(pos)])
    if abs(est[d]) < 1e-6:
        est[d] = 0.5
    chi = np.array(draw(st.lists(real, min_size=d + 1, max_size=d + 1)))
    if abs(chi[d]) < 1e-3:  # keep ebar (and y) finite: |ebar| grows like 1/|u|
        chi[d] = 1.0
    g = draw(st.floats(0, 5))
    gamma_target = draw(st.floats(gain.gamma_min, gain.gamma_max))
    # c = f0/||w||^2 sign(ebar) u must equal -b/gamma_target
    norm2 = 1 + chi @ chi + g * g
    D0 = est[d + 2] + est[d + 1] * g
    s = -np.sign(est[d]) * np.sign(chi[d])
    ebar = s * (D0 + norm2 * abs(est[d]) / (gamma_target * abs(chi[d])))
    y = float(chi @ est[: d + 1] + ebar)
    return d, gi, est, chi, g, y


@given(st.one_of(singular_cases(), law_cases().map(lambda c: c[:6])))
def test_policy_guarantee_b_ratio(case):
    d, gi, est, chi, g, y = case
    if gi >= N_AVOID:
        gi = 0
    law = LAWS[(d, gi)]
    step = law.step(est, chi, g, y)
    assert law.gain.gamma_min <= step.gamma <= law.gain.gamma_max
    # compared exactly (rationals): a floating-point comparison hid a 1-ulp violation of the
    # nominal branch (issue 15)
    assert Fraction(abs(step.estimate[d])) >= Fraction(law.gain.rho) * Fraction(abs(est[d]))
    assert step.estimate[d] != 0
