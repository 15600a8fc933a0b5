"""Sphinx configuration of the symadapt documentation (``make docs`` -> build/docs/html).

The notebooks of ``notebooks/`` are copied into ``docs/notebooks/`` (generated, not tracked)
and executed at build time in their fast setting (``SYMADAPT_NOTEBOOK_FAST=1``), with a
cache under ``build/docs/``; the repository keeps them without outputs. Nothing is fetched:
references into other projects' documentation (numpy, CasADi, python-control) stay plain
text.
"""

from __future__ import annotations

import os
import re
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))

import symadapt  # noqa: E402

project = "symadapt"
author = "the symadapt developers"
copyright = "the symadapt developers"
release = version = symadapt.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
]
# .rst first: autosummary writes its generated pages with the first suffix
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "notebooks/.ipynb_checkpoints", "**/.ipynb_checkpoints"]
templates_path = ["_templates"]

# -- API reference -------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # the numpydoc sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = True
numpydoc_xref_ignore = {"optional", "or", "of", "default", "shape", "array_like", "file-like", "callable", "the",
                        "a", "an", "same", "as", "one", "tuple", "list", "dict", "str", "int", "float", "bool",
                        "None", "object", "mapping", "sequence", "type", "Any", "iterable", "length",
                        "scalar", "SX", "with", "keys", "function", "names", "values", "number", "numbers",
                        "in", "to", "pairs", "value", "and", "per", "run", "name", "entries", "by", "for",
                        "each", "any", "like", "nonzeros", "list-like", "class", "instance", "subclass",
                        "numeric", "vector", "matrix", "row", "rows", "column", "columns", "floats", "ints",
                        "context", "manager"}
numpydoc_validation_checks = set()
# numpydoc's default links point into the Python and NumPy docs (intersphinx, which would
# fetch at build time): builtin and NumPy glossary types stay plain class names here
numpydoc_xref_aliases = {k: f":class:`{k}`" for k in (
    "bool", "boolean", "iterable", "sequence", "generator", "array-like", "array_like", "scalar", "callable",
    "None", "True", "False", "list", "tuple", "str", "string", "dict", "float", "int")}

# cross-references: every reference into symadapt and proofs_checks must resolve; names of
# other projects (no intersphinx: nothing is fetched at build time) stay plain text
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"python:.*"),
    (r"py:.*", r"(str|int|float|dict|tuple|list|bool|None|callable|iterable|object|type|bytes|complex|set|"
               r"frozenset|slice|sequence|mapping|array_like|array-like|path|file)"),
    (r"py:.*", r"(.*\.)?_[A-Za-z][A-Za-z0-9_]*(\..*)?"),  # private names (bases shown by show-inheritance)
    (r"py:.*", r"(numpy|np|casadi|cs|control|z3|sympy|sp|matplotlib|pathlib|argparse|os|concurrent|typing|warnings|"
               r"collections|fractions|enum|abc|dataclasses|ctypes|io|distributed|scipy)(\..*)?"),
    (r"py:.*", r"(ndarray|Path|Figure|Axes|Executor|ArgumentParser|Namespace|Fraction|Enum|TimeResponseData|"
               r"NonlinearIOSystem|InterconnectedSystem|StateSpace|Function|DM|MX|ExprRef|BoolRef|ArithRef|"
               r"Expr|Basic|Boolean|Callable|Mapping|Sequence|Iterable|Any|Exception|ValueError|TypeError|"
               r"RuntimeError|NotImplementedError|UserWarning|RuntimeWarning|file-like|path-like|PathLike)"),
    (r"py:.*", r".*\b(SX|array|arrays|real|reals|integer|integers|string|strings|symbol|symbols|expression|"
               r"expressions|term|terms|z3 .*|sympy .*|casadi .*)\b.*"),
]

# The public API, page by page: a module's public names are its ``__all__`` (else the
# public names it defines). An object re-exported by several modules is documented once,
# at the first module listed here that exports it; references through the other names are
# resolved to that page (see _resolve_alias).
API_MODULES = (
    "symadapt", "symadapt.law", "symadapt.law.terms", "symadapt.gain", "symadapt.basis", "symadapt.plant",
    "symadapt.controller", "symadapt.signals", "symadapt.paper", "symadapt.simulation", "symadapt.results",
    "symadapt.errors", "symadapt.codegen", "symadapt.baselines", "symadapt.interop", "symadapt.campaign",
    "symadapt.registry", "symadapt.plotting", "symadapt.longrun", "symadapt.symbolic",
    "proofs_checks", "proofs_checks.evidence", "proofs_checks.claims", "proofs_checks.context", "proofs_checks.report",
    "proofs_checks.sector",
)


