"""What a gather costs a compute shader: storage-buffer loads against texel fetches.

    .venv/bin/python benchmarks/gather_costs.py [--invocations 800000] [--repeat 5]

Each row runs one compute shader over ``--invocations`` invocations; each invocation reads
two indices (sorted random vertex numbers, as an edge list reads its ends) and then gathers
``vec4`` values at those indices from a 250,000-element array, held either in a storage
buffer (``layout(std430) readonly buffer``), in a 2-D texture read with ``texelFetch``, or in
an image read with ``imageLoad``. Reported: the least of ``--repeat`` dispatches in ms
(``ctx.finish()`` inside the timing), and the same less the row that gathers nothing.
This is the measurement behind ``terrell/rasterizer/texel_arrays.py``.
"""

from __future__ import annotations

import argparse
import time

import moderngl
import numpy as np

ELEMENTS = 250_000
ROW = 4096

#: (row, what each invocation gathers: a GLSL statement that sets ``vec4 q``)
ROWS = (
    ("nothing (the two indices only)", "vec4 q = vec4(float(a + b));"),
    ("storage buffer, 2 vec4", "vec4 q = B[a] + B[b];"),
    (
        "storage buffer, 6 vec4",
        "vec4 q = B[a] + B[a + 1u] + B[a + 2u] + B[b] + B[b + 1u] + B[b + 2u];",
    ),
    ("texelFetch, 2 vec4", "vec4 q = T(a) + T(b);"),
    (
        "texelFetch, 6 vec4",
        "vec4 q = T(a) + T(a + 1u) + T(a + 2u) + T(b) + T(b + 1u) + T(b + 2u);",
    ),
    ("imageLoad, 2 vec4", "vec4 q = I(a) + I(b);"),
)

SOURCE = """#version 450
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Indices { uint ix[]; };
layout(std430, binding = 1) readonly buffer Data { vec4 B[]; };
layout(std430, binding = 2) writeonly buffer Out { vec2 o[]; };
layout(binding = 0) uniform sampler2D u_data;
layout(rgba32f, binding = 0) uniform readonly image2D u_image;
vec4 T(uint k) { return texelFetch(u_data, ivec2(int(k % %ROW%u), int(k / %ROW%u)), 0); }
vec4 I(uint k) { return imageLoad(u_image, ivec2(int(k % %ROW%u), int(k / %ROW%u))); }
uniform uint u_count;
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= u_count) {
        return;
    }
    uint a = ix[2u * i];
    uint b = ix[2u * i + 1u];
    %BODY%
    o[i] = vec2(q.x + q.y, q.z + q.w);
}
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--invocations", type=int, default=800_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    n = args.invocations
    ctx = moderngl.create_standalone_context(require=450, backend="egl")
    rng = np.random.default_rng(0)
    indices = np.sort(rng.integers(0, ELEMENTS - 2, size=2 * n)).astype("u4")
    data = rng.random((ELEMENTS, 4)).astype("f4")
    height = -(-ELEMENTS // ROW)
    texels = np.zeros((height * ROW, 4), "f4")
    texels[:ELEMENTS] = data
    index_buffer, data_buffer = ctx.buffer(indices.tobytes()), ctx.buffer(data.tobytes())
    out = ctx.buffer(reserve=8 * n)
    texture = ctx.texture((ROW, height), 4, texels.tobytes(), dtype="f4")
    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    print(f"{ctx.info['GL_RENDERER']}; {n} invocations, least of {args.repeat} (ms)\n")
    print("| gather | ms | ms less nothing |\n|---|---:|---:|")
    base = None
    for label, body in ROWS:
        source = SOURCE.replace("%ROW%", str(ROW)).replace("%BODY%", body)
        program = ctx.compute_shader(source)
        program["u_count"] = n
        index_buffer.bind_to_storage_buffer(0)
        data_buffer.bind_to_storage_buffer(1)
        out.bind_to_storage_buffer(2)
        texture.use(0)
        texture.bind_to_image(0, read=True, write=False)
        times = []
        for _ in range(args.repeat):
            ctx.finish()
            start = time.perf_counter()
            program.run(group_x=-(-n // 64))
            ctx.finish()
            times.append(1e3 * (time.perf_counter() - start))
        best = min(times)
        base = best if base is None else base
        print(f"| {label} | {best:.1f} | {best - base:.1f} |")
        program.release()


if __name__ == "__main__":
    main()
