"""An explicit, bounded cache for built CasADi objects (steppers, cycle equations, NLP solvers).

Building the model's functions and IPOPT solvers costs 0.1–2 s; a study reuses them hundreds of
times. Every function that builds such objects takes ``cache=`` (default :data:`DEFAULT`), so a
caller can pass its own, clear it, or size it; entries are evicted least-recently-used beyond
``maxsize``, so the memory is bounded. Keys describe structure only (what shapes the symbolic
model: mechanism, medium law and coefficients, spring type, grid), never numeric designs.
"""
from __future__ import annotations

from collections import OrderedDict
from typing import Any, Callable, Hashable


class Cache:
    """Least-recently-used map from structure keys to built objects."""

    def __init__(self, maxsize: int = 32):
        if maxsize < 1:
            raise ValueError(f"maxsize: must be >= 1, got {maxsize}")
        self.maxsize = maxsize
        self._items: OrderedDict = OrderedDict()
        self.hits = self.misses = 0

    def get(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """The cached object for ``key``, built by ``build()`` on a miss."""
        if key in self._items:
            self._items.move_to_end(key)
            self.hits += 1
            return self._items[key]
        self.misses += 1
        value = build()
        self._items[key] = value
        while len(self._items) > self.maxsize:
            self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        self._items.clear()

    def __len__(self) -> int:
        return len(self._items)


DEFAULT = Cache(maxsize=32)
