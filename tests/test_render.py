"""The GPU pipeline against the NumPy reference, the plain renderer and analytic ray casts."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compare_images
from raycast import hit_distance_box, hit_distance_sphere, world_ray_directions

from terrell.physics import spectra
from terrell.physics.light import aberration_cos
from terrell.physics.motion import ConstantSpin
from terrell.physics.projection import (
    clip_to_pixels,
    project_points,
    triangle_tessellation_factors,
)
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject
from terrell.scene.framing import frame_camera
from terrell.scene.meshes import Mesh
from terrell.tolerances import GPU_PROJECTION_RTOL


def _scene(objects, camera, lights=(), **image):
    image = {"width": 64, "height": 48, "samples": 1, **image}
    return Scene(
        image=ImageSettings(**image), camera=camera, lights=list(lights), objects=list(objects)
    )


def _emitter(temperature=6500.0, emission=1.0):
    return Material(
        temperature=temperature, ambient=0.0, diffuse=0.0, specular=0.0, emission=emission
    )


SUN = Light(direction=np.array([-0.3, -1.0, -0.5]) / np.linalg.norm([-0.3, -1.0, -0.5]))


# -- the compute stages against the float64 reference ----------------------------------------


@pytest.mark.parametrize(
    "velocity", [(0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.0, 0.3, -0.9), (0.99, 0.0, 0.0)]
)
def test_gpu_projection_and_doppler_match_numpy_reference(gl, velocity):
    sphere = SceneObject.builtin("sphere", 2.0, position=(0.5, 0.2, -6.0), euler_deg=(10, 20, 30))
    cube = SceneObject.builtin("cube", 3.0, position=(4.0, -1.0, 5.0))  # behind the camera
    scene = _scene([sphere, cube], Camera.uniform((0.1, 0.0, 0.3), velocity, time=1.5))
    cam = frame_camera(scene)
    results = gl.project(scene)
    for obj, got in zip(scene.objects, results, strict=True):
        world = obj.mesh.positions.astype(np.float64) @ obj.rotation.T + obj.position
        clip, eta = project_points(world, cam)
        err = np.linalg.norm(got["clip"] - clip, axis=1) / np.linalg.norm(clip, axis=1)
        assert err.max() < GPU_PROJECTION_RTOL
        np.testing.assert_allclose(got["eta"], eta, rtol=GPU_PROJECTION_RTOL)


@pytest.mark.parametrize("beta", [0.9, 0.9999])
def test_gpu_projection_stays_accurate_behind_the_camera_near_c(gl, beta):
    # Directions close to straight behind the motion, where the naive sums cancel.
    rng = np.random.default_rng(3)
    n = 200
    back = np.column_stack([-np.ones(n), rng.normal(scale=0.05, size=(n, 2))]) * 5.0
    mesh = Mesh(
        positions=back.astype("f4"),
        normals=np.tile([0.0, 0.0, 1.0], (n, 1)).astype("f4"),
        triangles=np.arange(n - n % 3, dtype="u4").reshape(-1, 3),
    )
    obj = SceneObject(mesh=mesh)
    scene = _scene([obj], Camera.uniform(velocity=(beta, 0, 0), forward=(-1, 0, 0)))
    got = gl.project(scene)[0]
    clip, eta = project_points(mesh.positions.astype(np.float64), frame_camera(scene))
    assert np.all(np.isfinite(got["clip"])) and np.all(np.isfinite(got["eta"]))
    np.testing.assert_allclose(got["eta"], eta, rtol=GPU_PROJECTION_RTOL)
    err = np.linalg.norm(got["clip"] - clip, axis=1) / np.linalg.norm(clip, axis=1)
    assert err.max() < GPU_PROJECTION_RTOL


@pytest.mark.parametrize("mode", ["adaptive", "outline"])
def test_gpu_tessellation_factors_match_reference(gl, monkeypatch, mode):
    # Aberration shows this sphere 18 degrees from +x, outside the view: the factors are
    # compared with view culling off (it is tested below).
    monkeypatch.setattr(gl, "view_culling", False)
    sphere = SceneObject.builtin("sphere", 3.0, position=(0.0, 0.0, -5.0))
    scene = _scene([sphere], Camera.uniform(velocity=(0.95, 0.0, 0.0)), width=320, height=240)
    got = gl.project(scene, tessellation=mode)[0]["factors"]
    corners = sphere.mesh.positions[sphere.mesh.triangles].astype(np.float64) + sphere.position
    want = triangle_tessellation_factors(corners, frame_camera(scene), mode, view_margin_px=None)
    diff = np.abs(got - want)
    # float32 vs float64 may land on either side of a ceil() boundary: differences of one step.
    assert diff[:, :3].max() <= 1.0
    assert np.mean(diff[:, :3] > 0) < 0.01
    assert want[:, :3].max() > 2  # the case is not trivial


def _grid_passed_at(beta, moving_grid=False, **image):
    # The benchmark's grid seen from a camera passing along +x, looking ahead and down (or
    # from a camera at rest, the grid moving along -x): much of the grid is outside the view,
    # the more so near c.
    velocity = (-beta, 0.0, 0.0) if moving_grid else (0.0, 0.0, 0.0)
    grid = SceneObject.builtin("grid", 0.3, position=(0.0, -2.0, 0.0), velocity=velocity)
    forward = np.array([0.77, -0.5, -0.64]) / np.linalg.norm([0.77, -0.5, -0.64])
    camera_velocity = (0.0, 0.0, 0.0) if moving_grid else (beta, 0.0, 0.0)
    camera = Camera.uniform(velocity=camera_velocity, forward=tuple(forward), fov_y=60.0)
    return _scene([grid], camera, [SUN], **image)


@pytest.mark.parametrize("beta", [1e-3, 0.99])
def test_gpu_view_culling_matches_reference(gl, beta):
    # A moving camera (at rest, the mesh is drawn directly): the triangles that compute
    # shader (2) culls as showing nothing in the view are those of the float64 reference,
    # outside_view, but for a few within rounding of a cap's boundary.
    scene = _grid_passed_at(beta, width=160, height=90)
    obj = scene.objects[0]
    got = gl.project(scene, tessellation="adaptive")[0]["factors"]
    corners = obj.mesh.positions[obj.mesh.triangles].astype(np.float64) + obj.position
    cam = frame_camera(scene)
    want = triangle_tessellation_factors(corners, cam, "adaptive")
    unculled = triangle_tessellation_factors(corners, cam, "adaptive", view_margin_px=None)
    got_culled = ~got.any(axis=1)
    want_culled = ~want.any(axis=1)
    assert np.mean(got_culled != want_culled) < 1e-3
    culled_here = want_culled & unculled.any(axis=1)  # culled by the view, not by the camera
    assert culled_here.mean() > 0.2  # the case is not trivial


@pytest.mark.parametrize("moving_grid", [False, True], ids=["camera passes", "grid passes"])
def test_view_culling_leaves_the_picture_unchanged(gl, monkeypatch, moving_grid):
    # Near c (the benchmark's grid: 15 times fewer primitives) the culled frame equals the
    # frame that draws every triangle: what is culled shows nothing in the view. A grid in
    # uniform motion is culled in its rest frame.
    monkeypatch.setattr(gl, "deferred_shading", False)  # the same shading path in both
    scene = _grid_passed_at(0.99, moving_grid, width=160, height=90, samples=4)
    culled = gl.render(scene, time=2.0)
    monkeypatch.setattr(gl, "view_culling", False)
    full = gl.render(scene, time=2.0)
    assert culled.image.max() > 0.05  # the grid is in the picture
    assert culled.objects[0].primitives < 0.7 * full.objects[0].primitives
    # float rounding only (the draws reach the samples in another order): 1e-5
    compare_images(f"view-culling-{moving_grid}", culled.image, full.image, atol=1e-5)


def test_edge_pass_gives_both_triangles_of_an_edge_its_factor(gl, monkeypatch):
    # Compute shader (2) finds each edge's factor once: the two triangles on an edge get the
    # same value (no cracks), and every edge of the mesh is listed once. (The sphere is seen
    # beside the view: no view culling.)
    from terrell.rasterizer.gpu_mesh import mesh_edges

    monkeypatch.setattr(gl, "view_culling", False)

    sphere = SceneObject.builtin("sphere", 3.0, position=(0.0, 0.0, -5.0))
    tri = sphere.mesh.triangles
    edges, triangle_edges = mesh_edges(tri, sphere.mesh.n_vertices)
    assert len(edges) == 3 * len(tri) // 2  # a closed mesh: every edge on two triangles
    for e in range(3):
        ends = np.sort(np.stack([tri[:, (e + 1) % 3], tri[:, (e + 2) % 3]], 1), axis=1)
        np.testing.assert_array_equal(edges[triangle_edges[:, e]], ends)
    scene = _scene([sphere], Camera.uniform(velocity=(0.95, 0.0, 0.0)), width=320, height=240)
    factors = gl.project(scene, tessellation="adaptive")[0]["factors"]
    by_edge = np.full(len(edges), np.nan)
    for e in range(3):
        seen = ~np.isnan(by_edge[triangle_edges[:, e]])
        np.testing.assert_array_equal(factors[seen, e], by_edge[triangle_edges[seen, e]])
        by_edge[triangle_edges[:, e]] = factors[:, e]
    assert factors[:, :3].max() > 2


# -- images ------------------------------------------------------------------------------------


def _demo_like_scene(velocity=(0.0, 0.0, 0.0), **image):
    return _scene(
        [
            SceneObject.builtin("sphere", 1.0, position=(-1.2, 0.0, -5.0)),
            SceneObject.builtin(
                "cube",
                1.4,
                position=(1.3, 0.2, -6.0),
                euler_deg=(20, 30, 0),
                material=Material(temperature=4000.0, specular=0.5, emission=0.05),
            ),
            SceneObject.builtin("grid", 0.1, position=(0.0, -1.2, -5.0)),
        ],
        Camera.uniform(velocity=velocity, time=0.0),
        [SUN],
        width=96,
        height=72,
        **image,
    )


@pytest.mark.parametrize("mode", ["adaptive", "outline", "off"])
def test_at_rest_the_picture_equals_a_plain_render(gl, mode):
    scene = _demo_like_scene(tessellation=mode)
    rel = gl.render(scene)
    plain = gl.render_plain(scene)
    # A straight edge stays straight at rest: eq 10 and 11 find no deviation from where the
    # rasterizer draws the midpoint (perspective-correct), so nothing is subdivided.
    assert rel.primitives == plain.primitives
    # A camera and objects at rest get the exact rest-frame colours (a specialised program);
    # positions go through different float32 arithmetic: a few edge pixels may flip.
    compare_images(f"plain-vs-relativistic-{mode}", rel.image, plain.image, 1e-4, 0.01)
    assert rel.image.max() > 0.05


def test_camera_at_rest_program_agrees_with_the_doppler_table_path(gl):
    # beta = 0 compiles the camera-at-rest variant (exact colours, no table); a camera at
    # 1e-9 c takes the general one (Doppler tables, ln-XYZ error < 2e-4, docs/colour.md).
    scene = _demo_like_scene(tessellation="off")
    rest = gl.render(scene)
    slow = gl.render(_demo_like_scene(velocity=(1e-9, 0.0, 0.0), tessellation="off"))
    compare_images("camera-at-rest-vs-table", rest.image, slow.image, 5e-4, 0.01)
    assert rest.image.max() > 0.05


def test_direct_path_at_rest_equals_the_compute_path(gl, monkeypatch):
    # Camera and objects at rest: the mesh is drawn directly, projected in the vertex stage,
    # without compute passes. It must give the picture and IDs of the compute-shader path.
    # (Back faces are culled by the rasterizer on the direct path, after the primitives query
    # counts them, and by compute shader (2) on the other: compared without.)
    import terrell.rasterizer.gpu_mesh as gpu_mesh_module

    monkeypatch.setattr(gl, "back_face_culling", False)

    calls = []
    draw_direct = gpu_mesh_module.GPUMesh.draw_direct

    def counted(self, programs):
        calls.append(self.n_triangles)
        return draw_direct(self, programs)

    monkeypatch.setattr(gpu_mesh_module.GPUMesh, "draw_direct", counted)
    scene = _demo_like_scene(tessellation="adaptive", wireframe=True)
    direct = gl.render(scene, ids=True)
    # colour, wireframe (one-sample and multisampled) and ID passes
    assert len(calls) == 4 * len(scene.objects)
    monkeypatch.setattr(gl, "direct_at_rest", False)
    split = gl.render(scene, ids=True)
    assert len(calls) == 4 * len(scene.objects)
    assert direct.primitives == split.primitives == scene_triangles(scene)
    np.testing.assert_array_equal(direct.object_ids, split.object_ids)
    # The grid's crossing strips overlap in one plane: at those depth ties the triangle drawn
    # first wins, and the compute path's order comes from atomics (it varies from run to run).
    assert np.mean(direct.triangle_ids != split.triangle_ids) < 0.002
    compare_images("direct-vs-compute-path", direct.image, split.image, 1e-5, 0.002)
    assert direct.image.max() > 0.05


def scene_triangles(scene) -> int:
    return sum(obj.mesh.n_triangles for obj in scene.objects)


def test_triangles_smaller_than_a_pixel_are_shaded_at_their_corners(gl, monkeypatch):
    # A fine sphere far away: most of its 1,520 triangles are under a pixel on screen. They go
    # to the corner-shaded list; the picture equals per-pixel Phong within the shading's
    # variation across a pixel, and the identification pass names the same triangles.
    monkeypatch.setattr(gl, "deferred_shading", False)  # a deferred record needs no corners
    monkeypatch.setattr(gl, "back_face_culling", False)  # the far side's triangles too
    monkeypatch.setattr(gl, "coverage_culling", False)  # and those that cover no sample
    sphere = SceneObject.builtin("sphere", 1.0, position=(0.0, 0.0, -6.0))
    sphere.material = Material(temperature=5000.0, specular=0.6, shininess=40.0)
    scene = _scene([sphere], Camera.uniform(velocity=(0.6, 0.0, 0.0)), [SUN])
    corners = gl.render(scene, ids=True)
    gm = gl._gpu_mesh(sphere.mesh)
    with gl.ctx:
        plain, tessellated, wrapping, corner_shaded = gm.draw_counts()
    assert corner_shaded > 200
    monkeypatch.setattr(gl, "vertex_shading_below_px", 0.0)
    pixels = gl.render(scene, ids=True)
    with gl.ctx:
        assert gm.draw_counts()[3] == 0
    np.testing.assert_array_equal(corners.triangle_ids, pixels.triangle_ids)
    covered = pixels.object_ids >= 0
    assert covered.sum() > 80
    err = np.abs(corners.image - pixels.image).sum(-1)[covered] / pixels.image.sum(-1)[covered]
    assert 0.0 < np.mean(err) < 0.02  # shaded differently (at the corners), but closely
    assert corners.image.max() > 0.05


def test_corner_shading_under_msaa_never_extrapolates_below_zero(gl, monkeypatch):
    # Fig. 14's cars at 320x180 with 4 samples are mostly triangles smaller than a pixel,
    # shaded at their corners: a pixel's centre can lie far outside such a triangle, where
    # its corners' colours, extrapolated, went negative (to -4.7, the image's brightest pixel
    # is 3.5; received radiance never is). They are interpolated at a covered sample
    # (centroid), inside the triangle, so every pixel lies within its corners' colours: in
    # linear sRGB a saturated colour may dip below zero only by its small out-of-gamut part.
    from terrell.scene import load_scene

    monkeypatch.setattr(gl, "deferred_shading", False)  # shaded in the draws, at the corners
    scene = load_scene("terrell/examples/fig14_train_circling.toml")
    image = gl.render(scene, time=0.0, size=(320, 180), samples=4).image
    assert image.max() > 0.3
    assert image.min() >= -1e-4 * image.max()


def test_tessellation_grows_with_beta_and_outline_draws_fewer(gl, monkeypatch):
    # near c aberration shows the triangle beside the view: no view culling
    monkeypatch.setattr(gl, "view_culling", False)
    tri = Mesh(
        positions=np.array([[-1, -0.8, 0], [1, -0.8, 0], [0, 0.93, 0]], "f4") * 1.5,
        normals=np.tile([0.0, 0.0, 1.0], (3, 1)).astype("f4"),
        triangles=np.array([[0, 1, 2]], "u4"),
    )
    obj = SceneObject(mesh=tri, position=np.array([0.0, 0.0, -3.0]), material=_emitter())
    counts = {}
    for mode in ("adaptive", "outline"):
        for beta in (0.0, 0.33, 0.66, 0.99):
            scene = _scene([obj], Camera.uniform(velocity=(beta, 0, 0), fov_y=90.0))
            counts[mode, beta] = gl.render(scene, tessellation=mode, size=(320, 240)).primitives
    for mode in ("adaptive", "outline"):
        seq = [counts[mode, b] for b in (0.0, 0.33, 0.66, 0.99)]
        assert seq[0] == 1
        assert seq == sorted(seq) and seq[1] < seq[3], (mode, seq)
    for beta in (0.33, 0.66, 0.99):
        assert counts["outline", beta] < counts["adaptive", beta]


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
def test_emissive_sphere_ahead_has_the_colour_of_a_blackbody_at_eta_t(gl, beta):
    temperature = 3000.0
    scene = _scene(
        [SceneObject.builtin("sphere", 1.0, position=(0, 0, -20.0), material=_emitter(3000.0))],
        Camera.uniform(velocity=(0.0, 0.0, -beta), fov_y=20.0),
        width=33,
        height=33,
    )
    image = gl.render(scene).image
    rgb = image[16, 16].astype(np.float64)
    eta = np.sqrt((1 + beta) / (1 - beta))
    want = spectra.blackbody_xyz(eta * temperature)
    got = spectra.linear_srgb_to_xyz(rgb)
    assert got[1] == pytest.approx(want[1], rel=2e-3)  # luminance, brightness included
    np.testing.assert_allclose(spectra.xyz_to_xy(got), spectra.xyz_to_xy(want), atol=5e-4)


def test_every_pixel_of_an_emitter_has_the_doppler_factor_of_its_own_direction(gl):
    # A big emitter at rest across the view of a camera at 0.9c: each pixel is a blackbody at
    # eta T with eta = 1 / (gamma (1 - beta.D)) of that pixel centre's direction D
    # (physics.light.doppler_factor_seen, the fragment stage's per-pixel eta). Eq 5 at the
    # interpolated surface point instead is 36 % off in the dimmest pixels (steep Wien tail).
    from terrell.physics.light import doppler_factor_seen
    from terrell.reference import pixel_directions

    temperature = 4000.0
    beta = np.array([0.9, 0.0, 0.0])
    # seen straight ahead at 0.9c: world direction cos(theta) = -0.9 from the motion (PAPER §5)
    cube = SceneObject.builtin(
        "cube", 20.0, position=(-27.0, 0.0, -13.0), material=_emitter(4000.0)
    )
    scene = _scene([cube], Camera.uniform(velocity=tuple(beta), fov_y=60.0), width=48, height=36)
    result = gl.render(scene, ids=True)
    cam = frame_camera(scene)
    ys, xs = np.nonzero(result.object_ids >= 0)
    assert len(xs) > 200
    eta = doppler_factor_seen(pixel_directions(cam, xs + 0.5, ys + 0.5), beta)
    assert eta.max() / eta.min() > 2.0  # the factor varies across the view
    got = spectra.linear_srgb_to_xyz(result.image[ys, xs].astype(np.float64))
    want = np.array([spectra.blackbody_xyz(e * temperature) for e in eta])
    np.testing.assert_allclose(got[:, 1], want[:, 1], rtol=3e-3)  # table error ~2e-4


@pytest.mark.parametrize("beta", [0.9, 0.99])
def test_small_sphere_at_90_degrees_appears_where_aberration_puts_it(gl, beta):
    cos_p = aberration_cos(0.0, beta)
    theta_p = np.arccos(cos_p)
    # Look 10 degrees beyond the predicted direction so the image is off-centre.
    look = theta_p + np.radians(10.0)
    forward = (np.cos(look), 0.0, -np.sin(look))
    scene = _scene(
        [SceneObject.builtin("sphere", 0.1, position=(0, 0, -10.0), material=_emitter(20000))],
        Camera.uniform(velocity=(beta, 0, 0), forward=forward, fov_y=40.0),
        width=401,
        height=301,
    )
    image = gl.render(scene, samples=4).image
    lum = image @ np.array([0.2126, 0.7152, 0.0722])
    assert lum.max() > 0
    ys, xs = np.mgrid[0 : image.shape[0], 0 : image.shape[1]] + 0.5
    centroid = np.array([(xs * lum).sum(), (ys * lum).sum()]) / lum.sum()
    # Where an ordinary pinhole camera would draw the aberrated direction (cos theta', sin).
    cam = frame_camera(scene)
    d = np.array([[cos_p, 0.0, -np.sin(theta_p)]])
    view = d @ cam.view_rotation().T
    clip = np.column_stack([view, np.ones(1)]) @ cam.projection_matrix().T
    want = clip_to_pixels(clip, cam.width, cam.height)[0]
    assert np.linalg.norm(centroid - want) < 1.0
    assert abs(want[0] - cam.width / 2) > 50  # the prediction differs from the view centre


def _coverage(image):
    return image.max(axis=-1) > 0


def _time_seen_at(beta, theta_deg, distance):
    """World time at which a camera moving along +x from the origin sees (0, 0, -distance)
    at the angle theta' from its motion (aberration formula inverted)."""
    cp = np.cos(np.radians(theta_deg))
    c = (cp - beta) / (1 - beta * cp)
    return -c * distance / np.sqrt(1 - c * c) / beta


