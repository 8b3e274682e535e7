"""Batched compute stages: per-object records (std140 packing held to the GPU), the pools
the objects' regions live in, and a batch's results against each object dispatched alone."""

from __future__ import annotations

import dataclasses
import gc
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrell.physics.motion import CircularOrbit, ConstantSpin, UniformVelocity
from terrell.rasterizer import compute_pass
from terrell.rasterizer.compute_pass import ComputePass
from terrell.rasterizer.object_records import RECORDS_BINDING, with_object_records
from terrell.rasterizer.pools import BufferPool, Regions, TexelPool
from terrell.rasterizer.programs import mat3_bytes
from terrell.scene import Camera, Light, Scene, SceneObject, meshes

# Every kind of plain uniform the compute stages declare, written back as doubles (64 per
# object); u_twice is declared twice, in exclusive branches, with two types.
_PROBE = """#version 450
layout(local_size_x = 1) in;
layout(std430, binding = 1) writeonly buffer Out { double values[]; };
uniform float u_f;
uniform int u_i;
uniform uint u_u;
uniform vec2 u_v2;
uniform vec3 u_v3;
uniform vec4 u_v4;
uniform double u_d;  // a comment after the declaration
uniform dvec3 u_d3;
uniform mat3 u_m;
uniform vec4 u_caps[4];
uniform vec2 u_pos[3];
uniform ivec2 u_iv;
#ifdef NOT_DEFINED
uniform vec3 u_twice;
#else
uniform dvec3 u_twice;
#endif
uniform uint u_count;
void main() {
    uint k = gl_WorkGroupID.y * 64u + OBJECT_INVOCATION;
    values[k++] = u_f;
    values[k++] = u_i;
    values[k++] = u_u;
    for (int c = 0; c < 2; ++c) values[k++] = u_v2[c];
    for (int c = 0; c < 3; ++c) values[k++] = u_v3[c];
    for (int c = 0; c < 4; ++c) values[k++] = u_v4[c];
    values[k++] = u_d;
    for (int c = 0; c < 3; ++c) values[k++] = u_d3[c];
    for (int c = 0; c < 3; ++c) for (int r = 0; r < 3; ++r) values[k++] = u_m[c][r];
    for (int e = 0; e < 4; ++e) for (int c = 0; c < 4; ++c) values[k++] = u_caps[e][c];
    for (int e = 0; e < 3; ++e) for (int c = 0; c < 2; ++c) values[k++] = u_pos[e][c];
    for (int c = 0; c < 2; ++c) values[k++] = u_iv[c];
    for (int c = 0; c < 3; ++c) values[k++] = u_twice[c];
}
"""


def _probe_values(k: int) -> tuple[dict, list[float]]:
    """Object ``k``'s uniforms (as the renderer gives them) and what the probe should write."""
    a = float(k + 1)
    m = np.arange(9, dtype=np.float64).reshape(3, 3) + 10 * a  # row-major
    caps = np.arange(16, dtype=np.float32).reshape(4, 4) - a
    pos = np.array([[0.25, 0.75], [a, -a]], dtype=np.float32)  # 2 of 3: the third is zero
    values = {
        "u_f": 0.5 * a,
        "u_i": -3 * k - 1,
        "u_u": 7 * k + 2,
        "u_v2": (a, -a),
        "u_v3": (1.0, 2.0, a),
        "u_v4": (a, 2 * a, 3 * a, 4 * a),
        "u_d": 1.0 / 3.0 + a,  # needs float64
        "u_d3": (1.0 + 1e-12 * a, -a, 1e10 + a),
        "u_m": mat3_bytes(m),
        "u_caps": caps.tobytes(),
        "u_pos": pos.tobytes(),
        "u_iv": (k, -k),
        "u_twice": (a + 1e-13, 0.0, -a),
    }
    f32 = np.float32
    want = [f32(0.5 * a), -3 * k - 1, 7 * k + 2, f32(a), f32(-a), 1.0, 2.0, f32(a)]
    want += [f32(v) for v in values["u_v4"]] + [values["u_d"], *values["u_d3"]]
    want += [f32(m[r, c]) for c in range(3) for r in range(3)]  # column c, row r
    want += caps.reshape(-1).tolist() + pos.reshape(-1).tolist() + [0.0, 0.0]
    want += [k, -k, *values["u_twice"]]
    return values, want


