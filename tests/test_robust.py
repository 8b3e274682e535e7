"""Regression tests of robustness (issue 14): one per cause the fuzzing found, and the state a
failed frame leaves behind.

Each cause ended in a traceback, a refused valid scene or a broken renderer before; here it
ends in a SceneError naming the file and field, a warning, or a finite picture.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import terrell
from terrell.errors import RenderError, SceneError, SceneWarning
from terrell.image import tone_map
from terrell.physics.motion import CallableObjectMotion, HyperbolicMotion
from terrell.scene import Light, Material, Scene, SceneObject, load_scene, loads_scene

SMALL = "[image]\nwidth = 16\nheight = 12\nsamples = 1\n"
CAM = "[camera]\n"
LIGHT = "[[lights]]\ndirection = [0.0, -1.0, -1.0]\n"
CUBE = '[[objects]]\nshape = "cube"\nposition = [0.0, 0.0, -4.0]\n'
GOOD = SMALL + CAM + LIGHT + CUBE


def _write(tmp_path, text: str | bytes, name: str = "scene.toml"):
    path = tmp_path / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


def _refused(path, field: str | None, fragment: str) -> SceneError:
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: "), msg
    if field is not None:
        assert f": {field}: " in msg, msg
    assert fragment in msg, msg
    return info.value


@pytest.fixture(scope="module")
def good_image(renderer):
    return renderer.render(loads_scene(GOOD)).image


# -- the causes of the table -------------------------------------------------------------


def test_an_object_without_a_retarded_time_is_warned_about_and_not_drawn(gl):
    # Uniformly accelerated from x = -inf: before t = -1 no light from it has reached x = 0.
    text = (
        SMALL
        + CAM
        + "time = -10\n"
        + LIGHT
        + CUBE
        + '[[objects]]\nshape = "sphere"\nposition = [0.0, 0.0, -10.0]\n'
        + 'motion = {type = "hyperbolic", acceleration = [1.0, 0.0, 0.0]}\n'
    )
    scene = loads_scene(text, path="accel.toml")
    with pytest.warns(SceneWarning, match=r"accel\.toml: objects\[1\]: no retarded time"):
        result = gl.render(scene)
    assert [o.primitives for o in result.objects][1] == 0
    assert result.objects[0].primitives > 0 and np.all(np.isfinite(result.image))
    alone = gl.render(loads_scene(SMALL + CAM + "time = -10\n" + LIGHT + CUBE)).image
    np.testing.assert_array_equal(result.image, alone)  # the frame is the cube's alone


def test_moving_scene_near_t2_warns_about_the_rocket_and_renders(gl):
    # tests/data/scenes/moving.toml near t̂ = 2: the hyperbolic "rocket" (z = 0.25 − 5√(1 +
    # 0.04 (t − 3.75)²)) sends light toward +z only along z − t < −3.5, and the camera's z − t
    # is −t̂ ≈ −2: no light it emitted reaches the camera. A warning naming it, not a raw
    # ValueError from the motion table; the other three objects are drawn.
    base = load_scene("tests/data/scenes/moving.toml")
    image = dataclasses.replace(base.image, width=16, height=12, samples=1)
    for t_hat in (1.9, 1.99, 2.0, 2.01, 2.1):
        scene = dataclasses.replace(
            base, image=image, camera=dataclasses.replace(base.camera, time=t_hat)
        )
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = gl.render(scene)
        unseen = [str(w.message) for w in caught if issubclass(w.category, SceneWarning)]
        assert any("objects[2]: no retarded time" in m and "'rocket'" in m for m in unseen), (
            t_hat,
            unseen,
        )
        primitives = {o.name: o.primitives for o in result.objects}
        assert primitives["rocket"] == 0 and np.all(np.isfinite(result.image)), t_hat
        assert all(primitives[n] >= 0 for n in ("passing", "train", "drone"))


def test_an_orbit_too_small_for_the_motion_table_is_a_scene_error(gl, tmp_path):
    # An orbit of radius 1e-3 at 0.9c turns 143 times per unit time: the frame's motion
    # table (1024 samples over the object's light delays, about 2) cannot follow it, and the
    # vertices' retarded times converged to nothing after every iteration of the budget. The
    # object (a sliver 1e-6 wide along the orbit's axis) is thin enough for eq 13 to keep its
    # vertices slower than light on that orbit (test_an_orbit_whose_vertices_outrun_light...).
    (tmp_path / "rod.obj").write_text("v 0 -1 0\nv 0 1 0\nv 1e-6 0 0\nf 1 2 3\n")
    orbit = 'motion = {type = "orbit", centre = [0.0, 0.0, -6.0], radius = R, speed = 0.9}\n'
    text = SMALL + CAM + LIGHT + '[[objects]]\nmesh = "rod.obj"\n' + orbit
    path = _write(tmp_path, text.replace("R", "1e-3"), "orbit.toml")
    with pytest.raises(SceneError) as info:
        gl.render(load_scene(path))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: objects[0].motion.radius: "), msg
    smallest = float(msg.split("radius >= ")[1].split(" ")[0])
    # 8 steps of a table spanning the rod's delays ≈ its length 2: r = 8 Δd v / 2π, the step
    # the power of two at most 2 / 1023 (motion_table.MotionTable)
    step = 2.0 ** math.floor(math.log2(2.0 / 1023))
    assert smallest == pytest.approx(8 * step * 0.9 / (2 * math.pi), rel=0.05)
    # the renderer is as good as before, and an orbit it follows still converges
    cube = SMALL + CAM + LIGHT + '[[objects]]\nshape = "cube"\n' + orbit.replace("R", "4.0")
    result = gl.render(loads_scene(cube))
    assert result.objects[0].retarded.unconverged == 0 and np.all(np.isfinite(result.image))


def _orbiting_cube(radius: float, speed: float = 0.9, extra: str = "", phase: float = 0.0) -> str:
    return (
        SMALL
        + CAM
        + extra
        + LIGHT
        + '[[objects]]\nshape = "cube"\nmotion = {type = "orbit", centre = [0.0, 0.0, -15.0], '
        + f"radius = {radius!r}, speed = {speed!r}, phase = {phase!r}}}\n"
    )


def _smallest_radius(speed: float, rho: float) -> float:
    """k v³ ρ / (1 − v), k = γ / (γ + 1): where eq 13's outer vertex reaches c."""
    gamma = 1.0 / math.sqrt(1.0 - speed * speed)
    return gamma / (gamma + 1.0) * speed**3 * rho / (1.0 - speed)


