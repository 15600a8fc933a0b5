"""The layout keeps its promises: no import cycles, no module that reads like two, one loop graph.

See docs/architecture.md for the layout these tests hold it to.
"""

from __future__ import annotations

import ast
import io
import tokenize
from pathlib import Path

import numpy as np
import pytest

import symadapt as sa
from symadapt.controller import CONTROLLER_OUTPUTS, STEP_OUTPUTS, Controller, closed_loop

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("symadapt", "proofs_checks")
# one concept per module, split by meaning, not by size: more code lines than this is a hint
# that a module holds two concepts (docstrings, comments and blank lines are not counted)
MAX_CODE_LINES = 400
# modules over the limit, each with the concept split that is under way; an entry that is no
# longer over the limit fails the test too (remove it then)
OVER_LIMIT: dict[str, str] = {}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def import_graph() -> dict[str, set[str]]:
    """module -> the package modules it imports, read from the source (imports inside
    functions included; ``from pkg import name`` counts as an import of ``pkg.name`` when
    that is a module, else of ``pkg``)."""
    mods = _modules()
    graph = {m: set() for m in mods}
    for name, path in mods.items():
        package = name if _is_package(path) else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    src = ".".join(base + ([node.module] if node.module else []))
                else:
                    src = node.module or ""
                for alias in node.names:
                    full = f"{src}.{alias.name}"
                    targets.append(full if full in mods else src)
            for t in targets:
                # the longest prefix that is one of our modules
                parts = t.split(".")
                while parts and ".".join(parts) not in mods:
                    parts.pop()
                if parts and ".".join(parts) != name:
                    graph[name].add(".".join(parts))
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_reader_sees_a_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(g) == [["a", "b", "c"]]
    graph = import_graph()
    # imports inside functions are edges too (symadapt.registry builds laws lazily)
    assert "symadapt.baselines.laws" in graph["symadapt.registry._builtins"]
    assert "symadapt.law.protocol" in graph["symadapt.controller"]


def test_no_import_cycles():
    assert _cycles(import_graph()) == []


def test_package_modules_do_not_import_the_package_root():
    """Inside symadapt, modules import the module they need, never the root __init__ (which
    imports nearly everything and would close a cycle)."""
    graph = import_graph()
    offenders = sorted(m for m, deps in graph.items() if m.startswith("symadapt.") and "symadapt" in deps)
    assert offenders == []


def code_lines(source: str) -> int:
    """The lines of ``source`` that hold code: not blank, not only a comment, not part of a
    docstring (the first statement of a module, class or function, when it is a string)."""
    docs = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value,
                                                                                                      str):
                docs.update(range(first.lineno, first.end_lineno + 1))
    skip = (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER)
    lines = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in skip:
            lines.update(range(tok.start[0], tok.end[0] + 1))
    return len(lines - docs)


def test_code_lines_leave_out_docstrings_comments_and_blank_lines():
    source = "\n".join([
        '"""A module docstring',
        'over two lines."""',
        "",
        "# a comment",
        "X = 1  # code with a comment",
        "",
        "def f(a):",
        '    """A docstring."""',
        '    text = """a string that is data,',
        'over two lines"""',
        "    return (a +",
        "            1)",
        "",
        "class K:",
        '    r"""Raw docstring."""',
        "    y = 2",
    ])
    # X = 1; def f(a):; text = """... (2 lines); return (a +; 1); class K:; y = 2
    assert code_lines(source) == 8


def test_no_module_over_the_size_limit():
    counts = {str(p.relative_to(ROOT)): code_lines(p.read_text()) for p in _modules().values()}
    long = {m: n for m, n in counts.items() if n > MAX_CODE_LINES}
    assert sorted(long) == sorted(OVER_LIMIT), (
        f"modules over {MAX_CODE_LINES} code lines (a hint of two concepts in one module): {long}; "
        f"listed as known: {sorted(OVER_LIMIT)}")


def _random_inputs(rng, n, d, N):
    est = np.concatenate([rng.normal(size=(n, d + 1)) * 3, rng.uniform(0, 2, (n, 2))], axis=1)
    est[: n // 10, d] = 0.0  # b_{t-1} = 0: the guard's branch
    x = rng.normal(size=(n, N)) * 2
    u = rng.normal(size=n)
    sig = dict(ystar_next=rng.normal(size=n), v=rng.normal(size=n) * 0.5, Delta=rng.normal(size=n) * 0.5,
               g=rng.uniform(0, 3, n) * (rng.random(n) < 0.8))
    return est, x, u, sig


@pytest.mark.parametrize("basis,theta", [(sa.Basis.paper(), [-0.5]), (sa.Basis.linear(2), [0.3, -0.2])])
def test_closed_loop_step_is_the_controller_step_after_the_plant(basis, theta):
    """closed_loop_step(...) = controller_step(..., y = plant output, ...), output by output,
    bit for bit, on inputs that visit both sides of the dead zone, both branches of the gain
    policy and the singular branch of (11)."""
    plant = sa.Plant(theta=theta, b=1.5, basis=basis)
    law = sa.AdaptiveLaw(basis.d, gain=sa.FixedGain(1.0))
    cl = closed_loop(plant, law)
    F, G = cl.step_function, cl.controller.step_function
    n = 4000
    est, x, u, sig = _random_inputs(np.random.default_rng(0), n, basis.d, basis.N)
    # a fixed gain puts b_t on zero for these y: b_t = b + gamma f0/||w||^2 u sign(ebar)
    loop = F.map(n)(estimate=est.T, x=x.T, u=u[None, :], **{k: v[None, :] for k, v in sig.items()})
    ctrl = G.map(n)(estimate=est.T, x=x.T, u=u[None, :], y=loop["y"], g=sig["g"][None, :],
                    ystar_next=sig["ystar_next"][None, :])
    for k in set(STEP_OUTPUTS) & set(CONTROLLER_OUTPUTS):
        np.testing.assert_array_equal(np.array(loop[k]), np.array(ctrl[k]), err_msg=k)
    assert 0 < float(np.mean(np.array(ctrl["active"]))) < 1


def test_generated_controller_is_the_controller_graph(tmp_path):
    """The Functions handed to the C code generator are Controller's own (same graph)."""
    from symadapt import codegen as cg

    law = sa.AdaptiveLaw(2)
    basis = sa.Basis.linear(2)
    code = cg.generate(tmp_path, what=cg.What.CONTROLLER, basis=basis, gain=law.gain)
    ctrl = Controller(basis, law)
    assert [f.serialize() for f in code.functions] == [ctrl.step_function.serialize(),
                                                        ctrl.init_function.serialize()]
