"""The controller and the plant as FMI 2.0 / 3.0 co-simulation FMUs, checked by FMPy, a client
symadapt did not write: fmpy.validation finds no problem; FMPy runs the controller FMU on
the inputs of a recorded `simulate` run, the plant FMU (through `fmpy.simulate_fmu`), and
the two FMUs connected, and every u (and y) is bit for bit the one of `simulate` and of
`AdaptiveController` (C backend), over 1000 steps, for the Section 5 setup and for a user basis
with b < 0. Refused calls (a doStep of another size, a NaN input, a step the C refuses) are FMI
errors, logged, and leave the state unchanged. The FMU sources compile with the strict flags.

The time convention at the FMU boundary (docs/fmu.md): at the communication point t the
controller gets y_t, ystar_next (the value `simulate` feeds its controller at step t as the
target of y_{t+1}) and g_t, and outputs u_t at once; the plant outputs y_t and doStep(t, 1)
computes y_{t+1} from u_t, v_next = v_{t+1} and Delta_next = Delta_{t+1}.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import casadi as cs
import fmpy  # the test extra: a client symadapt did not write
import numpy as np
import pytest
from _codegen_support import compile_c, needs_gcc
from fmpy import extract, instantiate_fmu, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import symadapt as sa
from symadapt import codegen as cg
from symadapt.errors import ParameterTypeError, ValidationError

pytestmark = [pytest.mark.codegen, needs_gcc]

STEPS = 1000
FMI_ERROR = 3  # fmi2Error == fmi3Error
VERSIONS = (cg.FmiVersion.FMI3, cg.FmiVersion.FMI2)


def _user_setup():
    """A user basis phi = [sin(y_{t-1}), y_{t-2} / (1 + y_{t-2}^2)] (N = 2) and a plant with b < 0."""
    basis = sa.Basis.from_callable(lambda x: [cs.sin(x[0]), x[1] / (1 + x[1] ** 2)], N=2, name="sinrat")
    plant = sa.Plant(theta=[0.6, 0.25], b=-1.3, basis=basis)
    law = sa.AdaptiveLaw(2)
    initial = np.array([0.0, 0.0, -0.8, 0.0, 0.0])  # the sign of b is known, its size is not
    return plant, law, initial, sa.paper_scenario(seed=3, steps=STEPS), np.array([0.2, -0.1])


def _paper_setup():
    ex = sa.paper_example(seed=0, steps=STEPS)
    return ex.plant, ex.law, ex.initial, ex.scenario, np.zeros(1)


SETUPS = {"paper": _paper_setup, "user": _user_setup}


@pytest.fixture(scope="module", params=list(SETUPS))
def setup(request, tmp_path_factory):
    """One setup: its simulate run, and its controller and plant FMUs in both FMI versions."""
    plant, law, initial, scenario, x0 = SETUPS[request.param]()
    run = sa.simulate(plant, law, scenario, initial, x0=x0)
    assert run.diverged_at is None and run.active[1:].sum() > 0
    tmp = tmp_path_factory.mktemp(f"fmu_{request.param}")
    fmus = {}
    for fmi in VERSIONS:
        fmus["controller", fmi] = cg.fmu(tmp / f"ctrl{fmi.major}.fmu", fmi=fmi, basis=plant.basis, law=law,
                                         initial=initial, x0=x0)
        fmus["plant", fmi] = cg.fmu(tmp / f"plant{fmi.major}.fmu", part=cg.FmuPart.PLANT, fmi=fmi, plant=plant,
                                    x0=x0)
    return dict(name=request.param, plant=plant, law=law, initial=initial, scenario=scenario, x0=x0, run=run,
                fmus=fmus)


def _targets(scenario):
    """What `simulate` feeds the controller at step t: y*_{t+1}, the target of y_{t+1}."""
    return scenario.ystar_next


class Slave:
    """An FMU instantiated by FMPy, with set/get by name for either FMI version, its log kept."""

    def __init__(self, generated):
        path = str(generated.path if isinstance(generated, cg.GeneratedFmu) else Path(generated))
        self.md = read_model_description(path)
        self.v3 = self.md.fmiVersion.startswith("3")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.log = []
        if self.v3:
            def logger(env, status, category, message):
                self.log.append((status, message.decode()))
        else:
            def logger(env, name, status, category, message):
                self.log.append((status, message.decode()))
        self._logger = logger
        self.fmu = instantiate_fmu(extract(path), self.md, fmi_type="CoSimulation", logger=logger)
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, **values):
        names = list(values)
        vrs = [self.vr[n] for n in names]
        vals = [float(values[n]) for n in names]
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vrs, vals)

    def get(self, *names):
        out = []
        for n in names:
            if self.types[n] in ("Int32", "Integer"):
                out += (self.fmu.getInt32 if self.v3 else self.fmu.getInteger)([self.vr[n]])
            else:
                out += (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)([self.vr[n]])
        return out

    def step(self, t, h=1.0):
        self.fmu.doStep(currentCommunicationPoint=float(t), communicationStepSize=h)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _estimate_names(d):
    return [f"theta_{i + 1}" for i in range(d)] if d > 1 else ["theta"]


# -- validation and the archive ------------------------------------------------------------------
def test_fmpy_validation_reports_no_problem(setup):
    for key, generated in setup["fmus"].items():
        assert validate_fmu(str(generated.path)) == [], key
        md = read_model_description(str(generated.path), validate=True)
        assert md.coSimulation.modelIdentifier == generated.identifier
        assert md.defaultExperiment.stepSize == "1" or float(md.defaultExperiment.stepSize) == 1.0
        assert all(v.description for v in md.modelVariables), key


def test_archive_carries_sources_headers_and_a_binary(setup):
    for (part, fmi), generated in setup["fmus"].items():
        with zipfile.ZipFile(generated.path) as zf:
            names = set(zf.namelist())
        headers = {f"sources/fmi{fmi.major}{h}.h" for h in ("Functions", "FunctionTypes",
                                                           "PlatformTypes" if fmi.major == 3 else "TypesPlatform")}
        assert headers <= names and "sources/fmu.c" in names
        assert generated.binary in names and generated.binary.startswith("binaries/")
        if part == "controller":
            assert {f"sources/{generated.identifier}.c", f"sources/{generated.identifier}.h"} <= names
        if fmi is cg.FmiVersion.FMI3:
            assert "sources/buildDescription.xml" in names


def test_fmu_sources_compile_with_strict_flags(setup, tmp_path):
    for (part, fmi), generated in setup["fmus"].items():
        where = tmp_path / f"{part}{fmi.major}"
        with zipfile.ZipFile(generated.path) as zf:
            zf.extractall(where)
        sources = sorted((where / "sources").glob("*.c"))
        compile_c(sources, where / "strict.so", include=where / "sources")   # -std=c99 -pedantic -Wall -Wextra -Werror


# -- bit for bit against simulate and AdaptiveController -----------------------------------------
def test_controller_on_recorded_inputs_equals_simulate_and_the_c_controller(setup):
    run, scenario, law, d = setup["run"], setup["scenario"], setup["law"], setup["law"].d
    ctrl = sa.AdaptiveController(setup["plant"].basis, law, setup["initial"], x0=setup["x0"],
                                 backend=sa.ControllerBackend.C)
    ys = _targets(scenario)
    u_c = np.array([ctrl.step(run.y[t], ys[t], run.g[t]) for t in range(STEPS + 1)])
    assert np.array_equal(u_c, run.u)
    for fmi in VERSIONS:
        s = Slave(setup["fmus"]["controller", fmi])
        u = np.empty(STEPS + 1)
        est = np.empty((STEPS + 1, d + 3))
        for t in range(STEPS + 1):
            s.set(y=run.y[t], ystar_next=ys[t], g=run.g[t])
            u[t], *est[t] = s.get("u", *_estimate_names(d), "b", "D", "eps")
            s.step(t)
        s.free()
        assert np.array_equal(u, run.u), (fmi, np.flatnonzero(u != run.u)[:5])
        assert np.array_equal(est, run.estimate), fmi
        assert s.log == []


def test_plant_fmu_under_simulate_fmu_equals_simulate(setup):
    """The plant has no feedthrough, so FMPy's own master (inputs at t, doStep, outputs at t+1) runs it."""
    run, sc = setup["run"], setup["scenario"]
    t = np.arange(STEPS + 1, dtype=float)
    nxt = lambda a: np.append(a[1:], 0.0)  # noqa: E731  the value of t + 1, held over [t, t+1)
    signals = np.array(list(zip(t, run.u, nxt(sc.v), nxt(sc.Delta))),
                       dtype=[("time", float), ("u", float), ("v_next", float), ("Delta_next", float)])
    for fmi in VERSIONS:
        res = fmpy.simulate_fmu(str(setup["fmus"]["plant", fmi].path), start_time=0, stop_time=STEPS,
                                output_interval=1, input=signals, output=["y"])
        assert np.array_equal(res["time"], t)
        assert np.array_equal(res["y"], run.y), fmi


