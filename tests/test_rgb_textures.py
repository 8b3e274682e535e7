"""Textures, vertex colours and a mesh file's own material colours, shifted exactly."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.physics import reflectance as rf
from terrell.physics import spectra
from terrell.physics.projection import clip_to_pixels, project_points
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject
from terrell.scene.appearance import object_albedo
from terrell.scene.framing import frame_camera
from terrell.scene.loader import load_scene
from terrell.scene.meshes import load_mesh

LIGHT = Light(direction=np.array([0.0, 0.0, -1.0]), temperature=6500.0)
RED, BLUE = (200, 40, 30), (40, 60, 210)


def _png(tmp_path, pixels, name="tex.png"):
    from PIL import Image

    path = tmp_path / name
    Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(path)
    return str(path)


def _face_on(material, camera_velocity=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), time=0.0):
    cube = SceneObject.builtin("cube", 2.0, position=(0.0, 0.0, -6.0), velocity=velocity)
    cube.material = material
    return Scene(
        image=ImageSettings(width=64, height=64, samples=1),
        camera=Camera.uniform(velocity=camera_velocity, fov_y=25.0, time=time),
        lights=[LIGHT],
        objects=[cube],
    )


def _matte(**kw):
    return Material(ambient=0.0, diffuse=1.0, specular=0.0, **kw)


def _shifted_rgb(albedo, eta):
    xyz = spectra.doppler_shifted_xyz(rf.rgb_reflected_spectrum(albedo, 6500.0), eta)
    return spectra.xyz_to_linear_srgb(xyz)


MOTIONS = {
    "rest": {},
    "camera": {"camera_velocity": (0.0, 0.0, -0.6)},
    "object": {"velocity": (0.0, 0.0, 0.6), "time": 4.0},
}


@pytest.mark.parametrize("motion", list(MOTIONS))
def test_a_constant_texture_equals_the_plain_colour(gl, tmp_path, motion):
    encoded = (128, 200, 50)
    texture = _png(tmp_path, np.tile(encoded, (4, 4, 1)))
    linear = tuple(float(v) for v in rf.srgb_decode(np.array(encoded) / 255.0))
    plain = gl.render(_face_on(_matte(color=linear), **MOTIONS[motion])).image
    textured = gl.render(_face_on(_matte(texture=texture), **MOTIONS[motion])).image
    lit = plain.sum(-1) > 0.05
    assert lit.sum() > 500
    err = np.abs(textured - plain).max(-1)[lit] / plain.max(-1)[lit]
    assert err.max() < 3e-3  # 8-bit sRGB decode on the GPU, table interpolation of the sum


@pytest.mark.parametrize("motion", ["rest", "camera"])
def test_a_checker_texture_shows_its_colours_in_their_places(gl, tmp_path, motion):
    # 2 x 2 checker: red at the top left and bottom right of the front face (box UVs: u
    # along x, v down y). At the quadrant centres the magnified texture is its texel.
    texture = _png(tmp_path, [[RED, BLUE], [BLUE, RED]])
    scene = _face_on(_matte(texture=texture), **MOTIONS[motion])
    image = gl.render(scene).image
    cam = frame_camera(scene)
    for (i, j), colour in {(0, 0): RED, (0, 1): BLUE, (1, 0): BLUE, (1, 1): RED}.items():
        # the texel centre on the front face (z = -5), where the camera sees it (eq 3-7)
        centre = np.array([[-0.5 + j, 0.5 - i, -5.0]])
        clip, eta = project_points(centre, cam)
        px, py = np.floor(clip_to_pixels(clip, cam.width, cam.height)[0]).astype(int)
        eta = float(eta[0])
        albedo = rf.srgb_decode(np.array(colour) / 255.0)
        want = spectra.linear_srgb_to_xyz(_shifted_rgb(albedo, eta))
        white = spectra.linear_srgb_to_xyz(_shifted_rgb((1.0, 1.0, 1.0), eta))
        got = spectra.linear_srgb_to_xyz(image[py, px].astype(np.float64))
        # within a pixel of the texel centre: a little of the neighbour (red and blue are
        # dE ~ 100 apart)
        delta_e = rf.delta_e_cie76(rf.xyz_to_lab(got, white), rf.xyz_to_lab(want, white))
        assert delta_e < 2.0, (i, j, delta_e)


def _export(mesh, path):
    mesh.export(str(path))
    return path


@pytest.fixture
def trimesh():
    return pytest.importorskip("trimesh")


def test_ply_vertex_colours_are_kept_and_rendered(gl, tmp_path, trimesh):
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    colours = np.tile([51, 153, 255, 255], (len(box.vertices), 1)).astype(np.uint8)
    box.visual = trimesh.visual.ColorVisuals(box, vertex_colors=colours)
    mesh = load_mesh(_export(box, tmp_path / "box.ply"))
    albedo = rf.srgb_decode(np.array([51, 153, 255]) / 255.0)  # PLY colours: sRGB-encoded
    np.testing.assert_allclose(mesh.colors, np.tile(albedo, (mesh.n_vertices, 1)), atol=1e-6)
    obj = SceneObject(mesh=mesh, position=(0.0, 0.0, -6.0), material=_matte())
    scene = _face_on(_matte()).replace(objects=[obj])
    image = gl.render(scene).image
    np.testing.assert_allclose(image[32, 32], _shifted_rgb(albedo, 1.0), atol=2e-3)


def test_mtl_and_gltf_material_colours_are_kept(tmp_path, trimesh):
    from PIL import Image

    box = trimesh.creation.box()
    box.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.SimpleMaterial(diffuse=[255, 128, 0, 255])
    )
    (tmp_path / "obj").mkdir()
    mesh = load_mesh(_export(box, tmp_path / "obj" / "box.obj"))
    assert "Kd" in (tmp_path / "obj" / "material.mtl").read_text()
    np.testing.assert_allclose(mesh.colors[0], [1.0, 128 / 255, 0.0], atol=1e-6)
    box.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(baseColorFactor=[51, 102, 204, 255])
    )
    mesh = load_mesh(_export(box, tmp_path / "box.glb"))
    np.testing.assert_allclose(mesh.colors[0], [0.2, 0.4, 0.8], atol=1e-6)  # linear factor
    # a textured quad: map_Kd / baseColorTexture and the UVs, v counted from the top row
    quad = trimesh.Trimesh(
        vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]]
    )
    image = Image.fromarray(np.array([[RED, BLUE], [BLUE, RED]], dtype=np.uint8))
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for name, material in [
        ("quad.glb", trimesh.visual.material.PBRMaterial(baseColorTexture=image)),
        ("tex/quad.obj", trimesh.visual.material.SimpleMaterial(image=image)),
    ]:
        (tmp_path / "tex").mkdir(exist_ok=True)
        quad.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
        mesh = load_mesh(_export(quad, tmp_path / name))
        assert mesh.texture.shape == (2, 2, 4)
        np.testing.assert_array_equal(mesh.texture[0, 0, :3], RED)
        corner = np.argmin(np.linalg.norm(mesh.positions - [0, 1, 0], axis=1))  # top left
        np.testing.assert_allclose(mesh.uvs[corner], [0.0, 0.0, 1.0], atol=1e-6)


def test_scene_material_overrides_the_mesh_colours(tmp_path, trimesh):
    box = trimesh.creation.box()
    colours = np.tile([255, 0, 0, 255], (len(box.vertices), 1)).astype(np.uint8)
    box.visual = trimesh.visual.ColorVisuals(box, vertex_colors=colours)
    _export(box, tmp_path / "box.ply")
    head = '[camera]\nposition = [0, 0, 5]\n[[objects]]\nmesh = "box.ply"\n'
    cases = {
        "": True,  # neither: the mesh's own colours
        "[objects.material]\ncolor = [0, 1, 0]\n": False,
        "[objects.material]\ntemperature = 3000\n": False,
        "[objects.material]\ndiffuse = 0.5\n": True,
    }
    for material, uses_mesh in cases.items():
        (tmp_path / "s.toml").write_text(head + material)
        obj = load_scene(tmp_path / "s.toml").objects[0]
        assert (object_albedo(obj) is not None) == uses_mesh, material


# --- meshes whose parts have their own textures -----------------------------------------------
GREEN = (40, 190, 60)


def _two_part_obj(tmp_path):
    """Two 1 x 2 quads side by side facing +z, OBJ + MTL, ``usemtl left`` (a 2 x 2 red image)
    and ``usemtl right`` (a 4 x 4 image, blue with a green 2 x 2 block at its top left)."""
    from PIL import Image

    Image.fromarray(np.tile(np.array(RED, np.uint8), (2, 2, 1))).save(tmp_path / "left.png")
    right = np.tile(np.array(BLUE, np.uint8), (4, 4, 1))
    right[:2, :2] = GREEN
    Image.fromarray(right).save(tmp_path / "right.png")
    (tmp_path / "two.mtl").write_text(
        "newmtl left\nKd 1 1 1\nmap_Kd left.png\nnewmtl right\nKd 1 1 1\nmap_Kd right.png\n"
    )
    vertices = "".join(
        f"v {x} {y} 0\n"
        for x0 in (-1, 0)
        for x, y in ((x0, -1), (x0 + 1, -1), (x0 + 1, 1), (x0, 1))
    )
    (tmp_path / "two.obj").write_text(
        "mtllib two.mtl\n" + vertices + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        "usemtl left\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
        "usemtl right\nf 5/1/1 6/2/1 7/3/1\nf 5/1/1 7/3/1 8/4/1\n"
    )
    return tmp_path / "two.obj"


def _two_primitive_glb(tmp_path, trimesh):
    """The same two quads as two primitives of a GLB, each with its baseColorTexture."""
    from PIL import Image

    scene = trimesh.Scene()
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    right = np.tile(np.array(BLUE, np.uint8), (4, 4, 1))
    right[:2, :2] = GREEN
    for x0, image in ((-1.0, np.tile(np.array(RED, np.uint8), (2, 2, 1))), (0.0, right)):
        quad = trimesh.Trimesh(
            vertices=[[x0, -1, 0], [x0 + 1, -1, 0], [x0 + 1, 1, 0], [x0, 1, 0]],
            faces=[[0, 1, 2], [0, 2, 3]],
            process=False,
        )
        material = trimesh.visual.material.PBRMaterial(baseColorTexture=Image.fromarray(image))
        quad.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
        scene.add_geometry(quad)
    path = tmp_path / "two.glb"
    scene.export(str(path))
    return path


@pytest.mark.parametrize("kind", ["obj", "glb"])
def test_each_part_of_a_mesh_keeps_its_own_texture(gl, tmp_path, trimesh, kind):
    path = _two_part_obj(tmp_path) if kind == "obj" else _two_primitive_glb(tmp_path, trimesh)
    mesh = load_mesh(path)
    # two layers, both 4 x 4 (the red 2 x 2 image resampled); each part samples its own
    assert mesh.texture.shape == (2, 4, 4, 4)
    left = mesh.positions[:, 0] < -0.01
    right = mesh.positions[:, 0] > 0.01
    (layer_left,), (layer_right,) = set(mesh.uvs[left, 2]), set(mesh.uvs[right, 2])
    assert {layer_left, layer_right} == {1.0, 2.0}
    red, blue = mesh.texture[int(layer_left) - 1], mesh.texture[int(layer_right) - 1]
    np.testing.assert_array_equal(red[..., :3], np.tile(RED, (4, 4, 1)))
    assert tuple(blue[1, 1, :3]) == GREEN and tuple(blue[3, 3, :3]) == BLUE
    for motion in ("rest", "camera"):
        scene = _face_on(_matte(), **MOTIONS[motion])
        obj = SceneObject(mesh=mesh, position=(0.0, 0.0, -5.0), material=_matte())
        scene = scene.replace(objects=[obj])
        image = gl.render(scene).image
        cam = frame_camera(scene)
        # where the magnified texture reads one colour (all four texels around it alike)
        for point, colour in {
            (-0.5, 0.0): RED,  # left quad: all red
            (0.75, -0.5): BLUE,  # right quad, bottom right quadrant
            (0.25, 0.5): GREEN,  # right quad, top left quadrant
        }.items():
            clip, eta = project_points(np.array([[point[0], point[1], -5.0]]), cam)
            px, py = np.floor(clip_to_pixels(clip, cam.width, cam.height)[0]).astype(int)
            albedo = rf.srgb_decode(np.array(colour) / 255.0)
            want = spectra.linear_srgb_to_xyz(_shifted_rgb(albedo, float(eta[0])))
            white = spectra.linear_srgb_to_xyz(_shifted_rgb((1.0, 1.0, 1.0), float(eta[0])))
            got = spectra.linear_srgb_to_xyz(image[py, px].astype(np.float64))
            delta_e = rf.delta_e_cie76(rf.xyz_to_lab(got, white), rf.xyz_to_lab(want, white))
            assert delta_e < 1.0, (kind, motion, colour, delta_e)


def test_a_stack_of_textures_is_bounded_and_keeps_each_image(monkeypatch):
    from terrell.scene import mesh_colours

    small = np.tile(np.array([*RED, 255], np.uint8), (2, 3, 1))
    big = np.zeros((8, 12, 4), np.uint8)
    big[:, :6], big[:, 6:] = (*BLUE, 255), (*GREEN, 255)  # left half blue, right half green
    layers = mesh_colours.stack([small, big])
    assert layers.shape == (2, 8, 12, 4)
    np.testing.assert_array_equal(layers[0], np.tile(small[:1, :1], (8, 12, 1)))  # constant
    np.testing.assert_array_equal(layers[1], big)  # the largest is kept as it is
    monkeypatch.setattr(mesh_colours, "MAX_STACK_TEXELS", 2 * 4 * 6)
    halved = mesh_colours.stack([small, big])
    assert halved.shape == (2, 4, 6, 4)
    assert tuple(halved[1, 2, 1, :3]) == BLUE and tuple(halved[1, 2, 4, :3]) == GREEN
