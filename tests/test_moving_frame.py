"""The frame of moving objects (issue: moving objects at the price of static ones): the
retarded-time Newton with the analytic slope, the compute stages run for all objects before
the draws, object view culling, and the frame profile."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import compare_images, fig14_car_on_orbit, with_and_without

from terrell.errors import SceneError
from terrell.physics.motion import (
    CircularOrbit,
    ConstantSpin,
    HyperbolicMotion,
    KeyframedSpin,
    UniformVelocity,
    vertex_positions,
)
from terrell.physics.projection import balls_outside_view, outside_view_caps, project_points
from terrell.physics.retarded import solve_retarded_times, uniform_delay_window
from terrell.rasterizer.frame_profile import NO_PROFILE, STAGES, FrameProfile
from terrell.rasterizer.motion_table import delay_window
from terrell.scene import (
    Camera,
    ImageSettings,
    Light,
    Material,
    RetardedTimeSettings,
    Scene,
    SceneObject,
    meshes,
)
from terrell.scene.framing import frame_camera


def _turn_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


SUN = Light(direction=np.array([-0.3, -1.0, -0.5]) / np.linalg.norm([-0.3, -1.0, -0.5]))
LIT = Material(temperature=6000.0, ambient=0.2, diffuse=0.8, specular=0.3, shininess=20.0)


def _scene(objects, camera, width=64, height=48, samples=1, guess="extrapolate"):
    return Scene(
        image=ImageSettings(width=width, height=height, samples=samples),
        camera=camera,
        lights=[SUN],
        objects=list(objects),
        retarded_time=RetardedTimeSettings(solver="newton", initial_guess=guess),
    )


# -- the solver's analytic slope ---------------------------------------------------------------


@pytest.mark.parametrize(
    "motion, spin",
    [
        # accelerated: the slope's dβ/dd and d(1/γ)/dd terms
        (HyperbolicMotion((-4.0, 0.0, -12.0), (0.3, 0.0, 0.0), (0.4, 0.0, 0.0)), None),
        # a keyframed spin: the slope from the table's two samples
        (
            CircularOrbit((0.0, 0.0, -9.0), 4.0, 0.85),
            KeyframedSpin([0.0, 50.0], [np.eye(3), _turn_y(np.pi / 2)]),
        ),
    ],
    ids=["hyperbolic", "keyframed spin"],
)
def test_gpu_retarded_times_match_numpy_for_accelerated_and_keyframed_motion(gl, motion, spin):
    obj = SceneObject.builtin("cube", 1.0, motion=motion, spin=spin)
    scene = _scene([obj], Camera.uniform(time=3.0), guess="current")
    got = gl.project(scene)[0]
    cam = frame_camera(scene)
    P = obj.mesh.positions.astype(float)
    ref = solve_retarded_times(
        P, obj.motion, obj.spin, cam.position, cam.time, "newton", delta=1e-10
    )
    assert got["converged"].all() and got["iterations"].max() <= 8
    # float32 delays of about 10: 2e-5 is a few units in their last place
    np.testing.assert_allclose(cam.time - got["delay"], ref.time, atol=2e-5)
    h = vertex_positions(P, ref.time, obj.motion, obj.spin) - cam.position
    np.testing.assert_allclose(got["emission_offset"], h, atol=1e-4)


# -- object view culling: its physics --------------------------------------------------------


def test_uniform_delay_window_is_the_brackets_of_the_general_window():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(100):
        v = rng.normal(size=3)
        v *= rng.uniform(0.0, 0.999) / np.linalg.norm(v)
        motion = UniformVelocity(rng.normal(size=3) * 10.0, v)
        f, t_hat, rho = rng.normal(size=3), rng.uniform(-5.0, 5.0), rng.uniform(0.0, 2.0)
        offset = motion.position(t_hat) - f
        if np.linalg.norm(offset) <= rho:
            assert uniform_delay_window(offset, v, 1.0 - v @ v, rho) is None
            continue
        got = uniform_delay_window(offset, v, 1.0 - v @ v, rho)
        want = delay_window(motion, rho, f, t_hat)  # regula falsi to 1e-10 (1 + d)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * (1.0 + want[1]))
        checked += 1
    assert checked > 80


def test_balls_outside_view_only_when_no_point_is_in_the_picture():
    # Independent check: points sampled in the balls, projected with the camera's aberration
    # (project_points), are all beyond the image whenever the balls are declared outside.
    rng = np.random.default_rng(3)
    cam = frame_camera(
        _scene([], Camera.uniform(velocity=(0.0, 0.0, -0.6), fov_y=50.0), width=160, height=90)
    )
    caps = outside_view_caps(cam, 0.0)
    outside = inside = 0
    for _ in range(300):
        centre = rng.normal(size=3) * 6.0
        radius = rng.uniform(0.05, 1.5)
        centres = centre + np.cumsum(rng.normal(size=(5, 3)) * 0.3, axis=0)
        if not balls_outside_view(centres, radius, caps):
            inside += 1
            continue
        outside += 1
        u = rng.normal(size=(400, 3))
        u *= (radius * rng.uniform(0.0, 1.0, (400, 1)) ** (1 / 3)) / np.linalg.norm(
            u, axis=1, keepdims=True
        )
        points = (centres[rng.integers(0, 5, 400)] + u) + cam.position
        clip, _ = project_points(points, cam)
        w = clip[:, 3]
        ndc = clip[:, :2] / np.where(w > 0.0, w, 1.0)[:, None]
        seen = (w > 0.0) & np.all(np.abs(ndc) <= 1.0, axis=1)
        assert not seen.any()
    assert outside > 30 and inside > 30
    # a ball around the camera is never outside
    assert not balls_outside_view(np.zeros((1, 3)), 1.0, caps)


# -- object view culling and the stage-by-stage compute in the renderer -----------------------


def _leaving_scene():
    # A cube that flies out of the view to the right, a sphere on an orbit that leaves it, and
    # a cube at rest beside the view: each culled at some t̂, drawn at others.
    cube = dataclasses.replace(
        SceneObject.builtin("cube", 1.0, motion=UniformVelocity((-2.0, 0.0, -8.0), (0.8, 0, 0))),
        material=LIT,
    )
    orbiter = dataclasses.replace(
        SceneObject.builtin(
            "sphere",
            0.6,
            motion=CircularOrbit((0.0, 0.0, -10.0), 7.0, 0.7),
            spin=ConstantSpin((0.0, 1.0, 0.0), 0.3),
        ),
        material=LIT,
    )
    aside = dataclasses.replace(
        SceneObject.builtin("cube", 0.5, position=(14, 0, -6)), material=LIT
    )
    return _scene([cube, orbiter, aside], Camera.uniform(fov_y=40.0), width=96, height=64)


@pytest.mark.filterwarnings("ignore:camera. no object is in view")  # the frames it leaves
def test_object_view_culling_leaves_every_picture_unchanged(gl, monkeypatch):
    scene = _leaving_scene()
    culled_frames = 0
    for t in (0.0, 6.0, 12.0, 18.0, 24.0, 30.0):
        monkeypatch.setattr(gl, "view_culling", True)
        gl.forget_history()
        culled = gl.render(scene, time=t)
        monkeypatch.setattr(gl, "view_culling", False)
        gl.forget_history()
        full = gl.render(scene, time=t)
        # float rounding only (another order of the draws): 1e-5
        compare_images(f"object-culling-{t:g}", culled.image, full.image, atol=1e-5)
        for a, b in zip(culled.objects, full.objects, strict=True):
            if a.primitives == 0 and b.primitives > 0:
                culled_frames += 1
                assert not b.visible  # what was culled showed no sample
    assert culled_frames >= 3


def test_objects_sharing_a_mesh_render_as_with_their_own_meshes(gl):
    # The compute stages of every object run before any draw: objects that share a mesh each
    # need their own work buffers (gpu_mesh.MeshUses).
    car = dataclasses.replace(
        SceneObject.builtin("cube", spin=ConstantSpin((0.0, 1.0, 0.0), 0.1032371)),
        mesh=meshes.train(0.3, cars=1),
        material=LIT,
    )
    shared = [
        dataclasses.replace(car, motion=CircularOrbit((0.0, 0.0, -32.0), 20.0, 0.9, phase_deg=p))
        for p in (-90.0, -72.8, -55.6)  # the first three cars of examples/fig14
    ]
    own = [dataclasses.replace(o, mesh=o.mesh.scaled(1.0)) for o in shared]
    assert len({id(o.mesh) for o in shared}) == 1 and len({id(o.mesh) for o in own}) == 3
    camera = Camera.uniform(position=(0.0, 6.0, 0.0), forward=(0.0, -0.2, -0.98), fov_y=50.0)
    a = gl.render(_scene(shared, camera, width=96, height=54), time=1.0)
    gl.forget_history()
    b = gl.render(_scene(own, camera, width=96, height=54), time=1.0)
    gl.forget_history()
    assert a.image.max() > 0.05
    np.testing.assert_array_equal(a.image, b.image)
    assert [o.primitives for o in a.objects] == [o.primitives for o in b.objects]


def test_frame_profile_counts_the_stages_and_one_counter_read(gl):
    scene = _leaving_scene()
    gl.render(scene, time=6.0)
    profile = FrameProfile(gl.ctx)
    gl.profile = profile
    try:
        result = gl.render(scene, time=6.2)
    finally:
        gl.profile = NO_PROFILE
    (frame,) = profile.frames
    assert set(frame["stage_ms"]) <= set(STAGES)
    assert {"prepare", "project", "factors", "draw", "finish"} <= set(frame["stage_ms"])
    assert all(ms >= 0.0 for ms in frame["stage_ms"].values())
    assert set(frame["object_cpu_ms"]) == {o.name for o in scene.objects}
    # the counters of every moving object in one read; one primitives query per object
    assert frame["syncs"]["counters"] == 1
    assert frame["syncs"]["query"] == len(result.objects)


# -- back-face culling ---------------------------------------------------------------------


def test_closed_meshes_are_recognised():
    from terrell.rasterizer.gpu_mesh import closed_outward

    assert closed_outward(meshes.cube()) and closed_outward(meshes.uv_sphere())
    assert closed_outward(meshes.train(1.0, cars=2))
    assert not closed_outward(meshes.grid())  # a sheet
    cube = meshes.cube()
    inside_out = dataclasses.replace(cube, triangles=cube.triangles[:, ::-1].copy())
    assert not closed_outward(inside_out)
    open_box = dataclasses.replace(cube, triangles=cube.triangles[2:].copy())
    assert not closed_outward(open_box)


@pytest.mark.parametrize(
    "motion, spin",
    [
        (CircularOrbit((1.0, 0.0, -5.0), 3.0, 0.8, phase_deg=20.0), ConstantSpin((0, 1, 1), 0.2)),
        (
            HyperbolicMotion((2.0, 1.0, -10.0), (0.6, 0.0, 0.0), (-0.3, 0.0, 0.0)),
            KeyframedSpin([0.0, 5.0], [np.eye(3), _turn_y(2.0)]),
        ),
        (UniformVelocity((0.0, 0.0, -4.0), (0.0, 0.95, 0.0)), None),
    ],
)
def test_camera_outside_body_inverts_the_vertex_worldline(motion, spin):
    # The camera placed on eq 13's world position h(t^) of an object-frame point P is inside
    # the body's box exactly when P is: the test inverts the forward map of physics.motion.
    from terrell.rasterizer.moving import MovingObjects

    obj = SceneObject.builtin("cube", 2.0, motion=motion, spin=spin)
    box = np.array([obj.mesh.positions.min(0), obj.mesh.positions.max(0)])
    rng = np.random.default_rng(7)
    for t_hat in (-3.0, 0.0, 2.5):
        inside = rng.uniform(0.98 * box[0], 0.98 * box[1], (20, 3))
        far = rng.normal(size=(20, 3))
        far = far / np.abs(far).max(1, keepdims=True) * 1.05 * box[1]  # just outside the box
        for points, expected in ((inside, False), (far, True)):
            cameras = vertex_positions(points, t_hat, obj.motion, obj.spin)
            got = [MovingObjects.camera_outside_body(obj, box, t_hat, f) for f in cameras]
            assert got == [expected] * len(points)


@pytest.mark.parametrize(
    "case",
    [
        "at rest, camera moving",
        "orbit with spin",
        "camera inside the cube",
        "long train passing",  # the camera within its bounding sphere, outside its box
        "passing the long train",
        "long train circling and spinning",  # the camera within the balls, outside the body
        "accelerating train, keyframed spin",
        "camera inside a spinning room",
        "cube passed at 0.95c",  # tessellated faces turned away, culled whole
    ],
)
def test_back_face_culling_leaves_the_picture_unchanged(gl, monkeypatch, case):
    # The triangles of a closed surface seen from behind are hidden by its front: leaving them
    # out changes no pixel beyond the samples of silhouette edges (MSAA off here), and halves
    # what is drawn; with the camera inside, nothing is left out. (Deferred shading off in
    # both: "auto" chooses it by the primitives drawn per pixel, which the culling halves.)
    monkeypatch.setattr(gl, "deferred_shading", False)
    if case == "at rest, camera moving":
        sphere = SceneObject.builtin("sphere", 1.0, position=(0.0, 0.0, -4.0), material=LIT)
        scene = _scene([sphere], Camera.uniform(velocity=(0.3, 0.0, -0.9)), 96, 64)
    elif case == "orbit with spin":
        car, camera = fig14_car_on_orbit(LIT)
        scene = _scene([car], camera, 96, 64)
    elif case == "cube passed at 0.95c":
        cube = SceneObject.builtin("cube", 3.0, position=(0.0, 0.5, -3.0), material=LIT)
        camera = Camera.uniform(velocity=(0.95, 0.0, 0.0), forward=(1.0, 0.0, -1.0), fov_y=70.0)
        scene = _scene([cube], camera, 96, 64)
    elif case == "camera inside the cube":
        room = SceneObject.builtin("cube", 10.0, position=(0.0, 0.0, 0.0), material=LIT)
        scene = _scene([room], Camera.uniform(velocity=(0.5, 0.0, 0.0)), 96, 64)
    elif case == "camera inside a spinning room":
        room = SceneObject.builtin(
            "cube",
            10.0,
            material=LIT,
            motion=CircularOrbit((0.0, 0.0, 0.0), 1.0, 0.3),
            spin=ConstantSpin((0.0, 1.0, 0.0), 0.05),
        )
        scene = _scene([room], Camera.uniform(), 96, 64)
    elif case == "long train circling and spinning":
        # turning with its orbit: the balls about its origin over the delay window hold the
        # camera (the train is 12 long, its orbit passes 4 from the camera), the train not
        rate = 0.5 / 8.0 / np.sqrt(1.0 - 0.5**2)  # the orbit's turn per unit proper time
        train = dataclasses.replace(
            SceneObject.builtin("cube", spin=ConstantSpin((0.0, 1.0, 0.0), rate)),
            mesh=meshes.train(0.2, cars=3),
            material=LIT,
            motion=CircularOrbit((0.0, 0.0, -12.0), 8.0, 0.5, phase_deg=-90.0),
        )
        camera = Camera.uniform(position=(0.0, 2.0, 0.0), forward=(0.0, -0.15, -1.0), fov_y=70.0)
        scene = _scene([train], camera, 96, 64)
    elif case == "accelerating train, keyframed spin":
        train = dataclasses.replace(
            SceneObject.builtin(
                "cube", spin=KeyframedSpin([0.0, 20.0], [np.eye(3), _turn_y(np.pi / 3)])
            ),
            mesh=meshes.train(0.2, cars=3),
            material=LIT,
            motion=HyperbolicMotion((2.0, 0.0, -10.0), (0.3, 0.0, 0.0), (-0.05, 0.0, 0.0)),
        )
        camera = Camera.uniform(position=(0.0, 1.0, 0.0), forward=(0.0, -0.1, -1.0), fov_y=70.0)
        scene = _scene([train], camera, 96, 64)
    else:
        train = dataclasses.replace(
            SceneObject.builtin("cube", position=(0.0, 0.0, -6.0)),
            mesh=meshes.train(0.5, cars=3),
            material=LIT,
        )
        if case == "long train passing":
            train = dataclasses.replace(
                train, motion=UniformVelocity((4.0, 0.0, -6.0), (-0.9, 0, 0))
            )
            camera = Camera.uniform(fov_y=60.0)
        else:
            camera = Camera.uniform(velocity=(0.9, 0.0, 0.0), fov_y=60.0)
        scene = _scene([train], camera, 96, 64)
        assert np.linalg.norm(train.mesh.positions, axis=1).max() > 6.0  # the sphere holds f
    culled, full = with_and_without(
        gl, monkeypatch, "back_face_culling", lambda: gl.render(scene, time=1.0)
    )
    assert full.image.max() > 0.05
    compare_images(f"back-faces-{case}", culled.image, full.image, atol=1e-5, max_bad=0.002)
    if case.startswith("camera inside"):
        assert culled.primitives == full.primitives
    else:
        assert culled.primitives < 0.65 * full.primitives


# -- motion tables kept from frame to frame ------------------------------------------------


@pytest.mark.parametrize(
    "motion",
    [
        CircularOrbit((0.0, 0.0, -30.0), 10.0, 0.9),
        HyperbolicMotion((-5.0, 0.0, -20.0), (0.9, 0.0, 0.0), (-0.2, 0.0, 0.0)),
        # passing within the radius of the camera: the window begins at d = 0
        CircularOrbit((0.0, 0.0, -3.0), 2.5, 0.5, phase_deg=100.0),
    ],
    ids=["orbit", "braking", "around the camera"],
)
@pytest.mark.parametrize("camera_speed", [0.0, 0.5])
def test_a_kept_motion_table_gives_the_samples_a_new_one_would(motion, camera_speed):
    # MotionTable.for_frame keeps the last frame's table while it covers the frame's delay
    # window and a new table would have the same spacing: then its window is the one
    # delay_window finds, and its interpolated motion equals a new table's (the same samples
    # on the same time grid; a moving camera's offset added in float64).
    from terrell.rasterizer.motion_table import MotionTable

    radius = 2.0
    table, kept = None, 0
    for k in range(40):
        t_hat = 10.0 + k / 7.0
        f = np.array([0.0, camera_speed * t_hat, 0.0])
        new = MotionTable.build(motion, None, radius, f, t_hat)
        table = MotionTable.for_frame(table, motion, None, radius, f, t_hat)
        if table.data is new.data:
            continue  # built anew
        kept += 1
        near = np.linalg.norm(motion.position(t_hat) - f) < radius
        assert (new.window[0] == 0.0) >= near  # the camera within the radius: from d = 0
        assert table.step == new.step
        np.testing.assert_allclose(table.window, new.window, rtol=0, atol=1e-9 * new.window[1])
        d = np.linspace(*new.window, 257)
        got, want = table.state_at(d), new.state_at(d)
        for key in ("origin", "beta", "inv_gamma", "proper_time"):
            np.testing.assert_allclose(got[key], want[key], rtol=1e-12, atol=1e-12)
    assert kept >= 20


def test_the_same_frame_again_keeps_its_motion_table(gl):
    # Rendering the frame's t̂ and camera again reuses the frame's motion table as it is
    # (no window search), and the retarded times and factors come out the same.
    car, camera = fig14_car_on_orbit(Material())
    scene = Scene(camera=camera, objects=[car], image=ImageSettings(width=160, height=90))
    gl.forget_history()
    first = gl.project(scene, time=0.5)[0]  # (no history: both solves start from t̂)
    table = gl.moving._states.get(car).motion_table
    again = gl.project(scene, time=0.5)[0]
    assert gl.moving._states.get(car).motion_table is table
    for name in ("delay", "clip", "factors"):
        np.testing.assert_array_equal(first[name], again[name], err_msg=name)
    gl.project(scene, time=0.6)
    assert gl.moving._states.get(car).motion_table is not table  # moved on: followed
    gl.forget_history()


# -- the spin speed check ---------------------------------------------------------------------


def test_spin_speed_points_give_the_largest_vertex_speed_exactly():
    # Against every vertex: the hull of the projections perpendicular to the object-frame spin
    # axis holds the fastest vertex (the speed is convex in P), at any time, orientation and
    # spin (a mesh's bounding box would overstate it).
    from terrell.physics.motion import spin_speed_points, spinning_vertex_speed

    rng = np.random.default_rng(11)
    mesh = meshes.uv_sphere()
    for _ in range(30):
        axis = rng.normal(size=3)
        initial = _turn_y(rng.uniform(0, 6.3)) @ np.linalg.qr(rng.normal(size=(3, 3)))[0]
        if np.linalg.det(initial) < 0:
            initial = -initial
        spin = ConstantSpin(axis, rng.uniform(-0.3, 0.3), initial)
        motion = CircularOrbit((0.0, 0.0, -8.0), 4.0, rng.uniform(0.0, 0.8))
        points = spin_speed_points(mesh.positions, initial.T @ spin.axis)
        assert len(points) < mesh.n_vertices / 10
        for t in rng.uniform(-20.0, 20.0, 4):
            want = spinning_vertex_speed(mesh.positions, motion, spin, t)
            assert spinning_vertex_speed(points, motion, spin, t) == pytest.approx(want, 1e-12)


def test_a_spinning_sphere_slower_than_light_is_not_refused(gl):
    # A unit sphere on a 0.8c orbit spinning at 0.3: its fastest vertex moves at 0.98c, a
    # corner of its bounding box at 1.001c (at t = 1.6): the check holds the vertices, not
    # the box, to c.
    from terrell.scene.loader import loads_scene

    scene = loads_scene(
        "[image]\nwidth = 48\nheight = 32\n[camera]\n[[lights]]\ndirection = [0, -1, 0]\n"
        '[[objects]]\nshape = "sphere"\n'
        'motion = {type = "orbit", centre = [0, 0, -8], radius = 4, speed = 0.8}\n'
        "spin = {axis = [0, 1, 0], rate = 0.3}\n"
    )
    for t in (0.0, 1.6, 3.2):
        assert np.all(np.isfinite(gl.render(scene, time=t).image))


def test_spin_speed_drift_bound_holds_between_any_two_times():
    # |s(t1) - s(t0)| <= D |t1 - t0| for the largest vertex speed s of a constant spin on a
    # circular orbit or in uniform motion, any spin axis (the bound the renderer uses to skip
    # the exact check: spin_speed_drift_bound).
    from terrell.physics.motion import (
        UniformVelocity,
        spin_speed_drift_bound,
        spinning_vertex_speed,
    )

    rng = np.random.default_rng(5)
    points = meshes.train(0.3, cars=1).positions
    for k in range(40):
        axis = rng.normal(size=3)
        spin = ConstantSpin(axis, rng.uniform(-0.4, 0.4))
        if k % 2:
            motion = CircularOrbit((0.0, 0.0, -8.0), rng.uniform(2.0, 30.0), rng.uniform(0, 0.9))
        else:
            motion = UniformVelocity((1.0, 2.0, -5.0), rng.uniform(-0.5, 0.5, 3))
        unit = spin.axis / np.linalg.norm(spin.axis)
        reach = float(np.linalg.norm(np.cross(points, unit), axis=1).max())
        drift = spin_speed_drift_bound(motion, spin, reach)
        t = np.sort(rng.uniform(-30.0, 30.0, 12))
        s = np.array([spinning_vertex_speed(points, motion, spin, ti) for ti in t])
        for a in range(len(t)):
            for b in range(a + 1, len(t)):
                assert abs(s[b] - s[a]) <= drift * (t[b] - t[a]) * (1 + 1e-9) + 1e-12
    hyperbolic = HyperbolicMotion((0, 0, -3), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0))
    assert spin_speed_drift_bound(hyperbolic, spin, 1.0) is None


def test_a_spin_that_reaches_c_later_is_still_refused(gl):
    # The renderer skips the exact spin check while the drift bound says the speed cannot
    # have reached c since the last check; a spin fine at t = 0 but faster than light from
    # t = 4.5 on (its rim at 0.919c, then 1.004c) is refused there, frame after frame.
    from terrell.physics.motion import spinning_vertex_speed

    orbit = CircularOrbit((0.0, 0.0, -8.0), 4.0, 0.8, phase_deg=120.0)
    obj = SceneObject.builtin("sphere", motion=orbit, spin=ConstantSpin((1.0, 0.0, 0.0), 0.34))
    scene = Scene(
        image=ImageSettings(width=48, height=32),
        lights=[Light()],
        objects=[obj],
    )
    times = np.arange(0.0, 8.0, 0.125)
    speeds = [spinning_vertex_speed(obj.mesh.positions, orbit, obj.spin, t) for t in times]
    assert speeds[0] < 1.0 and max(speeds) >= 1.0
    for t, speed in zip(times, speeds, strict=True):
        if speed < 1.0:
            gl.render(scene, time=float(t))
        else:
            with pytest.raises(SceneError, match="faster than light"):
                gl.render(scene, time=float(t))