def test_records_are_read_as_the_uniforms_they_replace(gl):
    """Three objects' records, packed by the std140 rules, read back by a dispatch with a
    work group per object: every value in its place, float64 ones exact."""
    source, layout = with_object_records(_PROBE, 65536)
    assert "uniform float u_f" not in source and "#ifdef NOT_DEFINED" in source
    objects = [_probe_values(k) for k in range(3)]
    with gl.ctx:
        program = gl.ctx.compute_shader(source)
        out = gl.ctx.buffer(reserve=3 * 64 * 8)
        records = gl.ctx.buffer(reserve=layout.size)
        records.write(layout.pack([values for values, _ in objects]))
        records.bind_to_uniform_block(RECORDS_BINDING)
        out.bind_to_storage_buffer(1)
        program.run(group_x=1, group_y=3)  # a work group per object
        got = np.frombuffer(out.read(), "f8").reshape(3, 64)
        for obj in (program, out, records):
            obj.release()
    for k, (_, want) in enumerate(objects):
        np.testing.assert_array_equal(got[k, : len(want)], np.asarray(want, np.float64))


def test_record_layout_follows_std140():
    """Offsets by the std140 rules: vec3 and arrays aligned to 16, dvec3 to 32, mat3 as three
    vec4 columns, the stride a multiple of the largest alignment."""
    _, layout = with_object_records(_PROBE, 65536)
    offsets = {f.name: f.offset for f in layout.fields}
    assert offsets["u_f"] == 0 and offsets["u_i"] == 4 and offsets["u_u"] == 8
    assert offsets["u_v2"] == 16 and offsets["u_v3"] == 32 and offsets["u_v4"] == 48
    assert offsets["u_d"] == 64 and offsets["u_d3"] == 96
    assert offsets["u_m"] == 128 and offsets["u_caps"] == 176  # 128 + 3 x 16
    assert offsets["u_pos"] == 240 and offsets["u_iv"] == 288  # 176 + 4 x 16; 240 + 3 x 16
    assert layout.stride % 32 == 0 and layout.capacity == 65536 // layout.stride
    twice = [f for f in layout.fields if f.name == "u_twice"]
    assert [f.glsl_type for f in twice] == ["vec3", "dvec3"]


def test_a_batch_beyond_the_block_takes_more_dispatches(gl):
    """More objects than the block holds, or objects of very different sizes: one dispatch
    per blockful or per size class (a row of work groups per object, the widest first), each
    object's record once with its own count."""
    stride = with_object_records(_PROBE, 65536)[1].stride
    _, layout = with_object_records(_PROBE, 2 * stride)
    assert layout.capacity == 2
    runs = []
    program = SimpleNamespace(run=lambda group_x, group_y: runs.append((group_x, group_y)))
    plans = [SimpleNamespace(uniforms={"u_i": k}) for k in range(5)]
    fields = {f.name: f for f in layout.fields}

    def records(compute) -> list[tuple[int, int]]:
        out = []
        for buffer, (_, n) in zip(compute._records, runs, strict=False):
            rows = np.frombuffer(buffer.read(), np.uint8).reshape(-1, layout.stride)[:n]
            for r in rows:
                pair = (fields["u_i"].offset, fields["u_count"].offset)
                out.append(tuple(int(np.frombuffer(r[o:][:4], "i4")[0]) for o in pair))
        return out

    with gl.ctx:
        compute = ComputePass(gl.ctx, None)
        compute._dispatch((program, layout), plans, {"u_f": 1.0}, [640, 600, 700, 64, 20000])
        got = records(compute)
        compute.release()
    # 20000 (313 groups) alone; 700, 640 (11, 10 groups); 600, then 64 (10, 1 groups: 9 idle)
    assert runs == [(313, 1), (11, 2), (10, 2)]
    assert got == [(4, 20000), (2, 700), (0, 640), (1, 600), (3, 64)]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.integers(1, 40)), max_size=40))
