"""The proof cache of ``symadapt check``: an unchanged check is answered from it, anything
else (another law, code, solver, an unreadable entry) is checked afresh."""

from __future__ import annotations

import functools

import pytest

import proofs_checks as pc
import symadapt as sa
from proofs_checks import cache as pcache

KW = dict(d=(1,), variants=(sa.Variant.CORRECTED,), quick=True, claims=["gain-25", "sector-5"], baselines=False,
          jobs=1)


def _rows(report):
    return [(r.claim, r.variant, r.d, r.verdict, r.expected, r.detail, r.seconds) for r in report.results]


def test_an_unchanged_check_is_answered_from_the_cache(tmp_path, monkeypatch):
    store = pc.ProofCache(tmp_path)
    first = pc.run_all(cache=store, **KW)
    assert first.ok and first.cached == 0 and len(first.results) >= 3
    assert len(list(tmp_path.glob("*.pickle"))) == len(first.results)

    def no_checking(*a, **k):
        raise AssertionError("a cached check ran again")

    monkeypatch.setattr(pc, "_check", no_checking)
    seen = []
    again = pc.run_all(cache=store, progress=lambda r, k, n: seen.append(k), **dict(KW, jobs=2))
    assert again.cached == len(again.results) and _rows(again) == _rows(first)
    assert seen == list(range(1, len(again.results) + 1))
    assert again.as_dict()["cached"] == again.cached


def test_another_law_code_or_solver_is_checked_afresh(tmp_path, monkeypatch):
    store = pc.ProofCache(tmp_path)
    pc.run_all(cache=store, **KW)
    other = functools.partial(sa.AdaptiveLaw, gain=sa.SingularityAvoidingGain(rho=0.4))
    rep = pc.run_all(cache=store, laws=other, **dict(KW, claims=["gain-25"]))
    assert rep.cached == 0 and rep.ok
    monkeypatch.setattr(pcache, "code_fingerprint", lambda: "edited")
    assert pc.run_all(cache=store, **KW).cached == 0
    monkeypatch.setattr(pcache, "solver_versions", lambda: ("z3 next",))
    assert pc.run_all(cache=store, **KW).cached == 0


def test_keys_name_the_law_graph_and_the_parameters():
    law = sa.AdaptiveLaw(1)
    base = pcache.key(("claim", "gain-25", "corrected", 1, True, None), pcache.law_identity(law))
    assert base == pcache.key(("claim", "gain-25", "corrected", 1, True, None), pcache.law_identity(sa.AdaptiveLaw(1)))
    assert base != pcache.key(("claim", "gain-25", "corrected", 1, True, 5000), pcache.law_identity(law))
    assert base != pcache.key(("claim", "gain-25", "corrected", 1, False, None), pcache.law_identity(law))
    assert base != pcache.key(("claim", "gain-25", "corrected", 1, True, None),
                              pcache.law_identity(sa.AdaptiveLaw(1, variant=sa.Variant.PRINTED)))
    assert base != pcache.key(("claim", "gain-25", "corrected", 1, True, None),
                              pcache.law_identity(sa.AdaptiveLaw(1, gain=sa.SingularityAvoidingGain(rho=0.4))))


def test_unreadable_entries_are_misses_and_inconclusive_results_are_not_stored(tmp_path):
    store = pc.ProofCache(tmp_path)
    first = pc.run_all(cache=store, **KW)
    for path in tmp_path.glob("*.pickle"):
        path.write_bytes(b"not a pickle")
    rep = pc.run_all(cache=store, **KW)
    assert rep.cached == 0 and _rows(rep)[0][:5] == _rows(first)[0][:5]
    assert pc.run_all(cache=store, **KW).cached == len(rep.results)  # rewritten
    r = first.results[0]
    unknown = pc.Result(claim=r.claim, equations=r.equations, statement=r.statement, variant=r.variant, d=r.d,
                        method=r.method, verdict=pc.Verdict.INCONCLUSIVE)
    assert store.put("0" * 64, unknown) is False and store.get("0" * 64) is None
    assert store.put("1" * 64, r) is True and store.get("1" * 64) == r
    assert store.get("2" * 64) is None


