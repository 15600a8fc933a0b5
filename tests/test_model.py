"""The model file: the expression parser, load_model against the equivalent Python, and a
corpus of bad files, each refused with one line naming the file, the key and the problem."""

from __future__ import annotations

import operator
import pickle

import casadi as cs
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import symadapt as sa
from symadapt._expr import FUNCTIONS, ExpressionError, parse
from symadapt._tables import ConfigError, ConfigTypeError
from symadapt.model import Signals

# The plant of the issue: y_{t+1} = 0.6 sin y_t + 0.25 y_{t-1}/(1 + y_{t-1}^2) - 1.3 u_t + v_t
SINRAT = """\
[plant]
N = 2
phi = ["sin(x[0])", "x[1] / (1 + x[1]^2)"]
theta = [0.6, 0.25]
b = -1.3
eps = 0.05
D = 0.0

[law]
kind = "adaptive"
variant = "corrected"

[law.gain]
kind = "singularity-avoiding"
nominal = 1.0

[initial]
estimate = [0.0, 0.0, -1.0, 0.0, 0.0]
"""


def _value(text: str, x=(0.7, -1.3)) -> float:
    xs = cs.SX.sym("x", len(x))
    return float(cs.Function("f", [xs], [parse(text, xs)])(np.array(x)))


# -- the parser ------------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "expected"), [
    ("1 + 2 * 3", 7.0),
    ("(1 + 2) * 3", 9.0),
    ("2 * 3 ^ 2", 18.0),
    ("2 * 3 ** 2", 18.0),
    ("2^3^2", 512.0),               # right-associative
    ("2 ** 3 ** 2", 512.0),
    ("-2^2", -4.0),                 # the power binds tighter than the unary minus
    ("(-2)^2", 4.0),
    ("2^-1", 0.5),                  # a unary minus in the exponent
    ("--3", 3.0),
    ("+3 - -2", 5.0),
    ("8 / 4 / 2", 1.0),             # left-associative
    ("1 - 2 - 3", -4.0),
    ("2 * -3", -6.0),
    ("1.5e1 + .5 + 2.", 17.5),
    ("2 * pi", 2 * np.pi),
])
def test_parser_precedence_and_associativity(text, expected):
    assert _value(text) == pytest.approx(expected, rel=1e-15)


def test_parser_reads_components_of_x():
    x0, x1 = 0.7, -1.3
    assert _value("x[0] - 2 * x[1]") == x0 - 2 * x1
    assert _value("x[1]^2") == _value("x[1]**2") == x1 ** 2
    assert _value("-x[0]^2") == -(x0 ** 2)
    assert _value("x[1] / (1 + x[1]^2)") == x1 / (1 + x1 ** 2)


# each function against numpy, at points inside its domain
_NUMPY = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "tanh": np.tanh, "exp": np.exp, "log": np.log,
          "sqrt": np.sqrt, "abs": np.abs, "atan": np.arctan, "sinh": np.sinh, "cosh": np.cosh}


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_each_function_matches_numpy(name):
    assert set(_NUMPY) == set(FUNCTIONS)
    for point in (0.3, 1.7, 4.0) if name in ("log", "sqrt") else (-2.1, 0.3, 1.7):
        got = _value(f"{name}(x[0] * 1)", x=(point,))
        # one rounding of the C library against numpy's: agree to a few ulps
        assert got == pytest.approx(_NUMPY[name](point), rel=4 * np.finfo(float).eps, abs=1e-300)


def test_parsed_basis_is_the_python_basis():
    phi = sa.Basis.from_expressions(["sin(x[0])", "x[1] / (1 + x[1]^2)"], N=2, name="sinrat")
    ref = sa.Basis.from_callable(lambda x: [cs.sin(x[0]), x[1] / (1 + x[1] ** 2)], N=2, name="sinrat")
    assert str(phi.expr) == str(ref.expr)
    rng = np.random.default_rng(0)
    for x in rng.normal(scale=3.0, size=(20, 2)):
        assert np.array_equal(phi(x), ref(x))
    again = pickle.loads(pickle.dumps(phi))
    assert (again.name, again.N, again.d) == ("sinrat", 2, 2)
    assert np.array_equal(again([0.4, -2.0]), phi([0.4, -2.0]))


