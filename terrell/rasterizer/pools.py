"""Arrays shared by many objects, each object's data a region of one array.

One dispatch of a compute stage runs for a batch of objects (compute_pass.py), so what an
object's invocations read or write must be reachable through one binding: the moving
objects' motion tables share one texel array (:class:`TexelPool`) and their retarded-time
histories one storage buffer (:class:`BufferPool`); an object's record carries where its
region starts.
"""

from __future__ import annotations

import bisect

import moderngl

from .texel_arrays import TEXEL_ROW, TexelArray

__all__ = ["BufferPool", "Regions", "TexelPool"]


class Regions:
    """First-fit allocation of ``[start, start + length)`` regions of ``capacity`` units;
    freed regions merge with free neighbours."""

    def __init__(self, capacity: int):
        self.capacity = int(capacity)
        self._free: list[tuple[int, int]] = [(0, self.capacity)] if capacity else []
        self._used: dict[int, int] = {}

    def allocate(self, length: int) -> int | None:
        """The start of a free region of ``length`` units (None: none is large enough)."""
        length = max(1, int(length))
        for k, (start, size) in enumerate(self._free):
            if size >= length:
                if size == length:
                    del self._free[k]
                else:
                    self._free[k] = (start + length, size - length)
                self._used[start] = length
                return start
        return None

    def free(self, start: int) -> None:
        length = self._used.pop(start)
        k = bisect.bisect(self._free, (start, length))
        self._free.insert(k, (start, length))
        # merge with the next, then the previous
        if k + 1 < len(self._free) and start + length == self._free[k + 1][0]:
            self._free[k] = (start, length + self._free.pop(k + 1)[1])
        if k > 0 and self._free[k - 1][0] + self._free[k - 1][1] == start:
            prev = self._free.pop(k - 1)
            self._free[k - 1] = (prev[0], prev[1] + self._free[k - 1][1])

    def grow(self, capacity: int) -> None:
        """Add ``capacity - self.capacity`` units at the end (regions keep their starts)."""
        added = int(capacity) - self.capacity
        if added <= 0:
            return
        if self._free and self._free[-1][0] + self._free[-1][1] == self.capacity:
            start, size = self._free[-1]
            self._free[-1] = (start, size + added)
        else:
            self._free.append((self.capacity, added))
        self.capacity = int(capacity)

    @property
    def used(self) -> int:
        """Units in allocated regions."""
        return sum(self._used.values())


class _Pool:
    """Regions of an array that grows (doubling) when no free region is large enough; the
    regions keep their starts and contents."""

    def __init__(self, capacity: int):
        self.regions = Regions(capacity)

    def allocate(self, length: int) -> int:
        start = self.regions.allocate(length)
        if start is None:
            old = capacity = self.regions.capacity
            while capacity < 2 * old or capacity - old < length:  # the added tail holds it
                capacity *= 2
            self._grow(capacity)
            self.regions.grow(capacity)
            start = self.regions.allocate(length)
        return start

    def free(self, start: int) -> None:
        self.regions.free(start)

    def _grow(self, capacity: int) -> None:
        raise NotImplementedError


class TexelPool(_Pool):
    """Regions (in elements) of one :class:`~terrell.rasterizer.texel_arrays.TexelArray` of
    ``components`` float32 values, :data:`~terrell.rasterizer.texel_arrays.TEXEL_ROW` wide
    whatever it holds, so that an element's texel does not move when the array grows."""

    def __init__(self, ctx: moderngl.Context, components: int, name: str):
        super().__init__(TEXEL_ROW)
        self.ctx, self.components, self.name = ctx, components, name
        self.array = TexelArray(ctx, TEXEL_ROW, components, name=name)

    def write(self, start: int, data) -> None:
        self.array.write(data, start)

    def _grow(self, capacity: int) -> None:
        old = self.array
        self.array = TexelArray(self.ctx, capacity, self.components, name=self.name)
        self.array.write(old.read(), 0)  # (reads the GPU: only when the pool grows)
        old.release()

    def release(self) -> None:
        self.array.release()


class BufferPool(_Pool):
    """Regions (in units of ``unit`` bytes) of one storage buffer."""

    def __init__(self, ctx: moderngl.Context, unit: int, capacity: int = 1024):
        super().__init__(capacity)
        self.ctx, self.unit = ctx, int(unit)
        self.buffer = ctx.buffer(reserve=capacity * self.unit)

    def _grow(self, capacity: int) -> None:
        old = self.buffer
        self.buffer = self.ctx.buffer(reserve=capacity * self.unit)
        self.ctx.copy_buffer(self.buffer, old)  # on the GPU
        old.release()

    def release(self) -> None:
        self.buffer.release()
