"""Tests for terrell.scene.meshes: built-in shapes, their invariants, and mesh-file loading."""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest
import trimesh

from terrell.scene.meshes import (
    BUILTIN_SHAPES,
    SUPPORTED_EXTENSIONS,
    Mesh,
    MeshError,
    builtin_mesh,
    cube,
    grid,
    load_mesh,
    train,
    uv_sphere,
)

TRAIN_TRIANGLES = 477_640  # the paper's 10-car train; ours hits the number exactly


# --------------------------------------------------------------------------------------------
# Helpers: geometric invariants
# --------------------------------------------------------------------------------------------


def _corners(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = mesh.positions.astype(np.float64)
    t = mesh.triangles.astype(np.int64)
    return p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]


def _face_normals(mesh: Mesh) -> np.ndarray:
    a, b, c = _corners(mesh)
    return np.cross(b - a, c - a)


def _signed_volume(mesh: Mesh) -> float:
    a, b, c = _corners(mesh)
    centre = mesh.positions.astype(np.float64).mean(axis=0)
    a, b, c = a - centre, b - centre, c - centre
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def _welded_edges(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, int]:
    """Directed edges (3m, 2) over position-welded vertices, the welded triangles, vertex count."""
    _, weld = np.unique(mesh.positions + np.float32(0.0), axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    tris = weld[mesh.triangles.astype(np.int64)]
    return tris[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), tris, int(weld.max()) + 1


def _assert_closed_and_oriented(mesh: Mesh) -> None:
    """Every welded edge is used equally often in both directions (closed, consistent)."""
    edges, _, n = _welded_edges(mesh)
    fwd = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    bwd = np.unique(edges[:, 1] * n + edges[:, 0], return_counts=True)
    assert np.array_equal(fwd[0], bwd[0]) and np.array_equal(fwd[1], bwd[1])


def _component_volumes(mesh: Mesh) -> np.ndarray:
    """Signed volume of every connected (position-welded) component."""
    edges, tris, n = _welded_edges(mesh)
    label = np.arange(n)
    while True:  # min-label propagation with pointer jumping
        low = np.minimum(label[edges[:, 0]], label[edges[:, 1]])
        new = label.copy()
        np.minimum.at(new, edges[:, 0], low)
        np.minimum.at(new, edges[:, 1], low)
        new = new[new]
        if np.array_equal(new, label):
            break
        label = new
    _, comp = np.unique(label[tris[:, 0]], return_inverse=True)
    a, b, c = _corners(mesh)
    tet = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0  # origin-based: exact for closed parts
    return np.bincount(comp.reshape(-1), weights=tet)


def _assert_sound(mesh: Mesh) -> None:
    """dtypes, read-only arrays, unit normals, no degenerate triangles, normals agree with
    the winding."""
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape == (mesh.n_vertices, 3)
    assert mesh.normals.dtype == np.float32 and mesh.normals.shape == (mesh.n_vertices, 3)
    assert mesh.triangles.dtype == np.uint32 and mesh.triangles.shape == (mesh.n_triangles, 3)
    for array in (mesh.positions, mesh.normals, mesh.triangles):
        assert not array.flags.writeable
    assert np.all(np.isfinite(mesh.positions))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)
    face = _face_normals(mesh)
    area = np.linalg.norm(face, axis=1) / 2.0
    assert area.min() > 1e-6, "degenerate triangle"
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    for k in range(3):
        vertex = mesh.normals[mesh.triangles[:, k]].astype(np.float64)
        assert np.einsum("ij,ij->i", face, vertex).min() > 0.5


# --------------------------------------------------------------------------------------------
# Cube
# --------------------------------------------------------------------------------------------


