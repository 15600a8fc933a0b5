"""The choices of the code generator (precision, what is generated) and its own error."""

from __future__ import annotations

import enum

from ..errors import SymadaptError

#: The compiler flags the numbers of the generated C depend on, added after any flags of the
#: user (the last of two contrary flags wins) by the generated Makefile and CMake snippet and
#: by the FMU build: C99; no fused multiply-add, so the C rounds as CasADi's evaluation does;
#: and every value-changing part of -ffast-math / -Ofast undone one by one (reassociation,
#: reciprocals, finite-only math, the sign of zero), so the NaN / inf tests and the rounding hold.
SEMANTIC_FLAGS = ("-std=c99", "-ffp-contract=off", "-fno-fast-math", "-fno-unsafe-math-optimizations",
                  "-fno-associative-math", "-fno-reciprocal-math", "-fno-finite-math-only", "-fsigned-zeros")


class Precision(enum.Enum):
    """Floating-point type of the generated code.

    A float build is single precision throughout: ``NAME_real`` is ``float``, every
    literal of the kernel carries the ``f`` suffix and every libm call is the ``f`` variant.
    """

    DOUBLE = "double"
    FLOAT = "float"

    @property
    def c_type(self) -> str:
        """The C type of ``NAME_real``: ``"double"`` or ``"float"``."""
        return self.value


class What(enum.Enum):
    """Which Function is generated."""

    UPDATE = "update"
    """The update law (15)-(24): (estimate, chi, g, y) -> new estimate and diagnostics."""
    CONTROLLER = "controller"
    """The update law followed by the control (11): (estimate, x, u, y, g, y*) -> new
    estimate, x, u_t and diagnostics, plus the initial control u_0."""


class CodegenError(SymadaptError, RuntimeError):
    """The CasADi output did not have the layout the wrapper expects, or a template did
    not render (a placeholder without a value): an internal error, not a user error."""
