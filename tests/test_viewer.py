"""terrell view: the display pass, the renderer's texture output, and the window under Xvfb.

The window tests start their own X server (Debian's Xvfb, installed by ./run.sh) on a display
number it picks itself, and send keys with xdotool. They fail, not skip, when either is missing.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from terrell.image import srgb_encode, to_uint8, tone_map
from terrell.physics.flight import FlightState
from terrell.scene import load_scene, loads_scene

#: A replayed frame against ``terrell render`` of the same camera state: the same renderer,
#: MSAA samples and resolve, so only the tone map differs (float32 on the GPU, float64 on the
#: CPU), which moves a pixel by at most one 8-bit level where it lies on a rounding boundary.
SCREENSHOT_TOLERANCE = 1
#: --record then --replay: the replayed camera state against the recorded keyframes.
PATH_TOLERANCE = 1e-6
VIEW_TIMEOUT = 240  # seconds for one viewer run (a few frames of a small scene)

SCENE = """
[image]
width = 160
height = 90
exposure = 0.5

[camera]
time = 1.0
position = [0.0, 0.5, 4.0]
forward = [0.2, -0.1, -1.0]

[[lights]]
direction = [-0.3, -1.0, -0.5]

[[objects]]
name = "cube"
shape = "cube"
size = 1.5
position = [0.0, 0.0, -2.0]

[[objects]]
name = "sphere"
shape = "sphere"
size = 0.7
position = [-3.0, 0.5, -4.0]
velocity = [0.5, 0.0, 0.0]
  [objects.material]
  temperature = 4000.0
