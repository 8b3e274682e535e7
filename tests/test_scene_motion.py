"""Tests of the scene fields for moving, accelerating and rotating objects, blinking emission,
the retarded-time settings and the shading option (fast, no GPU)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from terrell.errors import SceneError
from terrell.physics.motion import (
    AtRest,
    CallableObjectMotion,
    CircularOrbit,
    ConstantSpin,
    FixedOrientation,
    HyperbolicMotion,
    KeyframedObjectMotion,
    KeyframedSpin,
    UniformVelocity,
    rotation_matrix,
)
from terrell.scene import (
    RETARDED_TIME_GUESSES,
    RETARDED_TIME_SOLVERS,
    SHADING_MODES,
    Camera,
    ImageSettings,
    Material,
    RetardedTimeSettings,
    Scene,
    SceneObject,
    euler_rotation,
    load_scene,
    loads_scene,
    scene_from_dict,
    validate_scene,
)

DATA = Path(__file__).parent / "data" / "scenes"
CAM = "[camera]\n"
OBJ = '[[objects]]\nshape = "cube"\n'
TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def _error(text: str, path: str = "scene.toml") -> SceneError:
    with pytest.raises(SceneError) as info:
        loads_scene(text, path=path)
    return info.value


def _assert_line(
    err: SceneError, field: str | None, fragment: str, file: str | None = "scene.toml"
) -> None:
    msg = str(err)
    assert "\n" not in msg
    prefix = ": ".join(p for p in (file, field) if p) + ": "
    assert msg.startswith(prefix), msg
    assert fragment in msg, msg
    assert err.field == field
    assert err.file == file


def _gamma(speed: float) -> float:
    return 1.0 / math.sqrt(1.0 - speed * speed)


# --------------------------------------------------------------------------------------------
# Defaults
# --------------------------------------------------------------------------------------------


def test_defaults_of_the_new_fields():
    scene = loads_scene(CAM + OBJ)
    assert scene.image.shading == "phong"
    rt = scene.retarded_time
    assert rt == RetardedTimeSettings()
    assert (rt.solver, rt.initial_guess) == ("auto", "extrapolate")
    assert rt.tolerance == 1e-4 and rt.max_iterations == 1000
    obj = scene.objects[0]
    assert isinstance(obj.motion, AtRest) and isinstance(obj.spin, FixedOrientation)
    assert obj.is_static
    np.testing.assert_array_equal(obj.motion.position(7.0), obj.position)
    np.testing.assert_array_equal(obj.spin.rotation(7.0), obj.rotation)
    assert obj.material.blink_period == 0.0 and obj.material.blink_duty == 0.5
    assert Scene().retarded_time == RetardedTimeSettings()


def test_constants_list_the_choices():
    assert SHADING_MODES == ("phong", "gouraud")
    assert RETARDED_TIME_SOLVERS == ("auto", "closed-form", "newton", "fixed-point")
    assert RETARDED_TIME_GUESSES == ("current", "previous", "extrapolate")


def test_a_static_object_keeps_position_and_rotation_everywhere():
    text = CAM + OBJ + "position = [1, 2, 3]\nrotation = [0, 90, 0]\n"
    obj = loads_scene(text).objects[0]
    np.testing.assert_allclose(obj.position_at(5.0), [1, 2, 3])
    np.testing.assert_allclose(obj.velocity_at(5.0), [0, 0, 0])
    assert obj.proper_time_at(5.0) == 5.0
    np.testing.assert_allclose(obj.rotation_at(5.0), euler_rotation([0, 90, 0]))


# --------------------------------------------------------------------------------------------
# Every new field loads into the right object with the right values
# --------------------------------------------------------------------------------------------


def test_moving_scene_file_loads_every_field():
    scene = load_scene(DATA / "moving.toml")
    assert scene.image.shading == "gouraud"
    assert scene.retarded_time == RetardedTimeSettings("newton", "previous", 1e-6, 50)
    assert isinstance(scene.retarded_time.max_iterations, int)
    passing, train, rocket, drone = scene.objects
    assert not any(o.is_static for o in scene.objects)

    # velocity: uniform motion from position.
    assert isinstance(passing.motion, UniformVelocity) and passing.motion.is_uniform
    assert isinstance(passing.spin, FixedOrientation)
    np.testing.assert_allclose(passing.position, [-5.0, 0.0, -10.0])
    np.testing.assert_allclose(passing.position_at(2.0), [-5.0 + 1.98, 0.0, -10.0])
    assert passing.proper_time_at(2.0) == pytest.approx(2.0 / _gamma(0.99))

    # orbit: axis +y (normalised), phase 90 degrees: at centre + r * (y x x) = centre - r z.
    orbit = train.motion
    assert isinstance(orbit, CircularOrbit) and not orbit.is_uniform
    assert orbit.radius == 8.0 and orbit.speed == 0.9
    np.testing.assert_allclose(orbit.axis, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(train.position, [0.0, 0.0, -28.0], atol=1e-12)
    np.testing.assert_allclose(orbit.position(0.0), train.position)
    np.testing.assert_allclose(orbit.velocity(0.0), [-0.9, 0.0, 0.0], atol=1e-12)
    assert float(np.linalg.norm(orbit.velocity(3.7))) == pytest.approx(0.9)
    assert train.proper_time_at(2.0) == pytest.approx(2.0 / _gamma(0.9))
    # spin: R(tau) = Rot(axis, rate tau) @ rotation, tau the proper time.
    spin = train.spin
    assert isinstance(spin, ConstantSpin) and spin.rate == -0.25
    r0 = euler_rotation([0.0, 90.0, 0.0])
    np.testing.assert_allclose(train.rotation, r0, atol=1e-15)
    tau = 2.0 / _gamma(0.9)
    expected = rotation_matrix([0.0, 1.0, 0.0], -0.25 * tau) @ r0
    np.testing.assert_allclose(train.rotation_at(2.0), expected, atol=1e-12)
    mat = train.material
    assert (mat.emission, mat.blink_period, mat.blink_duty) == (1.0, 0.5, 0.25)

    # hyperbolic: position from objects.position, velocity at t = 0, proper acceleration.
    hyp = rocket.motion
    assert isinstance(hyp, HyperbolicMotion)
    np.testing.assert_allclose(rocket.position, [0.0, 1.0, -6.0])
    np.testing.assert_allclose(hyp.velocity(0.0), [0.0, 0.0, 0.6])
    np.testing.assert_allclose(hyp.proper_acceleration, [0.0, 0.0, -0.2])
    # constant proper acceleration: u = gamma v changes by alpha t.
    v = hyp.velocity(1.5)
    assert v[2] * _gamma(abs(v[2])) == pytest.approx(0.6 * _gamma(0.6) - 0.2 * 1.5)

    # keyframes: through the keyframe positions with the given velocities.
    kf = drone.motion
    assert isinstance(kf, KeyframedObjectMotion)
    np.testing.assert_allclose(kf.position(-1.0), [0.0, 0.0, -5.0])
    np.testing.assert_allclose(kf.position(3.0), [2.0, 0.5, -5.0])
    np.testing.assert_allclose(kf.velocity(3.0), [0.0, 0.5, 0.0])
    np.testing.assert_allclose(drone.position, [0.5, 0.0, -5.0])  # linear first segment
    assert isinstance(drone.spin, KeyframedSpin)
    np.testing.assert_allclose(drone.spin.rotation(0.0), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(drone.spin.rotation(2.0), euler_rotation([0, 0, 90]), atol=1e-12)
    np.testing.assert_allclose(drone.spin.rotation(1.0), euler_rotation([0, 0, 45]), atol=1e-12)


def test_spin_keyframes_compose_with_the_object_rotation():
    text = (
        CAM
        + OBJ
        + "rotation = [90, 0, 0]\n"
        + "[objects.spin]\n"
        + "keyframes = [{time = -1, rotation = [0, 0, 0]}, {time = 1, rotation = [0, 30, 0]}]\n"
    )
    obj = loads_scene(text).objects[0]
    r0 = euler_rotation([90, 0, 0])
    np.testing.assert_allclose(obj.spin.rotation(-1.0), r0, atol=1e-12)
    np.testing.assert_allclose(obj.spin.rotation(1.0), euler_rotation([0, 30, 0]) @ r0, atol=1e-12)
    np.testing.assert_allclose(obj.rotation, euler_rotation([0, 15, 0]) @ r0, atol=1e-12)
    np.testing.assert_allclose(obj.spin.rotation(5.0), obj.spin.rotation(1.0))  # held


def test_spin_axis_defaults_to_y_and_rate_may_be_negative():
    obj = loads_scene(CAM + OBJ + "[objects.spin]\nrate = -0.5\n").objects[0]
    assert isinstance(obj.spin, ConstantSpin) and not obj.is_static
    assert isinstance(obj.motion, AtRest)
    np.testing.assert_allclose(obj.rotation_at(0.5), rotation_matrix([0, 1, 0], -0.25))


def test_orbit_defaults_and_custom_axis():
    base = CAM + OBJ + "[objects.motion]\ntype = 'orbit'\ncentre = [1, 2, 3]\nradius = 2\n"
    obj = loads_scene(base + "speed = 0.5\n").objects[0]
    np.testing.assert_allclose(obj.position, [3.0, 2.0, 3.0])  # default axis +y, phase 0
    np.testing.assert_allclose(obj.velocity_at(0.0), [0.0, 0.0, -0.5], atol=1e-15)
    obj = loads_scene(base + "speed = 0.5\naxis = [0, 0, 1]\nphase = 90\n").objects[0]
    np.testing.assert_allclose(obj.position, [1.0, 4.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(obj.motion.position(2 * math.pi * 2 / 0.5), obj.position)


def test_hyperbolic_defaults_start_at_rest_at_the_object_position():
    text = CAM + OBJ + "[objects.motion]\ntype = 'hyperbolic'\nacceleration = [0, 1, 0]\n"
    obj = loads_scene(text).objects[0]
    assert isinstance(obj.motion, HyperbolicMotion)
    np.testing.assert_allclose(obj.position, [0, 0, 0])
    np.testing.assert_allclose(obj.velocity_at(0.0), [0, 0, 0])
    # x = sqrt(1 + t^2) - 1 for alpha = 1 from rest.
    np.testing.assert_allclose(obj.position_at(1.0), [0, math.sqrt(2) - 1, 0], atol=1e-12)
    # Antiparallel velocity (slowing down) is allowed.
    text = text.replace("acceleration", "velocity = [0, -0.9, 0]\nacceleration")
    assert loads_scene(text).objects[0].velocity_at(0.0)[1] == pytest.approx(-0.9)


def test_keyframed_motion_without_velocities():
    text = (
        CAM
        + OBJ
        + "[objects.motion]\ntype = 'keyframes'\n"
        + "keyframes = [{time = 0, position = [0, 0, -5]}, {time = 2, position = [1, 0, -5]}]\n"
    )
    obj = loads_scene(text).objects[0]
    np.testing.assert_allclose(obj.position, [0, 0, -5])
    np.testing.assert_allclose(obj.velocity_at(1.0), [0.5, 0, 0])


def test_inline_motion_and_spin_tables_work():
    text = (
        CAM
        + OBJ
        + "motion = { type = 'orbit', centre = [0, 0, -10], radius = 5, speed = 0.9 }\n"
        + "spin = { axis = [1, 0, 0], rate = 0.1 }\n"
    )
    obj = loads_scene(text).objects[0]
    assert isinstance(obj.motion, CircularOrbit) and isinstance(obj.spin, ConstantSpin)


def test_blinking_emission_follows_the_proper_time():
    mat = Material(emission=2.0, blink_period=1.0, blink_duty=0.25)
    assert [mat.emission_at(t) for t in (0.0, 0.2, 0.3, 0.99, 1.1, -0.9, -0.1)] == [
        2.0,
        2.0,
        0.0,
        0.0,
        2.0,
        2.0,
        0.0,
    ]
    assert Material(emission=2.0).emission_at(123.4) == 2.0
    assert Material(emission=2.0, blink_period=1.0, blink_duty=1.0).emission_at(0.999) == 2.0


def test_closed_form_solver_is_accepted_for_uniform_motion():
    text = '[retarded_time]\nsolver = "closed-form"\n' + CAM + OBJ + "velocity = [0.9, 0, 0]\n"
    assert loads_scene(text).retarded_time.solver == "closed-form"
    # A zero spin rate keeps the vertices on straight lines too.
    assert loads_scene(text + "[objects.spin]\nrate = 0\n").retarded_time.solver == "closed-form"


@pytest.mark.parametrize("precision", ["single", "double"])
def test_precision_loads_and_defaults_to_single(precision: str):
    assert loads_scene(CAM + OBJ).retarded_time.precision == "single"
    text = f'[retarded_time]\nprecision = "{precision}"\n' + CAM + OBJ
    assert loads_scene(text).retarded_time.precision == precision


def test_precision_is_validated_in_python_scenes():
    scene = loads_scene(CAM + OBJ)
    scene.retarded_time.precision = "quad"
    with pytest.raises(SceneError, match="retarded_time.precision"):
        scene.validate()


@pytest.mark.parametrize("solver", RETARDED_TIME_SOLVERS)
@pytest.mark.parametrize("guess", RETARDED_TIME_GUESSES)
def test_every_solver_and_guess_loads(solver: str, guess: str):
    text = f'[retarded_time]\nsolver = "{solver}"\ninitial_guess = "{guess}"\n' + CAM + OBJ
    rt = loads_scene(text).retarded_time
    assert (rt.solver, rt.initial_guess) == (solver, guess)


# --------------------------------------------------------------------------------------------
# Every new error: one line, the field, the reason
# --------------------------------------------------------------------------------------------

MOTION = "[objects.motion]\n"
ORBIT = MOTION + "type = 'orbit'\n"
ORBIT_OK = ORBIT + "centre = [0, 0, -10]\nradius = 2\nspeed = 0.5\n"
HYP = MOTION + "type = 'hyperbolic'\n"
KFM = MOTION + "type = 'keyframes'\n"
SPIN = "[objects.spin]\n"
MAT = "[objects.material]\n"
RT = "[retarded_time]\n"


def _kf(*frames: str) -> str:
    return KFM + f"keyframes = [{', '.join(frames)}]\n"


def _spin_kf(*frames: str) -> str:
    return SPIN + f"keyframes = [{', '.join(frames)}]\n"


OB = "objects[0]"
M = "objects[0].motion"
S = "objects[0].spin"

ERRORS = [
    # [image] shading
    (
        '[image]\nshading = "flat"\n' + CAM + OBJ,
        "image.shading",
        "unknown value 'flat' (expected one of: phong, gouraud)",
    ),
    ("[image]\nshading = 1\n" + CAM + OBJ, "image.shading", "must be a string, one of: phong"),
    # [retarded_time]
    ("retarded_time = 3\n" + CAM + OBJ, "retarded_time", "must be a table, got 3"),
    (
        RT + "method = 'newton'\n" + CAM + OBJ,
        "retarded_time.method",
        "unknown field (expected one of: solver, initial_guess, tolerance, max_iterations, "
        "precision)",
    ),
    (
        RT + "solver = 'bisection'\n" + CAM + OBJ,
        "retarded_time.solver",
        "unknown solver 'bisection' (expected one of: auto, closed-form, newton, fixed-point)",
    ),
    (RT + "solver = 2\n" + CAM + OBJ, "retarded_time.solver", "must be a string"),
    (
        RT + "precision = 'half'\n" + CAM + OBJ,
        "retarded_time.precision",
        "unknown precision 'half' (expected one of: single, double)",
    ),
    (RT + "precision = 32\n" + CAM + OBJ, "retarded_time.precision", "must be a string"),
    (
        RT + "initial_guess = 'zero'\n" + CAM + OBJ,
        "retarded_time.initial_guess",
        "unknown initial guess 'zero' (expected one of: current, previous, extrapolate)",
    ),
    (RT + "tolerance = 0\n" + CAM + OBJ, "retarded_time.tolerance", "must be > 0, got 0"),
    (RT + "tolerance = -1e-4\n" + CAM + OBJ, "retarded_time.tolerance", "must be > 0"),
    (RT + "tolerance = nan\n" + CAM + OBJ, "retarded_time.tolerance", "must be finite, got nan"),
    (RT + "tolerance = '1e-4'\n" + CAM + OBJ, "retarded_time.tolerance", "must be a number"),
    (
        RT + "max_iterations = 0\n" + CAM + OBJ,
        "retarded_time.max_iterations",
        "must be an integer >= 1, got 0",
    ),
    (RT + "max_iterations = 10.0\n" + CAM + OBJ, "retarded_time.max_iterations", "an integer"),
    (RT + "max_iterations = true\n" + CAM + OBJ, "retarded_time.max_iterations", "boolean"),
    (
        RT + "solver = 'closed-form'\n" + CAM + OBJ + ORBIT_OK,
        "retarded_time.solver",
        "'closed-form' needs every object in uniform motion without spin, but objects[0] "
        "(cube_0) is not",
    ),
    (
        RT + "solver = 'closed-form'\n" + CAM + OBJ + OBJ + SPIN + "rate = 1\n",
        "retarded_time.solver",
        "objects[1] (cube_1) is not",
    ),
    # objects.velocity
    (CAM + OBJ + "velocity = [0.6, 0.8, 0]\n", f"{OB}.velocity", "speed |v| = 1 must be < 1"),
    (
        CAM + OBJ + "velocity = [0, 0, -1.5]\n",
        f"{OB}.velocity",
        "speed |v| = 1.5 must be < 1 (units of c)",
    ),
    (CAM + OBJ + "velocity = [0, nan, 0]\n", f"{OB}.velocity", "must be finite"),
    (CAM + OBJ + "velocity = [0, inf, 0]\n", f"{OB}.velocity", "must be finite"),
    (CAM + OBJ + "velocity = 0.5\n", f"{OB}.velocity", "must be an array of 3 numbers"),
    (
        CAM + OBJ + "velocity = [0.5, 0, 0]\n" + ORBIT_OK,
        f"{OB}.velocity",
        "cannot be combined with objects[0].motion (give velocity or motion)",
    ),
    # objects.motion: the table and its type
    (CAM + OBJ + "motion = 1\n", M, "must be a table, got 1"),
    (
        CAM + OBJ + MOTION + "radius = 1\n",
        f"{M}.type",
        "missing required field (one of: orbit, hyperbolic, keyframes)",
    ),
    (
        CAM + OBJ + MOTION + "type = 'spiral'\n",
        f"{M}.type",
        "unknown motion type 'spiral' (expected one of: orbit, hyperbolic, keyframes)",
    ),
    (CAM + OBJ + MOTION + "type = 3\n", f"{M}.type", "must be a string"),
    # orbit
    (
        CAM + OBJ + ORBIT_OK + "center = [0, 0, 0]\n",
        f"{M}.center",
        "unknown field (expected one of: type, centre, radius, speed, axis, phase)",
    ),
    (CAM + OBJ + ORBIT + "radius = 2\nspeed = 0.5\n", f"{M}.centre", "missing required field"),
    (CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nspeed = 0.5\n", f"{M}.radius", "missing required"),
    (CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 1\n", f"{M}.speed", "missing required"),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 0\nspeed = 0.5\n",
        f"{M}.radius",
        "must be > 0, got 0",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = -1.5\nspeed = 0.5\n",
        f"{M}.radius",
        "must be > 0, got -1.5",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = inf\nspeed = 0.5\n",
        f"{M}.radius",
        "must be finite, got inf",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 1\nspeed = 1\n",
        f"{M}.speed",
        "speed 1 must be < 1 (units of c)",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 1\nspeed = 1.5\n",
        f"{M}.speed",
        "speed 1.5 must be < 1 (units of c)",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 1\nspeed = 0\n",
        f"{M}.speed",
        "must be > 0, got 0",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 1\nspeed = nan\n",
        f"{M}.speed",
        "must be finite, got nan",
    ),
    (
        CAM + OBJ + ORBIT + "centre = [0, nan, 0]\nradius = 1\nspeed = 0.5\n",
        f"{M}.centre",
        "must be finite",
    ),
    (CAM + OBJ + ORBIT_OK + "axis = [0, 0, 0]\n", f"{M}.axis", "must not be the zero vector"),
    (CAM + OBJ + ORBIT_OK + "axis = [0, 1]\n", f"{M}.axis", "must be an array of 3 numbers"),
    (CAM + OBJ + ORBIT_OK + "phase = inf\n", f"{M}.phase", "must be finite, got inf"),
    (CAM + OBJ + ORBIT_OK + "phase = 'north'\n", f"{M}.phase", "must be a number"),
    (
        CAM + OBJ + "position = [1, 0, 0]\n" + ORBIT_OK,
        f"{OB}.position",
        "cannot be combined with an orbit (objects[0].motion gives the position)",
    ),
    # hyperbolic
    (CAM + OBJ + HYP + "velocity = [0.5, 0, 0]\n", f"{M}.acceleration", "missing required field"),
    (
        CAM + OBJ + HYP + "acceleration = [1, 0, 0]\nradius = 1\n",
        f"{M}.radius",
        "unknown field (expected one of: type, velocity, acceleration)",
    ),
    (
        CAM + OBJ + HYP + "velocity = [1.2, 0, 0]\nacceleration = [1, 0, 0]\n",
        f"{M}.velocity",
        "speed |v| = 1.2 must be < 1 (units of c)",
    ),
    (
        CAM + OBJ + HYP + "velocity = [0.5, 0.1, 0]\nacceleration = [1, 0, 0]\n",
        f"{M}.velocity",
        "must be parallel to the acceleration, or zero",
    ),
    (
        CAM + OBJ + HYP + "acceleration = [1, -inf, 0]\n",
        f"{M}.acceleration",
        "must be finite",
    ),
    (CAM + OBJ + HYP + "acceleration = [1, 0, nan]\n", f"{M}.acceleration", "must be finite"),
    # keyframed motion
    (CAM + OBJ + KFM, f"{M}.keyframes", "missing required field"),
    (
        CAM + OBJ + _kf("{time = 0, position = [0, 0, 0]}"),
        f"{M}.keyframes",
        "at least 2 keyframes are needed, got 1",
    ),
    (
        CAM + OBJ + KFM + "keyframes = 3\n",
        f"{M}.keyframes",
        "must be an array of tables, got 3",
    ),
    (
        CAM + OBJ + _kf("{time = 0, position = [0, 0, 0]}", "{time = 0, position = [1, 0, 0]}"),
        f"{M}.keyframes[1].time",
        "keyframe times must be strictly increasing, got 0 after 0",
    ),
    (
        CAM + OBJ + _kf("{time = 1, position = [0, 0, 0]}", "{time = -1, position = [1, 0, 0]}"),
        f"{M}.keyframes[1].time",
        "strictly increasing, got -1 after 1",
    ),
    (
        CAM + OBJ + _kf("{time = 0, position = [0, 0, 0]}", "{time = 1, position = [2, 0, 0]}"),
        f"{M}.keyframes",
        "speed reaches 2 between t = 0 and t = 1; it must stay < 1 (units of c)",
    ),
    (
        CAM
        + OBJ
        + _kf(
            "{time = 0, position = [0, 0, 0], velocity = [0.9, 0, 0]}",
            "{time = 1, position = [2, 0, 0], velocity = [0.9, 0, 0]}",
        ),
        f"{M}.keyframes",
        "it must stay < 1",
    ),
    (
        CAM
        + OBJ
        + _kf(
            "{time = 0, position = [0, 0, 0], velocity = [1.0, 0, 0]}",
            "{time = 1, position = [1, 0, 0], velocity = [0.5, 0, 0]}",
        ),
        f"{M}.keyframes[0].velocity",
        "speed |v| = 1 must be < 1",
    ),
    (
        CAM
        + OBJ
        + _kf(
            "{time = 0, position = [0, 0, 0], velocity = [0.5, 0, 0]}",
            "{time = 1, position = [0.5, 0, 0]}",
        ),
        f"{M}.keyframes[1].velocity",
        "missing (give velocity in every keyframe or in none)",
    ),
    (
        CAM + OBJ + _kf("{time = 0}", "{time = 1, position = [0, 0, 0]}"),
        f"{M}.keyframes[0].position",
        "missing required field",
    ),
    (
        CAM + OBJ + _kf("{position = [0, 0, 0]}", "{time = 1, position = [0, 0, 0]}"),
        f"{M}.keyframes[0].time",
        "missing required field",
    ),
    (
        CAM
        + OBJ
        + _kf(
            "{time = 0, position = [0, 0, 0], up = [0, 1, 0]}", "{time = 1, position = [0, 0, 0]}"
        ),
        f"{M}.keyframes[0].up",
        "unknown field (expected one of: time, position, velocity)",
    ),
    (
        CAM + OBJ + _kf("{time = nan, position = [0, 0, 0]}", "{time = 1, position = [0, 0, 0]}"),
        f"{M}.keyframes[0].time",
        "must be finite, got nan",
    ),
    (
        CAM + OBJ + _kf("{time = 0, position = [0, 0, inf]}", "{time = 1, position = [0, 0, 0]}"),
        f"{M}.keyframes[0].position",
        "must be finite",
    ),
    (
        CAM
        + OBJ
        + "position = [0, 0, 0]\n"
        + _kf("{time = 0, position = [0, 0, 0]}", "{time = 1, position = [0, 0, 0]}"),
        f"{OB}.position",
        "cannot be combined with keyframed motion (objects[0].motion gives the position)",
    ),
    (
        CAM + OBJ + KFM + "keyframes = []\nspeed = 0.5\n",
        f"{M}.speed",
        "unknown field (expected one of: type, keyframes)",
    ),
    # objects.spin
    (CAM + OBJ + "spin = 2\n", S, "must be a table, got 2"),
    (
        CAM + OBJ + SPIN + "rate = 1\nspeed = 2\n",
        f"{S}.speed",
        "unknown field (expected one of: axis, rate, keyframes)",
    ),
    (
        CAM + OBJ + SPIN + "axis = [0, 1, 0]\n",
        f"{S}.rate",
        "missing required field (give axis and rate, or keyframes)",
    ),
    (CAM + OBJ + SPIN + "rate = 1\naxis = [0, 0, 0]\n", f"{S}.axis", "must not be the zero vector"),
    (CAM + OBJ + SPIN + "rate = 1\naxis = [nan, 1, 0]\n", f"{S}.axis", "must be finite"),
    (CAM + OBJ + SPIN + "rate = nan\n", f"{S}.rate", "must be finite, got nan"),
    (CAM + OBJ + SPIN + "rate = -inf\n", f"{S}.rate", "must be finite, got -inf"),
    (CAM + OBJ + SPIN + "rate = 'fast'\n", f"{S}.rate", "must be a number, got string 'fast'"),
    (
        CAM
        + OBJ
        + SPIN
        + "rate = 1\nkeyframes = [{time = 0, rotation = [0, 0, 0]}, "
        + "{time = 1, rotation = [0, 0, 0]}]\n",
        f"{S}.rate",
        "cannot be combined with objects[0].spin.keyframes (give axis and rate, or keyframes)",
    ),
    (
        CAM + OBJ + _spin_kf("{time = 0, rotation = [0, 0, 0]}"),
        f"{S}.keyframes",
        "at least 2 keyframes are needed, got 1",
    ),
    (
        CAM + OBJ + _spin_kf("{time = 0, rotation = [0, 0, 0]}", "{time = 1}"),
        f"{S}.keyframes[1].rotation",
        "missing required field",
    ),
    (
        CAM
        + OBJ
        + _spin_kf("{time = 2, rotation = [0, 0, 0]}", "{time = 1, rotation = [0, 9, 0]}"),
        f"{S}.keyframes[1].time",
        "keyframe times must be strictly increasing, got 1 after 2",
    ),
    (
        CAM
        + OBJ
        + _spin_kf("{time = 0, rotation = [0, nan, 0]}", "{time = 1, rotation = [0, 9, 0]}"),
        f"{S}.keyframes[0].rotation",
        "must be finite",
    ),
    (
        CAM
        + OBJ
        + _spin_kf(
            "{time = 0, rotation = [0, 0, 0], axis = [0, 1, 0]}", "{time = 1, rotation = [0, 9, 0]}"
        ),
        f"{S}.keyframes[0].axis",
        "unknown field (expected one of: time, rotation)",
    ),
    # objects.material blinking
    (CAM + OBJ + MAT + "blink_period = -1\n", f"{OB}.material.blink_period", "must be >= 0"),
    (CAM + OBJ + MAT + "blink_period = inf\n", f"{OB}.material.blink_period", "must be finite"),
    (
        CAM + OBJ + MAT + "blink_duty = 0\n",
        f"{OB}.material.blink_duty",
        "must be > 0 and <= 1, got 0",
    ),
    (CAM + OBJ + MAT + "blink_duty = 1.5\n", f"{OB}.material.blink_duty", "<= 1, got 1.5"),
    (CAM + OBJ + MAT + "blink_duty = true\n", f"{OB}.material.blink_duty", "got boolean true"),
    (CAM + OBJ + MAT + "blink_duty = nan\n", f"{OB}.material.blink_duty", "must be finite"),
]


@pytest.mark.parametrize(("text", "field", "fragment"), ERRORS)
def test_new_errors_give_one_line_with_field_and_reason(text: str, field: str, fragment: str):
    _assert_line(_error(text), field, fragment)


def test_error_names_the_file(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(CAM + OBJ + ORBIT + "centre = [0, 0, 0]\nradius = 0\nspeed = 0.5\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value) == f"{path}: objects[0].motion.radius: must be > 0, got 0"


def test_scene_from_dict_with_motion():
    data = {
        "camera": {},
        "objects": [
            {
                "shape": "cube",
                "motion": {"type": "orbit", "centre": (0, 0, -5), "radius": 1, "speed": 0.5},
            }
        ],
    }
    assert isinstance(scene_from_dict(data).objects[0].motion, CircularOrbit)
    data["objects"][0]["motion"]["speed"] = 2
    with pytest.raises(SceneError) as info:
        scene_from_dict(data)
    assert str(info.value) == "objects[0].motion.speed: speed 2 must be < 1 (units of c)"


# --------------------------------------------------------------------------------------------
# The Python API
# --------------------------------------------------------------------------------------------


def test_builtin_accepts_velocity_motion_and_spin(tmp_path):
    obj = SceneObject.builtin("cube", position=(1, 2, 3), velocity=(0.5, 0, 0))
    assert isinstance(obj.motion, UniformVelocity) and not obj.is_static
    np.testing.assert_allclose(obj.position_at(2.0), [2, 2, 3])

    orbit = CircularOrbit((0, 0, -10), 8.0, 0.9, phase_deg=90.0)
    spin = ConstantSpin((0, 1, 0), 0.1, initial=euler_rotation([0, 90, 0]))
    obj = SceneObject.builtin("sphere", motion=orbit, spin=spin)
    assert obj.motion is orbit and obj.spin is spin
    np.testing.assert_allclose(obj.position, orbit.position(0.0))
    np.testing.assert_allclose(obj.rotation, euler_rotation([0, 90, 0]))
    validate_scene(Scene(objects=[obj]))

    (tmp_path / "tri.obj").write_text(TRIANGLE_OBJ)
    obj = SceneObject.from_file(tmp_path / "tri.obj", euler_deg=(0, 0, 90), velocity=(0, 0.9, 0))
    assert isinstance(obj.motion, UniformVelocity)
    np.testing.assert_allclose(obj.rotation @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    obj = SceneObject.from_file(tmp_path / "tri.obj", spin=spin)
    assert obj.spin is spin and isinstance(obj.motion, AtRest)

    plain = SceneObject.builtin("cube")
    assert plain.is_static and isinstance(plain.motion, AtRest)


API_CONSTRUCTOR_ERRORS = [
    (dict(velocity=(1.0, 0, 0)), "velocity: speed |v| = 1 must be < 1"),
    (dict(velocity=(0, math.nan, 0)), "velocity: must be finite"),
    (
        dict(velocity=(0.5, 0, 0), motion=AtRest((0, 0, 0))),
        "velocity: cannot be combined with motion",
    ),
    (dict(position=(1, 0, 0), motion=AtRest((0, 0, 0))), "position: cannot be combined"),
    (
        dict(euler_deg=(0, 1, 0), spin=ConstantSpin((0, 1, 0), 1.0)),
        "euler_deg: cannot be combined with spin",
    ),
    (dict(motion="fast"), "motion: must be an object motion with position(t)"),
    (dict(spin=np.eye(3)), "spin: must be a spin with rotation(tau)"),
    (
        dict(motion=CallableObjectMotion(lambda t: (2.0 * t, 0.0, 0.0))),
        "motion: speed |v| = 2 must be < 1",
    ),
]


@pytest.mark.parametrize(("kwargs", "message"), API_CONSTRUCTOR_ERRORS)
def test_builtin_refuses_bad_motion_arguments(kwargs: dict, message: str):
    with pytest.raises(SceneError) as info:
        SceneObject.builtin("cube", **kwargs)
    assert str(info.value).startswith(message), str(info.value)
    assert "\n" not in str(info.value)


def test_replace_keeps_position_and_motion_consistent():
    static = SceneObject.builtin("cube", position=(1, 0, 0))
    moved = dataclasses.replace(static, position=np.array([5.0, 0.0, 0.0]))
    assert isinstance(moved.motion, AtRest)
    np.testing.assert_allclose(moved.motion.position(3.0), [5, 0, 0])
    turned = dataclasses.replace(static, rotation=euler_rotation([0, 0, 90]))
    np.testing.assert_allclose(turned.spin.rotation(1.0), euler_rotation([0, 0, 90]))

    orbit = CircularOrbit((0, 0, -10), 2.0, 0.5)
    orbiting = dataclasses.replace(static, motion=orbit)
    np.testing.assert_allclose(orbiting.position, [2.0, 0.0, -10.0])
    spinning = dataclasses.replace(static, spin=ConstantSpin((0, 0, 1), 1.0))
    np.testing.assert_allclose(spinning.rotation, np.eye(3))
    for obj in (moved, turned, orbiting, spinning):
        validate_scene(Scene(objects=[obj]))

    # SceneObject(mesh, motion=...) takes its position from the motion.
    obj = SceneObject(static.mesh, motion=UniformVelocity((0, 1, 0), (0.5, 0, 0)))
    np.testing.assert_allclose(obj.position, [0, 1, 0])
    assert obj.name == static.mesh.name or obj.name


def _scene(**objects_changes: object) -> Scene:
    obj = SceneObject.builtin("cube", velocity=(0.5, 0, 0))
    return Scene(objects=[dataclasses.replace(obj, **objects_changes)])


def _bad_orbit_speed() -> Scene:
    scene = _scene(motion=CircularOrbit((0, 0, -5), 1.0, 0.5))
    scene.objects[0].motion.speed = 1.5  # mutated after construction
    return scene


def _moved_after_construction() -> Scene:
    scene = _scene()
    scene.objects[0].position = np.array([9.0, 0.0, 0.0])
    return scene


def _turned_after_construction() -> Scene:
    scene = _scene()
    scene.objects[0].rotation = euler_rotation([0, 0, 90])
    return scene


API_ERRORS = [
    (lambda: Scene(objects=_scene().objects, image=ImageSettings(shading="flat")), "image.shading"),
    (
        lambda: _scene().replace(retarded_time=RetardedTimeSettings(solver="x")),
        "retarded_time.solver",
    ),
    (
        lambda: _scene().replace(retarded_time=RetardedTimeSettings(initial_guess="x")),
        "retarded_time.initial_guess",
    ),
    (
        lambda: _scene().replace(retarded_time=RetardedTimeSettings(tolerance=0.0)),
        "retarded_time.tolerance",
    ),
    (
        lambda: _scene().replace(retarded_time=RetardedTimeSettings(max_iterations=0)),
        "retarded_time.max_iterations",
    ),
    (lambda: _scene().replace(retarded_time=None), "retarded_time"),
    (
        lambda: _scene(motion=CircularOrbit((0, 0, -5), 1.0, 0.5)).replace(
            retarded_time=RetardedTimeSettings(solver="closed-form")
        ),
        "retarded_time.solver",
    ),
    (lambda: _scene(material=Material(blink_period=-1.0)), "objects[0].material.blink_period"),
    (lambda: _scene(material=Material(blink_duty=0.0)), "objects[0].material.blink_duty"),
    (lambda: _scene(motion="fast"), "objects[0].motion"),
    (lambda: _scene(spin=3), "objects[0].spin"),
    (_bad_orbit_speed, "objects[0].motion.speed"),
    (
        lambda: _scene(motion=CallableObjectMotion(lambda t: (0.0, 0.0, 3.0 * t))),
        "objects[0].motion",
    ),
    (_moved_after_construction, "objects[0].position"),
    (_turned_after_construction, "objects[0].rotation"),
]


@pytest.mark.parametrize(("make", "field"), API_ERRORS)
def test_validate_scene_checks_the_new_api_fields(make, field: str):
    with pytest.raises(SceneError) as info:
        validate_scene(make())
    assert info.value.field == field, str(info.value)
    assert str(info.value).startswith(f"{field}: ")
    assert "\n" not in str(info.value)


def test_callable_motion_is_checked_at_the_camera_time():
    # Fine at t = 0, faster than light at t = 2 (the frame's time).
    motion = CallableObjectMotion(lambda t: (0.25 * t * t, 0.0, 0.0))
    obj = SceneObject.builtin("cube", motion=motion)
    validate_scene(Scene(objects=[obj]))
    with pytest.raises(SceneError, match=r"^objects\[0\]\.motion: speed \|v\| = 1 must be < 1"):
        validate_scene(Scene(camera=Camera(time=2.0), objects=[obj]))


def test_keyframed_motion_and_spin_via_the_api_validate():
    motion = KeyframedObjectMotion([0.0, 1.0], [[0, 0, 0], [0.5, 0, 0]])
    spin = KeyframedSpin([0.0, 1.0], [np.eye(3), euler_rotation([0, 0, 90])])
    obj = SceneObject.builtin("cube", motion=motion, spin=spin)
    validate_scene(Scene(camera=Camera(time=0.5), objects=[obj]))
    hyp = HyperbolicMotion((0, 0, -3), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0))
    validate_scene(
        Scene(camera=Camera(time=50.0), objects=[SceneObject.builtin("cube", motion=hyp)])
    )


def test_orbit_with_spin_at_gamma_speed_over_radius_keeps_facing_the_track():
    speed, radius = 0.9, 15.0
    rate = _gamma(speed) * speed / radius
    text = (
        CAM
        + OBJ
        + ORBIT
        + f"centre = [0, 0, -30]\nradius = {radius}\nspeed = {speed}\n"
        + SPIN
        + f"rate = {rate!r}\n"
    )
    obj = loads_scene(text).objects[0]
    for t in (0.0, 3.0, 17.5, -40.0):
        # The velocity seen in the object's own axes stays the same.
        local = obj.rotation_at(t).T @ obj.velocity_at(t)
        np.testing.assert_allclose(local, [0.0, 0.0, -speed], atol=1e-12)


def test_the_python_examples_in_the_format_docs_run(tmp_path, monkeypatch):
    doc = Path(__file__).parents[1] / "docs" / "scene-format.md"
    blocks = doc.read_text(encoding="utf-8").split("```python\n")[1:]
    assert len(blocks) >= 2
    (tmp_path / "teapot.obj").write_text(TRIANGLE_OBJ)
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        namespace: dict[str, object] = {}
        exec(compile(block.split("```")[0], str(doc), "exec"), namespace)  # noqa: S102
        validate_scene(namespace["scene"])  # type: ignore[arg-type]


def test_auto_solver_resolves_per_object():
    rt = RetardedTimeSettings()
    assert rt.solver_for(SceneObject.builtin("cube")) == "closed-form"
    assert rt.solver_for(SceneObject.builtin("cube", velocity=(0.9, 0, 0))) == "closed-form"
    orbiting = SceneObject.builtin("cube", motion=CircularOrbit((0, 0, -5), 1.0, 0.5))
    spinning = SceneObject.builtin("cube", spin=ConstantSpin((0, 1, 0), 1.0))
    assert rt.solver_for(orbiting) == "newton" and rt.solver_for(spinning) == "newton"
    assert RetardedTimeSettings(solver="fixed-point").solver_for(orbiting) == "fixed-point"
