"""The report of ``proofs_checks.run_all``: tables, JSON, Markdown and the errata evidence.

Depends on the evidence types and on the errata, in one direction only.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errata import ERRATA
from .evidence import Result


@dataclass
class Report:
    """All results of one run; ``ok`` is the exit-code criterion of ``symadapt check``.

    Attributes
    ----------
    results : list of Result
        In the order they were checked.
    seconds : float
        Wall time of the run.
    cached : int
        How many of the results were answered from the proof cache
        (:class:`proofs_checks.cache.ProofCache`) rather than checked in this run.
    """

    results: list[Result] = field(default_factory=list)
    seconds: float = 0.0
    cached: int = 0

    @property
    def ok(self) -> bool:
        """True when every result is as expected (:attr:`Result.ok`)."""
        return all(r.ok for r in self.results)

    def failures(self) -> list[Result]:
        """The results that are not as expected.

        Returns
        -------
        list of Result
        """
        return [r for r in self.results if not r.ok]

    def select(self, claim: str | None = None, variant: str | None = None, d: int | None = None) -> list[Result]:
        """The results matching every filter given.

        Parameters
        ----------
        claim, variant : str, optional
            A claim id, a variant column value.
        d : int, optional
            A dimension.

        Returns
        -------
        list of Result
        """
        return [
            r
            for r in self.results
            if (claim is None or r.claim == claim)
            and (variant is None or r.variant == variant)
            and (d is None or r.d == d)
        ]

    def as_dict(self) -> dict[str, Any]:
        """The report as JSON-ready values.

        Returns
        -------
        dict
            ``ok``, ``seconds``, ``cached`` (results answered from the proof cache),
            ``results`` (:meth:`Result.as_dict`) and ``errata``.
        """
        return {
            "ok": self.ok,
            "seconds": self.seconds,
            "cached": self.cached,
            "results": [r.as_dict() for r in self.results],
            "errata": self.errata(),
        }

    def to_json(self, path) -> Path:
        """Write :meth:`as_dict` as JSON (parent folders are created).

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Path
            The file written.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.as_dict(), indent=2, default=str))
        return path

    def table(self) -> str:
        """The results as a fixed-width text table (:func:`format_table`).

        Returns
        -------
        str
        """
        return format_table(self.results)

    def errata(self) -> list[dict[str, Any]]:
        """Each erratum of the printed paper with the verdicts (from this run) that settle it.

        Returns
        -------
        list of dict
            ``id``, ``title``, ``resolution`` and ``evidence`` (one line per quoted claim
            and variant checked in this run).
        """
        out = []
        for e in ERRATA:
            ev = []
            for cid, var in e.evidence:
                rs = [r for r in self.results if r.claim == cid and r.variant == var]
                if rs:
                    verdicts = sorted({r.verdict.value for r in rs})
                    ds = sorted({r.d for r in rs if r.d is not None})
                    ev.append(
                        f"{cid} [{var}{', d=' + ','.join(map(str, ds)) if len(ds) > 1 else ''}]: " + "/".join(verdicts)
                    )
            out.append(dict(id=e.id, title=e.title, resolution=e.resolution, evidence=ev))
        return out

    def errata_text(self) -> str:
        """The errata and their evidence as indented text (the end of ``symadapt check``).

        Returns
        -------
        str
        """
        lines = ["Errata of the printed paper (evidence from this run):"]
        for e in self.errata():
            lines.append(f"  {e['id']} {e['title']}")
            lines.append(f"     -> {e['resolution']}")
            for ev in e["evidence"] or ["(no evidence checked in this run)"]:
                lines.append(f"        {ev}")
        return "\n".join(lines)

    def to_markdown(self, path=None) -> str:
        """The results and the errata as Markdown.

        Parameters
        ----------
        path : str or Path, optional
            Also write the text there (parent folders are created).

        Returns
        -------
        str
        """
        lines = [
            "| claim | eq. | variant | d | verdict | method | expected | ok | margin / detail | s |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in self.results:
            det = _detail(r).replace("|", "\\|")
            lines.append(
                f"| {r.claim} | {r.equations} | {r.variant} | {r.d if r.d is not None else ''} | "
                f"{r.verdict.value} | {r.method.value} | {r.expected.value} | "
                f"{'yes' if r.ok else 'NO'} | {det} | {r.seconds:.2f} |"
            )
        lines.append("")
        lines.append(f"Overall: {'PASS' if self.ok else 'FAIL'} in {self.seconds:.1f} s")
        lines.append("")
        lines.append("## Errata")
        lines.append("")
        for e in self.errata():
            lines.append(
                f"- **{e['id']}** {e['title']}: {e['resolution']}. Evidence: "
                + ("; ".join(e["evidence"]) or "none in this run")
            )
        text = "\n".join(lines) + "\n"
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            Path(path).write_text(text)
        return text


def _detail(r: Result, width: int = 70) -> str:
    parts = []
    if r.margin is not None:
        parts.append(f"margin {r.margin:.3g}")
    if r.samples is not None:
        parts.append(f"N={r.samples}")
    if r.detail:
        parts.append(r.detail)
    text = "; ".join(parts)
    return text if len(text) <= width else text[: width - 3] + "..."


def format_row(r: Result) -> str:
    """One fixed-width line of the text table (also the progress line of ``symadapt check``).

    Parameters
    ----------
    r : Result

    Returns
    -------
    str
    """
    d = "" if r.d is None else str(r.d)
    return (
        f"{r.claim:<22} {r.equations:<18} {r.variant:<22} {d:>2} {r.verdict.value:<20} "
        f"{r.method.value[:22]:<22} {'ok' if r.ok else 'FAIL':<4} {r.seconds:6.2f}s  {_detail(r, 60)}"
    )


def format_table(results) -> str:
    """The fixed-width text table: a header, a rule, one :func:`format_row` per result.

    Parameters
    ----------
    results : iterable of Result

    Returns
    -------
    str
    """
    head = (
        f"{'claim':<22} {'eq.':<18} {'variant':<22} {'d':>2} {'verdict':<20} {'method':<22} "
        f"{'ok':<4} {'time':>7}  detail"
    )
    return "\n".join([head, "-" * len(head)] + [format_row(r) for r in results])