"""


def _terrell(*args, env=None, timeout=VIEW_TIMEOUT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "terrell", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
    )


def _check(proc: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def xvfb():
    """An X server of our own: Xvfb picks a free display number and reports it (-displayfd)."""
    from terrell.errors import TerrellError
    from terrell.viewer.xvfb import start_xvfb

    try:
        proc, display = start_xvfb("640x480x24")
    except TerrellError as exc:
        pytest.fail(str(exc))
    env = {k: v for k, v in os.environ.items() if k != "WAYLAND_DISPLAY"}
    env["DISPLAY"] = display
    try:
        yield env
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("view") / "scene.toml"
    path.write_text(SCENE)
    return path


FRAMES = 12
FPS = 30.0
ACCELERATION = 0.8
THROTTLE = 4  # full


@pytest.fixture(scope="module")
def flight(xvfb, scene_file, tmp_path_factory):
    """A flight at full throttle, recorded: fixed clock steps of 1/fps, so it is known exactly."""
    out = tmp_path_factory.mktemp("flight")
    record = out / "flight.toml"
    _check(
        _terrell(
            "view", scene_file, "--throttle", THROTTLE, "--acceleration", ACCELERATION,
            "--exit-after-frames", FRAMES, "--fps", FPS, "--record", record,
            "--state-out", out / "state.json", env=xvfb,
        )
    )  # fmt: skip
    return record, json.loads((out / "state.json").read_text())


def test_no_display_is_one_line_and_exit_status_2(scene_file):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = _terrell("view", scene_file, env=env, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr == "terrell: error: no display: set DISPLAY, or use terrell animate\n"


def test_display_pass_is_the_cpu_tone_map(gl):
    """display.frag.glsl against terrell.image.tone_map + srgb_encode (its CPU twin)."""
    from terrell.rasterizer.display import Display

    ctx = gl.ctx
    rng = np.random.default_rng(3)
    h, w = 24, 40
    image = np.exp(rng.normal(0.0, 3.0, (h, w, 3))).astype(np.float32)
    image[0, :10] = (-0.2, 0.4, 3.0)  # out of gamut: desaturated
    image[1, :10] = 0.0
    with ctx:
        texture = ctx.texture((w, h), 4, dtype="f4")
        rgba = np.concatenate([image, np.ones((h, w, 1), np.float32)], axis=-1)
        texture.write(rgba[::-1].tobytes())
        target = ctx.framebuffer([ctx.renderbuffer((w, h), 4)])
    display = Display(ctx)
    try:
        display.show(texture, target, exposure=1.5)
        got = display.screenshot(target).astype(int)
        assert display.non_finite_texels() == 0
    finally:
        display.release()
        with ctx:
            texture.release()
            target.release()
    want = to_uint8(srgb_encode(tone_map(image, 1.5))).astype(int)
    assert np.abs(got - want).max() <= SCREENSHOT_TOLERANCE


def test_small_image_for_auto_exposure_is_the_box_average(gl):
    """Display.small_image: the frame halved on the GPU (mipmaps) until it fits, read back."""
    from terrell.rasterizer.display import Display

    rng = np.random.default_rng(5)
    image = rng.uniform(0.0, 4.0, (64, 128, 3)).astype(np.float32)
    with gl.ctx:
        texture = gl.ctx.texture((128, 64), 4, dtype="f4")
        rgba = np.concatenate([image, np.ones((64, 128, 1), np.float32)], axis=-1)
        texture.write(rgba[::-1].tobytes())
    display = Display(gl.ctx)
    try:
        small = display.small_image(texture, max_width=32)
    finally:
        display.release()
        with gl.ctx:
            texture.release()
    want = image.reshape(16, 4, 32, 4, 3).mean(axis=(1, 3))
    assert small.shape == (16, 32, 3)
    np.testing.assert_allclose(small, want, rtol=1e-5)


def test_render_to_texture_is_the_read_image(gl, scene_file):
    """Renderer.render(read=False) leaves on the GPU the image read=True returns."""
    scene = load_scene(scene_file)
    want = gl.render(scene, time=1.5)
    kept = gl.render(scene, time=1.5, read=False)
    assert kept.image is None and kept.texture.size == (160, 90)
    with gl.ctx:
        data = np.frombuffer(kept.texture.read(), np.float32).reshape(90, 160, 4)
    np.testing.assert_array_equal(data[::-1, :, :3], want.image)
    assert kept.primitives == want.primitives


def test_recorded_flight_is_the_exact_flight_and_a_valid_scene(flight, scene_file):
    """The keyframes are the flight integrator's states for the fixed clock, and the file is
    a scene that terrell render renders."""
    record, state = flight
    scene = load_scene(record)
    start = load_scene(scene_file).camera
    want = FlightState.from_camera(
        1.0, start.position_at(1.0), start.velocity_at(1.0), start.forward_at(1.0), start.up_at(1.0)
    )
    for _ in range(FRAMES):
        want = want.advanced(1.0 / FPS, ACCELERATION)
    assert state["time"] == pytest.approx(want.time, abs=1e-12)
    np.testing.assert_allclose(state["position"], want.position, atol=1e-12)
    np.testing.assert_allclose(scene.camera.position_at(want.time), want.position, atol=1e-12)
    np.testing.assert_allclose(scene.camera.velocity_at(want.time), want.velocity, atol=1e-12)
    np.testing.assert_allclose(scene.camera.forward_at(want.time), want.forward, atol=1e-12)
    assert state["beta"] == pytest.approx(np.tanh(ACCELERATION * FRAMES / FPS), rel=1e-12)
    assert [o.name for o in scene.objects] == ["cube", "sphere"]
    assert (scene.image.width, scene.image.height) == (160, 90)  # the window's size
    from terrell.scene import loader

    if "animation" in loader.TOP_FIELDS:  # terrell animate renders the flight as flown
        times = scene.camera.worldline.times
        assert scene.animation.start == times[0] and scene.animation.end == times[-1]


def test_replay_reproduces_the_recorded_path(flight, xvfb, tmp_path):
    """--record then --replay (recording the replay again): the replayed camera follows the
    recorded one to 1e-6 at every replayed frame."""
    record, _ = flight
    again = tmp_path / "again.toml"
    _check(
        _terrell(
            "view", "--replay", record, "--exit-after-frames", FRAMES, "--fps", FPS,
            "--record", again, env=xvfb,
        )
    )  # fmt: skip
    recorded = load_scene(record).camera
    replayed = load_scene(again).camera.worldline
    assert replayed.times.size >= FRAMES - 1
    for i, t in enumerate(replayed.times):
        np.testing.assert_allclose(
            replayed.positions[i], recorded.position_at(t), atol=PATH_TOLERANCE
        )
        np.testing.assert_allclose(
            replayed.velocities[i], recorded.velocity_at(t), atol=PATH_TOLERANCE
        )
    orientation = load_scene(again).camera.orientation
    for t in replayed.times:
        np.testing.assert_allclose(
            orientation.forward(t), recorded.forward_at(t), atol=PATH_TOLERANCE
        )
        np.testing.assert_allclose(orientation.up(t), recorded.up_at(t), atol=PATH_TOLERANCE)


def test_replayed_screenshot_is_terrell_render_of_the_same_camera(flight, xvfb, tmp_path):
    record, _ = flight
    shot, state_path, ref = tmp_path / "shot.png", tmp_path / "state.json", tmp_path / "ref.png"
    _check(
        _terrell(
            "view", "--replay", record, "--exit-after-frames", 6, "--fps", FPS, "--no-hud",
            "--screenshot", shot, "--state-out", state_path, env=xvfb,
        )
    )  # fmt: skip
    state = json.loads(state_path.read_text())
    _check(_terrell("render", record, "--time", repr(state["time"]), "-o", ref))
    got = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    want = np.asarray(Image.open(ref).convert("RGB"), dtype=int)
    assert got.shape == want.shape == (90, 160, 3)
    assert want.max() > 40, "the reference frame is dark: the test scene shows nothing"
    assert np.abs(got - want).max() <= SCREENSHOT_TOLERANCE


def _xdotool(*args: str, env) -> str:
    binary = shutil.which("xdotool")
    if binary is None:
        pytest.fail("xdotool is not installed: ./run.sh installs it (Debian package xdotool)")
    proc = subprocess.run([binary, *args], capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 0, f"xdotool {' '.join(args)}: {proc.stderr}"
    return proc.stdout


def test_keys_change_the_speed_the_hud_shows(xvfb, scene_file, tmp_path):
    """Three presses of W (throttle up) and time running: the camera, at rest at the start,
    moves; the HUD's throttle and speed lines say so. Escape quits."""
    state_path = tmp_path / "state.json"
    viewer = subprocess.Popen(
        [sys.executable, "-m", "terrell", "view", str(scene_file), "--state-out", str(state_path)],
        env=xvfb,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        ready = viewer.stdout.readline()  # after its first frame
        assert "H shows the keys" in ready, ready + viewer.stderr.read()
        window = _xdotool("search", "--sync", "--name", "terrell view", env=xvfb).split()[0]
        _xdotool("windowfocus", "--sync", window, env=xvfb)
        time.sleep(0.5)  # frames with the camera at rest
        for _ in range(3):
            _xdotool("key", "--delay", "100", "w", env=xvfb)
        time.sleep(2.0)  # frames under thrust
        _xdotool("key", "Escape", env=xvfb)
        out, err = viewer.communicate(timeout=VIEW_TIMEOUT)
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
    assert viewer.returncode == 0, err
    state = json.loads(state_path.read_text())
    assert state["throttle"] == 3
    assert state["thrust"] == pytest.approx(0.5 * 3 / 4)  # default acceleration 0.5
    assert 0.0 < state["beta"] < 1.0
    hud = "\n".join(state["hud"])
    assert "throttle +3/4" in hud
    assert f"beta (v/c)  {state['beta']:.6f}" in hud
    assert state["time"] > 1.0


def test_recording_a_paused_flight_says_so(xvfb, scene_file, tmp_path):
    proc = _terrell(
        "view", scene_file, "--paused", "--exit-after-frames", 2, "--record", tmp_path / "r.toml",
        env=xvfb,
    )  # fmt: skip
    assert proc.returncode == 2
    assert "nothing to record" in proc.stderr and proc.stderr.count("\n") == 1


def test_toml_writer_round_trips_scene_data():
    from terrell.viewer.recording import dumps_toml

    text = dumps_toml(
        {
            "image": {"width": 64, "height": 32, "background": [0.0, 0.1, 1e-5]},
            "camera": {"keyframes": [{"time": 0.0, "position": [1.0, 2.0, 3.0]},
                                     {"time": 1.0 / 3.0, "position": [1.1, 2.0, 3.0]}]},
            "objects": [{"name": 'a "cube"', "shape": "cube", "material": {"temperature": 5e3}}],
        }
    )  # fmt: skip
    scene = loads_scene(text)
    assert scene.image.width == 64 and scene.image.background[2] == 1e-5
    assert scene.camera.worldline.times[1] == 1.0 / 3.0  # floats read back exactly
    assert scene.objects[0].name == 'a "cube"' and scene.objects[0].material.temperature == 5e3


def test_dynamic_resolution_shrinks_only_where_it_helps():
    """Fill-bound frames (time ∝ pixels): the largest size that fits the budget. Geometry-bound
    frames (a fixed cost over the budget): no smaller than buys 15 %. Still: full size."""
    from terrell.viewer.resolution import SCALES, DynamicResolution

    full = (640, 360)
    fill = DynamicResolution(full, fps=30.0)
    per_pixel = 0.1 / (640 * 360)  # 100 ms at full size: 3x over the budget
    for _ in range(30):
        size = fill.choose(changing=True)
        fill.record(size, per_pixel * size[0] * size[1])
    w, h = fill.choose(changing=True)
    assert per_pixel * w * h <= 0.9 / 30.0
    bigger = fill.size_at(max(fill.level - 1, 0))
    assert per_pixel * bigger[0] * bigger[1] > 0.9 / 30.0 * 0.85  # no larger size fits well
    assert fill.choose(changing=False) == full

    geometry = DynamicResolution(full, fps=30.0)
    for _ in range(30):
        size = geometry.choose(changing=True)
        geometry.record(size, 0.2 + 0.01 * (size[0] * size[1]) / (640 * 360))
    assert geometry.choose(changing=True) == full  # 210 ms vs 200.6 ms: not worth it
    assert SCALES[0] == 1.0


def test_pilot_keys_and_clock():
    """Throttle steps and their thrust, hold and stop, the time rate, and a replay ignoring
    the flight keys; world time advances by γ dτ."""
    import math

    from terrell.viewer.controls import THROTTLE_STEPS, Pilot, ReplayPath

    scene = loads_scene(SCENE)
    flight = FlightState.from_camera(0.0, (0, 0, 0), (0.6, 0, 0), (1, 0, 0), (0, 1, 0))
    pilot = Pilot(flight=flight, acceleration=0.8)
    pilot.tick(0.5)  # coasting at 0.6c: t̂ advances by γ dτ = 1.25 * 0.5
    assert pilot.flight.time == pytest.approx(0.625) and pilot.flight.proper_time == 0.5
    for _ in range(THROTTLE_STEPS + 2):
        pilot.act("throttle_up")
    assert pilot.throttle == THROTTLE_STEPS and pilot.thrust == 0.8
    pilot.act("faster")
    pilot.tick(0.25)  # 0.5 of proper time at full thrust along the motion
    assert pilot.flight.rapidity == pytest.approx(math.atanh(0.6) + 0.4, rel=1e-12)
    pilot.act("hold_velocity")
    assert pilot.thrust == 0.0
    pilot.act("stop")
    assert pilot.flight.beta == 0.0
    pilot.act("pause")
    before = pilot.flight
    pilot.tick(1.0)
    assert pilot.flight is before and not pilot.changing(scene_static=False)
    pilot.act("exposure_auto")  # only where terrell.image has an auto-exposure rule
    assert not pilot.auto_exposure
    pilot.can_auto_expose = True
    pilot.act("exposure_auto")
    assert pilot.auto_exposure
    pilot.act("exposure_up")
    assert not pilot.auto_exposure
    replaying = Pilot(flight=flight, replay=ReplayPath(scene.camera))
    replaying.act("throttle_up")
    replaying.act("stop")
    assert replaying.throttle == 0 and replaying.flight is flight
