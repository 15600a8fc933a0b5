"""The estimate's part of the analysed C domain: not closed under one step from every state, closed
along every closed-loop run whose ball sqrt(V_0) about the truth lies in the box
(symadapt.codegen.analysis.estimate_stays_in), and the generated header says which holds for its example."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import symadapt as sa
from symadapt import codegen as cg
from symadapt.codegen import analysis

SINRAT = Path(__file__).resolve().parents[1] / "examples" / "model_sinrat.toml"


def test_the_ball_about_the_truth_decides():
    truth = [-0.5, 4.0, 1.0, 0.5]
    assert analysis.estimate_stays_in(truth, [-0.4, 3.5, 0.8, 0.4])[0]
    stays, why = analysis.estimate_stays_in(truth, [1.5, 0.5, 0.0, 0.0])  # the paper's start
    assert not stays and "b in [-0.1833, 8.183] reaches |b| < 0.001" in why
    stays, why = analysis.estimate_stays_in([999.8, 4.0, 1.0, 0.5], [999.3, 4.0, 1.0, 0.5])
    assert not stays and why.startswith("sqrt(V_0) = 0.5: theta_1 in [999.3, 1000]") and "leaves" in why
    with pytest.raises(sa.ShapeError, match="^initial: expected an estimate of length >= 4"):
        analysis.estimate_stays_in(truth, [1.0, 2.0])
    with pytest.raises(sa.NonFiniteError, match="initial"):
        analysis.estimate_stays_in(truth, [np.nan, 4.0, 1.0, 0.5])


def test_one_step_from_the_box_can_leave_it():
    # gain-no-uniform's input at |b| = 1e-3, the bottom of the box: the nominal gain would put b_t
    # on 0, the policy moves to an edge, |b_t| = rho |b_{t-1}| < 1e-3 (the box is not closed)
    law = sa.AdaptiveLaw(1)
    gn = float(law.gain.nominal)
    b = analysis.DOMAIN["b"].lo
    ebar = -(2 * b / gn)
    out = law.casadi_function()(estimate=[0.0, b, 0.0, 0.0], chi=[0.0, 1.0], g=0.0, y=b + ebar)
    b_next = float(np.array(out["estimate_next"]).ravel()[1])
    assert 0 < abs(b_next) < analysis.DOMAIN["b"].lo, b_next


def test_runs_of_a_model_stay_in_the_ball_and_the_box():
    model = sa.load_model(SINRAT)
    truth = model.plant.true_extended(model.eps, model.D)
    stays, why = analysis.estimate_stays_in(truth, model.initial)
    assert stays, why
    r0 = float(np.sqrt(np.sum((truth - model.initial[: truth.size]) ** 2)))
    dom = analysis.DOMAIN
    d = model.d
    for seed in range(6):
        run = model.simulate(seed=seed, steps=1500)
        est = np.asarray(run.estimate)[:, : d + 3]
        dist = np.sqrt(np.sum((est - truth) ** 2, axis=1))
        assert np.all(dist <= r0 * (1 + 1e-9)), (seed, dist.max(), r0)
        assert np.all(np.diff(est[:, d + 1]) >= 0) and np.all(np.diff(est[:, d + 2]) >= 0)  # D_t, eps_t
        assert np.all(np.abs(est[:, d]) >= abs(truth[d]) - r0 - 1e-12)
        assert np.all((est[:, :d] >= dom["theta"].lo) & (est[:, :d] <= dom["theta"].hi))
        assert np.all(np.abs(est[:, d]) >= dom["b"].lo) and np.all(est[:, d + 1:] <= dom["D"].hi)


def test_the_header_states_it_for_its_example(tmp_path):
    code = cg.generate(tmp_path / "m", what=cg.What.CONTROLLER, model=sa.load_model(SINRAT))
    header = code.header.read_text() if hasattr(code.header, "read_text") else Path(code.header).read_text()
    text = " ".join(header.split())
    assert "theta_i, b, D, eps: one step from this box can leave it" in text
    assert "the example's run: its estimates stay in the box (sqrt(V_0) = 0.7176" in text
    plain = cg.generate(tmp_path / "u", what=cg.What.UPDATE)
    text = " ".join(Path(plain.header).read_text().split())
    assert "along every closed-loop run of a plant whose true [theta, b, D, eps] satisfies (14)" in text
    assert "the example's run" not in text
