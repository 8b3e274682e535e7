"""The sky under the effect switches: doppler, searchlight and the measured/classical views
(docs/sky.md, docs/appearance.md)."""

from __future__ import annotations

import numpy as np
import pytest
from test_sky import single_star_flux

from terrell.physics import sky as ps
from terrell.physics import spectra
from terrell.physics.effects import measured_positions
from terrell.physics.light import doppler_factor_seen
from terrell.physics.motion import AtRest, FixedOrientation
from terrell.scene import Sky, loads_scene
from terrell.scene.appearance import Effects
from terrell.scene.framing import frame_camera
from terrell.scene.sky import FAINTEST_FLUX

BETA = 0.9
ETA_AHEAD = np.sqrt((1 + BETA) / (1 - BETA))
#: GPU against the CPU reference, as tests/test_sky.py (Doppler table and float32).
GPU_RTOL = 2e-3
GPU_ATOL_OF_MAX = 1e-4
SWITCHES = [
    Effects(doppler=False),
    Effects(searchlight=False),
    Effects(doppler=False, searchlight=False),
    Effects(view="measured"),
    Effects(view="classical"),
]


def _scene(camera: str, effects: Effects, size=(96, 72), sky="stars = true"):
    scene = loads_scene(
        f"[image]\nwidth = {size[0]}\nheight = {size[1]}\nsamples = 1\n"
        f"[camera]\n{camera}\n[[lights]]\ndirection = [0, -1, -1]\n"
        f"[[objects]]\nshape = 'cube'\nposition = [0, 0, 300]\n[sky]\n{sky}\n"
    )
    return scene.replace(effects=effects)


def _expected_flux(t: float, omega: float, effects: Effects) -> np.ndarray:
    """XYZ flux of a star of temperature t, disc Ω, straight ahead at 0.9c: the radiance
    switched as an emitter's (docs/appearance.md) over the solid angle Ω/η²; the measured and
    classical views: at rest (direction along the motion unchanged by the contraction)."""
    if effects.view != "seen":
        return omega * spectra.blackbody_xyz(t)
    eta = ETA_AHEAD
    rest, shifted = spectra.blackbody_xyz(t), spectra.blackbody_xyz(t, eta)
    if not effects.doppler:
        radiance = rest * (eta**4 if effects.searchlight else 1.0)
    else:
        radiance = shifted * (1.0 if effects.searchlight else rest[1] / shifted[1])
    return omega * radiance / eta**2


@pytest.mark.parametrize("effects", SWITCHES[:3])
def test_cpu_star_flux_under_the_colour_switches(effects):
    field = ps.star_field(20, seed=2)
    got = ps.star_flux_xyz(
        field, np.full(len(field), ETA_AHEAD), effects.doppler, effects.searchlight
    )
    for i in range(len(field)):
        want = _expected_flux(field.temperatures[i], field.solid_angles[i], effects)
        np.testing.assert_allclose(got[i], want, rtol=1e-9)
    # ... and not the exact picture (the test can fail)
    exact = ps.star_flux_xyz(field, np.full(len(field), ETA_AHEAD))
    assert not np.allclose(got, exact, rtol=1e-2)


@pytest.mark.parametrize("effects", SWITCHES)
def test_gpu_star_straight_ahead_under_each_switch(gl, effects):
    # One star, the camera flying towards it at 0.9c and looking at it: the pixels sum to the
    # flux of _expected_flux (chromaticity 1e-3, luminance 2e-3), a sharp point.
    field, flux = single_star_flux(gl, BETA, effects)
    want = _expected_flux(field.temperatures[0], field.solid_angles[0], effects)
    np.testing.assert_allclose(spectra.xyz_to_xy(flux), spectra.xyz_to_xy(want), atol=1e-3)
    assert flux[1] == pytest.approx(want[1], rel=2e-3)


