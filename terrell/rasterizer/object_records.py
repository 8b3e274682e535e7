"""Per-object uniforms of the compute stages as records in a uniform buffer.

Compute shaders (1) and (2) run once per stage for a whole batch of objects (the objects of a
frame that share a specialisation: :mod:`~terrell.rasterizer.compute_pass`). The
dispatch's ``y`` work groups are the objects, its ``x`` work groups an object's vertices,
edges or triangles (``OBJECT_INVOCATION``, which a shader's ``main`` takes as its index).
Each object's uniforms (its placement, motion, retarded-time settings, culling caps, where
its regions of the shared arrays start, and the camera's, which every record repeats) are a
record of a ``std140`` uniform block, read as ``object_records[gl_WorkGroupID.y]``: an index
the same for a whole work group, which llvmpipe loads once for its SIMD lanes (an index the
shader computes is not known to be the same across the work group: each use is a gather).

The shaders keep declaring ordinary uniforms (``uniform vec3 u_offset;``), which the draws set
as usual. For a compute stage, :func:`with_object_records` rewrites every such declaration of a
plain (non-opaque) uniform into a macro for its record field, and :class:`RecordLayout` packs
the values the renderer would have set into the records' bytes, by the ``std140`` rules
(OpenGL 4.5 core, §7.6.2.2).
"""

from __future__ import annotations

import functools
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["RECORDS_BINDING", "RecordField", "RecordLayout", "with_object_records"]

#: The uniform-buffer binding of the records block.
RECORDS_BINDING = 0

# type: (scalar dtype, components, std140 base alignment, size) of one element
_TYPES = {
    "float": ("f4", 1, 4, 4),
    "int": ("i4", 1, 4, 4),
    "uint": ("u4", 1, 4, 4),
    "bool": ("i4", 1, 4, 4),
    "double": ("f8", 1, 8, 8),
    "vec2": ("f4", 2, 8, 8),
    "vec3": ("f4", 3, 16, 12),
    "vec4": ("f4", 4, 16, 16),
    "ivec2": ("i4", 2, 8, 8),
    "ivec3": ("i4", 3, 16, 12),
    "ivec4": ("i4", 4, 16, 16),
    "uvec2": ("u4", 2, 8, 8),
    "uvec3": ("u4", 3, 16, 12),
    "uvec4": ("u4", 4, 16, 16),
    "dvec2": ("f8", 2, 16, 16),
    "dvec3": ("f8", 3, 32, 24),
    "dvec4": ("f8", 4, 32, 32),
}
# matrices: (columns, column type); std140 stores a matrix as an array of its columns
_MATRICES = {"mat2": (2, "vec2"), "mat3": (3, "vec3"), "mat4": (4, "vec4")}

_DECLARATION = re.compile(
    r"^[ \t]*uniform[ \t]+(\w+)[ \t]+(\w+)[ \t]*(?:\[[ \t]*(\d+)[ \t]*\])?[ \t]*;[^\n]*$",
    re.MULTILINE,
)
_INCLUDE = re.compile(r'^[ \t]*#include[ \t]+"([^"]+)"[^\n]*$', re.MULTILINE)


