"""Pieces that were repeated by hand, each written once: a law copied without its caches
(``EstimatorLaw.copy_with``), the declared rho with its fallback (``gain.declared_rho``), the
seed check (``_validate.seed``) and the key of compiled Functions (``function_key``)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import symadapt as sa
from symadapt import _validate
from symadapt._compiled.cache import function_key
from symadapt.controller import closed_loop
from symadapt.gain import declared_rho
from symadapt.law import with_gain

ROOT = Path(__file__).resolve().parent.parent


def test_copy_with_rebuilds_the_law_from_the_copy():
    law = sa.AdaptiveLaw(1, gain=sa.FixedGain(0.5))
    own = law.casadi_function()
    twin = law.copy_with(d=3)
    assert type(twin) is type(law) and twin.d == 3 and law.d == 1
    assert twin.casadi_function().size1_in(1) == 4 and twin.n_estimate == 6  # chi of length d + 1
    assert law.casadi_function() is own  # the law keeps its own caches
    est, chi = [0.5, 2.0, 0.3, 0.1], [1.0, 0.5]
    # with another gain: the copy's step is the law's own code with that gain
    other = law.copy_with(gain=sa.FixedGain(1.0))
    assert other.step(est, chi, 2.0, 3.0).gamma == 1.0 and law.step(est, chi, 2.0, 3.0).gamma == 0.5
    assert repr(with_gain(law, sa.FixedGain(1.0))) == repr(other)
    np.testing.assert_array_equal(with_gain(law, sa.FixedGain(1.0)).step(est, chi, 2.0, 3.0).estimate,
                                  other.step(est, chi, 2.0, 3.0).estimate)


def test_copy_with_refuses_an_unknown_attribute():
    with pytest.raises(sa.ValidationError, match="gian: expected an attribute of AdaptiveLaw, received an unknown"):
        sa.AdaptiveLaw(1).copy_with(gian=sa.FixedGain(1.0))


def test_dimension_free_checks_use_the_public_copy():
    from proofs_checks.dimfree import at_dimension

    law = sa.AdaptiveLaw(2)
    at3 = at_dimension(law, 3)
    assert repr(at3) == repr(law.copy_with(d=3)) and at3.casadi_function().size1_in(0) == 6
    assert at_dimension(law, 2) is law


def test_proofs_checks_import_no_private_name_of_symadapt():
    """Private modules may be imported whole; a private name inside a module may not."""
    offenders = []
    for path in sorted((ROOT / "proofs_checks").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("symadapt"):
                for alias in node.names:
                    if alias.name.startswith("_") and not (ROOT / (node.module.replace(".", "/") + "/" + alias.name
                                                                   + ".py")).exists():
                        offenders.append(f"{path.name}: {node.module}.{alias.name}")
    assert offenders == []


def test_declared_rho_and_its_fallback():
    avoid = sa.SingularityAvoidingGain(rho=0.25)
    assert declared_rho(avoid) == 0.25 and declared_rho(sa.AdaptiveLaw(1, gain=avoid)) == 0.25
    assert declared_rho(sa.FixedGain(1.0)) == 0.0 and declared_rho(None) == 0.0
    assert declared_rho(sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0)), default=sa.SingularityAvoidingGain.rho) == 0.5
    from types import SimpleNamespace

    no_gain = SimpleNamespace(d=1)  # a law without a gain policy declares nothing
    assert declared_rho(no_gain, default=0.125) == 0.125 and declared_rho(no_gain) == 0.0
    assert type(declared_rho(sa.SingularityAvoidingGain())) is float


@pytest.mark.parametrize("bad", [-1, True, 1.0, "3", np.bool_(False)])
def test_every_seed_is_checked_the_same_way(bad):
    from symadapt import signals

    message = "seed: expected a non-negative integer, received"
    for call in (lambda: _validate.seed("seed", bad), lambda: signals.prbs(10, seed=bad),
                 lambda: signals.uniform(10, seed=bad), lambda: sa.paper_scenarios([0, bad])):
        with pytest.raises(sa.ValidationError, match=message):
            call()


def test_integer_seeds_of_every_kind_give_the_same_signals():
    from symadapt import signals

    assert _validate.seed("seed", np.int64(7)) == 7 and type(_validate.seed("seed", np.uint8(7))) is int
    np.testing.assert_array_equal(signals.prbs(20, seed=np.int32(4)), signals.prbs(20, seed=4))
    np.testing.assert_array_equal(sa.paper_scenarios([np.int64(2)], steps=10).v, sa.paper_scenarios([2], steps=10).v)


def test_function_key_is_the_key_of_a_loop():
    ex = sa.paper_example()
    cl = closed_loop(ex.plant, ex.law)
    assert cl.key == function_key(cl.step_function, cl.init_function)
    assert function_key(cl.init_function, cl.step_function) != cl.key  # the order is part of the key
    other = closed_loop(ex.plant, sa.AdaptiveLaw(1, gain=sa.FixedGain(0.5)))
    assert other.key != cl.key and len(cl.key) == 64