@pytest.mark.parametrize("effects", SWITCHES)
def test_gpu_star_field_matches_the_cpu_splat_under_each_switch(gl, effects):
    scene = _scene(
        "velocity = [0, 0, -0.9]\nforward = [0.6, 0, -0.8]",
        effects,
        sky="stars = true\nstar_count = 3000\nseed = 5\nstar_brightness = 2.0",
    )
    got = gl.render(scene).image.astype(np.float64)[1:-1, 1:-1]
    field = ps.star_field(3000, 5, 2.0 * FAINTEST_FLUX)
    cam = frame_camera(scene, None, None)
    want = ps.splat_stars(cam, field, effects.doppler, effects.searchlight, effects.view)
    want = want[1:-1, 1:-1]
    assert np.count_nonzero(want.max(axis=-1) > 1e-3 * want.max()) > 100
    np.testing.assert_allclose(got, want, rtol=GPU_RTOL, atol=GPU_ATOL_OF_MAX * want.max())


def test_measured_directions_are_the_far_limit_of_measured_positions():
    # A point at rest in the world at distance R along k: its measured position's direction
    # tends to measured_directions(k) (exactly: it scales with R).
    k = ps.star_field(200, seed=4).directions
    beta = BETA * np.array([0.48, 0.6, -0.64])
    for radius in (1e3, 1e8):
        q = measured_positions(k * radius, AtRest(), FixedOrientation(), np.zeros(3), beta, 0.0)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        np.testing.assert_allclose(q, ps.measured_directions(k, beta), atol=1e-9)


@pytest.mark.parametrize("half_angle", [10.0, 30.0, 60.0])
def test_star_counts_in_a_cone_ahead_per_view(half_angle):
    # 400000 stars uniform in the world, camera at 0.9c: within θ of the direction of motion,
    # classical = the rest share (1 - cos θ)/2, seen = aberrated (crowded), measured =
    # contracted (sparser); each within 5 binomial standard deviations.
    field = ps.star_field(400_000, seed=11)
    n = np.array([0.48, 0.6, -0.64])
    c = np.cos(np.radians(half_angle))
    shares = {
        "classical": 0.5 * (1 - c),
        "seen": ps.cone_fraction_seen(c, BETA),
        "measured": ps.cone_fraction_measured(c, BETA),
    }
    for view, p in shares.items():
        d, eta = ps.sky_directions(field.directions, BETA * n, view)
        count = int(np.sum(d @ n >= c))
        sigma = np.sqrt(len(field) * p * (1 - p))
        assert abs(count - len(field) * p) <= 5 * sigma, (view, count, len(field) * p)
        if view != "seen":
            np.testing.assert_array_equal(eta, 1.0)
    assert shares["seen"] > 1.5 * shares["classical"] > 2.0 * shares["measured"]


@pytest.mark.parametrize("effects", SWITCHES)
def test_gpu_uniform_map_under_each_switch(gl, effects):
    # A sky of one colour (a 5000 K blackbody's, luminance 0.5) at 0.9c: every pixel equals
    # the CPU model with the switches; without the searchlight every pixel keeps its Y.
    rgb = spectra.xyz_to_linear_srgb(spectra.blackbody_xyz(5000.0)) * 0.5
    scene = _scene("velocity = [0.9, 0, 0]\nforward = [0.8, 0, -0.6]\nfov_y = 90", effects, sky="")
    scene.sky = Sky(map_image=np.broadcast_to(rgb.astype(np.float32), (16, 32, 3)).copy())
    got = gl.render(scene).image.astype(np.float64)
    cam = frame_camera(scene, None, None)
    d = ps.pixel_directions(cam).reshape(-1, 3)
    eta = doppler_factor_seen(d, cam.velocity) if effects.view == "seen" else np.ones(len(d))
    xyz = np.tile(spectra.linear_srgb_to_xyz(rgb), (len(d), 1))
    temperature = ps.map_colour_temperature(xyz)
    want_xyz = ps.shifted_map_xyz(xyz, temperature, eta, effects.doppler, effects.searchlight)
    want = spectra.xyz_to_linear_srgb(want_xyz).reshape(got.shape)
    np.testing.assert_allclose(got, want, rtol=GPU_RTOL, atol=GPU_ATOL_OF_MAX * want.max())
    if not effects.searchlight or effects.view != "seen":
        np.testing.assert_allclose(want_xyz[:, 1], xyz[:, 1], rtol=1e-9)
    if not effects.doppler or effects.view != "seen":
        np.testing.assert_allclose(spectra.xyz_to_xy(want_xyz), spectra.xyz_to_xy(xyz), atol=1e-9)
