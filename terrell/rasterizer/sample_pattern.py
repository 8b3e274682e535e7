"""Where the samples of a pixel lie, measured on the driver, for the coverage test of
compute shader (2).

A triangle makes fragments only where it covers a sample point of a pixel (the GL
rasterization rules), so a plain triangle that covers none of them adds nothing to the
picture: not a colour, not a depth. Sub-pixel triangles mostly cover none (fig. 14's ring
at 640x360: four in five of the triangles it drew, 241,813 → 49,326), and on llvmpipe every
drawn triangle costs its setup on one thread whatever it covers. Compute shader (2) leaves
them out of the draws (``covers_no_sample``), which needs the sample positions: GL leaves
them to the driver (``glGetMultisamplefv`` reads nothing on llvmpipe), so they are measured
here: one draw into a one-pixel target of the sample count, whose fragment stage writes
``gl_SamplePosition``, read back sample by sample.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..tolerances import COVERAGE_MARGIN_SUBPIXELS

__all__ = ["MAX_SAMPLE_POSITIONS", "NO_COVERAGE", "coverage_uniforms", "measure_sample_positions"]

#: The most sample positions the coverage test takes (u_sample_positions[8]); beyond it the
#: test is off.
MAX_SAMPLE_POSITIONS = 8

_VERTEX = """#version 450
void main() {
    vec2 corner = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(corner, 0.0, 1.0);
}
"""
_FRAGMENT = """#version 450
out vec4 colour;
void main() {
    colour = vec4(gl_SamplePosition, 0.0, 1.0);  // per-sample shading: each its own place
}
"""
_READ = """#version 450
layout(local_size_x = 1) in;
layout(binding = 0) uniform sampler2DMS u_samples;
layout(std430, binding = 0) writeonly buffer Positions { vec4 positions[]; };
void main() {
    int n = textureSamples(u_samples);
    positions[0] = vec4(float(n), 0.0, 0.0, 0.0);
    for (int i = 0; i < n && i < 64; ++i) {
        positions[i + 1] = texelFetch(u_samples, ivec2(0), i);
    }
}
"""


def measure_sample_positions(ctx: moderngl.Context, samples: int) -> np.ndarray | None:
    """The sample positions of a pixel of a target with ``samples`` samples (leaves its own
    framebuffer bound: the caller binds its target again).

    Returns
    -------
    (k, 2) float64 or None
        Inside the pixel, in pixels from its lower left corner (GL window coordinates: x
        right, y up); one sample at its centre for a single-sampled target (``samples`` ≤ 1).
        None where the driver gave no usable positions (the coverage test is then off).
    """
    if samples <= 1:
        return np.array([[0.5, 0.5]])
    colour = ctx.texture((1, 1), 4, samples=samples, dtype="f4")
    fbo = ctx.framebuffer([colour])
    program = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
    vao = ctx.vertex_array(program, [])
    reader = ctx.compute_shader(_READ)
    out = ctx.buffer(reserve=16 * 65)
    try:
        fbo.use()
        fbo.clear(-1.0, -1.0, 0.0, 0.0)
        vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)
        colour.use(0)
        out.bind_to_storage_buffer(0)
        reader.run()
        ctx.memory_barrier(moderngl.BUFFER_UPDATE_BARRIER_BIT)
        data = np.frombuffer(out.read(), "f4").reshape(-1, 4)
    finally:
        for obj in (out, reader, vao, program, fbo, colour):
            obj.release()
    n = int(data[0, 0])
    positions = data[1 : n + 1, :2].astype(np.float64)
    if n < 1 or not np.all((positions >= 0.0) & (positions <= 1.0)):
        return None  # not what GL promises: draw every triangle
    return positions


def coverage_uniforms(positions: np.ndarray | None, subpixel_bits: int) -> dict[str, object]:
    """The triangle pass's uniforms of the coverage test: ``u_sample_count`` (0: off, every
    triangle drawn), ``u_sample_positions`` and ``u_coverage_margin`` (px: a sample nearer
    than that to a triangle counts as covered, for the rasterizer's snapping of the corners
    to 2^-subpixel_bits of a pixel)."""
    if positions is None or len(positions) > MAX_SAMPLE_POSITIONS:
        return {"u_sample_count": 0}
    padded = np.zeros((MAX_SAMPLE_POSITIONS, 2), "f4")
    padded[: len(positions)] = positions
    margin = COVERAGE_MARGIN_SUBPIXELS * 2.0 ** -max(int(subpixel_bits), 1)
    return {
        "u_sample_count": len(positions),
        "u_sample_positions": padded.tobytes(),
        "u_coverage_margin": float(margin),
    }


#: The uniforms of a frame without the coverage test (every triangle drawn).
NO_COVERAGE = coverage_uniforms(None, 0)
