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
#: base names NAME.c / NAME.h must not take: the generated example (main.c), the headers of
#: ISO C (C11 7.1.2) and common POSIX headers (a NAME.h next to the code shadows them)
FILE_NAMES = frozenset("""main assert complex ctype errno fenv float inttypes iso646 limits locale math
setjmp signal stdalign stdarg stdatomic stdbool stddef stdint stdio stdlib stdnoreturn string tgmath threads
time uchar wchar wctype unistd fcntl pthread dlfcn dirent sched semaphore strings termios poll syslog
regex glob fnmatch libgen netdb pwd grp spawn alloca malloc memory endian features""".split())
#: ISO C's future library directions (C11 7.31): function names beginning with these and a
#: lowercase letter are reserved (NAME_step would be one)
_RESERVED_FUNCTIONS = re.compile(r"(str|mem|wcs|is|to)[a-z]")
#: macros beginning so are reserved by <signal.h> and <locale.h> (C11 7.31.5, 7.31.7); the
#: macros NAME_OK, NAME_D, ... are the prefix upper-cased
_RESERVED_MACROS = re.compile(r"(SIG[A-Z_]|LC_[A-Z])")


def validate_prefix(prefix) -> str:
    """Return ``prefix`` if it is usable as the prefix of every exported C symbol.

    Parameters
    ----------
    prefix : str
        NAME of ``NAME_step``, ``NAME_state``, ...: a C identifier, not a keyword, not a
        reserved identifier (leading underscore), not starting with ``casadi`` (the
        generator's namespace), and at most :data:`MAX_PREFIX` characters so that every
        exported name stays within C99's 31 significant characters; and colliding with
        nothing the code is compiled with: at least 2 characters (a one-letter prefix makes
        macros such as ``X_OK``, ``R_OK``, ``F_OK`` of <unistd.h>), not a file name in
        ``FILE_NAMES`` in any case (``main`` would overwrite the example ``main.c``,
        ``math`` would make a ``math.h`` that shadows <math.h>), not beginning with ``str``,
        ``mem``, ``wcs``, ``is`` or ``to`` and a lowercase letter (function names ISO C
        reserves), and not such that ``NAME_OK`` begins with ``SIG`` or ``LC_`` and a
        letter (macros reserved by <signal.h> and <locale.h>).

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
    if len(prefix) < 2:
        raise ValidationError("prefix", "at least 2 characters (a one-letter NAME makes macros such as X_OK, "
                              "F_OK of <unistd.h>)", prefix)
    if prefix.lower() in FILE_NAMES:
        raise ValidationError("prefix", "a name that is not a generated file (main.c) nor a standard header "
                              "(NAME.h would shadow it)", prefix)
    if _RESERVED_FUNCTIONS.match(prefix):
        raise ValidationError("prefix", "a name not beginning with str, mem, wcs, is or to and a lowercase "
                              "letter (function names reserved by ISO C, C11 7.31)", prefix)
    if _RESERVED_MACROS.match(prefix.upper() + "_OK"):
        raise ValidationError("prefix", "a name whose upper-cased macros do not begin with SIG or LC_ "
                              "(reserved by <signal.h>, <locale.h>)", prefix)
    if len(prefix) > MAX_PREFIX:
        raise ValidationError("prefix", f"at most {MAX_PREFIX} characters (C99 31-character external names)",
                              prefix)
    return prefix