def _connected(controller, plant, sc, steps=STEPS):
    """The two FMUs in a loop, as an FMI master with one communication step per sample: y, u."""
    ctrl, plant = Slave(controller), Slave(plant)
    y, u = np.empty(steps + 1), np.empty(steps + 1)
    for t in range(steps + 1):
        y[t], = plant.get("y")                      # y_t: no feedthrough, known before u_t
        ctrl.set(y=y[t], ystar_next=_targets(sc)[t], g=sc.g[t])
        u[t], = ctrl.get("u")                       # u_t: direct feedthrough from y_t
        nv, nd = (sc.v[t + 1], sc.Delta[t + 1]) if t < steps else (0.0, 0.0)
        plant.set(u=u[t], v_next=nv, Delta_next=nd)
        ctrl.step(t)
        plant.step(t)
    assert ctrl.log == [] and plant.log == []
    ctrl.free()
    plant.free()
    return y, u


def test_controller_and_plant_fmus_connected_equal_simulate(setup):
    run, sc = setup["run"], setup["scenario"]
    for fmi in VERSIONS:
        y, u = _connected(setup["fmus"]["controller", fmi], setup["fmus"]["plant", fmi], sc)
        assert np.array_equal(y, run.y), fmi
        assert np.array_equal(u, run.u), fmi


