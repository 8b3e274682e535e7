"""Arrays that the shaders gather from, held in 2-D textures instead of storage buffers.

The compute passes and the vertex stages read each vertex's, edge's and triangle's data by
index. Mesa's llvmpipe turns every storage-buffer load of a non-uniform index into a loop
over the SIMD lanes, with a bounds test and a branch per lane, so that one ``vec4`` load
costs about as much as a whole Newton step of the retarded-time solve; a ``texelFetch`` is a
branch-free gather, about ten times cheaper (``benchmarks/gather_costs.py``). On GPUs the two
cost about the same. So the arrays those stages read are textures: element ``i`` of an array
is texel ``(i mod w, i div w)`` of a texture ``w`` texels wide (a power of two, at most
:data:`TEXEL_ROW`), fetched with ``FETCH(sampler, i)`` and written by a compute stage with
``STORE(image, i, value)`` (``texel_arrays.glsl``). Storage buffers stay for what is written
in scattered order or read once.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import RenderError

__all__ = ["TEXEL_ROW", "TEXEL_UNITS", "IMAGE_UNITS", "TexelArray"]

#: The widest row of a texel array (texels; 4096 is below every GL 4.5 texture-size limit).
TEXEL_ROW = 4096

#: The texture units of the arrays (``layout(binding = N) uniform sampler2D`` in the shaders;
#: units 0-7 are the colour tables', the sky's, the deferred pass's and the albedo's).
TEXEL_UNITS = {
    "positions": 8,  # mesh vertices, object frame (x, y, z, 1)
    "normals": 9,  # mesh vertex normals (x, y, z, 0)
    "corners": 10,  # per triangle its vertices (i0, i1, i2, 0)
    "triangle_edges": 11,  # per triangle its edges opposite corners 0, 1, 2 (e0, e1, e2, 0)
    "edges": 12,  # per edge its vertices and its two triangles (a, b, face 0, face 1)
    "face_planes": 13,  # per triangle its object-frame plane (n, n.a)
    "projected_clip": 14,  # compute shader (1)'s results (projected.glsl)
    "projected_extra": 15,
    "projected_rel": 16,
    "edge_factors": 17,  # compute shader (2)'s edge pass: (factor, flags)
    "motion_table": 18,  # a moving object's motion table (rasterizer/moving.py)
    "doppler_lut": 19,  # the 1-D Doppler tables, a row of 4096 texels each (rasterizer/lut.py)
}

#: The image units the compute stages write the arrays through.
IMAGE_UNITS = {
    "projected_clip": 0,
    "projected_extra": 1,
    "projected_rel": 2,
    "edge_factors": 3,
}

_DTYPES = {"f4": np.float32, "u4": np.uint32}


def _width(n: int) -> int:
    width = 1
    while width < min(max(n, 1), TEXEL_ROW):
        width *= 2
    return width


class TexelArray:
    """``n`` elements of ``components`` float32 (``"f4"``) or uint32 (``"u4"``) values in a
    2-D texture (see the module docstring).

    Parameters
    ----------
    ctx : moderngl.Context
    n : int
        Elements.
    components : {1, 2, 3, 4}
    dtype : {"f4", "u4"}
    data : array_like, optional
        ``(n, components)`` initial contents.
    name : str
        What it holds, for the error raised when it does not fit a texture.
    """

    def __init__(
        self,
        ctx: moderngl.Context,
        n: int,
        components: int,
        dtype: str = "f4",
        data=None,
        name: str = "array",
    ):
        self.n, self.components, self.dtype = max(int(n), 1), components, dtype
        width = _width(self.n)
        height = -(-self.n // width)
        limit = int(ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384))
        if height > limit:
            raise RenderError(
                f"{name}: {n} elements do not fit a {TEXEL_ROW} x {limit} texture "
                "(GL_MAX_TEXTURE_SIZE)"
            )
        self.width, self.height = width, height
        self.texture = ctx.texture((width, height), components, dtype=dtype)
        # integer textures are complete only with nearest filtering (texelFetch ignores it)
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.texture.repeat_x = self.texture.repeat_y = False
        if data is not None:
            self.write(data)

    def write(self, data, offset: int = 0) -> None:
        """Replace ``len(data)`` elements (``(k, components)``) from element ``offset`` on."""
        values = np.asarray(data, dtype=_DTYPES[self.dtype]).reshape(-1, self.components)
        k, w = len(values), self.width
        if offset < 0 or offset + k > self.n:
            raise ValueError(
                f"elements {offset}..{offset + k} written to a texel array of {self.n}"
            )
        while k:  # a partial first row, the whole rows, a partial last row
            x, y = offset % w, offset // w
            if x == 0 and k >= w:
                count = (k // w) * w
                viewport = (0, y, w, k // w)
            else:
                count = min(k, w - x)
                viewport = (x, y, count, 1)
            self.texture.write(np.ascontiguousarray(values[:count]).tobytes(), viewport=viewport)
            values, offset, k = values[count:], offset + count, k - count

    def read(self) -> np.ndarray:
        """The ``(n, components)`` elements (reads the GPU)."""
        raw = np.frombuffer(self.texture.read(), dtype=_DTYPES[self.dtype])
        return raw.reshape(-1, self.components)[: self.n]

    def use(self, name: str) -> None:
        """Bind for fetching at ``name``'s texture unit (:data:`TEXEL_UNITS`)."""
        self.texture.use(TEXEL_UNITS[name])

    def bind_image(self, name: str) -> None:
        """Bind for writing at ``name``'s image unit (:data:`IMAGE_UNITS`)."""
        self.texture.bind_to_image(IMAGE_UNITS[name], read=False, write=True)

    def release(self) -> None:
        self.texture.release()