@pytest.mark.parametrize("beta", [0.0, 0.5, 0.9, 0.99, 0.999, 0.9999])
def test_huge_cube_coverage_matches_analytic_ray_cast(gl, beta):
    cube = SceneObject.builtin(
        "cube", 20.0, position=(0.0, 0.0, -16.0), euler_deg=(0, 20, 0), material=_emitter(1e6)
    )  # bright at every Doppler factor: coverage is "any light"
    if beta == 0.0:
        camera = Camera.uniform((20.0, 0.0, 0.0), forward=(-0.6, 0.0, -0.8), fov_y=75.0)
    else:  # the cube's centre seen 40 degrees off the motion, as in fig. 7
        forward = (np.cos(np.radians(40)), 0.0, -np.sin(np.radians(40)))
        time = _time_seen_at(beta, 40.0, 16.0)
        camera = Camera.uniform(velocity=(beta, 0, 0), forward=forward, time=time, fov_y=75.0)
    scene = _scene([cube], camera, width=128, height=96)
    got = _coverage(gl.render(scene).image)
    cam = frame_camera(scene)
    dist = hit_distance_box(
        cam.position, world_ray_directions(cam), cube.position, cube.rotation, 10.0
    )
    want = np.isfinite(dist)
    mismatch = np.mean(got != want)
    assert 0.05 < want.mean() < 0.95  # the cube's outline is in the picture
    assert mismatch < 0.01, f"{mismatch:.2%} of pixels differ from the ray cast"