def test_the_vertex_speed_of_an_orbit_is_that_of_the_tabulated_vertex_worldlines():
    """The closed form v (1 + k v² ρ / r) against central differences of the vertices'
    worldlines as the renderer evaluates them (the motion table's CPU twin), over one turn."""
    from terrell.physics.motion import CircularOrbit, ConstantSpin, FixedOrientation
    from terrell.physics.retarded import tabulate_motion
    from terrell.physics.vertex_speed import (
        orbit_plane_extent,
        orbiting_vertex_speed,
        spinning_orbit_vertex_speed,
    )
    from terrell.scene.model import euler_rotation

    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    rotation = euler_rotation([20.0, 35.0, 0.0])
    for radius, speed, axis in (
        (0.05, 0.9, (0, 1, 0)),
        (2.0, 0.5, (0, 1, 1)),
        (6.0, 0.99, (1, 0, 0)),
    ):
        orbit = CircularOrbit((0.0, 0.0, -8.0), radius, speed, axis=axis)
        period = 2 * math.pi * radius / speed
        table = tabulate_motion(orbit, FixedOrientation(rotation), 0.0, period, samples=4097)
        t = np.linspace(0.0, period, 4001)[1:-1]
        dt = 1e-4 * period / 4096
        fastest = 0.0
        for p in corners:
            pp = np.repeat(p[None], t.size, axis=0)
            h1, h0 = table.vertex_positions(pp, t + dt), table.vertex_positions(pp, t - dt)
            fastest = max(fastest, float(np.linalg.norm(h1 - h0, axis=1).max() / (2 * dt)))
        closed = orbiting_vertex_speed(orbit_plane_extent(corners, orbit, rotation), orbit)
        assert fastest == pytest.approx(closed, rel=1e-4), (radius, speed)
        # and the sampled check of a spinning object agrees where the spin is zero
        sampled = spinning_orbit_vertex_speed(
            corners, orbit, ConstantSpin(axis, 0.0, rotation), 0.0, 4096
        )
        assert sampled == pytest.approx(closed, rel=1e-6)
    # Turning once per orbit (γ v / r per proper time): the rim of a turntable, v (1 + x_r / r).
    orbit = CircularOrbit((0.0, 0.0, -8.0), 3.0, 0.9)
    gamma = 1.0 / math.sqrt(1.0 - 0.81)
    spin = ConstantSpin((0, 1, 0), gamma * 0.9 / 3.0)
    speed = spinning_orbit_vertex_speed(corners, orbit, spin, 0.0, 256)
    assert speed == pytest.approx(math.hypot(0.9 * (1 + 0.5 / 3.0), 0.3 * 0.5 / gamma), rel=1e-3)


