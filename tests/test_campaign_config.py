"""Campaign configs: bad input is rejected before anything runs, naming the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from symadapt.campaign import (
    ConfigError,
    ConfigTypeError,
    load_config,
    loads_config,
)
from symadapt.registry import BASES, LAWS

ROOT = Path(__file__).resolve().parents[1]

BASE = """
[campaign]
runs = 4
steps = 60
[[plants]]
theta = [-0.5]
b = 4.0
[[scenarios]]
name = "s"
{scen}
[[laws]]
kind = "paper"
{laws}
"""


def cfg(scen="", laws="", head=None):
    text = BASE.format(scen=scen, laws=laws)
    if head is not None:
        text = text.replace("[campaign]\nruns = 4\nsteps = 60", head)
    return loads_config(text)


def test_example_config_loads_and_expands():
    c = load_config(ROOT / "examples" / "campaign.toml")
    assert len(c.plants) == 2 and len(c.scenarios) == 4  # G = [1, 3] x two initial estimates
    assert {s.G for s in c.scenarios} == {1.0, 3.0}
    assert c.plants[0].basis is BASES["paper"] and c.laws[0].kind is LAWS["paper"]
    assert len(c.cells) == 2 * 4 * len(c.laws)


def test_defaults_and_law_shorthand():
    c = loads_config(BASE.format(scen="", laws='[[laws]]\nkind = "rls"\nforgetting = 0.99\nlabel = "rls99"'))
    assert c.settings.runs == 4 and c.scenarios[0].amplitude == 0.5
    assert c.laws[1].opts == {"forgetting": 0.99, "label": "rls99"}


@pytest.mark.parametrize(
    "scen, laws, head, error, match",
    [
        (
            "colour = 1",
            "",
            None,
            ConfigError,
            r"scenarios\[0\]\.colour: expected one of the keys .* \(unknown key\)",
        ),
        ("G = 'big'", "", None, ConfigTypeError, r"scenarios\[0\]\.G: expected a number or a list"),
        ("G = [1.0, 'x']", "", None, ConfigTypeError, r"scenarios\[0\]\.G\[1\]: expected a number"),
        (
            "amplitude = -0.5",
            "",
            None,
            ConfigError,
            r"scenarios\[0\]\.amplitude: expected a non-negative number",
        ),
        (
            "initial = [1.5, 0.0, 0.0, 0.0]",
            "",
            None,
            ConfigError,
            r"scenarios\[0\]\.initial: expected a nonzero",
        ),
        (
            "initial = [1.5, 0.5, 0.0]",
            "",
            None,
            ConfigError,
            r"scenarios\[0\]\.initial: expected .* length d \+ 3 = 4",
        ),
        (
            "setpoints = [[5, 1.0]]",
            "",
            None,
            ConfigError,
            r"scenarios\[0\]\.setpoints: expected strictly ascending",
        ),
        (
            "setpoints = [[0, 1.0], [500, 2.0]]",
            "",
            None,
            ConfigError,
            r"campaign\.steps: expected a horizon covering",
        ),
        ("prbs_bits = 40", "", None, ConfigError, r"scenarios\[0\]\.prbs_bits: expected one of"),
        ("", '[[laws]]\nkind = "lms"', None, ConfigError, r"laws\[1\]\.kind: expected one of 'paper'"),
        (
            "",
            '[[laws]]\nkind = "rls"\nforgeting = 0.9',
            None,
            ConfigError,
            r"laws\[1\]\.forgeting: expected one of the",
        ),
        (
            "",
            '[[laws]]\nkind = "rls"\nforgetting = "0.9"',
            None,
            ConfigTypeError,
            r"laws\[1\]\.forgetting: expected a",
        ),
        (
            "",
            '[[laws]]\nkind = "rls"\nforgetting = 1.5',
            None,
            ConfigError,
            r"laws\[1\]\.forgetting: expected a "
            r"forgetting factor",
        ),
        (
            "",
            '[[laws]]\nkind = "projection"\nlower = [-1.0, 0.1]',
            None,
            ConfigError,
            r"laws\[1\]\.upper: expected the known parameter box .* \(missing bound\)",
        ),
        (
            "",
            '[[laws]]\nkind = "projection"\nlower = [-1.0, -1.0]\nupper = [1.0, 1.0]',
            None,
            ConfigError,
            r"laws\[1\]\.lower: expected a b interval .* not containing 0",
        ),
        (
            "",
            '[[laws]]\nkind = "paper"\nrho = 0.99',
            None,
            ConfigError,
            r"laws\[1\]\.rho: expected 0 < rho <",
        ),
        (
            "",
            '[[laws]]\nkind = "paper"\nlabel = "x"\ngamma_max = 2.5',
            None,
            ConfigError,
            r"laws\[1\]\.gamma_max: expected a number in the open interval \(0, 2\)",
        ),
        (
            "",
            '[[laws]]\nkind = "lqr-integral"\nmodel = "perfect"',
            None,
            ConfigError,
            r"laws\[1\]\.model: expected",
        ),
        ("", '[[laws]]\nkind = "paper"', None, ConfigError, r"laws: expected distinct labels"),
        (
            "",
            "",
            "[campaign]\nruns = 0\nsteps = 60",
            ConfigError,
            r"campaign\.runs: expected an integer >= 1",
        ),
        (
            "",
            "",
            "[campaign]\nruns = 2\nsteps = 60\ntail = 1.5",
            ConfigError,
            r"campaign\.tail: expected a fraction",
        ),
        ("", "", "[campaign]\nruns = true\nsteps = 60", ConfigTypeError, r"campaign\.runs: expected an integer"),
        (
            "",
            "",
            "[campaign]\nrunz = 3\nsteps = 60",
            ConfigError,
            r"campaign\.runz: expected one of the keys",
        ),
    ],
)
def test_bad_config_rejected(scen, laws, head, error, match):
    with pytest.raises(error, match=match):
        cfg(scen, laws, head)


def test_bad_plants_and_structure():
    with pytest.raises(ConfigError, match=r"plants\[0\]\.b: expected a nonzero control gain"):
        loads_config(BASE.format(scen="", laws="").replace("b = 4.0", "b = 0.0"))
    with pytest.raises(ConfigError, match=r"plants\[0\]\.theta: expected a list of 1 numbers"):
        loads_config(BASE.format(scen="", laws="").replace("theta = [-0.5]", "theta = [-0.5, 1.0]"))
    with pytest.raises(ConfigError, match=r"plants\[0\]\.b: expected a value \(required key missing\)"):
        loads_config(BASE.format(scen="", laws="").replace("b = 4.0", ""))
    with pytest.raises(ConfigError, match=r"plants\[0\]\.basis: expected one of 'paper', 'linear'"):
        loads_config(BASE.format(scen="", laws="").replace("b = 4.0", "b = 4.0\nbasis = 'cubic'"))
    with pytest.raises(ConfigError, match=r"laws: expected at least one entry"):
        loads_config("[[plants]]\ntheta = [1.0]\nb = 1.0\n[[scenarios]]\nname = 'a'\n")
    with pytest.raises(ConfigError, match=r"config\.extra: expected one of the keys"):
        loads_config(BASE.format(scen="", laws="") + "\n[extra]\na = 1\n")
    with pytest.raises(ConfigError, match="config: expected valid TOML"):
        loads_config("[[plants]\n")
    with pytest.raises(ConfigError, match="config: expected an existing TOML file"):
        load_config("/nonexistent/campaign.toml")


def test_law_options_checked_against_every_plant():
    # two poles for an N = 1 plant: rejected at load time, naming the option
    with pytest.raises(ConfigError, match=r"laws\[1\]\.poles: expected an array of shape \(1\)"):
        cfg("", '[[laws]]\nkind = "pole-placement"\npoles = [0.5, 0.2]')
    with pytest.raises(ConfigError, match=r"laws\[1\]\.poles: expected closed-loop poles inside the unit circle"):
        cfg("", '[[laws]]\nkind = "pole-placement"\npoles = [1.5]')