@pytest.mark.parametrize(("text", "fragment"), [
    ("__import__('os').system('true')", "'__import__'"),   # no eval: an unknown name
    ("x[0].real", "'.'"),
    ("lambda: 1", "'lambda'"),
    ("x", "'['"),
    ("x[0] x[1]", "an operator"),
    ("sin(x[0], x[1])", "',' at column 9"),
    ("()", "a number, x[i]"),
    ("1 +* 2", "a number, x[i]"),
])
def test_parser_refuses_what_is_not_an_expression(text, fragment):
    with pytest.raises(ExpressionError, match="^phi: expected") as exc:
        parse(text, cs.SX.sym("x", 2), where="phi")
    assert fragment in str(exc.value)


def test_parser_refuses_deep_nesting_and_long_texts():
    x = cs.SX.sym("x", 1)
    with pytest.raises(ExpressionError, match="nested at most"):
        parse("(" * 500 + "x[0]" + ")" * 500, x)
    with pytest.raises(ExpressionError, match="nested at most"):
        parse("-" * 500 + "x[0]", x)
    with pytest.raises(ExpressionError, match="at most 10000 characters"):
        parse("x[0]" + " + x[0]" * 3000, x)


# -- the model against the equivalent Python ---------------------------------------------------

def test_load_model_gives_the_python_objects(tmp_path):
    path = tmp_path / "sinrat.toml"
    path.write_text(SINRAT)
    model = sa.load_model(path)
    phi = sa.Basis.from_callable(lambda x: [cs.sin(x[0]), x[1] / (1 + x[1] ** 2)], N=2, name="sinrat")
    plant = sa.Plant(theta=[0.6, 0.25], b=-1.3, basis=phi)
    law = sa.AdaptiveLaw(2, variant=sa.Variant.CORRECTED, gain=sa.SingularityAvoidingGain(nominal=1.0))
    assert repr(model.law) == repr(law)
    assert np.array_equal(model.plant.theta, plant.theta) and model.plant.b == plant.b
    assert (model.eps, model.D, model.x0) == (0.05, 0.0, None)
    for seed in (0, 7):
        scenario = model.scenario(seed=seed, steps=300)
        ours = sa.simulate(model.plant, model.law, scenario, model.initial)
        python = sa.simulate(plant, law, scenario, [0.0, 0.0, -1.0, 0.0, 0.0])
        assert ours.status == python.status == "completed 300 steps"
        for name in ("y", "u", "e", "estimate", "gamma"):
            assert np.array_equal(getattr(ours, name), getattr(python, name)), name
    assert np.array_equal(model.simulate(seed=7, steps=300).estimate, ours.estimate)


def test_section5_model_is_the_paper_example():
    model = sa.loads_model("""
        [plant]
        N = 1
        phi = ["x[0]^3 / (1 + x[0]^2)"]
        theta = [-0.5]
        b = 4.0
        eps = 0.5
        D = 1.0
        [law]
        kind = "paper"
        [initial]
        estimate = [1.5, 0.5, 0.0, 0.0]
        """)
    ex = sa.paper_example(seed=3)
    scenario = model.scenario(seed=3)
    for name in ("ystar", "v", "Delta", "g"):
        assert np.array_equal(getattr(scenario, name), getattr(ex.scenario, name)), name
    assert (scenario.eps_bound, scenario.D_bound) == (ex.scenario.eps_bound, ex.scenario.D_bound)
    ours = sa.simulate(model.plant, model.law, scenario, model.initial)
    paper = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    assert np.array_equal(ours.estimate, paper.estimate) and np.array_equal(ours.y, paper.y)


