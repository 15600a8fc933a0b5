r"""The controller, or the plant (3), as an FMI 2.0 / 3.0 co-simulation FMU: :func:`fmu`.

The controller FMU wraps the generated controller C (:func:`symadapt.codegen.generate`,
``What.CONTROLLER``, double): at the communication point t the outputs are those of
``NAME_step(state_{t-1}, y_t, g_t, ystar_next_t)`` (at t = 0, ``NAME_control_init``), with direct
feedthrough from the inputs, and ``doStep(t, 1)`` makes that step final. The plant FMU is the
CasADi kernel of :meth:`symadapt.Plant.output_expression`: its output at t is :math:`y_t`, and
``doStep(t, 1)`` computes :math:`y_{t+1}` from :math:`u_t`, :math:`v_{t+1}`, :math:`\Delta_{t+1}` (no feedthrough), so
the two
connect without an algebraic loop. Each FMU carries its C sources and the FMI headers (a
source FMU) and, when a C compiler is found, a binary for this platform built with the flags
the numbers depend on (:data:`~symadapt.codegen.options.SEMANTIC_FLAGS`). See
docs/fmu.md.
"""

from __future__ import annotations

import enum
import hashlib
import platform
import sys
import tempfile
import uuid
import warnings
import zipfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as cs

from .. import _outputs
from .. import _validate as val
from .._version import __version__
from ..basis import Basis
from ..errors import CompilerWarning, ParameterTypeError, ValidationError
from ..gain import GainPolicy
from ..law import EstimatorLaw, Variant
from ..plant import Plant
from .context import work_declarations
from .fmu_description import (
    Causality,
    FmiVersion,
    Units,
    Variable,
    build_description,
    c_start_values,
    c_variables,
    controller_variables,
    model_description,
    plant_variables,
    unsupported_functions,
)
from .generator import generate
from .kernel import kernel_source
from .options import SEMANTIC_FLAGS, What
from .prefix import validate_prefix
from .render import Renderer, guard

#: flags of the FMU's binary: a shared library, and the flags the numbers depend on
FMU_CFLAGS = ("-O2", "-fPIC", "-shared", *SEMANTIC_FLAGS)
_HEADERS = {FmiVersion.FMI2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
            FmiVersion.FMI3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed, so the same model gives the same file
_STOP_TIME = 100


class FmuPart(enum.Enum):
    """What an FMU holds."""

    CONTROLLER = "controller"
    """The adaptive controller: the law (15)-(24), then the control (11)."""
    PLANT = "plant"
    """The plant (3): y_{t+1} = f(x_t) + b u_t + v_{t+1} + Delta_{t+1}."""


@dataclass(frozen=True)
class GeneratedFmu:
    """What :func:`fmu` wrote.

    Attributes
    ----------
    path : pathlib.Path
        The ``.fmu`` file.
    part : FmuPart
        The controller or the plant.
    fmi : FmiVersion
        FMI 2.0 or 3.0.
    identifier : str
        The modelIdentifier: the name of the binary and the prefix of the controller's C.
    variables : tuple of Variable
        The FMU's variables (FMI 3.0 adds ``time`` at value reference 0).
    files : tuple of str
        The paths inside the archive.
    binary : str or None
        The path of the binary inside the archive, None when no C compiler was found (a
        source-only FMU).
    """

    path: Path
    part: FmuPart
    fmi: FmiVersion
    identifier: str
    variables: tuple[Variable, ...]
    files: tuple[str, ...]
    binary: str | None

    @property
    def size(self) -> int:
        """The size of the ``.fmu`` file in bytes."""
        return self.path.stat().st_size

    def variable(self, name: str) -> Variable:
        """The variable called ``name`` (KeyError when there is none)."""
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)


def platform_directory(fmi: FmiVersion) -> tuple[str, str] | None:
    """The ``binaries/`` folder of this platform and the binary's suffix, None when FMI names none.

    Parameters
    ----------
    fmi : FmiVersion
        FMI 3.0 uses platform tuples (``x86_64-linux``), FMI 2.0 the older names (``linux64``).

    Returns
    -------
    (str, str) or None
        For example ``("x86_64-linux", ".so")``.
    """
    arch = {"x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64",
            "i386": "x86", "i686": "x86", "x86": "x86"}.get(platform.machine().lower())
    system = ("linux" if sys.platform.startswith("linux") else "darwin" if sys.platform == "darwin"
              else "windows" if sys.platform in ("win32", "cygwin") else None)
    if arch is None or system is None:
        return None
    suffix = {"linux": ".so", "darwin": ".dylib", "windows": ".dll"}[system]
    if fmi is FmiVersion.FMI3:
        return f"{arch}-{system}", suffix
    bits = "32" if arch == "x86" else "64"
    return {"linux": "linux", "darwin": "darwin", "windows": "win"}[system] + bits, suffix


