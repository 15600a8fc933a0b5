"""The variables of an FMU and what is derived from them: ``modelDescription.xml`` (FMI 2.0 and
3.0), the value-reference table of the FMU's C, and the C stubs of the FMI functions it does not
support.

One list of :class:`Variable` per FMU (:func:`controller_variables`, :func:`plant_variables`)
gives the XML and the C, so the two cannot disagree on a value reference, a kind or a start value.
"""

from __future__ import annotations

import enum
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources

import numpy as np

#: value reference of the independent variable ``time`` (FMI 3.0 only)
TIME_VR = 0


class FmiVersion(enum.Enum):
    """The FMI standard an FMU is written for."""

    FMI2 = "2.0"
    FMI3 = "3.0"

    @property
    def major(self) -> int:
        """2 or 3."""
        return int(self.value[0])


class Causality(enum.Enum):
    """What a variable is to the importer (its ``causality``), and its kind in the FMU's C."""

    INPUT = "input"
    PARAMETER = "parameter"
    OUTPUT = "output"

    @property
    def c_kind(self) -> str:
        """The C constant of the kind (``FMU_INPUT``, ...)."""
        return f"FMU_{self.name}"


@dataclass(frozen=True)
class Variable:
    """One scalar variable of an FMU.

    Attributes
    ----------
    name : str
        The variable's name in modelDescription.xml.
    vr : int
        Its value reference (1, 2, ...; 0 is ``time``).
    integer : bool
        An Int32 (FMI 2.0: Integer) variable; else Float64 (Real).
    causality : Causality
        Input, parameter or output.
    description : str
        What it is, with the paper's symbols and equation numbers.
    c : str
        Its storage in the FMU's C model, an lvalue on ``m`` (``m->y``).
    start : float or None
        The start value of an input or parameter (outputs are calculated).
    unit : str or None
        Its unit (Float64 variables only).
    depends : tuple of int
        The value references of the inputs an output depends on directly (no dependency:
        empty).
    """

    name: str
    vr: int
    integer: bool
    causality: Causality
    description: str
    c: str
    start: float | None = None
    unit: str | None = None
    depends: tuple[int, ...] = ()


@dataclass(frozen=True)
class Units:
    """The units named in modelDescription.xml: of the output y and of the control u.

    Every other unit follows: y*, ebar, D0, D and eps are in y's unit (D per unit of g), b
    in y per u, gamma and g are dimensionless (``"1"``). Both default to ``"1"``: the model
    carries no physical units.
    """

    y: str = "1"
    u: str = "1"

    @property
    def b(self) -> str:
        """The unit of b: y per u."""
        if self.u == "1":
            return self.y
        return f"{self.y}/{self.u}"


def _numbered(prefix: str, k: int, count: int) -> str:
    return prefix if count == 1 else f"{prefix}_{k + 1}"