def test_cube_counts_volume_and_normals():
    m = cube(2.0)
    assert (m.n_vertices, m.n_triangles) == (24, 12)
    assert m.name == "cube"
    _assert_sound(m)
    _assert_closed_and_oriented(m)
    assert _signed_volume(m) == pytest.approx(8.0, rel=1e-6)
    np.testing.assert_allclose(m.bounds, [[-1, -1, -1], [1, 1, 1]])
    # Flat normals: every normal is an axis direction, and points away from the centre.
    assert np.all(np.sort(np.abs(m.normals), axis=1) == [0.0, 0.0, 1.0])
    assert np.all(np.einsum("ij,ij->i", m.normals, m.positions) > 0)


# --------------------------------------------------------------------------------------------
# Sphere
# --------------------------------------------------------------------------------------------


def _uv_sphere_volume(radius: float, slices: int, stacks: int) -> float:
    """Exact volume of the inscribed latitude-longitude polyhedron.

    A quad between latitudes i, i+1 spans two tetrahedra with the centre of volume
    r^3 sin(2 pi / S) sin(pi / T) (sin(theta_i) + sin(theta_i+1)) / 6; summing over the bands
    gives S r^3 sin(2 pi / S) (1 + cos(pi / T)) / 3.
    """
    band = math.sin(2 * math.pi / slices) * (1 + math.cos(math.pi / stacks))
    return slices * radius**3 * band / 3


def test_sphere_counts_volume_and_smooth_normals():
    m = uv_sphere(1.5)
    assert m.n_triangles == 1_520 == 40 + 40 + 2 * 40 * 18
    assert m.n_vertices == 2 + 40 * 19
    _assert_sound(m)
    _assert_closed_and_oriented(m)
    volume = _signed_volume(m)
    assert volume == pytest.approx(_uv_sphere_volume(1.5, 40, 20), rel=1e-6)
    assert volume == pytest.approx(4.0 / 3.0 * math.pi * 1.5**3, rel=0.015)
    np.testing.assert_allclose(np.linalg.norm(m.positions, axis=1), 1.5, rtol=1e-6)
    np.testing.assert_allclose(m.normals, m.positions / 1.5, atol=1e-6)
    assert m.positions[:, 1].max() == pytest.approx(1.5)  # poles on the y axis


@pytest.mark.parametrize(("slices", "stacks"), [(3, 2), (8, 5), (64, 32)])
def test_sphere_resolutions(slices, stacks):
    m = uv_sphere(1.0, slices, stacks)
    assert m.n_triangles == 2 * slices * (stacks - 1)
    _assert_sound(m) if slices > 3 else None
    assert _signed_volume(m) == pytest.approx(_uv_sphere_volume(1.0, slices, stacks), rel=1e-6)


@pytest.mark.parametrize("bad", [{"radius": 0.0}, {"slices": 2}, {"stacks": 1}, {"radius": -1}])
def test_sphere_rejects_bad_arguments(bad):
    with pytest.raises(ValueError):
        uv_sphere(**bad)


# --------------------------------------------------------------------------------------------
# Grid
# --------------------------------------------------------------------------------------------


def test_grid_is_flat_lattice_of_short_segments():
    m = grid()
    assert m.n_triangles == 40_000
    assert m.n_vertices == 200 * 2 * 101
    _assert_sound(m)
    assert np.all(m.positions[:, 1] == 0.0)
    assert np.all(m.normals == [0.0, 1.0, 0.0])
    assert np.all(_face_normals(m)[:, 1] > 0)  # counter-clockwise seen from +y
    np.testing.assert_allclose(m.bounds, [[-50, 0, -50], [50, 0, 50]])
    # Long lines are cut into short pieces: every edge is at most 1 long.
    a, b, c = _corners(m)
    longest = max(np.linalg.norm(b - a, axis=1).max(), np.linalg.norm(c - b, axis=1).max())
    assert longest < 1.01
    # Total area: 200 strips of 100 x 0.1.
    assert np.linalg.norm(_face_normals(m), axis=1).sum() / 2 == pytest.approx(2000.0, rel=1e-5)