def test_an_orbit_whose_vertices_outrun_light_is_refused_with_the_smallest_radius(tmp_path):
    """An orbit of radius 0.03 at 0.9c (and up to 3.59) moved the unit cube's outer vertices
    faster than light (eq 13's contraction along the turning velocity: 12.9c at 0.03); every
    vertex's retarded time stayed unconverged, with a warning and nothing drawn."""
    smallest = _smallest_radius(0.9, math.sqrt(0.5))  # the cube's half-diagonal in the plane
    assert smallest == pytest.approx(3.59, abs=0.01)
    for radius in (0.03, 1.0, 0.999 * smallest):
        path = _write(tmp_path, _orbiting_cube(radius))
        err = _refused(path, "objects[0].motion.radius", "faster than light")
        assert f"radius must be > {smallest:.4g}" in str(err), str(err)
    loads_scene(_orbiting_cube(1.001 * smallest))
    # The examples' orbiting objects on a small orbit: the spinning train car (fig. 14) too.
    text = open("terrell/examples/fig14_train_circling.toml").read()
    path = _write(tmp_path, text.replace("radius = 20.0", "radius = 0.05", 1), "fig14.toml")
    err = _refused(path, "objects[0].motion.radius", "with its spin, moves the object's vertices")
    load_scene("terrell/examples/fig14_train_circling.toml")


@pytest.mark.parametrize("solver", ["newton", "fixed-point"])
def test_orbits_just_above_the_smallest_radius_converge(gl, solver):
    # The fixed point converges where d ↦ |h(t̂ − d) − f| is a contraction: vertex speed < 1.
    radius = 1.02 * _smallest_radius(0.9, math.sqrt(0.5))
    extra = f'[retarded_time]\nsolver = "{solver}"\n'
    for phase in (0.0, 90.0, 180.0, 270.0):
        with warnings.catch_warnings():  # 15 away, the cube is below a pixel of 16 x 12
            warnings.filterwarnings("ignore", "camera: no object is in view", SceneWarning)
            result = gl.render(loads_scene(_orbiting_cube(radius, extra=extra, phase=phase)))
        assert result.objects[0].retarded.unconverged == 0, phase
        assert np.all(np.isfinite(result.image))


def test_the_closed_form_solver_with_a_keyframed_spin_that_does_not_turn(tmp_path):
    """Found by the long fuzz profile: the loader took the spin's keyframes (two equal
    rotations) for a fixed orientation, the renderer tabulates them and refused the closed
    form with a RenderError."""
    spin = (
        "spin = {keyframes = [{time = 0.0, rotation = [0.0, 0.0, 0.0]}, "
        "{time = 1.0, rotation = [0.0, 0.0, 0.0]}]}\n"
    )
    solver = '[retarded_time]\nsolver = "closed-form"\n'
    path = _write(tmp_path, SMALL + CAM + LIGHT + CUBE + spin + solver)
    _refused(path, "retarded_time.solver", "'closed-form' needs every object in uniform motion")


def test_an_integer_of_more_than_4300_digits(tmp_path):
    path = _write(tmp_path, CAM + "time = " + "9" * 5000 + "\n" + CUBE)
    _refused(path, None, "integer literal has more than")


