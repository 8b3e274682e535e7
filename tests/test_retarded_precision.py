"""The GPU's float32 retarded-time path (motion.glsl, ``retarded_time.precision = "single"``)
against the NumPy solver (float64) to the stated tolerance (RETARDED_SINGLE_* in
terrell/tolerances.py), in the hard cases: head-on near c with delays of thousands, orbit and
spin, hyperbolic motion, a keyframed spin, a far object, and the moving camera over frames
that reuse one motion table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from terrell.physics.motion import (
    CircularOrbit,
    ConstantSpin,
    HyperbolicMotion,
    KeyframedSpin,
    rotation_matrix,
    vertex_positions,
)
from terrell.physics.retarded import solve_retarded_times
from terrell.scene import (
    Camera,
    ImageSettings,
    RetardedTimeSettings,
    Scene,
    SceneObject,
    load_scene,
)
from terrell.scene.framing import frame_camera
from terrell.tolerances import RETARDED_SINGLE_DELAY_ABS, RETARDED_SINGLE_REL

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _scene(obj, precision="single", solver="auto"):
    return Scene(
        image=ImageSettings(width=48, height=32, samples=1),
        camera=Camera.uniform(),
        objects=[obj],
        retarded_time=RetardedTimeSettings(solver=solver, precision=precision),
    )


def _cases():
    roll = ConstantSpin((0.0, 0.0, 1.0), 0.5)  # about the velocity: below c at 0.9999c
    keyframed = KeyframedSpin(
        (0.0, 2.0, 4.0, 6.0), [rotation_matrix((0.0, 1.0, 0.0), a) for a in (0, 1, 2.5, 4)]
    )
    return {
        # delays about 3e5, F' = 1e-4 at the front: float32 of absolute delays fails here
        "head-on 0.9999c, spin": (
            SceneObject.builtin(
                "sphere", 1.0, position=(0.5, 0.3, -30.0), velocity=(0, 0, 0.9999), spin=roll
            ),
            0.0,
        ),
        # the same through a motion table (row 0 relative to a sample): float32 of absolute
        # table positions puts the float64 path's delays 78 off here
        "head-on 0.9999c, tabulated": (
            SceneObject.builtin(
                "cube",
                1.0,
                position=(0.5, 0.3, -30.0),
                velocity=(0, 0, 0.9999),
                spin=KeyframedSpin(
                    (-60.0, 0.0, 60.0),
                    [rotation_matrix((0.0, 0.0, 1.0), a) for a in (0.0, 0.3, 0.5)],
                ),
            ),
            0.0,
        ),
        "head-on 0.99c, Newton": (
            SceneObject.builtin("cube", 1.0, position=(0.5, 0.3, -30.0), velocity=(0, 0, 0.99)),
            0.0,
        ),
        "orbit and spin": (
            SceneObject.builtin(
                "cube",
                1.0,
                motion=CircularOrbit((0.0, 0.0, -8.0), 4.0, 0.9),
                spin=ConstantSpin((0.0, 1.0, 0.0), 0.2),
            ),
            2.0,
        ),
        "hyperbolic": (
            SceneObject.builtin(
                "cube",
                1.0,
                motion=HyperbolicMotion((-3.0, 0.0, -6.0), (0.0, 0.0, 0.0), (0.5, 0.0, 0.0)),
            ),
            4.0,
        ),
        "keyframed spin": (
            SceneObject.builtin(
                "cube", 1.0, position=(-4.0, 0.0, -6.0), velocity=(0.8, 0, 0), spin=keyframed
            ),
            3.0,
        ),
        "far": (
            SceneObject.builtin(
                "sphere",
                1.0,
                position=(3.0e4, 0.0, -1.0e5),
                velocity=(0.0, 0.6, 0.5),
                spin=ConstantSpin((0.3, 1.0, 0.0), 0.05),
            ),
            0.0,
        ),
    }


def _assert_matches_numpy(got, obj, cam):
    P = obj.mesh.positions.astype(np.float64)
    ref = solve_retarded_times(P, obj.motion, obj.spin, cam.position, cam.time, delta=1e-10)
    delay = cam.time - ref.time
    offset = vertex_positions(P, ref.time, obj.motion, obj.spin) - cam.position
    assert got["converged"].all()
    d_err = np.abs(got["delay"].astype(np.float64) - delay)
    assert np.all(d_err <= RETARDED_SINGLE_DELAY_ABS + RETARDED_SINGLE_REL * delay), d_err.max()
    r_err = np.linalg.norm(got["emission_offset"].astype(np.float64) - offset, axis=1)
    bound = RETARDED_SINGLE_DELAY_ABS + RETARDED_SINGLE_REL * np.linalg.norm(offset, axis=1)
    assert np.all(r_err <= bound), r_err.max()


@pytest.mark.parametrize("name", list(_cases()))
def test_float32_retarded_times_match_numpy(gl, name):
    obj, t = _cases()[name]
    solver = "newton" if "Newton" in name else "auto"
    scene = _scene(obj, solver=solver)
    gl.forget_history()
    got = gl.project(scene, time=t)[0]
    _assert_matches_numpy(got, obj, frame_camera(scene, t))


def test_float32_follows_the_moving_camera_over_frames(gl):
    # the table built at the first frame serves the next ones (shifted by the camera's
    # motion, its base sample kept); the initial guesses come from the history
    scene = load_scene(EXAMPLES / "moving_camera_and_objects.toml")
    scene = scene.replace(image=ImageSettings(width=48, height=32, samples=1))
    assert scene.retarded_time.precision == "single"
    gl.forget_history()
    for t in (10.0, 10.25, 10.5):
        got = gl.project(scene, time=t, advance=True)
        cam = frame_camera(scene, t)
        for obj, res in zip(scene.objects, got, strict=True):
            if obj.motion is not None:
                _assert_matches_numpy(res, obj, cam)


def test_float32_and_float64_paths_agree_and_differ_in_their_rounding(gl):
    obj, t = _cases()["orbit and spin"]
    single = gl.project(_scene(obj, "single"), time=t)[0]
    double = gl.project(_scene(obj, "double"), time=t)[0]
    assert single["converged"].all() and double["converged"].all()
    tol = RETARDED_SINGLE_DELAY_ABS + RETARDED_SINGLE_REL * double["delay"]
    assert np.all(np.abs(single["delay"] - double["delay"]) <= tol)
    # two programs ran: the float64 path's rounding is not the float32 path's
    assert not np.array_equal(single["emission_offset"], double["emission_offset"])


def test_the_float32_reference_is_the_tables_interpolant():
    # moving._hermite_row0 (the reference r_ref, tau_ref of a tabulated motion) is one sample
    # of MotionTable.state_at, the CPU twin of the GPU's interpolation
    from terrell.rasterizer.motion_table import MotionTable
    from terrell.rasterizer.moving import _hermite_row0

    motion = CircularOrbit((0.0, 0.0, -8.0), 4.0, 0.9)
    table = MotionTable.build(motion, None, 1.0, np.array([0.0, 0.0, 0.0]), 2.0)
    for d in np.linspace(table.window[0], table.window[1], 7):
        at = (d - table.start) / table.step
        i = int(np.floor(at))
        want = table.state_at(np.array([d]))
        got = _hermite_row0(table, i, at - i)
        np.testing.assert_allclose(got[:3], want["origin"][0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[3], want["proper_time"][0], rtol=0, atol=1e-12)