@pytest.mark.parametrize("beta", [0.9, 0.99])
def test_camera_inside_a_cube_sees_it_everywhere_without_garbage(gl, beta):
    # Everything behind the camera swings forward; faces wrap around it. (At 0.999 and above
    # the hardware's 64 tessellation levels no longer resolve a face that surrounds the
    # direction straight behind: holes open near the image edge; see docs/conventions.md.)
    cube = SceneObject.builtin("cube", 10.0, position=(0.3, -0.2, 0.1), material=_emitter(1e5))
    scene = _scene([cube], Camera.uniform(velocity=(0.0, 0.0, -beta), fov_y=120.0))
    image = gl.render(scene).image
    assert np.all(np.isfinite(image))
    assert _coverage(image).all()
    # Doppler: the centre (straight ahead) is blue-shifted relative to the corners.
    lum = image @ np.array([0.2126, 0.7152, 0.0722])
    assert lum[24, 32] > lum[0, 0] > 0


def test_sphere_outline_matches_ray_cast_at_099(gl):
    sphere = SceneObject.builtin("sphere", 2.0, position=(0, 0, -8.0), material=_emitter(1e5))
    scene = _scene(
        [sphere],
        Camera.uniform(velocity=(0.99, 0.0, 0.0), forward=(0.99, 0.0, -0.141), fov_y=10.0),
        width=96,
        height=72,
    )
    got = _coverage(gl.render(scene).image)
    cam = frame_camera(scene)
    want = np.isfinite(
        hit_distance_sphere(cam.position, world_ray_directions(cam), sphere.position, 2.0)
    )
    assert want.sum() > 200
    assert np.sum(got != want) <= 0.05 * want.sum()


