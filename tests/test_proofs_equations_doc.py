"""docs/equations.md stays in sync with the claim registry."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from proofs_checks import docs
from proofs_checks.claims import CLAIMS, NOT_CHECKED
from proofs_checks.evidence import Verdict

DOC = Path(__file__).resolve().parent.parent / "docs" / "equations.md"


def test_every_equation_is_mapped_to_its_registered_checks():
    parsed = docs.parse(DOC.read_text())
    assert list(parsed) == [f"({k})" for k in range(1, 36)]
    for eq, ids in parsed.items():
        assert ids == docs.claims_for(eq), f"{eq}: doc lists {ids}, registry {docs.claims_for(eq)}"
        if not ids:
            assert eq in NOT_CHECKED, f"{eq} has no check and no reason"


def test_every_claim_appears_with_a_measured_verdict():
    text = DOC.read_text()
    verdicts = tuple(v.value for v in Verdict)
    for c in CLAIMS:
        assert f"`{c.id}`" in text, c.id
        assert any(f"{c.id}: {v}" in text for v in verdicts), f"no measured verdict for {c.id}"


def test_parse_detects_a_stale_row():
    stale = DOC.read_text().replace("`lemma-b`", "`lemma-a`", 1)
    parsed = docs.parse(stale)
    assert parsed["(29)"] != docs.claims_for("(29)")


# -- the "what" column typeset: the ASCII descriptions as inline TeX ------------------------
_ASCII_MATH = re.compile(r"_|\^|<=|>=|!=|->|\||\b(?:" + "|".join(docs._GREEK) + r"|ebar|sqrt)\b")
_KNOWN_TEX = {"\\le", "\\ge", "\\ne", "\\to", "\\lvert", "\\rvert", "\\lVert", "\\rVert", "\\hat", "\\tilde",
              "\\bar", "\\mathrm", "\\operatorname", "\\infty", *docs._GREEK.values(), *docs._FUNCTIONS.values()}


def _pieces(cell: str) -> tuple[str, list[str]]:
    """The text of a converted cell outside its math, and its math pieces."""
    parts = cell.split("$")
    assert len(parts) % 2 == 1, f"unpaired $ in {cell!r}"
    return "".join(parts[0::2]), parts[1::2]


@pytest.mark.parametrize("eq", list(docs.EQUATIONS))
def test_what_column_math_is_typeset_tex(eq):
    """Every description: no ASCII math left in its text, and each math piece well-formed TeX of
    known commands (braces balanced, every bar opened and closed)."""
    text, maths = _pieces(docs.math_markup(docs.EQUATIONS[eq][0]))
    assert not _ASCII_MATH.search(text), f"{eq}: ASCII math left in the text {text!r}"
    for tex in maths:
        assert tex and tex == tex.strip(), f"{eq}: empty or padded math {tex!r}"
        depth = 0
        for ch in tex:
            depth += {"{": 1, "}": -1}.get(ch, 0)
            assert depth >= 0, f"{eq}: unbalanced braces in {tex!r}"
        assert depth == 0, f"{eq}: unbalanced braces in {tex!r}"
        assert tex.count("\\lvert") == tex.count("\\rvert") and tex.count("\\lVert") == tex.count("\\rVert"), tex
        assert "|" not in tex and "*" not in tex.replace("^{*}", ""), f"{eq}: ASCII left in {tex!r}"
        unknown = set(re.findall(r"\\[A-Za-z]+", tex)) - _KNOWN_TEX
        assert not unknown, f"{eq}: {unknown} in {tex!r}"


@pytest.mark.parametrize("ascii_text, tex", [
    ("plant y_t = f(x_{t-1}) + b u_{t-1} + v_t", "plant $y_{t} = f(x_{t-1}) + b u_{t-1} + v_{t}$"),
    ("model f^(x, theta) = theta^T phi(x)", "model $\\hat{f}(x, \\theta) = \\theta^{T} \\phi(x)$"),
    ("sector bound ||phi|| <= k1||x|| + k0 (A1)",
     "sector bound $\\lVert \\phi\\rVert \\le k_{1}\\lVert x\\rVert + k_{0}$ (A1)"),
    ("b_t != 0 (exact, and in IEEE binary64/binary32)", "$b_{t} \\ne 0$ (exact, and in IEEE binary64/binary32)"),
    ("certainty-equivalence control (guarded at b_t = 0)", "certainty-equivalence control (guarded at $b_{t} = 0$)"),
    ("w_t = [chi sign ebar, g, 1]", "$w_{t} = [\\chi \\operatorname{sign} \\bar e, g, 1]$"),
    ("V_t = ||theta~0 - theta~0(t)||^2",
     "$V_{t} = \\lVert \\tilde{\\theta}_{0} - \\tilde{\\theta}_{0}(t)\\rVert ^2$"),
    ("ultimate bound (well-posed: limsup(|e_t| - eps_inf - D_inf g_t) <= 0), from (35)",
     "ultimate bound (well-posed: $\\limsup(\\lvert e_{t}\\rvert - \\varepsilon_{\\infty} - D_{\\infty} g_{t})"
     " \\le 0$), from (35)"),
    ("|u| linearly bounded (coefficient 1/|b| on max|y|)",
     "$\\lvert u\\rvert$ linearly bounded (coefficient $1/\\lvert b\\rvert$ on $\\max\\lvert y\\rvert$)"),
    ("f0 -> 0 (not proved here: needs the Key Technical Lemma)",
     "$f_{0} \\to 0$ (not proved here: needs the Key Technical Lemma)"),
    # notation the descriptions may use: sqrt(...) braced, a function name followed by ":" is a word
    ("gain sqrt(1 + ||w_t||^2) >= rho", "gain $\\sqrt{1 + \\lVert w_{t}\\rVert ^2} \\ge \\rho$"),
    ("the sign: kappa_{t-1} >= 0", "the sign: $\\kappa_{t-1} \\ge 0$"),
])
def test_math_markup(ascii_text, tex):
    assert docs.math_markup(ascii_text) == tex


def test_what_column_on_the_page_is_the_typeset_description():
    """docs/equations.md shows each description as math_markup makes it (regenerated when either changes)."""
    rows = {}
    for line in DOC.read_text().splitlines():
        if line.startswith("| ("):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            rows[cells[0]] = cells[1].replace("\\|", "|")
    assert rows == {eq: docs.math_markup(what) for eq, (what, _) in docs.EQUATIONS.items()}