def controller_variables(d: int, N: int, n_extra: int, initial: np.ndarray, x0: np.ndarray,
                         units: Units) -> tuple[Variable, ...]:
    r"""The variables of the controller FMU.

    Parameters
    ----------
    d, N, n_extra : int
        The number of basis functions, of past outputs, and of the law's extra state entries.
    initial : numpy.ndarray
        The start values of the initial state :math:`[\theta, b, D, \varepsilon, \mathrm{extra}]`.
    x0 : numpy.ndarray
        The past outputs :math:`[y_0, y_{-1}, \dots, y_{1-N}]`; :math:`y_{-1}, \dots, y_{1-N}` are parameters
        (:math:`y_0` is
        the first input y).
    units : Units
        The units of y and u.

    Returns
    -------
    tuple of Variable
        Inputs y, ystar_next, g; outputs u, the estimate, gamma, ebar, D0, active, status;
        parameters for the initial state and the past outputs.
    """
    Y, U = units.y, units.u
    inputs = (1, 2, 3)
    out = [
        Variable("y", 1, False, Causality.INPUT, "y_t, the measured output of sample t", "m->y", 0.0, Y),
        Variable("ystar_next", 2, False, Causality.INPUT,
                 "y*_{t+1}, the target of the next output y_{t+1}: the control u_t steers y_{t+1} to it (11)",
                 "m->ystar_next", 0.0, Y),
        Variable("g", 3, False, Causality.INPUT, "g_t >= 0, the known bound of the unmodeled term (7)", "m->g",
                 0.0, "1"),
        Variable("u", 4, False, Causality.OUTPUT,
                 "u_t, the control (11) of sample t, computed from y_t, y*_{t+1}, g_t: apply it over [t, t+1)",
                 "m->out_u", unit=U, depends=inputs),
    ]
    names = [_numbered("theta", i, d) for i in range(d)] + ["b", "D", "eps"]
    what = [f"theta_{i + 1},t, the estimate of the model parameter theta_{i + 1} (2)" for i in range(d)] + [
        "b_t, the estimate of the control gain b, kept away from 0 (12), (25)",
        "D_t, the estimate of the bound D on Delta_t / g_t (7)",
        "eps_t, the estimate of the bound eps on v_t (6)"]
    est_units = [Y] * d + [units.b, Y, Y]
    for i, (name, text, unit) in enumerate(zip(names, what, est_units)):
        out.append(Variable(name, len(out) + 1, False, Causality.OUTPUT, text + " after the update of sample t (19)",
                            f"m->out_est[{i}]", unit=unit, depends=inputs))
    out += [
        Variable("gamma", len(out) + 1, False, Causality.OUTPUT,
                 "gamma_t, the relaxation gain (25) of the update of sample t (0 at t = 0: no update)",
                 "m->out_gamma", unit="1", depends=inputs),
        Variable("ebar", len(out) + 2, False, Causality.OUTPUT,
                 "ebar_t = y_t - theta_{t-1}^T phi(x_{t-1}) - b_{t-1} u_{t-1}, the identification error (16) "
                 "(0 at t = 0)", "m->out_ebar", unit=Y, depends=inputs),
        Variable("D0", len(out) + 3, False, Causality.OUTPUT,
                 "D0(t) = eps_{t-1} + D_{t-1} g_t, the dead zone (21): no update while |ebar_t| < D0(t) "
                 "(0 at t = 0)", "m->out_D0", unit=Y, depends=inputs),
        Variable("active", len(out) + 4, True, Causality.OUTPUT,
                 "1 when the update of sample t moved the estimate (|ebar_t| >= D0(t), (15)), 0 inside the dead "
                 "zone and at t = 0", "m->out_active", depends=inputs),
        Variable("status", len(out) + 5, True, Causality.OUTPUT,
                 "0, or the status bits of a step that could not be computed (the FMI call returned an error "
                 "and the state is unchanged): 1 non-finite input, 2 invalid input (g < 0 or b = 0), "
                 "4 overflow, 8 singular control (b_t = 0)", "m->out_status", depends=inputs),
    ]
    extra = [f"initial_extra_{k + 1}" for k in range(n_extra)]
    init_names = [f"initial_{n}" for n in names] + extra
    init_text = ([f"theta_{i + 1},0, the initial estimate of theta_{i + 1} (19)" for i in range(d)]
                 + ["b_0 != 0, the initial estimate of b (19); its sign is the assumed sign of b",
                    "D_0 >= 0, the initial estimate of D (19)", "eps_0 >= 0, the initial estimate of eps (19)"]
                 + [f"entry {k + 1} of the law's own initial state (after eps)" for k in range(n_extra)])
    init_units = est_units + ["1"] * n_extra
    for i, (name, text, unit) in enumerate(zip(init_names, init_text, init_units)):
        out.append(Variable(name, len(out) + 1, False, Causality.PARAMETER, text, f"m->est0[{i}]",
                            float(initial[i]), unit))
    for k in range(1, N):
        out.append(Variable(f"y_past_{k}", len(out) + 1, False, Causality.PARAMETER,
                            f"y_{{-{k}}}, the output {k} sample(s) before t = 0 (x_0 = [y_0, y_{{-1}}, ..]; "
                            "y_0 is the first input y)", f"m->past[{k - 1}]", float(x0[k]), Y))
    return tuple(out)


def plant_variables(N: int, x0: np.ndarray, units: Units) -> tuple[Variable, ...]:
    r"""The variables of the plant FMU: inputs u, v_next, Delta_next; output y; parameters x_0.

    Parameters
    ----------
    N : int
        The number of past outputs the plant's f reads.
    x0 : numpy.ndarray
        The start values of :math:`y_0, y_{-1}, \dots, y_{1-N}`.
    units : Units
        The units of y and u.

    Returns
    -------
    tuple of Variable
    """
    Y, U = units.y, units.u
    out = [
        Variable("u", 1, False, Causality.INPUT, "u_t, the control applied over [t, t+1)", "m->u", 0.0, U),
        Variable("v_next", 2, False, Causality.INPUT,
                 "v_{t+1}, the disturbance (6) in the next output y_{t+1}, held over [t, t+1)", "m->v_next", 0.0, Y),
        Variable("Delta_next", 3, False, Causality.INPUT,
                 "Delta_{t+1}, the unmodeled term (7) in the next output y_{t+1}, held over [t, t+1)",
                 "m->Delta_next", 0.0, Y),
        Variable("y", 4, False, Causality.OUTPUT,
                 "y_t, the plant output (3) of sample t: y_{t+1} = f(x_t) + b u_t + v_{t+1} + Delta_{t+1}",
                 "m->out_y", unit=Y),
        Variable("y_0", 5, False, Causality.PARAMETER, "y_0, the output at t = 0", "m->x0[0]", float(x0[0]), Y),
    ]
    for k in range(1, N):
        out.append(Variable(f"y_past_{k}", len(out) + 1, False, Causality.PARAMETER,
                            f"y_{{-{k}}}, the output {k} sample(s) before t = 0 (x_0 = [y_0, y_{{-1}}, ..])",
                            f"m->x0[{k}]", float(x0[k]), Y))
    return tuple(out)


