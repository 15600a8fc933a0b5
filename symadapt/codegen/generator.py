"""Write the generated files: :func:`generate` and what it returns, :class:`GeneratedCode`."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import casadi as cs

from .. import _outputs
from .._validate import enum_member, positive_int
from ..basis import MAX_SIZE, Basis
from ..controller import ActuatorLimits, Controller
from ..errors import ParameterTypeError, ShapeError, ValidationError
from ..gain import GainPolicy
from ..growth import warn_if_not_c1
from ..law import AdaptiveLaw, EstimatorLaw, Variant
from . import manifest
from .context import context
from .kernel import kernel_source
from .options import Precision, What
from .prefix import validate_prefix
from .render import Renderer


def controller_functions(basis: Basis, law: EstimatorLaw,
                         limits: ActuatorLimits | None = None) -> tuple[cs.Function, cs.Function]:
    r"""The controller step and the initial control, the Functions the controller build runs.

    They are :attr:`symadapt.controller.Controller.step_function` (the law (15)-(24), then
    :math:`x_t` and :math:`u_t` of (11)) and :attr:`~symadapt.controller.Controller.init_function` (:math:`u_0` of
    (11)): the same graph the closed loop simulates.

    Parameters
    ----------
    basis : Basis
        The basis :math:`\phi` (2) of the regressor.
    law : EstimatorLaw
        The estimator; ``law.d`` must equal ``basis.d``.
    limits : ActuatorLimits, optional
        Actuator limits: :math:`u_t` is the limited value of (11).

    Returns
    -------
    step, init : casadi.Function
        ``controller_step(estimate, x, u, y, g, ystar_next)`` and ``controller_init(estimate, x, ystar_next)``.

    Raises
    ------
    ParameterTypeError, ShapeError
        From :class:`~symadapt.controller.Controller`: not a Basis / law, or the d differ.
    """
    ctrl = Controller(basis, law, limits=limits)
    return ctrl.step_function, ctrl.init_function


def _file(name: str, doc: str) -> property:
    """A path property of :class:`GeneratedCode`: ``out_dir / name`` with NAME the prefix."""
    return property(lambda self: self.out_dir / name.format(prefix=self.prefix), doc=doc)


@dataclass(frozen=True)
class GeneratedCode:
    r"""What :func:`generate` wrote.

    Attributes
    ----------
    out_dir : pathlib.Path
        The output directory.
    prefix : str
        NAME, the prefix of every exported C symbol.
    precision : Precision
        The floating-point type.
    what : What
        The update law or the controller.
    d : int
        Number of basis functions.
    N : int or None
        Number of past outputs (controller), None for the update law.
    law : EstimatorLaw
        The law generated (its state has ``law.n_estimate`` = d + 3 + n_extra entries).
    basis : Basis or None
        The controller's basis (the update law's, when one was given).
    functions : tuple of casadi.Function
        The Functions whose kernels the source holds.
    limits : ActuatorLimits or None
        The controller's actuator limits (None: none, or the update law).
    plant, initial, bounds
        The model's plant, initial estimate and :math:`(\varepsilon, D)` that the controller example simulates
        (``generate(model=...)``), or None: the Section 5 example or a linear stand-in.
    templates : tuple of str
        The files of ``symadapt/codegen/templates`` rendered for this build, in order.
    kept : tuple of pathlib.Path
        Files generated there before and edited since, kept as they are (not written this
        time; ``force=True`` overwrites them), :mod:`symadapt.codegen.manifest`.
    """

    out_dir: Path
    prefix: str
    precision: Precision
    what: What
    d: int
    N: int | None
    law: EstimatorLaw
    basis: Basis | None
    functions: tuple
    limits: ActuatorLimits | None = None
    plant: object = None
    initial: object = None
    bounds: tuple | None = None
    templates: tuple[str, ...] = ()
    kept: tuple = ()

    source = _file("{prefix}.c", "``NAME.c``: the kernels and the wrapper.")
    header = _file("{prefix}.h", "``NAME.h``: types, sizes, status bits, prototypes.")
    example = _file("main.c", "``main.c``: the example (demo run and ``--stress N``).")
    makefile = _file("Makefile", "``Makefile`` of the example and the library object.")
    cmake = _file("{prefix}.cmake", "``NAME.cmake``: a CMake snippet defining the library target NAME.")
    readme = _file("README.md", "``README.md``: the C API of this build.")
    harness = _file("analysis.c", "``analysis.c``: the Frama-C EVA harness over the header's input domain.")
    analyze_script = _file("analyze.sh", "``analyze.sh``: the EVA run of ``make analyze`` and its verdict.")

    @property
    def files(self) -> tuple[Path, ...]:
        """Every file of the build: source, header, example, Makefile, CMake, README, harness, analysis
        script (each written, except those in :attr:`kept`)."""
        return (self.source, self.header, self.example, self.makefile, self.cmake, self.readme, self.harness,
                self.analyze_script)


def _resolve(d, basis, what):
    """d and the basis from the arguments: the basis' d wins; the controller's default basis
    is the Section 5 basis (d = 1)."""
    if basis is not None and not isinstance(basis, Basis):
        raise ParameterTypeError("basis", "a symadapt.Basis or None", basis)
    if d is not None:
        d = positive_int("d", d)
        if d > MAX_SIZE:  # refused before anything is built (10**8 took gigabytes)
            raise ValidationError("d", f"at most {MAX_SIZE} basis functions", d)
    if basis is not None:
        if d is not None and d != basis.d:
            raise ShapeError("d", f"d equal to the basis' d = {basis.d}", d)
        d = basis.d
    if d is None:
        d = 1
    if what is What.CONTROLLER and basis is None:
        if d != 1:
            raise ValidationError("basis", "a Basis for the controller when d != 1 (the default is "
                                  "the Section 5 basis, d = 1)", None)
        basis = Basis.paper()
    return d, basis


def _given_law(law, d, basis, gain, variant):
    """Check a law passed as is: an EstimatorLaw, no gain/variant beside it, d and basis agreeing."""
    if not isinstance(law, EstimatorLaw):
        raise ParameterTypeError("law", "a symadapt EstimatorLaw (AdaptiveLaw, a baseline, your own) or None", law)
    for name, value in (("gain", gain), ("variant", variant)):
        if value is not None:
            raise ValidationError(name, f"no {name} when law is given (the law carries its own)", value)
    if d is not None and positive_int("d", d) != law.d:
        raise ShapeError("d", f"d equal to the law's d = {law.d}", d)
    if isinstance(basis, Basis) and basis.d != law.d:
        raise ShapeError("basis", f"a basis with d = {law.d} functions (the law's)", f"d = {basis.d}")
    return law.d


def _render(code: GeneratedCode, kernel_c: str, kernels) -> tuple[dict, tuple[str, ...]]:
    """The text of every file of ``code``, and the templates used."""
    r = Renderer(context(code, kernel_c, kernels, cs.CasadiMeta.version()))
    kind = code.what.value
    r.context["tail"] = r.fragment("wrapper_tail.c")
    r.context["stress"] = r.fragment("example_stress.c")
    texts = {
        code.header: r.render("header.h", api=r.fragment(f"api_{kind}.h")),
        code.source: r.render("source.c", wrapper=r.fragment(f"wrapper_{kind}.c")),
        code.example: r.render("example.c", main=r.fragment(f"example_{kind}.c")),
        code.makefile: r.render("Makefile"),
        code.cmake: r.render("lib.cmake"),
        code.readme: r.render("README.md"),
        code.harness: r.render("analysis.c"),
        code.analyze_script: r.render("analyze.sh"),
    }
    return texts, tuple(r.used)


def generate(out_dir, *, prefix: str = "symadapt", precision: Precision = Precision.DOUBLE,
             what: What = What.UPDATE, d: int | None = None, basis: Basis | None = None,
             gain: GainPolicy | None = None, variant: Variant | None = None,
             law: EstimatorLaw | None = None, limits: ActuatorLimits | None = None,
             model=None, force: bool = False) -> GeneratedCode:
    r"""Write ``NAME.c``, ``NAME.h``, ``main.c``, ``Makefile``, ``NAME.cmake`` and ``README.md``.

    The update build runs ``law.casadi_function()`` (15)-(24); the controller build runs
    :func:`controller_functions` (the law, then the control (11)). The C text around the
    CasADi kernels comes from the templates in ``symadapt/codegen/templates``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Directory to write (created if needed). Files generated there before (recorded with
        their SHA-256 in its ``symadapt-manifest.json``, :mod:`symadapt.codegen.manifest`)
        are overwritten if unchanged and kept if edited since; any other existing file of
        the same name is refused. ``force`` overwrites both.
    prefix : str
        NAME, the prefix of every exported C symbol (validated by :func:`validate_prefix`).
    precision : Precision
        Precision.DOUBLE or Precision.FLOAT (single precision throughout).
    what : What
        What.UPDATE (the law (15)-(24)) or What.CONTROLLER (law + control (11)).
    d : int, optional
        Number of basis functions, at most ``symadapt.basis.MAX_SIZE`` (1000) (default: the law's,
        else the basis', else 1).
    basis : Basis, optional
        The basis :math:`\phi` (2); needed by What.CONTROLLER (default ``Basis.paper()`` when d = 1).
    gain : GainPolicy, optional
        The :math:`\gamma_t` policy (25) of the paper's law, default ``SingularityAvoidingGain()``.
    variant : Variant, optional
        Variant of (15)/(22)-(24) of the paper's law, default ``Variant.CORRECTED``.
    law : EstimatorLaw, optional
        Any law (a baseline, your own), used as is: d is taken from it, and ``gain`` and
        ``variant`` must then not be given. A law with a longer state (``law.n_extra > 0``)
        gets ``NAME_real extra[NAME_NEXTRA]`` after ``eps`` in the state struct. Default:
        ``AdaptiveLaw(d, variant=variant, gain=gain)``.
    limits : ActuatorLimits, optional
        The controller's actuator limits (What.CONTROLLER only): :math:`u_t` is the limited value of
        (11), and the state's u (the next regressor's :math:`u_{t-1}`) holds it.
    model : symadapt.Model, optional
        A model of your own (:func:`symadapt.load_model`): its basis and law (``basis``,
        ``d``, ``gain``, ``variant``, ``law`` are then not given), and the controller example
        (``main.c``, What.CONTROLLER) simulates its plant, from its initial estimate, with
        disturbances within its :math:`\varepsilon` and :math:`D`. Without a model the example runs the Section 5
        plant (paper basis) or a stable linear stand-in, and says which.
    force : bool
        Overwrite existing files that were not generated into ``out_dir``, or were edited
        since (default False).

    Returns
    -------
    GeneratedCode
        The paths written and what they were generated from.

    Raises
    ------
    ParameterTypeError
        An option of the wrong type (naming it), e.g. ``precision`` not a Precision.
    ValidationError
        A bad prefix, ``out_dir`` an existing file or holding a file of other origin that
        would be overwritten (without ``force``), no basis for a controller with d != 1,
        ``gain`` or ``variant`` given with ``law``.
    ShapeError
        ``d``, the basis' d and the law's d disagree.

    Warns
    -----
    GrowthWarning
        Once per basis, when the basis is not (C1) (:mod:`symadapt.growth`); the controller's
        example then explains (C2) and decodes the status of a step that cannot be computed.
    """
    prefix = validate_prefix(prefix)
    precision = enum_member("precision", precision, Precision)
    what = enum_member("what", what, What)
    example = {}
    if model is not None:
        from ..model import Model

        if not isinstance(model, Model):
            raise ParameterTypeError("model", "a symadapt.Model (symadapt.load_model)", model)
        for name, value in (("basis", basis), ("d", d), ("gain", gain), ("variant", variant), ("law", law)):
            if value is not None:
                raise ValidationError(name, f"no {name} with model (the model gives it)", value)
        basis, law = model.plant.basis, model.law
        if what is What.CONTROLLER:
            example = dict(plant=model.plant, initial=tuple(float(v) for v in model.initial[: law.d + 3]),
                           bounds=(float(model.eps), float(model.D)))
    if law is not None:
        d = _given_law(law, d, basis, gain, variant)
    else:
        variant = Variant.CORRECTED if variant is None else enum_member("variant", variant, Variant)
    if isinstance(out_dir, (str, Path)):
        out = Path(out_dir)
    else:
        raise ParameterTypeError("out_dir", "a directory path (str or pathlib.Path)", out_dir)
    if out.exists() and not out.is_dir():
        raise ValidationError("out_dir", "a directory (or a path to create one)", str(out))
    d, basis = _resolve(d, basis, what)
    if basis is not None:
        warn_if_not_c1(basis)  # (C2): the example says so, and the paper's stability result does not apply
    if law is None:
        law = AdaptiveLaw(d, variant=variant, gain=gain)
    if limits is not None and not isinstance(limits, ActuatorLimits):
        raise ParameterTypeError("limits", "a symadapt.ActuatorLimits or None", limits)
    if limits is not None and not limits.limited:
        limits = None
    if what is What.UPDATE:
        if limits is not None:
            raise ValidationError("limits", "no actuator limits for the update law (What.CONTROLLER only)",
                                  limits.describe())
        functions = (law.casadi_function(),)
    else:
        functions = controller_functions(basis, law, limits)
    kernel_c, kernels = kernel_source(list(functions), precision)
    code = GeneratedCode(out_dir=out, prefix=prefix, precision=precision, what=what, d=d,
                         N=basis.N if what is What.CONTROLLER else None, law=law,
                         basis=basis, functions=tuple(functions), limits=limits, **example)
    texts, used = _render(code, kernel_c, kernels)
    if not isinstance(force, bool):
        raise ParameterTypeError("force", "a bool", force)
    try:
        out.mkdir(parents=True, exist_ok=True)
        plan = manifest.plan(out, texts, force)  # edited files kept, foreign ones refused: before writing any
        written = [_outputs.write_text(path, text) for path, text in texts.items() if plan.writes(path)]
        plan.done(*written)
    except OSError as exc:
        raise ValidationError("out_dir", "a writable directory", f"{out} ({exc.strerror or exc})") from None
    return replace(code, templates=used, kept=tuple(plan.kept))
