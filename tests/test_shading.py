"""Tests of terrell.physics.shading: object-frame shading of moving objects (PAPER.md §4.3)."""

from __future__ import annotations

from decimal import Decimal, getcontext
from types import SimpleNamespace

import numpy as np
import pytest

from terrell.physics import shading as sh
from terrell.physics import spectra as sp
from terrell.physics.light import aberration_cos, doppler_factor_from_angle
from terrell.physics.lorentz import boost


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_velocities(rng, n, max_speed=0.99):
    direction = _unit(rng.normal(size=(n, 3)))
    return direction * rng.uniform(0.0, max_speed, size=(n, 1))


def _material(**kw):
    base = dict(
        temperature=5500.0, ambient=0.1, diffuse=0.8, specular=0.3, shininess=20.0, emission=0.0
    )
    base.update(kw)
    return SimpleNamespace(**base)


def _light(temperature=6500.0, intensity=1.0, direction=(0.0, -1.0, 0.0)):
    return SimpleNamespace(temperature=temperature, intensity=intensity, direction=_unit(direction))


def _energy(k, beta):
    """Photon energy in the frame moving with beta: the time part of L(beta) k."""
    return boost(k, beta)[..., 0]


# --- the Doppler factor object -> camera ------------------------------------------------------
def test_doppler_matches_boosted_photon_momentum():
    rng = np.random.default_rng(1)
    n = 400
    q = rng.normal(size=(n, 3)) * rng.uniform(0.1, 50.0, size=(n, 1))
    k = np.concatenate([np.ones((n, 1)), -_unit(q)], axis=1)  # (1, -q^), world frame
    beta_c, beta_o = _random_velocities(rng, n), _random_velocities(rng, n)
    got = sh.doppler_object_to_camera(q, beta_c, beta_o)
    want = np.array([_energy(k[i], beta_c[i]) / _energy(k[i], beta_o[i]) for i in range(n)])
    np.testing.assert_allclose(got, want, rtol=1e-12)
    # Shared (3,) velocities broadcast over the points.
    got = sh.doppler_object_to_camera(q, beta_c[0], beta_o[0])
    np.testing.assert_allclose(got, _energy(k, beta_c[0]) / _energy(k, beta_o[0]), rtol=1e-12)
    # Closed form gamma_c (1 + b_c.q^) / (gamma_o (1 + b_o.q^)).
    gc, go = (1.0 / np.sqrt(1.0 - np.sum(b * b, axis=1)) for b in (beta_c, beta_o))
    q_hat = _unit(q)
    closed = gc * (1.0 + np.sum(beta_c * q_hat, 1)) / (go * (1.0 + np.sum(beta_o * q_hat, 1)))
    np.testing.assert_allclose(sh.doppler_object_to_camera(q, beta_c, beta_o), closed, rtol=1e-9)


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99, 0.9999])
def test_doppler_object_approaching_and_receding_head_on(beta):
    q = np.array([[0.0, 0.0, -10.0], [3.0, 4.0, 0.0]])
    q_hat = _unit(q)
    static = np.zeros(3)
    towards = -beta * q_hat  # each row: moving straight at the camera
    approaching = sh.doppler_object_to_camera(q, static, towards)
    np.testing.assert_allclose(approaching, np.sqrt((1 + beta) / (1 - beta)), rtol=1e-12)
    receding = sh.doppler_object_to_camera(q, static, -towards)
    np.testing.assert_allclose(receding, np.sqrt((1 - beta) / (1 + beta)), rtol=1e-12)
    if beta == 0.99:
        # PAPER.md section 5: 14.107 ahead, 0.0709 behind.
        assert approaching[0] == pytest.approx(14.107, abs=5e-4)
        assert receding[0] == pytest.approx(0.0709, abs=5e-5)


def _photon_direction_in_frame(u, beta):
    k = boost(np.concatenate([[1.0], u]), beta)
    return k[1:] / k[0]


@pytest.mark.parametrize("beta", [0.3, 0.9, 0.999])
def test_doppler_depends_on_relative_motion_only(beta):
    # Camera moving -beta past a static object (world = object frame) and the same object
    # moving +beta past a static camera (world = camera frame): for the same photon the two
    # give the same eta. The photon's direction in the camera frame is the aberrated one.
    rng = np.random.default_rng(int(beta * 1000))
    v = np.array([beta, 0.0, 0.0])
    q_a = rng.normal(size=(50, 3)) * 5.0
    eta_a = sh.doppler_object_to_camera(q_a, -v, np.zeros(3))
    u_cam = np.array([_photon_direction_in_frame(u, -v) for u in -_unit(q_a)])
    eta_b = sh.doppler_object_to_camera(-u_cam * 3.0, np.zeros(3), v)
    np.testing.assert_allclose(eta_b, eta_a, rtol=1e-12)
    assert np.ptp(eta_a) > 0.1  # the rays do differ