# -- refused calls ------------------------------------------------------------------------------------
def _status(call):
    with pytest.raises(FMICallException) as info:
        call()
    return info.value.status


@pytest.mark.parametrize("fmi", VERSIONS)
def test_refused_calls_are_fmi_errors_and_leave_the_state_unchanged(setup, fmi):
    """A wrong step size, a NaN input, a step the C refuses (g < 0): an FMI error, the message
    logged, the outputs as before, and the run continues bit for bit as if nothing happened."""
    run, ys, d = setup["run"], _targets(setup["scenario"]), setup["law"].d
    names = ["u", *_estimate_names(d), "b", "D", "eps"]
    s = Slave(setup["fmus"]["controller", fmi])
    u = np.empty(41)
    for t in range(41):
        s.set(y=run.y[t], ystar_next=ys[t], g=run.g[t])
        before = s.get(*names)
        if t in (10, 25):
            assert _status(lambda t=t: s.step(t, 0.5)) == FMI_ERROR
            assert "communicationStepSize: expected 1" in s.log[-1][1]
            assert _status(lambda t=t: s.step(t, 2.0)) == FMI_ERROR
            assert _status(lambda: s.set(y=float("nan"))) == FMI_ERROR
            assert "y: expected a finite value, received nan" in s.log[-1][1]
            assert _status(lambda: s.set(ystar_next=float("inf"), g=1.0)) == FMI_ERROR
            assert s.get(*names) == before and s.get("g") == [run.g[t]]   # nothing of the refused set stored
        if t == 25:
            s.set(g=-1.0)                                  # finite, so accepted; the C refuses the step
            assert _status(lambda: s.get("u")) == FMI_ERROR
            assert "INVALID_INPUT" in s.log[-1][1] and "the state is unchanged" in s.log[-1][1]
            assert _status(lambda t=t: s.step(t)) == FMI_ERROR
            assert _status(lambda: s.get("status")) == FMI_ERROR
            s.set(g=run.g[t])
            assert s.get("status") == [0]
        assert s.get(*names) == before
        u[t], = s.get("u")
        s.step(t)
    s.free()
    assert np.array_equal(u, run.u[:41])
    assert all(status == FMI_ERROR for status, _ in s.log)


