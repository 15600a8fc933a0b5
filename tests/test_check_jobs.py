"""``symadapt check`` over a process pool: the same report, in the same order, whatever --jobs."""

from __future__ import annotations

import pytest

import proofs_checks as pc
import symadapt as sa


def _rows(report):
    return [(r.claim, r.variant, r.d, r.verdict, r.expected) for r in report.results]


def test_the_report_does_not_depend_on_the_job_count():
    kw = dict(d=(1, 2), variants=(sa.Variant.CORRECTED, sa.Variant.PRINTED_DEAD_ZONE), quick=True,
              claims=["lyapunov-27a", "lyapunov-28", "gain-25", "sector-5", "projection-20"])
    seen = []
    one = pc.run_all(jobs=1, **kw)
    two = pc.run_all(jobs=2, progress=lambda r, k, n: seen.append((k, n)), **kw)
    failed = [(r.claim, r.variant, r.d, r.verdict.value, r.detail) for r in one.failures() + two.failures()]
    assert one.ok and two.ok, failed
    assert _rows(one) == _rows(two)
    assert [k for k, _ in seen] == list(range(1, len(two.results) + 1)) and {n for _, n in seen} == {len(two.results)}
    assert any(r.variant.startswith("basis") for r in two.results)  # the extra sector checks ran in the pool


def test_bad_jobs_name_the_parameter(capsys):
    from symadapt.cli import main

    with pytest.raises(sa.ValidationError, match="jobs: expected an integer >= 1"):
        pc.run_all(jobs=0, claims=["gain-25"])
    with pytest.raises(SystemExit) as exc:
        main(["check", "--jobs", "none"])
    assert exc.value.code == 2 and "--jobs: expected an integer >= 1" in capsys.readouterr().err
