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


def test_api_index_groups_every_public_name():
    """Every documented public name is in one group of the API index, by what it is for; the
    internal modules are in none."""
    conf = _conf()
    groups = conf.api_groups()
    listed = [n for _, _, names in groups for n in names]
    assert len(listed) == len(set(listed))
    expected = {f"{m}.{n}" for m, names in conf.api_pages().items() if not conf.is_internal(m)
                for n in names if not n.isupper() and not n.startswith("__")}
    assert set(listed) == expected
    group = {n: title for title, _, names in groups for n in names}
    assert group["symadapt.simulate"] == "Simulate"
    assert group["symadapt.AdaptiveController"] == "Control online"
    assert group["symadapt.estimate_offline"] == "Estimate"
    assert group["proofs_checks.run_all"] == "Check the paper's claims"
    assert group["symadapt.codegen.generate"] == group["symadapt.codegen.fmu"] == "Generate C and FMUs"
    assert group["symadapt.campaign.run"] == "Campaigns"
    for internal in ("symadapt.cli", "symadapt.cli.simulate", "proofs_checks.docs", "symadapt.campaign.checkpoint"):
        assert conf.is_internal(internal) and not any(n.startswith(internal + ".") for n in listed)


def test_bars_escaped_as_text_and_kept_in_math():
    """|x| in a docstring's text is escaped (not a reST substitution); in a :math: role, a
    literal and a ``.. math::`` block it is left to TeX, where an escaped bar would be a norm."""
    conf = _conf()
    lines = ["An absolute value |b_t| in text, :math:`|b_t| \\le \\|w\\|` and ``|x|``.",
             "",
             ".. math::",
             "",
             "    s = N_t + |D_0|,",
             "",
             "    h = |s| / 2",
             "",
             "After the block |e_t| is text again.",
             "",
             "    >>> abs(-1) | 0",
             "    1",
             "",
             "A role over two lines, :math:`|b| |u_{t-1}| \\le |y_t| +",
             "\\sum_i |\\theta_i|` (32), then |x| again."]
    conf._escape_bars(None, "function", "f", None, {}, lines)
    assert lines[0] == "An absolute value \\|b_t\\| in text, :math:`|b_t| \\le \\|w\\|` and ``|x|``."
    assert lines[4] == "    s = N_t + |D_0|," and lines[6] == "    h = |s| / 2"
    assert lines[8] == "After the block \\|e_t\\| is text again."
    assert lines[10] == "    >>> abs(-1) | 0"
    assert lines[13:] == ["A role over two lines, :math:`|b| |u_{t-1}| \\le |y_t| +",
                          "\\sum_i |\\theta_i|` (32), then \\|x\\| again."]


@pytest.mark.docs
@pytest.mark.slow
def test_api_index_has_a_summary_for_every_name(site):
    """The API index page: one row per grouped name, each with its one-line summary."""

    class _Rows(HTMLParser):
        def __init__(self):
            super().__init__()
            self.rows, self._cells, self._in = [], None, None

        def handle_starttag(self, tag, attrs):
            if tag == "tr":
                self._cells = []
            elif tag == "td" and self._cells is not None:
                self._cells.append("")
                self._in = True

        def handle_endtag(self, tag):
            if tag == "td":
                self._in = False
            elif tag == "tr" and self._cells is not None:
                self.rows.append(self._cells)
                self._cells = None

        def handle_data(self, data):
            if self._in and self._cells:
                self._cells[-1] += data

    rows = _Rows()
    rows.feed((site / "api" / "index.html").read_text())
    listed = [n for _, _, names in _conf().api_groups() for n in names]
    assert len(rows.rows) == len(listed)
    assert [r[0].strip().rstrip("()") for r in rows.rows] == [n.rpartition(".")[2] for n in listed]
    no_summary = [r for r in rows.rows if len(r) != 2 or not r[1].strip()]
    assert no_summary == []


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


