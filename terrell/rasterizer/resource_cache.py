"""GPU resources tied to Python objects, released once the program no longer holds them.

A :class:`Renderer <terrell.rasterizer.Renderer>` uploads each mesh it draws once and keeps
the buffers for later frames. Keyed by the mesh itself, a plain dict would keep every mesh a
script ever made (and its GPU buffers) alive; :class:`ResourceCache` holds its keys weakly
instead. When a key object is collected its resource is queued and released at the next
:meth:`ResourceCache.get` or :meth:`ResourceCache.collect`, which the renderer calls with its
context current (a weakref callback may run anywhere, with no context, so it only queues).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

__all__ = ["ResourceCache"]

V = TypeVar("V")


class ResourceCache(Generic[V]):
    """Values keyed by the identity of live objects; a value must not refer to its key.

    Parameters
    ----------
    release : callable
        ``release(value)`` frees a value's GPU resources (called with the context current).
    """

    def __init__(self, release: Callable[[V], None]):
        self._release = release
        self._items: dict[int, tuple[weakref.ref, V]] = {}
        self._dead: list[int] = []  # ids of collected keys, appended by weakref callbacks

    def __len__(self) -> int:
        return len(self._items)

    def values(self) -> Iterator[V]:
        return iter([value for _, value in self._items.values()])

    def get(self, key: object) -> V | None:
        """The value stored for ``key`` (this very object), or None."""
        self.collect()
        entry = self._items.get(id(key))
        if entry is None or entry[0]() is not key:
            return None
        return entry[1]

    def put(self, key: object, value: V) -> V:
        """Store ``value`` for ``key`` (releasing one stored before); return ``value``."""
        old = self._items.pop(id(key), None)
        if old is not None:
            self._release(old[1])
        dead = self._dead

        def collected(_ref: weakref.ref, key_id: int = id(key)) -> None:
            dead.append(key_id)

        self._items[id(key)] = (weakref.ref(key, collected), value)
        return value

    def discard(self, key: object) -> bool:
        """Release the value stored for ``key`` (this very object), if any; True if there was."""
        entry = self._items.get(id(key))
        if entry is None or entry[0]() is not key:
            return False
        del self._items[id(key)]
        self._release(entry[1])
        return True

    def collect(self) -> int:
        """Release the values whose keys have been collected; return how many."""
        released = 0
        while self._dead:
            key_id = self._dead.pop()
            entry = self._items.get(key_id)
            if entry is not None and entry[0]() is None:  # not a new object with a reused id
                del self._items[key_id]
                self._release(entry[1])
                released += 1
        return released

    def clear(self) -> None:
        """Release every value."""
        items, self._items = self._items, {}
        self._dead.clear()
        for _, value in items.values():
            self._release(value)