@pytest.mark.parametrize("mode", ["off", "adaptive"])
def test_id_pass_names_visible_triangles(gl, mode):
    # Both draw paths (plain and tessellated) report the mesh triangle under each pixel.
    sphere = SceneObject.builtin("sphere", 1.0, position=(0.0, 0.0, -3.0))
    cube = SceneObject.builtin("cube", 0.5, position=(1.2, 0.0, -2.5))
    scene = _scene([sphere, cube], Camera.uniform(velocity=(0.3, 0.0, 0.0)), width=160, height=120)
    result = gl.render(scene, ids=True, tessellation=mode)
    ids, tris = result.object_ids, result.triangle_ids
    assert set(np.unique(ids)) == {-1, 0, 1}
    mesh = sphere.mesh
    p = mesh.positions.astype(np.float64)[mesh.triangles]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    facing = np.einsum("ij,ij->i", normal, -(p.mean(axis=1) + sphere.position)) > 0
    seen = np.unique(tris[ids == 0])
    assert facing[seen].all()  # only triangles facing the camera are seen
    assert len(seen) > 0.5 * facing.sum()
    assert np.unique(tris[ids == 1]).max() < 12


def test_unit_emitter_at_6500k_has_luminance_one(gl, tmp_path):
    # The normalisation of the .npy output: E = 1 at 6500 K seen at rest has Y = 1.
    from terrell.cli import main

    scene = tmp_path / "unit.toml"
    scene.write_text(
        "[image]\nwidth = 16\nheight = 16\nsamples = 1\n[camera]\n"
        '[[objects]]\nshape = "cube"\nsize = 4.0\nposition = [0.0, 0.0, -5.0]\n'
        "  [objects.material]\n  temperature = 6500.0\n  ambient = 0.0\n  diffuse = 0.0\n"
        "  specular = 0.0\n  emission = 1.0\n"
    )
    assert main(["render", str(scene), "-o", str(tmp_path / "unit.npy")]) == 0
    rgb = np.load(tmp_path / "unit.npy")[8, 8].astype(np.float64)
    assert spectra.linear_srgb_to_xyz(rgb)[1] == pytest.approx(1.0, rel=2e-4)


