"""The law in IEEE double precision: the singularity guarantee holds exactly (compared with
fractions, never in floating point), overflow is reported and never a silent no-update,
and a subnormal b_0 is refused at the edge (issues 11 and 15)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symadapt as sa

TINY = 2.0 ** -1074
POLICIES = [sa.SingularityAvoidingGain(),
            sa.SingularityAvoidingGain(nominal=0.7, gamma_min=0.1, gamma_max=1.9, rho=0.3),
            sa.SingularityAvoidingGain(nominal=1.8, gamma_min=0.2, gamma_max=1.95, rho=0.7)]
LAWS = [sa.AdaptiveLaw(1, gain=p) for p in POLICIES]


def keeps_promise(b_prev: float, b_next: float, rho: float) -> bool:
    """b_t != 0 and |b_t| >= rho |b_{t-1}|, compared exactly (rationals)."""
    return b_next != 0 and math.isfinite(b_next) and Fraction(abs(b_next)) >= Fraction(rho) * Fraction(abs(b_prev))


def test_underflow_reproducer_keeps_the_ratio():
    # f0/||w||^2 underflows: the old policy gave |b_t|/|b_{t-1}| = 2.7e-4
    b = -4.656722275298281e-222
    st_ = sa.AdaptiveLaw(1).step([0, b, 0, 0], [0, 9.427873023407259e101], 0.0, -2.043703025785041e-120)
    assert keeps_promise(b, st_.estimate[1], 0.5)


def test_subnormal_b_never_reaches_zero():
    # b_{t-1} = 2^-1074: fl(0.5 |b|) = 0 made the old test pass with b_t = 0
    st_ = sa.AdaptiveLaw(1).step([0, TINY, 0, 0], [0, 1.0], 0.0, -4.94e-324)
    assert keeps_promise(TINY, st_.estimate[1], 0.5)


def test_nominal_branch_has_the_margin():
    # nominal 0.7, rho 0.3: the old nominal branch kept b_t = -0.5568024913833483, 4.6e-17 short
    b, y = 1.856008304611161, -5.037736826801723
    st_ = LAWS[1].step([0, b, 0, 0], [0, 1.0], 0.0, y)
    assert keeps_promise(b, st_.estimate[1], 0.3)
    assert 0.1 <= st_.gamma <= 1.9


@st.composite
def near_threshold(draw):
    """Inputs whose nominal b_t lands within a few ulps of +-rho |b_{t-1}| (phi = 0, u = 1, g = 0,
    D = eps = 0: c = ebar / 2), at every scale of b_{t-1}, subnormal included."""
    i = draw(st.integers(0, len(POLICIES) - 1))
    pol = POLICIES[i]
    exp = draw(st.integers(-1074, 60))
    b = draw(st.sampled_from([1.0, -1.0])) * draw(st.floats(1.0, 2.0)) * 2.0 ** exp
    if b == 0:
        b = TINY
    side = draw(st.sampled_from([1.0, -1.0]))
    ulps = draw(st.integers(-4, 4))
    target = side * pol.rho * b * (1 + ulps * 2.0 ** -52)   # the b_t the nominal gain should give
    c = (target - b) / pol.nominal                         # b + nominal c = target
    return i, b, 2 * c + b                                 # y = ebar + b u with ebar = 2 c


@settings(max_examples=2000)
@given(near_threshold())
def test_policy_guarantee_exact_near_the_threshold(case):
    i, b, y = case
    if not math.isfinite(y):
        return
    st_ = LAWS[i].step([0, b, 0, 0], [0, 1.0], 0.0, y)
    assert keeps_promise(b, st_.estimate[1], POLICIES[i].rho)
    assert POLICIES[i].gamma_min <= st_.gamma <= POLICIES[i].gamma_max


@st.composite
def extreme_steps(draw):
    """Finite inputs over the whole double range: underflowing steps, huge regressors."""
    i = draw(st.integers(0, len(POLICIES) - 1))
    b = draw(st.sampled_from([1.0, -1.0])) * 2.0 ** draw(st.integers(-1074, 300)) * draw(st.floats(1.0, 2.0))
    u = draw(st.sampled_from([1.0, -1.0])) * 2.0 ** draw(st.integers(-300, 500))
    y = draw(st.floats(-1e300, 1e300, allow_nan=False, allow_infinity=False))
    g = draw(st.sampled_from([0.0, 1.0, 2.0 ** draw(st.integers(-300, 300))]))
    return i, np.array([draw(st.floats(-1e6, 1e6)), b, 0.0, 0.0]), np.array([draw(st.floats(-1e6, 1e6)), u]), g, y


@settings(max_examples=2000)
@given(extreme_steps())
def test_guarantee_or_overflow_error_on_extreme_inputs(case):
    i, est, chi, g, y = case
    try:
        st_ = LAWS[i].step(est, chi, g, y)
    except sa.NumericalOverflowError:
        return  # reported, never a silent no-update
    assert np.all(np.isfinite(st_.estimate))
    assert all(math.isfinite(x) for x in (st_.norm2, st_.D0, st_.f0, st_.ebar, st_.gamma))  # no hidden inf
    assert keeps_promise(est[1], st_.estimate[1], POLICIES[i].rho)
    assert POLICIES[i].gamma_min <= st_.gamma <= POLICIES[i].gamma_max


@pytest.mark.parametrize("args, name", [
    (([0.0, 1.0, 0.0, 0.0], [0.0, 1.0], 1e155, 1.0), "g"),                # ||w||^2 = inf: was an unchanged estimate
    (([0.0, 1.0, 1e308, 0.0], [0.0, 1.0], 2.0, 1.0), "estimate"),         # D0 = inf: was a silent dead zone
    (([0.0, 1.0, 0.0, 0.0], [0.0, 1.5e154], 0.0, 1.0), "chi"),
])
def test_overflow_is_a_typed_error_naming_the_input(args, name):
    with pytest.raises(sa.NumericalOverflowError, match=rf"^{name}: expected inputs whose step is finite"):
        sa.AdaptiveLaw(1).step(*args)
    # a numerical fault of admissible input, not a validation error
    assert issubclass(sa.NumericalOverflowError, (sa.NumericalError, OverflowError))
    assert not issubclass(sa.NumericalOverflowError, sa.ValidationError)


def test_overflow_stops_simulate_and_batch_at_the_same_step():
    ex = sa.paper_example(seed=0, steps=20)
    sc = ex.scenario
    g = sc.g.copy()
    g[5] = 1e155
    bad = sa.Scenario(ystar=sc.ystar, v=sc.v, Delta=sc.Delta, g=g)
    r = sa.simulate(ex.plant, ex.law, bad, ex.initial)
    assert r.diverged_at == 5 and "overflow" in r.status and r.t.size == 5
    for backend in (sa.Backend.COMPILED, sa.Backend.CASADI):
        try:
            batch = sa.simulate_batch(ex.plant, ex.law, [bad], ex.initial, backend=backend)
        except sa.BuildError:
            continue
        assert int(batch.diverged_at[0]) == 5


def test_singular_stop_reason():
    # a fixed gain can put b_t on zero: the run says it was the control, not an overflow
    law = sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0))
    # u_0 = 1, y_1 = u_0 + v_1 = -1, ebar = -2, f0 = 2, ||w||^2 = 2: b_1 = 1 - 2/2 = 0 (theta = 0, phi(0) = 0)
    sc = sa.Scenario(ystar=np.full(6, 1.0), v=np.array([0, -2.0, 0, 0, 0, 0]), Delta=np.zeros(6), g=np.zeros(6))
    r = sa.simulate(sa.Plant(theta=[0.0], b=1.0, basis=sa.Basis.paper()), law, sc, [0.0, 1.0, 0.0, 0.0])
    assert r.diverged_at == 1 and "singular control (b_t = 0)" in r.status


def test_subnormal_initial_b_is_refused():
    law = sa.AdaptiveLaw(1)
    with pytest.raises(sa.ValidationError, match=r"^initial: expected a normal \(not subnormal\) initial b_0"):
        law.check_initial([0.0, 5e-324, 0.0, 0.0])
    ex = sa.paper_example(seed=0, steps=5)
    with pytest.raises(sa.ValidationError, match=r"initials: expected a normal \(not subnormal\) initial b_0 \(row 1"):
        sa.simulate_batch(ex.plant, law, ex.scenario, [[0.0, 1.0, 0.0, 0.0], [0.0, -1e-310, 0.0, 0.0]])
    law.check_initial([0.0, 2.2250738585072014e-308, 0.0, 0.0])  # the smallest normal b_0 is admissible


def test_rho_needs_room_for_the_exact_test():
    with pytest.raises(sa.ValidationError, match=r"^rho: expected rho >= 2\^-12"):
        sa.SingularityAvoidingGain(rho=1e-6)
    with pytest.raises(sa.ValidationError, match=r"^rho: expected rho with room below rho_max"):
        sa.SingularityAvoidingGain(rho=0.9 * (1 - 1e-7))
    pol = sa.SingularityAvoidingGain(rho=0.3)
    assert pol.rho < pol.rho_test < pol.rho_select < pol.rho_max
    assert float(np.float32(pol.rho_test)) == pol.rho_test  # one constant for the double and float builds


def test_parameter_conditions_are_the_validation_rules():
    """The domain the proofs quantify over (parameter_conditions) is exactly what validation admits."""
    rng = np.random.default_rng(5)
    agree = 0
    for _ in range(3000):
        gmin, gmax = np.sort(rng.uniform(-0.2, 2.2, 2))
        kw = dict(gamma_min=float(gmin), gamma_max=float(gmax), nominal=float(rng.uniform(-0.2, 2.2)),
                  rho=float(rng.choice([rng.uniform(0, 1), rng.uniform(0, 1e-3)])))
        try:
            pol = sa.SingularityAvoidingGain(**kw)
        except sa.ValidationError:
            # refused: some rule fails at these values (rho_test as the policy would derive it)
            twin = object.__new__(sa.SingularityAvoidingGain)
            for k, v in kw.items():
                object.__setattr__(twin, k, v)
            object.__setattr__(twin, "rho_test", sa.gain.rho_test_of(kw["rho"]) if kw["rho"] > 0 else 0.0)
            q = sa.gain.quotient_floor_of(twin.rho_select, kw["gamma_max"]) if kw["gamma_max"] > 0 else 1.0
            object.__setattr__(twin, "quotient_floor", q)
            assert not all(bool(c) for c in twin.parameter_conditions()), kw
            continue
        assert all(bool(c) for c in pol.parameter_conditions()), kw
        agree += 1
    assert agree > 100


def _bits(a) -> np.ndarray:
    """The IEEE bit patterns (every NaN as one pattern), for exact comparisons."""
    a = np.asarray(a, dtype=float)
    return np.where(np.isnan(a), np.uint64(0x7FF8000000000000), a.view(np.uint64))


def test_control_floor_form_is_bit_identical():
    """u_t and the flag with the divisor written +-max(|b_t|, F) (F the policy's accepted_floor of
    b_{t-1}, b_t its guard's output) equal the plain guarded division bit for bit, NaN, +-0, inf,
    subnormals and tiny b_{t-1} included; and |b_t| >= F holds at every sample."""
    import casadi as cs

    from symadapt.law import terms

    pol = sa.SingularityAvoidingGain()
    bp, X, num = cs.SX.sym("bp"), cs.SX.sym("X"), cs.SX.sym("num")
    bt = pol.guard(bp, X)
    F = pol.accepted_floor(bp)
    one = cs.SX(1.0)
    u_f, s_f = terms.certainty_equivalence(cs.SX(0.0), bt, one, num, b_floor=F)
    u_p, s_p = terms.certainty_equivalence(cs.SX(0.0), bt, one, num)
    f = cs.Function("f", [bp, X, num], [u_f, s_f, u_p, s_p, bt, F])
    rng = np.random.default_rng(11)
    n = 20000
    mag = 10.0 ** rng.uniform(-320, 300, n)
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, 2.0 ** -60, 1.0, -1.0])
    b_prev = np.concatenate([mag * rng.choice([-1, 1], n), special, rng.choice(special, n)])
    m = len(b_prev)
    ratio = rng.choice([0.0, 0.3, 0.5, 0.50000024, 0.7, 1.0, 2.0, -0.5, 1e-30], m)
    with np.errstate(invalid="ignore", over="ignore"):
        scaled = b_prev * ratio * (1 + 1e-16 * rng.normal(size=m))
    Xs = np.where(rng.uniform(size=m) < 0.1, rng.choice(special, m), scaled)
    nums = rng.normal(size=m) * 10.0 ** rng.uniform(-5, 5, m)
    out = [np.asarray(v).ravel() for v in f.map(m)(b_prev, Xs, nums)]
    uf, sf, up, sp, b_t, floor = out
    assert np.array_equal(_bits(uf), _bits(up))
    assert np.array_equal(sf, sp)
    fin = np.isfinite(b_prev) & np.isfinite(b_t)
    assert np.all(np.abs(b_t[fin]) >= floor[fin])
    assert np.count_nonzero(floor[fin] > 0) > m // 4  # the floor is not trivially 0


def test_bounded_quotient_gives_the_plain_quotients_gain():
    """gamma_t with the bounded quotient equals, bit for bit, gamma_t with the plain -b/c (a
    test-local copy of the earlier select) for every b != 0 and every c that is not NaN, the
    tiny |c| < q |b| (where the plain quotient is huge or +-inf) included."""
    import casadi as cs

    pol = sa.SingularityAvoidingGain()

    class Plain(sa.SingularityAvoidingGain):
        def select(self, b_prev, c, b_next):
            gn, gmin, gmax, rs = self.nominal, self.gamma_min, self.gamma_max, self.rho_select
            keep = self.accepts(b_prev, b_next(gn))
            gamma0 = -b_prev / cs.if_else(c == 0, 1, c)
            lo, hi = gamma0 * (1 - rs), gamma0 * (1 + rs)
            take_lo = cs.logic_and(lo >= gmin, cs.logic_or(cs.logic_not(hi <= gmax), (gn - lo) <= (hi - gn)))
            edge = cs.if_else(take_lo, lo, hi)
            edge = cs.if_else(edge >= gmin, edge, gmin)
            edge = cs.if_else(edge <= gmax, edge, gmax)
            return cs.if_else(keep, gn, edge)

    b, c = cs.SX.sym("b"), cs.SX.sym("c")
    f = cs.Function("g", [b, c], [pol.expression(b, c), Plain().expression(b, c)])
    rng = np.random.default_rng(3)
    n = 40000
    bs = 10.0 ** rng.uniform(-300, 300, n) * rng.choice([-1, 1], n)
    ratio = np.concatenate([10.0 ** rng.uniform(-330, 2, n // 2), rng.uniform(0.3, 3.0, n // 2)])
    cs_ = -bs * ratio * rng.choice([-1, 1], n)
    cs_[::97] = 0.0
    new, old = (np.asarray(v).ravel() for v in f.map(n)(bs, cs_))
    assert np.array_equal(_bits(new), _bits(old))
    assert np.count_nonzero(np.abs(cs_) < pol.quotient_floor * np.abs(bs)) > n // 4   # the bounded branch is hit