# -- modelDescription.xml --------------------------------------------------------------------------
def _number(x: float) -> str:
    """A start value that reads back as the same double."""
    return repr(float(x))


def _units(variables) -> list[str]:
    seen = []
    for v in variables:
        if v.unit is not None and v.unit not in seen:
            seen.append(v.unit)
    return seen


def model_description(fmi: FmiVersion, variables, *, identifier: str, name: str, description: str, token: str,
                      generator: str, sources: tuple[str, ...], stop_time: int) -> str:
    """The text of ``modelDescription.xml`` for FMI 2.0 or 3.0 co-simulation.

    Parameters
    ----------
    fmi : FmiVersion
        The standard.
    variables : tuple of Variable
        The FMU's variables (without ``time``, which FMI 3.0 gets at value reference 0).
    identifier : str
        The modelIdentifier (the binary's name and the C prefix).
    name, description : str
        modelName and the description.
    token : str
        The FMI 3.0 instantiationToken, the FMI 2.0 guid.
    generator : str
        generationTool.
    sources : tuple of str
        The C files of ``sources/`` to compile (FMI 2.0 lists them here; FMI 3.0 in
        buildDescription.xml).
    stop_time : int
        The DefaultExperiment's stopTime, in samples.

    Returns
    -------
    str
        UTF-8 XML text.
    """
    v3 = fmi is FmiVersion.FMI3
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": fmi.value, "modelName": name, ("instantiationToken" if v3 else "guid"): token,
        "description": description, "generationTool": generator, "variableNamingConvention": "flat"})
    if not v3:
        root.set("numberOfEventIndicators", "0")
    cosim = ET.SubElement(root, "CoSimulation", {"modelIdentifier": identifier, "needsExecutionTool": "false",
                                                  "canHandleVariableCommunicationStepSize": "false",
                                                  "canBeInstantiatedOnlyOncePerProcess": "false",
                                                  "canGetAndSetFMUState" if v3 else "canGetAndSetFMUstate": "true",
                                                  "canSerializeFMUState" if v3 else "canSerializeFMUstate": "true"})
    if v3:
        cosim.set("fixedInternalStepSize", "1")
        cosim.set("hasEventMode", "false")
        cosim.set("providesIntermediateUpdate", "false")
    else:
        cosim.set("canNotUseMemoryManagementFunctions", "true")
        cosim.set("canInterpolateInputs", "false")
        files = ET.SubElement(cosim, "SourceFiles")
        for src in sources:
            ET.SubElement(files, "File", {"name": src})
    units = ET.SubElement(root, "UnitDefinitions")
    for unit in _units(variables):
        ET.SubElement(units, "Unit", {"name": unit})
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError",
                                     "description": "a refused call: the reason, the state is unchanged"})
    ET.SubElement(cats, "Category", {"name": "logEvents", "description": "other messages (with logging on)"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": str(stop_time), "stepSize": "1"})
    mv = ET.SubElement(root, "ModelVariables")
    index = {}
    if v3:
        ET.SubElement(mv, "Float64", {"name": "time", "valueReference": str(TIME_VR), "causality": "independent",
                                      "variability": "continuous",
                                      "description": "time = startTime + t, t the sample index (one communication "
                                                     "step = one sample)"})
    for k, v in enumerate(variables, start=1):
        index[v.vr] = k
        attrs = {"name": v.name, "valueReference": str(v.vr), "causality": v.causality.value,
                 "variability": "fixed" if v.causality is Causality.PARAMETER else "discrete",
                 "description": v.description}
        typed = {}
        if v.start is not None:
            typed["start"] = str(int(v.start)) if v.integer else _number(v.start)
        if v.unit is not None and not v.integer:
            typed["unit"] = v.unit
        if v3:
            ET.SubElement(mv, "Int32" if v.integer else "Float64", {**attrs, **typed})
        else:
            sv = ET.SubElement(mv, "ScalarVariable", attrs)
            ET.SubElement(sv, "Integer" if v.integer else "Real", typed)
    ms = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality is Causality.OUTPUT]
    ref = (lambda v: {"valueReference": str(v.vr)}) if v3 else (lambda v: {"index": str(index[v.vr])})
    deps = (lambda v: " ".join(str(d) for d in v.depends)) if v3 else (
        lambda v: " ".join(str(index[d]) for d in v.depends))
    holder = ms if v3 else ET.SubElement(ms, "Outputs")
    for v in outputs:
        ET.SubElement(holder, "Output" if v3 else "Unknown",
                      {**ref(v), "dependencies": deps(v), "dependenciesKind": " ".join("dependent" for _ in v.depends)})
    holder = ms if v3 else ET.SubElement(ms, "InitialUnknowns")
    for v in outputs:
        ET.SubElement(holder, "InitialUnknown" if v3 else "Unknown", ref(v))
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def build_description(identifier: str, sources: tuple[str, ...], flags: tuple[str, ...]) -> str:
    """``sources/buildDescription.xml`` of an FMI 3.0 source FMU: the files and the flags the numbers need."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    conf = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": identifier})
    files = ET.SubElement(conf, "SourceFileSet", {"language": "C99", "compilerOptions": " ".join(flags)})
    for src in sources:
        ET.SubElement(files, "SourceFile", {"name": src})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


# -- the C of the variables ------------------------------------------------------------------------
def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def c_variables(variables) -> str:
    """The value-reference table of the FMU's C: storage and kind of each variable, and its name.

    Parameters
    ----------
    variables : tuple of Variable

    Returns
    -------
    str
        The C functions ``fmu_real_variable``, ``fmu_int_variable`` and ``fmu_name``.
    """
    lines = []
    for integer, ctype, fname in ((False, "double", "fmu_real_variable"), (True, "int", "fmu_int_variable")):
        lines += [f"/* value reference -> the storage of a {'Int32' if integer else 'Float64'} variable and its "
                  "kind; NULL for another reference */",
                  f"static {ctype} *{fname}(fmu_model *m, unsigned vr, int *kind)", "{"]
        chosen = [v for v in variables if v.integer is integer]
        if chosen:
            lines.append("    switch (vr) {")
            for v in chosen:
                lines.append(f"    case {v.vr}: *kind = {v.causality.c_kind}; return &{v.c};   /* {v.name} */")
            lines += ["    default: break;", "    }"]
        else:
            lines += ["    (void)m;", "    (void)vr;"]
        lines += ["    (void)kind;", "    return NULL;", "}", ""]
    lines += ["/* the name of a variable, for messages */", "static const char *fmu_name(unsigned vr)", "{",
              "    switch (vr) {", '    case 0: return "time";']
    lines += [f"    case {v.vr}: return {_c_string(v.name)};" for v in variables]
    lines += ["    default: break;", "    }", '    return "(unknown variable)";', "}"]
    return "\n".join(lines)


def c_start_values(variables) -> str:
    """The statements of ``model_reset`` that give every input and parameter its start value."""
    return "\n".join(f"    {v.c} = {_number(v.start)};" for v in variables if v.start is not None)


# -- the functions an FMU does not support, from the standard's headers -----------------------------
_TYPEDEF = re.compile(r"typedef\s+(fmi[23]Status)\s+(fmi[23]\w+)TYPE\s*\(([^;]*?)\)\s*;", re.S)


def unsupported_functions(fmi: FmiVersion, implemented: str) -> str:
    """C definitions of every function of the standard's headers not in ``implemented``.

    Each logs "not supported" and returns an error: the FMU exports every function of the
    interface, as importers look them all up.

    Parameters
    ----------
    fmi : FmiVersion
        The standard (its ``fmi2FunctionTypes.h`` or ``fmi3FunctionTypes.h`` is read).
    implemented : str
        The C text of the functions already defined.

    Returns
    -------
    str
        The C definitions.
    """
    header = resources.files(__package__).joinpath("templates", "fmu", "headers",
                                                   f"fmi{fmi.major}FunctionTypes.h").read_text(encoding="utf-8")
    header = re.sub(r"/\*.*?\*/", "", header, flags=re.S)
    out = []
    for status, name, params in _TYPEDEF.findall(header):
        if re.search(rf"\b{name}\s*\(", implemented):
            continue
        params = " ".join(params.split())
        parts = [p.strip() for p in params.split(",")]
        names = [re.sub(r"\[\s*\]$", "", p).replace("*", " ").split()[-1] for p in parts]
        first = names[0]
        body = [f"    (void){n};" for n in names[1:]]
        out.append(f"{status} {name}({params})\n{{\n" + "".join(line + "\n" for line in body)
                   + f'    return fmu_unsupported({first}, "{name}");\n}}\n')
    return "\n".join(out)
