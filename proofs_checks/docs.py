"""docs/equations.md: every numbered equation (1)-(35) -> code -> checks and verdicts.

    python -m proofs_checks.docs            # run the checks, rewrite docs/equations.md

The claim column is generated from the claims table; tests/test_proofs_equations_doc.py checks
that the file on disk still matches the claims (so the map cannot silently go stale).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from .claims import CLAIMS, NOT_CHECKED

_LAW = "symadapt.law.adaptive.AdaptiveLaw.expressions"
_T = "symadapt.law.terms."
_TRAJ = "proofs_checks.trajectories"
_RED = "proofs_checks.reductions"

# equation -> (what it is, the objects or modules that implement or check it, as dotted names
# rendered as links into the API reference)
EQUATIONS: dict[str, tuple[str, tuple[str, ...]]] = {
    "(1)": ("plant y_t = f(x_{t-1}) + b u_{t-1} + v_t", ("symadapt.plant.Plant.output_expression",)),
    "(2)": ("model f^(x, theta) = theta^T phi(x)", ("symadapt.basis.Basis", "symadapt.plant.Plant")),
    "(3)": ("LP form with Delta_t", ("symadapt.plant.Plant.output_expression",)),
    "(4)": ("Delta_t = f - theta^T phi", ("symadapt.plant.Plant.f_expression",)),
    "(5)": ("sector bound ||phi|| <= k1||x|| + k0 (A1)", ("proofs_checks.sector.sector_constants",)),
    "(6)": ("|v_t| <= eps (A2)", ("symadapt.signals.Scenario.bounds_hold",)),
    "(7)": ("|Delta_t| <= delta_t g_t, delta <= D (A3)", ("symadapt.signals.Scenario.bounds_hold",)),
    "(8)": ("e_t = y* - y_t", ("symadapt.results.SimulationResult", "symadapt.results.BatchResult.e")),
    "(9)": ("non-adaptive control u = (y* - theta^T phi)/b", ("symadapt.controller.control_expression",)),
    "(10)": ("|e_t| <= eps + g_t D (non-adaptive)", ("proofs_checks.structure.check_bound10",)),
    "(11)": ("certainty-equivalence control (guarded at b_t = 0)",
             (_T + "certainty_equivalence", "symadapt.controller.Controller")),
    "(12)": ("b_t != 0 (exact, and in IEEE binary64/binary32)",
             ("symadapt.gain.SingularityAvoidingGain", "proofs_checks.floating", "proofs_checks.guard")),
    "(13)": ("theta0 = [theta, b]", (_T + "parameters",)),
    "(14)": ("inequalities |y - theta^T phi - b u| <= eps + D g", ("proofs_checks.structure",)),
    "(15)": ("dead zone f0 (corrected sign: |e| - D0)", (_T + "dead_zone", _LAW)),
    "(16)": ("identification error ebar_t", (_T + "identification_error",)),
    "(17)": ("w_t = [chi sign ebar, g, 1]", (_T + "update_direction",)),
    "(18)": ("chi_{t-1} = [phi(x_{t-1}), u_{t-1}]", ("symadapt.controller.Controller.expressions",)),
    "(19)": ("extended estimate [theta, b, D, eps]", ("symadapt.law.protocol.EstimatorLaw",)),
    "(20)": ("update normalized by ||w||^2", (_T + "normalization", _T + "relaxed_update", "proofs_checks.dimfree")),
    "(21)": ("D0(t) = eps_{t-1} + D_{t-1} g_t", (_T + "dead_zone_size",)),
    "(22)": ("theta0 update (printed normalization 1+||chi||^2+g)", ("symadapt.law.adaptive.Variant", _LAW)),
    "(23)": ("D_t update", (_LAW,)),
    "(24)": ("eps_t update", (_LAW,)),
    "(25)": ("0 < gamma_min <= gamma_t <= gamma_max < 2", ("symadapt.gain.GainPolicy",)),
    "(26)": ("V_t = ||theta~0 - theta~0(t)||^2", ("symadapt.results.BatchResult.V", "proofs_checks._lawterms")),
    "(27)": ("per-step decrease of V", ("proofs_checks.lyapunov", "proofs_checks.dimfree")),
    "(28)": ("V_t <= V_{t-1}", ("proofs_checks.lyapunov", "proofs_checks.dimfree", _RED)),
    "(29)": ("sum bound on f0^2/N", (_RED, _TRAJ + ".check_lemma_b")),
    "(30)": ("f0^2/N -> 0", (_RED, _TRAJ + ".check_ratio")),
    "(31)": ("ultimate bound (well-posed: limsup(|e_t| - eps_inf - D_inf g_t) <= 0), from (35)",
             (_RED, "proofs_checks.structure.check_ultimate_step")),
    "(32)": ("|u| linearly bounded (coefficient 1/|b| on max|y|)",
             ("proofs_checks.structure.check_bound32", _TRAJ + ".check_linear_bound")),
    "(33)": ("||chi|| <= C3 max|e| + C4", (_TRAJ + ".check_linear_bound",)),
    "(34)": ("||chi|| <= C5 max|f0| + C6", (_TRAJ + ".check_linear_bound",)),
    "(35)": ("f0 -> 0 (not proved here: needs the Key Technical Lemma)", (_RED,)),
}


# -- the "what" column as math --------------------------------------------------------------
# The descriptions above are ASCII (as the terminal report prints the paper's symbols); the page
# shows their math typeset: each run of math in a description becomes inline TeX ($...$).
_GREEK = {name: "\\" + name for name in ("alpha", "beta", "gamma", "delta", "eta", "theta", "kappa", "lambda",
                                          "mu", "xi", "rho", "sigma", "tau", "phi", "chi", "psi", "omega",
                                          "Gamma", "Delta", "Theta", "Lambda", "Sigma", "Phi", "Psi", "Omega")}
_GREEK["eps"] = "\\varepsilon"
_LETTERS = {**_GREEK, "ebar": "\\bar e"}  # ebar_t: the identification error (16)
_FUNCTIONS = {"sqrt": "\\sqrt", "max": "\\max", "min": "\\min", "limsup": "\\limsup", "liminf": "\\liminf",
              "sup": "\\sup", "inf": "\\inf", "log": "\\log", "exp": "\\exp", "sin": "\\sin", "cos": "\\cos",
              "sign": "\\operatorname{sign}"}
_SUBSCRIPTS = {"min": "\\min", "max": "\\max", "inf": "\\infty"}
_RELATIONS = {"<=": "\\le", ">=": "\\ge", "!=": "\\ne", "->": "\\to", "=": "=", "<": "<", ">": ">"}
_TOKEN = re.compile(r"""
    (?P<ref>\((?:A\d+|\d+[a-z]?)\))                                   # (A1), (35): a reference, text
  | (?P<word>(?P<letters>[A-Za-z]+)(?P<tilde>~)?(?P<digits>\d+)?
        (?P<suffix>(?:_\{[^{}]*\}|_[A-Za-z0-9]+|\^\{[^{}]*\}|\^[A-Za-z0-9]|\^(?=\()|\*(?![A-Za-z0-9]))*))
  | (?P<num>\d+(?:\.\d+)?)
  | (?P<op><=|>=|!=|->|[=<>+\-*/])
  | (?P<bar2>\|\|) | (?P<bar>\|)
  | (?P<sup>\^\{[^{}]*\}|\^[A-Za-z0-9])
  | (?P<open>[(\[]) | (?P<close>[)\]]) | (?P<comma>,) | (?P<space>\s+)
  | (?P<other>.)
""", re.X)


def _math_word(m: re.Match) -> bool:
    """Whether a word token is a symbol (theta, b, f0, y_t, x^T) rather than an English word."""
    letters, digits, suffix = m["letters"], m["digits"], m["suffix"]
    if suffix or m["tilde"] or letters in _LETTERS:
        return True
    if len(letters) == 1:
        return letters not in ("a", "A", "I") or bool(digits)
    return bool(digits) and len(letters) <= 2  # f0, D0, k1, C3 (not binary64)


def _tex_word(m: re.Match) -> str:
    """A symbol as TeX: theta~0 -> \\tilde{\\theta}_{0}, f^ -> \\hat{f}, x_{t-1}, eps_inf, y*."""
    letters = m["letters"]
    base = _LETTERS.get(letters) or (letters if len(letters) == 1 else f"\\mathrm{{{letters}}}")
    subs, sups = [m["digits"]] if m["digits"] else [], []
    for part in re.findall(r"_\{[^{}]*\}|_[A-Za-z0-9]+|\^\{[^{}]*\}|\^[A-Za-z0-9]|\^|\*", m["suffix"]):
        if part == "^":
            base = f"\\hat{{{base}}}"  # f^(x): the model of f
        elif part == "*":
            sups.append("*")
        else:
            body = part[1:].strip("{}")
            body = _SUBSCRIPTS.get(body) or re.sub(r"[A-Za-z]+", lambda w: _GREEK.get(w[0], w[0]), body)
            (subs if part[0] == "_" else sups).append(body)
    if m["tilde"]:
        base = f"\\tilde{{{base}}}"
    return base + (f"_{{{','.join(subs)}}}" if subs else "") + (f"^{{{''.join(sups)}}}" if sups else "")


def _tex_run(tokens: list) -> str:
    """TeX of one run of math tokens: bars paired into absolute values and norms, sqrt(...) braced."""
    out, bars, norms, parens = [], 0, 0, []
    for kind, m in tokens:
        text = m[0]
        if kind == "word":
            out.append(_tex_word(m))
        elif kind == "function":
            out.append(_FUNCTIONS[m["letters"]])
            if m["letters"] == "sqrt":
                parens.append("sqrt")
        elif kind == "op":
            out.append(f" {_RELATIONS[text]} " if text in _RELATIONS else text)
        elif kind == "bar":
            out.append("\\rvert " if bars % 2 else "\\lvert ")
            bars += 1
        elif kind == "bar2":
            out.append("\\rVert " if norms % 2 else "\\lVert ")
            norms += 1
        elif kind == "open":
            if text == "(" and parens and parens[-1] == "sqrt" and out and out[-1] == "\\sqrt":
                parens[-1] = "sqrt-open"
                out.append("{")
            else:
                parens.append(text)
                out.append(text)
        elif kind == "close":
            out.append("}" if parens and parens.pop() == "sqrt-open" else text)
        else:
            out.append(text)
    return re.sub(r"\s+", " ", "".join(out)).strip()


def _classify(text: str) -> list:
    """(kind, match) of each token of ``text``: kind "word" or "function" for math, "text" for an
    English word, a reference or punctuation, else the neutral kinds (operators, bars, brackets)."""
    tokens = [(m.lastgroup if m.lastgroup not in ("letters", "tilde", "digits", "suffix") else "word", m)
              for m in _TOKEN.finditer(text)]
    kinds = []
    for i, (kind, m) in enumerate(tokens):
        if kind == "word" and not _math_word(m):
            nxt = next((t for t in tokens[i + 1:] if t[0] != "space"), None)
            after = nxt is not None and (nxt[0] in ("open", "bar", "bar2") or nxt[0] == "word" and _math_word(nxt[1]))
            kind = "function" if m["letters"] in _FUNCTIONS and not m["suffix"] and after else "text"
        elif kind in ("ref", "other"):
            kind = "text"
        kinds.append((kind, m))
    return kinds


def _trim(run: list) -> tuple[list, list, list]:
    """(leading, run, trailing): spaces, commas and brackets that do not pair inside the run moved out."""
    lead, trail = [], []
    while run:
        opens = sum(k == "open" for k, _ in run) - sum(k == "close" for k, _ in run)
        if run[0][0] in ("space", "comma", "close") or run[0][0] == "open" and opens > 0:
            lead.append(run.pop(0))
        elif run[-1][0] in ("space", "comma", "open") or run[-1][0] == "close" and opens < 0:
            trail.insert(0, run.pop())
        else:
            break
    return lead, run, trail


def math_markup(text: str) -> str:
    r"""An ASCII description with its math as inline TeX for MyST (``$...$``).

    The notation of the claim descriptions: subscripts ``_t``, ``_{t-1}``, superscripts ``^T``,
    ``^2``, ``y*``; ``<=``, ``>=``, ``!=``, ``->``; ``|x|`` and ``||x||``; ``sqrt(...)``, ``max``,
    ``sign``; Greek names (theta, phi, gamma, eps, rho, kappa, eta, Delta, chi, ...); ``theta~0``
    (the error of the estimate), ``f^`` (the model of f), ``ebar``; a trailing digit is an index
    (``f0``, ``k1``). English words, references such as (A1) or (35) and punctuation stay text.

    Parameters
    ----------
    text : str
        A description, e.g. ``"plant y_t = f(x_{t-1}) + b u_{t-1} + v_t"``.

    Returns
    -------
    str
        The same text with each run of math wrapped in ``$...$``.

    Examples
    --------
    >>> math_markup("dead zone f0 (corrected sign: |e| - D0)")
    'dead zone $f_{0}$ (corrected sign: $\\lvert e\\rvert - D_{0}$)'
    >>> math_markup("0 < gamma_min <= gamma_t <= gamma_max < 2")
    '$0 < \\gamma_{\\min} \\le \\gamma_{t} \\le \\gamma_{\\max} < 2$'
    """
    tokens = _classify(text)
    out, run = [], []

    def flush():
        if not any(k in ("word", "function") for k, _ in run):
            out.extend(m[0] for _, m in run)
        else:
            lead, core, trail = _trim(list(run))
            out.extend(m[0] for _, m in lead)
            out.append(f"${_tex_run(core)}$")
            out.extend(m[0] for _, m in trail)
        run.clear()

    for kind, m in tokens:
        if kind == "text":
            flush()
            out.append(m[0])
        else:
            run.append((kind, m))
    flush()
    return "".join(out)


def _ref(name: str) -> str:
    """A MyST link into the API reference (a module, or an object of one)."""
    import importlib

    try:
        importlib.import_module(name)
        role = "py:mod"
    except ImportError:
        role = "py:obj"
    return f"{{{role}}}`~{name}`"


def parse(text: str) -> dict[str, list[str]]:
    """Read the check column back from a rendered docs/equations.md.

    Parameters
    ----------
    text : str
        The Markdown.

    Returns
    -------
    dict
        Equation, e.g. "(27)" -> the claim ids listed for it.
    """
    import re

    out = {}
    for line in text.splitlines():
        if not line.startswith("| ("):
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        out[cells[0]] = re.findall(r"`([a-z0-9-]+)`", cells[3])
    return out


def claims_for(eq: str) -> list[str]:
    """The registered claims about one equation.

    Parameters
    ----------
    eq : str
        An equation number, e.g. "(11)".

    Returns
    -------
    list of str
        Claim ids, in the order of the claims table.
    """
    return [c.id for c in CLAIMS if eq in c.equations]


def table(verdicts: dict[str, str] | None = None) -> str:
    """The Markdown map: one row per equation of :data:`EQUATIONS`.

    Parameters
    ----------
    verdicts : dict, optional
        Claim id -> corrected-law verdict summary (:func:`verdict_summary`); without it
        the verdict column points to ``symadapt check``.

    Returns
    -------
    str
    """
    lines = ["| eq. | what | code | checks | verdict (corrected law) |", "|---|---|---|---|---|"]
    for eq, (what, refs) in EQUATIONS.items():
        ids = claims_for(eq)
        code = ", ".join(_ref(r) for r in refs)
        if ids:
            chk = ", ".join(f"[`{i}`](checks.md#claim-{i})" for i in ids)
            ver = "; ".join(f"{i}: {verdicts.get(i, 'not run')}" for i in ids) if verdicts else "see `symadapt check`"
        else:
            chk = "-"
            ver = "no check of its own: " + NOT_CHECKED.get(eq, "definition")
        cells = [eq, math_markup(what), code, chk, ver]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def verdict_summary(report) -> dict[str, str]:
    """The verdicts of the corrected law (and of the Section 5 plant and basis) per claim.

    Parameters
    ----------
    report : Report
        A run of the checks.

    Returns
    -------
    dict
        Claim id -> e.g. "proved (d=1,2,3)".
    """
    out: dict[str, list] = {}
    for r in report.results:
        if r.variant == "corrected" or r.variant.startswith("basis paper") or r.variant in ("plant", "section 5 plant"):
            out.setdefault(r.claim, []).append(r)
    summ = {}
    for cid, rs in out.items():
        verdicts = sorted({r.verdict.value for r in rs})
        ds = sorted({r.d for r in rs if r.d is not None}, key=str)
        listed = len(ds) > 1 or any(isinstance(x, str) for x in ds)  # several d, or the -any rows' set
        summ[cid] = "/".join(verdicts) + (f" (d={','.join(map(str, ds))})" if listed else "")
    return summ


HEADER = """# Equations -> code -> checks

Every numbered equation of the paper, where it lives in symadapt, which check of
`symadapt check` covers it and the verdict measured for the corrected law (default
settings, d = 1, 2, 3; d=1-5,8: the -any rows, at the d where the law's graph is checked,
see "For every d" in docs/checks.md). The code column links into the API reference, the checks
column to what each claim checks (docs/checks.md). Printed-form verdicts and the evidence are in
docs/errata.md. Generated by `python -m proofs_checks.docs`; tests/test_proofs_equations_doc.py
keeps the check column in sync with proofs_checks/claims.py.

## Symbols

| paper | code |
|---|---|
| $\\theta$, $b$ | `estimate[:d]`, `estimate[d]` |
| $D_t$, $\\varepsilon_t$ | `estimate[d+1]`, `estimate[d+2]` |
| $\\chi_{t-1}$ | `chi` = $[\\phi(x_{t-1}), u_{t-1}]$ |
| $\\bar e_t$, $f_0$, $D_0(t)$ | `ebar`, `f0`, `D0` (law outputs) |
| $\\lVert w_t \\rVert^2$ (or the printed $1 + \\lVert \\chi \\rVert^2 + g$) | `norm2` |
| $\\gamma_t$ | `gamma` |
| $V_t$ | `V` (SimulationResult, BatchResult) |

## Map

"""


def render(report=None) -> str:
    """The whole of docs/equations.md.

    Parameters
    ----------
    report : Report, optional
        The run whose verdicts fill the last column.

    Returns
    -------
    str
    """
    return HEADER + table(verdict_summary(report) if report is not None else None)


def main(argv=None) -> int:
    """Run every check and rewrite docs/equations.md.

    Parameters
    ----------
    argv : list of str, optional
        Unused (no options).

    Returns
    -------
    int
        0 when the run passes, 1 otherwise.
    """
    from . import run_all

    rep = run_all()
    path = Path(__file__).resolve().parent.parent / "docs" / "equations.md"
    path.parent.mkdir(exist_ok=True)
    path.write_text(render(rep))
    print(f"wrote {path} ({'PASS' if rep.ok else 'FAIL'}, {rep.seconds:.1f} s)")
    return 0 if rep.ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
