"""The command line: every kind of bad input is one line on stderr and exit status 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from terrell.cli import main
from terrell.demo import DEMO_FRAMES, examples_dir

GOOD = """
[image]
width = 32
height = 24
samples = 1

[camera]
velocity = [0.5, 0.0, 0.0]

[[lights]]
direction = [0.0, -1.0, -1.0]

[[objects]]
shape = "sphere"
position = [0.0, 0.0, -5.0]
"""


def _write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _render(tmp_path, scene: Path, capsys, out="out.png"):
    code = main(["render", str(scene), "-o", str(tmp_path / out)])
    captured = capsys.readouterr()
    return code, captured.err


BAD = {
    "missing camera": (GOOD.replace("[camera]\nvelocity = [0.5, 0.0, 0.0]\n", ""), "camera"),
    "unknown field": (GOOD.replace("samples = 1", "samples = 1\ncolour = 3"), "image.colour"),
    "wrong type": (GOOD.replace("width = 32", 'width = "wide"'), "image.width"),
    "speed of light": (GOOD.replace("[0.5, 0.0, 0.0]", "[1.0, 0.0, 0.0]"), "camera.velocity"),
    "zero forward": (GOOD.replace("[camera]", "[camera]\nforward = [0, 0, 0]"), "camera.forward"),
    "zero up": (GOOD.replace("[camera]", "[camera]\nup = [0, 0, 0]"), "camera.up"),
    "nan": (GOOD.replace("[0.0, -1.0, -1.0]", "[nan, -1.0, -1.0]"), "lights[0].direction"),
    "unknown shape": (GOOD.replace('"sphere"', '"cone"'), "objects[0].shape"),
    "width 0": (GOOD.replace("width = 32", "width = 0"), "image.width"),
    "missing mesh": (GOOD.replace('shape = "sphere"', 'mesh = "nope.obj"'), "objects[0].mesh"),
    "toml syntax": (GOOD.replace("width = 32", "width = = 32"), "line"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene_is_one_line_and_exit_2(tmp_path, capsys, case):
    text, field = BAD[case]
    scene = _write(tmp_path, text)
    code, err = _render(tmp_path, scene, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"terrell: error: {scene}: ")
    assert field in lines[0]
    assert "Traceback" not in err
    assert not (tmp_path / "out.png").exists()


def test_unreadable_and_empty_meshes(tmp_path, capsys):
    (tmp_path / "empty.obj").write_text("")
    (tmp_path / "junk.ply").write_bytes(b"\x00\x01 not a mesh")
    for name in ("empty.obj", "junk.ply"):
        scene = _write(tmp_path, GOOD.replace('shape = "sphere"', f'mesh = "{name}"'))
        code, err = _render(tmp_path, scene, capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1
        assert "objects[0].mesh" in err and name in err


def test_missing_scene_file_and_bad_output(tmp_path, capsys):
    code, err = _render(tmp_path, tmp_path / "nope.toml", capsys)
    assert code == 2 and "nope.toml" in err and len(err.strip().splitlines()) == 1
    scene = _write(tmp_path, GOOD)
    code, err = _render(tmp_path, scene, capsys, out="out.tiff")
    assert code == 2 and "unsupported image format" in err
    code = main(["render", str(scene), "-o", str(tmp_path / "no" / "dir" / "out.png")])
    assert code == 2 and "does not exist" in capsys.readouterr().err


def test_render_png_and_npy(tmp_path, capsys):
    scene = _write(tmp_path, GOOD)
    assert main(["render", str(scene), "-o", str(tmp_path / "a.png")]) == 0
    assert main(["render", str(scene), "-o", str(tmp_path / "a.npy"), "--size", "40x30"]) == 0
    out = capsys.readouterr().out
    assert "a.png" in out and "a.npy" in out
    image = np.load(tmp_path / "a.npy")
    assert image.shape == (30, 40, 3) and image.dtype == np.float32
    assert np.all(np.isfinite(image)) and image.max() > 0
    from PIL import Image

    with Image.open(tmp_path / "a.png") as png:
        assert png.size == (32, 24) and png.mode == "RGB"


def test_render_with_deferred_shading_gives_the_same_picture(tmp_path, capsys):
    # A moving camera: its objects at rest are deferred. Large enough that no triangle is
    # shaded at its corners in the draws (the deferred pass shades every pixel exactly).
    scene = _write(tmp_path, GOOD)
    size = ["--size", "160x120"]
    in_draws = ["--deferred-shading", "off", *size]
    assert main(["render", str(scene), "-o", str(tmp_path / "a.npy"), *in_draws]) == 0
    deferred = ["--deferred-shading", "on", *size]
    assert main(["render", str(scene), "-o", str(tmp_path / "b.npy"), *deferred]) == 0
    a, b = np.load(tmp_path / "a.npy"), np.load(tmp_path / "b.npy")
    assert a.max() > 0 and not np.array_equal(a, b)  # shaded by another pass ...
    np.testing.assert_allclose(b, a, atol=3e-4 * a.max())  # ... to the same picture


def test_info_prints_the_gl_renderer(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "GL_RENDERER" in out and "GL_MAX_TESS_GEN_LEVEL" in out


def test_demo_writes_every_figure(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path), "--size", "48x36"]) == 0
    out = capsys.readouterr().out
    for frame in DEMO_FRAMES:
        assert (tmp_path / frame.output).is_file()
        assert frame.output in out
    assert len({f.scene for f in DEMO_FRAMES}) <= len(list(examples_dir().glob("*.toml")))


def test_module_entry_point_has_no_traceback(tmp_path):
    scene = _write(tmp_path, GOOD.replace("[0.5, 0.0, 0.0]", "[0.0, 2.0, 0.0]"))
    proc = subprocess.run(
        [sys.executable, "-m", "terrell", "render", str(scene), "-o", str(tmp_path / "x.png")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "camera.velocity" in proc.stderr


def test_experiment_retarded_time_writes_csv_and_plot(tmp_path, capsys):
    code = main(
        ["experiment", "retarded-time", "-o", str(tmp_path), "--fps", "2", "--duration", "4"]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "extrapolate" in out and "newton" in out
    assert (tmp_path / "retarded-time.csv").stat().st_size > 0
    from PIL import Image

    with Image.open(tmp_path / "retarded-time.png") as plot:
        assert plot.size[0] > 200
    assert main(["experiment", "retarded-time", "-o", str(tmp_path), "--betas", "1.5"]) == 2


def test_render_reports_retarded_time_of_moving_objects(tmp_path, capsys):
    scene = _write(
        tmp_path,
        GOOD.replace(
            "position = [0.0, 0.0, -5.0]",
            "position = [-3.0, 0.0, -5.0]\n"
            '  [objects.motion]\n  type = "hyperbolic"\n'
            "  velocity = [0.5, 0.0, 0.0]\n  acceleration = [0.2, 0.0, 0.0]",
        ),
    )
    assert main(["render", str(scene), "-o", str(tmp_path / "m.png")]) == 0
    out = capsys.readouterr().out
    assert "retarded time by newton" in out and "iterations per vertex" in out


def test_too_many_lights_is_one_line_naming_the_field(tmp_path, capsys):
    lights = "".join("[[lights]]\ndirection = [0.0, -1.0, 0.0]\n" for _ in range(9))
    scene = _write(tmp_path, GOOD.replace("[[lights]]\ndirection = [0.0, -1.0, -1.0]\n", lights))
    code, err = _render(tmp_path, scene, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert f"{scene}: lights: at most 8" in err


def test_a_closed_pipe_on_stdout_is_not_an_error(tmp_path):
    """`terrell render ... | head -0`: no traceback, no error line."""
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[image]\nwidth = 16\nheight = 12\n[camera]\n[[lights]]\ndirection = [0, 0, -1]\n"
        '[[objects]]\nshape = "cube"\nposition = [0, 0, -4]\n'
    )
    cmd = (
        f"'{sys.executable}' -m terrell.cli render '{scene}' -o '{tmp_path / 'a.png'}' | head -c 0"
    )
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=120)
    assert out.stderr == "", out.stderr
    assert (tmp_path / "a.png").exists()