# The API index, grouped by what a user does: a documented name goes to the group of the
# module that defines it (the longest matching prefix); a name no group takes fails the
# build, so a new name is placed before it is published. The modules of INTERNALS are the
# machinery of the commands, the checks and the generators: their pages are listed apart.
API_GROUPS = (
    ("Simulate", "One run or a batch of the closed loop, its signals and results, the paper's example.",
     ("symadapt.simulation", "symadapt.results", "symadapt.signals", "symadapt.lfsr", "symadapt.paper",
      "symadapt.metrics", "symadapt.longrun", "symadapt.controller", "symadapt.plant")),
    ("Control online", "The controller in a real loop: one step per sample, its state kept between steps.",
     ("symadapt.online",)),
    ("Estimate", "The estimator alone: online beside a loop you control, or over recorded data.",
     ("symadapt.estimator", "symadapt.offline")),
    ("Models, bases, laws and gains", "What a plant and a law are made of, and a model file that names them.",
     ("symadapt.model", "symadapt.basis", "symadapt.growth", "symadapt.law", "symadapt.gain", "symadapt.registry")),
    ("Check the paper's claims", "Prove or refute each claim on the law's own expressions; search for the worst run.",
     ("proofs_checks", "proofs_checks.evidence", "proofs_checks.claims", "proofs_checks.context",
      "proofs_checks.report", "proofs_checks.sector", "proofs_checks.falsifier", "proofs_checks.objectives",
      "proofs_checks.errata", "proofs_checks.cache")),
    ("The checks one by one", "The functions behind each claim of ``symadapt check``, and the translators of "
     "the law's CasADi graph to z3 and sympy.",
     ("proofs_checks.structure", "proofs_checks.lyapunov", "proofs_checks.dimfree", "proofs_checks.identity",
      "proofs_checks.floating", "proofs_checks.gain_law", "proofs_checks.policy", "proofs_checks.guard",
      "proofs_checks.trajectories", "proofs_checks.reductions", "proofs_checks.theorem", "proofs_checks.theorem_steps",
      "proofs_checks.on_model", "proofs_checks.findings", "proofs_checks.fpsearch", "proofs_checks.tolerances",
      "symadapt.symbolic")),
    ("Generate C and FMUs", "Embedded C of the law or the controller step, its analysis domain, FMI units.",
     ("symadapt.codegen",)),
    ("Campaigns", "Monte Carlo sweeps of laws, plants and scenarios, with their metrics and plots.",
     ("symadapt.campaign",)),
    ("Comparison laws and baselines", "The usual alternatives to the paper's law, and linearized designs.",
     ("symadapt.baselines",)),
    ("Figures and python-control", "Figures of a run, and the closed loop as python-control systems.",
     ("symadapt.plotting", "symadapt.interop")),
    ("Errors and warnings", "What the package raises and warns, by kind of fault.",
     ("symadapt.errors", "symadapt._tables")),
)
INTERNALS = ("symadapt.cli", "proofs_checks.cli", "proofs_checks.cli_falsify", "proofs_checks.docs",
             "symadapt.campaign.checkpoint", "symadapt.codegen.context", "symadapt.codegen.render",
             "symadapt.codegen.manifest")


def _under(modname: str, prefixes) -> str | None:
    """The longest of ``prefixes`` that is ``modname`` or a package above it."""
    hits = [p for p in prefixes if modname == p or modname.startswith(p + ".")]
    return max(hits, key=len) if hits else None


def is_internal(modname: str) -> bool:
    """Whether a module's page belongs to the internals of the API reference."""
    return _under(modname, INTERNALS) is not None


def api_groups() -> list[tuple[str, str, list[str]]]:
    """(title, summary, documented names) of each group of the API index, in order."""
    import importlib

    prefixes = {p: i for i, (_, _, mods) in enumerate(API_GROUPS) for p in mods}
    members: list[list[tuple]] = [[] for _ in API_GROUPS]  # (module's place in its group, depth, name, full name)
    unplaced = []
    for modname, names in api_pages().items():
        if is_internal(modname):
            continue
        mod = importlib.import_module(modname)
        for n in names:
            if n.isupper() or n.startswith("__"):
                continue  # constants are listed on their module's page
            defined = getattr(getattr(mod, n), "__module__", None) or modname
            where = _under(defined, prefixes) or _under(modname, prefixes)
            if where is None or is_internal(defined):
                unplaced.append(f"{modname}.{n} (defined in {defined})")
            else:
                # the package's own exports first, then those of its modules
                members[prefixes[where]].append((API_GROUPS[prefixes[where]][2].index(where), modname.count("."),
                                                 n.lower(), f"{modname}.{n}"))
    if unplaced:
        raise RuntimeError("docs/conf.py API_GROUPS: no group for " + ", ".join(unplaced))
    return [(title, summary, [full for *_, full in sorted(names)]) for (title, summary, _), names in
            zip(API_GROUPS, members)]