def test_cli_check_uses_the_cache_unless_told_not_to(tmp_path, monkeypatch, capsys):
    from symadapt.cli import main

    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path))
    args = ["check", "--quiet", "--d", "1", "--claim", "gain-25", "--variant", "corrected", "--jobs", "1"]
    assert main(args) == 0
    assert "proof cache" not in capsys.readouterr().out
    entries = sorted((tmp_path / "proofs").glob("*.pickle"))
    assert entries
    assert main(args) == 0
    out = capsys.readouterr().out
    assert f"{len(entries)} of {len(entries)} answered from the proof cache" in out and "PASS" in out
    for path in entries:
        path.unlink()
    assert main([*args, "--no-cache"]) == 0
    assert "proof cache" not in capsys.readouterr().out and not list((tmp_path / "proofs").glob("*.pickle"))


def test_a_cache_directory_refused_is_no_error(tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("")
    store = pc.ProofCache(blocked / "proofs")  # under a file: nothing can be written
    rep = pc.run_all(cache=store, **dict(KW, claims=["gain-25"]))
    assert rep.ok and rep.cached == 0


def test_check_help_names_the_option(capsys):
    from symadapt.cli import main

    with pytest.raises(SystemExit):
        main(["check", "--help"])
    assert "--no-cache" in capsys.readouterr().out


_LAW_SOURCE = '''
import symadapt as sa


class MyLaw(sa.AdaptiveLaw):
    """A law of a user's own module: its checks depend on this code."""

    def dead_zone_size(self, estimate, g):
        return super().dead_zone_size(estimate, g){tail}
'''


def test_the_code_of_a_law_outside_the_packages_is_part_of_the_key(tmp_path, monkeypatch):
    import importlib
    import sys

    monkeypatch.syspath_prepend(str(tmp_path))
    module = tmp_path / "my_proof_cache_law.py"
    keys = []
    for tail in ("", "  # the same graph, other code"):
        module.write_text(_LAW_SOURCE.replace("{tail}", tail))
        sys.modules.pop("my_proof_cache_law", None)
        importlib.invalidate_caches()
        law = importlib.import_module("my_proof_cache_law").MyLaw(1)
        identity = pcache.law_identity(law)
        assert identity is not None and any("class MyLaw" in part for part in identity)
        keys.append(pcache.key(("claim", "gain-25", "corrected", 1, True, None), identity))
    sys.modules.pop("my_proof_cache_law", None)
    assert keys[0] != keys[1]
    same_graph = pcache.law_identity(sa.AdaptiveLaw(1))
    assert law.casadi_function().serialize() == same_graph[2]  # only the code differs from the package's law


def test_a_law_without_readable_source_is_never_cached(tmp_path):
    Anonymous = type("Anonymous", (sa.AdaptiveLaw,), {})  # no source file to read
    assert pcache.law_identity(Anonymous(1)) is None
    store = pc.ProofCache(tmp_path)
    kw = dict(KW, claims=["gain-25"])
    first = pc.run_all(cache=store, laws=Anonymous, **kw)
    assert first.ok and first.cached == 0 and not list(tmp_path.glob("*.pickle"))
    assert pc.run_all(cache=store, laws=Anonymous, **kw).cached == 0


def test_an_entry_that_does_not_pickle_is_skipped(tmp_path):
    r = pc.run_all(cache=None, **dict(KW, claims=["gain-25"])).results[0]
    unpicklable = pc.Result(claim=r.claim, equations=r.equations, statement=r.statement, variant=r.variant, d=r.d,
                            method=r.method, verdict=r.verdict, counterexample={"f": lambda: 0})
    store = pc.ProofCache(tmp_path)
    assert store.put("3" * 64, unpicklable) is False
    assert list(tmp_path.iterdir()) == []
