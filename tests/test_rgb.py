"""RGB materials: spectral upsampling (Mallett & Yuksel 2019), exact Doppler shift, loading."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.errors import SceneError
from terrell.physics import reflectance as rf
from terrell.physics import spectra
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject
from terrell.scene.loader import load_scene

ALBEDOS = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.2, 0.5, 0.8), (0.9, 0.6, 0.1)]
LIGHT = Light(direction=np.array([0.0, 0.0, -1.0]), temperature=6500.0)
D65_LIGHT = Light(direction=np.array([0.0, 0.0, -1.0]), spectrum="D65")


def _lab_delta_e(got_xyz, want_xyz, white_xyz):
    return rf.delta_e_cie76(rf.xyz_to_lab(got_xyz, white_xyz), rf.xyz_to_lab(want_xyz, white_xyz))


def _matte(rgb):
    return Material(color=rgb, ambient=0.0, diffuse=1.0, specular=0.0)


def test_albedo_round_trips_under_the_reference_white():
    # Under D65 (the basis' white) an albedo's reflection has linear sRGB equal to the albedo.
    rng = np.random.default_rng(3)
    for rgb in [*ALBEDOS, *rng.uniform(0, 1, (20, 3))]:
        xyz = spectra.doppler_shifted_xyz(
            lambda lam, c=rgb: rf.rgb_reflectance(lam, c) * rf.cie_d65_spectrum(lam), 1.0
        )
        np.testing.assert_allclose(spectra.xyz_to_linear_srgb(xyz), rgb, atol=1e-9)


def test_reflectance_is_bounded_and_extended_by_its_end_values():
    lam = np.linspace(100.0, 20000.0, 5000)
    rho = rf.basis_reflectance(lam)
    assert rho.min() >= 0.0
    assert rho.sum(-1).max() <= 1.0 + 3e-4  # the three sum to 1 (docs/appearance.md)
    np.testing.assert_array_equal(rf.basis_reflectance(200.0), rf.basis_reflectance(380.0))
    np.testing.assert_array_equal(rf.basis_reflectance(9000.0), rf.basis_reflectance(780.0))
    # beyond the visible a surface reflects about its mean albedo, neutrally
    np.testing.assert_allclose(rf.rgb_reflectance(5000.0, (0.9, 0.3, 0.0)), 0.4, atol=0.01)


def test_delta_e_of_known_colours():
    white = np.array([0.95047, 1.0, 1.08883])
    assert rf.xyz_to_lab(white, white) == pytest.approx([100.0, 0.0, 0.0], abs=1e-12)
    # L* of 18 % grey is 49.5 (CIE 015 formula), its a*, b* 0
    grey = rf.xyz_to_lab(0.18 * white, white)
    assert grey[0] == pytest.approx(49.496, abs=1e-3)
    assert rf.delta_e_cie76(grey, [49.496, 3.0, 4.0]) == pytest.approx(5.0, abs=1e-3)


def _cube_ahead(
    material, velocity=(0.0, 0.0, 0.0), camera_velocity=(0.0, 0.0, 0.0), time=0.0, light=LIGHT
):
    cube = SceneObject.builtin("cube", 2.0, position=(0.0, 0.0, -8.0), velocity=velocity)
    cube.material = material
    return Scene(
        image=ImageSettings(width=33, height=33, samples=1),
        camera=Camera.uniform(velocity=camera_velocity, fov_y=20.0, time=time),
        lights=[light],
        objects=[cube],
    )


@pytest.mark.parametrize("rgb", ALBEDOS)
def test_rgb_albedo_at_rest_renders_its_spectral_integral(gl, rgb):
    got = gl.render(_cube_ahead(_matte(rgb))).image[16, 16].astype(np.float64)
    want = spectra.xyz_to_linear_srgb(
        spectra.doppler_shifted_xyz(rf.rgb_reflected_spectrum(rgb, 6500.0), 1.0)
    )
    np.testing.assert_allclose(got, want, atol=1e-3)


@pytest.mark.parametrize("beta", [0.5, 0.9, -0.6])
@pytest.mark.parametrize("rgb", ALBEDOS)
def test_doppler_shifted_rgb_albedo_matches_the_spectral_integral(gl, rgb, beta):
    # camera moving towards (beta > 0) or away from the cube's lit face: eta at the centre
    eta = np.sqrt((1 + beta) / (1 - beta))
    got = gl.render(_cube_ahead(_matte(rgb), camera_velocity=(0, 0, -beta))).image[16, 16]
    got_xyz = spectra.linear_srgb_to_xyz(got.astype(np.float64))
    want = spectra.doppler_shifted_xyz(rf.rgb_reflected_spectrum(rgb, 6500.0), eta)
    white = spectra.doppler_shifted_xyz(rf.rgb_reflected_spectrum((1, 1, 1), 6500.0), eta)
    assert _lab_delta_e(got_xyz, want, white) <= 0.5


@pytest.mark.parametrize(
    ("rgb", "rapidity"),
    [
        ((0.2, 0.5, 0.8), np.arctanh(0.6)),
        ((0.2, 0.5, 0.8), np.arctanh(0.9)),
        # where the table with step 1/50 everywhere erred most (ΔE 2.5, 5.4, 1.8;
        # docs/accuracy.md): ln eta = ln eta_L = the rapidity, approaching or receding
        ((0.0, 1.0, 0.0), 0.05),
        ((1.0, 0.0, 0.0), -0.33),
        ((0.0, 0.0, 1.0), 0.09),
    ],
)
def test_moving_rgb_object_matches_the_spectral_integral_in_its_frame(gl, rgb, rapidity):
    # The cube moves along the line of sight; the light travels along -z, so in the cube's
    # frame it arrives head on too, with eta_L = gamma (1 + beta) = e^rapidity; the camera
    # sees the face with eta = sqrt((1 + beta) / (1 - beta)) = e^rapidity (2-D table).
    beta = np.tanh(rapidity)
    eta = eta_light = np.exp(rapidity)
    scene = _cube_ahead(_matte(rgb), velocity=(0.0, 0.0, beta), time=5.0)
    got = spectra.linear_srgb_to_xyz(gl.render(scene).image[16, 16].astype(np.float64))
    rho = rf.surface_reflectance_of(("rgb", rgb))
    want = spectra.doppler_shifted_reflectance_xyz(rho, 6500.0, eta, eta_light)
    white_rho = rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0)))
    white = spectra.doppler_shifted_reflectance_xyz(white_rho, 6500.0, eta, eta_light)
    assert _lab_delta_e(got, want, white) <= 0.5


#: Where a 2-D table is held to ΔE: the reflection of the white albedo above this Y (project
#: units; the unit 6500 K light on white is Y = 0.98). Auto exposure lifts at most +80 EV
#: (terrell.image.AUTO_RANGE_EV): below this Y a pixel stays under 1e-5 of mid-grey.
_VISIBLE_Y = 1e-30


@pytest.mark.parametrize(
    ("rgb", "rapidity"),
    [
        ((0.2, 0.5, 0.8), np.arctanh(0.6)),
        # where the table over (ln eta, ln eta_L) erred most under D65 head on (ΔE 1.3, 1.8,
        # 1.6; docs/accuracy.md): receding, the light's total shift 2 x rapidity near -0.8
        ((1.0, 0.0, 0.0), -0.271),
        ((0.0, 0.0, 1.0), -0.409),
        ((0.2, 0.5, 0.8), -0.41),
    ],
)
def test_moving_rgb_object_under_d65_matches_the_spectral_integral(gl, rgb, rapidity):
    # As above, lit by CIE D65 (unit luminance): its 5-nm structure is seen at lambda' e^(2y).
    eta = eta_light = np.exp(rapidity)
    scene = _cube_ahead(
        _matte(rgb), velocity=(0.0, 0.0, np.tanh(rapidity)), time=5.0, light=D65_LIGHT
    )
    got = spectra.linear_srgb_to_xyz(gl.render(scene).image[16, 16].astype(np.float64))
    rho = rf.surface_reflectance_of(("rgb", rgb))
    d65 = rf.cie_d65_spectrum
    want = spectra.doppler_shifted_reflectance_xyz(rho, d65, eta, eta_light)
    white_rho = rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0)))
    white = spectra.doppler_shifted_reflectance_xyz(white_rho, d65, eta, eta_light)
    assert _lab_delta_e(got, want, white) <= 0.5


#: Where a 2-D table is held to ΔE: the reflection of the white albedo above this Y (project
#: units; the unit 6500 K light on white is Y = 0.98). Auto exposure lifts at most +80 EV
#: (terrell.image.AUTO_RANGE_EV): below this Y a pixel stays under 1e-5 of mid-grey.
_VISIBLE_Y = 1e-30


def _cell_points(grid):
    """Every cell's centre and a quarter point: the worst places for linear interpolation."""
    return np.concatenate([0.5 * (grid[1:] + grid[:-1]), 0.25 * grid[1:] + 0.75 * grid[:-1]])


