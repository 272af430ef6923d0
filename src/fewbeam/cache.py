"""A bounded least-recently-used dictionary, for the onboard core's operator caches."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable
from typing import Generic, TypeVar

__all__ = ["LRU"]

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class LRU(Generic[K, V]):
    """A bounded least-recently-used dictionary."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._d: OrderedDict[K, V] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, key: K) -> V | None:
        value = self._d.get(key)
        if value is None:
            self.misses += 1
            return None
        self.hits += 1
        self._d.move_to_end(key)
        return value

    def __contains__(self, key: object) -> bool:
        return key in self._d

    def put(self, key: K, value: V) -> None:
        self._d[key] = value
        self._d.move_to_end(key)
        while len(self._d) > self._size:
            self._d.popitem(last=False)

    def __len__(self) -> int:
        return len(self._d)