def test_grid_scale():
    np.testing.assert_allclose(grid(0.5).bounds, [[-25, 0, -25], [25, 0, 25]])


# --------------------------------------------------------------------------------------------
# Train
# --------------------------------------------------------------------------------------------


def test_train_triangle_count_and_dimensions():
    m = train()
    assert m.n_triangles == TRAIN_TRIANGLES
    assert m.name == "train"
    lo, hi = m.bounds
    assert lo[1] == pytest.approx(0.0, abs=1e-6)  # wheels touch y = 0
    assert hi[1] == pytest.approx(4.0, abs=1e-6)
    assert hi[2] - lo[2] == pytest.approx(3.0, abs=1e-5)
    assert lo[0] + hi[0] == pytest.approx(0.0, abs=1e-4)  # centred in x
    assert lo[2] + hi[2] == pytest.approx(0.0, abs=1e-6)
    assert 195.0 < hi[0] - lo[0] < 205.0  # 10 cars of about 20


def test_train_is_sound_and_closed():
    m = train()
    _assert_sound(m)
    _assert_closed_and_oriented(m)
    assert _signed_volume(m) > 0


def test_train_parts_are_closed_with_outward_winding():
    m = train(cars=2)
    volumes = _component_volumes(m)
    assert len(volumes) > 100  # bodies, wheels, springs, frames, windows...
    assert volumes.min() > 0.0


def test_train_car_count_and_determinism():
    one, two = train(cars=1), train(cars=2)
    per_car = two.n_triangles - one.n_triangles
    assert TRAIN_TRIANGLES == one.n_triangles + 9 * per_car
    assert two.bounds[1, 0] - two.bounds[0, 0] == pytest.approx(
        one.bounds[1, 0] - one.bounds[0, 0] + 20.0, abs=1e-4
    )
    # Two independent builds (bypassing the cache) give identical arrays.
    from terrell.scene import meshes

    again = meshes._train.__wrapped__(1.0, 2)
    for name in ("positions", "normals", "triangles"):
        assert np.array_equal(getattr(again, name), getattr(two, name))


def test_train_builds_fast():
    from terrell.scene import meshes

    start = time.perf_counter()
    meshes._train.__wrapped__(1.0, 10)
    assert time.perf_counter() - start < 2.0


def test_builtins_are_cached_and_read_only():
    assert train() is train()
    assert cube(1.0) is cube(1.0)
    with pytest.raises(ValueError):
        train().positions[0, 0] = 1.0


@pytest.mark.parametrize("bad", [{"cars": 0}, {"cars": 1.5}, {"scale": 0.0}, {"scale": np.nan}])
def test_train_rejects_bad_arguments(bad):
    with pytest.raises(ValueError):
        train(**bad)


# --------------------------------------------------------------------------------------------
# Scaling and builtin_mesh
# --------------------------------------------------------------------------------------------


def test_scaled():
    m = uv_sphere(1.0).scaled(3.0)
    np.testing.assert_allclose(np.linalg.norm(m.positions, axis=1), 3.0, rtol=1e-6)
    assert np.array_equal(m.normals, uv_sphere(1.0).normals)
    assert np.array_equal(m.triangles, uv_sphere(1.0).triangles)
    assert _signed_volume(m) == pytest.approx(27 * _signed_volume(uv_sphere(1.0)), rel=1e-5)
    t = train(2.0, cars=1)
    np.testing.assert_allclose(t.bounds, 2.0 * train(cars=1).bounds, rtol=1e-6, atol=1e-5)
    with pytest.raises(ValueError):
        m.scaled(0.0)
    with pytest.raises(ValueError):
        m.scaled(-1.0)


