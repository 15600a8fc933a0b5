"""Per-task results on disk, written as each task finishes, so an interrupted campaign can resume.

A checkpoint directory holds ``campaign.json`` (the fingerprint of the campaign: its
settings, plants, scenarios and laws, and the package version) and one
``task_<index>.npz`` per finished task (the arrays :func:`~symadapt.campaign.runner.run_task`
returns), each written atomically (a temporary file, then ``os.replace``): a killed
campaign leaves whole task files or none. Resuming loads the task files of the same
fingerprint and runs only the others; the result is assembled in task order as for an
uninterrupted run, so it is identical (bit for bit: the arrays are stored exactly).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import zipfile
from pathlib import Path

import numpy as np

from .._compiled.cache import atomic_write
from .._version import __version__
from ..registry import Kind
from .metrics import METRICS
from .spec import CampaignConfig

#: the file of a checkpoint directory that holds the campaign's fingerprint (written first)
HEADER = "campaign.json"
_HEADER = HEADER


def _canonical(obj):
    if isinstance(obj, Kind):
        return f"{obj.family}:{obj.name}"
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return [type(obj).__name__, *(_canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj))]
    if isinstance(obj, (list, tuple)):
        return [_canonical(x) for x in obj]
    if isinstance(obj, float):
        return repr(obj)
    return obj if isinstance(obj, (int, str, bool, type(None))) else repr(obj)


def fingerprint(config: CampaignConfig) -> str:
    """The hash of everything a campaign's results depend on (the same in every process).

    Parameters
    ----------
    config : CampaignConfig
        The campaign.

    Returns
    -------
    str
        64 hex digits.
    """
    text = json.dumps([__version__, _canonical(config)], separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class Checkpoint:
    """The task files of one campaign in ``directory``.

    Parameters
    ----------
    directory : str or os.PathLike
        Where the task files go (created).
    config : CampaignConfig
        The campaign.
    resume : bool
        Keep the task files of this campaign found there (False: remove every task file
        first, so nothing of another run is mixed in).

    Raises
    ------
    OSError
        The directory cannot be created or written.
    """

    def __init__(self, directory, config: CampaignConfig, *, resume: bool):
        self.directory = Path(directory)
        self.key = fingerprint(config)
        self.directory.mkdir(parents=True, exist_ok=True)
        header = self.directory / _HEADER
        same = False
        try:
            same = json.loads(header.read_text()).get("fingerprint") == self.key
        except (OSError, ValueError, AttributeError, UnicodeError):
            pass
        if not (resume and same):
            for f in self.directory.glob("task_*.npz"):
                f.unlink()
        atomic_write(header, json.dumps({"fingerprint": self.key, "version": __version__}).encode())

    def _path(self, index: int) -> Path:
        return self.directory / f"task_{index:07d}.npz"

    def load(self, index: int, *, cell: int, r0: int, runs: int) -> dict | None:
        """The saved result of task ``index``, or None (missing, unreadable or not this task's: it runs again).

        A file is this task's when it has the campaign's fingerprint and holds the task's
        own cell, first run and number of runs: a task file copied over another one's name
        is not taken for it.

        Parameters
        ----------
        index : int
            The task's index in :func:`~symadapt.campaign.runner.tasks`.
        cell, r0, runs : int
            The task's cell, its first run and its number of runs.

        Returns
        -------
        dict or None
            The task's output as :func:`~symadapt.campaign.runner.run_task` returned it.
        """
        try:
            with np.load(self._path(index), allow_pickle=False) as data:
                if str(data["__fingerprint__"]) != self.key:
                    return None
                out = {k: data[k] for k in data.files if k != "__fingerprint__"}
            stored = (int(out["cell"]), int(out["r0"]))
            lengths = {len(out[k]) for k in METRICS}
        except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
            return None
        if stored != (cell, r0) or lengths != {runs}:
            return None
        out["cell"], out["r0"] = stored
        return out

    def save(self, index: int, result: dict) -> None:
        """Write the result of task ``index`` (atomically).

        Parameters
        ----------
        index : int
            The task's index.
        result : dict
            Its output (arrays and the integers ``cell`` and ``r0``).
        """
        import io

        buf = io.BytesIO()
        np.savez(buf, __fingerprint__=np.array(self.key), **{k: np.asarray(v) for k, v in result.items()})
        atomic_write(self._path(index), buf.getvalue())

    def done(self) -> int:
        """The number of task files present."""
        return sum(1 for _ in self.directory.glob("task_*.npz"))
