"""The choices of the code generator (precision, what is generated) and its own error."""

from __future__ import annotations

import enum

from ..errors import SymadaptError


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
