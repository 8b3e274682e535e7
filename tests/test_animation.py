"""terrell animate: frame times, the [animation] table, the outputs, Ctrl-C, framing."""

from __future__ import annotations

import base64
import math
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from terrell.animation import (
    Animation,
    BackgroundWriter,
    FrameTimes,
    GifWriter,
    InOrder,
    animate,
    display_pixels,
    frame_times,
    show_animation,
)
from terrell.cli import main
from terrell.errors import SceneError, TerrellError
from terrell.scene import loads_scene, when_seen

ROOT = Path(__file__).resolve().parent.parent

# A camera passing a cube at rest, a sphere in uniform motion (closed-form retarded time) and a
# sphere on an orbit (Newton from the extrapolated guess (3)): every kind of retarded-time
# work carries from frame to frame.
SCENE = """
[image]
width = 64
height = 36
samples = 1

[camera]
time = 0.0
velocity = [0.6, 0.0, 0.0]

[animation]
start = 1.0
end = 1.5
fps = 10
speed = 1

[[lights]]
direction = [0.0, -1.0, -1.0]

[[objects]]
shape = "cube"
position = [1.0, 0.0, -5.0]

[[objects]]
shape = "sphere"
size = 0.6
position = [-1.0, 0.5, -4.0]
velocity = [0.5, 0.0, 0.0]

[[objects]]
shape = "sphere"
size = 0.4
  [objects.motion]
  type = "orbit"
  centre = [0.0, -0.5, -6.0]
  radius = 1.5
  speed = 0.7
"""


def _scene_file(tmp_path: Path, text: str = SCENE) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


# -- frame times ------------------------------------------------------------------------------


def test_frame_times_follow_start_plus_speed_i_over_fps():
    times = frame_times(start=2.0, end=6.0, fps=4.0, speed=2.0)
    assert len(times) == 8  # (6 - 2) * 4 / 2 frames, the end excluded
    assert list(times) == [2.0 + 2.0 * i / 4.0 for i in range(8)]
    assert times.duration == 2.0 and times.end == 6.0
    assert len(frame_times(start=0.0, duration=1.5, fps=30)) == 45
    assert len(frame_times(start=0.0, end=1.01, fps=10)) == 11  # 10.1 frames -> 11
    assert times[-1] == times[7]
    with pytest.raises(IndexError):
        times[8]


def test_frame_times_take_the_scene_defaults_and_refuse_contradictions():
    scene = loads_scene(SCENE)
    times = frame_times(scene)
    assert (times.start, times.fps, times.speed, len(times)) == (1.0, 10.0, 1.0, 5)
    assert frame_times(scene, fps=20).count == 10
    no_table = loads_scene(SCENE.replace("end = 1.5\n", ""))
    with pytest.raises(TerrellError, match="--end"):
        frame_times(no_table)
    assert frame_times(no_table, duration=0.5).start == 1.0
    with pytest.raises(TerrellError, match="not both"):
        frame_times(scene, end=3.0, duration=1.0)
    with pytest.raises(TerrellError, match="after the start"):
        frame_times(scene, end=0.5)
    with pytest.raises(TerrellError, match="fps"):
        frame_times(scene, fps=0)


