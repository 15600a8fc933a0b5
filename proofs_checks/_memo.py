"""The one shape of the checker's in-process caches: a bounded map, least recently used out.

Every cache of a decision (a z3 outcome, a lemma, a claim's finding) is a :class:`Memo`, keyed
by what the decision depends on (serialized Functions, the claim, the limits). A caller stores
only decisions that do not change when recomputed (unsat, sat, a verdict), never what z3 gave
up on, so a later check tries again.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Callable

#: entries a memo keeps by default
MAX_ENTRIES = 512


class Memo:
    """A bounded least-recently-used map: ``memo[key] = value``, ``key in memo``, ``memo[key]``,
    or ``memo.get(key, compute, keep)``.

    Parameters
    ----------
    max_entries : int
        The entries kept; storing one more drops the least recently used.
    """

    def __init__(self, max_entries: int = MAX_ENTRIES):
        self.max_entries = max_entries
        self._items: OrderedDict = OrderedDict()

    def __contains__(self, key) -> bool:
        return key in self._items

    def __getitem__(self, key):
        self._items.move_to_end(key)
        return self._items[key]

    def __setitem__(self, key, value) -> None:
        self._items[key] = value
        self._items.move_to_end(key)
        while len(self._items) > self.max_entries:
            self._items.popitem(last=False)

    def get(self, key, compute: Callable, keep: Callable = lambda value: True):
        """The value of ``key``; on a miss ``compute()``, kept when ``keep(value)`` (a None key is never kept)."""
        if key is not None and key in self._items:
            return self[key]
        value = compute()
        if key is not None and keep(value):
            self[key] = value
        return value

    def clear(self) -> None:
        """Forget everything."""
        self._items.clear()

    def __len__(self) -> int:
        return len(self._items)


__all__ = ["MAX_ENTRIES", "Memo"]