def test_doppler_is_the_same_in_every_world_frame():
    # Re-describe the scene from a frame moving with w: photon directions aberrate and the
    # velocities compose relativistically; eta (a ratio of two observers' energies) is the same.
    rng = np.random.default_rng(5)
    n = 60
    q = rng.normal(size=(n, 3))
    beta_c, beta_o = _random_velocities(rng, n, 0.95), _random_velocities(rng, n, 0.95)
    eta = sh.doppler_object_to_camera(q, beta_c, beta_o)
    for w in (np.array([0.0, 0.7, 0.0]), np.array([-0.5, 0.3, 0.6])):
        u_w = np.array([_photon_direction_in_frame(u, w) for u in -_unit(q)])

        def velocity_in(beta, w=w):
            four = np.concatenate([np.ones((n, 1)), beta], axis=1)
            four = four / np.sqrt(1.0 - np.sum(beta * beta, axis=1, keepdims=True))
            moved = boost(four, w)
            return moved[:, 1:] / moved[:, :1]

        got = sh.doppler_object_to_camera(-u_w, velocity_in(beta_c), velocity_in(beta_o))
        np.testing.assert_allclose(got, eta, rtol=1e-11)


def _decimal_photon(u, beta):
    """(energy ratio, direction) of a photon along u in the frame moving with beta, 50 digits."""
    getcontext().prec = 50
    u = [Decimal(float(c)) for c in u]
    norm = sum(c * c for c in u).sqrt()
    u = [c / norm for c in u]
    beta = [Decimal(float(c)) for c in beta]
    b = sum(c * c for c in beta).sqrt()
    n = [c / b for c in beta]
    g = 1 / (1 - b * b).sqrt()
    nu = sum(a * c for a, c in zip(n, u, strict=True))
    t = g * (1 - b * nu)
    x = [uc + ((g - 1) * nu - g * b) * nc for uc, nc in zip(u, n, strict=True)]
    return t, [c / t for c in x]


@pytest.mark.parametrize("one_minus_b", [1e-6, 1e-10, 1e-13])
@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-3, 0.5, 3.0])
def test_no_cancellation_as_speed_approaches_one(one_minus_b, angle):
    # The object moves away from the camera along +x at b = 1 - one_minus_b; the photons it
    # sends to the camera travel along u = -q^, at `angle` from -x (nearly against the
    # motion: gamma_o (1 + b_o.q^) cancels naively) or, mirrored, nearly along it.
    b = 1.0 - one_minus_b
    for sign in (1.0, -1.0):
        beta_o = np.array([sign * b, 0.0, 0.0])
        q = np.array([[np.cos(angle), np.sin(angle), 0.0]]) * 4.0
        eta = sh.doppler_object_to_camera(q, np.zeros(3), beta_o)
        view, _, _ = sh.object_frame_vectors(q, beta_o, np.array([0.0, -1.0, 0.0]))
        energy, direction = _decimal_photon(-q[0], beta_o)
        assert eta[0] == pytest.approx(float(1 / energy), rel=1e-13)
        np.testing.assert_allclose(view[0], [float(c) for c in direction], rtol=0, atol=1e-14)
        assert np.linalg.norm(view[0]) == pytest.approx(1.0, abs=1e-14)


