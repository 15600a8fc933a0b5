"""Typed errors raised at the edge of the package.

Every error names the parameter, what was expected and what was received, so a user
can fix the call without reading the traceback.
"""

from __future__ import annotations


class SymadaptError(Exception):
    """Base class of every error symadapt raises on purpose."""


class ValidationError(SymadaptError, ValueError):
    """A value given to a public function is not admissible.

    Attributes
    ----------
    parameter : str
        Name of the offending parameter, as the user spelt it.
    expected : str
        What the parameter must be.
    received : str
        A short rendering of what was passed.
    """

    def __init__(self, parameter: str, expected: str, received: object):
        self.parameter = parameter
        self.expected = expected
        self.received = _render(received)
        super().__init__(f"{parameter}: expected {expected}, received {self.received}")


class ShapeError(ValidationError):
    """An array has the wrong number of dimensions or the wrong length."""


class NonFiniteError(ValidationError):
    """An array holds NaN or infinity where finite values are required."""


class ParameterTypeError(SymadaptError, TypeError):
    """A parameter has the wrong type (for example a string where an Enum is required)."""

    def __init__(self, parameter: str, expected: str, received: object):
        self.parameter = parameter
        self.expected = expected
        self.received = _render(received)
        super().__init__(f"{parameter}: expected {expected}, received {self.received}")


class MissingBoundError(ValidationError):
    """A law needs a bound (eps, D, a parameter box, ...) that was not given."""


class CompilerUnavailable(SymadaptError, RuntimeError):
    """No working C compiler was found for the compiled batch path."""


class SymadaptWarning(UserWarning):
    """Base class of the warnings symadapt issues (notices that do not stop the work)."""


class CompilerWarning(SymadaptWarning, RuntimeWarning):
    """The compiled path is not available; the slower CasADi evaluation is used instead."""


def _render(value: object) -> str:
    """Descriptions (strings) as they are; values by repr, shortened."""
    text = value if isinstance(value, str) else repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return text
