"""The reference ray tracer against exact facts (PAPER.md §5) and against itself.

No OpenGL here: these tests hold the ground truth to physics, so that tests/test_compare.py
can hold the rasterizer to the ground truth.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from raycast import hit_distance_box, world_ray_directions

from terrell.physics import spectra
from terrell.reference import MeshIntersector, camera_rays, trace, trace_rays, world_rays
from terrell.reference.shading import phong_world, shade_static
from terrell.scene.framing import frame_camera
from terrell.scene.meshes import cube, uv_sphere
from terrell.scene.model import Camera, ImageSettings, Light, Material, Scene, SceneObject

EMITTER = Material(temperature=6500.0, ambient=0.0, diffuse=0.0, specular=0.0, emission=1.0)
#: A finely faceted sphere: its silhouette is within ~1.5e-4 (relative) of a true sphere's.
FINE_SPHERE = uv_sphere(1.0, 256, 128)


def _scene(objects, camera, size=(64, 48), lights=()):
    return Scene(
        image=ImageSettings(width=size[0], height=size[1]),
        camera=camera,
        lights=list(lights),
        objects=list(objects),
    )


def _sphere(position, radius=1.0, material=EMITTER, **kw):
    mesh = FINE_SPHERE.scaled(radius) if radius != 1.0 else FINE_SPHERE
    return SceneObject(mesh=mesh, position=np.asarray(position, float), material=material, **kw)


def _boundary_angles(scene, axis, e1, e2, phis, lo, hi, iterations=48):
    """Angle from ``axis`` (camera frame, inside the object) to the object's outline.

    Bisection along the great circles from ``axis`` towards cos φ e1 + sin φ e2, between
    ``lo`` (inside) and ``hi`` (outside). Returns (angles (m,), outline directions (m, 3)).
    """
    cam = frame_camera(scene)
    phis = np.asarray(phis, dtype=float)
    side = np.cos(phis)[:, None] * e1 + np.sin(phis)[:, None] * e2
    a = np.full(len(phis), float(lo))
    b = np.full(len(phis), float(hi))

    def dirs(psi):
        return np.cos(psi)[:, None] * axis + np.sin(psi)[:, None] * side

    for _ in range(iterations):
        mid = 0.5 * (a + b)
        hit = trace_rays(scene, cam, world_rays(cam, dirs(mid)), shade=False).object_ids >= 0
        a = np.where(hit, mid, a)
        b = np.where(hit, b, mid)
    psi = 0.5 * (a + b)
    return psi, dirs(psi)


# --------------------------------------------------------------------------------------------
# the ray engine and the camera rays
# --------------------------------------------------------------------------------------------


def test_embree_and_brute_force_agree():
    rng = np.random.default_rng(1)
    verts = rng.normal(size=(300, 3))
    tris = rng.integers(0, 300, size=(200, 3))
    tris = tris[
        (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    ]
    origins = rng.normal(size=(2000, 3)) * 4.0
    dirs = rng.normal(size=(2000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    a = MeshIntersector(verts, tris, "embree").intersect(origins, dirs)
    b = MeshIntersector(verts, tris, "numpy").intersect(origins, dirs)
    assert a.hit.sum() > 100
    # float32 traversal may pick another triangle only for rays grazing an edge.
    same = a.triangle == b.triangle
    assert same.mean() > 0.995
    both = same & a.hit
    np.testing.assert_allclose(a.distance[both], b.distance[both], rtol=1e-12)
    np.testing.assert_allclose(a.u[both], b.u[both], atol=1e-12)


def test_t_min_and_t_max_bound_the_search():
    eng = MeshIntersector(cube(2.0).positions, cube(2.0).triangles, "embree")
    o = np.array([[0.0, 0.0, 5.0]] * 3)
    d = np.array([[0.0, 0.0, -1.0]] * 3)
    h = eng.intersect(o, d, t_min=np.array([0.0, 4.5, 0.0]), t_max=np.array([np.inf, 9.0, 3.0]))
    np.testing.assert_allclose(h.distance[:2], [4.0, 6.0], rtol=1e-14)  # front, back face
    assert h.triangle[2] == -1


def test_camera_rays_at_rest_follow_the_image_convention():
    cam = frame_camera(_scene([_sphere((0, 0, -5))], Camera.uniform(fov_y=60.0), (4, 2)))
    rays = camera_rays(cam)
    d = rays.world_dirs.reshape(2, 4, 3)
    assert d[0, 0, 0] < 0 and d[0, 0, 1] > 0  # top-left pixel looks left and up
    assert d[1, 3, 0] > 0 and d[1, 3, 1] < 0  # bottom-right looks right and down
    np.testing.assert_allclose(rays.eta_world, 1.0, rtol=1e-15)
    np.testing.assert_allclose(d, world_ray_directions(cam), atol=1e-15)


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
def test_world_rays_obey_the_aberration_formula(beta):
    cam = frame_camera(_scene([_sphere((0, 0, -5))], Camera.uniform(velocity=(beta, 0, 0))))
    theta_cam = np.radians([5.0, 30.0, 90.0, 150.0, 175.0])
    D = np.stack([np.cos(theta_cam), np.sin(theta_cam), 0 * theta_cam], axis=1)
    rays = world_rays(cam, D)
    cos_world = rays.world_dirs[:, 0]
    # cos θ' = (cos θ + β)/(1 + β cos θ), θ the world angle, θ' the camera's.
    np.testing.assert_allclose((cos_world + beta) / (1 + beta * cos_world), D[:, 0], atol=1e-13)
    g = 1 / math.sqrt(1 - beta * beta)
    np.testing.assert_allclose(rays.eta_world, g * (1 + beta * cos_world), rtol=1e-12)


# --------------------------------------------------------------------------------------------
# PAPER.md §5
# --------------------------------------------------------------------------------------------


def test_sphere_ahead_has_the_penrose_terrell_angular_radius():
    beta = 0.9
    camera = Camera.uniform(velocity=(0.0, 0.0, -beta), fov_y=30.0)
    scene = _scene([_sphere((0.0, 0.0, -10.0))], camera)
    alpha = math.asin(1.0 / 10.0)  # world frame, from the camera event
    want = 2 * math.atan(math.sqrt((1 - beta) / (1 + beta)) * math.tan(alpha / 2))
    phis = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    axis, e1, e2 = np.array([0, 0, -1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    psi, _ = _boundary_angles(scene, axis, e1, e2, phis, 0.0, 3 * want)
    np.testing.assert_allclose(psi, want, rtol=4e-4)
    assert abs(want / alpha - 0.2294) < 1e-3  # it is really contracted (no-aberration: 1)


def test_off_axis_sphere_outline_is_a_circle_on_the_direction_sphere():
    beta = 0.9
    theta = np.radians(60.0)
    centre = 10.0 * np.array([math.cos(theta), 0.0, -math.sin(theta)])
    camera = Camera.uniform(velocity=(beta, 0.0, 0.0), forward=(1, 0, -1), fov_y=60.0)
    scene = _scene([_sphere(centre)], camera)
    # The aberrated direction of the centre is inside the apparent disc.
    cos_c = (math.cos(theta) + beta) / (1 + beta * math.cos(theta))
    axis = np.array([cos_c, 0.0, -math.sqrt(1 - cos_c**2)])
    e1 = np.array([0.0, 1.0, 0.0])
    e2 = np.cross(axis, e1)
    phis = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    psi, pts = _boundary_angles(scene, axis, e1, e2, phis, 0.0, 0.3)
    assert np.ptp(psi) > 0.02 * psi.mean()  # not a circle around the aberrated centre...
    mean = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - mean)
    k = vt[2]
    residual = np.abs((pts - mean) @ k)
    assert residual.max() < 3e-4 * psi.mean()  # ...but a circle k·D = const on the sphere
    # ...and not one on a flat image plane facing the aberrated centre (it is an ellipse).
    img = pts / (pts @ axis)[:, None]
    r_img = np.linalg.norm(img - img.mean(axis=0), axis=1)
    assert np.ptp(r_img) > 1e-3 * r_img.mean()


@pytest.mark.parametrize("beta, want_deg", [(0.9, 25.84), (0.99, 8.11)])
def test_small_sphere_at_90_degrees_appears_at_the_aberration_angle(beta, want_deg):
    r, dist = 0.05, 10.0
    camera = Camera.uniform(velocity=(beta, 0.0, 0.0), fov_y=10.0)
    scene = _scene([_sphere((0.0, 0.0, -dist), radius=r)], camera)
    alpha = math.asin(r / dist)
    edges_world = np.array([math.pi / 2 - alpha, math.pi / 2 + alpha])
    cos_cam = (np.cos(edges_world) + beta) / (1 + beta * np.cos(edges_world))
    want_edges = np.arccos(cos_cam)
    centre = math.acos(beta)  # cos θ' = β at θ = 90°

    # In the plane of motion, camera directions (cos θ', 0, −sin θ').
    def along(thetas):
        return np.stack([np.cos(thetas), 0 * thetas, -np.sin(thetas)], axis=1)

    cam = frame_camera(scene)
    lo = np.array([centre, centre])
    hi = np.array([want_edges[0] - 0.05, want_edges[1] + 0.05])
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        hit = trace_rays(scene, cam, world_rays(cam, along(mid)), shade=False).object_ids >= 0
        lo, hi = np.where(hit, mid, lo), np.where(hit, hi, mid)
    got = 0.5 * (lo + hi)
    np.testing.assert_allclose(got, want_edges, atol=2e-6)
    assert abs(math.degrees(got.mean()) - want_deg) < 0.01


@pytest.mark.parametrize("beta", [0.5, -0.5, 0.99, -0.99])
def test_doppler_colour_of_an_emitter_is_the_blackbody_at_eta_t(beta):
    # Camera moving along −z (towards the emitter) for β > 0, away from it for β < 0.
    camera = Camera.uniform(velocity=(0.0, 0.0, -beta), fov_y=20.0)
    box = SceneObject(mesh=cube(1.0), position=np.array([0.0, 0.0, -5.0]), material=EMITTER)
    scene = _scene([box], camera, size=(9, 7))
    ref = trace(scene)
    eta = math.sqrt((1 + beta) / (1 - beta))  # ahead: γ(1 + β)
    assert ref.object_ids[3, 4] == 0
    assert ref.eta[3, 4] == pytest.approx(eta, rel=1e-12)
    want = spectra.xyz_to_linear_srgb(spectra.blackbody_xyz(6500.0 * eta))
    np.testing.assert_allclose(ref.image[3, 4], want, rtol=1e-9, atol=1e-300)


def test_static_box_matches_the_analytic_ray_cast_at_speed():
    camera = Camera.uniform(velocity=(0.6, 0.3, -0.5), forward=(0.3, -0.2, -1.0), fov_y=70.0)
    rot = np.array([[0.8, 0.0, 0.6], [0.0, 1.0, 0.0], [-0.6, 0.0, 0.8]])
    box = SceneObject(mesh=cube(3.0), position=np.array([0.5, -0.3, -5.0]), rotation=rot)
    scene = _scene([box], camera, size=(80, 60))
    ref = trace(scene)
    cam = ref.camera
    t = hit_distance_box(cam.position, world_ray_directions(cam), box.position, rot, 1.5)
    hit = np.isfinite(t)
    assert hit.sum() > 150
    assert np.sum(hit != (ref.object_ids == 0)) <= 1  # a pixel centre on an edge at most
    both = hit & (ref.object_ids == 0)
    np.testing.assert_allclose(ref.depth[both], t[both], rtol=1e-11)


def test_depth_is_the_light_travel_time_and_near_plane_clips():
    camera = Camera.uniform(velocity=(0.0, 0.0, -0.8), fov_y=20.0, near=0.01)
    box = SceneObject(mesh=cube(1.0), position=np.array([0.0, 0.0, -3.0]), material=EMITTER)
    ref = trace(_scene([box], camera, size=(5, 5)))
    assert ref.depth[2, 2] == pytest.approx(2.5, rel=1e-13)  # front face at z = −2.5, t̂ = 0
    # The camera-frame depth of the front face is λ η = 2.5 · 3 = 7.5, of the back 10.5.
    near = dataclasses.replace(camera, near=9.0)
    ref = trace(_scene([box], near, size=(5, 5)))
    assert ref.object_ids[2, 2] == 0 and ref.depth[2, 2] == pytest.approx(3.5, rel=1e-13)


# --------------------------------------------------------------------------------------------
# shading
# --------------------------------------------------------------------------------------------


def test_phong_matches_the_fragment_stage_definitions():
    mat = Material(ambient=0.1, diffuse=0.7, specular=0.4, shininess=8.0)
    n = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, -1.0]])  # the second is seen from behind
    v = np.array([[0.0, 0.6, 0.8], [0.0, 0.6, 0.8]])
    lt = np.array([[0.0, -0.6, 0.8]])
    dif, spec = phong_world(n, v, lt, mat)
    np.testing.assert_allclose(dif[:, 0], 0.1 + 0.7 * 0.8)
    np.testing.assert_allclose(spec[:, 0], 0.4 * 1.0**8)  # mirror direction = v


def test_static_shading_equals_the_rest_frame_shading_at_rest():
    from terrell.physics import shading

    rng = np.random.default_rng(3)
    n = 50
    normal = rng.normal(size=(n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    eta = np.exp(rng.uniform(-1.5, 1.5, size=n))
    mat = Material(temperature=5000.0, ambient=0.1, diffuse=0.7, specular=0.5, shininess=12.0)
    mat = dataclasses.replace(mat, emission=0.3)
    lights = [Light(direction=(-0.3, -1.0, -0.5), temperature=5800.0, intensity=1.2)]
    got = shade_static(normal, d, eta, np.full(n, 0.3), mat, lights)
    # shade_points with the object at rest: η from the camera's velocity along each ray.
    beta_c = np.array([0.4, 0.0, 0.0])
    eta_c = (1 + d @ beta_c) / math.sqrt(1 - 0.16)
    xyz = shading.shade_points(d, beta_c, np.zeros(3), normal, mat, lights, fast=False)
    want = shade_static(normal, d, eta_c, np.full(n, 0.3), mat, lights)
    np.testing.assert_allclose(spectra.xyz_to_linear_srgb(xyz), want, rtol=1e-9, atol=1e-14)
    assert np.all(np.isfinite(got))


# --------------------------------------------------------------------------------------------
# moving objects
# --------------------------------------------------------------------------------------------


def test_moving_emitter_seen_at_rest_equals_resting_emitter_seen_moving():
    """Relativity: only the relative motion matters (no lights, pure emitter)."""
    from terrell.physics.lorentz import boost
    from terrell.physics.motion import UniformVelocity

    w = np.array([-0.6, 0.0, 0.2])  # the box's velocity in frame A (camera at rest)
    p = np.array([0.5, 0.3, -5.0])
    t_hat = 5.5
    box_a = SceneObject.builtin("cube", size=1.0, material=EMITTER, motion=UniformVelocity(p, w))
    cam_a = Camera.uniform(fov_y=40.0, time=t_hat)
    # Frame B moves with w: the box rests there; the camera moves with −w.
    event_b = boost(np.array([t_hat, 0.0, 0.0, 0.0]), w)
    # The box rests in B where the event (0, p) of its worldline is (any event would do).
    box_b = SceneObject.builtin(
        "cube", size=1.0, position=boost(np.concatenate([[0.0], p]), w)[1:], material=EMITTER
    )
    cam_b = Camera.uniform(
        position=event_b[1:] + w * event_b[0], velocity=-w, fov_y=40.0, time=event_b[0]
    )
    a = trace(_scene([box_a], cam_a, size=(48, 36)))
    b = trace(_scene([box_b], cam_b, size=(48, 36)))
    assert (a.object_ids == 0).sum() > 100
    assert np.sum(a.object_ids != b.object_ids) <= 1
    both = (a.object_ids == 0) & (b.object_ids == 0)
    np.testing.assert_allclose(a.eta[both], b.eta[both], rtol=1e-11)
    np.testing.assert_allclose(a.image[both], b.image[both], rtol=1e-8)


def test_curved_rays_reduce_to_the_rest_frame_trace_for_uniform_motion():
    from terrell.physics.motion import UniformVelocity

    obj = SceneObject.builtin(
        "sphere",
        size=1.0,
        euler_deg=(10.0, 20.0, 0.0),
        motion=UniformVelocity((-8.0, 0.0, -10.0), (0.9, 0.0, 0.0)),
    )
    scene = _scene([obj], Camera.uniform(time=18.0, fov_y=60.0), (80, 60), [Light()])
    cam = frame_camera(scene)
    rays = camera_rays(cam)
    a = trace_rays(scene, cam, rays)
    b = trace_rays(scene, cam, rays, kinds={0: "curved"})
    assert (a.object_ids == 0).sum() > 50
    assert np.sum(a.object_ids != b.object_ids) <= 1
    both = (a.object_ids == 0) & (b.object_ids == 0)
    np.testing.assert_allclose(b.depth[both], a.depth[both], rtol=1e-11)
    np.testing.assert_allclose(b.eta[both], a.eta[both], rtol=1e-11)
    np.testing.assert_allclose(b.rgb[both], a.rgb[both], rtol=1e-7, atol=1e-12)


def test_accelerated_object_hits_lie_on_the_past_light_cone():
    from terrell.physics.motion import CircularOrbit, ConstantSpin, vertex_positions

    orbit = CircularOrbit((0.0, 0.0, -10.0), 3.0, 0.8, (0.0, 1.0, 0.0), 200.0)
    obj = SceneObject(
        mesh=uv_sphere(1.0, 64, 32),
        position=orbit.position(0.0),
        motion=orbit,
        spin=ConstantSpin((0.0, 0.0, 1.0), 0.1),
    )
    scene = _scene([obj], Camera.uniform(time=4.0, fov_y=50.0), (64, 48))
    ref = trace(scene, shade=False)
    hit = ref.object_ids == 0
    assert hit.sum() > 30
    rays = camera_rays(ref.camera)
    lam = ref.depth[hit]
    t_e = 4.0 - lam
    x_e = rays.world_dirs[hit.ravel()] * lam[:, None]  # camera at the origin
    # The emission event is on the object at its emission time (eq 13 is affine in P).
    g = vertex_positions(np.zeros((len(t_e), 3)), t_e, orbit, obj.spin)
    cols = [
        vertex_positions(np.tile(e, (len(t_e), 1)), t_e, orbit, obj.spin) - g for e in np.eye(3)
    ]
    local = np.linalg.solve(np.stack(cols, axis=2), (x_e - g)[..., None])[..., 0]
    r = np.linalg.norm(local, axis=1)
    assert np.all((r > math.cos(math.pi / 32) ** 2 - 1e-9) & (r < 1.0 + 1e-9))
    # The paper's retarded time (eq 14) of the centre points into the traced disc.
    t = 4.0
    for _ in range(200):
        t = 4.0 - np.linalg.norm(orbit.position(t))
    centre = orbit.position(t) / np.linalg.norm(orbit.position(t))
    seen = rays.world_dirs[hit.ravel()]
    assert np.max(seen @ centre) > math.cos(math.radians(50.0) / 48)


def test_curved_rays_converge_with_the_chord_tolerance(monkeypatch):
    from terrell.physics.motion import CircularOrbit, ConstantSpin
    from terrell.reference import tracer

    orbit = CircularOrbit((0.0, 0.0, -8.0), 2.0, 0.9, (0.0, 1.0, 0.0), 100.0)
    obj = SceneObject.builtin("cube", size=1.5, motion=orbit, spin=ConstantSpin((0, 1, 0), 0.05))
    scene = _scene([obj], Camera.uniform(time=3.0, fov_y=60.0), (64, 48))
    a = trace(scene, shade=False)
    monkeypatch.setattr(tracer, "CHORD_TOLERANCE_PX", tracer.CHORD_TOLERANCE_PX / 10)
    b = trace(scene, shade=False)
    assert (a.object_ids == 0).sum() > 30
    assert np.sum(a.object_ids != b.object_ids) <= 1
    both = (a.object_ids == 0) & (b.object_ids == 0)
    np.testing.assert_allclose(a.depth[both], b.depth[both], rtol=1e-12)