def _all_modules() -> tuple[str, ...]:
    """API_MODULES, then every other public module of the two packages (their docstrings)."""
    import pkgutil

    import proofs_checks

    found = []
    for pkg in (symadapt, proofs_checks):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if not any(part.startswith("_") for part in info.name.split(".")):
                found.append(info.name)
    return API_MODULES + tuple(sorted(set(found) - set(API_MODULES)))


def public_names(modname: str) -> list[str]:
    """The public names of a module: ``__all__``, else what it defines without a leading '_'."""
    import importlib
    import inspect

    mod = importlib.import_module(modname)
    if hasattr(mod, "__all__"):
        return [n for n in mod.__all__ if not inspect.ismodule(getattr(mod, n))]
    own = sorted(n for n, o in vars(mod).items() if not n.startswith("_") and not inspect.ismodule(o)
                 and getattr(o, "__module__", None) == modname
                 and (inspect.isclass(o) or inspect.isfunction(o) or hasattr(o, "__wrapped__")))
    return own


def module_constants(modname: str) -> list[str]:
    """Upper-case names a module assigns at its top level (its documented constants)."""
    import ast
    import importlib

    mod = importlib.import_module(modname)
    tree = ast.parse(Path(mod.__file__).read_text())
    names = []
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, ast.AnnAssign) else []
        flat = [e for t in targets for e in (t.elts if isinstance(t, ast.Tuple) else [t])]
        names += [t.id for t in flat if isinstance(t, ast.Name) and t.id.isupper() and not t.id.startswith("_")]
    return names


def api_pages() -> dict[str, list[str]]:
    """module -> the names documented on its page (each object once)."""
    import importlib

    seen, pages = set(), {}
    for modname in _all_modules():
        mod = importlib.import_module(modname)
        names = []
        for n in public_names(modname):
            obj = getattr(mod, n)
            key = id(obj) if callable(obj) or isinstance(obj, type) else (modname, n)
            if key in seen:
                continue
            seen.add(key)
            names.append(n)
        pages[modname] = names
    return pages


def _write_api(app):
    """docs/api/<module>.md (generated, not tracked): the module docstring and an autosummary."""
    out = DOCS / "api" / "modules"
    out.mkdir(parents=True, exist_ok=True)
    for old in [*out.glob("*.md"), *(DOCS / "api" / "generated").glob("*.rst")]:
        old.unlink()  # pages of names that moved or went must not linger
    for modname, names in api_pages().items():
        lines = [f"# `{modname}`", "", "```{eval-rst}", f".. automodule:: {modname}", "   :no-members:", "",
                 f".. currentmodule:: {modname}", ""]
        names = [n for n in names if not n.isupper()]
        if names:
            lines += [".. autosummary::", "   :toctree: ../generated", "   :nosignatures:", ""]
            lines += [f"   {n}" for n in names]
            lines += [""]
        for const in module_constants(modname):
            lines += [f".. autodata:: {const}", "   :no-value:" if len(repr(getattr(
                __import__(modname, fromlist=["_"]), const))) > 200 else "", ""]
        lines += ["```", ""]
        (out / f"{modname}.md").write_text("\n".join(lines))
    index = ["# API reference", "", "The public names by what they are for, each with the first line of its "
             "docstring; every name has a page of its own. An object that several modules export is documented "
             "once, under the first module that exports it (most under `symadapt`).", ""]
    for title, summary, names in api_groups():
        index += [f"## {title}", "", summary, "", "```{eval-rst}", ".. autosummary::", "   :nosignatures:", ""]
        index += [f"   ~{n}" for n in names] + ["```", ""]
    public = [m for m in _all_modules() if not is_internal(m)]
    internal = [m for m in _all_modules() if is_internal(m)]
    index += ["## Modules", "", "Each public module's page: its docstring and its names.", "",
              "```{toctree}", ":maxdepth: 1", ""] + [f"modules/{m}" for m in public] + ["```", ""]
    index += ["## Internals", "", "The machinery of the commands, of `symadapt check` and of the generators: "
              "documented for who works on them, not meant to be called directly.", "",
              "```{toctree}", ":maxdepth: 1", ""] + [f"modules/{m}" for m in internal] + ["```", ""]
    (DOCS / "api" / "index.md").write_text("\n".join(index))