@pytest.mark.parametrize("fmi", VERSIONS)
def test_fmu_state_get_set_and_serialize_restore_a_step(setup, fmi):
    """canGetAndSetFMUState and canSerializeFMUState: a saved state, set back (also through its
    serialized bytes, in a fresh instance), continues the run bit for bit."""
    run, ys = setup["run"], _targets(setup["scenario"])
    s = Slave(setup["fmus"]["controller", fmi])
    for t in range(5):
        s.set(y=run.y[t], ystar_next=ys[t], g=run.g[t])
        s.step(t)
    state = s.fmu.getFMUState() if s.v3 else s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUState(state) if s.v3 else s.fmu.serializeFMUstate(state)
    s.set(y=run.y[5] + 1.0, ystar_next=ys[5], g=run.g[5])
    s.step(5)
    (s.fmu.setFMUState if s.v3 else s.fmu.setFMUstate)(state)
    s.set(y=run.y[5], ystar_next=ys[5], g=run.g[5])
    assert s.get("u") == [run.u[5]]
    s.free()
    fresh = Slave(setup["fmus"]["controller", fmi])
    restored = fresh.fmu.deserializeFMUState(blob) if fresh.v3 else fresh.fmu.deSerializeFMUstate(blob)
    (fresh.fmu.setFMUState if fresh.v3 else fresh.fmu.setFMUstate)(restored)
    for t in range(5, 12):
        fresh.set(y=run.y[t], ystar_next=ys[t], g=run.g[t])
        assert fresh.get("u") == [run.u[t]], t
        fresh.step(t)
    assert fresh.log == []
    fresh.free()


def test_plant_overflow_is_an_error_that_keeps_the_state(tmp_path):
    plant = sa.Plant(theta=[1.0], b=1.0, basis=sa.Basis.linear(1))
    s = Slave(cg.fmu(tmp_path / "p.fmu", part=cg.FmuPart.PLANT, plant=plant))
    s.set(u=1.7e308, v_next=1.7e308, Delta_next=0.0)
    assert _status(lambda: s.step(0)) == FMI_ERROR
    assert "not finite (overflow)" in s.log[-1][1]
    assert s.get("y", "time") == [0.0, 0.0]
    s.set(u=1.0, v_next=0.5)
    s.step(0)
    assert s.get("y", "time") == [1.5, 1.0]
    s.free()


# -- the Python entry point and the command line ---------------------------------------------------
def test_fmu_rejects_bad_options(tmp_path):
    with pytest.raises(ValidationError, match="path: expected a file name ending in .fmu"):
        cg.fmu(tmp_path / "x.zip")
    with pytest.raises(ParameterTypeError, match="part: expected"):
        cg.fmu(tmp_path / "x.fmu", part="plant")
    with pytest.raises(ParameterTypeError, match="fmi: expected"):
        cg.fmu(tmp_path / "x.fmu", fmi=3)
    with pytest.raises(ValidationError, match="plant: expected no plant for the controller FMU"):
        cg.fmu(tmp_path / "x.fmu", plant=sa.paper_example().plant)
    with pytest.raises(ValidationError, match="law: expected no law for the plant FMU"):
        cg.fmu(tmp_path / "x.fmu", part=cg.FmuPart.PLANT, law=sa.AdaptiveLaw(1))
    with pytest.raises(ValidationError, match="plant: expected a symadapt.Plant for a basis other"):
        cg.fmu(tmp_path / "x.fmu", part=cg.FmuPart.PLANT, basis=sa.Basis.linear(2))
    with pytest.raises(ValidationError, match="initial"):
        cg.fmu(tmp_path / "x.fmu", initial=[1.5, 0.0, 0.0, 0.0])      # b_0 = 0
    (tmp_path / "mine.fmu").write_text("not an FMU")
    with pytest.raises(ValidationError, match="path: expected a new file, or an FMU symadapt wrote"):
        cg.fmu(tmp_path / "mine.fmu")
    assert cg.fmu(tmp_path / "mine.fmu", force=True).size > 0
    assert cg.fmu(tmp_path / "mine.fmu").size > 0                     # its own FMU is overwritten