def test_optional_tables_and_other_law_kinds():
    text = _sub(_LAW + "\n" + _GAIN, '[law]\nkind = "rls"\nforgetting = 0.98\n')
    text += 'x0 = [0.5, -0.25]\n[signals]\nsteps = 40\nseed = 4\nG = 2.0\nomega = 0.3\nprbs_bits = 7\n' \
            'setpoints = [[0, 0.5], [20, -1.0]]\n'
    model = sa.loads_model(text)
    from symadapt.baselines.laws import RLS

    assert isinstance(model.law, RLS) and model.law.forgetting == 0.98
    assert model.x0.tolist() == [0.5, -0.25]
    assert model.signals == Signals(steps=40, seed=4, G=2.0, omega=0.3, prbs_bits=7, setpoints=((0, 0.5), (20, -1.0)))
    sc = model.scenario()
    assert sc.T == 40 and sc.name == "model-seed4" and sc.ystar[19] == 0.5 and sc.ystar[20] == -1.0
    assert np.array_equal(sc.g, np.abs(2.0 * np.sin(0.3 * np.arange(41))))
    r = model.simulate()
    assert r.y[0] == 0.5
    # without [law] the law is the paper's, corrected, with the default avoiding gain
    default = sa.loads_model(SINRAT.split("[law]")[0] + "[initial]\nestimate = [0.0, 0.0, -1.0, 0.0, 0.0]\n")
    assert repr(default.law) == repr(sa.AdaptiveLaw(2))


@pytest.mark.parametrize(("law", "kind"), [
    ('kind = "paper"\nnominal = 1.2', "AdaptiveLaw"), ('kind = "paper-fixed-gain"\ngamma = 0.5', "AdaptiveLaw"),
    ('kind = "gradient"', "NormalizedGradient"), ('kind = "dead-zone"', "FixedDeadZone"),
    ('kind = "sigma-mod"', "SigmaModification"), ('kind = "projection"\nbox_margin = 0.5', "BoxProjection"),
    ('kind = "rls"', "RLS"), ('kind = "deadbeat"', "FixedGainController"),
    ('kind = "adaptive"\n[law.gain]\nkind = "fixed"\ngamma = 0.7', "AdaptiveLaw"),
])
def test_every_registered_law_kind_builds_and_runs(law, kind):
    model = sa.loads_model(_sub(_LAW + "\n" + _GAIN, "[law]\n" + law + "\n"))
    assert type(model.law).__name__ == kind and model.law.d == 2
    assert model.simulate(steps=20).status == "completed 20 steps"


def test_signals_check_their_fields():
    with pytest.raises(sa.ParameterTypeError, match="^prbs_bits: "):
        Signals(prbs_bits=10.0)
    with pytest.raises(sa.ValidationError, match="^prbs_bits: expected one of"):
        Signals(prbs_bits=12345)
    with pytest.raises(sa.ValidationError, match="^setpoints: expected strictly ascending"):
        Signals(setpoints=((0, 1.0), (0, 2.0)))
    with pytest.raises(sa.ValidationError, match="^steps: "):
        Signals(steps=0)