@pytest.mark.parametrize("light", ["6500", "D65"])
@pytest.mark.parametrize(
    "surface",
    [
        ("rgb", (1.0, 0.0, 0.0)),
        ("rgb", (0.0, 1.0, 0.0)),
        ("rgb", (0.0, 0.0, 1.0)),
        ("rgb", (1.0, 1.0, 1.0)),
        ("temperature", 5000.0),
    ],
)
def test_2d_table_is_within_half_a_delta_e_over_its_whole_range(surface, light):
    # Every ln eta cell of the table (ln eta in [-8, 10], refined to 1/400 for |ln eta| <=
    # 0.8) and every cell of the light's total shift s = ln(eta eta_L) (in [-5, 10], 1/300
    # for s in [-1.04, 0.86]) at its centre and a quarter point, each with random ln eta_L
    # over [-5.5, 5.5]; the table as stored on the GPU (float32). CIE76 ΔE*ab against the
    # float64 spectral integral, CIELAB relative to the white albedo shifted the same way.
    # Measured max (docs/accuracy.md, the sweep of benchmarks/lut_2d_accuracy.py): 6500 K
    # 0.21, 0.18, 0.20, 0.14, 0.13; D65 0.21, 0.16, 0.16, 0.12, 0.12. The table over
    # (ln eta, ln eta_L) gave under D65 2.6, 2.9, 2.8, 3.8, 1.9.
    rng = np.random.default_rng(11)
    lo_l, hi_l = spectra.DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE
    x = np.repeat(_cell_points(spectra.lut_2d_log_eta_grid()), 2)
    y = rng.uniform(lo_l, hi_l, x.size)
    s = np.repeat(_cell_points(spectra.lut_2d_log_shift_grid()), 2)
    y_s = rng.uniform(lo_l, hi_l, s.size)
    x, y = np.concatenate([x, s - y_s]), np.concatenate([y, y_s])
    source = rf.cie_d65_spectrum if light == "D65" else float(light)
    white_rho = rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0)))
    white = spectra.doppler_shifted_reflectance_xyz(white_rho, source, np.exp(x), np.exp(y))
    seen = white[:, 1] > _VISIBLE_Y
    assert seen.mean() > 0.6  # most of the table is visible
    x, y, white = x[seen], y[seen], white[seen]
    rho = rf.surface_reflectance_of(surface)
    key = "D65" if light == "D65" else float(light)
    lut = rf.doppler_lut_2d_of_surface(surface, key).astype(np.float32)
    ranges = (spectra.DOPPLER_LUT_2D_LOG_ETA_RANGE, spectra.DOPPLER_LUT_2D_LOG_SHIFT_RANGE)
    got = spectra.lookup_doppler_lut_2d(lut, ranges, x, y)
    want = spectra.doppler_shifted_reflectance_xyz(rho, source, np.exp(x), np.exp(y))
    delta_e = _lab_delta_e(got, want, white)
    assert delta_e.max() <= 0.5
    assert np.median(delta_e) < 0.01


