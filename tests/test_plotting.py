"""Figures for any plant: Figure objects, titles from the plant's name (Fig. N only for the
paper's reproduction), a true line for every estimate in its own colour, y-axis labels;
python-control results (to_response) and the two python-control forms' inputs."""

from __future__ import annotations

import control
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

import symadapt as sa
from symadapt import interop
from symadapt.plotting import bound_figure, figures, output_figure, paper_figures, parameter_figure, save

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run():
    plant = sa.Plant(theta=[0.3, -0.2], b=1.5, basis=sa.Basis.linear(2), name="two-lag tank")
    return sa.simulate(plant, sa.AdaptiveLaw(2), sa.paper_scenario(seed=1, steps=80), [0.0, 0.0, 1.0, 0.0, 0.0])


def _lines(ax):
    """(label, colour, is_reference) of every labelled line."""
    return [(ln.get_label(), to_rgba(ln.get_color()), ln.get_linestyle() == ":") for ln in ax.get_lines()
            if not ln.get_label().startswith("_")]


def test_every_function_returns_a_figure_titled_by_the_plant(run, tmp_path):
    figs = figures(run)
    assert len(figs) == 3 and all(isinstance(f, Figure) for f in figs)
    for fig, what in zip(figs, ("output and control", "parameter estimates", "bound estimates")):
        title = fig._suptitle.get_text()
        assert title.startswith("two-lag tank: ") and what in title and "Fig." not in title
        assert all(ax.get_ylabel() for ax in fig.axes)
    assert save(figs[0], tmp_path / "o.png").read_bytes().startswith(PNG)
    assert output_figure(run, title="mine")._suptitle.get_text() == "mine"


def test_true_line_for_every_estimate_in_its_colour(run):
    d = run.d
    lines = _lines(parameter_figure(run).axes[0])
    estimates = [ln for ln in lines if not ln[2]]
    truths = [ln for ln in lines if ln[2]]
    assert len(estimates) == len(truths) == d + 1
    assert len({c for _, c, _ in estimates}) == d + 1  # one colour per parameter
    for (_, colour, _), (tlabel, tcolour, _) in zip(estimates, truths):
        assert colour == tcolour and tlabel.startswith("true ")
    ax = parameter_figure(run).axes[0]
    refs = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == ":")
    assert refs == sorted(run.true_vector[: d + 1].tolist())
    lines = _lines(bound_figure(run).axes[0])
    assert [c for _, c, r in lines if not r] == [c for _, c, r in lines if r]
    refs = {ln.get_label(): ln.get_ydata()[0] for ln in bound_figure(run).axes[0].get_lines()
            if ln.get_linestyle() == ":"}
    assert sorted(refs.values()) == sorted([run.true_vector[d + 1], run.true_vector[d + 2]])  # D and eps


def test_paper_figures_keep_the_paper_titles(tmp_path, example):
    r = sa.simulate(example.plant, example.law, example.scenario, example.initial)
    paths = paper_figures(r, tmp_path)
    assert [p.name for p in paths] == ["fig1.png", "fig2.png", "fig3.png"]
    assert all(p.read_bytes().startswith(PNG) for p in paths)
    from symadapt.plotting import figure1, figure2, figure3

    assert [f(r)._suptitle.get_text()[:6] for f in (figure1, figure2, figure3)] == ["Fig. 1", "Fig. 2", "Fig. 3"]


def test_figures_of_estimates_without_truth_or_set_point(run):
    est = sa.estimate_offline(sa.Basis.linear(2), sa.AdaptiveLaw(2), run.y, run.u, run.g,
                              [0.0, 0.0, 1.0, 0.0, 0.0], name="logged")
    figs = figures(est)
    assert figs[0]._suptitle.get_text().startswith("logged:")
    assert not [ln for ln in _lines(figs[1].axes[0]) if ln[2]]  # no truth known: no reference line
    with_truth = parameter_figure(est, true=run.true_vector)
    assert len([ln for ln in _lines(with_truth.axes[0]) if ln[2]]) == 3
    with pytest.raises(sa.ShapeError, match="true"):
        parameter_figure(est, true=[1.0, 2.0])


