"""The top-level Python API: terrell.render, terrell.write_image, RenderResult in notebooks."""

from __future__ import annotations

import io
import subprocess
import sys

import numpy as np
from PIL import Image

import terrell
from terrell.scene import loads_scene

SCENE = """
[image]
width = 48
height = 32
exposure = 1.5
[camera]
position = [0, 0, 0]
forward = [0, 0, -1]
[[lights]]
direction = [0, 0, 1]
[[objects]]
shape = "cube"
position = [0, 0, -4]
"""


def test_render_three_times_before_and_after_a_renderer():
    """terrell.render is a function, not the subpackage, however often it is called."""
    code = (
        "import terrell\n"
        "from terrell.scene import loads_scene\n"
        f"scene = loads_scene({SCENE!r})\n"
        "images = [terrell.render(scene)]\n"
        "r = terrell.Renderer()\n"
        "images += [terrell.render(scene), terrell.render(scene, size=(24, 16))]\n"
        "r.release()\n"
        "print([im.shape for im in images], callable(terrell.render))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[(32, 48, 3), (32, 48, 3), (16, 24, 3)] True"


def test_write_image_to_a_file_object_uses_the_scene_exposure(gl, tmp_path):
    scene = loads_scene(SCENE)
    result = gl.render(scene)
    assert result.exposure == 1.5
    buffer = io.BytesIO()
    terrell.write_image(buffer, result, format="png")
    terrell.write_image(tmp_path / "a.png", result.image, exposure_ev=1.5)
    terrell.write_image(tmp_path / "b.png", result.image, exposure_ev=0.0)
    from_buffer = np.asarray(Image.open(io.BytesIO(buffer.getvalue())))
    same = np.asarray(Image.open(tmp_path / "a.png"))
    darker = np.asarray(Image.open(tmp_path / "b.png"))
    assert from_buffer.shape == (32, 48, 3)
    np.testing.assert_array_equal(from_buffer, same)
    assert darker.astype(int).sum() < same.astype(int).sum()


def test_render_result_repr_and_inline_png(gl):
    result = gl.render(loads_scene(SCENE))
    text = repr(result)
    assert text.startswith("RenderResult(48x32,") and "objects=1" in text
    assert len(text) < 200
    png = Image.open(io.BytesIO(result._repr_png_()))
    assert png.size == (48, 32) and png.format == "PNG"
