"""Texel arrays (rasterizer/texel_arrays.py): element i at texel (i mod w, i div w), written
in pieces and read back, and fetched by a shader exactly as stored."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.errors import RenderError
from terrell.rasterizer.texel_arrays import TEXEL_ROW, TexelArray


@pytest.mark.parametrize("n", [1, 5, TEXEL_ROW, TEXEL_ROW + 7, 3 * TEXEL_ROW - 1])
def test_writes_at_offsets_land_where_read(gl, n):
    # Pieces that start and end inside a row, span whole rows, or both: the array reads back
    # as a NumPy array given the same writes.
    rng = np.random.default_rng(n)
    with gl.ctx:
        array = TexelArray(gl.ctx, n, 3, data=rng.random((n, 3)))
        want = array.read().copy()
        for _ in range(25):
            offset = int(rng.integers(0, n))
            k = int(rng.integers(0, n - offset + 1))
            values = rng.random((k, 3)).astype("f4")
            array.write(values, offset)
            want[offset : offset + k] = values
            np.testing.assert_array_equal(array.read(), want)
        with pytest.raises(ValueError, match="written to a texel array of"):
            array.write(np.zeros((2, 3)), n - 1)
        array.release()


def test_fetch_reads_element_i(gl):
    # texel_arrays.glsl's FETCH in a compute shader returns element i, for integer and float
    # arrays wider than one row.
    n = TEXEL_ROW + 300
    values = np.arange(4 * n, dtype=np.uint32).reshape(n, 4)
    source = """#version 450
layout(local_size_x = 64) in;
#include "texel_arrays.glsl"
layout(binding = 8) uniform usampler2D u_values;
layout(binding = 9) uniform sampler2D u_floats;
layout(std430, binding = 0) writeonly buffer Out { uvec4 out_u[]; };
layout(std430, binding = 1) writeonly buffer OutF { vec4 out_f[]; };
uniform uint u_count;
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < u_count) {
        out_u[i] = FETCH(u_values, i);
        out_f[i] = FETCH(u_floats, i);
    }
}
"""
    with gl.ctx:
        ints = TexelArray(gl.ctx, n, 4, "u4", values)
        floats = TexelArray(gl.ctx, n, 4, "f4", values.astype("f4") * 0.5)
        program = gl.ctx.compute_shader(source)
        program["u_count"] = n
        out_u = gl.ctx.buffer(reserve=16 * n)
        out_f = gl.ctx.buffer(reserve=16 * n)
        ints.texture.use(8)
        floats.texture.use(9)
        out_u.bind_to_storage_buffer(0)
        out_f.bind_to_storage_buffer(1)
        program.run(group_x=-(-n // 64))
        got_u = np.frombuffer(out_u.read(), "u4").reshape(n, 4)
        got_f = np.frombuffer(out_f.read(), "f4").reshape(n, 4)
        for obj in (program, out_u, out_f, ints, floats):
            obj.release()
    np.testing.assert_array_equal(got_u, values)
    np.testing.assert_array_equal(got_f, values.astype("f4") * 0.5)


def test_an_array_too_large_for_a_texture_is_refused():
    # A stand-in context whose textures are 2 rows high: a clear error naming the array.
    from types import SimpleNamespace

    ctx = SimpleNamespace(info={"GL_MAX_TEXTURE_SIZE": 2})
    with pytest.raises(RenderError, match="mesh positions: 9000 elements do not fit"):
        TexelArray(ctx, 9000, 4, name="mesh positions")