def test_stopped_record_is_marked():
    y = np.array([0.0, 1.0, 2.0, 1e300, 1.0, 2.0])  # ||w||^2 overflows at t = 3
    est = sa.estimate_offline(sa.Basis.paper(), sa.AdaptiveLaw(1), y, [1e200] * 6, [0.0] * 6, [1.5, 0.5, 0, 0])
    assert est.diverged_at is not None
    for fig in figures(est):
        assert any(f"stopped at t = {est.diverged_at}" in t.get_text() for ax in fig.axes for t in ax.texts)


def test_to_response_named_signals(run, example):
    resp = run.to_response()
    assert isinstance(resp, control.TimeResponseData)
    assert resp.output_labels == ["y", "u", "theta_1", "theta_2", "b", "D", "eps"]
    assert resp.input_labels == ["ystar", "g"] and resp.title == "two-lag tank" and resp.success
    np.testing.assert_array_equal(resp.outputs[0], run.y)
    np.testing.assert_array_equal(resp.outputs[2:].T, run.estimate)
    np.testing.assert_array_equal(resp.time, run.t)
    assert resp.plot() is not None  # python-control's own plot of the named signals
    # the same signals as python-control's run of the closed loop
    r = sa.simulate(example.plant, example.law, example.scenario, example.initial)
    ref = interop.response(example.plant, example.law, example.scenario, example.initial)
    assert r.to_response().output_labels == ref.output_labels
    np.testing.assert_array_equal(r.to_response().outputs, ref.outputs)
    batch = sa.simulate_batch(example.plant, example.law, sa.paper_scenarios(range(3), steps=30), example.initial,
                              backend=sa.Backend.CASADI)
    one = batch.run(2).to_response()
    np.testing.assert_array_equal(one.outputs[0], batch.y[2])
    bad = sa.simulate(example.plant, sa.AdaptiveLaw(1, gain=sa.FixedGain(1.0)), example.scenario, [0.0, 1.0, 0, 0],
                      x0=[0.0])
    assert bad.to_response().success == (bad.diverged_at is None)


def test_both_python_control_forms_take_the_same_inputs(example):
    a = interop.to_nlsys(example.plant, example.law)
    b = interop.interconnected(example.plant, example.law)
    assert list(a.input_labels) == list(b.input_labels) == list(interop.INPUTS) == ["ystar_next", "v", "Delta", "g"]
    assert list(a.output_labels) == list(b.output_labels)
    r = sa.simulate(example.plant, example.law, example.scenario, example.initial)
    T = np.arange(example.scenario.T + 1)
    ra = control.input_output_response(a, T=T, U=interop.inputs(a, example.scenario),
                                       X0=interop.closed_loop_initial_state(example.plant, example.law,
                                                                            example.initial,
                                                                            scenario=example.scenario))
    rb = control.input_output_response(b, T=T, U=interop.inputs(b, example.scenario),
                                       X0=interop.interconnected_initial_state(example.plant, example.law,
                                                                               example.initial))
    np.testing.assert_array_equal(ra.outputs[0], r.y)
    np.testing.assert_array_equal(rb.outputs[0], r.y)
    # the rows of both input arrays are the same signals: row i of one is row i of the other, in time
    ua, ub = interop.closed_loop_inputs(example.scenario), interop.interconnected_inputs(example.scenario)
    np.testing.assert_array_equal(ua[1:3], ub[1:3])  # v, Delta: both at k + 1
    np.testing.assert_array_equal(ua[[0, 3], :-1], ub[[0, 3], 1:])  # ystar, g: k + 1 against k
    with pytest.raises(sa.ParameterTypeError, match="system"):
        interop.inputs(interop.plant_nlsys(example.plant), example.scenario)