def test_builtin_mesh():
    assert BUILTIN_SHAPES == ("cube", "sphere", "grid", "train")
    assert builtin_mesh("cube", 2.0).bounds[1, 0] == pytest.approx(1.0)  # edge length
    assert builtin_mesh("sphere", 2.0).bounds[1, 1] == pytest.approx(2.0)  # radius
    assert builtin_mesh("grid", 0.1).bounds[1, 0] == pytest.approx(5.0)  # scale
    assert builtin_mesh("train", 1.0).n_triangles == TRAIN_TRIANGLES
    with pytest.raises(ValueError) as err:
        builtin_mesh("x", 1.0)
    assert str(err.value) == "unknown shape 'x' (expected one of: cube, sphere, grid, train)"
    with pytest.raises(ValueError):
        builtin_mesh("cube", 0.0)


def test_mesh_constructor_validates():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
    m = Mesh(pos, [[0, 0, 2]] * 3, np.array([[0, 1, 2]]), "t")
    np.testing.assert_allclose(m.normals, [[0, 0, 1]] * 3)  # normalised
    assert m.triangles.dtype == np.uint32 and "n_triangles=1" in repr(m)
    with pytest.raises(MeshError, match="out of range"):
        Mesh(pos, pos + 1, [[0, 1, 3]])
    with pytest.raises(MeshError, match="no triangles"):
        Mesh(pos, pos + 1, np.zeros((0, 3), int))
    with pytest.raises(MeshError, match="non-finite"):
        Mesh(pos * np.nan, pos + 1, [[0, 1, 2]])
    with pytest.raises(MeshError, match="zero-length"):
        Mesh(pos, pos * 0, [[0, 1, 2]])
    assert isinstance(MeshError("x"), ValueError)


# --------------------------------------------------------------------------------------------
# load_mesh
# --------------------------------------------------------------------------------------------


def _trimesh_of(mesh: Mesh) -> trimesh.Trimesh:
    return trimesh.Trimesh(
        mesh.positions, mesh.triangles, vertex_normals=mesh.normals, process=False
    )


@pytest.mark.parametrize("ext", ["obj", "ply", "off", "stl", "glb"])
def test_load_mesh_round_trip(tmp_path, ext):
    source = uv_sphere(2.0, 16, 8)
    path = tmp_path / f"ball.{ext}"
    _trimesh_of(source).export(path)
    m = load_mesh(path)
    assert m.name == "ball"
    assert m.n_triangles == source.n_triangles
    assert m.positions.dtype == np.float32 and m.triangles.dtype == np.uint32
    np.testing.assert_allclose(m.bounds, source.bounds, atol=1e-5)
    _assert_closed_and_oriented(m)
    assert _signed_volume(m) == pytest.approx(_signed_volume(source), rel=1e-5)
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", m.normals, m.positions) > 0)  # outward
    if ext in ("obj", "ply", "glb"):  # formats that store vertex normals: read, not computed
        assert m.n_vertices == source.n_vertices
        np.testing.assert_allclose(m.normals, m.positions / 2.0, atol=1e-5)


def test_load_gltf_with_buffers(tmp_path):
    files = _trimesh_of(cube(1.0)).export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    m = load_mesh(tmp_path / "model.gltf")
    assert m.n_triangles == 12
    assert _signed_volume(m) == pytest.approx(1.0, rel=1e-6)


def test_load_scene_applies_transforms(tmp_path):
    scene = trimesh.Scene()
    box = _trimesh_of(cube(1.0))
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix([5, 0, 0]))
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix([0, 0, -5]))
    path = tmp_path / "two.glb"
    scene.export(path)
    m = load_mesh(path)
    assert m.n_triangles == 24
    np.testing.assert_allclose(m.bounds, [[-0.5, -0.5, -5.5], [5.5, 0.5, 0.5]], atol=1e-6)