# --- view and light vectors in the object frame -----------------------------------------------
def test_object_frame_vectors_match_boosted_photons():
    rng = np.random.default_rng(2)
    n, n_lights = 100, 3
    q = rng.normal(size=(n, 3)) * 7.0
    beta_o = _random_velocities(rng, n)
    d_l = _unit(rng.normal(size=(n_lights, 3)))
    view, light, eta_l = sh.object_frame_vectors(q, beta_o, d_l * 2.0)  # normalised inside
    assert view.shape == (n, 3) and light.shape == (n, n_lights, 3) and eta_l.shape == (n, 3)
    for i in range(n):
        k = boost(np.concatenate([[1.0], -_unit(q[i])]), beta_o[i])
        np.testing.assert_allclose(view[i], k[1:] / k[0], rtol=0, atol=1e-13)
        for j in range(n_lights):
            kl = boost(np.concatenate([[1.0], d_l[j]]), beta_o[i])
            np.testing.assert_allclose(light[i, j], -kl[1:] / kl[0], rtol=0, atol=1e-13)
            # eta_L = gamma_o (1 - b_o.d_L)
            g = 1.0 / np.sqrt(1.0 - beta_o[i] @ beta_o[i])
            assert eta_l[i, j] == pytest.approx(g * (1.0 - beta_o[i] @ d_l[j]), rel=1e-12)
    np.testing.assert_allclose(np.linalg.norm(view, axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(light, axis=-1), 1.0, atol=1e-14)
    # One (3,) light direction and one (3,) velocity: (n, 3) and (n,).
    view1, light1, eta1 = sh.object_frame_vectors(q, beta_o[0], d_l[0])
    assert light1.shape == (n, 3) and eta1.shape == (n,)
    v_all, l_all, e_all = sh.object_frame_vectors(q, np.tile(beta_o[0], (n, 1)), d_l)
    np.testing.assert_allclose(view1, v_all, atol=1e-15)
    np.testing.assert_allclose(light1, l_all[:, 0], atol=1e-15)
    np.testing.assert_allclose(eta1, e_all[:, 0], rtol=1e-15)


def test_object_at_rest_sees_world_vectors_exactly():
    q = np.array([[1.0, 2.0, -3.0], [0.0, 0.0, 5.0]])
    d_l = _unit(np.array([[0.3, -1.0, 0.2], [1.0, 0.0, 0.0]]))
    view, light, eta_l = sh.object_frame_vectors(q, np.zeros(3), d_l)
    np.testing.assert_array_equal(view, -_unit(q))
    np.testing.assert_array_equal(light, np.broadcast_to(-d_l, (2, 2, 3)))
    np.testing.assert_array_equal(eta_l, 1.0)


@pytest.mark.parametrize("theta_deg", [0.0, 30.0, 90.0, 120.0, 179.0])
@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
def test_light_direction_aberrates_into_the_object_frame(theta_deg, beta):
    # The object moves along +x; the light source lies at theta from +x (the to-light
    # vector in the world frame), so the light travels along d_L = -(cos, sin, 0). The
    # moving object sees the source at cos theta' = (cos theta + beta)/(1 + beta cos theta),
    # i.e. shifted forwards, with eta_L = gamma (1 + beta cos theta).
    th = np.radians(theta_deg)
    to_light = np.array([np.cos(th), np.sin(th), 0.0])
    _, light, eta_l = sh.object_frame_vectors(
        np.array([[0.0, 0.0, -5.0]]), np.array([beta, 0.0, 0.0]), -to_light
    )
    assert light[0, 0] == pytest.approx(aberration_cos(np.cos(th), beta), abs=1e-14)
    assert light[0, 2] == 0.0 and (light[0, 1] >= 0.0)
    assert eta_l[0] == pytest.approx(doppler_factor_from_angle(np.cos(th), beta), rel=1e-13)
    if theta_deg == 90.0 and beta == 0.9:
        assert np.degrees(np.arccos(light[0, 0])) == pytest.approx(25.84, abs=0.005)


# --- the light's spectrum in the object frame -------------------------------------------------
@pytest.mark.parametrize("eta_l", [0.05, 0.3, 1.0, 4.0, 20.0])
@pytest.mark.parametrize("temperature", [2000.0, 6500.0])
def test_plane_wave_flux_scales_as_eta_light_squared(eta_l, temperature):
    lam = np.geomspace(1.0, 1e7, 40001)  # nm, wide enough for every case here
    irradiance = sh.object_frame_irradiance(lam, temperature, 1.0, eta_l)
    with np.errstate(under="ignore"):
        f = irradiance * lam  # trapezoid rule in ln(lambda) (uniform steps)
        total = np.log(lam[1] / lam[0]) * (f.sum() - 0.5 * (f[0] + f[-1]))
    # World frame: integral of B over wavelength = sigma T^4 / pi (SI per m; 1e9 per nm).
    world = sp.STEFAN_BOLTZMANN * temperature**4 / np.pi * 1e9 / sp.RADIANCE_UNIT
    assert total == pytest.approx(eta_l**2 * world, rel=1e-6)
    # Pointwise: eta_L^3 B(eta_L lambda, T) = eta_L^-2 B(lambda, eta_L T).
    lam_v = np.linspace(360.0, 830.0, 48)
    np.testing.assert_allclose(
        sh.object_frame_irradiance(lam_v, temperature, 2.5, eta_l),
        2.5 * sp.blackbody_spectrum(lam_v, eta_l * temperature) / eta_l**2,
        rtol=1e-12,
    )


def test_specular_term_is_the_light_table_at_eta_times_eta_light():
    # eta^5 eta_L^3 sum cmf B(eta_L eta l') = eta_L^-2 XYZ_light(eta eta_L): no new table.
    eta = np.array([0.05, 0.4, 1.0, 3.0, 40.0])
    eta_l = np.array([0.1, 2.0, 1.0, 0.3, 15.0])
    material = _material(ambient=0.0, diffuse=0.0, specular=1.0, shininess=0.0)
    light = _light(temperature=4500.0, intensity=1.0)
    n = eta.size
    normal = np.tile([0.0, 0.0, 1.0], (n, 1))
    got = sh.received_phong_xyz(eta, normal, normal, normal, eta_l, material, [light])
    want = sp.doppler_shifted_xyz(sp.light_spectrum(4500.0), eta * eta_l) / eta_l[:, None] ** 2
    np.testing.assert_allclose(got, want, rtol=1e-12)


# --- Phong -----------------------------------------------------------------------------------
def test_phong_geometry_is_the_shaders():
    normal = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    view = _unit(np.array([[0.0, 0.6, 0.8], [0.0, 0.6, 0.8], [0.0, 0.0, 1.0]]))
    light = _unit(np.array([[[0.0, -0.6, 0.8], [0.0, 0.0, -1.0]]] * 3))
    material = _material(ambient=0.1, diffuse=0.5, specular=0.7, shininess=3.0)
    diffuse, specular = sh.phong_geometry(normal, view, light, material)
    # Point 0: mirror direction of the first light is exactly the view vector.
    assert diffuse[0, 0] == pytest.approx(0.1 + 0.5 * 0.8)
    assert specular[0, 0] == pytest.approx(0.7)
    # Light from behind the surface: ambient only, no highlight.
    assert diffuse[0, 1] == pytest.approx(0.1) and specular[0, 1] == 0.0
    # Point 1 is seen from behind: the normal is flipped to face the camera (as point 0).
    np.testing.assert_allclose(diffuse[1], diffuse[0])
    np.testing.assert_allclose(specular[1], specular[0])
    # Point 2: r.v = cos of the angle between the reflected light and the view.
    r = 2 * 0.8 * np.array([0.0, 0.0, 1.0]) - light[2, 0]
    assert specular[2, 0] == pytest.approx(0.7 * (r @ view[2]) ** 3.0)
    # shininess 0: the lobe is 1 wherever n.l > 0.
    _, flat = sh.phong_geometry(normal, view, light, _material(specular=0.7, shininess=0.0))
    np.testing.assert_allclose(flat, [[0.7, 0.0]] * 3)


def _world_phong_xyz(eta, normal, to_camera, to_light, material, lights):
    """Today's world-frame shading (surface.frag.glsl), written out point by point."""
    out = np.zeros((eta.size, 3))
    for i in range(eta.size):
        nrm = _unit(normal[i])
        v = to_camera[i]
        if nrm @ v < 0.0:
            nrm = -nrm
        for light, lv in zip(lights, to_light, strict=True):
            ndl = nrm @ lv
            diff = material.ambient + material.diffuse * max(ndl, 0.0)
            spec = 0.0
            if ndl > 0.0:
                rdv = max((2 * ndl * nrm - lv) @ v, 0.0)
                spec = material.specular * rdv**material.shininess
            refl = sp.doppler_shifted_xyz(
                sp.reflected_spectrum(material.temperature, light.temperature), eta[i]
            )
            direct = sp.doppler_shifted_xyz(sp.light_spectrum(light.temperature), eta[i])
            out[i] += light.intensity * (diff * refl + spec * direct)
        out[i] += material.emission * sp.blackbody_xyz(material.temperature, eta[i])
    return out


@pytest.mark.parametrize("fast", [False, True])
def test_static_object_reduces_to_world_frame_shading(fast):
    # beta_o = 0: object frame = world frame; with a moving camera the result is today's
    # world-frame Phong shifted by the camera's eta.
    rng = np.random.default_rng(11)
    n = 40
    q = rng.normal(size=(n, 3)) * 6.0
    normal = _unit(rng.normal(size=(n, 3)))
    beta_c = np.array([0.3, -0.5, 0.6])
    material = _material(temperature=4200.0, emission=0.3)
    lights = [
        _light(6500.0, 1.0, (0.2, -1.0, 0.1)),
        _light(3000.0, 0.7, (-1.0, -0.2, 0.5)),
    ]
    got = sh.shade_points(q, beta_c, np.zeros(3), normal, material, lights, fast=fast)
    eta = sh.doppler_object_to_camera(q, beta_c, np.zeros(3))
    to_light = [-lt.direction for lt in lights]
    want = _world_phong_xyz(eta, normal, -_unit(q), to_light, material, lights)
    # The brute-force path is the same integral (1e-12); the tables add their error.
    np.testing.assert_allclose(got, want, rtol=3e-3 if fast else 1e-12)
    assert np.ptp(eta) > 0.5


def test_fast_twin_matches_the_spectral_reference():
    rng = np.random.default_rng(4)
    n = 300
    eta = np.exp(rng.uniform(np.log(1e-2), np.log(1e2), n))
    eta_l = np.exp(rng.uniform(np.log(0.05), np.log(20.0), (n, 2)))
    normal = _unit(rng.normal(size=(n, 3)))
    view = _unit(rng.normal(size=(n, 3)))
    light = _unit(rng.normal(size=(n, 2, 3)))
    lights = [_light(6500.0, 1.0), _light(2500.0, 2.0)]
    for material in (
        _material(temperature=5500.0, emission=0.0),
        _material(temperature=1500.0, specular=0.0, emission=0.5),
        _material(temperature=20000.0, ambient=0.0, diffuse=0.0, specular=1.0, shininess=5.0),
    ):
        ref = sh.received_phong_xyz(eta, normal, view, light, eta_l, material, lights)
        got = sh.received_phong_xyz_fast(eta, normal, view, light, eta_l, material, lights)
        visible = ref > 1e-12
        assert visible.mean() > 0.3
        rel = np.abs(got - ref)[visible] / ref[visible]
        assert rel.max() < 4.1e-3  # the 2-D table's bound; the 1-D tables are tighter
        assert np.all(got >= 0.0)


def test_single_light_shapes_and_scene_model_objects():
    from terrell.scene.model import Light, Material

    material = Material(temperature=5000.0, emission=0.2)
    light = Light(direction=np.array([0.0, -1.0, -1.0]), temperature=6000.0, intensity=1.5)
    q = np.array([[0.0, 0.0, -5.0], [2.0, 1.0, -4.0]])
    beta_o = np.array([0.6, 0.0, 0.0])
    normal = _unit(np.array([[0.0, 0.3, 1.0], [0.2, 0.8, 0.5]]))
    eta = sh.doppler_object_to_camera(q, np.zeros(3), beta_o)
    view, light_obj, eta_l = sh.object_frame_vectors(q, beta_o, light.direction)
    one = sh.received_phong_xyz(eta, normal, view, light_obj, eta_l, material, [light])
    assert one.shape == (2, 3) and np.all(one > 0.0)
    both = sh.shade_points(q, np.zeros(3), beta_o, normal, material, [light], fast=False)
    np.testing.assert_allclose(both, one, rtol=1e-14)
    fast = sh.shade_points(q, np.zeros(3), beta_o, normal, material, [light])
    np.testing.assert_allclose(fast, one, rtol=3e-3)
    # No lights: only the emission remains.
    alone = sh.shade_points(q, np.zeros(3), beta_o, normal, material, [], fast=False)
    np.testing.assert_allclose(alone, 0.2 * sp.blackbody_xyz(5000.0, eta), rtol=1e-12)


# --- the paper's figures 9 and 13 ----------------------------------------------------------
def test_moving_sphere_and_moving_camera_agree_in_eta_but_not_in_shading():
    """Figure 9 (camera at -beta past a static sphere) vs figure 13 (sphere at +beta past a
    static camera): the same relative motion, so the same eta for the same photon, and even
    the same view vector in the sphere's frame; but the light rests in the world frame, which
    is the sphere's frame in one case and the camera's in the other, so the sphere is lit by a
    different (aberrated, Doppler-shifted) light and its diffuse shading differs."""
    beta = 0.9
    v = np.array([beta, 0.0, 0.0])
    material = _material(ambient=0.0, diffuse=1.0, specular=0.0, temperature=5500.0)
    light = _light(6500.0, 1.0, (0.3, -1.0, -0.4))
    rng = np.random.default_rng(9)
    q_a = rng.normal(size=(30, 3)) * 4.0
    q_a[:, 2] = -np.abs(q_a[:, 2]) - 3.0
    to_camera = -_unit(q_a)  # object-frame (= world A) view vectors
    normal = _unit(to_camera + rng.normal(size=(30, 3)) * 0.4)
    # A: world = sphere = light frame; the camera moves with -beta.
    eta_a = sh.doppler_object_to_camera(q_a, -v, np.zeros(3))
    view_a, light_a, eta_la = sh.object_frame_vectors(q_a, np.zeros(3), light.direction)
    xyz_a = sh.received_phong_xyz(eta_a, normal, view_a, light_a, eta_la, material, [light])
    # B: world = camera = light frame; the same photons, seen from the camera frame of A.
    q_b = -np.array([_photon_direction_in_frame(u, -v) for u in to_camera]) * 5.0
    eta_b = sh.doppler_object_to_camera(q_b, np.zeros(3), v)
    view_b, light_b, eta_lb = sh.object_frame_vectors(q_b, v, light.direction)
    xyz_b = sh.received_phong_xyz(eta_b, normal, view_b, light_b, eta_lb, material, [light])

    np.testing.assert_allclose(eta_b, eta_a, rtol=1e-12)
    np.testing.assert_allclose(view_b, view_a, atol=1e-13)
    np.testing.assert_array_equal(eta_la, 1.0)
    g = 1.0 / np.sqrt(1.0 - beta**2)
    np.testing.assert_allclose(eta_lb, g * (1.0 - beta * light.direction[0]), rtol=1e-13)
    # The light comes from elsewhere and is bluer and brighter: the diffuse terms differ.
    assert np.max(np.abs(light_b - light_a)) > 0.3
    lit = (xyz_a[:, 1] > 1e-6) & (xyz_b[:, 1] > 1e-6)
    assert lit.sum() >= 10
    ratio = xyz_b[lit, 1] / xyz_a[lit, 1]
    assert np.median(np.abs(ratio - 1.0)) > 0.2
    xy_a, xy_b = sp.xyz_to_xy(xyz_a[lit]), sp.xyz_to_xy(xyz_b[lit])
    assert np.all(np.linalg.norm(xy_b - xy_a, axis=1) > 0.005)


# --- robustness -------------------------------------------------------------------------------
def test_extreme_speeds_stay_finite_and_quiet():
    q = np.array([[0.0, 0.0, -5.0], [0.0, 0.0, 5.0], [5.0, 0.0, 0.0], [1.0, 1e-9, 0.0]])
    beta = np.array([0.0, 0.0, 0.999999])
    eta = sh.doppler_object_to_camera(q, -beta, beta)
    assert np.all(np.isfinite(eta)) and np.all(eta > 0.0)
    view, light, eta_l = sh.object_frame_vectors(q, beta, np.array([0.0, 0.0, -1.0]))
    assert np.all(np.isfinite(view)) and np.all(np.isfinite(light))
    np.testing.assert_allclose(np.linalg.norm(view, axis=1), 1.0, atol=1e-14)
    normal = np.tile([0.0, 1.0, 0.0], (4, 1))
    xyz = sh.received_phong_xyz_fast(eta, normal, view, light, eta_l, _material(), [_light()])
    assert np.all(np.isfinite(xyz)) and np.all(xyz >= 0.0)


def test_validation():
    q = np.array([[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="speed"):
        sh.doppler_object_to_camera(q, np.array([1.0, 0.0, 0.0]), np.zeros(3))
    with pytest.raises(ValueError, match="non-zero"):
        sh.doppler_object_to_camera(np.zeros((1, 3)), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        sh.object_frame_vectors(np.zeros(3), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match="beta_object"):
        sh.object_frame_vectors(q, np.zeros((2, 3)), np.ones(3))
    nrm = np.array([[0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="light_obj"):
        sh.received_phong_xyz(np.ones(1), nrm, nrm, nrm, np.ones(1), _material(), [])
    with pytest.raises(ValueError, match="eta must"):
        sh.received_phong_xyz(np.zeros(1), nrm, nrm, nrm, np.ones(1), _material(), [_light()])
    with pytest.raises(ValueError, match="eta_light"):
        sh.received_phong_xyz(np.ones(1), nrm, nrm, nrm, -np.ones(1), _material(), [_light()])
