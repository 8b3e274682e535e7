"""The sky: star field and environment map, aberrated and Doppler shifted (docs/sky.md)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from terrell.errors import SceneError
from terrell.physics import sky as ps
from terrell.physics import spectra
from terrell.physics.light import aberration_cos, doppler_factor_seen, world_direction_seen
from terrell.scene import Sky, loads_scene, read_sky_map
from terrell.scene.framing import frame_camera
from terrell.scene.sky import FAINTEST_FLUX, write_hdr

BETA = 0.9
#: GPU against the CPU reference: the 1-D Doppler table's error (2e-4, docs/colour.md) and
#: float32 arithmetic; absolute part relative to the brightest pixel.
GPU_RTOL = 2e-3
GPU_ATOL_OF_MAX = 1e-4


def _scene(sky: str, camera: str, size=(96, 72), samples=1, obj="position = [0, 0, 30]"):
    return loads_scene(
        f"[image]\nwidth = {size[0]}\nheight = {size[1]}\nsamples = {samples}\n"
        f"[camera]\n{camera}\n[[lights]]\ndirection = [0, -1, -1]\n"
        f"[[objects]]\nshape = 'cube'\n{obj}\n[sky]\n{sky}\n"
    )


def _render(gl, scene):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a sky in view: nothing to warn about
        return gl.render(scene)


# --- the star field ------------------------------------------------------------------------
def test_star_field_is_deterministic_and_realistic():
    a, b = ps.star_field(5000, seed=3), ps.star_field(5000, seed=3)
    np.testing.assert_array_equal(a.directions, b.directions)
    np.testing.assert_array_equal(a.fluxes, b.fluxes)
    c = ps.star_field(5000, seed=4)
    assert not np.allclose(a.directions, c.directions)
    np.testing.assert_allclose(np.linalg.norm(a.directions, axis=1), 1.0, rtol=1e-12)
    lo, hi = ps.STAR_TEMPERATURE_RANGE
    assert a.temperatures.min() >= lo and a.temperatures.max() <= hi
    # Most stars are sun-like, some cool red and some hot blue ones.
    assert 0.5 < np.mean((a.temperatures > 4000) & (a.temperatures < 10000)) < 0.95
    assert np.any(a.temperatures < 3600) and np.any(a.temperatures > 15000)
    # Fluxes: N(> F) ∝ F^-1.5 between F_min and 1e3 F_min (truncated power law).
    f_min = 2.0e-6
    for k in (3.0, 10.0, 100.0):
        want = (k**-1.5 - 1e3**-1.5) / (1.0 - 1e3**-1.5)
        got = np.mean(a.fluxes > k * f_min)
        assert abs(got - want) <= 5 * np.sqrt(want * (1 - want) / len(a))
    # Uniform on the sphere: each octant holds an eighth.
    octant = np.mean(np.all(a.directions > 0, axis=1))
    assert abs(octant - 1 / 8) <= 5 * np.sqrt(1 / 8 * 7 / 8 / len(a))


def test_solid_angle_aberration_is_one_over_eta_squared():
    # dΩ'/dΩ = d cos θ' / d cos θ (azimuth unchanged) = (1 - β²)/(1 + β cos θ)² = 1/η².
    c = np.linspace(-0.99, 0.99, 199)
    h = 1e-6
    derivative = (aberration_cos(c + h, BETA) - aberration_cos(c - h, BETA)) / (2 * h)
    eta = (1.0 + BETA * c) / np.sqrt(1.0 - BETA**2)
    np.testing.assert_allclose(derivative, 1.0 / eta**2, rtol=1e-7)


@pytest.mark.parametrize("half_angle", [10.0, 30.0, 60.0])
def test_star_counts_in_cones_follow_the_aberration_of_solid_angle(half_angle):
    # 400000 stars uniform in the world, seen from a camera at 0.9c: the count within θ' of
    # the direction of motion (and of the opposite one) is N (1 - cos θ)/2 with θ the
    # inverse-aberrated angle: 5 standard deviations of the binomial count.
    field = ps.star_field(400_000, seed=11)
    n = np.array([0.48, 0.6, -0.64])
    seen, _ = ps.seen_directions(field.directions, BETA * n)
    cos_seen = seen @ n
    c = np.cos(np.radians(half_angle))
    for sign in (1.0, -1.0):
        count = int(np.sum(sign * cos_seen >= c))
        p = ps.cone_fraction_seen(c, sign * BETA)
        sigma = np.sqrt(len(field) * p * (1 - p))
        assert abs(count - len(field) * p) <= 5 * sigma, (sign, count, len(field) * p)
        # ... and not the rest-frame count (the test can fail)
        p_rest = 0.5 * (1 - c)
        assert abs(count - len(field) * p_rest) > 20 * sigma
    # Density ahead / behind in small cones: η² ratio ((1 + β)/(1 - β))² = 361.
    small = np.cos(np.radians(10.0))
    ahead, behind = np.sum(cos_seen >= small), np.sum(-cos_seen >= small)
    ratio = ps.cone_fraction_seen(small, BETA) / ps.cone_fraction_seen(small, -BETA)
    assert ahead / behind == pytest.approx(ratio, rel=5 / np.sqrt(behind))
    assert 250 < ratio < 361


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_star_is_its_blackbody_at_eta_t(sign):
    field = ps.star_field(50, seed=2)
    eta = np.sqrt((1 + sign * BETA) / (1 - sign * BETA))  # seen straight ahead / behind
    xyz = ps.star_flux_xyz(field, np.full(len(field), eta))
    for i in range(len(field)):
        want = spectra.blackbody_xyz(field.temperatures[i], eta)
        np.testing.assert_allclose(
            spectra.xyz_to_xy(xyz[i]), spectra.xyz_to_xy(want), rtol=0, atol=1e-12
        )
        # flux: the disc's radiance at ηT over Ω/η²
        assert xyz[i][1] == pytest.approx(field.solid_angles[i] * want[1] / eta**2, rel=1e-12)
    np.testing.assert_allclose(
        field.solid_angles * ps.blackbody_luminance(field.temperatures), field.fluxes, rtol=1e-6
    )


def test_gpu_stars_match_the_cpu_splat(gl):
    # Stars only (the cube is behind the camera), at 0.9c, 1 and 4 samples: the image equals
    # the CPU reference pixel for pixel (away from the border, where a star whose centre is
    # outside the image is clipped by OpenGL).
    for samples in (1, 4):
        scene = _scene(
            "stars = true\nstar_count = 3000\nseed = 5\nstar_brightness = 2.0",
            "velocity = [0, 0, -0.9]\nforward = [0.6, 0, -0.8]",
            samples=samples,
        )
        got = _render(gl, scene).image.astype(np.float64)[1:-1, 1:-1]
        field = ps.star_field(3000, 5, 2.0 * FAINTEST_FLUX)
        want = ps.splat_stars(frame_camera(scene, None, None), field)[1:-1, 1:-1]
        assert np.count_nonzero(want.max(axis=-1) > 1e-3 * want.max()) > 200
        np.testing.assert_allclose(got, want, rtol=GPU_RTOL, atol=GPU_ATOL_OF_MAX * want.max())


def single_star_flux(gl, speed: float, effects=None):
    """One star (seed 8), the camera moving towards it with ``speed`` (away for < 0) and
    looking at it, 31 x 31 pixels: (the star, the XYZ flux its pixels sum to, with one
    pixel's solid angle 1/f_px² at the centre). Asserts that it is a sharp point."""
    field = ps.star_field(1, seed=8)
    k = field.directions[0]
    up = np.cross(k, [0.0, 0.0, 1.0])
    up /= np.linalg.norm(up)

    def vec(v):
        return [float(x) for x in v]

    camera = f"velocity = {vec(speed * k)}\nforward = {vec(k)}\nup = {vec(up)}\nfov_y = 40"
    scene = _scene("stars = true\nstar_count = 1\nseed = 8", camera, size=(31, 31))
    if effects is not None:
        scene = scene.replace(effects=effects)
    image = _render(gl, scene).image.astype(np.float64)
    cam = frame_camera(scene, None, None)
    assert np.count_nonzero(image.max(axis=-1)) <= 4  # a sharp point
    xyz = spectra.linear_srgb_to_xyz(image.reshape(-1, 3)).sum(axis=0)
    return field, xyz / (cam.focal * cam.height / 2.0) ** 2


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gpu_star_colour_is_its_blackbody_at_eta_t(gl, sign):
    # The pixels around the image centre hold the blackbody at ηT, η = sqrt((1 ± β)/(1 ∓ β)),
    # with the flux Ω Y(ηT)/η².
    field, flux = single_star_flux(gl, sign * BETA)
    eta = np.sqrt((1 + sign * BETA) / (1 - sign * BETA))
    want = spectra.blackbody_xyz(field.temperatures[0], eta)
    np.testing.assert_allclose(spectra.xyz_to_xy(flux), spectra.xyz_to_xy(want), atol=1e-3)
    assert flux[1] == pytest.approx(field.solid_angles[0] * want[1] / eta**2, rel=2e-3)


def test_stars_are_drawn_behind_objects(gl):
    camera = "velocity = [0, 0, -0.5]\nforward = [0, 0, -1]"
    near = "position = [0, 0, -3]\nsize = 2.0"
    with_sky = _render(gl, _scene("stars = true\nstar_count = 20000", camera, obj=near))
    plain = gl.render(_scene("stars = false", camera, obj=near), ids=True)
    covered = plain.object_ids >= 0
    inner = covered & np.roll(covered, 1, 0) & np.roll(covered, -1, 0)
    inner &= np.roll(covered, 1, 1) & np.roll(covered, -1, 1)
    assert inner.sum() > 500
    np.testing.assert_array_equal(with_sky.image[inner], plain.image[inner])
    assert np.count_nonzero(with_sky.image[~covered].max(axis=-1)) > 100


# --- the environment map -------------------------------------------------------------------
def test_map_model_gives_a_blackbody_texel_its_blackbody_at_eta_t():
    eta = np.array([0.0709, 0.229, 1.0, 4.36, 14.1])
    for t in (2500.0, 5000.0, 6500.0, 20000.0):
        xyz = spectra.blackbody_xyz(t) * 0.37
        temperature = ps.map_colour_temperature(np.tile(xyz, (len(eta), 1)))
        np.testing.assert_allclose(temperature, t, rtol=1e-4)
        got = ps.shifted_map_xyz(np.tile(xyz, (len(eta), 1)), temperature, eta)
        np.testing.assert_allclose(got, 0.37 * spectra.blackbody_xyz(t, eta), rtol=2e-3)


def _uniform_map(rgb, shape=(16, 32)):
    return np.broadcast_to(np.asarray(rgb, dtype=np.float32), (*shape, 3)).copy()


def test_gpu_uniform_map_is_shifted_per_pixel(gl):
    # A sky of one colour (a 5000 K blackbody's, luminance 0.5) seen at 0.9c: every pixel is
    # the texel's shift at the η of its direction (the CPU reference, pixel for pixel).
    rgb = spectra.xyz_to_linear_srgb(spectra.blackbody_xyz(5000.0)) * 0.5
    scene = _scene("", "velocity = [0.9, 0, 0]\nforward = [0.8, 0, -0.6]\nfov_y = 90")
    scene.sky = Sky(map_image=_uniform_map(rgb))
    got = _render(gl, scene).image.astype(np.float64)
    cam = frame_camera(scene, None, None)
    d = ps.pixel_directions(cam).reshape(-1, 3)
    eta = doppler_factor_seen(d, cam.velocity)
    xyz = np.tile(spectra.linear_srgb_to_xyz(rgb), (len(d), 1))
    want = spectra.xyz_to_linear_srgb(
        ps.shifted_map_xyz(xyz, ps.map_colour_temperature(xyz), eta)
    ).reshape(got.shape)
    y = want @ spectra.LINEAR_SRGB_TO_XYZ[1]
    assert y.max() / y.min() > 3  # the shift varies across the picture
    np.testing.assert_allclose(got, want, rtol=GPU_RTOL, atol=GPU_ATOL_OF_MAX * want.max())


@pytest.mark.parametrize("beta", [0.0, 0.5])
def test_gpu_map_horizon_is_aberrated(gl, beta):
    # Upper hemisphere (+y) lit, lower black. Looking along +x with 90° field, moving up at
    # β: the world horizon is seen at elevation asin(β) (cos θ' = β at θ = 90°).
    sky = np.zeros((32, 64, 3), dtype=np.float32)
    sky[:16] = 1.0
    scene = _scene("", f"velocity = [0, {beta}, 0]\nforward = [1, 0, 0]\nfov_y = 90")
    scene.sky = Sky(map_image=sky)
    image = _render(gl, scene).image
    height = image.shape[0]
    row = (1.0 - np.tan(np.arcsin(beta))) / 2.0 * height  # the horizon, rows from the top
    column = image[:, image.shape[1] // 2].max(axis=-1)
    lit = column > 1e-3
    assert np.all(lit[: int(row) - 2]) and not np.any(lit[int(row) + 3 :])
    # consistent with the CPU inverse aberration of those pixels' directions
    cam = frame_camera(scene, None, None)
    k = world_direction_seen(ps.pixel_directions(cam)[:, image.shape[1] // 2], cam.velocity)
    np.testing.assert_array_equal(lit[np.abs(k[:, 1]) > 0.05], k[np.abs(k[:, 1]) > 0.05, 1] > 0)


# --- files and scene fields ----------------------------------------------------------------
def _rle_hdr(rgbe: np.ndarray) -> bytes:
    """A new-style run-length encoded Radiance file (runs of equal bytes, else literals)."""
    h, w = rgbe.shape[:2]
    out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + f"-Y {h} +X {w}\n".encode())
    for y in range(h):
        out += bytes([2, 2, w >> 8, w & 255])
        for c in range(4):
            v = rgbe[y, :, c]
            x = 0
            while x < w:
                run = 1
                while x + run < w and run < 127 and v[x + run] == v[x]:
                    run += 1
                if run >= 3:
                    out += bytes([128 + run, int(v[x])])
                    x += run
                else:
                    n = min(128, w - x)
                    out += bytes([n]) + bytes(v[x : x + n].tolist())
                    x += n
    return bytes(out)


def test_hdr_files_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    rgb = rng.uniform(0.0, 1.0, (5, 40, 3)) * 10.0 ** rng.uniform(-3, 3, (5, 40, 1))
    rgb[0, :20] = 0.25  # a run
    write_hdr(tmp_path / "flat.hdr", rgb)
    flat = read_sky_map(tmp_path / "flat.hdr")
    assert flat.shape == (5, 40, 3) and flat.dtype == np.float32
    # RGBE: 8 bits of mantissa under the pixel's largest channel's exponent
    assert np.all(np.abs(flat - rgb) <= rgb.max(axis=-1, keepdims=True) / 128)
    # the same pixels run-length encoded
    raw = (tmp_path / "flat.hdr").read_bytes()
    rgbe = np.frombuffer(raw[raw.index(b"+X 40\n") + 6 :], np.uint8).reshape(5, 40, 4)
    (tmp_path / "rle.hdr").write_bytes(_rle_hdr(rgbe))
    np.testing.assert_array_equal(read_sky_map(tmp_path / "rle.hdr"), flat)


def test_png_map_is_decoded_to_linear(tmp_path):
    from PIL import Image

    Image.fromarray(np.full((4, 8, 3), 188, np.uint8)).save(tmp_path / "sky.png")
    np.testing.assert_allclose(read_sky_map(tmp_path / "sky.png"), 0.5029, atol=1e-3)


def test_sky_fields_in_the_scene_file(tmp_path):
    base = "[camera]\n[[objects]]\nshape = 'cube'\nposition = [0, 0, -4]\n"
    assert loads_scene(base).sky is None
    sky = loads_scene(base + "[sky]\n").sky
    assert sky.stars and sky.star_count == 4000 and sky.map_image is None
    write_hdr(tmp_path / "sky.hdr", np.ones((4, 8, 3)))
    (tmp_path / "s.toml").write_text(
        base + "[sky]\nmap = 'sky.hdr'\nmap_brightness = 2\nstars = true\nseed = 3\n"
    )
    from terrell.scene import load_scene

    sky = load_scene(tmp_path / "s.toml").sky
    assert sky.map == "sky.hdr" and sky.map_image.shape == (4, 8, 3) and sky.seed == 3
    assert Sky(map=str(tmp_path / "sky.hdr")).map_image.shape == (4, 8, 3)  # from Python
    for text, field, reason in [
        ("star_count = -1", "sky.star_count", "must be"),
        ("seed = 1.5", "sky.seed", "must be"),
        ("stars = 1", "sky.stars", "must be"),
        ("map = 'missing.hdr'", "sky.map", "cannot read sky map 'missing.hdr': file not found"),
        ("map = 'sky.tif'", "sky.map", "unsupported format '.tif'"),
        ("colour = 1", "sky.colour", "unknown field"),
    ]:
        with pytest.raises(SceneError) as err:
            loads_scene(base + "[sky]\n" + text + "\n")
        assert field in str(err.value) and reason in str(err.value)
        assert "\n" not in str(err.value)


def test_exr_map_with_openexr(tmp_path):
    openexr = pytest.importorskip("OpenEXR")  # optional: reading .exr needs it
    rgb = np.random.default_rng(0).uniform(0.0, 5.0, (6, 10, 3)).astype(np.float32)
    header = {"compression": openexr.ZIP_COMPRESSION, "type": openexr.scanlineimage}
    with openexr.File(header, {"RGB": rgb}) as exr:
        exr.write(str(tmp_path / "sky.exr"))
    np.testing.assert_array_equal(read_sky_map(tmp_path / "sky.exr"), rgb)


def test_plain_pipeline_shows_the_sky_at_rest(gl):
    # render_plain ignores the camera's velocity: its sky is the one seen at rest.
    sky = "stars = true\nstar_count = 3000"
    moving = gl.render_plain(_scene(sky, "velocity = [0, 0, -0.9]", obj="position = [0, 0, -4]"))
    at_rest = _render(gl, _scene(sky, "", obj="position = [0, 0, -4]"))
    assert np.count_nonzero(at_rest.image.max(axis=-1)) > 100
    np.testing.assert_allclose(moving.image, at_rest.image, rtol=1e-6, atol=1e-7)
