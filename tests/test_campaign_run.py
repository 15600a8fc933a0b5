"""Campaign runs: metrics, aggregates, executors (bitwise identical), CLI."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

import symadapt as sa
from symadapt import campaign as C
from symadapt._progress import Progress
from symadapt.campaign import ExecutorKind, loads_config
from symadapt.campaign.metrics import clopper_pearson, summarize
from symadapt.cli import main

SMALL = """
[campaign]
name = "small"
runs = 12
steps = 80
seed = 5
chunk_size = 12
[[plants]]
name = "p"
theta = [-0.5]
b = 4.0
[[scenarios]]
name = "s"
G = [1.0, 3.0]
[[laws]]
kind = "paper"
[[laws]]
kind = "rls"
[[laws]]
kind = "deadbeat"
"""


@pytest.fixture(scope="module")
def small():
    return loads_config(SMALL)


@pytest.fixture(scope="module")
def reference(small):
    return C.run(small)


def _same(a, b):
    assert a.runs.keys() == b.runs.keys()
    for k in a.runs:
        np.testing.assert_array_equal(a.runs[k], b.runs[k], err_msg=k)
    for cell in range(len(a.cells)):
        for k in ("norm_median", "abs_e_median"):
            np.testing.assert_array_equal(a.traces[cell][k], b.traces[cell][k])


def test_metrics_match_a_direct_simulation(small, reference):
    # cell order: plant x scenario x law; cell 0 = paper law on scenario G = 1
    plant = small.plants[0].build()
    spec = small.scenarios[0]
    r = 3
    sc = C.build_scenario(spec, small.settings.steps, small.settings.seed, 0, r)
    # the same run through the same compiled path, alone: the metrics must be exactly these
    res = sa.simulate_batch(plant, sa.AdaptiveLaw(1), sc, np.array(spec.initial)).run(0)
    i = np.flatnonzero((reference.runs["cell"] == 0) & (reference.runs["run"] == r))[0]
    assert reference.runs["rms_e"][i] == np.sqrt(np.mean(res.e[1:] ** 2))
    k0 = 81 - 16  # tail = 0.2 of 80 steps
    assert reference.runs["tail_max_e"][i] == np.max(np.abs(res.e[k0:]))
    assert reference.runs["min_abs_b"][i] == np.min(np.abs(res.b))
    assert reference.runs["V_increases"][i] == 0  # (27): V non-increasing when the bounds hold
    np.testing.assert_allclose(
        reference.runs["final_param_error"][i], np.hypot(res.theta[-1, 0] + 0.5, res.b[-1] - 4.0), rtol=1e-15
    )
    bound31 = res.eps[-1] + res.D[-1] * res.g[k0:]
    assert reference.runs["tail_ratio"][i] == np.max(np.abs(res.e[k0:]) / bound31)


def test_signals_are_common_random_numbers_and_bounded(small):
    spec = small.scenarios[1]
    a = C.build_scenario(spec, 80, 5, 1, 7)
    b = C.build_scenario(spec, 80, 5, 1, 7)
    c = C.build_scenario(spec, 80, 5, 1, 8)
    np.testing.assert_array_equal(a.v, b.v)
    assert not np.array_equal(a.v, c.v)
    assert set(np.unique(a.v)) == {-0.5, 0.5} and a.bounds_hold()


def test_aggregates_and_failure_rates(small, reference):
    cells = {c["law"]: c for c in reference.cells if c["scenario_index"] == 0}
    assert cells["paper"]["failures"] == 0 and cells["paper"]["n"] == 12
    # deadbeat designed on the initial estimates (theta 1.5, b 0.5) against (-0.5, 4): unstable
    assert cells["deadbeat"]["failure_rate"] == 1.0
    assert cells["deadbeat"]["failure_ci"][0] == pytest.approx(0.025 ** (1 / 12))
    assert np.isnan(cells["deadbeat"]["rms_e"]["median"])
    s = cells["paper"]["rms_e"]
    assert s["ci_low"] < s["mean"] < s["ci_high"] and s["median"] <= s["max"]


def test_clopper_pearson_and_summary():
    assert clopper_pearson(0, 10) == (0.0, pytest.approx(1 - 0.025**0.1))
    lo, hi = clopper_pearson(3, 10)
    from scipy.stats import binom

    # the exact interval: P(X >= 3 | lo) = 0.025 and P(X <= 3 | hi) = 0.025
    assert binom.sf(2, 10, lo) == pytest.approx(0.025) and binom.cdf(3, 10, hi) == pytest.approx(0.025)
    from symadapt.campaign.metrics import median_ci

    # textbook order statistics for n = 100: x_(40), x_(61); P(Binomial(100, 1/2) <= 39) <= 0.025
    assert median_ci(np.arange(1.0, 101.0)) == (40.0, 61.0)
    assert binom.cdf(39, 100, 0.5) <= 0.025 < binom.cdf(40, 100, 0.5)
    s = summarize(np.array([1.0, 2.0, 3.0, np.nan]))
    assert s["n"] == 3 and s["mean"] == 2.0 and s["median"] == 2.0
    assert s["ci_high"] - 2.0 == pytest.approx(4.302652729911275 / np.sqrt(3))  # t_{0.975, 2}


@pytest.mark.parametrize("n", [1, 2, 3, 8, 599, 600, 601, 1000, 1001])
def test_trace_medians_are_numpys_nanmedian(n):
    """The cells' median traces: np.nanmedian's numbers (NaN columns, all-NaN, infinities, -0)."""
    import warnings

    from symadapt.campaign.metrics import column_median

    rng = np.random.default_rng(n)
    a = rng.standard_normal((n, 19))  # columns in groups of MEDIAN_COLUMNS = 8: NaN in each group
    a[:, 11] = np.nan
    a[rng.random(n) < 0.3, 17] = np.nan
    a[:, 0] = np.nan
    a[: n // 2, 1] = np.nan
    a[:, 2] = np.inf
    a[: n // 2, 2] = -np.inf
    a[:, 3] = -0.0
    a[:, 4] = np.round(a[:, 4])  # ties
    a[rng.random(n) < 0.1, 5] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ref, got = np.nanmedian(a, axis=0), column_median(a)
        assert np.array_equal(column_median([a[: n // 3], a[n // 3:]]), got, equal_nan=True)  # blocks of rows
    num = ~np.isnan(ref)
    assert np.array_equal(ref, got, equal_nan=True) and np.array_equal(np.signbit(ref[num]), np.signbit(got[num]))


@pytest.mark.slow
def test_bitwise_identical_across_chunking_threads_processes(small, reference):
    for chunk in (1, 5):
        _same(reference, C.run(C.with_settings(small, chunk_size=chunk)))
    with C.make_executor(ExecutorKind.THREAD, workers=2) as ex:
        _same(reference, C.run(C.with_settings(small, chunk_size=4), executor=ex))
    with C.make_executor(ExecutorKind.PROCESS, workers=2) as ex:
        _same(reference, C.run(C.with_settings(small, chunk_size=5), executor=ex))


def test_bitwise_identical_on_dask_local_cluster(small, reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        with distributed.Client(cluster) as client:
            with C.make_executor(ExecutorKind.DASK, scheduler=cluster.scheduler_address) as ex:
                _same(reference, C.run(C.with_settings(small, chunk_size=7), executor=ex))
            assert client.scheduler_info()["address"].startswith("tcp://127.0.0.1")
            # the command line reaches the same scheduler through --scheduler ADDRESS
            path = tmp_path / "c.toml"
            path.write_text(SMALL.replace("runs = 12", "runs = 3"))
            code = main(["campaign", str(path), "--scheduler", cluster.scheduler_address, "--out",
                         str(tmp_path / "out"), "--no-plots", "--no-progress"])
            assert code == 0 and (tmp_path / "out" / "cells.csv").exists()


def test_progress_bar_writes_to_stream():
    stream = io.StringIO()
    bar = Progress(3, label="campaign", unit="tasks", stream=stream)
    for _ in range(3):
        bar.add()
    out = stream.getvalue()
    assert "3/3 tasks" in out and out.endswith("\n") and "#" * 30 in out


def test_campaign_cli(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text(SMALL.replace("runs = 12", "runs = 3"))
    out = tmp_path / "out"
    code = main(
        [
            "campaign",
            str(path),
            "--executor",
            "serial",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "s.json"),
            "--no-progress",
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "rms_e median" in text and "deadbeat" in text and "s[G=3]" in text
    for name in ("runs.csv", "cells.csv", "summary.json", "error_distribution.png", "estimate_norm.png"):
        assert (out / name).stat().st_size > 0
    doc = json.loads((tmp_path / "s.json").read_text())
    assert len(doc["cells"]) == 6 and doc["cells"][0]["law"] == "paper"
    assert len((out / "runs.csv").read_text().splitlines()) == 1 + 6 * 3


def test_campaign_cli_rejects_bad_config(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(SMALL.replace('kind = "rls"', 'kind = "rls"\nlambda = 0.9'))
    assert main(["campaign", str(path), "--executor", "serial"]) == 2
    assert "laws[1].lambda: expected one of the keys" in capsys.readouterr().err


@pytest.mark.slow
def test_compare_cli_lists_every_law(tmp_path, capsys):
    code = main(
        [
            "compare",
            "--runs",
            "2",
            "--steps",
            "60",
            "--executor",
            "serial",
            "--no-plots",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    for label in (
        "paper",
        "paper-fixed-gain",
        "gradient",
        "dead-zone",
        "sigma-mod",
        "projection",
        "rls",
        "rls-forget",
        "pole-placement",
        "lqr-integral",
        "deadbeat",
        "lqr-oracle",
    ):
        assert f"\n{label} " in text
    assert "b=-4/wrong-sign-b0" in text


def test_gamma_policy_matters_when_b_must_shrink():
    # plant b = 0.2, initial b = 4: with a fixed gamma the estimate b_t comes within 1e-3 of
    # the singularity (huge u); the singularity-avoiding policy (25) keeps |b_t| >= rho |b_{t-1}|
    from symadapt.campaign import LawSpec, PlantSpec, ScenarioSpec
    from symadapt.registry import BASES, LAWS

    p = PlantSpec(name="small-b", basis=BASES["paper"], theta=(-0.5,), b=0.2)
    s = ScenarioSpec(name="s", initial=(1.5, 4.0, 0.0, 0.0))
    plant = p.build()
    scs = [C.build_scenario(s, 300, 0, 0, r) for r in range(40)]
    out = {}
    for kind in (LAWS["paper"], LAWS["paper-fixed-gain"]):
        law = C.build_law(LawSpec(kind), p, s)
        out[kind] = sa.simulate_batch(plant, law, scs, np.array(s.initial))
    safe, fixed = out[LAWS["paper"]], out[LAWS["paper-fixed-gain"]]
    b = np.abs(safe.estimate[:, :, 1])
    assert np.all(b[:, 1:] >= 0.5 * b[:, :-1])  # rho = 0.5 (default policy)
    assert np.any(safe.gamma[:, 1:] != 1.0)  # the policy acted
    assert b.min() > 10 * np.abs(fixed.estimate[:, :, 1]).min()
    assert np.abs(safe.u).max() < np.abs(fixed.u).max() / 5


def test_scenario_batch_rows_equal_single_scenarios(small):
    spec = small.scenarios[1]
    batch = C.build_scenarios(spec, 80, 5, 1, 3, 9)
    for j in range(6):
        one = C.build_scenario(spec, 80, 5, 1, 3 + j)
        for k in ("ystar", "v", "Delta", "g"):
            np.testing.assert_array_equal(getattr(batch, k)[j], getattr(one, k))
    assert batch.eps_bound[0] == 0.5 and batch.D_bound[0] == 1.0


@pytest.mark.slow
def test_campaign_with_other_bases_d2():
    # a linear ARX plant with N = 2 (d = 2) and a polynomial plant (N = 1, degree 2): every law
    # kind builds and runs; the oracle LQR design tracks, RLS carries a 3 x 3 covariance
    cfg = loads_config("""
