r"""Embedded C of the adaptive law (15)-(24) and of the controller step (11) + (15)-(24).

The arithmetic comes from the CasADi code generator applied to the package's own
expressions: the law's :meth:`~symadapt.law.EstimatorLaw.casadi_function` for the update
law, and the Functions of :class:`symadapt.controller.Controller` (the law followed by the
control (11)) for the controller step. The CasADi kernel is made ``static`` and wrapped by a
short, readable C API:

- a state struct ``NAME_state`` holding ``theta[d]``, ``b``, ``D``, ``eps`` (the estimate (19)), then the
  law's own entries ``extra[NAME_NEXTRA]`` for a law with a longer state (RLS), plus the
  past outputs x and the last control u for the controller;
- ``NAME_step`` taking :math:`\chi_{t-1}` (18), :math:`g_t`, :math:`y_t` (update) or :math:`y_t`, :math:`g_t`,
  :math:`y^*_{t+1}` (controller),
  writing the new state and the diagnostics :math:`\gamma_t` (25), :math:`\bar e_t` (16), :math:`f_0` (15), :math:`D_0`
  (21),
  :math:`\|w_t\|^2` (20) and the dead-zone flag, and returning a status bit mask.

The library object is C99, allocates nothing, uses no stdio and no mutable static state
(re-entrant), and exports only ``NAME_``-prefixed symbols. A float build is single
precision throughout. See docs/codegen.md.

Modules: :mod:`~symadapt.codegen.options` (:class:`Precision`, :class:`What`,
:class:`CodegenError`), :mod:`~symadapt.codegen.prefix` (:func:`validate_prefix`),
:mod:`~symadapt.codegen.kernel` (the CasADi kernels), :mod:`~symadapt.codegen.render` (the
template renderer), :mod:`~symadapt.codegen.context` (the placeholder values) and
:mod:`~symadapt.codegen.generator` (:func:`generate`); :mod:`~symadapt.codegen.fmu_generator`
(:func:`fmu`, the controller or the plant as an FMI co-simulation FMU) with
:mod:`~symadapt.codegen.fmu_description` (its variables, modelDescription.xml). The C, Make,
CMake and README text is in the files of ``symadapt/codegen/templates`` (the FMU's in
``templates/fmu``, with the FMI standard's headers).
"""

from __future__ import annotations

from .fmu_generator import FmiVersion, FmuPart, GeneratedFmu, Units, fmu
from .generator import GeneratedCode, controller_functions, generate
from .kernel import Kernel, kernel_source
from .options import SEMANTIC_FLAGS, CodegenError, Precision, What
from .prefix import MAX_PREFIX, validate_prefix

__all__ = ["CodegenError", "FmiVersion", "FmuPart", "GeneratedCode", "GeneratedFmu", "Kernel", "MAX_PREFIX",
           "Precision", "SEMANTIC_FLAGS", "Units", "What", "controller_functions", "fmu", "generate", "kernel_source",
           "validate_prefix"]