def _controller_sources(basis, law, gain, variant, identifier):
    """The controller C (NAME.c, NAME.h) of :func:`generate` and what it was built from."""
    with tempfile.TemporaryDirectory() as tmp:
        code = generate(tmp, prefix=identifier, what=What.CONTROLLER, basis=basis, law=law, gain=gain,
                        variant=variant)
        return {code.source.name: code.source.read_text(), code.header.name: code.header.read_text()}, code


def _default_plant(basis: Basis | None) -> Plant:
    from ..paper import THETA, B

    if basis is not None and basis.name != "paper":
        raise ValidationError("plant", "a symadapt.Plant for a basis other than the Section 5 one", None)
    return Plant(theta=[THETA], b=B, basis=Basis.paper())


def _default_initial(basis: Basis, law: EstimatorLaw):
    r"""The Section 5 start for its own basis and law defaults; else :math:`\theta = 0`, :math:`b = 1`, :math:`D =
    \varepsilon = 0`."""
    from ..paper import INITIAL

    if basis.name == "paper" and law.d == 1:
        return INITIAL
    return [0.0] * law.d + [1.0, 0.0, 0.0]


def _render(fmi: FmiVersion, part: FmuPart, context: dict) -> str:
    """The text of ``sources/fmu.c``: the model part, the variables, the FMI functions."""
    r = Renderer(context)
    api = r.fragment(f"fmu/api_fmi{fmi.major}.c", unsupported="")
    implemented = r.fragment(f"fmu/model_{part.value}.c") + api
    api = r.fragment(f"fmu/api_fmi{fmi.major}.c", unsupported=unsupported_functions(fmi, implemented))
    return r.render("fmu/fmu.c", model=r.fragment(f"fmu/model_{part.value}.c"), api=api)


def _plant_model(plant: Plant):
    """The plant's CasADi kernel y = f(x) + b u + v + Delta (3) and the template values around it."""
    x = cs.SX.sym("x", plant.N)
    u, v, delta = cs.SX.sym("u"), cs.SX.sym("v"), cs.SX.sym("Delta")
    fn = cs.Function("plant_output", [x, u, v, delta], [plant.output_expression(x, u, v, delta)],
                     ["x", "u", "v", "Delta"], ["y"])
    from .options import Precision

    kernel_c, (k,) = kernel_source([fn], Precision.DOUBLE)
    bind = "".join(f"    {line}\n" for line in ("arg[0] = x;", "arg[1] = &m->u;", "arg[2] = &m->v_next;",
                                                   "arg[3] = &m->Delta_next;", "res[0] = &y;"))
    return dict(kernels=kernel_c, work=work_declarations("fmu", k), bind=bind, call=k.call, N=str(plant.N))


def _token(*texts: str) -> str:
    """A token derived from the FMU's content: the same model gives the same token."""
    digest = hashlib.sha256("\0".join(texts).encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16])) + "}"


def _check_target(path, force: bool) -> Path:
    if not isinstance(path, (str, Path)):
        raise ParameterTypeError("path", "a file path ending in .fmu (str or pathlib.Path)", path)
    out = Path(path)
    if out.suffix != ".fmu":
        raise ValidationError("path", "a file name ending in .fmu", str(out))
    if not isinstance(force, bool):
        raise ParameterTypeError("force", "a bool", force)
    if out.is_dir() and not out.is_symlink():
        raise ValidationError("path", "a file path (it is a directory)", str(out))
    if out.is_symlink() and not force:  # never followed: with force the link itself is replaced
        raise ValidationError("path", "a new file, or an FMU symadapt wrote (it is a symbolic link; give "
                              "force=True / --force to replace the link, never its target)", str(out))
    if out.exists() and not out.is_symlink() and not force and not _written_by_symadapt(out):
        raise ValidationError("path", "a new file, or an FMU symadapt wrote (give force=True / --force to "
                              "overwrite another file)", str(out))
    return out


def _written_by_symadapt(path: Path) -> bool:
    try:
        with zipfile.ZipFile(path) as zf:
            return 'generationTool="symadapt' in zf.read("modelDescription.xml").decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile):
        return False