[campaign]
runs = 4
steps = 120
[[plants]]
name = "arx2"
basis = "linear"
N = 2
theta = [0.5, -0.2]
b = 1.0
[[plants]]
name = "poly2"
basis = "polynomial"
degree = 2
theta = [0.3, -0.05]
b = -2.0
[[scenarios]]
name = "s"
amplitude = 0.1
delta_max = 0.1
initial = [0.0, 0.0, 1.0, 0.0, 0.0]
[[laws]]
kind = "paper"
[[laws]]
kind = "rls"
[[laws]]
kind = "projection"
box_margin = 1.0
[[laws]]
kind = "lqr-integral"
model = "true"
""")
    res = C.run(cfg)
    by = {(c["plant"], c["law"]): c for c in res.cells}
    assert by[("arx2", "paper")]["failures"] == 0 and by[("arx2", "rls")]["failures"] == 0
    assert by[("arx2", "lqr-integral")]["failures"] == 0
    assert by[("arx2", "lqr-integral")]["tail_max_e"]["max"] < 1.0
    law = C.build_law(cfg.laws[1], cfg.plants[0], cfg.scenarios[0])
    assert law.n_estimate == 2 + 3 + 6


def test_a_law_kind_registered_here_runs_in_a_campaign():
    # the registry is open: a kind registered by the user (here, in this test only) is a
    # campaign law kind at once, its option schema checks the file, and it runs
    from symadapt.baselines.laws import NormalizedGradient
    from symadapt.campaign import ConfigError, ConfigTypeError
    from symadapt.gain import FixedGain
    from symadapt.registry import LAWS, Option

    def build(ctx, gamma):
        return NormalizedGradient(ctx.d, gain=FixedGain(gamma))

    text = SMALL.split("[[laws]]")[0] + """