def test_load_scene_rotates_normals_and_keeps_mirrored_parts_outward(tmp_path):
    rotate = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])
    rotate[:3, 3] = (0.0, 3.0, 0.0)
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    mirror[:3, 3] = (10.0, 0.0, 0.0)
    scene = trimesh.Scene()
    scene.add_geometry(_trimesh_of(uv_sphere(1.0, 12, 6)), node_name="ball", transform=rotate)
    scene.add_geometry(_trimesh_of(cube(1.0)), node_name="box", transform=mirror)
    path = tmp_path / "mixed.glb"
    scene.export(path)
    m = load_mesh(path)
    volumes = _component_volumes(m)
    assert len(volumes) == 2 and volumes.min() > 0  # mirroring did not turn the cube inside out
    ball = np.abs(m.positions[:, 0]) < 5
    np.testing.assert_allclose(
        m.normals[ball], m.positions[ball] - np.float32([0, 3, 0]), atol=1e-5
    )
    box = ~ball
    assert np.all(np.einsum("ij,ij->i", m.normals[box], m.positions[box] - [10, 0, 0]) > 0)


def test_load_computes_missing_normals_quietly(tmp_path, capsys):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    m = load_mesh(path)
    assert m.n_triangles == 2
    np.testing.assert_allclose(m.normals, [[0, 0, 1]] * 4, atol=1e-6)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


def test_load_gltf_never_fetches_remote_buffers(tmp_path):
    files = _trimesh_of(cube(1.0)).export(file_type="gltf")
    text = files["model.gltf"].decode()
    for name in files:
        if name != "model.gltf":
            text = text.replace(name, "http://example.invalid/" + name)
    (tmp_path / "remote.gltf").write_text(text)
    with pytest.raises(MeshError, match="^cannot read mesh: not a valid glTF file$"):
        load_mesh(tmp_path / "remote.gltf")


def test_load_is_quiet(tmp_path, capsys):
    path = tmp_path / "bad.ply"
    path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\nend_header\n")
    with pytest.raises(MeshError):
        load_mesh(path)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("missing.obj", None, "cannot read mesh: file not found"),
        ("empty.obj", b"", "mesh has no triangles (the file is empty)"),
        ("empty.glb", b"", "mesh has no triangles (the file is empty)"),
        ("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "mesh has no triangles"),
        ("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "mesh has no triangles"),
        ("noise.ply", bytes(range(256)) * 4, "cannot read mesh: not a valid PLY file"),
        ("noise.glb", bytes(range(256)) * 4, "cannot read mesh: not a valid GLB file"),
        ("noise.gltf", b"{ this is not json", "cannot read mesh: not a valid glTF file"),
        ("noise.off", b"OFF\n3 1 0\n0 0\n", "cannot read mesh: not a valid OFF file"),
        ("nan.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "mesh has non-finite vertex"),
        ("cloud.xyz", b"1 2 3\n", "unsupported mesh format '.xyz'"),
        ("noextension", b"1 2 3\n", "unsupported mesh format ''"),
    ],
)
def test_load_mesh_errors(tmp_path, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(MeshError) as err:
        load_mesh(path)
    text = str(err.value)
    assert text.startswith(message)
    assert "\n" not in text and "Traceback" not in text and len(text) < 120
    assert err.value.path == str(path)


def test_load_mesh_directory(tmp_path):
    (tmp_path / "dir.obj").mkdir()
    with pytest.raises(MeshError, match="^cannot read mesh: is a directory$"):
        load_mesh(tmp_path / "dir.obj")


def test_supported_extensions_listed_in_message(tmp_path):
    path = tmp_path / "a.fbx"
    path.write_text("x")
    with pytest.raises(MeshError) as err:
        load_mesh(path)
    for ext in SUPPORTED_EXTENSIONS:
        assert ext in str(err.value)


def test_module_imports_no_gl_and_no_trimesh():
    code = (
        "import sys, terrell.scene.meshes as m; m.train(cars=1); "
        "bad = [k for k in sys.modules if k.split('.')[0] in "
        "('moderngl', 'glcontext', 'OpenGL', 'trimesh')]; print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
