"""Tests of the scene model, the TOML scene loader and validate_scene (fast, no GPU)."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from terrell.errors import SceneError
from terrell.physics.worldlines import (
    CallableMotion,
    KeyframedMotion,
    KeyframedOrientation,
    Orientation,
    UniformMotion,
)
from terrell.scene import (
    Camera,
    ImageSettings,
    Light,
    Material,
    Scene,
    SceneObject,
    euler_rotation,
    load_scene,
    loads_scene,
    scene_from_dict,
    validate_scene,
)

DATA = Path(__file__).parent / "data" / "scenes"

MINIMAL = """
[camera]

[[objects]]
shape = "cube"
"""

TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def _error(text: str, path: str = "scene.toml", **kwargs: object) -> SceneError:
    with pytest.raises(SceneError) as info:
        loads_scene(text, path=path, **kwargs)
    return info.value


def _assert_line(
    err: SceneError, field: str | None, fragment: str, file: str | None = "scene.toml"
) -> None:
    msg = str(err)
    assert "\n" not in msg
    prefix = ": ".join(p for p in (file, field) if p) + ": "
    assert msg.startswith(prefix), msg
    assert fragment in msg, msg
    assert err.field == field
    assert err.file == file


# --------------------------------------------------------------------------------------------
# Valid scenes
# --------------------------------------------------------------------------------------------


def test_full_scene_round_trips_into_the_model():
    scene = load_scene(DATA / "full.toml")
    assert scene.path == DATA / "full.toml"

    im = scene.image
    assert (im.width, im.height) == (320, 200)
    assert im.background == (0.01, 0.02, 0.03)
    assert im.tessellation == "outline"
    assert im.samples == 8
    assert im.exposure == -1.5
    assert im.wireframe is True
    assert im.wireframe_color == (1.0, 0.5, 0.0)
    assert im.max_tessellation == 16

    cam = scene.camera
    assert cam.time == 2.5
    assert cam.fov_y == 45.0 and isinstance(cam.fov_y, float)
    assert cam.near == 0.5
    assert isinstance(cam.worldline, UniformMotion)
    np.testing.assert_allclose(cam.position_at(0.0), [1.0, 2.0, 3.0])
    np.testing.assert_allclose(cam.position_at(), [1.0, 2.0, 3.0 - 0.9 * 2.5])
    np.testing.assert_allclose(cam.velocity_at(), [0.0, 0.0, -0.9])
    np.testing.assert_allclose(cam.forward_at(), [0.0, 0.0, -1.0])
    np.testing.assert_allclose(cam.up_at(), [0.0, 1.0, 0.0])

    assert len(scene.lights) == 2
    np.testing.assert_allclose(scene.lights[0].direction, [0.0, -1.0, 0.0])
    assert scene.lights[0].direction.dtype == np.float64
    assert scene.lights[0].temperature == 5800.0
    assert scene.lights[0].intensity == 2.0
    assert scene.lights[1].intensity == 0.0

    ball, cube = scene.objects
    assert ball.name == "ball" and ball.shape == "sphere" and ball.mesh_path is None
    assert ball.size == 2.0
    assert ball.position.dtype == np.float64
    np.testing.assert_allclose(ball.position, [10.0, 0.0, -5.0])
    np.testing.assert_allclose(ball.rotation, euler_rotation([0.0, 90.0, 0.0]), atol=1e-15)
    # a temperature makes the object a blackbody colour, whatever colours its mesh has
    assert ball.material == Material(4000.0, 0.0, 0.5, 1.0, 8.0, 0.25, mesh_colors=False)
    assert ball.mesh.n_triangles > 0
    m = ball.model_matrix()
    assert m.shape == (4, 4)
    np.testing.assert_allclose(m[:3, 3], ball.position)

    assert cube.name == "cube_1" and cube.shape == "cube" and cube.size == 1.0
    assert cube.material == Material()
    np.testing.assert_allclose(cube.rotation, np.eye(3))


def test_minimal_scene_gets_the_documented_defaults():
    scene = loads_scene(MINIMAL)
    assert scene.path is None
    assert scene.image == ImageSettings()
    assert scene.image.width == 640 and scene.image.height == 480
    assert scene.image.tessellation == "adaptive" and scene.image.samples == 4
    assert scene.image.max_tessellation is None
    cam = scene.camera
    assert cam.time == 0.0 and cam.fov_y == 60.0 and cam.near == 0.01
    np.testing.assert_allclose(cam.position_at(5.0), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(cam.forward_at(), [0.0, 0.0, -1.0])
    assert scene.lights == []
    assert scene.objects[0].name == "cube_0"


def test_sphere_size_scales_the_mesh():
    one = loads_scene(MINIMAL.replace("cube", "sphere")).objects[0].mesh
    two = loads_scene(MINIMAL.replace("cube", "sphere") + "size = 2\n").objects[0].mesh
    np.testing.assert_allclose(two.positions, 2 * one.positions, rtol=1e-6)


def test_euler_rotation_convention():
    # 90 degrees about y takes +x to -z.
    np.testing.assert_allclose(euler_rotation([0, 90, 0]) @ [1, 0, 0], [0, 0, -1], atol=1e-15)
    # Extrinsic x then y then z: R = Rz @ Ry @ Rx.
    r = euler_rotation([90, 90, 0])
    np.testing.assert_allclose(
        r, euler_rotation([0, 90, 0]) @ euler_rotation([90, 0, 0]), atol=1e-15
    )
    np.testing.assert_allclose(r @ [0, 1, 0], [1, 0, 0], atol=1e-15)  # y -> z -> x


def test_integers_are_accepted_where_floats_are():
    scene = loads_scene(
        """