[[laws]]
kind = "my-gradient"
[[laws]]
kind = "my-gradient"
gamma = 0.5
label = "mine-0.5"
[[laws]]
kind = "gradient"
gamma = 0.7
"""
    kind = LAWS.register("my-gradient", build, options=(Option("gamma", float, 0.7, "the fixed gain"),),
                         help="a normalized gradient registered by a test")
    try:
        cfg = loads_config(text)
        assert cfg.laws[0].kind is kind and cfg.laws[0].label == "my-gradient"
        assert cfg.laws[1].opts == {"gamma": 0.5, "label": "mine-0.5"}
        res = C.run(cfg)
        # the same law as the built-in gradient with gamma 0.7: the same runs, bit for bit
        mine, builtin = (res.runs["cell"] % 3 == 0), (res.runs["cell"] % 3 == 2)
        for k in ("rms_e", "max_norm", "diverged"):
            np.testing.assert_array_equal(res.runs[k][mine], res.runs[k][builtin], err_msg=k)
        assert not np.array_equal(res.runs["rms_e"][res.runs["cell"] % 3 == 1], res.runs["rms_e"][mine])
        assert "mine-0.5" in res.table()
        keys = "du_max, gamma, kind, label, u_limits"
        with pytest.raises(ConfigError, match=rf"laws\[0\]\.sigma: expected one of the keys {keys}"):
            loads_config(text.replace('kind = "my-gradient"\n', 'kind = "my-gradient"\nsigma = 0.1\n', 1))
        with pytest.raises(ConfigTypeError, match=r"laws\[1\]\.gamma: expected a number"):
            loads_config(text.replace("gamma = 0.5", 'gamma = "fast"'))
        with pytest.raises(ConfigError, match=r"laws\[1\]\.gamma: expected a number in the open interval"):
            loads_config(text.replace("gamma = 0.5", "gamma = 2.5"))
    finally:
        del LAWS.kinds["my-gradient"]
    with pytest.raises(ConfigError, match=r"laws\[0\]\.kind: expected one of 'paper'"):
        loads_config(text)


def test_a_law_with_actuator_limits_runs_as_simulate_with_them():
    """[[laws]] u_limits / du_max: the cell's runs are simulate's runs with the same limits."""
    cfg = loads_config(SMALL.replace('[[laws]]\nkind = "rls"\n[[laws]]\nkind = "deadbeat"\n',
                                     '[[laws]]\nkind = "paper"\nlabel = "saturated"\nu_limits = [-0.4, 0.4]\n'
                                     'du_max = 0.2\n'))
    assert cfg.laws[1].limits == sa.ActuatorLimits(-0.4, 0.4, 0.2)
    assert cfg.laws[1].opts == {"label": "saturated", "u_limits": [-0.4, 0.4], "du_max": 0.2}
    out = C.run(cfg)
    plant, spec = cfg.plants[0].build(), cfg.scenarios[0]
    sc = C.build_scenario(spec, cfg.settings.steps, cfg.settings.seed, 0, 2)
    res = sa.simulate(plant, sa.AdaptiveLaw(1), sc, np.array(spec.initial), u_limits=(-0.4, 0.4), du_max=0.2)
    i = np.flatnonzero((out.runs["cell"] == 1) & (out.runs["run"] == 2))[0]
    assert out.runs["max_abs_u"][i] == np.max(np.abs(res.u)) <= 0.4
    assert out.runs["rms_e"][i] == np.sqrt(np.mean(res.e[1:] ** 2))
    free = np.flatnonzero(out.runs["cell"] == 0)
    assert np.max(out.runs["max_abs_u"][free]) > 0.4  # the unlimited law goes beyond


@pytest.mark.parametrize("extra, key", [("u_limits = [0.4, -0.4]", "laws[2].u_limits"),
                                        ("u_limits = [0.4]", "laws[2].u_limits"),
                                        ("du_max = -1.0", "laws[2].du_max"),
                                        ('du_max = "fast"', "laws[2].du_max")])
def test_bad_actuator_limits_name_the_key(extra, key):
    with pytest.raises((C.ConfigError, C.ConfigTypeError)) as exc:
        loads_config(SMALL + extra + "\n")
    assert exc.value.parameter == key