def test_large_tessellated_draws_are_not_corrupted(gl, monkeypatch):
    # The grid floor passed at 0.99c with eq 10: ~3.4e5 tessellated primitives. Mesa's
    # llvmpipe mixes up patches in draws this large; the renderer draws them in batches
    # (docs/conventions.md). Held to the same frame drawn in many small batches. Without view
    # culling, which leaves about 4e4 primitives of this frame.
    import terrell.rasterizer.gpu_mesh as gpu_mesh_module
    from terrell.bench import BenchSettings, table1_scene

    monkeypatch.setattr(gl, "view_culling", False)
    scene, time = table1_scene("grid", 0.99, BenchSettings(size=(640, 360)), "adaptive")
    batched = gl.render(scene, time=time, samples=1, ids=True)
    monkeypatch.setattr(gpu_mesh_module, "TESSELLATION_BATCH_PRIMITIVES", 4000)
    small = gl.render(scene, time=time, samples=1, ids=True)
    assert batched.primitives > 300_000
    assert batched.primitives == small.primitives
    assert np.mean(batched.triangle_ids != small.triangle_ids) < 0.002


def test_api_built_scenes_are_validated_before_rendering(gl):
    from terrell.errors import SceneError

    obj = SceneObject.builtin("cube", 1.0, position=(0.0, 0.0, -5.0))
    obj.position = np.array([np.nan, 0.0, 0.0])
    for render in (gl.render, gl.render_plain):  # the baseline pipeline too
        with pytest.raises(SceneError, match=r"objects\[0\]\.position"):
            render(_scene([obj], Camera.uniform()))


