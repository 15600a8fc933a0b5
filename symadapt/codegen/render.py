"""The template renderer: the C, Make, CMake and README text of the generated files.

Every generated file, and every longer piece of one, is a file of ``templates/`` rendered
with :class:`CTemplate`, a :class:`string.Template` whose placeholders are ``@{name}``
(or ``@name``): ``@`` appears in no C operator, unlike the ``$`` of Make's ``$(CC)`` and
CMake's ``${VAR}``, and the one ``@`` the output needs (Make's automatic variable ``$@``) is
written ``$@@``.

Two conventions on top of :mod:`string`:

- **Line guards.** A placeholder named ``if_...`` at the start of a line keeps or drops that
  line: its value is :func:`guard` of a bool, the empty string (keep) or a marker that makes
  :meth:`Renderer.render` drop the line. So one template holds the lines every build shares
  and, guarded, the lines only some builds have (``@{if_controller}``, ``@{if_extra}``).
- **Fragments.** :meth:`Renderer.fragment` renders a template that is inserted into another
  one (the wrapper into the source, the prototypes into the header): its final newline is
  dropped, so the placeholder stands on a line of its own.
"""

from __future__ import annotations

import re
import string
from functools import lru_cache
from importlib import resources

from .options import CodegenError

#: the value of a false line guard; a rendered line that contains it is dropped
_DROP = "\0"
#: what is left of a placeholder in rendered text (none may be)
PLACEHOLDER = re.compile(r"@(?:\{\s*[A-Za-z_]\w*\s*\}|[A-Za-z_])")


class CTemplate(string.Template):
    """A :class:`string.Template` with ``@`` for ``$``: ``@{prefix}_step``, ``@@`` for ``@``."""

    delimiter = "@"


def guard(keep: bool) -> str:
    """The value of a line guard ``@{if_...}``.

    Parameters
    ----------
    keep : bool
        True keeps the guarded lines, False drops them.

    Returns
    -------
    str
        ``""`` or the drop marker.
    """
    return "" if keep else _DROP


def template_names() -> tuple[str, ...]:
    """The names of every file in ``templates/``, sorted."""
    folder = resources.files(__package__).joinpath("templates")
    return tuple(sorted(p.name for p in folder.iterdir() if p.is_file()))


@lru_cache(maxsize=None)
def _load(name: str) -> CTemplate:
    path = resources.files(__package__).joinpath("templates", name)
    if not path.is_file():
        raise CodegenError(f"no template {name!r} in symadapt/codegen/templates")
    return CTemplate(path.read_text(encoding="utf-8"))


class Renderer:
    """Renders templates from one context and records which ones it used.

    Parameters
    ----------
    context : Mapping[str, str]
        The value of every placeholder: text, numbers already formatted, and the
        :func:`guard` values of the line guards.

    Attributes
    ----------
    used : list of str
        The names of the templates rendered so far, in order.
    """

    def __init__(self, context):
        self.context = dict(context)
        self.used: list[str] = []

    def render(self, name: str, **more: str) -> str:
        """The text of template ``name``, guarded lines resolved.

        Parameters
        ----------
        name : str
            A file name of ``templates/``.
        **more
            Values added to (or replacing those of) the context for this template only.

        Returns
        -------
        str
            The rendered text.

        Raises
        ------
        CodegenError
            No such template, a placeholder without a value, or a stray ``@``.
        """
        try:
            text = _load(name).substitute(self.context, **more)
        except KeyError as exc:
            raise CodegenError(f"template {name}: no value for placeholder @{{{exc.args[0]}}}") from None
        except ValueError as exc:
            raise CodegenError(f"template {name}: {exc} (write @@ for a literal @)") from None
        self.used.append(name)
        if _DROP in text:
            text = "".join(line for line in text.splitlines(keepends=True) if _DROP not in line)
        return text

    def fragment(self, name: str, **more: str) -> str:
        """:meth:`render` without the final newline: a piece to insert into another template."""
        return self.render(name, **more).removesuffix("\n")
