"""No guessed first estimate on recorded data: a least-squares fit on the first samples, and a
warning when the data do not determine it or a given b_0 has the other sign."""

from __future__ import annotations

import json
import warnings

import casadi as cs
import numpy as np
import pytest

import symadapt as sa
from symadapt.cli import main

THETA, B = (0.6, 0.25), -1.3


def _basis():
    return sa.Basis.from_callable(lambda x: [cs.sin(x[0]), x[1] / (1 + x[1] ** 2)], N=2, name="sinrat")


def _log(T=400, noise=0.0, seed=3, u=None):
    """y_{t+1} = 0.6 sin y_t + 0.25 y_{t-1} / (1 + y_{t-1}^2) - 1.3 u_t + v_{t+1}: the issue's plant."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1, 1, T + 1) if u is None else u
    y = np.zeros(T + 1)
    for t in range(T):
        y1 = y[t - 1] if t >= 1 else 0.0
        y[t + 1] = THETA[0] * np.sin(y[t]) + THETA[1] * y1 / (1 + y1**2) + B * u[t] + noise * rng.uniform(-1, 1)
    return y, u, np.ones(T + 1)


def test_the_fit_recovers_a_noise_free_plant_from_the_default_samples():
    y, u, _ = _log()
    fit = sa.initial_from_data(_basis(), y, u)
    assert fit.informative and fit.reason == "" and fit.samples == 30  # 10 (d + 1)
    np.testing.assert_allclose(fit.estimate, [*THETA, B, 0.0, 0.0], atol=1e-10)
    assert sa.initial_from_data(_basis(), y, u, samples=5).samples == 5


def test_estimate_offline_without_initial_starts_from_the_fit_bit_for_bit():
    y, u, g = _log(noise=0.05)
    law = sa.AdaptiveLaw(2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sa.InitialEstimateWarning)
        auto = sa.estimate_offline(_basis(), law, y, u, g)
        fit = sa.initial_from_data(_basis(), y, u)
        given = sa.estimate_offline(_basis(), law, y, u, g, fit.estimate)
    np.testing.assert_array_equal(auto.estimate, given.estimate)
    assert auto.b[0] < 0 and abs(auto.b[0] - B) < 0.1


def test_a_given_b0_of_the_wrong_sign_is_warned_about():
    y, u, g = _log(noise=0.05)
    wrong = r"b_0 = 1 has the opposite sign of the least-squares fit b = -1\.3"
    with pytest.warns(sa.InitialEstimateWarning, match=wrong):
        sa.estimate_offline(_basis(), sa.AdaptiveLaw(2), y, u, g, [0.0, 0.0, 1.0, 0.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", sa.InitialEstimateWarning)
        sa.estimate_offline(_basis(), sa.AdaptiveLaw(2), y, u, g, [0.0, 0.0, -1.0, 0.0, 0.0])  # right sign: silent


@pytest.mark.parametrize("case, reason", [
    ("no input", r"rank 0 < 3"),
    ("constant input", r"rank 1 < 3"),
    ("noise only", r"within two standard errors"),
])
def test_uninformative_samples_fall_back_with_a_warning(case, reason):
    T = 200
    if case == "no input":
        y, u = np.zeros(T + 1), np.zeros(T + 1)
    elif case == "constant input":
        y, u = np.zeros(T + 1), np.ones(T + 1)  # chi = [0, 0, 1]: phi(x) stays 0 with y = 0
    else:  # y is noise, u has no effect (b = 0): the fitted b is not told from 0
        rng = np.random.default_rng(0)
        y, u = rng.uniform(-1, 1, T + 1) * 1e-3, rng.uniform(-1, 1, T + 1)
    fit = sa.initial_from_data(_basis(), y, u)
    assert not fit.informative and fit.reason
    assert fit.estimate.tolist() == [0.0, 0.0, 1.0, 0.0, 0.0]
    with pytest.warns(sa.InitialEstimateWarning, match=reason + r".*starting from theta = 0, b = 1"):
        r = sa.estimate_offline(_basis(), sa.AdaptiveLaw(2), y, u, np.ones(T + 1))
    assert r.estimate[0].tolist() == [0.0, 0.0, 1.0, 0.0, 0.0]


@pytest.mark.parametrize("samples, error", [(0, sa.ValidationError), (10_000, sa.ValidationError),
                                            (2.5, sa.ParameterTypeError), (True, sa.ParameterTypeError)])
def test_bad_samples_name_the_parameter(samples, error):
    y, u, _ = _log(T=50)
    with pytest.raises(error) as exc:
        sa.initial_from_data(_basis(), y, u, samples=samples)
    assert exc.value.parameter == "samples"


def test_estimate_command_fits_the_first_estimate_and_warns_on_a_wrong_sign(tmp_path, capsys):
    y, u, g = _log(noise=0.05)
    data = tmp_path / "log.csv"
    np.savetxt(data, np.column_stack([y, u, g]), delimiter=",", header="y,u,g", comments="")
    assert main(["estimate", str(data), "--basis", "linear:2", "--out", str(tmp_path / "a"), "--no-plots"]) == 0
    captured = capsys.readouterr()
    assert "warning" not in captured.err
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["initial"]["source"] == "least squares on the first 30 samples"
    lin = sa.initial_from_data(sa.Basis.linear(2), y, u)
    assert summary["initial"]["estimate"] == lin.estimate.tolist() and lin.estimate[2] < 0
    assert "least squares on the first 30 samples" in captured.out
    assert main(["estimate", str(data), "--basis", "linear:2", "--initial", "0,0,1,0,0",
                 "--out", str(tmp_path / "b"), "--no-plots"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("symadapt estimate: warning: initial estimate: b_0 = 1 has the opposite")