[camera]
velocity = [0, 0, 0]
fov_y = 90
[[lights]]
temperature = 6000
[[objects]]
shape = "grid"
size = 3
"""
    )
    assert scene.camera.fov_y == 90.0
    assert scene.objects[0].size == 3.0


def test_nan_in_a_vector_is_refused():
    err = _error(MINIMAL + "position = [0.0, nan, 0.0]\n")
    _assert_line(err, "objects[0].position", "must be finite, got [0.0, nan, 0.0]")


# --------------------------------------------------------------------------------------------
# Every error kind: one line, the field, the reason
# --------------------------------------------------------------------------------------------

CAM = "[camera]\n"
OBJ = '[[objects]]\nshape = "cube"\n'

ERROR_CASES = [
    # missing required parts
    (OBJ, "camera", "missing required table"),
    (CAM, "objects", "at least one object is required"),
    ("objects = []\n" + CAM, "objects", "at least one object is required"),
    (CAM + "[[objects]]\nsize = 1\n", "objects[0]", "missing shape or mesh (give exactly one)"),
    (
        CAM + '[[objects]]\nshape = "cube"\nmesh = "a.obj"\n',
        "objects[0]",
        "give exactly one of shape and mesh, not both",
    ),
    # unknown fields at every level
    (
        "[image]\ncolour = 1\n" + CAM + OBJ,
        "image.colour",
        "unknown field (expected one of: width, height, background,",
    ),
    (CAM + OBJ + "[extra]\n", "extra", "unknown field (expected one of: image, camera, lights"),
    (CAM + "speed = 0.5\n" + OBJ, "camera.speed", "unknown field"),
    (CAM + OBJ + "[[lights]]\ncolor = 1\n", "lights[0].color", "unknown field"),
    # (objects[0].velocity is a field now: uniform motion, tests/test_scene_motion.py)
    (CAM + OBJ + "speed = 0.5\n", "objects[0].speed", "unknown field"),
    (CAM + OBJ + "[objects.material]\nroughness = 1\n", "objects[0].material.roughness", ""),
    (
        CAM + "keyframes = [{time = 0, position = [0, 0, 0], speed = 1}, {time = 1, position = "
        "[0, 0, 0]}]\n" + OBJ,
        "camera.keyframes[0].speed",
        "unknown field (expected one of: time, position, velocity, forward, up)",
    ),
    (CAM + OBJ + '"odd key" = 1\n', 'objects[0]."odd key"', "unknown field"),
    # wrong types
    ("image = 3\n" + CAM + OBJ, "image", "must be a table, got 3"),
    ("camera = [1, 2]\n" + OBJ, "camera", "must be a table, got an array of 2 elements"),
    (CAM + OBJ + "[lights]\n", "lights", "must be an array of tables ([[lights]] sections)"),
    (CAM + "[objects]\n", "objects", "must be an array of tables"),
    ("objects = [1]\n" + CAM, "objects[0]", "must be a table, got 1"),
    ("[image]\nwidth = true\n" + CAM + OBJ, "image.width", "got boolean true"),
    ("[image]\nwidth = 640.0\n" + CAM + OBJ, "image.width", "must be an integer from 1 to 16384"),
    ('[image]\nheight = "480"\n' + CAM + OBJ, "image.height", "got string '480'"),
    ("[image]\nexposure = false\n" + CAM + OBJ, "image.exposure", "must be a number, got boolean"),
    (
        "[image]\nwireframe = 1\n" + CAM + OBJ,
        "image.wireframe",
        "must be a boolean (true or false)",
    ),
    (CAM + "fov_y = true\n" + OBJ, "camera.fov_y", "must be a number, got boolean true"),
    (CAM + "position = [0, 0]\n" + OBJ, "camera.position", "must be an array of 3 numbers"),
    (CAM + "position = [0, 0, 0, 0]\n" + OBJ, "camera.position", "got an array of 4 elements"),
    (CAM + "position = 5\n" + OBJ, "camera.position", "must be an array of 3 numbers, got 5"),
    (CAM + "up = [0, true, 0]\n" + OBJ, "camera.up", "element 1 is boolean true"),
    (CAM + 'position = [0, "1", 0]\n' + OBJ, "camera.position", "element 1 is string '1'"),
    (CAM + "time = 2024-01-01\n" + OBJ, "camera.time", "must be a number, got a date"),
    (CAM + "[[objects]]\nshape = 3\n", "objects[0].shape", "must be a string"),
    (CAM + "[[objects]]\nmesh = 3\n", "objects[0].mesh", "must be a string (a mesh file path)"),
    (CAM + "[[objects]]\nmesh = ''\n", "objects[0].mesh", "must not be empty"),
    (CAM + OBJ + "name = 7\n", "objects[0].name", "must be a string, got 7"),
    (CAM + OBJ + "name = ''\n", "objects[0].name", "must not be empty"),
    (CAM + OBJ + "material = 1\n", "objects[0].material", "must be a table, got 1"),
    # ranges and enums
    (
        "[image]\nwidth = 0\n" + CAM + OBJ,
        "image.width",
        "must be an integer from 1 to 16384, got 0",
    ),
    ("[image]\nheight = 16385\n" + CAM + OBJ, "image.height", "from 1 to 16384, got 16385"),
    ("[image]\nsamples = 3\n" + CAM + OBJ, "image.samples", "must be one of 1, 2, 4, 8, got 3"),
    (
        '[image]\ntessellation = "full"\n' + CAM + OBJ,
        "image.tessellation",
        "unknown value 'full' (expected one of: adaptive, outline, off)",
    ),
    ("[image]\nmax_tessellation = 0\n" + CAM + OBJ, "image.max_tessellation", "integer >= 1"),
    ("[image]\nbackground = [0, -1, 0]\n" + CAM + OBJ, "image.background", "must be >= 0"),
    ("[image]\nwireframe_color = [0, 0, -0.1]\n" + CAM + OBJ, "image.wireframe_color", ">= 0"),
    (CAM + "fov_y = 180\n" + OBJ, "camera.fov_y", "must be > 0 and < 180, got 180"),
    (CAM + "fov_y = 0\n" + OBJ, "camera.fov_y", "must be > 0 and < 180"),
    (CAM + "near = 0\n" + OBJ, "camera.near", "must be > 0, got 0"),
    (CAM + OBJ + "size = 0\n", "objects[0].size", "must be >= 1e-30, got 0"),
    (CAM + OBJ + "size = -2.0\n", "objects[0].size", "must be >= 1e-30, got -2.0"),
    (
        CAM + '[[objects]]\nshape = "cone"\n',
        "objects[0].shape",
        "unknown shape 'cone' (expected one of: cube, sphere, grid, train)",
    ),
    (CAM + OBJ + "[[lights]]\ntemperature = 0\n", "lights[0].temperature", "must be >= 0.001"),
    (
        CAM + OBJ + "[[lights]]\ntemperature = 2e6\n",
        "lights[0].temperature",
        "must be >= 0.001 and <= 1000000 (K), got 2000000.0",
    ),
    (CAM + OBJ + "[[lights]]\nintensity = -1\n", "lights[0].intensity", "must be >= 0, got -1"),
    (CAM + OBJ + "[objects.material]\ndiffuse = -0.5\n", "objects[0].material.diffuse", ">= 0"),
    (CAM + OBJ + "[objects.material]\nambient = -1\n", "objects[0].material.ambient", ">= 0"),
    (CAM + OBJ + "[objects.material]\nspecular = -1\n", "objects[0].material.specular", ">= 0"),
    (CAM + OBJ + "[objects.material]\nshininess = -1\n", "objects[0].material.shininess", ""),
    (CAM + OBJ + "[objects.material]\nemission = -1\n", "objects[0].material.emission", ""),
    (CAM + OBJ + "[objects.material]\ntemperature = 0\n", "objects[0].material.temperature", ""),
    # speed, directions
    (
        CAM + "velocity = [0, 0, -1.2]\n" + OBJ,
        "camera.velocity",
        "speed |v| = 1.2 must be < 1 (units of c)",
    ),
    (CAM + "velocity = [0.6, 0.8, 0]\n" + OBJ, "camera.velocity", "speed |v| = 1 must be < 1"),
    (CAM + "forward = [0, 0, 0]\n" + OBJ, "camera.forward", "must not be the zero vector"),
    (CAM + "up = [0.0, 0.0, 0.0]\n" + OBJ, "camera.up", "must not be the zero vector"),
    (CAM + "forward = [0, 2, 0]\n" + OBJ, "camera.up", "must not be parallel to forward"),
    (CAM + "up = [0, 0, 1]\n" + OBJ, "camera.up", "must not be parallel to forward"),
    (CAM + OBJ + "[[lights]]\ndirection = [0, 0, 0]\n", "lights[0].direction", "the zero vector"),
    # NaN and infinity anywhere
    (CAM + OBJ + "[[lights]]\ntemperature = nan\n", "lights[0].temperature", "finite, got nan"),
    (CAM + "time = inf\n" + OBJ, "camera.time", "must be finite, got inf"),
    (CAM + "velocity = [0, 0, -inf]\n" + OBJ, "camera.velocity", "must be finite"),
    ("[image]\nexposure = nan\n" + CAM + OBJ, "image.exposure", "must be finite, got nan"),
    ("[image]\nbackground = [inf, 0, 0]\n" + CAM + OBJ, "image.background", "must be finite"),
    (CAM + OBJ + "rotation = [0, nan, 0]\n", "objects[0].rotation", "must be finite"),
    (CAM + OBJ + "[objects.material]\nemission = inf\n", "objects[0].material.emission", "inf"),
    (CAM + OBJ + "size = 1e999\n", "objects[0].size", "must be finite, got inf"),
    (CAM + "time = 1" + "0" * 400 + "\n" + OBJ, "camera.time", "must be finite, got inf"),
    (CAM + OBJ + "position = [1e400, 0, 0]\n", "objects[0].position", "must be finite"),
    (CAM + OBJ + "size = 1e300\n", "objects[0].size", "cannot build the mesh at size 1e+300"),
]


@pytest.mark.parametrize(("text", "field", "fragment"), ERROR_CASES)
def test_error_kinds_give_one_line_with_field_and_reason(text: str, field: str, fragment: str):
    _assert_line(_error(text), field, fragment)


KF = "{{ time = {t}, position = [{x}, 0, 0]{extra} }}"


def _kf_scene(*frames: str, camera_extra: str = "") -> str:
    return f"[camera]\n{camera_extra}keyframes = [{', '.join(frames)}]\n" + OBJ


KEYFRAME_ERRORS = [
    (_kf_scene(KF.format(t=0, x=0, extra="")), "camera.keyframes", "at least 2 keyframes"),
    (
        _kf_scene(KF.format(t=0, x=0, extra=""), KF.format(t=0, x=0.5, extra="")),
        "camera.keyframes[1].time",
        "keyframe times must be strictly increasing, got 0 after 0",
    ),
    (
        _kf_scene(KF.format(t=1, x=0, extra=""), KF.format(t=0.5, x=0.5, extra="")),
        "camera.keyframes[1].time",
        "strictly increasing, got 0.5 after 1",
    ),
    (
        # 2 length units in 1 time unit: superluminal between keyframes.
        _kf_scene(KF.format(t=0, x=0, extra=""), KF.format(t=1, x=2, extra="")),
        "camera.keyframes",
        "speed reaches 2 between t = 0 and t = 1; it must stay < 1 (units of c)",
    ),
    (
        # Subluminal at the keyframes but the Hermite cubic overshoots in between.
        _kf_scene(
            KF.format(t=0, x=0, extra=", velocity = [0.9, 0, 0]"),
            KF.format(t=1, x=1, extra=", velocity = [0.9, 0, 0]"),
        ),
        "camera.keyframes",
        "speed reaches 1.05 between t = 0 and t = 1",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", velocity = [1.5, 0, 0]"),
            KF.format(t=1, x=0.5, extra=", velocity = [0.5, 0, 0]"),
        ),
        "camera.keyframes[0].velocity",
        "speed |v| = 1.5 must be < 1",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", velocity = [0.5, 0, 0]"), KF.format(t=1, x=0.5, extra="")
        ),
        "camera.keyframes[1].velocity",
        "missing (give velocity in every keyframe or in none)",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", forward = [0, 0, -1], up = [0, 1, 0]"),
            KF.format(t=1, x=0.5, extra=""),
        ),
        "camera.keyframes[1].forward",
        "missing (give forward and up in every keyframe or in none)",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", forward = [0, 0, -1]"), KF.format(t=1, x=0.5, extra="")
        ),
        "camera.keyframes[0].up",
        "missing (forward and up must be given together)",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", forward = [0, 0, 0], up = [0, 1, 0]"),
            KF.format(t=1, x=0.5, extra=", forward = [0, 0, -1], up = [0, 1, 0]"),
        ),
        "camera.keyframes[0].forward",
        "must not be the zero vector",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", forward = [0, 0, -1], up = [0, 1, 0]"),
            KF.format(t=1, x=0.5, extra=", forward = [0, 1, 0], up = [0, -3, 0]"),
        ),
        "camera.keyframes[1].up",
        "must not be parallel to forward",
    ),
    (
        _kf_scene(KF.format(t=0, x=0, extra=""), "{ position = [0, 0, 0] }"),
        "camera.keyframes[1].time",
        "missing required field",
    ),
    (
        _kf_scene(KF.format(t=0, x=0, extra=""), "{ time = 1 }"),
        "camera.keyframes[1].position",
        "missing required field",
    ),
    (
        _kf_scene(KF.format(t=0, x=0, extra=""), KF.format(t="nan", x=0, extra="")),
        "camera.keyframes[1].time",
        "must be finite, got nan",
    ),
    (
        _kf_scene(KF.format(t=0, x=0, extra=""), "3"),
        "camera.keyframes[1]",
        "must be a table, got 3",
    ),
    (
        "[camera]\nkeyframes = 1\n" + OBJ,
        "camera.keyframes",
        "must be an array of tables",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=""),
            KF.format(t=1, x=0.5, extra=""),
            camera_extra="position = [0, 0, 0]\n",
        ),
        "camera.position",
        "cannot be combined with camera.keyframes",
    ),
    (
        _kf_scene(
            KF.format(t=0, x=0, extra=", forward = [0, 0, -1], up = [0, 1, 0]"),
            KF.format(t=1, x=0.5, extra=", forward = [1, 0, 0], up = [0, 1, 0]"),
            camera_extra="up = [0, 1, 0]\n",
        ),
        "camera.up",
        "cannot be combined with keyframes that carry forward and up",
    ),
]


@pytest.mark.parametrize(("text", "field", "fragment"), KEYFRAME_ERRORS)
def test_bad_keyframes_are_refused(text: str, field: str, fragment: str):
    _assert_line(_error(text), field, fragment)


def test_toml_syntax_error_names_line_and_column():
    err = _error("[camera]\ntime = 0\nfov_y = = 3\n")
    _assert_line(err, None, "line 3, column 9: Invalid value")
    assert str(err) == "scene.toml: line 3, column 9: Invalid value"


def test_toml_duplicate_key_is_a_syntax_error():
    err = _error("[camera]\ntime = 0\ntime = 1\n" + OBJ)
    _assert_line(err, None, "Cannot overwrite a value")


def test_string_without_a_path_is_named_string():
    with pytest.raises(SceneError) as info:
        loads_scene(OBJ)
    assert str(info.value) == "<string>: camera: missing required table"


def test_missing_scene_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError) as info:
        load_scene("nope.toml")
    assert str(info.value) == "nope.toml: cannot read scene file: file not found"


def test_scene_file_that_is_a_directory_or_not_utf8(tmp_path):
    with pytest.raises(SceneError, match="cannot read scene file: is a directory"):
        load_scene(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[camera]\nname = '\xff'\n")
    with pytest.raises(SceneError) as info:
        load_scene(bad)
    _assert_line(info.value, None, "not UTF-8 text (byte 0xff at offset 17)", file=str(bad))


def test_errors_from_a_file_name_the_file(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(CAM + "velocity = [0, 0, -1.2]\n" + OBJ)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value) == f"{path}: camera.velocity: speed |v| = 1.2 must be < 1 (units of c)"


# --------------------------------------------------------------------------------------------
# Mesh files
# --------------------------------------------------------------------------------------------


def test_mesh_paths_resolve_relative_to_the_scene_file(tmp_path, monkeypatch):
    scene_dir = tmp_path / "scenes"
    (scene_dir / "models").mkdir(parents=True)
    (scene_dir / "models" / "tri.obj").write_text(TRIANGLE_OBJ)
    path = scene_dir / "scene.toml"
    path.write_text(CAM + '[[objects]]\nmesh = "models/tri.obj"\nsize = 3\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)

    obj = load_scene(path).objects[0]
    assert obj.mesh_path == str((scene_dir / "models" / "tri.obj").resolve())
    assert obj.shape is None and obj.size == 3.0
    assert obj.name == "tri_0"
    assert obj.mesh.n_triangles == 1
    assert float(np.abs(obj.mesh.positions).max()) == pytest.approx(3.0)

    # A relative scene path works too, and base_dir overrides the scene's directory.
    monkeypatch.chdir(tmp_path)
    assert load_scene("scenes/scene.toml").objects[0].mesh_path == obj.mesh_path
    text = CAM + '[[objects]]\nmesh = "tri.obj"\n'
    scene = loads_scene(text, path="x/scene.toml", base_dir=scene_dir / "models")
    assert scene.objects[0].mesh_path == obj.mesh_path


def test_missing_mesh_file(tmp_path):
    text = CAM + OBJ + OBJ + '[[objects]]\nmesh = "missing.obj"\n'
    err = _error(text, base_dir=tmp_path)
    _assert_line(err, "objects[2].mesh", "cannot read mesh 'missing.obj': file not found")
    assert str(err) == "scene.toml: objects[2].mesh: cannot read mesh 'missing.obj': file not found"


def test_mesh_that_is_a_directory(tmp_path):
    (tmp_path / "dir.obj").mkdir()
    err = _error(CAM + '[[objects]]\nmesh = "dir.obj"\n', base_dir=tmp_path)
    _assert_line(err, "objects[0].mesh", "cannot read mesh 'dir.obj': is a directory")


@pytest.mark.parametrize(
    ("name", "content", "reason"),
    [
        ("bad.obj", "", "mesh 'bad.obj' has no triangles"),
        ("bad.obj", "# nothing here\n", "mesh 'bad.obj' has no triangles"),
        ("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "mesh 'bad.obj' has no triangles"),
        ("bad.ply", "\x00\x01garbage\xff", "cannot read mesh 'bad.ply': "),
        ("bad.xyz", TRIANGLE_OBJ, "cannot read mesh 'bad.xyz': unsupported mesh format '.xyz'"),
    ],
)
def test_empty_or_unreadable_mesh(tmp_path, name: str, content: str, reason: str):
    (tmp_path / name).write_text(content, encoding="latin-1")
    err = _error(CAM + f'[[objects]]\nmesh = "{name}"\n', base_dir=tmp_path)
    _assert_line(err, "objects[0].mesh", reason)


# --------------------------------------------------------------------------------------------
# Keyframed camera
# --------------------------------------------------------------------------------------------


def test_keyframed_camera_loads():
    text = (
        """
