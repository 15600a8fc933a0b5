"""Typed errors raised at the edge of the package.

Every error names the parameter, what was expected and what was received, so a user
can fix the call without reading the traceback.
"""

from __future__ import annotations


class SymadaptError(Exception):
    """Base class of every error symadapt raises on purpose.

    Catch it to handle any of the package's typed errors at once; each concrete error is
    also a subclass of the matching built-in (``ValueError``, ``TypeError``,
    ``ArithmeticError``, ``RuntimeError`` or ``NotImplementedError``). By kind of fault:
    the input (:class:`ValidationError`, :class:`ParameterTypeError`), the arithmetic of
    admissible input (:class:`NumericalError`), the build of compiled code
    (:class:`BuildError`), the translation of a graph (``symadapt.symbolic.TranslationError``).
    """


class _ParameterError(SymadaptError):
    """The common form of the errors about one parameter: ``PARAMETER: expected WHAT,
    received VALUE`` (:class:`ValidationError` and :class:`ParameterTypeError`)."""

    def __init__(self, parameter: str, expected: str, received: object):
        self.parameter = parameter
        self.expected = expected
        self.received = _render(received)
        super().__init__(f"{parameter}: expected {expected}, received {self.received}")


class ValidationError(_ParameterError, ValueError):
    """A value given to a public function is not admissible.

    The message reads ``PARAMETER: expected WHAT, received VALUE`` (docs/conventions.md).

    Parameters
    ----------
    parameter : str
        Name of the offending parameter, as the user spelt it.
    expected : str
        What the parameter must be.
    received : object
        What was passed: a string is shown as it is (a description), any other value by
        its ``repr``; either is cut to 80 characters.

    Attributes
    ----------
    parameter : str
        Name of the offending parameter, as the user spelt it.
    expected : str
        What the parameter must be.
    received : str
        A short rendering of what was passed.

    Examples
    --------
    >>> from symadapt.errors import ValidationError
    >>> err = ValidationError("gamma", "a number in the open interval (0, 2)", 2.5)
    >>> str(err)
    'gamma: expected a number in the open interval (0, 2), received 2.5'
    >>> err.parameter, err.received, isinstance(err, ValueError)
    ('gamma', '2.5', True)
    """


class ShapeError(ValidationError):
    """An array has the wrong number of dimensions or the wrong length.

    A subclass of :class:`ValidationError`, built with the same arguments.
    """


class NonFiniteError(ValidationError):
    """A value holds NaN or infinity where finite values are required.

    A subclass of :class:`ValidationError`, built with the same arguments; for an array
    ``received`` names the first offending index.
    """


class NumericalError(SymadaptError, ArithmeticError):
    """Admissible inputs whose computation fails in floating point (not a fault of the input).

    The base of the numerical faults (:class:`NumericalOverflowError`); a subclass of
    ``ArithmeticError``, not of :class:`ValidationError`: the inputs were admissible.
    """


class NumericalOverflowError(_ParameterError, NumericalError, OverflowError):
    r"""Finite inputs whose step is not finite in double precision (an overflow).

    Raised by :meth:`symadapt.EstimatorLaw.step` when every input is finite but an output
    is not: :math:`\|w_t\|^2 = 1 + \|\chi\|^2 + g_t^2` or :math:`D_0 = \varepsilon + D g_t` overflowing (the paper's
    law turns both into a non-finite estimate, :func:`symadapt.law.terms.normalized_step`),
    or the update itself. ``parameter`` names the input of largest magnitude, the likely
    cause; ``received`` shows it and the outputs that are not finite. The simulators stop
    such a run instead (status "overflow"), and the generated C returns STATUS_OVERFLOW.
    A :class:`NumericalError` (and ``OverflowError``), not a :class:`ValidationError`: the
    inputs are admissible, their step is not representable.

    Examples
    --------
    >>> import symadapt as sa
    >>> sa.AdaptiveLaw(1).step([0.0, 1.0, 0.0, 0.0], [0.0, 1.0], 1e155, 1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    symadapt.errors.NumericalOverflowError: g: expected inputs whose step is finite in double precision, ...
    """


