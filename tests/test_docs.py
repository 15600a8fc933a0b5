"""The documentation site builds with warnings as errors, has a page for every public name,
no broken internal link and a figure on every notebook page; the examples of the user
guide and of the docstrings run (doctest)."""

from __future__ import annotations

import doctest
import importlib
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urldefrag

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
GUIDE_PAGES = [DOCS / "getting_started.md", *sorted((DOCS / "guide").glob("*.md"))]


def _conf():
    spec = importlib.util.spec_from_file_location("symadapt_docs_conf", DOCS / "conf.py")
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    return conf


@pytest.fixture(scope="module")
def site(tmp_path_factory, request):
    """The built site: the build tests/conftest.py started at collection, or built here."""
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_nb")
    started = getattr(request.config, "_symadapt_site", None)
    if started is not None:
        proc, root, log = started
        rc = proc.wait(timeout=900)
        log.seek(0)
        assert rc == 0, log.read()[-5000:]
        return Path(root) / "html"
    out = tmp_path_factory.mktemp("docs") / "html"
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q", str(DOCS),
                           str(out)], capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stderr[-5000:]
    return out


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.hrefs, self.ids, self.imgs = [], set(), 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and a.get("href"):
            self.hrefs.append(a["href"])
        if tag == "img":
            self.imgs += 1


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(errors="replace"))
    return p


@pytest.mark.docs
@pytest.mark.slow
def test_every_public_name_has_a_page(site):
    conf = _conf()
    missing = []
    for modname, names in conf.api_pages().items():
        if not (site / "api" / "modules" / f"{modname}.html").exists():
            missing.append(modname)
        for n in names:
            if n.isupper():  # constants are documented on their module's page
                continue
            if not (site / "api" / "generated" / f"{modname}.{n}.html").exists():
                missing.append(f"{modname}.{n}")
    assert missing == []
    # and every name of the packages' __all__ lists is documented somewhere (once)
    documented = {id(getattr(importlib.import_module(m), n)) for m, ns in conf.api_pages().items() for n in ns}
    for modname in ("symadapt", "symadapt.codegen", "symadapt.baselines", "symadapt.campaign", "proofs_checks"):
        mod = importlib.import_module(modname)
        for n in mod.__all__:
            obj = getattr(mod, n)
            if callable(obj) or isinstance(obj, type):
                assert id(obj) in documented, f"{modname}.{n}"


@pytest.mark.docs
@pytest.mark.slow
def test_no_broken_internal_link(site):
    pages = {p: _parse(p) for p in site.rglob("*.html")}
    broken = []
    for page, parsed in pages.items():
        for href in parsed.hrefs:
            if re.match(r"^[a-z]+:", href) or href.startswith("//"):
                continue  # external (http, mailto, ...): not followed
            target, frag = urldefrag(unquote(href))
            dest = (page.parent / target).resolve() if target else page
            if dest.is_dir():
                dest = dest / "index.html"
            if not dest.exists():
                broken.append(f"{page.relative_to(site)} -> {href}")
            elif frag and dest.suffix == ".html" and frag not in (pages[dest] if dest in pages else _parse(dest)).ids:
                broken.append(f"{page.relative_to(site)} -> {href} (no anchor)")
    assert broken == []


@pytest.mark.docs
@pytest.mark.slow
def test_every_notebook_page_has_a_figure(site):
    notebooks = sorted((ROOT / "notebooks").glob("*.ipynb"))
    assert notebooks
    for nb in notebooks:
        page = site / "notebooks" / f"{nb.stem}.html"
        assert page.exists(), nb.name
        assert _parse(page).imgs >= 1, f"{nb.name}: no figure on its page"


def _python_blocks(text: str) -> str:
    """The ```python fenced blocks of a Markdown page, joined (their >>> examples)."""
    return "\n\n".join(m.group(1) for m in re.finditer(r"```python\n(.*?)```", text, re.S))


# getting_started.md runs the paper's whole example (simulations, a campaign): the slow tier
@pytest.mark.parametrize("page", [pytest.param(p, marks=pytest.mark.slow) if p.name == "getting_started.md" else p
                                  for p in GUIDE_PAGES], ids=lambda p: p.name)
def test_user_guide_examples_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = _python_blocks(page.read_text())
    assert ">>>" in text, f"{page.name} has no example"
    test = doctest.DocTestParser().get_doctest(text, {}, page.name, str(page), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0, f"{runner.failures} failing examples in {page.name} (see the output above)"


def _modules_with_examples():
    import pkgutil

    import proofs_checks
    import symadapt

    out = []
    for pkg in (symadapt, proofs_checks):
        out.append(pkg.__name__)
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if info.name.endswith("__main__"):
                continue
            out.append(info.name)
    return out


@pytest.mark.parametrize("modname", _modules_with_examples())
def test_docstring_examples_run(modname, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mod = importlib.import_module(modname)
    failures, _ = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=True)
    assert failures == 0