def test_regions_never_overlap_and_merge_when_freed(steps):
    """Random allocations and frees: regions stay inside the capacity and disjoint, growth
    keeps them, and freeing everything leaves one free region."""
    regions, live = Regions(64), {}
    for allocate, n in steps:
        if allocate or not live:
            start = regions.allocate(n)
            if start is None:
                regions.grow(2 * regions.capacity + n)
                start = regions.allocate(n)
            assert start is not None
            live[start] = n
        else:
            start = sorted(live)[n % len(live)]
            regions.free(start)
            del live[start]
        spans = sorted(live.items())
        assert all(s + n <= regions.capacity for s, n in spans)
        assert all(a + n <= b for (a, n), (b, _) in zip(spans, spans[1:], strict=False))
    for start in list(live):
        regions.free(start)
    assert regions._free == [(0, regions.capacity)] and regions.used == 0


def test_pools_keep_their_regions_when_they_grow(gl):
    """A texel pool and a buffer pool grown past their capacity: the regions placed before
    keep their starts and contents (in every array of the pool); a pool that need not keep
    them (the work arrays) only keeps the starts."""
    with gl.ctx:
        tables = TexelPool(gl.ctx, {"a": ("f4", 4), "b": ("u4", 2)}, "test tables")
        history = BufferPool(gl.ctx, {"h": 8, "g": 4}, capacity=16)
        first = np.arange(4000 * 4, dtype=np.float32).reshape(-1, 4)
        ints = np.arange(4000 * 2, dtype=np.uint32).reshape(-1, 2)
        a = tables.allocate(len(first))
        tables.write("a", a, first)
        tables.write("b", a, ints)
        b = tables.allocate(9000)  # past 4096 elements: the arrays grow
        assert tables.arrays["a"].n >= 13000 and tables.generation == 1
        np.testing.assert_array_equal(tables.arrays["a"].read()[a : a + len(first)], first)
        np.testing.assert_array_equal(tables.arrays["b"].read()[a : a + len(ints)], ints)
        h = history.allocate(10)
        history.buffers["h"].write(np.arange(20, dtype="f4").tobytes(), offset=8 * h)
        history.allocate(100)  # grows
        raw = np.frombuffer(history.buffers["h"].read(80, offset=8 * h), "f4")
        np.testing.assert_array_equal(raw, np.arange(20, dtype="f4"))
        assert history.buffers["g"].size >= 4 * 110 and b >= a + len(first)
        aligned = BufferPool(gl.ctx, {"x": 4}, capacity=64, align=16, keep=False)
        starts = [aligned.allocate(n) for n in (1, 17, 100, 3)]
        assert all(start % 16 == 0 for start in starts) and aligned.generation == 1
        for pool in (tables, history, aligned):
            pool.release()


def _cars(n: int, mixed: bool = False):
    """``n`` objects each on its own 0.8c orbit phase with spin (one specialisation: a
    batch), sharing a cube's mesh, or (``mixed``) every other one a sphere's."""
    cube, sphere = meshes.cube(1.0), meshes.uv_sphere(0.7, 12, 6)
    cars = []
    for k in range(n):
        orbit = CircularOrbit((0.0, 0.0, -12.0), 4.0, 0.8, phase_deg=40.0 * k)
        obj = SceneObject.builtin("cube", motion=orbit, spin=ConstantSpin((0.0, 1.0, 0.0), 0.3))
        mesh = sphere if mixed and k % 2 else cube
        cars.append(dataclasses.replace(obj, mesh=mesh, name=f"car{k}"))
    return cars


def _scene(objects) -> Scene:
    return Scene(
        camera=Camera.uniform(position=(0.0, 2.0, 0.0), forward=(0.0, -0.1, -1.0), fov_y=60.0),
        objects=list(objects),
        lights=[Light(direction=np.array([-0.3, -1.0, -0.6]))],
    )


@pytest.mark.parametrize("mixed", [False, True], ids=["one mesh", "two meshes"])
def test_a_batch_computes_what_each_object_alone_does(gl, monkeypatch, mixed):
    """Three objects in one dispatch per stage give, bit for bit, the projected vertices and
    tessellation factors each gives dispatched alone (its record and its regions of the
    mesh arrays, work arrays, histories and tables are its own), of one mesh or of two."""
    cars = _cars(3, mixed)
    dispatched = []
    spied = compute_pass.ComputePass._dispatch

    def spy(self, shader, group, frame, count):
        dispatched.append(len(group))
        return spied(self, shader, group, frame, count)

    monkeypatch.setattr(compute_pass.ComputePass, "_dispatch", spy)
    together = gl.project(_scene(cars), time=1.0, size=(160, 90))
    assert dispatched == [3, 3, 3]  # project, edges, factors: one dispatch each
    for k, car in enumerate(cars):
        gl.forget_history()
        alone = gl.project(_scene([car]), time=1.0, size=(160, 90))[0]
        for name in ("clip", "delay", "iterations", "emission_offset", "factors"):
            np.testing.assert_array_equal(together[k][name], alone[name], err_msg=name)
        assert alone["converged"].all()