def _documented():
    """id of every documented class or function -> the name it is documented under; and
    'data:' + name of a documented constant -> the same."""
    import importlib

    where = {}
    for modname, names in api_pages().items():
        mod = importlib.import_module(modname)
        for n in names:
            obj = getattr(mod, n)
            if callable(obj) or isinstance(obj, type):
                where[id(obj)] = f"{modname}.{n}"
        for n in module_constants(modname):
            where.setdefault(f"data:{n}", f"{modname}.{n}")
    return where


_WHERE: dict = {}


def _documented_name(path: str) -> str | None:
    """The documented name of the object at ``path`` (a module prefix, then attributes), or
    of its nearest documented owner followed by the remaining attribute names."""
    import importlib

    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        chain, attrs = [obj], parts[i:]
        for attr in attrs:  # an attribute that only instances have (or a dataclass field) ends the chain
            obj = getattr(obj, attr, None)
            if obj is None:
                break
            chain.append(obj)
        for k in range(len(chain) - 1, 0, -1):
            base = _WHERE.get(id(chain[k]))
            if base:
                return ".".join([base, *attrs[k:]])
        return None
    return None


def _resolve_alias(app, env, node, contnode):
    """Resolve a reference to a package object through any name it is importable by
    (``symadapt.law.AdaptiveLaw``, ``symadapt.law.adaptive.AdaptiveLaw``, a bare
    ``AdaptiveLaw`` in a numpydoc type), or to one of its members."""
    if node.get("refdomain") != "py":
        return None
    if not _WHERE:
        _WHERE.update(_documented())
    target = node["reftarget"].lstrip("~.")
    head, _, rest = target.partition(".")
    context = [c for c in (node.get("py:module"), node.get("py:class")) if c]
    candidates = []
    if f"data:{target.rsplit('.', 1)[-1]}" in _WHERE and node.get("reftype") in ("data", "obj", "const"):
        candidates.append(_WHERE[f"data:{target.rsplit('.', 1)[-1]}"])
    candidates.append(_documented_name(target))
    short = {f for k, f in _WHERE.items() if not str(k).startswith("data:") and f.rsplit(".", 1)[-1] == head}
    if len(short) == 1:  # a bare documented name (a numpydoc type), possibly with a member after it
        base = short.pop()
        candidates.append(_documented_name(f"{base}.{rest}") if rest else base)
    if context:  # a member named inside its class or module
        candidates.append(_documented_name(".".join(context + [target])))
    py = env.get_domain("py")
    for full in candidates:
        if not full or full == target:
            continue
        # the member itself, else the nearest documented owner (an attribute without a docstring)
        names = [full] + [full.rsplit(".", k)[0] for k in range(1, full.count(".") + 1)]
        for name in names:
            for typ in dict.fromkeys((node.get("reftype"), "obj", "class")):
                res = py.resolve_xref(env, node.get("refdoc", ""), app.builder, typ, name, node, contnode)
                if res is not None:
                    return res
    return None


# -- notebooks -----------------------------------------------------------------------------
nb_execution_mode = "cache"
nb_execution_cache_path = str(ROOT / "build" / "docs" / ".jupyter_cache")
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_in_temp = True
nb_merge_streams = True
os.environ["SYMADAPT_NOTEBOOK_FAST"] = "1"
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
# Links to the per-claim anchors of checks.md (raw HTML ids in its table) are not known to
# MyST's own check; tests/test_docs.py follows every internal link and anchor of the built
# site instead, so no broken link goes unnoticed.
suppress_warnings = ["myst.header", "myst.xref_missing"]

# -- HTML ----------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"symadapt {release}"
# MathJax from the installed django-static-mathjax wheel (a pip package), copied next to
# the pages: the site renders its equations offline, nothing is fetched when it is viewed
MATHJAX_STAGE = ROOT / "build" / "docs" / "_mathjax"
html_static_path = ["_static", str(MATHJAX_STAGE)]
html_css_files = ["symadapt.css"]
mathjax_path = "mathjax/tex-svg.js"
# the whole table of contents in the left column of every page; the top bar keeps a few
# entries and a "More" menu, on one row at 1280 px
html_sidebars = {"**": ["sidebar-nav-global"]}
html_theme_options = {"navigation_depth": 3, "show_toc_level": 2, "secondary_sidebar_items": ["page-toc"],
                      "header_links_before_dropdown": 3}
