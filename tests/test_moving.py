"""Moving objects on the GPU (paper §4): retarded times, apparent positions and shapes,
object-frame shading, clocks, and the camera and objects moving together."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.physics.lorentz import boost
from terrell.physics.motion import (
    CircularOrbit,
    ConstantSpin,
    KeyframedObjectMotion,
    vertex_positions,
)
from terrell.physics.projection import clip_to_pixels
from terrell.physics.retarded import retarded_time_uniform, solve_retarded_times
from terrell.scene import (
    Camera,
    ImageSettings,
    Light,
    Material,
    RetardedTimeSettings,
    Scene,
    SceneObject,
)
from terrell.scene.framing import frame_camera

LUMA = np.array([0.2126, 0.7152, 0.0722])


def _scene(objects, camera, lights=(), solver="auto", guess="extrapolate", **image):
    image = {"width": 64, "height": 48, "samples": 1, **image}
    return Scene(
        image=ImageSettings(**image),
        camera=camera,
        lights=list(lights),
        objects=list(objects),
        retarded_time=RetardedTimeSettings(solver=solver, initial_guess=guess),
    )


def _emitter(temperature=1e5, emission=1.0, **kw):
    return Material(
        temperature=temperature, ambient=0.0, diffuse=0.0, specular=0.0, emission=emission, **kw
    )


SUN = Light(direction=np.array([-0.3, -1.0, -0.5]) / np.linalg.norm([-0.3, -1.0, -0.5]))


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
def test_gpu_retarded_times_match_the_closed_form(gl, beta):
    sphere = SceneObject.builtin(
        "sphere", 1.0, position=(-6.0, 0.5, -5.0), velocity=(beta, 0.0, 0.1 * beta)
    )
    scene = _scene([sphere], Camera.uniform(time=4.0))
    got = gl.project(scene)[0]
    cam = frame_camera(scene)
    world = vertex_positions(sphere.mesh.positions.astype(float), 0.0, sphere.motion, sphere.spin)
    want = retarded_time_uniform(world, sphere.motion.velocity(0.0), cam.position, cam.time)
    delay = cam.time - want
    np.testing.assert_allclose(got["delay"], delay, rtol=1e-6)  # float32 on the GPU
    assert got["converged"].all()


@pytest.mark.parametrize("solver", ["closed-form", "newton", "fixed-point"])
def test_every_solver_converges_at_099(gl, solver):
    sphere = SceneObject.builtin("sphere", 1.0, position=(-30.0, 0.0, -5.0), velocity=(0.99, 0, 0))
    scene = _scene([sphere], Camera.uniform(time=20.0), solver=solver, guess="current")
    # Head-on near c the emission is ~1000 in the past and eq 14 contracts by ~0.99 per
    # step: from guess (1) it needs ~2300 steps (the paper's slow case), so raise the cap.
    scene.retarded_time.max_iterations = 5000
    got = gl.project(scene)[0]
    assert got["converged"].all()
    cam = frame_camera(scene)
    world = sphere.mesh.positions.astype(float) * [1 / 7.0888, 1, 1] + sphere.position
    want = cam.time - retarded_time_uniform(world, (0.99, 0, 0), cam.position, cam.time)
    tol = 2e-3 if solver == "fixed-point" else 1e-5  # eq 15 stops within delta/(1 - v)
    np.testing.assert_allclose(got["delay"], want, rtol=tol, atol=tol)
    if solver == "newton":
        # Newton from guess (1), t = t^, at 0.99c: |F''| is small next to F' >= 1 - v, so the
        # iteration is quadratic after the first step; measured 4, asserted <= 6.
        assert got["iterations"].max() <= 6


def test_gpu_retarded_times_for_an_orbit_with_spin_match_numpy(gl):
    obj = SceneObject.builtin(
        "cube",
        1.0,
        motion=CircularOrbit((0.0, 0.0, -8.0), 4.0, 0.8),
        spin=ConstantSpin((0.0, 1.0, 0.0), 0.2),
    )
    scene = _scene([obj], Camera.uniform(time=2.0), solver="newton")
    got = gl.project(scene)[0]
    cam = frame_camera(scene)
    P = obj.mesh.positions.astype(float)
    ref = solve_retarded_times(
        P, obj.motion, obj.spin, cam.position, cam.time, "newton", delta=1e-10
    )
    assert got["converged"].all() and got["iterations"].max() <= 6
    np.testing.assert_allclose(cam.time - got["delay"], ref.time, atol=2e-5)
    h = vertex_positions(P, ref.time, obj.motion, obj.spin) - cam.position
    np.testing.assert_allclose(got["emission_offset"], h, atol=1e-4)


def test_history_makes_guesses_2_and_3_cheaper(gl):
    obj = SceneObject.builtin(
        "cube", 1.0, motion=CircularOrbit((0.0, 0.0, -8.0), 4.0, 0.9), spin=None
    )
    counts = {}
    for guess in ("current", "previous", "extrapolate"):
        scene = _scene([obj], Camera.uniform(), solver="fixed-point", guess=guess)
        gl.forget_history()
        total = []
        for k in range(6):
            res = gl.project(scene, time=1.0 + k / 30.0, advance=True)[0]
            assert res["converged"].all()
            total.append(res["iterations"].mean())
        counts[guess] = np.mean(total[2:])
    assert counts["extrapolate"] < counts["previous"] < counts["current"]


@pytest.mark.parametrize("guess", ["current", "previous", "extrapolate"])
def test_one_fixed_point_step_from_each_initial_guess(gl, guess):
    # Two converged frames at t^ = 5 and 6, then one eq-14 step at t^ = 8: the GPU's delay is
    # phi(d0) = |h(t^ - d0) - f| of its initial guess d0, which is t^ (d0 = 0), the last
    # frame's emission time (d0 = d1 + 2) or the linear extrapolation of the delays of the two
    # frames (d0 = d1 + (d1 - d0') * 2/1), each computed here from the closed form.
    obj = SceneObject.builtin("cube", 1.0, position=(-12.0, 0.5, -6.0), velocity=(0.9, 0, 0))
    scene = _scene([obj], Camera.uniform(), solver="fixed-point", guess=guess)
    scene.retarded_time.tolerance = 1e-9
    gl.forget_history()
    cam = frame_camera(scene)
    world = vertex_positions(obj.mesh.positions.astype(float), 0.0, obj.motion, obj.spin)
    delays = []
    for t_hat in (5.0, 6.0):
        res = gl.project(scene, time=t_hat, advance=True)[0]
        assert res["converged"].all()
        want = t_hat - retarded_time_uniform(world, (0.9, 0, 0), cam.position, t_hat)
        np.testing.assert_allclose(res["delay"], want, rtol=2e-6)
        delays.append(want)
    scene.retarded_time.max_iterations = 1
    got = gl.project(scene, time=8.0, advance=True)[0]["delay"]
    guesses = {
        "current": np.zeros_like(delays[1]),
        "previous": delays[1] + 2.0,
        "extrapolate": delays[1] + (delays[1] - delays[0]) * 2.0,
    }
    P = obj.mesh.positions.astype(float)
    phi = {
        name: np.linalg.norm(
            vertex_positions(P, 8.0 - d0, obj.motion, obj.spin) - cam.position, axis=1
        )
        for name, d0 in guesses.items()
    }
    np.testing.assert_allclose(got, phi[guess], rtol=1e-5)
    for other in set(guesses) - {guess}:  # the guesses' steps differ by 0.1 or more
        assert np.abs(phi[other] - got).min() > 0.1


def _start_for(apparent, beta, t_hat):
    """Origin at t = 0 of an object moving with ``beta`` (3,) whose centre emits, for the
    camera event (t_hat, 0), from the world point ``apparent``."""
    apparent = np.asarray(apparent, dtype=float)
    t_emit = t_hat - np.linalg.norm(apparent)
    return apparent - np.asarray(beta, dtype=float) * t_emit


def _centroid(image):
    lum = image @ LUMA
    ys, xs = np.mgrid[0 : image.shape[0], 0 : image.shape[1]] + 0.5
    return np.array([(xs * lum).sum(), (ys * lum).sum()]) / lum.sum()


@pytest.mark.parametrize("beta", [0.5, 0.9])
def test_small_moving_sphere_appears_at_its_retarded_position(gl, beta):
    start = _start_for((-2.0, 0.0, -10.0), (beta, 0, 0), 5.0)
    sphere = SceneObject.builtin(
        "sphere", 0.1, position=start, velocity=(beta, 0.0, 0.0), material=_emitter()
    )
    scene = _scene([sphere], Camera.uniform(time=5.0, fov_y=50.0), width=301, height=201)
    image = gl.render(scene, samples=4).image
    cam = frame_camera(scene)
    t_ret = retarded_time_uniform(sphere.position[None], (beta, 0, 0), cam.position, cam.time)
    centre = sphere.position + np.array([beta, 0, 0]) * t_ret[0]
    view = (centre - cam.position) @ cam.view_rotation().T
    clip = np.concatenate([view, [1.0]]) @ cam.projection_matrix().T
    want = clip_to_pixels(clip[None], cam.width, cam.height)[0]
    naive = clip_to_pixels(
        (
            np.concatenate(
                [
                    (sphere.position + [beta * cam.time, 0, 0] - cam.position)
                    @ cam.view_rotation().T,
                    [1.0],
                ]
            )
            @ cam.projection_matrix().T
        )[None],
        cam.width,
        cam.height,
    )[0]
    assert np.linalg.norm(_centroid(image) - want) < 1.0
    assert np.linalg.norm(naive - want) > 20  # light-travel delay matters here


def test_uniformly_moving_cube_has_the_contracted_retarded_length(gl):
    # A cube moving at 0.8c along x, seen from far away almost perpendicular to its motion:
    # its apparent length is the width of the set of emission points on the past light cone.
    beta = 0.8
    start = _start_for((0.0, 0.0, -60.0), (beta, 0, 0), 110.0)
    cube = SceneObject.builtin(
        "cube", 2.0, position=start, velocity=(beta, 0.0, 0.0), material=_emitter()
    )
    scene = _scene([cube], Camera.uniform(time=110.0, fov_y=8.0), width=400, height=100)
    image = gl.render(scene, samples=1).image
    cols = np.nonzero((image @ LUMA).max(axis=0) > 0)[0]
    got_px = cols.max() - cols.min() + 1
    cam = frame_camera(scene)
    # Reference: the retarded emission points of the cube's vertices, projected.
    P = cube.mesh.positions.astype(float)
    world0 = vertex_positions(P, 0.0, cube.motion, cube.spin)
    t = retarded_time_uniform(world0, (beta, 0, 0), cam.position, cam.time)
    pts = world0 + np.outer(t, [beta, 0, 0]) - cam.position
    clip = np.column_stack([pts @ cam.view_rotation().T, np.ones(len(pts))])
    px = clip_to_pixels(clip @ cam.projection_matrix().T, cam.width, cam.height)
    want_px = px[:, 0].max() - px[:, 0].min()
    assert abs(got_px - want_px) <= 2.0
    uncontracted = want_px * 1.0 / 0.6  # without the 1/gamma of eq 12 it would be longer
    assert abs(got_px - uncontracted) > 10


def test_sphere_moving_past_a_static_camera_matches_camera_moving_past_the_sphere(gl):
    # Paper figs. 9 and 13: the same relative motion gives the same outline; the shading
    # differs because the light is at rest in a different frame relative to the sphere.
    beta = 0.99
    forward = (np.cos(np.radians(40)), 0.0, -np.sin(np.radians(40)))
    moving_camera = Camera.uniform(
        velocity=(beta, 0, 0), forward=forward, time=50.144499, fov_y=75.0
    )
    static_sphere = SceneObject.builtin("sphere", 6.0, position=(0.0, 2.0, -20.0))
    fig9 = _scene([static_sphere], moving_camera, [SUN], width=96, height=72)
    # The same sphere in the camera's frame: boost the camera event to the origin.
    cam9 = frame_camera(fig9)
    event = boost(np.array([0.0, 0.0 - cam9.position[0], 2.0, -20.0]), (beta, 0, 0))
    start = event[1:] - np.array([-beta, 0, 0]) * event[0]  # its position at camera time 0
    moving_sphere = SceneObject.builtin("sphere", 6.0, position=start, velocity=(-beta, 0, 0))
    fig13 = _scene(
        [moving_sphere], Camera.uniform(forward=forward, fov_y=75.0), [SUN], width=96, height=72
    )
    a, b = gl.render(fig9, ids=True), gl.render(fig13, ids=True)
    cover_a, cover_b = a.object_ids >= 0, b.object_ids >= 0
    assert cover_a.sum() > 200
    assert np.sum(cover_a != cover_b) <= 0.03 * cover_a.sum()
    both = cover_a & cover_b
    lum_a, lum_b = a.image[both] @ LUMA, b.image[both] @ LUMA
    assert np.median(np.abs(np.log(lum_a + 1e-12) - np.log(lum_b + 1e-12))) > 0.5


def test_with_every_velocity_zero_the_moving_path_draws_the_static_picture(gl):
    still = KeyframedObjectMotion([0.0, 10.0], [[0.5, 0.2, -5.0], [0.5, 0.2, -5.0]])
    moving_path = SceneObject.builtin("sphere", 1.0, motion=still)
    static = SceneObject.builtin("sphere", 1.0, position=(0.5, 0.2, -5.0))
    a = gl.render(_scene([moving_path], Camera.uniform(time=3.0), [SUN])).image
    b = gl.render(_scene([static], Camera.uniform(time=3.0), [SUN])).image
    np.testing.assert_allclose(a, b, atol=2e-3)
    assert a.max() > 0.05


def test_an_object_at_rest_in_the_camera_frame_looks_as_at_rest(gl):
    v = (0.0, 0.0, -0.9)
    with_camera = SceneObject.builtin(
        "cube",
        1.5,
        position=(0.3, 0.1, -6.0),
        velocity=v,
        euler_deg=(20, 30, 0),
        material=_emitter(8000.0),
    )
    at_rest = SceneObject.builtin(
        "cube",
        1.5,
        position=(0.3, 0.1, -6.0 * 1.0),
        euler_deg=(20, 30, 0),
        material=_emitter(8000.0),
    )
    gamma = 1.0 / np.sqrt(1 - 0.81)
    # Both share the camera's rest frame: the cube's origin is 6 away there, i.e. 6/gamma in
    # the world frame at the camera's time 0 (simultaneity differs, but the cube's origin
    # is on the camera's axis of motion, where it does not matter for the camera event).
    with_camera = SceneObject.builtin(
        "cube",
        1.5,
        position=(0.3 / 1.0, 0.1, -6.0 / gamma),
        velocity=v,
        euler_deg=(20, 30, 0),
        material=_emitter(8000.0),
    )
    moving = gl.render(_scene([with_camera], Camera.uniform(velocity=v), width=96, height=72))
    still = gl.render(_scene([at_rest], Camera.uniform(), width=96, height=72))
    diff = np.abs(moving.image - still.image).max(axis=-1)
    assert np.mean(diff > 0.02 * still.image.max()) < 0.02


def test_blinking_light_runs_on_the_retarded_proper_time(gl):
    # An emitter approaching head-on at 0.6c blinks with proper period 1: the camera sees it
    # blink with period 1/eta = 0.5 (temporal Doppler effect).
    beta = 0.6
    lamp = SceneObject.builtin(  # a cube: its front face is flat, all at one delay
        "cube",
        0.6,
        position=(0.0, 0.0, -40.0),
        velocity=(0.0, 0.0, beta),
        material=_emitter(blink_period=1.0, blink_duty=0.5),
    )
    # Switches fall at t^ = 39.76 + k/4; samples sit midway between them.
    times = np.arange(0.0, 6.0, 0.05) + 41.035
    on = []
    for t in times:
        image = gl.render(_scene([lamp], Camera.uniform(time=t, fov_y=5.0)), time=t).image
        on.append(image[23:25, 31:33].max() > 0)  # the pixels around the image centre
    on = np.array(on)
    # The centre pixels see the lamp's front face: 0.3/gamma in front of its centre (eq 12).
    pole = lamp.position + [0.0, 0.0, 0.3 * np.sqrt(1 - beta**2)]
    t_ret = np.array(
        [retarded_time_uniform(pole[None], (0, 0, beta), np.zeros(3), t)[0] for t in times]
    )
    tau = t_ret * np.sqrt(1 - beta**2)
    want = (tau % 1.0) < 0.5
    assert np.mean(on == want) > 0.95
    switches = np.count_nonzero(np.diff(on.astype(int)))
    assert switches >= 20  # 6 s seen at period 0.5: about 24 switches (at rest it would be 12)


def test_moving_object_gouraud_is_close_to_phong(gl):
    # Relativistic Gouraud (XYZ per vertex, interpolated) against per-fragment Phong on the
    # 1520-triangle sphere at 0.8c with a highlight: docs/shading.md estimates 0.1-0.4 % away
    # from the terminator and highlight. Measured (446 pixels): median 0.087 %, 90th
    # percentile 1.6 % (the highlight and the terminator); asserted 0.5 % and 5 %. Phong
    # itself is held to a CPU evaluation in tests/test_moving_lit.py.
    obj = SceneObject.builtin(
        "sphere",
        1.5,
        position=_start_for((-1.0, 0.0, -8.0), (0.8, 0, 0), 3.0),
        velocity=(0.8, 0.0, 0.0),
        material=Material(temperature=5500.0, specular=0.4, emission=0.02),
    )
    scene = _scene([obj], Camera.uniform(time=3.0), [SUN], width=96, height=72)
    phong = gl.render(scene).image
    scene.image.shading = "gouraud"
    gouraud = gl.render(scene).image
    assert np.all(np.isfinite(gouraud)) and gouraud.max() > 0
    mask = (phong @ LUMA) > 0.05 * (phong @ LUMA).max()
    assert mask.sum() > 300
    rel = np.abs(gouraud[mask] @ LUMA - phong[mask] @ LUMA) / (phong[mask] @ LUMA)
    assert np.median(rel) < 0.005
    assert np.quantile(rel, 0.9) < 0.05
    assert np.median(rel) > 1e-5  # two different interpolations, not one picture twice


def test_delay_window_holds_every_vertex_delay_and_is_tight():
    # The motion table's window (motion_table.delay_window, regula falsi) against a plain
    # bisection of d = |g(t^ - d) + P - f| for points P within the radius: every delay inside,
    # and the window's ends are the fixed points of d -> |g(t^ - d) - f| -/+ radius.
    from terrell.physics.motion import HyperbolicMotion
    from terrell.rasterizer.motion_table import delay_window

    rng = np.random.default_rng(5)
    radius, f, t_hat = 2.0, np.array([0.5, 0.0, 1.0]), 10.0
    for motion in (
        CircularOrbit((0.0, 0.0, -30.0), 10.0, 0.9),
        HyperbolicMotion((-5.0, 0.0, -20.0), (0.9, 0.0, 0.0), (-0.2, 0.0, 0.0)),
        CircularOrbit((0.0, 0.0, -3.0), 2.5, 0.99),  # the camera inside the window's sphere
    ):
        evaluations = []

        class Counted:  # the motion, counting delay_window's evaluations
            def position(self, t, motion=motion, evaluations=evaluations):
                evaluations.append(t)
                return motion.position(t)

        d_min, d_max = delay_window(Counted(), radius, f, t_hat)
        assert len(evaluations) <= 50  # regula falsi; 80 bisection steps a bound took ~170
        for d, offset in ((d_min, -radius), (d_max, radius)):
            if d > 0.0:
                phi = np.linalg.norm(motion.position(t_hat - d) - f) + offset
                assert abs(d - phi) <= 1e-9 * (1.0 + d)
        points = rng.normal(size=(200, 3))
        points *= radius * rng.uniform(0.0, 1.0, (200, 1)) / np.linalg.norm(points, axis=1)[:, None]
        lo, hi = np.zeros(200), np.full(200, 1e4)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            excess = mid - np.linalg.norm(motion.position(t_hat - mid) + points - f, axis=1)
            lo, hi = np.where(excess < 0.0, mid, lo), np.where(excess < 0.0, hi, mid)
        assert np.all(d_min <= lo) and np.all(hi <= d_max)


def test_motion_table_interpolation_error_is_small():
    # The GPU's table (CPU emulation in motion_table.py) for a 0.9c orbit and a braking
    # rocket, against the exact motion: the bound stated in docs/retarded-time.md.
    from terrell.physics.motion import HyperbolicMotion
    from terrell.rasterizer.motion_table import MotionTable

    for motion in (
        CircularOrbit((0.0, 0.0, -30.0), 10.0, 0.9),
        HyperbolicMotion((-5.0, 0.0, -20.0), (0.9, 0.0, 0.0), (-0.2, 0.0, 0.0)),
    ):
        table = MotionTable.build(motion, None, 2.0, np.zeros(3), 10.0)
        d = np.linspace(table.start, table.start + table.step * (table.samples - 1), 5001)
        state = table.state_at(d)
        t = 10.0 - d
        assert np.abs(state["origin"] - motion.position(t)).max() < 1e-9
        assert np.abs(state["beta"] - motion.velocity(t)).max() < 1e-5
        assert np.abs(state["proper_time"] - motion.proper_time(t)).max() < 1e-9