_LOOKUP_2D_PROBE = """#version 450
layout(local_size_x = 64) in;
{lookup}
uniform int u_layer;
uniform int u_n;
layout(std430, binding = 0) readonly buffer Query {{ vec2 q[]; }};
layout(std430, binding = 1) writeonly buffer Result {{ vec4 r[]; }};
void main() {{
    uint k = gl_GlobalInvocationID.x;
    if (k < uint(u_n)) r[k] = vec4(doppler_ln_xyz_2d(u_layer, q[k].x, q[k].y), 0.0);
}}
"""


def test_shader_2d_lookup_is_the_cpu_lookup(gl):
    # The shader's doppler_ln_xyz_2d, run on the uploaded table (a D65 layer), against
    # spectra.lookup_doppler_lut_2d of the same float32 table: inside both bands, on the
    # coarse grid, across band edges and beyond the table's edges (extrapolation).
    from importlib import resources

    from terrell.rasterizer.lut import LUT_2D_UNIT, SpectralLUT2D

    text = resources.files("terrell.rasterizer").joinpath("shaders/shading.glsl").read_text()
    start = text.index("uniform sampler2DArray u_lut2d;")
    end = text.index("\n}\n", text.index("vec3 doppler_ln_xyz_2d(")) + 3
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.uniform(-1.2, 1.2, 3000), rng.uniform(-9.0, 11.0, 2000)])
    y = np.concatenate([rng.uniform(-1.5, 1.5, 3000), rng.uniform(-5.5, 5.5, 2000)])
    surface = ("rgb", (0.2, 0.5, 0.8))
    with gl.ctx:
        tables = SpectralLUT2D(gl.ctx)
        layer = tables.layer(surface, "D65")
        tables.sync()
        tables.texture.use(LUT_2D_UNIT)
        prog = gl.ctx.compute_shader(_LOOKUP_2D_PROBE.format(lookup=text[start:end]))
        for name, value in tables.uniforms().items():
            prog[name].value = value
        prog["u_lut2d"].value = LUT_2D_UNIT
        prog["u_layer"].value = layer
        prog["u_n"].value = x.size
        query = gl.ctx.buffer(np.stack([x, y], axis=1).astype("f4").tobytes())
        result = gl.ctx.buffer(reserve=16 * x.size)
        query.bind_to_storage_buffer(0)
        result.bind_to_storage_buffer(1)
        prog.run((x.size + 63) // 64)
        gl.ctx.memory_barrier()
        got = np.frombuffer(result.read(), "f4").reshape(-1, 4)[:, :3].astype(np.float64)
        for obj in (prog, query, result):
            obj.release()
        tables.release()
    lut = rf.doppler_lut_2d_of_surface(surface, "D65").astype(np.float32)
    ranges = (spectra.DOPPLER_LUT_2D_LOG_ETA_RANGE, spectra.DOPPLER_LUT_2D_LOG_SHIFT_RANGE)
    x32, y32 = x.astype(np.float32).astype(np.float64), y.astype(np.float32).astype(np.float64)
    with np.errstate(divide="ignore"):
        want = np.log(spectra.lookup_doppler_lut_2d(lut, ranges, x32, y32))
    visible = want[:, 1] > -100.0
    assert visible.mean() > 0.8
    # float32 arithmetic on the GPU: the cell coordinate to ~1e-4 of a cell
    np.testing.assert_allclose(got[visible], want[visible], rtol=0.0, atol=2e-3)


def test_blackbody_reflection_keeps_its_tables():
    # the refactored 2-D builder gives the blackbody surface the same table as before
    got = rf.doppler_lut_2d_of_surface(("temperature", 5000.0), 6500.0)
    rho = rf.surface_reflectance_of(("temperature", 5000.0))
    generic = spectra.doppler_lut_2d_of(rho, 6500.0)
    visible = got > np.log(1e-200)
    assert np.max(np.abs(got - generic)[visible]) < 1e-9


# -- the scene file ----------------------------------------------------------------------


def _scene_file(tmp_path, material: str):
    text = f"""
[camera]
position = [0, 0, 5]
[[lights]]
direction = [0, 0, -1]
[[objects]]
shape = "cube"
[objects.material]
{material}
"""
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_color_field_linear_and_hex(tmp_path):
    scene = load_scene(_scene_file(tmp_path, "color = [0.1, 0.2, 0.3]"))
    assert scene.objects[0].material.color == (0.1, 0.2, 0.3)
    scene = load_scene(_scene_file(tmp_path, 'color = "#80FF00"'))
    want = (float(rf.srgb_decode(128 / 255)), 1.0, 0.0)
    assert scene.objects[0].material.color == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize(
    "material, message",
    [
        ("color = [1, 0, 0]\ntemperature = 3000", "not both"),
        ('color = "#12345"', "6 hex digits"),
        ("color = [1.5, 0, 0]", "[0, 1]"),
        ("color = [1, 0]", "[r, g, b]"),
        ('texture = "missing.png"', "texture file not found"),
        ('texture = "scene.toml"', "cannot read the texture image"),
    ],
)
def test_bad_material_colours_are_one_line_errors(tmp_path, material, message):
    with pytest.raises(SceneError) as err:
        load_scene(_scene_file(tmp_path, material))
    text = str(err.value)
    assert message in text and "objects[0].material" in text and "\n" not in text


def test_fast_twin_of_an_rgb_material_matches_the_spectral_reference():
    # physics.shading's table path (the shader's CPU twin) against the literal integral, for
    # an RGB material with a highlight and emission under two lights
    from terrell.physics.shading import received_phong_xyz, received_phong_xyz_fast

    rng = np.random.default_rng(5)
    n = 200
    eta = np.exp(rng.uniform(-1.0, 1.0, n))
    eta_light = np.exp(rng.uniform(-1.0, 1.0, (n, 2)))
    normal = rng.normal(size=(n, 3))
    view = rng.normal(size=(n, 3))
    view /= np.linalg.norm(view, axis=1, keepdims=True)
    light = rng.normal(size=(n, 2, 3))
    light /= np.linalg.norm(light, axis=2, keepdims=True)
    material = Material(color=(0.9, 0.6, 0.1), specular=0.4, shininess=10.0, emission=0.3)
    lights = [Light(temperature=6500.0), Light(temperature=4000.0, intensity=0.5)]
    args = (eta, normal, view, light, eta_light, material, lights)
    fast, exact = received_phong_xyz_fast(*args), received_phong_xyz(*args)
    white = received_phong_xyz(*args[:5], Material(color=(1.0, 1.0, 1.0)), lights)
    delta_e = _lab_delta_e(fast, exact, np.maximum(white, 1e-12))
    assert np.median(delta_e) < 0.05 and delta_e.max() < 1.0


def test_measured_and_classical_views_equal_the_seen_view_when_nothing_moves(gl):
    from terrell.scene.appearance import Effects

    scene = _cube_ahead(_matte((0.2, 0.5, 0.8)))
    # a turned cube, so that three faces show
    cube = SceneObject.builtin("cube", 2.0, position=(1.0, 0.5, -8.0), euler_deg=(20, 30, 0))
    cube.material = _matte((0.9, 0.6, 0.1))
    scene = scene.replace(objects=[cube])
    seen = gl.render(scene).image
    for view in ("measured", "classical"):
        other = gl.render(scene.replace(effects=Effects(view=view))).image
        assert np.abs(other - seen).max() < 2e-3, view


def test_deferred_shading_of_rgb_materials_equals_shading_in_the_draws(gl, monkeypatch, tmp_path):
    # A uniform RGB colour is deferred like a blackbody colour; a textured object in the same
    # frame is shaded in its draws (albedo.py) and leaves the others' records alone.
    from PIL import Image

    texture = tmp_path / "t.png"
    Image.fromarray(np.full((4, 4, 3), (90, 200, 60), dtype=np.uint8)).save(texture)
    sphere = SceneObject.builtin("sphere", 1.2, position=(-1.2, 0.0, -5.0))
    sphere.material = Material(color=(0.9, 0.3, 0.1), specular=0.8, shininess=30.0)
    mover = SceneObject.builtin("cube", 0.8, position=(1.2, 0.0, -5.0), velocity=(0.5, 0, 0))
    mover.material = Material(color=(0.1, 0.4, 0.9), emission=0.2)
    textured = SceneObject.builtin("cube", 0.6, position=(0.0, -1.2, -4.0))
    textured.material = Material(texture=str(texture))
    scene = Scene(
        image=ImageSettings(width=96, height=64, samples=4),
        camera=Camera.uniform(velocity=(0.3, 0.0, -0.8), time=0.3),
        lights=[Light(direction=np.array([-0.3, -1.0, -0.5]), temperature=5800.0)],
        objects=[sphere, mover, textured],
    )
    monkeypatch.setattr(gl, "vertex_shading_below_px", 0.0)
    monkeypatch.setattr(gl, "deferred_shading", False)
    in_draws = gl.render(scene).image
    monkeypatch.setattr(gl, "deferred_shading", True)
    deferred = gl.render(scene).image
    assert gl.last_frame_deferred == 2  # the sphere and the mover, not the textured cube
    scale = float(in_draws.max())
    assert scale > 0.05
    # as test_render's deferred test: the tessellation error of the draws' view vector
    assert np.abs(deferred - in_draws).max() < 3e-4 * scale  # measured 1.0e-5


# -- the reference white: a D65 light ----------------------------------------------------------

D65_LIGHT = Light(direction=np.array([0.0, 0.0, -1.0]), spectrum="D65")


@pytest.mark.parametrize("rgb", [*ALBEDOS, (1.0, 1.0, 1.0)])
def test_rgb_albedo_under_the_reference_white_renders_as_itself(gl, rgb):
    scene = _cube_ahead(_matte(rgb)).replace(lights=[D65_LIGHT])
    got = gl.render(scene).image[16, 16].astype(np.float64)
    np.testing.assert_allclose(got, rgb, atol=1e-3)


@pytest.mark.parametrize("moving", ["camera", "object"])
def test_doppler_shifted_rgb_albedo_under_d65_matches_the_spectral_integral(gl, moving):
    beta, rgb = 0.6, (0.2, 0.5, 0.8)
    eta = np.sqrt((1 + beta) / (1 - beta))
    if moving == "camera":
        scene = _cube_ahead(_matte(rgb), camera_velocity=(0, 0, -beta))
        eta_light = 1.0
    else:
        scene = _cube_ahead(_matte(rgb), velocity=(0.0, 0.0, beta), time=5.0)
        eta_light = (1 + beta) / np.sqrt(1 - beta**2)
    got = gl.render(scene.replace(lights=[D65_LIGHT])).image[16, 16].astype(np.float64)
    got_xyz = spectra.linear_srgb_to_xyz(got)
    d65 = rf.cie_d65_spectrum
    want = spectra.doppler_shifted_reflectance_xyz(
        rf.surface_reflectance_of(("rgb", rgb)), d65, eta, eta_light
    )
    white = spectra.doppler_shifted_reflectance_xyz(
        rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0))), d65, eta, eta_light
    )
    assert _lab_delta_e(got_xyz, want, white) <= 0.5


def test_d65_light_field(tmp_path):
    path = tmp_path / "scene.toml"
    base = '[camera]\n[[objects]]\nshape = "cube"\n[[lights]]\ndirection = [0, 0, -1]\n'
    path.write_text(base + 'spectrum = "D65"\n')
    assert load_scene(path).lights[0].spectrum == "D65"
    path.write_text(base + 'spectrum = "D50"\n')
    with pytest.raises(SceneError, match="lights.0..spectrum"):
        load_scene(path)