def test_model_checks_the_python_objects():
    plant = sa.Plant(theta=[0.6, 0.25], b=-1.3, basis=sa.Basis.linear(2))
    with pytest.raises(sa.ShapeError, match="^law: expected a law for d = 2"):
        sa.Model(plant=plant, law=sa.AdaptiveLaw(1), initial=[0.0, -1.0, 0.0, 0.0])
    with pytest.raises(sa.ShapeError, match="^initial: expected"):
        sa.Model(plant=plant, law=sa.AdaptiveLaw(2), initial=[0.0, -1.0, 0.0, 0.0])
    with pytest.raises(sa.ValidationError, match="^initial: expected a nonzero initial b_0"):
        sa.Model(plant=plant, law=sa.AdaptiveLaw(2), initial=[0.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(sa.ValidationError, match="^eps: expected a non-negative bound"):
        sa.Model(plant=plant, law=sa.AdaptiveLaw(2), initial=[0.0, 0.0, 1.0, 0.0, 0.0], eps=-1.0)
    with pytest.raises(sa.ParameterTypeError, match="^plant: expected a symadapt.Plant"):
        sa.Model(plant="plant", law=sa.AdaptiveLaw(2), initial=[0.0, 0.0, 1.0, 0.0, 0.0])
    with pytest.raises(sa.ShapeError, match="^x0: "):
        sa.Model(plant=plant, law=sa.AdaptiveLaw(2), initial=[0.0, 0.0, 1.0, 0.0, 0.0], x0=[1.0])


# -- bad files ---------------------------------------------------------------------------------

def _sub(old: str, new: str) -> str:
    assert old in SINRAT, old
    return SINRAT.replace(old, new, 1)


_LAW = '[law]\nkind = "adaptive"\nvariant = "corrected"\n'
_GAIN = '[law.gain]\nkind = "singularity-avoiding"\nnominal = 1.0\n'
_EST = "estimate = [0.0, 0.0, -1.0, 0.0, 0.0]"

# (file text, the key named, a fragment of the message)
BAD = [
    ("N = = 2\n", "model", "expected valid TOML"),
    (SINRAT + "[plants]\nN = 1\n", "plants", "unknown key"),
    ("plant = 3\n[initial]\n" + _EST + "\n", "plant", "expected a table, received 3"),
    (SINRAT.split("[law]")[0].replace("[plant]", "[other]"), "other", "unknown key"),
    (SINRAT.replace("[plant]\n", "[plant_]\n"), "plant_", "unknown key"),
    ("[initial]\n" + _EST + "\n", "plant", "a [plant] table (required)"),
    (_sub("N = 2\n", "N = 2\nNn = 3\n"), "plant.Nn", "unknown key"),
    (_sub("N = 2\n", ""), "plant.N", "required key missing"),
    (_sub("N = 2\n", "N = 0\n"), "plant.N", "an integer in 1..1000"),
    (_sub("N = 2\n", 'N = "2"\n'), "plant.N", "expected an integer, received 2"),
    (_sub("N = 2\n", "N = 2.0\n"), "plant.N", "expected an integer, received 2.0"),
    (_sub("N = 2\n", "N = 1\n"), "plant.phi[1]", "an index 0..0 of x (N = 1 past outputs), received x[1]"),
    (_sub('phi = ["sin(x[0])", "x[1] / (1 + x[1]^2)"]', 'phi = "sin(x[0])"'), "plant.phi", "expected a list"),
    (_sub('phi = ["sin(x[0])", "x[1] / (1 + x[1]^2)"]', "phi = []"), "plant.phi", "a non-empty list"),
    (_sub('phi = ["sin(x[0])", "x[1] / (1 + x[1]^2)"]', "phi = [1.0, 2.0]"), "plant.phi[0]",
     "an expression (a string)"),
    (_sub('"sin(x[0])"', '"sinn(x[0])"'), "plant.phi[0]", "received 'sinn' at column 1"),
    (_sub('"sin(x[0])"', '"sin(x[2])"'), "plant.phi[0]", "received x[2] at column 5"),
    (_sub('"sin(x[0])"', '"sin(x[0]"'), "plant.phi[0]", "expected ')', received the end at column 9"),
    (_sub('"sin(x[0])"', "\"__import__('os')\""), "plant.phi[0]", "received '__import__'"),
    (_sub('"sin(x[0])"', '"1 / x[0]"'), "plant.phi", "finite basis values at every state"),
    (_sub('"sin(x[0])"', '"log(x[0])"'), "plant.phi", "finite basis values at every state"),
    (_sub('"sin(x[0])"', '"1e999 * x[0]"'), "plant.phi[0]", "a finite number, received 1e999"),
    (_sub('"sin(x[0])"', '"sin(x[0]) ; x[1]"'), "plant.phi[0]", "received ';' at column 11"),
    (_sub("theta = [0.6, 0.25]", "theta = [0.6]"), "plant.theta", "a list of 2 numbers"),
    (_sub("theta = [0.6, 0.25]", "theta = [0.6, 0.25, 1.0]"), "plant.theta", "a list of 2 numbers"),
    (_sub("theta = [0.6, 0.25]", 'theta = [0.6, "a"]'), "plant.theta", "a list of numbers"),
    (_sub("theta = [0.6, 0.25]", "theta = [0.6, nan]"), "plant.theta[1]", "a finite number, received nan"),
    (_sub("theta = [0.6, 0.25]", ""), "plant.theta", "required key missing"),
    (_sub("b = -1.3", "b = 0.0"), "plant.b", "a nonzero control gain"),
    (_sub("b = -1.3", "b = -inf"), "plant.b", "a finite number, received -inf"),
    (_sub("b = -1.3", "b = true"), "plant.b", "expected a number, received True"),
    (_sub("eps = 0.05", "eps = -0.05"), "plant.eps", "a non-negative bound"),
    (_sub("D = 0.0\n", ""), "plant.D", "required key missing"),
    (_sub("N = 2\n", 'N = 2\nname = " "\n'), "plant.name", "a non-empty name"),
    (_sub('kind = "adaptive"', 'kind = "adaptiv"'), "law.kind", "one of 'adaptive', 'paper'"),
    (_sub('kind = "adaptive"', "kind = 3"), "law.kind", "expected a string"),
    (_sub('variant = "corrected"', 'variant = "fancy"'), "law.variant", "one of 'corrected'"),
    (_sub('variant = "corrected"', 'variant = "corrected"\ngamma = 1.0'), "law.gamma", "unknown key"),
    (_sub('kind = "singularity-avoiding"', 'kind = "bogus"'), "law.gain.kind", "one of 'avoid', 'fixed'"),
    (_sub("nominal = 1.0", "nominall = 1.0"), "law.gain.nominall", "unknown key"),
    (_sub("nominal = 1.0", 'nominal = "1"'), "law.gain.nominal", "expected a number"),
    (_sub("nominal = 1.0", "nominal = 1.0\nrho = 2.0"), "law.gain.rho", "0 < rho <"),
    (_sub("nominal = 1.0", "nominal = 3.0"), "law.gain.nominal", "a gain in [gamma_min, gamma_max]"),
    (_sub('kind = "singularity-avoiding"\nnominal = 1.0', 'kind = "fixed"'), "law.gain.gamma",
     "a value for gamma (required"),
    (_sub(_LAW + "\n" + _GAIN, '[law]\nkind = "paper-fixed-gain"\nnominal = 1.0\n'), "law.nominal",
     "unknown key"),
    (_sub(_LAW + "\n" + _GAIN, '[law]\nkind = "paper-fixed-gain"\nvariant = "reprinted"\n'), "law.variant",
     "one of 'corrected', 'printed-dead-zone'"),
    (_sub(_LAW + "\n" + _GAIN, '[law]\nkind = "rls"\nforgetting = 1.5\n'), "law.forgetting",
     "a forgetting factor lambda in (0, 1]"),
    (_sub(_LAW + "\n" + _GAIN, '[law]\ngain = 1.0\n'), "law.gain", "expected a table"),
    (_sub("[initial]\n" + _EST, ""), "initial", "a [initial] table (required)"),
    (_sub(_EST, "estimate = [0.0, 0.0, -1.0, 0.0]"), "initial.estimate", "length d + 3 = 5"),
    (_sub(_EST, "estimate = [0.0, 0.0, 0.0, 0.0, 0.0]"), "initial.estimate[2]", "a nonzero initial b_0"),
    (_sub(_EST, "estimate = [0.0, 0.0, -1.0, -1.0, 0.0]"), "initial.estimate[3]", "a non-negative initial D_0"),
    (_sub(_EST, "estimate = [0.0, 0.0, -1.0, 0.0, inf]"), "initial.estimate[4]", "a finite number"),
    (_sub(_EST, ""), "initial.estimate", "required key missing"),
    (_sub(_EST, _EST + "\nx0 = [1.0]"), "initial.x0", "a list of 2 numbers"),
    (_sub(_EST, _EST + "\ny0 = [1.0, 2.0]"), "initial.y0", "unknown key"),
    (SINRAT + "[signals]\nsteps = 0\n", "signals.steps", "an integer >= 1"),
    (SINRAT + "[signals]\nseed = -1\n", "signals.seed", "an integer in [0, 2**63 - 1]"),
    (SINRAT + "[signals]\nprbs_bits = 1\n", "signals.prbs_bits", "one of"),
    (SINRAT + "[signals]\nG = nan\n", "signals.G", "a finite number"),
    (SINRAT + "[signals]\nsetpoints = [[1, 1.0]]\n", "signals.setpoints", "beginning at 0"),
    (SINRAT + '[signals]\nsetpoints = [[0, "a"]]\n', "signals.setpoints[0]", "a pair [t_start (integer), value]"),
    (SINRAT + "[signals]\namplitude = 0.5\n", "signals.amplitude", "unknown key"),
]


def test_the_corpus_is_large():
    assert len(BAD) >= 30
    assert len({text for text, _, _ in BAD}) == len(BAD)  # no duplicate


@pytest.mark.parametrize(("text", "key", "fragment"), BAD, ids=[f"{i}-{k}" for i, (_, k, _) in enumerate(BAD)])
def test_bad_model_file(tmp_path, text, key, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises((ConfigError, ConfigTypeError)) as exc:
        sa.load_model(path)
    err = exc.value
    message = str(err)
    assert err.parameter == key
    assert message.startswith(f"{path}: {key}: expected "), message
    assert fragment in message, message
    assert "\n" not in message
    assert err.file == str(path)
    # the same text without a file: the same key, no file name
    with pytest.raises((ConfigError, ConfigTypeError)) as exc2:
        sa.loads_model(text)
    assert exc2.value.parameter == key and str(exc2.value) == message[len(f"{path}: "):]


def test_missing_and_undecodable_files(tmp_path):
    with pytest.raises(ConfigError, match="^model: expected an existing TOML model file"):
        sa.load_model(tmp_path / "absent.toml")
    path = tmp_path / "latin1.toml"
    path.write_bytes(SINRAT.encode() + b"# \xff\n")
    with pytest.raises(ConfigError, match=r"latin1.toml: model: expected a UTF-8 text file \(TOML\)"):
        sa.load_model(path)
    with pytest.raises(sa.ParameterTypeError, match="^text: expected the TOML text"):
        sa.loads_model(b"[plant]")


# -- property tests of the parser ----------------------------------------------------------------

PROPERTY = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
_TOKENS = ["x[0]", "x[1]", "x[2]", "x", "[", "]", "(", ")", "+", "-", "*", "/", "^", "**", "1", "2.5", "1e3",
           "sin", "log", "pi", "foo", ",", " ", "@", "'", "1e999", "."]


@PROPERTY
@given(st.lists(st.sampled_from(_TOKENS), max_size=25))
def test_any_text_parses_or_is_refused_with_an_expression_error(tokens):
    x = cs.SX.sym("x", 2)
    try:
        out = parse("".join(tokens), x)
    except ExpressionError as exc:
        assert "\n" not in str(exc) and exc.parameter == "expression"
    else:
        assert isinstance(out, cs.SX) and out.shape == (1, 1)


# A random expression tree, printed with the parentheses the precedence rules need (and some
# that they do not), evaluates as the same tree evaluated in numpy.
_LEVEL = {"+": 1, "-": 1, "*": 2, "/": 2, "neg": 3, "^": 4}
_NP = {"sin": np.sin, "cos": np.cos, "tanh": np.tanh, "atan": np.arctan, "exp": np.exp, "abs": np.abs,
       "sqrt": np.sqrt, "log": np.log}
_leaves = st.one_of(st.sampled_from([("num", v) for v in (0.5, 1.0, 2.0, 3.0, 1.25)]),
                    st.sampled_from([("x", 0), ("x", 1)]))
_trees = st.recursive(_leaves, lambda sub: st.one_of(
    st.tuples(st.sampled_from(["+", "-", "*", "/"]), sub, sub),
    st.tuples(st.just("^"), sub, st.sampled_from([("num", 2.0), ("num", 3.0), ("neg", ("num", 1.0))])),
    st.tuples(st.just("neg"), sub),
    st.tuples(st.sampled_from(sorted(_NP)), sub)), max_leaves=12)


def _render(tree, extra) -> tuple[str, int]:
    """(text, precedence level) of a tree; ``extra`` draws whether to add a redundant pair."""
    op = tree[0]
    if op == "num":
        return repr(tree[1]), 5
    if op == "x":
        return f"x[{tree[1]}]", 5
    if op in _NP:
        return f"{op}({_render(tree[1], extra)[0]})", 5

    def child(sub, minimum):
        text, level = _render(sub, extra)
        return f"({text})" if level < minimum or extra() else text

    if op == "neg":
        return "-" + child(tree[1], 3), 3
    if op == "^":  # the base is an atom, the exponent a unary (right-associative)
        return f"{child(tree[1], 5)}^{child(tree[2], 3)}", 4
    level = _LEVEL[op]
    return f"{child(tree[1], level)} {op} {child(tree[2], level + 1)}", level


def _numpy(tree, x):
    op = tree[0]
    if op == "num":
        return np.float64(tree[1])
    if op == "x":
        return np.float64(x[tree[1]])
    if op in _NP:
        return _NP[op](_numpy(tree[1], x))
    if op == "neg":
        return -_numpy(tree[1], x)
    a, b = _numpy(tree[1], x), _numpy(tree[2], x)
    return {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "^": np.power}[op](a, b)


def _casadi(tree, x):
    """The tree built with Python's operators on CasADi symbols: the 'equivalent Python' basis."""
    op = tree[0]
    if op == "num":  # an SX constant: a Python float would raise on 1 / 0
        return cs.SX(tree[1])
    if op == "x":
        return x[tree[1]]
    if op in _NP:
        return FUNCTIONS[op](_casadi(tree[1], x))
    if op == "neg":
        return -_casadi(tree[1], x)
    a, b = _casadi(tree[1], x), _casadi(tree[2], x)
    return {"+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv, "^": operator.pow}[op](a, b)


@PROPERTY
@given(_trees, st.lists(st.booleans(), min_size=1, max_size=40))
def test_printed_trees_evaluate_as_the_tree(tree, coins):
    flips = iter(coins * 40)
    text, _ = _render(tree, lambda: next(flips))
    point = (0.7, -1.3)
    got = _value(text, x=point)
    # bit for bit the same formula written in Python on CasADi symbols
    xs = cs.SX.sym("x", 2)
    python = float(cs.Function("f", [xs], [cs.SX(_casadi(tree, xs))])(np.array(point)))
    assert got == python or (np.isnan(got) and np.isnan(python)), text
    # and numpy's value of the tree where it is finite (CasADi simplifies some graphs, e.g.
    # sqrt(x)^2 to x, so a nan of numpy may be a number here)
    with np.errstate(all="ignore"):
        expected = float(_numpy(tree, point))
    if np.isfinite(expected):
        # the same operations in the same order; libm and numpy may differ by an ulp per function
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-12), text