def _round_up(n: int, k: int) -> int:
    return -(-n // k) * k


@dataclass(frozen=True)
class RecordField:
    """One uniform in the record: its name, GLSL type, array length (0: not an array) and
    byte offset in the record."""

    name: str
    glsl_type: str
    length: int
    offset: int

    def _columns(self) -> tuple[int, str]:
        return _MATRICES.get(self.glsl_type, (1, self.glsl_type))

    def stride(self) -> int:
        """Bytes from one array element (or matrix column) to the next (std140: a multiple
        of 16)."""
        _, column = self._columns()
        _, _, align, size = _TYPES[column]
        return _round_up(max(align, size), 16)

    def alignment(self) -> int:
        _, column = self._columns()
        _, _, align, _ = _TYPES[column]
        if self.length or self.glsl_type in _MATRICES:
            return _round_up(align, 16)
        return align

    def size(self) -> int:
        columns, column = self._columns()
        _, _, _, size = _TYPES[column]
        if not self.length and self.glsl_type not in _MATRICES:
            return size
        return max(1, self.length) * columns * self.stride()

    def format(self) -> str:
        """The field's ``struct`` format: each element's (or column's) values, then the
        padding to the next (std140)."""
        columns, column = self._columns()
        dtype, components, _, size = _TYPES[column]
        code = _CODES[dtype] * components
        if not self.length and self.glsl_type not in _MATRICES:
            return code
        pad = self.stride() - size
        return (code + "x" * pad) * (max(1, self.length) * columns)

    @functools.cached_property
    def _shape(self) -> tuple[int, bool, tuple]:
        """(values, float or integer, zeros) of :meth:`values`."""
        columns, column = self._columns()
        dtype, components, _, _ = _TYPES[column]
        count = max(1, self.length) * columns * components
        floating = dtype in ("f4", "f8")
        return count, floating, (0.0 if floating else 0,) * count

    def values(self, value) -> tuple:
        """``value`` (as :func:`~terrell.rasterizer.programs.set_uniform` takes it: a number, a
        tuple, or an array's or a matrix's float32 or int32 bytes; None: zeros) as the flat
        tuple :meth:`format` packs."""
        count, floating, zeros = self._shape
        if value is None:
            return zeros
        kind = type(value)
        if count == 1 and isinstance(value, int | float):  # most: a number
            return (value,) if floating or kind is not float else (int(value),)
        if kind is tuple and len(value) == count and floating:
            return value  # a vector of Python floats
        if isinstance(value, int | float):
            flat = (value,)
        elif kind is bytes:
            flat = _unpacked(value, "f" if floating else "i")
        else:
            flat = tuple(np.asarray(value).reshape(-1).tolist())
        flat = flat[:count] + zeros[: max(0, count - len(flat))]
        return flat if floating else tuple(int(v) for v in flat)


_CODES = {"f4": "f", "f8": "d", "i4": "i", "u4": "I"}


@functools.lru_cache(maxsize=256)
def _unpacked(data: bytes, code: str) -> tuple:
    """An array's or matrix's bytes as its values (kept: most are the same every frame)."""
    return struct.unpack(f"<{len(data) // 4}{code}", data)


@dataclass(frozen=True)
class RecordLayout:
    """The ``std140`` layout of one object's record: its fields and its size (the array
    stride of ``object_records``)."""

    fields: tuple[RecordField, ...]
    stride: int
    capacity: int  # records in the block (a batch of more objects takes several dispatches)

    @property
    def size(self) -> int:
        """Bytes of the whole block (a buffer bound to it holds at least as many)."""
        return self.capacity * self.stride

    @functools.cached_property
    def _by_offset(self) -> tuple[RecordField, ...]:
        return tuple(sorted(self.fields, key=lambda f: f.offset))

    @functools.cached_property
    def _format(self) -> struct.Struct:
        parts, at = ["<"], 0
        for f in sorted(self.fields, key=lambda f: f.offset):
            parts.append("x" * (f.offset - at) + f.format())
            at = f.offset + f.size()
        parts.append("x" * (self.stride - at))
        return struct.Struct("".join(parts))

    def pack(self, records: list[Mapping[str, object]]) -> bytes:
        """The block's bytes for these objects (each a mapping of uniform names to values,
        as the uniforms would be set: :func:`~terrell.rasterizer.programs.set_uniform`); a
        field whose uniform is not given is zero."""
        if len(records) > self.capacity:
            raise ValueError(f"{len(records)} records in a block of {self.capacity}")
        fmt, fields = self._format, self._by_offset
        out = bytearray(len(records) * self.stride)
        for k, values in enumerate(records):
            flat = [v for f in fields for v in f.values(values.get(f.name))]
            fmt.pack_into(out, k * self.stride, *flat)
        return bytes(out)


def expand_includes(source: str, load) -> str:
    """``source`` with each ``#include "name"`` line replaced by ``load(name)`` (itself
    expanded), as :attr:`moderngl.Context.includes` does."""

    def one(match: re.Match) -> str:
        return expand_includes(load(match.group(1)), load)

    return _INCLUDE.sub(one, source)


def _is_plain(glsl_type: str) -> bool:
    return glsl_type in _TYPES or glsl_type in _MATRICES


def with_object_records(source: str, max_block_bytes: int) -> tuple[str, RecordLayout]:
    """A compute shader's source (includes expanded) with its plain uniforms read from the
    record of the work group's object, and that record's layout.

    Every declaration ``uniform T name;`` (or ``uniform T name[N];``) of a non-opaque type
    becomes ``#define name (object_records[gl_WorkGroupID.y].field)``, in place, so that a
    declaration in a branch the preprocessor drops defines nothing; the record has a field
    for each (a name declared with two types, in exclusive branches, gets one field per
    type). The block and ``OBJECT_INVOCATION`` go after the ``#version`` line.

    Parameters
    ----------
    source : str
    max_block_bytes : int
        GL_MAX_UNIFORM_BLOCK_SIZE: the block holds as many records as fit.
    """
    declared: dict[tuple[str, str, int], str] = {}  # (name, type, length) -> field name
    names: dict[str, int] = {}
    for match in _DECLARATION.finditer(source):
        glsl_type, name, length = match.group(1), match.group(2), int(match.group(3) or 0)
        if not _is_plain(glsl_type) or (name, glsl_type, length) in declared:
            continue
        names[name] = names.get(name, 0) + 1
        declared[(name, glsl_type, length)] = name if names[name] == 1 else f"{name}_{glsl_type}"
    fields, offset = [], 0
    for (_, glsl_type, length), field_name in declared.items():
        probe = RecordField(field_name, glsl_type, length, 0)
        offset = _round_up(offset, probe.alignment())
        fields.append(RecordField(field_name, glsl_type, length, offset))
        offset += probe.size()
    # the array stride of a structure: its size rounded up to its alignment (at least 16)
    align = max([16, *(f.alignment() for f in fields)])
    stride = _round_up(max(offset, 1), align)
    capacity = max(1, min(max_block_bytes, 65536) // stride)

    def replace(match: re.Match) -> str:
        glsl_type, name, length = match.group(1), match.group(2), int(match.group(3) or 0)
        if not _is_plain(glsl_type):
            return match.group(0)
        field_name = declared[(name, glsl_type, length)]
        return f"#define {name} (object_records[gl_WorkGroupID.y].{field_name})"

    body = _DECLARATION.sub(replace, source)
    members = "".join(
        f"    {f.glsl_type} {f.name}{f'[{f.length}]' if f.length else ''};\n" for f in fields
    )
    block = (
        f"struct ObjectRecord {{\n{members}}};\n"
        f"layout(std140, binding = {RECORDS_BINDING}) uniform ObjectRecords {{\n"
        f"    ObjectRecord object_records[{capacity}];\n}};\n"
        "#define OBJECT_INVOCATION gl_GlobalInvocationID.x"
    )
    first, _, rest = body.partition("\n")
    if not first.startswith("#version"):
        raise ValueError("a shader source must start with its #version line")
    # record fields keyed by uniform name for packing (the first type's field carries it; a
    # second type of the same name is filled from the same value)
    by_uniform = tuple(
        RecordField(name, f.glsl_type, f.length, f.offset)
        for ((name, _, _), _), f in zip(declared.items(), fields, strict=True)
    )
    return f"{first}\n{block}\n{rest}", RecordLayout(by_uniform, stride, capacity)
