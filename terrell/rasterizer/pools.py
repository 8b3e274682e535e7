"""Arrays shared by many objects, each object's (or mesh's) data a region of one array.

One dispatch of a compute stage runs for a batch of objects (compute_pass.py), so what an
object's invocations read or write must be reachable through one binding: the meshes' vertex
arrays, the objects' work arrays (gpu_mesh.py), their retarded-time histories and their
motion tables (moving.py) are each one array, and an object's record carries where its
regions start.
"""

from __future__ import annotations

import bisect

import moderngl

from .texel_arrays import TEXEL_ROW, TexelArray

__all__ = ["BufferPool", "Regions", "TexelPool"]


class Regions:
    """First-fit allocation of ``[start, start + length)`` regions of ``capacity`` units;
    freed regions merge with free neighbours. With ``align``, every start and length is a
    multiple of it (the capacity too)."""

    def __init__(self, capacity: int, align: int = 1):
        self.align = int(align)
        self.capacity = self._round(int(capacity))
        self._free: list[tuple[int, int]] = [(0, self.capacity)] if self.capacity else []
        self._used: dict[int, int] = {}

    def _round(self, n: int) -> int:
        return -(-n // self.align) * self.align

    def allocate(self, length: int) -> int | None:
        """The start of a free region of ``length`` units (None: none is large enough)."""
        length = self._round(max(1, int(length)))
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
        capacity = self._round(int(capacity))
        added = capacity - self.capacity
        if added <= 0:
            return
        if self._free and self._free[-1][0] + self._free[-1][1] == self.capacity:
            start, size = self._free[-1]
            self._free[-1] = (start, size + added)
        else:
            self._free.append((self.capacity, added))
        self.capacity = capacity

    @property
    def used(self) -> int:
        """Units in allocated regions."""
        return sum(self._used.values())


class _Pool:
    """Regions of arrays that grow (at least doubling) when no free region is large enough;
    the regions keep their starts, and their contents where ``keep``."""

    def __init__(self, capacity: int, align: int, keep: bool):
        self.regions = Regions(capacity, align)
        self.keep = keep
        #: how many times the arrays were made anew (a draw's vertex arrays follow it)
        self.generation = 0

    def allocate(self, length: int) -> int:
        start = self.regions.allocate(length)
        if start is None:
            old = capacity = self.regions.capacity
            while capacity < 2 * old or capacity - old < length:  # the added tail holds it
                capacity *= 2
            self.regions.grow(capacity)
            self._grow(self.regions.capacity)
            self.generation += 1
            start = self.regions.allocate(length)
        return start

    def free(self, start: int) -> None:
        self.regions.free(start)

    def _grow(self, capacity: int) -> None:
        raise NotImplementedError


class TexelPool(_Pool):
    """Regions (in elements) of texel arrays that share an allocation: ``arrays`` maps each
    name to its (dtype, components); they are :data:`~terrell.rasterizer.texel_arrays.
    TEXEL_ROW` wide whatever they hold, so an element's texel does not move when they grow."""

    def __init__(
        self,
        ctx: moderngl.Context,
        arrays: dict[str, tuple[str, int]],
        what: str,
        keep: bool = True,
    ):
        super().__init__(TEXEL_ROW, 1, keep)
        self.ctx, self.specs, self.what = ctx, dict(arrays), what
        self.arrays = self._make(TEXEL_ROW)

    def _make(self, capacity: int) -> dict[str, TexelArray]:
        return {
            name: TexelArray(self.ctx, capacity, c, dtype, name=f"{self.what} ({name})")
            for name, (dtype, c) in self.specs.items()
        }

    def write(self, name: str, start: int, data) -> None:
        self.arrays[name].write(data, start)

    def _grow(self, capacity: int) -> None:
        old, self.arrays = self.arrays, self._make(capacity)
        for name, array in old.items():
            if self.keep:
                self.arrays[name].write(array.read(), 0)  # (reads the GPU: only when it grows)
            array.release()

    def release(self) -> None:
        for array in self.arrays.values():
            array.release()


class BufferPool(_Pool):
    """Regions of storage buffers that share an allocation, in units of which ``buffers``
    gives each buffer's bytes; with ``align`` units, every region starts at a multiple."""

    def __init__(
        self,
        ctx: moderngl.Context,
        buffers: dict[str, int],
        capacity: int = 1024,
        align: int = 1,
        keep: bool = True,
    ):
        super().__init__(capacity, align, keep)
        self.ctx, self.unit_bytes = ctx, dict(buffers)
        self.buffers = self._make(self.regions.capacity)

    def _make(self, capacity: int) -> dict[str, moderngl.Buffer]:
        return {name: self.ctx.buffer(reserve=capacity * b) for name, b in self.unit_bytes.items()}

    def _grow(self, capacity: int) -> None:
        old, self.buffers = self.buffers, self._make(capacity)
        for name, buffer in old.items():
            if self.keep:
                self.ctx.copy_buffer(self.buffers[name], buffer)  # on the GPU
            buffer.release()

    def release(self) -> None:
        for buffer in self.buffers.values():
            buffer.release()