@pytest.mark.parametrize("samples", [1, 2, 4])  # llvmpipe allocates 4 samples for 2
def test_deferred_shading_equals_shading_in_the_draws(gl, monkeypatch, samples):
    # Objects at rest seen by a moving camera, shaded in the deferred pass from each pixel's
    # direction, normal and material, against the same frame shaded in the draws (per pixel:
    # no corner shading). Two materials (one emits), two lights with specular highlights,
    # an object in uniform motion and a spinning one (deferred too, tests/test_deferred_moving.py)
    # and a blinking one (shaded in its draws) in the same frame.
    sphere = SceneObject.builtin("sphere", 1.2, position=(-1.2, 0.0, -5.0))
    sphere.material = Material(temperature=5000.0, specular=0.8, shininess=30.0)
    cube = SceneObject.builtin("cube", 1.0, position=(1.3, 0.2, -5.5), euler_deg=(20, 30, 0))
    cube.material = Material(temperature=8000.0, diffuse=0.5, emission=0.3)
    mover = SceneObject.builtin("sphere", 0.5, position=(0.0, -1.3, -4.0), velocity=(0.5, 0, 0))
    mover.material = Material(temperature=7000.0, specular=0.6, shininess=20.0)
    spinner = SceneObject.builtin(
        "cube",
        0.5,
        position=(-1.5, -1.2, -4.0),
        velocity=(0.3, 0, 0),
        spin=ConstantSpin((0, 1, 0), 2.0),
    )
    lamp = SceneObject.builtin("cube", 0.4, position=(0.3, 1.2, -4.5))
    lamp.material = Material(temperature=6500.0, emission=1.0, blink_period=10.0)
    lights = [SUN, Light(direction=np.array([0.1, -0.2, -1.0]), temperature=4000.0)]  # highlights
    scene = _scene(
        [sphere, cube, mover, spinner, lamp],
        Camera.uniform(velocity=(0.3, 0.0, -0.8), time=0.3),
        lights,
        width=96,
        height=64,
        samples=samples,
        tessellation="adaptive",
    )
    monkeypatch.setattr(gl, "vertex_shading_below_px", 0.0)
    monkeypatch.setattr(gl, "deferred_shading", False)
    in_draws = gl.render(scene)
    assert gl.last_frame_deferred == 0
    monkeypatch.setattr(gl, "deferred_shading", True)
    deferred = gl.render(scene)
    assert gl.last_frame_deferred == 4  # the sphere, the cube, the mover, the spinner
    # The deferred view vector is the pixel's exact one, the draws' the interpolated v_q: they
    # differ by the tessellation error, which the highlights magnify to ~1.4e-4 of the
    # brightest pixel (a wrong view vector, e.g. the camera-frame direction, differs by 0.7).
    scale = float(in_draws.image.max())
    compare_images("deferred-vs-draws", deferred.image, in_draws.image, 3e-4 * scale)
    assert scale > 0.05
    assert np.all(np.isfinite(deferred.image))


def test_deferred_pass_is_skipped_without_objects_to_defer(gl, monkeypatch):
    # Camera at rest (rest-frame colours) and Gouraud shading keep the shading in the draws.
    monkeypatch.setattr(gl, "deferred_shading", True)
    sphere = SceneObject.builtin("sphere", 1.0, position=(0.0, 0.0, -5.0))
    gl.render(_scene([sphere], Camera.uniform(), [SUN]))
    assert gl.last_frame_deferred == 0
    moving_camera = Camera.uniform(velocity=(0.5, 0.0, 0.0))
    gl.render(_scene([sphere], moving_camera, [SUN], shading="gouraud"))
    assert gl.last_frame_deferred == 0
    gl.render(_scene([sphere], moving_camera, [SUN]))
    assert gl.last_frame_deferred == 1
    # The wireframe overlay is drawn as shaded samples over the records. Without the overlay
    # this frame's two shadings differ by up to 4.1e-5 of its maximum (the view vectors differ
    # by the tessellation error, as in test_deferred_shading_equals_shading_in_the_draws); an
    # earlier 2e-5 held only while the lines happened to cover those pixels (2.5e-5 now).
    wired = _scene([sphere], moving_camera, [SUN], samples=4, wireframe=True)
    deferred = gl.render(wired).image
    monkeypatch.setattr(gl, "deferred_shading", False)
    monkeypatch.setattr(gl, "vertex_shading_below_px", 0.0)
    compare_images("deferred-wireframe", deferred, gl.render(wired).image, 1e-4 * deferred.max())


@pytest.mark.parametrize("velocity", [(0.0, 0.0, 0.0), (0.6, 0.0, 0.0)])
def test_wireframe_lines_cover_whole_pixels_with_msaa(gl, velocity):
    # With 4 samples the overlay is also rasterised as with one (GL_MULTISAMPLE off), so its
    # pixels are the line colour itself, not a resolve of a sample or two of it: on a bright
    # surface the tone map would all but erase such a mix, and the lines looked dotted (15-24 %
    # of the line pixels were pure line colour; 89-94 % now).
    cube = SceneObject.builtin("cube", 2.0, position=(0.0, 0.0, -5.0), euler_deg=(20, 30, 0))
    image = {"width": 160, "height": 120, "tessellation": "adaptive"}
    scene = _scene(
        [cube],
        Camera.uniform(velocity=velocity),
        [SUN],
        samples=4,
        wireframe=True,
        wireframe_color=(0.0, 0.0, 0.0),
        **image,
    )
    wired = gl.render(scene).image.max(axis=-1)
    one_sample = gl.render(scene, samples=1).image.max(axis=-1)
    surface = gl.render(scene, samples=1, wireframe=False).image.max(axis=-1)
    lines = (one_sample == 0.0) & (surface > 0.0)
    assert lines.sum() > 100
    assert np.mean(wired[lines] == 0.0) > 0.75