class ParameterTypeError(_ParameterError, TypeError):
    """A parameter has the wrong type (for example a string where an Enum is required).

    A subclass of ``TypeError`` (not of :class:`ValidationError`); the message reads
    ``PARAMETER: expected WHAT, received VALUE``.

    Parameters
    ----------
    parameter : str
        Name of the offending parameter.
    expected : str
        What the parameter must be.
    received : object
        What was passed (a string as it is, anything else by ``repr``; cut to 80 characters).

    Attributes
    ----------
    parameter, expected, received : str
        As for :class:`ValidationError`.

    Examples
    --------
    >>> from symadapt.errors import ParameterTypeError
    >>> str(ParameterTypeError("backend", "one of Backend.AUTO, Backend.COMPILED", "auto"))
    'backend: expected one of Backend.AUTO, Backend.COMPILED, received auto'
    """


class MissingBoundError(ValidationError):
    r"""A law needs prior knowledge (:math:`\varepsilon`, :math:`D`, a parameter box, a reference, ...) that was
    not given.

    A subclass of :class:`ValidationError`; ``received`` is ``None``.
    """


class BuildError(SymadaptError, RuntimeError):
    """The compiled path cannot be built: no compiler (:class:`CompilerUnavailable`) or a
    compiler that failed (:class:`CompilerError`).

    Catch it where either fault means the same (``Backend.AUTO`` falls back to CasADi with a
    :class:`CompilerWarning`; ``Backend.COMPILED`` and ``ControllerBackend.C`` raise). A
    subclass of ``RuntimeError``.
    """


class CompilerUnavailable(BuildError):
    """No working C compiler was found (none among ``$CC``, cc, gcc, clang), or its
    configuration is invalid (``$SYMADAPT_CC_TIMEOUT``).

    Raised by the compiled batch path (``simulate_batch(..., backend=Backend.COMPILED)``)
    and the C controller; the message is the reason. A :class:`BuildError`.
    """


class CompilerError(BuildError):
    """The C compiler ran but did not produce a working library.

    It failed, ran longer than ``$SYMADAPT_CC_TIMEOUT`` seconds (default 300), exited 0
    without writing its output (``CC=/bin/true``), or wrote a file that does not load as
    the library it should be. A :class:`BuildError` like :class:`CompilerUnavailable`
    (not a subclass of it), so ``Backend.AUTO`` falls back to CasADi (with a
    :class:`CompilerWarning`) as when there is no compiler, and ``Backend.COMPILED`` raises it.

    Parameters
    ----------
    message : str
        What failed.
    stderr : str
        The compiler's error output (the last 2000 characters are appended to the message).

    Attributes
    ----------
    stderr : str
        The compiler's error output.

    Examples
    --------
    >>> from symadapt.errors import CompilerError
    >>> err = CompilerError("compiling the closed-loop step with cc failed", "cc: error: x")
    >>> print(err)
    compiling the closed-loop step with cc failed:
    cc: error: x
    >>> isinstance(err, RuntimeError)
    True
    """

    def __init__(self, message: str, stderr: str = ""):
        self.stderr = stderr
        tail = stderr.strip()[-2000:]
        super().__init__(f"{message}:\n{tail}" if tail else message)


class SymadaptWarning(UserWarning):
    """Base class of the warnings symadapt issues (notices that do not stop the work)."""


class CompilerWarning(SymadaptWarning, RuntimeWarning):
    """The compiled path is not available; the slower CasADi evaluation is used instead.

    Issued by ``simulate_batch(..., backend=Backend.AUTO)`` when compilation raised a
    :class:`BuildError`.
    """


class CacheWarning(SymadaptWarning, RuntimeWarning):
    """The compile cache directory was refused; a private temporary directory is used instead.

    Issued once per directory when it is owned by another user, writable by the group or
    others, or cannot be created or written (docs/reliability.md).
    """


def _render(value: object) -> str:
    """Descriptions (strings) as they are; values by repr (NumPy scalars as the Python
    number they hold), shortened."""
    if type(value).__module__ == "numpy" and getattr(value, "shape", None) == ():
        value = value.item()
    text = value if isinstance(value, str) else repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return text
