"""The benchmarks' own baselines and a small run of the scenario benchmark (the timings
themselves live in benchmarks/, not here)."""

from __future__ import annotations

import json

import numpy as np

import symadapt as sa


def test_scenario_benchmark_runs_small_and_checks_its_baseline(tmp_path, monkeypatch, capsys):
    from benchmarks import bench_scenarios

    monkeypatch.setattr(bench_scenarios, "OUT", tmp_path)
    assert bench_scenarios.main(["--seeds", "40", "--steps", "60", "--calls", "8", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "bit for bit (64 seeds): yes" in out and "paper_scenarios(40, steps=60)" in out
    doc = json.loads((tmp_path / "scenarios.json").read_text())
    assert doc["bit_for_bit"] is True and doc["machine"]["cpu"]
    assert {r["path"] for r in doc["rows"]} == {"plain construction", "paper_scenario", "paper_scenarios",
                                                  "simulate_batch metrics (1 thread)"}
    assert (tmp_path / "scenarios.csv").exists() and (tmp_path / "scenarios.png").exists()


def test_scenario_benchmark_baseline_is_the_section5_construction():
    from benchmarks import bench_scenarios

    for seed in (0, 3, 2**40 + 1):
        plain, ours = bench_scenarios.plain_scenario(seed, 45), sa.paper_scenario(seed=seed, steps=45)
        for k in ("ystar", "v", "Delta", "g"):
            assert np.array_equal(getattr(plain, k).view(np.uint64), getattr(ours, k).view(np.uint64)), k


def test_scenario_benchmark_reports_a_mismatch(tmp_path, monkeypatch):
    from benchmarks import bench_scenarios

    real = bench_scenarios.plain_scenario
    monkeypatch.setattr(bench_scenarios, "OUT", tmp_path)
    monkeypatch.setattr(bench_scenarios, "plain_scenario",
                        lambda seed, steps: real(seed + 1, steps))  # a different stream than paper_scenarios'
    assert bench_scenarios.main(["--seeds", "20", "--steps", "30", "--calls", "4", "--repeat", "1"]) == 1
    assert json.loads((tmp_path / "scenarios.json").read_text())["bit_for_bit"] is False


def test_machine_description_names_the_cpu():
    from benchmarks import machine

    d = machine.info()
    assert d["cpu"] and d["cores"] >= 1 and machine.cpu_name() in machine.describe()
    cpu, wall = machine.cpu_seconds(lambda: sum(i * i for i in range(200_000)))
    assert cpu > 0 and wall > 0


_SMALL_CHECK = ["--claim", "gain-25", "--d", "1", "--variant", "corrected", "--jobs", "1"]


def test_check_benchmark_runs_small_and_the_warm_run_is_cached(tmp_path, capsys):
    from benchmarks import bench_check

    assert bench_check.main([*_SMALL_CHECK, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "0 of 1 from the cache" in out and "1 of 1 from the cache" in out and "not evaluated (a subset)" in out
    doc = json.loads((tmp_path / "check.json").read_text())
    assert doc["warm_equals_cold"] and doc["warm_all_cached"] and doc["machine"]["cpu"]
    assert doc["runs"]["cold"]["cached"] == 0 and doc["runs"]["warm"]["cached"] == doc["runs"]["warm"]["checks"] == 1
    assert not any(t["evaluated"] for t in doc["targets"])


def test_check_benchmark_fails_when_the_warm_run_is_not_cached(tmp_path, monkeypatch):
    from benchmarks import bench_check

    real, calls = bench_check._run, []

    def second_afresh(args, cache_dir, json_path):
        calls.append(args)
        return real([*args, "--no-cache"] if len(calls) == 2 else args, cache_dir, json_path)

    monkeypatch.setattr(bench_check, "_run", second_afresh)
    assert bench_check.main([*_SMALL_CHECK, "--out", str(tmp_path)]) == 1
    assert json.loads((tmp_path / "check.json").read_text())["warm_all_cached"] is False