def test_auto_deferred_shading_defers_dense_objects(gl, monkeypatch):
    # "auto" (the default) defers the objects at rest of a frame once their splits together
    # draw at least DEFERRED_PRIMITIVES_PER_PIXEL primitives per pixel: all of them, in
    # whatever order (the pass runs once for all).
    from terrell.errors import RenderError
    from terrell.tolerances import DEFERRED_PRIMITIVES_PER_PIXEL

    assert gl.deferred_shading == "auto"
    camera = Camera.uniform(velocity=(0.0, 0.0, -0.6))
    small = SceneObject.builtin("sphere", 0.5, position=(-1.0, 0.0, -5.0))  # 1,520 triangles
    dense = SceneObject.builtin("grid", 0.05, position=(0.5, 0.0, -5.0))  # 40,000 triangles
    size = (320, 240)
    assert small.mesh.n_triangles < DEFERRED_PRIMITIVES_PER_PIXEL * size[0] * size[1]
    assert dense.mesh.n_triangles > DEFERRED_PRIMITIVES_PER_PIXEL * size[0] * size[1]
    gl.render(_scene([small], camera, [SUN]), size=size, tessellation="off")
    assert gl.last_frame_deferred == 0
    gl.render(_scene([small, small], camera, [SUN]), size=size, tessellation="off")
    assert gl.last_frame_deferred == 0  # together still below the threshold
    for objects in ([small, dense], [dense, small]):
        gl.render(_scene(objects, camera, [SUN]), size=size, tessellation="off")
        assert gl.last_frame_deferred == 2  # the grid, and the sphere with it
    monkeypatch.setattr(gl, "deferred_shading", "sometimes")
    with pytest.raises(RenderError, match="deferred_shading"):
        gl.render(_scene([small], camera, [SUN]))


def test_auto_deferred_shading_defers_flat_faces_at_a_lower_density(gl):
    # A mesh of flat faces is deferred once its tessellated triangles make
    # DEFERRED_FLAT_PRIMITIVES_PER_PIXEL (a flat triangle's pieces merge into one record);
    # the same sphere with smooth normals, as dense, is not; nor the flat one untessellated.
    import dataclasses

    from terrell import bench
    from terrell.tolerances import (
        DEFERRED_FLAT_PRIMITIVES_PER_PIXEL,
        DEFERRED_PRIMITIVES_PER_PIXEL,
    )

    assert gl.deferred_shading == "auto"
    size = (320, 180)
    # table 1's sphere passed at 0.99c (1,520 triangles)
    scene, t = bench.table1_scene("sphere", 0.99, bench.BenchSettings(size=size))
    smooth = scene.objects[0]
    corners = np.asarray(smooth.mesh.positions)[np.asarray(smooth.mesh.triangles)]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    flat = Mesh(
        corners.reshape(-1, 3),
        np.repeat(face, 3, axis=0),
        np.arange(corners.shape[0] * 3).reshape(-1, 3),
        name="faceted sphere",
    )
    faceted = dataclasses.replace(scene, objects=[dataclasses.replace(smooth, mesh=flat)])
    pixels = size[0] * size[1]
    result = gl.render(scene, time=t)
    assert gl.last_frame_deferred == 0
    assert result.primitives < DEFERRED_PRIMITIVES_PER_PIXEL * pixels
    result = gl.render(faceted, time=t)
    assert gl.last_frame_deferred == 1
    # not by the general rule: as few primitives as the smooth sphere's, but tessellated ones
    assert DEFERRED_FLAT_PRIMITIVES_PER_PIXEL * pixels < result.primitives
    assert result.primitives < DEFERRED_PRIMITIVES_PER_PIXEL * pixels
    gl.render(faceted, time=t, tessellation="off")
    assert gl.last_frame_deferred == 0


def test_deferred_shading_of_a_fast_uniformly_moving_object(gl, monkeypatch):
    # Table 2's case: a camera at rest, a sphere passing at 0.9c. Its records are shaded in
    # its comoving frame by the deferred pass (both Doppler factors from the pixel's
    # direction and the velocity), against the same shading in its draws.
    sphere = SceneObject.builtin("sphere", 1.0, position=(-3.0, 0.0, -5.0), velocity=(0.9, 0, 0))
    sphere.material = Material(temperature=6000.0, specular=0.5, shininess=25.0, emission=0.2)
    scene = _scene([sphere], Camera.uniform(time=8.3), [SUN], width=96, height=64, samples=4)
    monkeypatch.setattr(gl, "vertex_shading_below_px", 0.0)
    monkeypatch.setattr(gl, "deferred_shading", False)
    in_draws = gl.render(scene, ids=True)
    monkeypatch.setattr(gl, "deferred_shading", True)
    deferred = gl.render(scene)
    assert gl.last_frame_deferred == 1
    covered = in_draws.object_ids >= 0
    assert covered.sum() > 300
    luma = in_draws.image.sum(-1)[covered]
    err = np.abs(deferred.image - in_draws.image).sum(-1)[covered] / luma
    assert err.max() < 1e-4  # measured 5e-6
    assert luma.max() > 0.05


