"""terrell.farm: frames from worker processes bit-identical to one process (moving objects
solved by Newton from guess 3 included), a worker killed mid-run, unreadable meshes, workers
that cannot start, sweeps, EGL devices."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pytest

from terrell.animation import animate
from terrell.cli import main
from terrell.errors import TerrellError
from terrell.farm import render_animation
from terrell.farm.api import plan_runs
from terrell.farm.devices import egl_devices, format_devices
from terrell.farm.sweep import Sweep, expand_braces, parse_assignments
from terrell.farm.work import RenderOptions
from terrell.rasterizer.history import history_objects

ROOT = Path(__file__).resolve().parent.parent
MOVING = ROOT / "examples" / "moving_camera_and_objects.toml"
# 10 frames at t̂ = 6.0, 6.4, ... 9.6: the cube (uniform motion with spin: Newton), the
# orbiter and the braking rocket (tabulated: Newton) all from the extrapolated guess (3)
FRAMES = {"start": 6.0, "speed": 4.0, "fps": 10.0, "duration": 1.0, "size": (48, 32)}
CLI_FRAMES = ["--start", "6", "--speed", "4", "--fps", "10", "--duration", "1", "--size", "48x32"]


def _frames(folder: Path) -> list[np.ndarray]:
    files = sorted(folder.glob("frame_*.npy"))
    return [np.load(f) for f in files]


@pytest.fixture(scope="module")
def one_process(tmp_path_factory) -> list[np.ndarray]:
    """The reference: terrell animate in one process, one renderer, linear frames."""
    out = tmp_path_factory.mktemp("one") / "frames"
    result = animate(MOVING, out, linear=True, **FRAMES)
    assert len(result.frames) == 10
    return _frames(out)


def _assert_identical(got: list[np.ndarray], want: list[np.ndarray]) -> None:
    assert len(got) == len(want)
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        assert g.dtype == w.dtype == np.float32
        assert np.array_equal(g, w), f"frame {i}: {int((g != w).sum())} values differ"


def test_the_scene_uses_the_history():
    """The test scene's frames depend on earlier frames (else the replay is not tested)."""
    from terrell.scene import load_scene

    names = {o.name for o in history_objects(load_scene(MOVING))}
    assert {"cube", "orbiter", "braking rocket"} <= names


def test_runs_cover_every_frame_once():
    options = RenderOptions()
    for count, workers in [(1, 1), (10, 2), (97, 3), (1000, 4)]:
        runs = plan_runs(count, workers, 0, range(count), options)
        covered = [i for r in runs for i in range(r.first, r.stop)]
        assert covered == list(range(count))
        assert all(1 <= len(r) <= 24 for r in runs)


def test_two_workers_are_bit_identical_to_one_process(one_process, tmp_path, capsys):
    out = tmp_path / "two"
    args = ["animate", str(MOVING), "-o", str(out), "--linear", *CLI_FRAMES, "--workers", "2"]
    assert main(args) == 0
    assert "10 frames 48x32" in capsys.readouterr().out
    _assert_identical(_frames(out), one_process)


def test_history_replay_is_bit_identical(gl, one_process):
    """A worker starting at frame k replays the whole history (compute shader (1) for every
    earlier frame) and then renders frame k bit for bit as one process does. Rendering only
    the two frames before it (the obvious rebuild) is not relied on: whether it leaves the last
    bits of the delays the same depends on how far the solver converges from each start."""
    from terrell.animation import frame_times
    from terrell.rasterizer.history import replay_history
    from terrell.scene import load_scene

    scene = load_scene(MOVING)
    times = frame_times(scene, **{k: v for k, v in FRAMES.items() if k != "size"})
    size = FRAMES["size"]
    for k in range(2, 10):
        gl.forget_history()
        for j in range(k):
            replay_history(gl, scene, times[j], size)
        replayed = gl.render(scene, time=times[k], size=size).image
        assert np.array_equal(replayed, one_process[k]), f"frame {k} after the replay"
    gl.forget_history()