# -- the site as a reader sees it: headless Chromium, 1280 px wide, offline ----------------
WINDOW = (1280, 900)  # CSS pixels: the width the layout must fit, the height of a screenshot
SCREENSHOTS = ROOT / "build" / "docs" / "screenshots"  # kept as build artifacts
KEY_PAGES = ("index.html", "guide/law.html", "equations.html", "notebooks/03_lyapunov.html", "api/index.html")
FAULTS_JS = (Path(__file__).parent / "_site_faults.js").read_text()


@pytest.fixture(scope="module")
def browser():
    from _browser import Browser, find_chromium

    exe = find_chromium()
    if exe is None:
        pytest.skip("chromium not installed (.ci/run installs the Debian package when it can)")
    with Browser(exe, width=WINDOW[0], height=WINDOW[1]) as b:
        yield b


def _faults(browser, url: str) -> list[str]:
    browser.load(url)
    return browser.evaluate(FAULTS_JS) + browser.events


def test_browser_check_finds_each_fault(browser, tmp_path):
    """The page check reports each kind of fault it looks for, planted in a page of its own."""
    (tmp_path / "figure.png").write_bytes(b"not a png")
    planted = {
        "raw TeX": r"<p>the estimate $\bar e_t$ of (16)</p>",
        "math not typeset": r'<p><span class="math">\(x_t\)</span></p>',
        "MathJax error": "<p><mjx-merror>Undefined control sequence</mjx-merror></p>",
        "missing image": '<img src="figure.png" alt="a figure">',
        "clipped": '<div style="width: 200px; overflow: hidden"><pre style="overflow: visible">'
                   + "x" * 200 + "</pre></div>",
        "wide in a": '<div style="width: 3000px">a row wider than the window</div>',
        "failed to load": '<script src="https://cdn.example.org/mathjax.js"></script>',
    }
    for kind, body in planted.items():
        page = tmp_path / f"{kind.replace(' ', '_')}.html"
        page.write_text(f"<!doctype html><html><body>{body}</body></html>")
        found = _faults(browser, page.as_uri())
        assert any(kind.lower() in f.lower() for f in found), (kind, found)
    # and a page without these faults has none of them (only the navigation of the site is missing)
    clean = tmp_path / "clean.html"
    clean.write_text('<!doctype html><html><body><p>the cost is 3 <code>$HOME</code></p>'
                     '<div style="width: 200px; overflow-x: auto"><pre>' + "x" * 200 + "</pre></div></body></html>")
    assert _faults(browser, clean.as_uri()) == ["no navigation in the left column"]


@pytest.mark.docs
@pytest.mark.slow
def test_site_in_a_browser(site, browser):
    """Every page of the built site, loaded from disk without network: no raw TeX, no MathJax
    error, nothing clipped or wider than the window, every image loaded, navigation in the left
    column and the top bar on one row; the key pages are kept as screenshots."""
    pages = sorted(p for p in site.rglob("*.html") if "_static" not in p.relative_to(site).parts)
    assert len(pages) > 100
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    faults = {}
    for page in pages:
        name = page.relative_to(site).as_posix()
        found = _faults(browser, page.as_uri())
        if found:
            faults[name] = found
        if name in KEY_PAGES:
            browser.screenshot(SCREENSHOTS / (name.removesuffix(".html").replace("/", "-") + ".png"))
    assert faults == {}
    assert all((SCREENSHOTS / (n.removesuffix(".html").replace("/", "-") + ".png")).stat().st_size > 0
               for n in KEY_PAGES)


@pytest.mark.slow
def test_notebook_html_in_a_browser(browser, tmp_path):
    """make notebooks' HTML, offline: every $...$ and $$...$$ of the notebooks typeset by the
    staged MathJax, no raw TeX, no MathJax error, nothing clipped (the site's navigation
    checks do not apply to these single pages)."""
    from test_notebooks import render_offline

    site_only = ("no navigation in the left column", "top navigation on")
    faults = {}
    for page in render_offline(tmp_path):
        found = [f for f in _faults(browser, page.as_uri()) if not f.startswith(site_only)]
        typeset = browser.evaluate("document.querySelectorAll('mjx-container').length")
        if found or typeset == 0:
            faults[page.name] = found + ([] if typeset else ["no math typeset"])
    assert faults == {}
