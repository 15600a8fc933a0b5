"""The prefix of every exported C symbol: a C identifier the generated names can carry."""

from __future__ import annotations

import re

from ..errors import ParameterTypeError, ValidationError

_C_KEYWORDS = frozenset("""auto break case char const continue default do double else enum
extern float for goto if inline int long register restrict return short signed sizeof static
struct switch typedef union unsigned void volatile while _Bool _Complex _Imaginary _Alignas
_Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local""".split())
#: C99 5.2.4.1 guarantees 31 significant initial characters of an external identifier; the
#: longest exported name is the prefix plus "_control_init" (13 characters).
MAX_PREFIX = 18
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def validate_prefix(prefix) -> str:
    """Return ``prefix`` if it is usable as the prefix of every exported C symbol.

    Parameters
    ----------
    prefix : str
        NAME of ``NAME_step``, ``NAME_state``, ...: a C identifier, not a keyword, not a
        reserved identifier (leading underscore), not starting with ``casadi`` (the
        generator's namespace), and at most :data:`MAX_PREFIX` characters so that every
        exported name stays within C99's 31 significant characters.

    Returns
    -------
    str
        ``prefix`` unchanged.

    Raises
    ------
    ParameterTypeError
        ``prefix`` is not a string.
    ValidationError
        ``prefix`` breaks one of the rules above (the message names the rule).
    """
    if not isinstance(prefix, str):
        raise ParameterTypeError("prefix", "a string (a C identifier)", prefix)
    if not _IDENT.match(prefix):
        raise ValidationError("prefix", "a C identifier: a letter or '_' then letters, digits, '_'", prefix)
    if prefix in _C_KEYWORDS:
        raise ValidationError("prefix", "a C identifier that is not a C keyword", prefix)
    if prefix.startswith("_"):
        raise ValidationError("prefix", "an identifier not starting with '_' (reserved, C99 7.1.3)", prefix)
    if prefix.lower().startswith("casadi"):
        raise ValidationError("prefix", "an identifier not starting with 'casadi' (the generator's names)",
                              prefix)
    if len(prefix) > MAX_PREFIX:
        raise ValidationError("prefix", f"at most {MAX_PREFIX} characters (C99 31-character external names)",
                              prefix)
    return prefix
