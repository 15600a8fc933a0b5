"""Translators from CasADi SX expression graphs to proof objects.

The package defines the plant, the law (15)-(24) and the gain policies (25) once, as CasADi
SX expressions. The proof layer (``proofs_checks``) reasons about *those* expressions: the
functions here walk the instruction list of a ``casadi.Function`` (``n_instructions``,
``instruction_id``, ``instruction_input``, ``instruction_output``, ``instruction_constant``)
and rebuild every instruction in a target algebra:

- :func:`to_z3` -> z3 real/boolean terms (nonlinear real arithmetic, SMT);
- :func:`to_sympy` -> sympy expressions (exact algebra, ``Piecewise`` for branches).

Operations outside the supported set raise :class:`UnsupportedOperationError` naming the
CasADi operation code; nothing is silently approximated. Every fault of a translation or an
evaluation is a :class:`TranslationError`.
"""

from ._graph import TranslationError, UnsupportedOperationError, op_name, supported_ops
from .sympy_backend import to_sympy
from .z3_backend import Z3Translation, to_z3

__all__ = ["TranslationError", "UnsupportedOperationError", "Z3Translation", "op_name", "supported_ops", "to_sympy",
           "to_z3"]