def test_same_model_gives_the_same_file(tmp_path):
    a, b = cg.fmu(tmp_path / "a.fmu"), cg.fmu(tmp_path / "b.fmu")
    assert a.path.read_bytes() == b.path.read_bytes()
    c = cg.fmu(tmp_path / "c.fmu", initial=[1.0, 0.5, 0.0, 0.0])
    with zipfile.ZipFile(a.path) as za, zipfile.ZipFile(c.path) as zc:
        assert za.read("modelDescription.xml") != zc.read("modelDescription.xml")


def _cli(*argv):
    """``symadapt ARGV`` in a fresh interpreter: (exit code, stdout, stderr)."""
    proc = subprocess.run([sys.executable, "-m", "symadapt.cli", *argv], capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


def test_cli_writes_both_fmus(tmp_path):
    from symadapt.cli import main

    assert main(["fmu", "--out", str(tmp_path / "c.fmu"), "--fmi", "2"]) == 0
    assert main(["fmu", "--out", str(tmp_path / "p.fmu"), "--what", "plant", "--basis", "linear:2",
                 "--theta", "0.5,-0.2", "--b", "-1.5", "--x0", "0.1,0"]) == 0
    assert validate_fmu(str(tmp_path / "c.fmu")) == [] and validate_fmu(str(tmp_path / "p.fmu")) == []
    assert read_model_description(str(tmp_path / "c.fmu")).fmiVersion == "2.0"
    md = read_model_description(str(tmp_path / "p.fmu"))
    assert md.fmiVersion == "3.0" and {v.name for v in md.modelVariables} >= {"y_0", "y_past_1"}
    assert main(["fmu", "--out", str(tmp_path / "u.fmu"), "--basis", "linear:2", "--initial", "0,0,1,0,0",
                 "--y-unit", "m", "--u-unit", "V"]) == 0
    md = read_model_description(str(tmp_path / "u.fmu"))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["y"] == "m" and units["u"] == "V" and units["b"] == "m/V"


def test_cli_paper_controller_on_recorded_inputs_equals_simulate(tmp_path):
    """``symadapt fmu`` with its defaults is the Section 5 controller: FMPy runs it on the inputs of
    ``simulate(paper_example)`` and gets the same u and estimate, bit for bit, in both FMI versions."""
    ex = sa.paper_example(seed=0, steps=STEPS)
    run = sa.simulate(ex.plant, ex.law, ex.scenario, ex.initial)
    for major in ("3", "2"):
        out = tmp_path / f"c{major}.fmu"
        code, stdout, stderr = _cli("fmu", "--out", str(out), "--fmi", major, "--json", str(tmp_path / "c.json"))
        assert (code, stdout.strip(), stderr) == (0, str(out), "")
        assert validate_fmu(str(out)) == []
        s = Slave(out)
        u, est = np.empty(STEPS + 1), np.empty((STEPS + 1, 4))
        for t in range(STEPS + 1):
            s.set(y=run.y[t], ystar_next=_targets(ex.scenario)[t], g=run.g[t])
            u[t], *est[t] = s.get("u", "theta", "b", "D", "eps")
            s.step(t)
        assert s.log == []
        s.free()
        assert np.array_equal(u, run.u), (major, np.flatnonzero(u != run.u)[:5])
        assert np.array_equal(est, run.estimate), major


def test_cli_user_model_fmus_connected_equal_simulate(tmp_path):
    """A user model from the command line (basis linear:2, b < 0, gain and variant given): the
    controller and plant FMUs connected by FMPy give simulate's y and u bit for bit."""
    basis = sa.Basis.linear(2)
    plant = sa.Plant(theta=[0.5, -0.2], b=-1.5, basis=basis)
    law = sa.AdaptiveLaw(2, gain=sa.SingularityAvoidingGain(), variant=sa.Variant.CORRECTED)
    initial, x0 = np.array([0.0, 0.0, -1.0, 0.0, 0.0]), np.array([0.1, 0.0])
    sc = sa.paper_scenario(seed=5, steps=STEPS)
    run = sa.simulate(plant, law, sc, initial, x0=x0)
    assert run.diverged_at is None and run.active[1:].sum() > 0
    common = ["--basis", "linear:2", "--x0", "0.1,0"]
    code, _, err = _cli("fmu", "--out", str(tmp_path / "c.fmu"), *common, "--gain", "avoid:1,0.1,1.9,0.5",
                        "--variant", "corrected", "--initial", "0,0,-1,0,0", "--prefix", "lin2_ctrl")
    assert (code, err) == (0, "")
    code, _, err = _cli("fmu", "--out", str(tmp_path / "p.fmu"), "--what", "plant", *common,
                        "--theta", "0.5,-0.2", "--b", "-1.5")
    assert (code, err) == (0, "")
    assert validate_fmu(str(tmp_path / "c.fmu")) == [] and validate_fmu(str(tmp_path / "p.fmu")) == []
    assert read_model_description(str(tmp_path / "c.fmu")).coSimulation.modelIdentifier == "lin2_ctrl"
    y, u = _connected(tmp_path / "c.fmu", tmp_path / "p.fmu", sc)
    assert np.array_equal(y, run.y)
    assert np.array_equal(u, run.u)


@pytest.mark.parametrize("argv, message", [
    (["--what", "plant", "--theta", "1"], "--theta: expected no --theta without --b"),
    (["--what", "plant", "--initial", "1,1,0,0"], "--initial: expected no --initial for the plant FMU"),
    (["--what", "plant", "--gain", "fixed:1"], "--gain: expected no --gain for the plant FMU"),
    (["--what", "plant", "--basis", "linear:2"], "--theta: expected --theta and --b for a plant of basis"),
    (["--b", "2"], "--b: expected no --b for the controller FMU"),
    (["--initial", "1,x"], "--initial: expected a comma-separated list of numbers"),
    (["--basis", "linear:2", "--initial", "1,2"], "initial: expected [theta_1..theta_2, b, D, eps]"),
    (["--prefix", "main"], "prefix: expected a name that is not a generated file"),
])
def test_cli_bad_arguments_exit_2_with_one_line(tmp_path, argv, message):
    code, stdout, stderr = _cli("fmu", "--out", str(tmp_path / "x.fmu"), *argv)
    assert code == 2 and stderr.startswith(f"symadapt fmu: {message}") and stderr.count("\n") == 1, stderr
    assert stdout == "" and not (tmp_path / "x.fmu").exists()


def test_cli_bad_choice_is_an_argparse_error(tmp_path):
    code, _, stderr = _cli("fmu", "--out", str(tmp_path / "x.fmu"), "--fmi", "4")
    assert code == 2 and "--fmi: invalid choice: '4'" in stderr.strip().splitlines()[-1], stderr


def test_cli_model_file_fmus_connected_equal_the_models_simulate(tmp_path):
    """``symadapt fmu --model FILE``: the controller and the plant of a model file (the issue's
    sin/rational plant, N = 2, b < 0) connected by FMPy give the model's simulate bit for bit;
    options the file gives are refused."""
    path = Path(__file__).parent.parent / "examples" / "model_sinrat.toml"
    model = sa.load_model(path)
    sc = model.scenario(steps=STEPS)
    run = model.simulate(steps=STEPS)
    assert run.diverged_at is None and model.plant.b < 0
    for what in ("controller", "plant"):
        code, _, err = _cli("fmu", "--out", str(tmp_path / f"{what}.fmu"), "--what", what, "--model", str(path))
        assert (code, err) == (0, ""), err
        assert validate_fmu(str(tmp_path / f"{what}.fmu")) == []
    y, u = _connected(tmp_path / "controller.fmu", tmp_path / "plant.fmu", sc)
    assert np.array_equal(y, run.y) and np.array_equal(u, run.u)
    code, _, err = _cli("fmu", "--out", str(tmp_path / "x.fmu"), "--model", str(path), "--basis", "paper")
    assert code == 2 and err.startswith("symadapt fmu: --basis: expected no --basis with --model"), err


def test_a_link_at_the_fmu_path_is_refused_and_with_force_replaced_never_followed(tmp_path):
    victim = tmp_path / "outside" / "victim.fmu"
    victim.parent.mkdir()
    cg.fmu(victim)  # an FMU symadapt wrote: the old rule would have overwritten it through the link
    before = victim.read_bytes()
    link = tmp_path / "c.fmu"
    link.symlink_to(victim)
    with pytest.raises(ValidationError, match="it is a symbolic link"):
        cg.fmu(link)
    cg.fmu(link, force=True, part=cg.FmuPart.PLANT)
    assert victim.read_bytes() == before and not link.is_symlink() and validate_fmu(str(link)) == []