[camera]
time = 0.5
keyframes = [
  { time = 0.0, position = [0.0, 0.0, 0.0], velocity = [0.0, 0.0, -0.5] },
  { time = 1.0, position = [0.0, 0.0, -0.5], velocity = [0.0, 0.0, -0.5] },
  { time = 2.0, position = [0.0, 0.0, -1.2], velocity = [0.0, 0.0, -0.9] },
]
forward = [1, 0, 0]
up = [0, 0, 1]
"""
        + OBJ
    )
    cam = loads_scene(text).camera
    assert isinstance(cam.worldline, KeyframedMotion)
    assert isinstance(cam.orientation, Orientation)
    np.testing.assert_allclose(cam.position_at(), [0.0, 0.0, -0.25])
    np.testing.assert_allclose(cam.velocity_at(), [0.0, 0.0, -0.5])
    np.testing.assert_allclose(cam.velocity_at(2.0), [0.0, 0.0, -0.9])
    np.testing.assert_allclose(cam.forward_at(), [1.0, 0.0, 0.0])
    np.testing.assert_allclose(cam.up_at(), [0.0, 0.0, 1.0])


def test_keyframed_orientation_and_estimated_velocities():
    text = (
        """
[camera]
keyframes = [
  { time = 0.0, position = [0, 0, 0], forward = [0, 0, -1], up = [0, 1, 0] },
  { time = 2.0, position = [1, 0, 0], forward = [1, 0, 0], up = [0, 1, 0] },
]
"""
        + OBJ
    )
    cam = loads_scene(text).camera
    assert isinstance(cam.orientation, KeyframedOrientation)
    np.testing.assert_allclose(cam.velocity_at(1.0), [0.5, 0.0, 0.0])
    np.testing.assert_allclose(cam.forward_at(0.0), [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(cam.forward_at(2.0), [1.0, 0.0, 0.0], atol=1e-12)
    h = math.sqrt(0.5)
    np.testing.assert_allclose(cam.forward_at(1.0), [h, 0.0, -h], atol=1e-12)


# --------------------------------------------------------------------------------------------
# scene_from_dict and the Python API
# --------------------------------------------------------------------------------------------


def test_scene_from_dict_accepts_tuples_and_names_no_file_by_default():
    data = {
        "camera": {"velocity": (0.0, 0.0, -0.5)},
        "objects": [{"shape": "sphere", "position": (1, 2, 3)}],
    }
    scene = scene_from_dict(data)
    np.testing.assert_allclose(scene.objects[0].position, [1, 2, 3])
    data["objects"][0]["size"] = -1
    with pytest.raises(SceneError) as info:
        scene_from_dict(data)
    assert str(info.value) == "objects[0].size: must be >= 1e-30, got -1"
    with pytest.raises(SceneError) as info:
        scene_from_dict(data, path="s.toml")
    assert str(info.value) == "s.toml: objects[0].size: must be >= 1e-30, got -1"
    with pytest.raises(SceneError, match="^scene: must be a table, got 3$"):
        scene_from_dict(3)  # type: ignore[arg-type]


def _api_scene() -> Scene:
    return Scene(
        camera=Camera.uniform(velocity=(0.0, 0.0, -0.9)),
        lights=[Light(direction=(0.0, -2.0, 0.0))],
        objects=[SceneObject.builtin("cube"), SceneObject.builtin("sphere", size=0.5)],
    )


def test_api_built_scene_validates():
    scene = _api_scene()
    validate_scene(scene)
    assert scene.validate() is scene
    np.testing.assert_allclose(scene.lights[0].direction, [0.0, -1.0, 0.0])
    assert scene.objects[1].name == "sphere" and scene.objects[1].size == 0.5
    other = scene.replace(image=ImageSettings(width=10, height=10))
    assert other.image.width == 10 and other.objects is scene.objects


def _with_material(scene: Scene, index: int, **changes: object) -> Scene:
    objects = list(scene.objects)
    material = dataclasses.replace(objects[index].material, **changes)
    objects[index] = dataclasses.replace(objects[index], material=material)
    return scene.replace(objects=objects)


API_ERRORS = [
    (lambda s: _with_material(s, 1, diffuse=-0.1), "objects[1].material.diffuse", ">= 0"),
    (lambda s: _with_material(s, 0, temperature=math.nan), "objects[0].material.temperature", ""),
    (lambda s: s.replace(objects=[]), "objects", "at least one object is required"),
    (lambda s: s.replace(image=ImageSettings(width=0)), "image.width", "from 1 to 16384, got 0"),
    (lambda s: s.replace(image=ImageSettings(samples=16)), "image.samples", "got 16"),
    (lambda s: s.replace(image=ImageSettings(tessellation="x")), "image.tessellation", "'x'"),
    (lambda s: s.replace(image=ImageSettings(wireframe=1)), "image.wireframe", "boolean"),
    (lambda s: s.replace(image=ImageSettings(background=(1, 2))), "image.background", "3"),
    (lambda s: s.replace(image=ImageSettings(max_tessellation=0)), "image.max_tessellation", ""),
    (lambda s: s.replace(camera=Camera(fov_y=200.0)), "camera.fov_y", "< 180"),
    (lambda s: s.replace(camera=Camera(near=-1.0)), "camera.near", ">= 1e-06"),
    (lambda s: s.replace(camera=Camera(time=math.inf)), "camera.time", "finite"),
    (lambda s: s.replace(camera=Camera(worldline="fast")), "camera.worldline", "position(t)"),
    (
        lambda s: s.replace(camera=Camera(worldline=CallableMotion(lambda t: (1.5 * t, 0, 0)))),
        "camera.worldline",
        "speed |v| = 1.5 must be < 1",
    ),
    (
        lambda s: s.replace(camera=Camera(worldline=CallableMotion(lambda t: 1 / 0))),
        "camera.worldline",
        "cannot evaluate the position at t = 0: division by zero",
    ),
    (lambda s: s.replace(lights=[Light(direction=(0, 0, 0))]), "lights[0].direction", "zero"),
    (lambda s: s.replace(lights=[Light(temperature=-5.0)]), "lights[0].temperature", ">= 0.001"),
    (lambda s: s.replace(lights=[Light(), "sun"]), "lights[1]", "must be a Light"),
    (lambda s: s.replace(objects=[s.objects[0], 3]), "objects[1]", "must be a SceneObject"),
    (
        lambda s: s.replace(objects=[dataclasses.replace(s.objects[0], rotation=2 * np.eye(3))]),
        "objects[0].rotation",
        "proper rotation matrix",
    ),
    (
        lambda s: s.replace(objects=[dataclasses.replace(s.objects[0], rotation=-np.eye(3))]),
        "objects[0].rotation",
        "det +1",
    ),
    (
        lambda s: s.replace(objects=[dataclasses.replace(s.objects[0], position=(0, math.nan, 0))]),
        "objects[0].position",
        "finite",
    ),
    (
        lambda s: s.replace(objects=[dataclasses.replace(s.objects[0], mesh="cube")]),
        "objects[0].mesh",
        "must be a Mesh",
    ),
    (
        lambda s: s.replace(objects=[dataclasses.replace(s.objects[0], size=0)]),
        "objects[0].size",
        ">= 1e-30",
    ),
    (
        lambda s: s.replace(objects=[dataclasses.replace(s.objects[0], shape="cone")]),
        "objects[0].shape",
        "unknown shape 'cone'",
    ),
]


@pytest.mark.parametrize(("mutate", "field", "fragment"), API_ERRORS)
def test_validate_scene_catches_bad_api_scenes(mutate, field: str, fragment: str):
    scene = mutate(_api_scene())
    with pytest.raises(SceneError) as info:
        validate_scene(scene)
    _assert_line(info.value, field, fragment, file=None)
    assert str(info.value).startswith(f"{field}: ")


def test_validate_scene_names_the_scene_file():
    scene = _api_scene().replace(objects=[], path=Path("mine.toml"))
    with pytest.raises(SceneError) as info:
        validate_scene(scene)
    assert str(info.value) == "mine.toml: objects: at least one object is required"


def test_mutated_light_direction_must_stay_unit():
    scene = _api_scene()
    scene.lights[0].direction = np.array([0.0, 2.0, 0.0])
    with pytest.raises(SceneError, match=r"lights\[0\]\.direction: must be a unit vector"):
        validate_scene(scene)


def test_api_constructors_raise_scene_errors():
    with pytest.raises(SceneError, match="speed |v| = 1.1 must be < 1"):
        Camera.uniform(velocity=(1.1, 0, 0))
    with pytest.raises(SceneError, match="must not be parallel to forward"):
        Camera.uniform(forward=(0, 1, 0), up=(0, 2, 0))
    with pytest.raises(SceneError, match="unknown shape 'cone'"):
        SceneObject.builtin("cone")
    with pytest.raises(SceneError, match="size: must be > 0"):
        SceneObject.builtin("cube", size=0)
    with pytest.raises(SceneError, match="mesh: cannot read mesh '.*missing.obj': file not found"):
        SceneObject.from_file("missing.obj")


def test_from_file_builds_a_mesh_object(tmp_path):
    (tmp_path / "tri.obj").write_text(TRIANGLE_OBJ)
    obj = SceneObject.from_file(tmp_path / "tri.obj", size=2.0, euler_deg=(0, 0, 90))
    assert obj.name == "tri" and obj.mesh_path == str((tmp_path / "tri.obj").resolve())
    np.testing.assert_allclose(obj.rotation @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    validate_scene(Scene(objects=[obj]))


def test_the_examples_in_the_format_docs_load(tmp_path):
    doc = Path(__file__).parents[1] / "docs" / "scene-format.md"
    blocks = doc.read_text(encoding="utf-8").split("```toml\n")[1:]
    assert len(blocks) >= 3
    (tmp_path / "howto").mkdir()  # the complete example's mesh, docs/howto/pyramid.obj
    (tmp_path / "howto" / "pyramid.obj").write_text(TRIANGLE_OBJ)
    for block in blocks:
        text = block.split("```")[0]
        if "[[objects]]" not in text:
            text += OBJ
        scene = loads_scene(text, path="doc.toml", base_dir=tmp_path)
        validate_scene(scene)


@pytest.mark.parametrize("kind", ["list", "float64", "float32", "int"])
def test_check_vector_gives_the_same_answers_for_lists_and_arrays(kind):
    # check_vector takes float arrays by a shorter path: the same values and the same errors.
    from terrell.scene.model import check_vector

    def as_kind(values):
        if kind == "list":
            return list(values)
        if kind == "int":
            return np.asarray(values).astype(np.int64)
        return np.asarray(values, dtype=kind)

    got = check_vector(as_kind([1.0, -2.0, 3.0]), "v")
    assert got.dtype == np.float64 and got.tolist() == [1.0, -2.0, 3.0]
    if kind != "int":  # the largest finite values pass, without overflow warnings
        huge = float(np.finfo(np.float32 if kind == "float32" else np.float64).max)
        with np.errstate(all="raise"):
            assert np.all(np.isfinite(check_vector(as_kind([huge, huge, -huge]), "v")))
    with pytest.raises(SceneError, match="v: components must be >= 0"):
        check_vector(as_kind([1.0, -2.0, 3.0]), "v", nonnegative=True)
    with pytest.raises(SceneError, match="v: must not be the zero vector"):
        check_vector(as_kind([0.0, 0.0, 0.0]), "v", nonzero=True)
    if kind != "int":
        for bad in (math.nan, math.inf):
            with pytest.raises(
                SceneError, match=r"v: must be finite, got \[1\.0, (nan|inf), 3\.0\]"
            ):
                check_vector(as_kind([1.0, bad, 3.0]), "v")


# --- the loader's own speed check, without the worldlines' check behind it -----------------
@pytest.mark.parametrize(
    "velocity, text",
    [((0.0, 0.0, -1.2), "speed |v| = 1.2 must be < 1"), ((0.6, 0.8, 0.0), "speed |v| = 1 must")],
)
def test_check_speed_refuses_light_speed_and_faster(velocity, text):
    from terrell.scene.model import check_speed

    with pytest.raises(SceneError, match=r"^objects\[2\]\.velocity: " + re.escape(text)):
        check_speed(np.array(velocity), "objects[2].velocity")
    check_speed(np.array(velocity) * 0.8329, "objects[2].velocity")  # 0.9995 and 0.8329 pass


@pytest.mark.parametrize(
    "text, field",
    [
        (CAM + "velocity = [0, 0, -1.2]\n" + OBJ, "camera.velocity"),
        (CAM + OBJ + "velocity = [0.6, 0.8, 0]\n", "objects[0].velocity"),
        (
            CAM + OBJ + "motion = {type = 'hyperbolic', velocity = [1.5, 0, 0], "
            "acceleration = [0, 0.1, 0]}\n",
            "objects[0].motion.velocity",
        ),
    ],
)
def test_loader_refuses_the_speed_itself(monkeypatch, text, field):
    # The worldline classes check |v| < 1 too, and their ValueError reaches the user as the
    # same SceneError: stand-ins that check nothing leave only the loader's own check.
    from terrell.scene import loader

    class Unchecked:
        def __init__(self, *args, **kwargs):
            pass

    for name in ("UniformMotion", "UniformVelocity", "HyperbolicMotion"):
        monkeypatch.setattr(loader, name, Unchecked)
    err = _error(text)
    assert err.field.startswith(field) and "must be < 1 (units of c)" in str(err)