@pytest.mark.parametrize(
    "line, field",
    [
        ("fps = 0", "animation.fps"),
        ("fps = 1e9", "animation.fps"),
        ('fps = "fast"', "animation.fps"),
        ("speed = -1", "animation.speed"),
        ("end = 0.5", "animation.end"),
        ("start = nan", "animation.start"),
        ("length = 3", "animation.length"),
    ],
)
def test_animation_table_errors_name_the_field(tmp_path, capsys, line, field):
    key = line.split(" = ")[0]
    text = SCENE.replace("[animation]\n", f"[animation]\n{line}\n")
    if key in ("fps", "speed", "end", "start"):  # replace the table's own value
        text = SCENE.replace(next(x for x in SCENE.splitlines() if x.startswith(f"{key} = ")), line)
    with pytest.raises(SceneError, match=field.replace(".", r"\.")):
        loads_scene(text)
    code = main(["animate", str(_scene_file(tmp_path, text)), "-o", str(tmp_path / "x.gif")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and field in err


# -- outputs ----------------------------------------------------------------------------------


def test_png_frames_equal_terrell_render_at_each_time(tmp_path, capsys):
    """One renderer for all frames (retarded-time history kept) against a fresh `terrell
    render --time t̂_i` per frame: the same PNG bytes' pixels."""
    from PIL import Image

    scene = _scene_file(tmp_path)
    out = tmp_path / "frames"
    assert main(["animate", str(scene), "-o", str(out)]) == 0
    times = frame_times(loads_scene(SCENE))
    pngs = sorted(out.glob("frame_*.png"))
    assert [p.name for p in pngs] == [f"frame_{i:04d}.png" for i in range(len(times))]
    for i, t in enumerate(times):
        single = tmp_path / f"single_{i}.png"
        assert main(["render", str(scene), "-o", str(single), "--time", repr(t)]) == 0
        got = np.asarray(Image.open(pngs[i]))
        want = np.asarray(Image.open(single))
        assert got.shape == (36, 64, 3) and want.max() > 0
        assert np.array_equal(got, want), f"frame {i} at t = {t!r} differs"
    assert "5 frames 64x36" in capsys.readouterr().out


def test_linear_frames_are_npy(tmp_path):
    scene = loads_scene(SCENE)
    result = animate(scene, tmp_path / "lin", linear=True, end=1.2)
    files = sorted((tmp_path / "lin").glob("*.npy"))
    assert result.kind == "npy" and len(files) == 2 == len(result.frames)
    image = np.load(files[1])
    assert image.shape == (36, 64, 3) and image.dtype == np.float32 and image.max() > 0


def _decode(path: Path):
    import av

    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        codec, pix_fmt = stream.codec_context.name, stream.codec_context.pix_fmt
        frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    return codec, pix_fmt, frames


def test_mp4_has_every_frame_at_the_right_size(tmp_path, gl):
    pytest.importorskip("av")
    scene = loads_scene(SCENE)
    result = animate(scene, tmp_path / "a.mp4", fps=20, renderer=gl, exposure=0.0)  # 10 frames
    codec, pix_fmt, frames = _decode(result.path)
    assert (codec, pix_fmt) == ("h264", "yuv420p")
    data = result.path.read_bytes()
    assert 0 < data.find(b"moov") < data.find(b"mdat")  # +faststart: the index first
    assert len(frames) == len(result.frames) == 10
    assert all(f.shape == (36, 64, 3) for f in frames)
    # The picture, not only its size: the last frame against its own tone-mapped pixels,
    # within H.264's loss at CRF 20 (mean error a few levels of 255).
    last = gl.render(scene, time=result.times[9]).image
    want = display_pixels(last, 0.0).astype(float)
    assert np.abs(frames[-1] - want).mean() < 6.0 and want.mean() > 5.0
    html = show_animation(result)._repr_html_()
    assert html.startswith("<video") and base64.b64encode(result.path.read_bytes()).decode() in html
    assert result._repr_html_() == html


def test_mp4_of_odd_size_is_padded_to_even(tmp_path, gl):
    pytest.importorskip("av")
    result = animate(loads_scene(SCENE), tmp_path / "odd.mp4", size=(63, 35), renderer=gl)
    _, _, frames = _decode(result.path)
    assert len(frames) == 5 and frames[0].shape == (36, 64, 3)


def test_gif_has_every_frame(tmp_path, gl):
    from PIL import Image

    result = animate(loads_scene(SCENE), tmp_path / "a.gif", renderer=gl)
    with Image.open(result.path) as gif:
        assert gif.n_frames == 5 and gif.size == (64, 36)
        assert gif.info["duration"] == 100  # 10 fps
        gif.seek(4)
        assert np.asarray(gif.convert("RGB")).max() > 0
    assert show_animation(result.path)._repr_html_().startswith('<img src="data:image/gif')


def test_video_auto_exposure_adapts_smoothly(tmp_path):
    """'auto' in a GIF or MP4: terrell.image.AutoExposure over the frames (a still's own
    exposure per frame would flicker), fixed EV as given."""
    from terrell.image import AutoExposure

    rng = np.random.default_rng(1)
    frames = [rng.uniform(0.0, 1.0, (8, 8, 3)) * b for b in (1.0, 30.0, 30.0, 0.1)]
    writer = GifWriter(tmp_path / "a.gif", 10.0, "auto")
    for f in frames:
        writer.write(f)
    writer.close()
    reference = AutoExposure()
    assert writer.exposure.used == [reference.update(f) for f in frames]
    steps = np.diff(writer.exposure.used)
    assert np.all(np.abs(steps) <= reference.max_step + 1e-12) and np.any(steps != 0)
    fixed = GifWriter(tmp_path / "b.gif", 10.0, 1.5)
    for f in frames:
        fixed.write(f)
    assert fixed.exposure.used == [1.5] * 4


def test_bad_outputs_are_one_line(tmp_path, capsys):
    scene = _scene_file(tmp_path)
    for out, reason in [("x.avi", "unsupported animation output"), ("no/dir/x.mp4", "exist")]:
        assert main(["animate", str(scene), "-o", str(tmp_path / out)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and reason in err
    code = main(["animate", str(scene), "-o", str(tmp_path / "x.mp4"), "--linear"])
    assert code == 2 and ".npy" in capsys.readouterr().err
    (tmp_path / "a_file").write_text("")
    for out in ("a_file/x.mp4", "a_file/x.gif", "a_file/frames"):  # inside a file: unwritable
        assert main(["animate", str(scene), "-o", str(tmp_path / out)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "cannot" in err and "a_file" in err


class _ListWriter:
    def __init__(self):
        self.images = []

    def write(self, image):
        self.images.append(image)


def test_in_order_writes_frames_in_index_order():
    writer = _ListWriter()
    order = InOrder(writer)
    assert order.put(2, "c") == [] and order.put(1, "b") == [] and order.pending == 2
    assert order.put(0, "a") == [0, 1, 2] and writer.images == ["a", "b", "c"]
    assert order.put(3, "d") == [3]
    with pytest.raises(ValueError):
        order.put(1, "b")


class _FailingWriter(_ListWriter):
    path = Path("failing")

    def write(self, image):
        if len(self.images) == 2:
            raise OSError("disk full")
        super().write(image)

    def close(self):
        self.closed = True


def test_background_writer_keeps_the_order_and_raises_the_threads_error():
    inner = _FailingWriter()
    writer = BackgroundWriter(inner, depth=1)
    for i in range(5):
        try:
            writer.write(i)
        except OSError:
            break
    with pytest.raises(OSError, match="disk full"):  # again at close, however far it got
        writer.close()
    assert inner.images == [0, 1] and inner.closed


_INTERRUPTED = """
import sys
from terrell.animation import animate

def on_frame(stats, total):
    print(stats.index, flush=True)

result = animate(sys.argv[1], sys.argv[2], start=0.0, duration=1000, fps=1, on_frame=on_frame)
print("interrupted" if result.interrupted else "finished", len(result.frames), flush=True)
"""


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_ctrl_c_leaves_a_valid_shorter_file(tmp_path, suffix):
    if suffix == ".mp4":
        pytest.importorskip("av")
    scene = _scene_file(tmp_path)
    out = tmp_path / f"stopped{suffix}"
    proc = subprocess.Popen(
        [sys.executable, "-c", _INTERRUPTED, str(scene), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        for line in proc.stdout:
            if line.strip() == "2":  # three frames written
                proc.send_signal(signal.SIGINT)
                break
        rest, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    status, count = rest.strip().splitlines()[-1].split()
    assert status == "interrupted" and 3 <= int(count) < 1000
    if suffix == ".mp4":
        _, _, frames = _decode(out)
        assert len(frames) == int(count)
    else:
        from PIL import Image

        with Image.open(out) as gif:
            assert gif.n_frames == int(count)


def test_animation_repr_is_short(tmp_path):
    result = Animation(path=tmp_path / "a.mp4", kind="mp4", times=FrameTimes(0.0, 30.0, 1.0, 3))
    assert repr(result) == f"Animation({str(tmp_path / 'a.mp4')!r}, 0 frames, 0x0, 30 fps)"


# -- framing ----------------------------------------------------------------------------------


def test_when_seen_matches_the_light_delay_of_a_passing_sphere():
    """A small sphere moving at 0.8c along x at distance 10 before a camera at rest looking
    along -z. Light emitted at x_e = βt_e reaches the camera at t̂ = t_e + √(x_e² + 100); the
    sphere is in view while |x_e| <= 10 tan(half the horizontal field of view)."""
    beta, d = 0.8, 10.0
    scene = loads_scene(
        f"""
        [image]
        width = 200
        height = 100
        [camera]
        fov_y = 40.0
        [[objects]]
        shape = "sphere"
        size = 0.01
        position = [0.0, 0.0, {-d}]
        velocity = [{beta}, 0.0, 0.0]
        """
    )
    half_x = math.atan(math.tan(math.radians(20.0)) * 2.0)
    x_edge = d * math.tan(half_x)
    first = -x_edge / beta + math.hypot(x_edge, d)
    last = x_edge / beta + math.hypot(x_edge, d)
    (seen,) = when_seen(scene, 0, start=-60.0, end=60.0, step=0.5, min_size=0.0)
    assert seen[0] == pytest.approx(first, abs=0.05)
    assert seen[1] == pytest.approx(last, abs=0.05)


def test_apparent_size_matches_the_rendered_object(gl):
    """The CPU framing against the GPU's object-ID pass: fig. 7's cube, the larger side of
    the bounding box of its pixels as a fraction of the image, within 3 pixels of 160."""
    from terrell.demo import examples_dir
    from terrell.scene import apparent_size, load_scene

    scene = load_scene(examples_dir() / "fig07_huge_cube.toml")
    for t in (-20.0, 0.0, 20.0, 60.0):
        ids = gl.render(scene, time=t, size=(160, 120), ids=True).object_ids
        ys, xs = np.nonzero(ids >= 0)
        rendered = max(np.ptp(xs) / 160, np.ptp(ys) / 120)
        assert apparent_size(scene, "cube", t) == pytest.approx(rendered, abs=3 / 120), t


def test_demo_videos_cover_the_four_scenes(tmp_path, gl):
    pytest.importorskip("av")
    import argparse

    from terrell.cli import _demo_videos
    from terrell.demo import DEMO_VIDEOS

    args = argparse.Namespace(
        output=tmp_path, video_fps=2.0, video_seconds=1.5, video_size=(32, 18)
    )
    done = _demo_videos(args, gl)
    assert [v.output for v, _ in done] == [v.output for v in DEMO_VIDEOS]
    for video, result in done:
        _, _, frames = _decode(tmp_path / video.output)
        assert len(frames) == len(result.frames) == 3 and frames[0].shape == (18, 32, 3)
        settings = result.times  # the scene's whole [animation] range in 1.5 s
        assert settings.speed * 1.5 == pytest.approx(settings.end - settings.start)


def test_every_example_has_an_animation_in_which_an_object_is_seen():
    """Each example's [animation] block: at least one object takes >= 5 % of the image at the
    middle frame (the blocks were chosen with when_seen)."""
    from terrell.demo import examples_dir
    from terrell.scene import in_view, load_scene

    for path in sorted(examples_dir().glob("*.toml")):
        scene = load_scene(path)
        times = frame_times(scene)
        assert scene.animation.end is not None and 30 <= len(times) <= 200, path.name
        middle = times[len(times) // 2]
        assert any(in_view(scene, o, middle, 0.05) for o in scene.objects), path.name