def _compile(sources: dict[str, str], fmi: FmiVersion, identifier: str, c_files: tuple[str, ...]):
    """The binary for this platform (its archive path and bytes), or None without a C compiler."""
    from .._compiled import cc, find_compiler

    where = platform_directory(fmi)
    compiler = find_compiler()
    if where is None or compiler is None:
        reason = "no C compiler was found" if compiler is None else f"FMI names no platform for {sys.platform}"
        warnings.warn(f"the FMU carries its C sources only: {reason} (compile sources/ with "
                      f"{' '.join(SEMANTIC_FLAGS)})", CompilerWarning, stacklevel=3)
        return None
    folder, suffix = where
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in sources.items():
            (Path(tmp) / name).write_text(text)
        out = Path(tmp) / f"{identifier}{suffix}"
        cc.checked([*cc.argv(compiler), *FMU_CFLAGS, f"-I{tmp}", *(str(Path(tmp) / f) for f in c_files),
                    "-o", str(out), "-lm"], "compiling the FMU", out)
        return f"binaries/{folder}/{identifier}{suffix}", out.read_bytes()


def fmu(path, *, part: FmuPart = FmuPart.CONTROLLER, fmi: FmiVersion = FmiVersion.FMI3,
        basis: Basis | None = None, law: EstimatorLaw | None = None, gain: GainPolicy | None = None,
        variant: Variant | None = None, plant: Plant | None = None, initial=None, x0=None,
        identifier: str | None = None, units: Units | None = None, force: bool = False) -> GeneratedFmu:
    r"""Write the controller (or the plant) as an FMI co-simulation FMU.

    Time at the FMU boundary: one communication step is one sample; at the communication
    point t the inputs are the values of sample t. The controller's inputs are :math:`y_t`, ``ystar_next``
    = :math:`y^*_{t+1}` (the target of the next output) and :math:`g_t`; its outputs :math:`u_t`, the estimate after the
    update of t, :math:`\gamma_t`, :math:`\bar e_t`, the dead zone :math:`D_0(t)`, ``active`` and ``status`` depend on
    them
    directly. The plant's output is :math:`y_t`; ``doStep(t, 1)`` computes :math:`y_{t+1}` from its inputs :math:`u_t`,
    ``v_next`` = :math:`v_{t+1}` and ``Delta_next`` = :math:`\Delta_{t+1}`. A doStep of another size than 1, a NaN or
    inf input and a step the C refuses (its status) are FMI errors, logged, that leave the
    state as it was.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.fmu`` file to write (its directory is created). An existing file is
        overwritten only if symadapt wrote it, or with ``force``.
    part : FmuPart
        ``FmuPart.CONTROLLER`` (default) or ``FmuPart.PLANT``.
    fmi : FmiVersion
        ``FmiVersion.FMI3`` (default) or ``FmiVersion.FMI2``.
    basis : Basis, optional
        The controller's basis :math:`\phi` (2) (default the Section 5 basis); for the plant, its basis
        must be ``plant.basis``.
    law, gain, variant
        The controller's law, as for :func:`symadapt.codegen.generate`.
    plant : Plant, optional
        The plant of the plant FMU (default the Section 5 plant, for the Section 5 basis).
    initial : array_like, optional
        The start values of the controller's initial-estimate parameters :math:`[\theta, b, D, \varepsilon]`
        (or the law's full state). Default: [1.5, 0.5, 0, 0] for the Section 5 basis and
        law, else :math:`\theta = 0`, :math:`b = 1`, :math:`D = \varepsilon = 0`.
    x0 : array_like, optional
        The past outputs :math:`[y_0, y_{-1}, \dots, y_{1-N}]` (default zeros): the start values of the
        parameters ``y_past_k`` (and the plant's ``y_0``).
    identifier : str, optional
        The modelIdentifier, a C prefix (:func:`~symadapt.codegen.validate_prefix`); default
        ``symadapt_ctrl`` / ``symadapt_plant``.
    units : Units, optional
        The units of y and u named in modelDescription.xml (default ``"1"`` for both).
    force : bool
        Overwrite an existing file that symadapt did not write.

    Returns
    -------
    GeneratedFmu
        The file and what it holds.

    Raises
    ------
    ParameterTypeError, ValidationError, ShapeError, NonFiniteError
        A bad option, naming it (as :func:`~symadapt.codegen.generate`; ``initial`` and ``x0``
        as :func:`symadapt.simulate`).
    CompilerError
        A C compiler was found but did not build the binary.

    Warns
    -----
    CompilerWarning
        No C compiler: the FMU carries its sources only.
    GrowthWarning
        The basis is not (C1) (:mod:`symadapt.growth`).
    """
    part = val.enum_member("part", part, FmuPart)
    fmi = val.enum_member("fmi", fmi, FmiVersion)
    out = _check_target(path, force)
    if units is None:
        units = Units()
    elif not isinstance(units, Units):
        raise ParameterTypeError("units", "a symadapt.codegen.fmu_description.Units", units)
    if part is FmuPart.CONTROLLER:
        if plant is not None:
            raise ValidationError("plant", "no plant for the controller FMU", plant)
        identifier = validate_prefix("symadapt_ctrl" if identifier is None else identifier)
        sources, code = _controller_sources(basis, law, gain, variant, identifier)
        law, basis = code.law, code.basis
        start = law.check_initial(_default_initial(basis, law) if initial is None else initial)
        past = val.past_outputs("x0", x0, basis.N)
        variables = controller_variables(law.d, basis.N, law.n_extra, start, past, units)
        ctx = dict(prefix=identifier, PREFIX=identifier.upper(), npast_slots=str(max(basis.N - 1, 1)),
                   if_extra=guard(law.n_extra > 0), includes=f'#include "{identifier}.h"')
        description = f"adaptive controller: {code.law.describe()}, basis '{basis.name}' (N={basis.N}, d={basis.d})"
        c_files = (f"{identifier}.c", "fmu.c")
        convention = (" * Controller: inputs y = y_t, ystar_next = y*_{t+1}, g = g_t; outputs u = u_t and the\n"
                      " * estimate after the update of t, computed from the inputs as set (direct feedthrough).")
    else:
        for name, value in (("law", law), ("gain", gain), ("variant", variant), ("initial", initial)):
            if value is not None:
                raise ValidationError(name, f"no {name} for the plant FMU", value)
        if plant is None:
            plant = _default_plant(basis)
        elif not isinstance(plant, Plant):
            raise ParameterTypeError("plant", "a symadapt.Plant", plant)
        if basis is not None and basis is not plant.basis:
            raise ValidationError("basis", "the plant's own basis (or none)", basis)
        identifier = validate_prefix("symadapt_plant" if identifier is None else identifier)
        past = val.past_outputs("x0", x0, plant.N)
        variables = plant_variables(plant.N, past, units)
        ctx = dict(_plant_model(plant), includes="")
        sources = {}
        description = f"plant (3) '{plant.name}': theta = {list(plant.theta)}, b = {plant.b}, basis " \
                      f"'{plant.basis.name}' (N={plant.N}, d={plant.d})"
        c_files = ("fmu.c",)
        convention = (" * Plant: output y = y_t; doStep(t, 1) computes y_{t+1} from u = u_t, v_next = v_{t+1},\n"
                      " * Delta_next = Delta_{t+1} (no direct feedthrough).")
    header = f'#include "fmi{fmi.major}Functions.h"'
    ctx.update(fmi_version=fmi.value, part=part.value, model_identifier=identifier, description=description,
               time_convention=convention, includes=(ctx["includes"] + "\n" + header).strip(),
               variables=c_variables(variables), start_values=c_start_values(variables))
    ctx["token"] = _token(fmi.value, identifier, description, repr(variables), *sources.values(),
                          _render(fmi, part, {**ctx, "token": ""}))
    sources["fmu.c"] = _render(fmi, part, ctx)
    folder = resources.files(__package__).joinpath("templates", "fmu", "headers")
    for name in _HEADERS[fmi]:
        sources[name] = folder.joinpath(name).read_text(encoding="utf-8")
    files = {"modelDescription.xml": model_description(
        fmi, variables, identifier=identifier, name=identifier, description=description, token=ctx["token"],
        generator=f"symadapt {__version__}", sources=c_files, stop_time=_STOP_TIME)}
    if fmi is FmiVersion.FMI3:
        files["sources/buildDescription.xml"] = build_description(identifier, c_files, SEMANTIC_FLAGS)
    files.update({f"sources/{name}": text for name, text in sources.items()})
    binary = _compile(sources, fmi, identifier, c_files)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with _outputs.atomic_open(out, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            for name, text in files.items():
                zf.writestr(zipfile.ZipInfo(name, _ZIP_TIME), text.encode("utf-8"), zipfile.ZIP_DEFLATED)
            if binary is not None:
                info = zipfile.ZipInfo(binary[0], _ZIP_TIME)
                info.external_attr = 0o755 << 16
                zf.writestr(info, binary[1], zipfile.ZIP_DEFLATED)
    except OSError as exc:
        raise ValidationError("path", "a writable file", f"{out} ({exc.strerror or exc})") from None
    names = tuple(files) + ((binary[0],) if binary is not None else ())
    return GeneratedFmu(path=out, part=part, fmi=fmi, identifier=identifier, variables=variables, files=names,
                        binary=binary[0] if binary is not None else None)


__all__ = ["FMU_CFLAGS", "Causality", "FmiVersion", "FmuPart", "GeneratedFmu", "Units", "Variable", "fmu",
           "platform_directory"]