def test_arrays_nested_beyond_the_parser(tmp_path):
    path = _write(tmp_path, CAM + "position = " + "[" * 3000 + "]" * 3000 + "\n")
    _refused(path, None, "nested too deeply")


def test_invalid_utf8_and_empty_files(tmp_path):
    _refused(_write(tmp_path, b"\xff\xfe[camera]\n"), None, "not UTF-8")
    _refused(_write(tmp_path, b""), "camera", "missing required table")


@pytest.mark.parametrize(
    "mesh, fragment",
    [
        ("x" * 5000 + ".obj", "File name too long"),
        ("missing.obj", "file not found"),
        ("a\u0000b.obj", "cannot read mesh"),
        (".", "is a directory"),
    ],
)
def test_mesh_paths_that_cannot_be_opened(tmp_path, mesh, fragment):
    escaped = mesh.replace("\u0000", "\\u0000")
    path = _write(tmp_path, CAM + f'[[objects]]\nmesh = "{escaped}"\n')
    _refused(path, "objects[0].mesh", fragment)


def test_mesh_vertices_beyond_float32_are_refused_without_a_warning(tmp_path):
    (tmp_path / "big.obj").write_text("v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = _write(tmp_path, CAM + '[[objects]]\nmesh = "big.obj"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _refused(path, "objects[0].mesh", "float32")


def test_a_keyframe_step_that_overflows_float64_is_refused_without_a_warning(tmp_path):
    """Found by the long fuzz profile: 1e300 in 1e-6 (the speed overflows to inf)."""
    motion = (
        'motion = {type = "keyframes", keyframes = [{time = 0.0, position = [0.0, 0.0, -5.0]}, '
        "{time = 1e-06, position = [-1e+300, 0.0, -5.0]}]}\n"
    )
    path = _write(tmp_path, CAM + LIGHT + '[[objects]]\nshape = "cube"\n' + motion)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _refused(path, "objects[0].motion.keyframes", "speed reaches inf")


def test_a_spin_rate_that_overflows_float64_is_refused_without_a_warning(tmp_path):
    """Found by the long fuzz profile: spin = {rate = -1e300}."""
    spin = "position = [0.0, 0.0, -5.0]\nspin = {rate = -1e+300}\n"
    path = _write(tmp_path, CAM + LIGHT + '[[objects]]\nshape = "cube"\n' + spin)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _refused(path, "objects[0].spin", "faster than light")


def test_an_orbit_whose_velocity_norm_rounds_to_1_renders(gl):
    """Found by the long fuzz profile: speed 1 - 1e-16 on a tilted axis, where |v| formed
    from the rounded velocity components is 1 (1/γ comes from the orbit's speed). The cube
    is small enough (1e-18) for eq 13 to keep its vertices slower than light on that orbit."""
    orbit = (
        'motion = {type = "orbit", centre = [0.0, 0.0, -5.0], radius = 1.0, '
        "speed = 0.9999999999999999, axis = [0.0, 1.0, 1.0]}\n"
    )
    cube = '[[objects]]\nshape = "cube"\nsize = 1e-18\n'
    scene = loads_scene(SMALL + CAM + LIGHT + cube + orbit)
    with pytest.warns(SceneWarning, match="no object is in view"):  # it is 1e-18 across
        image = gl.render(scene).image
    assert image.shape == (12, 16, 3) and np.all(np.isfinite(image))


def test_hyperbolic_motion_whose_speed_rounds_to_1(gl):
    motion = HyperbolicMotion([0.0, 0.0, -10.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    t = 1e9  # u = 1e9: |v| = u / sqrt(1 + u^2) is 1.0 in float64
    assert float(np.linalg.norm(motion.velocity(t))) == 1.0
    assert math.isclose(float(motion.inverse_gamma(t)), 1.0 / math.hypot(1.0, 1e9), rel_tol=1e-15)
    text = (
        SMALL
        + CAM
        + LIGHT
        + '[[objects]]\nshape = "cube"\nposition = [0.0, 0.0, -10.0]\n'
        + 'motion = {type = "hyperbolic", acceleration = [1.0, 0.0, 0.0]}\n'
    )
    scene = loads_scene(text)
    for time in (0.0, 10.0, 1e9):
        with warnings.catch_warnings():  # at 0 and 1e9 it is out of view (warned): fine here
            warnings.simplefilter("ignore", SceneWarning)
            image = gl.render(scene, time=time).image
        assert np.all(np.isfinite(image))
    assert gl.render(scene, time=10.0).image.max() > 0  # it is seen, receding


def test_a_temperature_of_5e_324_is_refused_and_leaves_the_renderer_working(gl, good_image):
    for where in (
        "[[lights]]\ntemperature = 5e-324\n",
        CUBE + "material = {temperature = 5e-324}\n",
    ):
        scene_text = CAM + where + CUBE
        with pytest.raises(SceneError, match=r"temperature: must be >= 0.001"):
            loads_scene(scene_text)
    moving = SceneObject.builtin("cube", position=(0, 0, -4), velocity=(0.5, 0, 0))
    moving.material = Material(temperature=5e-324)
    scene = loads_scene(GOOD).replace(objects=[moving])
    with pytest.raises(SceneError, match=r"objects\[0\].material.temperature"):
        gl.render(scene)
    np.testing.assert_array_equal(gl.render(loads_scene(GOOD)).image, good_image)


def test_odd_builtin_sizes_are_refused_by_the_range_not_an_assertion():
    with pytest.raises(SceneError, match=r"objects\[0\]\.size: must be >= 1e-30"):
        loads_scene(CAM + CUBE + "size = 5e-324\n")
    assert loads_scene(CAM + CUBE + "size = 1e-30\n").objects[0].mesh.n_triangles > 0


def test_tone_mapping_of_extreme_exposures():
    rgb = np.array([[[3e38, 1.0, 0.5], [1e-30, 2e-30, 0.0]]])
    for ev in (1e308, 2000.0, -2000.0, -1e308):
        out = tone_map(rgb, ev)
        assert np.all(np.isfinite(out)) and out.min() >= 0.0 and out.max() <= 1.0
    np.testing.assert_allclose(tone_map(rgb, 2000.0)[0, 0], tone_map(rgb, 0.0)[0, 0], rtol=1e-12)
    assert tone_map(rgb, -2000.0).max() == 0.0


@pytest.mark.parametrize(
    "text, field, fragment",
    [
        (CAM + "[[lights]]\nintensity = 3.5e38\n" + CUBE, "lights[0].intensity", "<= 1000000"),
        (CAM + CUBE + "material = {emission = 1e39}\n", "objects[0].material.emission", "<="),
        (CAM + CUBE + "material = {ambient = 1e13}\n", "objects[0].material.ambient", "<="),
        ("[image]\nbackground = [1e39, 0, 0]\n" + CAM + CUBE, "image.background", "<= 1e+12"),
        ("[image]\nexposure = 1e300\n" + CAM + CUBE, "image.exposure", "<= 100"),
        (CAM + "near = 1e-40\n" + CUBE, "camera.near", ">= 1e-06"),
        (CAM + "fov_y = 1e-40\n" + CUBE, "camera.fov_y", ">= 0.001"),
    ],
)
def test_values_beyond_float32_are_refused_with_the_field(text, field, fragment):
    with pytest.raises(SceneError) as info:
        loads_scene(text)
    assert f"{field}: " in str(info.value) and fragment in str(info.value), str(info.value)


def test_more_lights_than_the_shaders_hold_are_refused_by_the_loader():
    with pytest.raises(SceneError, match=r"^<string>: lights: at most 8 lights"):
        loads_scene(CAM + "[[lights]]\n" * 9 + CUBE)


def test_a_superluminal_spin_is_refused_by_the_loader_and_at_render_time(gl):
    with pytest.raises(SceneError, match=r"s\.toml: objects\[0\]\.spin: moves vertices faster"):
        loads_scene(CAM + CUBE + "spin = {rate = 5.0}\n", path="s.toml")
    # Slow at the camera's time, superluminal at the frame's: the renderer names the field.
    text = SMALL + CAM + LIGHT + CUBE + "velocity = [0.0, 0.0, 0.0]\nspin = {rate = 1.0}\n"
    scene = loads_scene(text, path="s.toml")
    obj = scene.objects[0]
    fast = CallableObjectMotion(lambda t: np.array([0.0, 0.0, -4.0 + 0.9 * max(t, 0.0)]))
    obj.motion = fast
    with pytest.raises(SceneError, match=r"^s\.toml: objects\[0\]\.spin: moves vertices"):
        gl.render(scene, time=20.0)


def test_speeds_whose_exact_magnitude_is_1_or_above_are_refused():
    for v in ("[0.6, 0.8, 0.0]", "[0.7071067811865476, 0.7071067811865476, 0.0]"):
        with pytest.raises(SceneError, match=r"camera\.velocity: speed \|v\| = 1"):
            loads_scene(CAM + f"velocity = {v}\n" + CUBE)
    # The float just below: valid, and it renders.
    loads_scene(CAM + "velocity = [0.7071067811865475, 0.7071067811865475, 0.0]\n" + CUBE)


def test_directions_of_any_magnitude(gl, good_image):
    for forward, up in (
        ("[0, 0, -1e-200]", "[0, 1e300, 0]"),
        ("[0.0, 0.0, -1e300]", "[0, 5e-324, 0]"),
    ):
        text = SMALL + CAM + f"forward = {forward}\nup = {up}\n" + LIGHT + CUBE
        np.testing.assert_array_equal(gl.render(loads_scene(text)).image, good_image)
    light = "[[lights]]\ndirection = [0.0, -1e-300, -1e-300]\n"
    image = gl.render(loads_scene(SMALL + CAM + light + CUBE)).image
    np.testing.assert_allclose(image, good_image, atol=1e-6)
    with pytest.raises(SceneError, match=r"camera\.up: must not be parallel to forward"):
        loads_scene(CAM + "forward = [0, 0, -1e-200]\nup = [0, 0, 1e300]\n" + CUBE)


# -- state after a failed frame --------------------------------------------------------------------


def test_a_frame_failing_midway_leaves_the_renderer_as_before(gl, good_image):
    def position(t):
        if t < -1.0:
            raise RuntimeError("this motion is only known from t = -1")
        return np.array([0.0, 0.0, -4.0])

    obj = SceneObject.builtin("cube", motion=CallableObjectMotion(position))
    obj.material = Material(temperature=4321.0)  # a new spectrum: Doppler tables added
    scene = Scene(image=loads_scene(GOOD).image, lights=[Light(temperature=3210.0)], objects=[obj])
    with pytest.raises(RuntimeError, match="only known"):
        gl.render(scene, time=0.0, wireframe=True)  # the motion table asks for t < -1
    assert not gl.lut.pending  # no row registered but not uploaded
    assert not gl.lut2d.pending
    assert not gl.ctx.wireframe
    np.testing.assert_array_equal(gl.render(loads_scene(GOOD)).image, good_image)


def test_the_doppler_tables_stay_bounded_over_many_temperatures():
    # 200 frames, each with another material temperature than the last: rows are added every
    # frame. With the table's bound lowered to 4 rows (LUT_ROWS_KEPT in use), the rows the last
    # frame did not use are dropped and their slots reused; every frame's colours are those of
    # a Renderer that renders that frame alone. 12 temperatures in turn keep the spectra's
    # computation (lut_row, cached) out of the test's time.
    from terrell.rasterizer import Renderer

    base = loads_scene(GOOD)

    def scene(temperature):
        obj = dataclasses.replace(base.objects[0], material=Material(temperature=temperature))
        return dataclasses.replace(base, objects=[obj])

    temperatures = [float(t) for t in np.linspace(2000.0, 12000.0, 12)]
    bounded, fresh = Renderer(), Renderer()
    try:
        bounded.lut._slots.kept = 4
        rows, sizes, expected = [], [], {}
        for frame in range(200):
            temperature = temperatures[(frame * 5) % len(temperatures)]
            image = bounded.render(scene(temperature)).image
            rows.append(bounded.lut.rows)
            sizes.append(bounded.lut._slots.size)
            if temperature not in expected:
                expected[temperature] = fresh.render(scene(temperature)).image
            np.testing.assert_array_equal(image, expected[temperature], err_msg=str(frame))
        per_frame = rows[0]
        assert max(rows) <= 4 + per_frame, rows
        assert max(sizes) <= 4 + per_frame, sizes  # the buffer's rows: slots were reused
    finally:
        bounded.release()
        fresh.release()


def test_the_shared_renderer_survives_failed_frames():
    good = loads_scene(GOOD)
    first = terrell.render(good)
    bad = good.replace(lights=[Light(temperature=5e-324)])
    with pytest.raises(SceneError):
        terrell.render(bad)
    with pytest.raises(SceneError):
        terrell.render(good.replace(lights=[Light() for _ in range(9)]))
    np.testing.assert_array_equal(terrell.render(good), first)


def test_gpu_buffers_of_dropped_meshes_are_released(gl):
    base = loads_scene(GOOD)
    gc.collect()  # what earlier tests left to the collector (exceptions' frames) goes first
    gl.render(base)
    before = len(gl._meshes)
    sphere = SceneObject.builtin("sphere", position=(0, 0, -4))
    for size in (0.5, 0.6, 0.7):  # a new Mesh each frame, as a script makes them
        obj = dataclasses.replace(sphere, mesh=sphere.mesh.scaled(size))
        gl.render(base.replace(objects=[obj]))
    del obj
    gc.collect()
    gl.render(base)
    assert len(gl._meshes) == before  # the three scaled spheres' buffers are released


# -- the command line ------------------------------------------------------------------------------


def test_the_cli_prints_one_line_and_exits_2(tmp_path):
    bad = _write(tmp_path, CAM + "velocity = [1e300, 0, 0]\n" + CUBE)
    proc = subprocess.run(
        [sys.executable, "-m", "terrell", "render", str(bad), "-o", str(tmp_path / "o.png")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("terrell: error: "), proc.stderr
    assert "camera.velocity" in proc.stderr


@pytest.mark.parametrize(
    "env",
    [
        {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"},  # no EGL driver
        {"MESA_GL_VERSION_OVERRIDE": "3.3"},  # a driver older than OpenGL 4.5
    ],
)
def test_without_egl_or_opengl_45_the_cli_says_what_to_install(tmp_path, env):
    scene = _write(tmp_path, GOOD)
    proc = subprocess.run(
        [sys.executable, "-m", "terrell", "render", str(scene), "-o", str(tmp_path / "o.png")],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **env},
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("terrell: error: "), proc.stderr
    assert "OpenGL 4.5" in proc.stderr and "apt-get install" in proc.stderr, proc.stderr
    assert not (tmp_path / "o.png").exists()


def test_render_options_beyond_a_scene_file_are_scene_errors(gl, good_image):
    """terrell.render / Renderer.render with a size or time no scene file could give: a
    SceneError naming the argument (a raw GL error or a NaN frame time before)."""
    scene = loads_scene(GOOD)
    for options, fragment in (
        ({"size": (0, 0)}, "size: must be an integer from 1 to 16384"),
        ({"size": (16, 12, 3)}, "size: must be (width, height)"),
        ({"time": math.nan}, "time: must be finite"),
        ({"time": 1e300}, "time: must be >= -1000000000"),
    ):
        with pytest.raises(SceneError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
            gl.render(scene, **options)
    np.testing.assert_array_equal(gl.render(scene, size=(16.0, np.int64(12))).image, good_image)


@pytest.mark.parametrize("samples", [3, 0, -1, 16, 5.5, True, "4"])
def test_a_frame_with_an_msaa_count_image_samples_refuses_is_refused(gl, samples):
    # Renderer.render(samples=...) as image.samples allows it (1, 2, 4, 8): 3 was a raw GL
    # error, 0, -1, 16 and 5.5 were quietly changed; the renderer is as good as before.
    scene = loads_scene(GOOD)
    with pytest.raises(RenderError, match="samples: expected one of 1, 2, 4, 8"):
        gl.render(scene, samples=samples)
    assert np.all(np.isfinite(gl.render(scene, samples=np.int64(4)).image))
