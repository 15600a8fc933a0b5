"""docs/equations.md stays in sync with the claim registry."""

from __future__ import annotations

from pathlib import Path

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
