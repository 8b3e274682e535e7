"""Effect switches: Doppler and searchlight off, the measured and classical views."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compare_images

from terrell.errors import SceneError
from terrell.physics import effects as fx
from terrell.physics import reflectance as rf
from terrell.physics import spectra
from terrell.physics.motion import ConstantSpin, FixedOrientation, UniformVelocity
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject
from terrell.scene.appearance import Effects, effects_from_table

T_EMITTER = 4000.0


def _emitter_ahead(beta, effects, size=33):
    sphere = SceneObject.builtin("sphere", 1.0, position=(0, 0, -20.0))
    sphere.material = Material(
        temperature=T_EMITTER, ambient=0.0, diffuse=0.0, specular=0.0, emission=1.0
    )
    return Scene(
        image=ImageSettings(width=size, height=size, samples=1),
        camera=Camera.uniform(velocity=(0.0, 0.0, -beta), fov_y=20.0),
        objects=[sphere],
        effects=effects,
    )


def _centre_xyz(gl, scene):
    image = gl.render(scene).image
    c = image.shape[0] // 2
    return spectra.linear_srgb_to_xyz(image[c, c].astype(np.float64))


@pytest.mark.parametrize("beta", [0.6, -0.6, 0.9])
def test_without_doppler_an_emitter_ahead_keeps_its_rest_chromaticity(gl, beta):
    eta = np.sqrt((1 + beta) / (1 - beta))
    rest = spectra.blackbody_xyz(T_EMITTER)
    got = _centre_xyz(gl, _emitter_ahead(beta, Effects(doppler=False)))
    np.testing.assert_allclose(spectra.xyz_to_xy(got), spectra.xyz_to_xy(rest), atol=5e-4)
    assert got[1] == pytest.approx(eta**4 * rest[1], rel=3e-3)  # the searchlight's eta^4
    both_off = _centre_xyz(gl, _emitter_ahead(beta, Effects(doppler=False, searchlight=False)))
    np.testing.assert_allclose(both_off, rest, rtol=3e-3)


@pytest.mark.parametrize("beta", [0.6, -0.6, 0.9])
def test_without_searchlight_an_emitter_ahead_keeps_its_rest_luminance(gl, beta):
    eta = np.sqrt((1 + beta) / (1 - beta))
    got = _centre_xyz(gl, _emitter_ahead(beta, Effects(searchlight=False)))
    shifted = spectra.blackbody_xyz(eta * T_EMITTER)
    assert got[1] == pytest.approx(spectra.blackbody_xyz(T_EMITTER)[1], rel=3e-3)
    np.testing.assert_allclose(spectra.xyz_to_xy(got), spectra.xyz_to_xy(shifted), atol=5e-4)


@pytest.mark.parametrize("beta", [0.6, 0.9])
def test_with_every_effect_an_emitter_ahead_is_the_blackbody_at_eta_t(gl, beta):
    eta = np.sqrt((1 + beta) / (1 - beta))
    got = _centre_xyz(gl, _emitter_ahead(beta, Effects()))
    np.testing.assert_allclose(got, spectra.blackbody_xyz(eta * T_EMITTER), rtol=3e-3)


@pytest.mark.parametrize(
    "effects", [Effects(doppler=False), Effects(searchlight=False), Effects(False, False)]
)
def test_switched_reflection_of_a_moving_object_matches_the_cpu_twin(gl, effects):
    # A matte RGB cube approaching head on at 0.8c, lit head on (2-D table path): the GPU
    # against colour_effect_ln_xyz applied to the spectral integrals.
    beta = 0.8
    rgb = (0.2, 0.5, 0.8)
    cube = SceneObject.builtin("cube", 2.0, position=(0.0, 0.0, -12.0), velocity=(0, 0, beta))
    cube.material = Material(color=rgb, ambient=0.0, diffuse=1.0, specular=0.0)
    light = Light(direction=np.array([0.0, 0.0, -1.0]), temperature=6500.0)
    scene = Scene(
        image=ImageSettings(width=33, height=33, samples=1),
        camera=Camera.uniform(fov_y=20.0, time=5.0),
        lights=[light],
        objects=[cube],
        effects=effects,
    )
    got = _centre_xyz(gl, scene)
    eta = np.sqrt((1 + beta) / (1 - beta))
    eta_light = (1 + beta) / np.sqrt(1 - beta**2)
    rho = rf.surface_reflectance_of(("rgb", rgb))
    shifted = spectra.doppler_shifted_reflectance_xyz(rho, 6500.0, eta, eta_light)
    rest = spectra.doppler_shifted_reflectance_xyz(rho, 6500.0, 1.0, 1.0)
    gain = 4 * np.log(eta) + 2 * np.log(eta_light)
    want = np.exp(
        fx.colour_effect_ln_xyz(
            np.log(shifted), np.log(rest), gain, effects.doppler, effects.searchlight
        )
    )
    np.testing.assert_allclose(got, want, rtol=1e-2)  # the RGB 2-D table's error


# -- the measured view ---------------------------------------------------------------------


def _face_normals(mesh):
    p = np.asarray(mesh.positions, dtype=np.float64)[np.asarray(mesh.triangles)]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _cube_across(view, camera_moves, time=0.0):
    """A cube of edge 2 crossing the view at 0.9c, centred ahead at t̂ = 0 (or the camera
    passing it at 0.9c)."""
    beta = 0.9
    if camera_moves:
        cube = SceneObject.builtin("cube", 2.0, position=(0.0, 0.0, -10.0))
        camera = Camera.uniform(velocity=(-beta, 0.0, 0.0), fov_y=30.0, time=time)
    else:
        cube = SceneObject.builtin("cube", 2.0, position=(0.0, 0.0, -10.0), velocity=(beta, 0, 0))
        camera = Camera.uniform(fov_y=30.0, time=time)
    cube.material = Material(temperature=6500.0, ambient=0.5, diffuse=0.5, emission=0.0)
    return Scene(
        image=ImageSettings(width=256, height=256, samples=1),
        camera=camera,
        lights=[Light(direction=np.array([0.0, 0.0, -1.0]), temperature=6500.0)],
        objects=[cube],
        effects=Effects(view=view),
    )


@pytest.mark.parametrize("camera_moves", [False, True])
def test_measured_view_shows_lorentz_contraction_without_rotation(gl, camera_moves):
    gamma = 1.0 / np.sqrt(1 - 0.9**2)
    scene = _cube_across("measured", camera_moves)
    result = gl.render(scene, ids=True)
    ys, xs = np.nonzero(result.object_ids == 0)
    width, height = xs.max() - xs.min() + 1, ys.max() - ys.min() + 1
    assert height > 60
    assert width / height == pytest.approx(1.0 / gamma, rel=0.04)
    normals = _face_normals(scene.objects[0].mesh)[result.triangle_ids[ys, xs]]
    assert np.all(normals[:, 2] > 0.999)  # only the face towards the camera: no side face
    # what the camera sees instead when the cube appears ahead (light-travel time, and for
    # the moving camera aberration: the world direction at cos = 0.9 from its motion is seen
    # at 90 degrees): the Terrell rotation shows a side face
    seen = gl.render(
        _cube_across("seen", camera_moves, 10.0 / np.sqrt(0.19) if camera_moves else 10.0), ids=True
    )
    ys, xs = np.nonzero(seen.object_ids == 0)
    sides = _face_normals(scene.objects[0].mesh)[seen.triangle_ids[ys, xs]]
    assert np.mean(np.abs(sides[:, 0]) > 0.999) > 0.2


def test_measured_positions_of_a_point_at_rest_are_contracted_along_the_camera_motion():
    beta = np.array([0.6, 0.0, 0.8]) * 0.95
    gamma = 1 / np.sqrt(1 - beta @ beta)
    n = beta / np.linalg.norm(beta)
    rng = np.random.default_rng(1)
    P = rng.normal(size=(50, 3)) * 5
    f = np.array([1.0, 2.0, 3.0])
    got = fx.measured_positions(P, UniformVelocity((0, 0, 0)), FixedOrientation(), f, beta, 7.0)
    q = P - f
    want = q + (1 / gamma - 1) * (q @ n)[:, None] * n
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_measured_times_are_simultaneous_in_the_camera_frame():
    # an object in uniform motion: the events found have camera-frame time 0 (boost them)
    from terrell.physics.lorentz import boost
    from terrell.physics.motion import vertex_positions

    motion, spin = UniformVelocity((3.0, -1.0, 2.0), (-0.5, 0.3, 0.7)), FixedOrientation()
    beta = np.array([0.7, 0.1, -0.6])
    f, t_hat = np.array([0.5, 0.0, -1.0]), 4.0
    P = np.random.default_rng(2).normal(size=(20, 3))
    t = fx.simultaneous_times(P, motion, spin, f, beta, t_hat)
    events = np.column_stack([t - t_hat, vertex_positions(P, t, motion, spin) - f])
    camera_frame = boost(events, beta)
    np.testing.assert_allclose(camera_frame[:, 0], 0.0, atol=1e-12)
    x = fx.measured_positions(P, motion, spin, f, beta, t_hat)
    np.testing.assert_allclose(x, camera_frame[:, 1:], atol=1e-12)


def _lit_face_scene(
    view, camera_velocity=(0.0, 0.0, 0.0), velocity=None, euler=(0, 0, 0), time=0.0
):
    cube = SceneObject.builtin(
        "cube", 2.0, position=(0.0, 0.0, -10.0), euler_deg=euler, velocity=velocity
    )
    cube.material = Material(temperature=6500.0, ambient=0.0, diffuse=1.0, specular=0.0)
    return Scene(
        image=ImageSettings(width=96, height=96, samples=1),
        camera=Camera.uniform(velocity=camera_velocity, fov_y=30.0, time=time),
        lights=[Light(direction=np.array([0.0, 0.0, -1.0]), temperature=6500.0)],
        objects=[cube],
        effects=Effects(view=view),
    )


def _object_pixels(result):
    pixels = result.image[result.object_ids == 0].astype(np.float64)
    assert len(pixels) > 100
    return pixels


def test_measured_view_lights_each_surface_as_its_rest_frame_does(gl):
    # A cube turned 45 degrees about y, at rest in the world, passed by the camera at 0.9c:
    # contracted, its two visible faces keep the brightness they have at rest (lit at
    # cos 45 degrees in their rest frame) -- the contracted shape's normals would give
    # cos = 1/sqrt(1 + gamma^2) = 0.40 instead of 0.71.
    at_rest = gl.render(_lit_face_scene("measured", euler=(0, 45, 0)), ids=True)
    passing = gl.render(
        _lit_face_scene("measured", camera_velocity=(0.9, 0.0, 0.0), euler=(0, 45, 0)), ids=True
    )
    rest_pixels, moving_pixels = _object_pixels(at_rest), _object_pixels(passing)
    assert np.ptp(rest_pixels[:, 1]) < 1e-3 * rest_pixels[:, 1].max()  # one brightness
    np.testing.assert_allclose(np.median(moving_pixels, 0), np.median(rest_pixels, 0), rtol=1e-3)


def test_measured_view_lights_a_moving_object_with_the_light_aberrated_into_its_frame(gl):
    # The cube moves across the view at 0.9c; the light travels along -z in the world, so in
    # the cube's frame it comes from (beta, 0, 1/gamma): its front face is lit at cos = 1/gamma,
    # as the seen view (in which the renderer shades in the object frame) has it with the
    # colour switches off.
    beta = 0.9
    gamma = 1.0 / np.sqrt(1.0 - beta**2)
    rest = np.median(_object_pixels(gl.render(_lit_face_scene("measured"), ids=True)), 0)
    measured = gl.render(_lit_face_scene("measured", velocity=(beta, 0, 0)), ids=True)
    normals = _face_normals(SceneObject.builtin("cube", 2.0).mesh)
    front = normals[measured.triangle_ids][:, :, 2] > 0.999
    front_pixels = measured.image[(measured.object_ids == 0) & front].astype(np.float64)
    np.testing.assert_allclose(np.median(front_pixels, 0), rest / gamma, rtol=2e-3)
    seen_scene = _lit_face_scene("seen", velocity=(beta, 0, 0), time=10.0)  # seen ahead
    seen_scene = seen_scene.replace(effects=Effects(doppler=False, searchlight=False))
    seen = gl.render(seen_scene, ids=True)
    seen_front = normals[seen.triangle_ids][:, :, 2] > 0.999
    seen_pixels = seen.image[(seen.object_ids == 0) & seen_front].astype(np.float64)
    assert len(seen_pixels) > 100
    np.testing.assert_allclose(np.median(front_pixels, 0), np.median(seen_pixels, 0), rtol=2e-3)


def test_lighting_rotation_keeps_the_rest_frame_angle_of_one_light():
    from terrell.physics.shading import object_frame_vectors
    from terrell.scene.views import lighting_rotation

    light = Light(direction=np.array([0.3, -1.0, -0.4]), temperature=6500.0)
    velocity = np.array([0.5, 0.2, -0.7])
    q = lighting_rotation([light], velocity)
    np.testing.assert_allclose(q @ q.T, np.eye(3), atol=1e-12)
    normals = np.random.default_rng(4).normal(size=(20, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    _, to_light_obj, _ = object_frame_vectors(
        np.array([[0.0, 0.0, -1.0]]), velocity, light.direction
    )
    to_light_world = -light.direction / np.linalg.norm(light.direction)
    np.testing.assert_allclose(
        (normals @ q.T) @ to_light_world, normals @ to_light_obj[0], atol=1e-12
    )
    np.testing.assert_array_equal(lighting_rotation([light], np.zeros(3)), np.eye(3))


@pytest.mark.parametrize("view", ["measured", "classical"])
def test_a_uniformly_moving_object_costs_one_mesh_build(gl, view):
    from terrell.rasterizer.effects import view_meshes
    from terrell.scene.views import ViewMeshes, view_scene

    cube = SceneObject.builtin("cube", 2.0, position=(-3.0, 0.0, -10.0), velocity=(0.8, 0, 0))
    spinning = SceneObject.builtin(
        "cube",
        1.0,
        position=(2.0, 1.0, -8.0),
        spin=ConstantSpin((0, 1, 0), 0.5),
    )
    scene = _cube_across(view, camera_moves=True).replace(objects=[cube, spinning])
    meshes = view_meshes(gl)
    builds = meshes.builds
    first = gl.render(scene, time=0.0)
    after_first = meshes.builds
    assert after_first == builds + 1  # the spinning cube is never kept
    kept = meshes.meshes()
    mine = ViewMeshes()
    view_scene(scene, 0.0, mine)
    for t in (0.7, 1.9):
        image = gl.render(scene, time=t).image
        assert meshes.builds == after_first and meshes.meshes() == kept
        assert not np.array_equal(image, first.image)  # it moved
        # the reused mesh, placed by its origin, is where a fresh build puts it
        cached = view_scene(scene, t, mine).objects[0]
        fresh = view_scene(scene, t).objects[0]
        assert mine.builds == 1
        np.testing.assert_allclose(
            cached.position + cached.mesh.positions,
            fresh.position + fresh.mesh.positions,
            atol=2e-5,
        )
        np.testing.assert_allclose(cached.mesh.normals, fresh.mesh.normals, atol=1e-6)
    # a changed contraction (the camera's velocity) builds a new mesh and drops the old one
    faster = scene.replace(camera=Camera.uniform(velocity=(-0.95, 0.0, 0.0), fov_y=30.0))
    gl.render(faster, time=1.0)
    assert meshes.builds == after_first + (1 if view == "measured" else 0)
    if view == "measured":
        assert not (meshes.meshes() & kept)
    assert isinstance(meshes, ViewMeshes)


# -- the classical view --------------------------------------------------------------------


def test_classical_view_equals_the_plain_render_at_the_same_instant(gl):
    scene = Scene(
        image=ImageSettings(width=96, height=64, samples=1),
        camera=Camera.uniform(position=(0.0, 1.0, 6.0), velocity=(0.9, 0.0, 0.0), time=2.0),
        lights=[Light(direction=np.array([-0.3, -1.0, -0.5]), temperature=6500.0)],
        objects=[
            SceneObject.builtin("cube", 2.0, position=(2.0, 0.0, -3.0)),
            SceneObject.builtin(
                "sphere", 1.0, position=(5.0, 0.5, -1.0), material=Material(color=(0.9, 0.2, 0.1))
            ),
        ],
        effects=Effects(view="classical"),
    )
    classical = gl.render(scene).image
    plain = gl.render_plain(scene).image
    compare_images("classical-vs-plain", classical, plain, atol=2e-3, max_bad=0.01)


def test_classical_view_puts_moving_objects_at_their_galilean_place_uncontracted():
    from terrell.scene.views import view_scene

    cube = SceneObject.builtin("cube", 2.0, position=(-4.0, 0.0, -10.0), velocity=(0.9, 0, 0))
    scene = Scene(objects=[cube], effects=Effects(view="classical"), camera=Camera.uniform())
    static = view_scene(scene, time=3.0)
    p = static.objects[0].position + static.objects[0].mesh.positions
    np.testing.assert_allclose(p.mean(axis=0), (-4.0 + 2.7, 0.0, -10.0), atol=1e-5)
    np.testing.assert_allclose(np.ptp(p, axis=0), 2.0, atol=1e-5)  # no contraction


def test_effects_table_errors():
    assert effects_from_table({"doppler": False}) == Effects(doppler=False)
    with pytest.raises(SceneError, match="effects.view"):
        effects_from_table({"view": "felt"})
    with pytest.raises(SceneError, match="effects.doppler"):
        effects_from_table({"doppler": "no"})
    with pytest.raises(SceneError, match="effects.colour"):
        effects_from_table({"colour": 1})


def test_toggled_is_the_viewer_hook():
    e = Effects()
    assert e.toggled("doppler") == Effects(doppler=False)
    assert e.toggled("searchlight").toggled("searchlight") == e
    assert [e := e.toggled("view") for _ in range(3)][-1].view == "seen"
    with pytest.raises(ValueError):
        e.toggled("colour")


# -- the command line ------------------------------------------------------------------------

CLI_SCENE = """
[image]
width = 40
height = 30
samples = 1
[camera]
velocity = [0.0, 0.0, -0.5]
[[lights]]
direction = [0.0, -1.0, -1.0]
[[objects]]
shape = "cube"
position = [0.0, 0.0, -5.0]
[objects.material]
color = "#3366cc"
[effects]
view = "seen"
"""


def test_cli_effect_flags_and_effects_panel(tmp_path, capsys):
    from PIL import Image

    from terrell.cli import main
    from terrell.effects_panel import PANELS

    scene = tmp_path / "scene.toml"
    scene.write_text(CLI_SCENE)
    frames = {}
    for flags in ([], ["--no-doppler"], ["--no-searchlight"], ["--view", "measured"]):
        out = tmp_path / f"frame{len(frames)}.npy"
        assert main(["render", str(scene), "-o", str(out), *flags]) == 0
        frames[" ".join(flags)] = np.load(out)
    for flags, image in frames.items():
        if flags:
            assert np.abs(image - frames[""]).max() > 1e-3, flags  # each switch changes it
    panel = tmp_path / "panel.png"
    assert main(["render", str(scene), "--effects-panel", str(panel)]) == 0
    with Image.open(panel) as img:
        assert img.size[0] == len(PANELS) * 40 + (len(PANELS) - 1) * 4
        assert img.size[1] > 30
    capsys.readouterr()
    assert main(["render", str(scene)]) == 2  # neither -o nor --effects-panel
    assert "effects-panel" in capsys.readouterr().err