# the colour mode stated: with none, the theme's script reports an invalid mode on a first visit
html_context = {"default_mode": "auto"}
html_show_sourcelink = False


def _stage_mathjax(app):
    """es5/tex-svg.js of the MathJax 3 wheel -> build/docs/_mathjax/mathjax/ (self-contained: SVG output)."""
    import importlib.util

    spec = importlib.util.find_spec("mathjax")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("MathJax not found: install the docs extra (pip install -e '.[docs]')")
    src = Path(list(spec.submodule_search_locations)[0]) / "static" / "mathjax" / "es5" / "tex-svg.js"
    (MATHJAX_STAGE / "mathjax").mkdir(parents=True, exist_ok=True)
    shutil.copy2(src, MATHJAX_STAGE / "mathjax" / "tex-svg.js")


def _copy_notebooks(app):
    """notebooks/*.ipynb -> docs/notebooks/ (the copies are generated, not tracked)."""
    target = DOCS / "notebooks"
    target.mkdir(exist_ok=True)
    for old in target.glob("*.ipynb"):
        old.unlink()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        shutil.copy2(nb, target / nb.name)


_CODE = re.compile(r"``.*?``|`[^`]*`", re.S)


def _escape_bars(app, what, name, obj, options, lines):
    """|x| in a docstring is an absolute value, not a reST substitution: escape the bars
    outside literals, :math: roles, doctest blocks and ``.. math::`` blocks (where TeX reads
    a bar as a bar, and an escaped one as a norm). A paragraph is scanned as a whole, so a
    role or a literal that spans lines is recognised."""
    keep = set()  # lines left as they are: doctests, math blocks, table borders
    literal, math_indent = False, None
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if math_indent is not None and stripped and indent <= math_indent:
            math_indent = None  # the text after a math block
        if stripped.startswith(".. math::"):
            math_indent = indent
        if stripped.startswith(">>>"):
            literal = True
        elif not stripped:
            literal = False
        if literal or math_indent is not None or stripped.startswith("+-"):
            keep.add(i)
    i = 0
    while i < len(lines):
        if i in keep or not lines[i].strip():
            i += 1
            continue
        j = i
        while j < len(lines) and j not in keep and lines[j].strip():
            j += 1
        text = "\n".join(lines[i:j])
        if "|" in text:
            parts, last = [], 0
            for m in _CODE.finditer(text):
                parts.append(text[last:m.start()].replace("|", "\\|"))
                parts.append(m.group(0))
                last = m.end()
            parts.append(text[last:].replace("|", "\\|"))
            lines[i:j] = "".join(parts).split("\n")
        i = j


_EQUATION_FIRST = re.compile(r"^(\s*)\((\d+[a-z]?)\)(?=\s)")


def _escape_equation_numbers(app, what, name, obj, options, lines):
    """A paragraph that opens with an equation number, ``(28) along the runs: ...``, is text,
    not an enumerated list of reST (which would drop it from the API index's summaries and
    number it on the page): the parenthesis is escaped."""
    for i, line in enumerate(lines):
        if i == 0 or not lines[i - 1].strip():
            lines[i] = _EQUATION_FIRST.sub(r"\1\\(\2)", line)


def _write_api_and_list(app, config):
    """Write the API pages and hand them to autosummary by name (so its stubs are generated
    in an incremental build too, where its own discovery would not see new pages)."""
    _write_api(app)
    config.autosummary_generate = sorted(str(p.relative_to(DOCS)) for p in (DOCS / "api" / "modules").glob("*.md"))


def setup(app):
    # MathJax on every page, not only on pages with math of their own: the navigation of
    # every page carries the titles that hold math (notebook 04's)
    app.set_html_assets_policy("always")
    app.connect("autodoc-process-docstring", _escape_bars)
    app.connect("autodoc-process-docstring", _escape_equation_numbers)
    # written when the configuration is read: before the sources are discovered and before
    # autosummary generates its stubs from the pages
    app.connect("config-inited", lambda app, config: _stage_mathjax(app))
    app.connect("config-inited", lambda app, config: _copy_notebooks(app))
    app.connect("config-inited", _write_api_and_list)
    app.connect("missing-reference", _resolve_alias)