def test_doppler_table_larger_than_a_texture_is_refused():
    # The 1-D Doppler tables live in one texture, a table a row (rasterizer/lut.py): a scene
    # needing more rows than the driver's GL_MAX_TEXTURE_SIZE gets a clear error, not reads
    # past the texture's end. (A stand-in context: the check runs before any upload.)
    from types import SimpleNamespace

    from terrell.errors import RenderError
    from terrell.rasterizer.lut import SpectralLUT

    lut = SpectralLUT(SimpleNamespace(info={"GL_MAX_TEXTURE_SIZE": 2}))
    for temperature in (3000.0, 4000.0, 5000.0):
        lut.row(("light", temperature))
    with pytest.raises(RenderError, match="needs 3 Doppler tables.*at most 2"):
        lut.sync()


def _live_gl_queries(ctx) -> int:
    """How many query objects the GL driver holds (names are probed up to the next free one)."""
    import ctypes

    load = ctx.mglo._context.load
    uint_p = ctypes.POINTER(ctypes.c_uint)
    gen = ctypes.CFUNCTYPE(None, ctypes.c_int, uint_p)(load("glGenQueries"))
    delete = ctypes.CFUNCTYPE(None, ctypes.c_int, uint_p)(load("glDeleteQueries"))
    is_query = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)(load("glIsQuery"))
    with ctx:
        name = ctypes.c_uint(0)
        gen(1, ctypes.byref(name))
        delete(1, ctypes.byref(name))
        return sum(bool(is_query(n)) for n in range(1, name.value + 64))


def test_frames_reuse_their_primitive_queries(gl):
    # moderngl cannot delete a query object: a query made per draw would pile up in the driver
    # over a long video. The renderer reuses one per object (both pipelines), and the counts
    # it reports are still each object's own.
    from terrell.rasterizer import Renderer

    objects = [
        SceneObject.builtin("sphere", 1.0, position=(0.0, 0.0, -4.0)),
        SceneObject.builtin("cube", 2.0, position=(1.5, 0.0, -3.0)),
    ]
    camera = Camera.uniform(velocity=(0.6, 0.0, -0.6))
    scene = _scene(objects, camera, width=32, height=24)
    alone = [
        gl.render(_scene([obj], camera, width=32, height=24)).objects[0].primitives
        for obj in objects
    ]
    renderer = Renderer(gl.ctx)
    try:
        renderer.render(scene)
        renderer.render_plain(scene)
        before = _live_gl_queries(gl.ctx)
        assert before >= 2  # the renderer's own two
        for _ in range(5):
            result = renderer.render(scene)
            plain = renderer.render_plain(scene)
        assert _live_gl_queries(gl.ctx) == before
        assert [o.primitives for o in result.objects] == alone
        assert [o.primitives for o in plain.objects] == [1520, 12]
    finally:
        renderer.release()


def test_set_uniform_skips_only_unchanged_values(gl):
    # programs.set_uniform remembers what it wrote to each program: an unchanged value is not
    # written again, a changed one is, and each program keeps its own record.
    from terrell.rasterizer.programs import set_uniform

    with gl.ctx:
        src = """#version 450
        uniform vec3 u_colour;
        uniform float u_scale[2];
        layout(local_size_x = 1) in;
        layout(std430, binding = 0) buffer Out { vec4 result; };
        void main() { result = vec4(u_colour * u_scale[0], u_scale[1]); }
        """
        progs = [gl.ctx.compute_shader(src) for _ in range(2)]
        out = gl.ctx.buffer(reserve=16)
        out.bind_to_storage_buffer(0)

        def run(prog):
            prog.run(1)
            gl.ctx.memory_barrier()
            return np.frombuffer(out.read(), "f4").tolist()

        scale = np.array([2.0, 5.0], "f4").tobytes()
        set_uniform(progs[0], "u_colour", (1.0, 2.0, 3.0))
        set_uniform(progs[0], "u_scale", scale)
        assert run(progs[0]) == [2.0, 4.0, 6.0, 5.0]
        progs[0]["u_colour"].value = (0.0, 0.0, 0.0)  # behind its back: the record is now stale
        set_uniform(progs[0], "u_colour", (1.0, 2.0, 3.0))
        assert run(progs[0]) == [0.0, 0.0, 0.0, 5.0]  # so this write was skipped
        set_uniform(progs[0], "u_colour", (1.0, 0.0, 0.0))
        assert run(progs[0]) == [2.0, 0.0, 0.0, 5.0]
        set_uniform(progs[1], "u_colour", (1.0, 2.0, 3.0))  # the other program's own record
        set_uniform(progs[1], "u_scale", np.array([1.0, 7.0], "f4").tobytes())
        assert run(progs[1]) == [1.0, 2.0, 3.0, 7.0]
        set_uniform(progs[1], "u_missing", 1.0)  # optimised away or absent: ignored
        for prog in progs:
            prog.release()
        out.release()


def test_frames_with_ids_keep_both_render_targets(gl, monkeypatch):
    # A frame with ids=True draws into its multisampled target, then the one-sample ID target:
    # both stay allocated for the next frame instead of replacing each other (74 MB at
    # 1280x720 with 4 samples, re-made twice a frame before).
    import terrell.rasterizer.targets as targets_module

    made = []
    target = targets_module.RenderTarget

    def counted(*args, **kwargs):
        made.append(args[2:])
        return target(*args, **kwargs)

    monkeypatch.setattr(targets_module, "RenderTarget", counted)
    sphere = SceneObject.builtin("sphere", 1.0, position=(0.0, 0.0, -4.0))
    scene = _scene([sphere], Camera.uniform(velocity=(0.5, 0.0, 0.0)), [SUN], samples=4)
    first = gl.render(scene, ids=True)
    made.clear()
    for _ in range(3):
        again = gl.render(scene, ids=True)
    assert made == []
    np.testing.assert_array_equal(again.object_ids, first.object_ids)
    np.testing.assert_array_equal(again.image, first.image)