def test_objects_of_two_specialisations_are_two_batches(gl, monkeypatch):
    """Objects that share a mesh but not a motion kind run in separate dispatches, each
    still equal to the object alone."""
    cars = _cars(2)
    drifting = dataclasses.replace(
        cars[1],
        motion=UniformVelocity(position=(2.0, 0.0, -10.0), velocity=(-0.6, 0.0, 0.0)),
        spin=None,
    )
    dispatched = []
    spied = compute_pass.ComputePass._dispatch
    monkeypatch.setattr(
        compute_pass.ComputePass,
        "_dispatch",
        lambda self, shader, group, frame, count: (
            dispatched.append(len(group)),
            spied(self, shader, group, frame, count),
        ),
    )
    objects = [cars[0], drifting, dataclasses.replace(cars[0], name="again")]
    together = gl.project(_scene(objects), time=1.0, size=(160, 90))
    assert sorted(dispatched) == [1, 1, 1, 2, 2, 2]
    gl.forget_history()
    alone = gl.project(_scene([drifting]), time=1.0, size=(160, 90))[0]
    np.testing.assert_array_equal(together[1]["clip"], alone["clip"])
    np.testing.assert_array_equal(together[0]["factors"], together[2]["factors"])


@pytest.mark.parametrize("tessellation", ["adaptive", "off"])
def test_a_batch_draws_each_object_from_its_own_regions(gl, tessellation):
    """The image of three objects of one batch (two cubes and a sphere) equals, pixel for
    pixel, each drawn alone where it is seen: each draw reads its own mesh region, split,
    commands and projected vertices. The objects are apart on screen."""
    cube, sphere = meshes.cube(1.0), meshes.uv_sphere(0.7, 12, 6)
    objects = [
        dataclasses.replace(
            SceneObject.builtin(
                "cube", motion=UniformVelocity(position=(x, 0.0, -8.0), velocity=(0.5, 0.0, 0.0))
            ),
            mesh=sphere if k == 1 else cube,
            name=f"object{k}",
        )
        for k, x in enumerate((0.0, 4.0, 8.0))  # seen about 4.5 to the left
    ]
    scene = _scene(objects)
    image = gl.render(scene, time=0.0, size=(160, 90), tessellation=tessellation).image
    ids = gl.render(scene, time=0.0, size=(160, 90), tessellation=tessellation, ids=True)
    for k, obj in enumerate(objects):
        alone = gl.render(_scene([obj]), time=0.0, size=(160, 90), tessellation=tessellation)
        mine = ids.object_ids == k
        assert mine.sum() > 50
        np.testing.assert_array_equal(image[mine], alone.image[mine])


def test_a_forgotten_mesh_frees_its_regions(gl):
    """Rendering a new mesh takes regions of the shared mesh and work arrays (and, moving,
    of the histories); forgetting the mesh and the object gives them all back."""
    pools = (
        gl.mesh_arrays.vertices,
        gl.mesh_arrays.triangles,
        gl.mesh_arrays.edges,
        gl.work_arrays.vertices,
        gl.work_arrays.edges,
        gl.work_arrays.triangles,
        gl.work_arrays.commands,
        gl.moving.histories,
    )
    gc.collect()  # what earlier tests left to the collector is released first
    with gl.ctx:
        gl._meshes.collect()
        gl.moving._states.collect()
    before = [p.regions.used for p in pools]
    cars = _cars(2, mixed=True)
    cars = [dataclasses.replace(c, mesh=c.mesh.scaled(1.5)) for c in cars]  # meshes of its own
    gl.project(_scene(cars), time=1.0, size=(80, 45))
    assert all(p.regions.used > b for p, b in zip(pools, before, strict=True))
    for car in cars:
        gl.forget_mesh(car.mesh)
    gl.forget_history()
    assert [p.regions.used for p in pools] == before