@pytest.mark.parametrize("exposure", [None, "auto"])
def test_mp4_from_two_workers_has_the_frames_of_one_process(tmp_path, exposure):
    """At the scene's fixed exposure the workers tone map (display pixels travel); with
    "auto", which follows the frames in order, linear frames travel and the parent tone maps."""
    av = pytest.importorskip("av")
    one, two = tmp_path / "one.mp4", tmp_path / "two.mp4"
    animate(MOVING, one, exposure=exposure, **FRAMES)
    result = render_animation(MOVING, two, workers=2, exposure=exposure, **FRAMES)
    assert result.path == two and len(result.frames) == 10
    assert [s.index for s in result.frames] == list(range(10))
    assert not list(tmp_path.glob(".*partial*"))

    def decoded(path):
        with av.open(str(path)) as container:
            return [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]

    a, b = decoded(one), decoded(two)
    assert len(a) == len(b) == 10
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        assert np.array_equal(x, y), f"frame {i}"


def test_worker_killed_mid_run_is_replaced(one_process, tmp_path):
    """SIGKILL to the worker of frame 0 as soon as that frame arrives (it is then rendering
    frame 1, the rest of its run): the animation completes with every frame once, identical
    to the undisturbed run, and the worker is replaced."""
    killed = []

    def on_frame(stats, total):
        if stats.index == 0:
            os.kill(stats.pid, signal.SIGKILL)
            killed.append(stats.pid)

    out = tmp_path / "frames"
    result = render_animation(MOVING, out, workers=2, linear=True, on_frame=on_frame, **FRAMES)
    assert killed and result.restarts == 1
    assert [s.index for s in result.frames] == list(range(10))
    _assert_identical(_frames(out), one_process)
    assert not list(out.glob(".*partial*"))


def test_unreadable_mesh_is_one_error_and_no_file(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(
        '[camera]\ntime = 0.0\n[[objects]]\nmesh = "missing.obj"\nposition = [0, 0, -5]\n'
    )
    out = tmp_path / "out.mp4"
    args = ["animate", str(scene), "-o", str(out), "--duration", "0.2", "--workers", "2"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "scene.toml" in err[0] and "objects[0].mesh" in err[0] and "missing.obj" in err[0]
    assert list(tmp_path.iterdir()) == [scene]


def test_worker_that_cannot_start_is_one_error_and_no_file(tmp_path, capsys, monkeypatch):
    """A worker without a working OpenGL (here: a backend that does not exist, in the
    workers' environment) ends the animation with one line naming the worker, exit 2, and
    no video, partial or not."""
    monkeypatch.setenv("TERRELL_GL_BACKEND", "no-such-backend")
    out = tmp_path / "out.mp4"
    args = ["animate", str(MOVING), "-o", str(out), *CLI_FRAMES, "--workers", "2"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "cannot start worker" in err[0] and "pid" in err[0] and "OpenGL" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_bad_workers_value(capsys):
    with pytest.raises(SystemExit):
        main(["animate", str(MOVING), "-o", "x.mp4", "--workers", "0"])
    assert "--workers" in capsys.readouterr().err
    with pytest.raises(TerrellError, match="workers"):
        render_animation(MOVING, "x.mp4", workers="many", **FRAMES)


# --------------------------------------------------------------------------------------------
# Sweeps
# --------------------------------------------------------------------------------------------


def test_brace_expansion():
    assert expand_braces("[0,0,-{0.5,0.9,0.99}]") == ["[0,0,-0.5]", "[0,0,-0.9]", "[0,0,-0.99]"]
    assert expand_braces("{1,2}x{a,b}") == ["1xa", "1xb", "2xa", "2xb"]
    assert expand_braces("{temperature = 5000, emission = 1}") == [
        "{temperature = 5000, emission = 1}"
    ]  # a TOML inline table
    assert expand_braces("0.5") == ["0.5"]


def test_assignments():
    (a,) = parse_assignments([["camera.velocity=[0,0,-{0.5,0.9}]"]])
    assert a.path == ("camera", "velocity")
    assert a.values == ([0, 0, -0.5], [0, 0, -0.9])
    # the shell's brace expansion: several words in one --set are one field's values
    (b,) = parse_assignments([["objects[sphere].size=1", "objects[sphere].size=2"]])
    assert b.path == ("objects", ("name", "sphere"), "size") and b.values == (1, 2)
    (c,) = parse_assignments(["objects[1].material.temperature={3000,6500}"])
    assert c.path == ("objects", 1, "material", "temperature") and c.values == (3000, 6500)
    with pytest.raises(TerrellError, match="KEY=VALUE"):
        parse_assignments([["camera.velocity"]])
    with pytest.raises(TerrellError, match="one --set sets one field"):
        parse_assignments([["camera.time=1", "image.exposure=2"]])
    with pytest.raises(TerrellError, match="not a TOML value"):
        parse_assignments([["camera.time=[1,"]])


def test_sweep_product_and_errors(tmp_path):
    scene = ROOT / "examples" / "fig09_sphere_grid.toml"
    sweep = Sweep.build(
        scene,
        parse_assignments(
            [["camera.velocity=[{0.5,0.9,0.99},0,0]"], ["objects[sphere].size={3,6}"]]
        ),
    )
    assert len(sweep) == 6
    assert sweep.combinations[:2] == [("[0.5,0,0]", "3"), ("[0.5,0,0]", "6")]
    assert [float(s.camera.velocity_at()[0]) for s in sweep.scenes] == [
        0.5,
        0.5,
        0.9,
        0.9,
        0.99,
        0.99,
    ]
    with pytest.raises(TerrellError, match=r"camera.velocity=\[1.5,0,0\].*camera.velocity"):
        Sweep.build(scene, parse_assignments([["camera.velocity=[1.5,0,0]"]]))
    with pytest.raises(TerrellError, match="no entry of objects is named 'cube'"):
        Sweep.build(scene, parse_assignments([["objects[cube].size=1"]]))
    with pytest.raises(TerrellError, match=r"has 2 entries, no \[5\]"):
        Sweep.build(scene, parse_assignments([["objects[5].size=1"]]))


STILL = """
[image]
width = 40
height = 30
samples = 1

[camera]
time = 0.0
velocity = VELOCITY

[[lights]]
direction = [0.0, -1.0, -1.0]

[[objects]]
name = "box"
shape = "cube"
position = [0.3, 0.2, -4.0]
"""


def test_sweep_stills_on_two_workers_equal_terrell_render(tmp_path, capsys):
    """Each still of the sweep is the PNG terrell render writes for the scene file with the
    value substituted by hand."""
    from PIL import Image

    scene = tmp_path / "scene.toml"
    scene.write_text(STILL.replace("VELOCITY", "[0.0, 0.0, 0.0]"))
    out = tmp_path / "sweep"
    args = ["sweep", str(scene), "--set", "camera.velocity=[0,0,-{0.5,0.9}]", "-o", str(out)]
    assert main([*args, "--workers", "2"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["sweep.tsv", "sweep_000.png", "sweep_001.png"]
    rows = (out / "sweep.tsv").read_text().splitlines()
    assert rows == [
        "file\tcamera.velocity",
        "sweep_000.png\t[0,0,-0.5]",
        "sweep_001.png\t[0,0,-0.9]",
    ]
    for k, beta in enumerate(("0.5", "0.9")):
        variant = tmp_path / f"variant{k}.toml"
        variant.write_text(STILL.replace("VELOCITY", f"[0.0, 0.0, -{beta}]"))
        png = tmp_path / f"render{k}.png"
        assert main(["render", str(variant), "-o", str(png)]) == 0
        want = np.asarray(Image.open(png))
        got = np.asarray(Image.open(out / f"sweep_{k:03d}.png"))
        assert want.std() > 0  # the cube is in the picture
        assert np.array_equal(got, want), f"still {k}"
    assert "wrote 2 stills" in capsys.readouterr().out


# --------------------------------------------------------------------------------------------
# Devices
# --------------------------------------------------------------------------------------------


def test_info_devices_lists_the_egl_devices(capsys):
    assert main(["info", "--devices"]) == 0
    out = capsys.readouterr().out.splitlines()
    devices = egl_devices()
    assert devices, "EGL renders the test suite, so it enumerates at least one device"
    assert out == format_devices(devices)
    assert out[0].startswith(f"EGL devices: {len(devices)}")
    for d in devices:
        assert any(line.startswith(f"  [{d.index}] ") for line in out)
        if "EGL_MESA_device_software" in d.extensions:
            assert d.software and d.cuda_device is None


def test_farm_options_of_the_command_line():
    from terrell.cli import _farm_options, _parser

    def options(*extra):
        return _farm_options(_parser().parse_args(["animate", "s.toml", "-o", "o.mp4", *extra]))

    assert options() == {"workers": 1}
    assert options("--workers", "auto") == {"workers": "auto"}
    assert options("--ray") == {"workers": "auto", "cluster": "ray", "address": "auto"}
    assert options("--ray", "10.0.0.1:6379", "--workers", "3") == {
        "workers": 3,
        "cluster": "ray",
        "address": "10.0.0.1:6379",
    }
