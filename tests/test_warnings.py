"""Warnings instead of silently black pictures: no light, no object in view."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import terrell
from terrell.cli import main
from terrell.errors import SceneWarning
from terrell.scene import loads_scene

IMAGE = "[image]\nwidth = 32\nheight = 24\nsamples = 1\n"
CAMERA = "[camera]\nforward = [0, 0, -1]\n"
LIGHT = "[[lights]]\ndirection = [0, -1, -1]\n"
SPHERE = "[[objects]]\nshape = 'sphere'\nposition = [0, 0, -5]\n"
BEHIND = "[[objects]]\nshape = 'sphere'\nposition = [0, 0, 5]\n"
GLOWING = SPHERE + "[objects.material]\nemission = 1.0\n"


def _scene_warnings(gl, text: str, **options) -> tuple[np.ndarray, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        image = gl.render(loads_scene(text), **options).image
    return image, [str(w.message) for w in caught if issubclass(w.category, SceneWarning)]


def test_no_lights_and_no_emission_warns(gl):
    image, lines = _scene_warnings(gl, IMAGE + CAMERA + SPHERE)
    assert image.max() == 0.0  # it is black: the warning says why
    assert len(lines) == 1
    assert "no [[lights]]" in lines[0] and "emission" in lines[0]


@pytest.mark.parametrize("text", [IMAGE + CAMERA + LIGHT + SPHERE, IMAGE + CAMERA + GLOWING])
def test_a_lit_or_glowing_scene_in_view_does_not_warn(gl, text):
    image, lines = _scene_warnings(gl, text)
    assert image.max() > 0.0 and lines == []


def test_no_object_in_view_warns(gl):
    image, lines = _scene_warnings(gl, IMAGE + CAMERA + LIGHT + BEHIND)
    assert image.max() == 0.0
    assert len(lines) == 1 and "no object is in view at t = 0" in lines[0]


def test_hidden_moving_object_is_counted_out_of_view(gl):
    # A sphere flying away behind the camera at 0.9c: no sample, the warning names the time.
    text = IMAGE + CAMERA + LIGHT + BEHIND + "velocity = [0, 0, 0.9]\n"
    _, lines = _scene_warnings(gl, text, time=3.0)
    assert len(lines) == 1 and "no object is in view at t = 3" in lines[0]


def test_render_warns_at_the_callers_line(gl):
    scene = loads_scene(IMAGE + CAMERA + SPHERE)
    with pytest.warns(SceneWarning, match="every object renders black") as record:
        gl.render(scene)
    assert record[0].filename == __file__
    with pytest.warns(SceneWarning, match="every object renders black"):
        terrell.render(scene)


def test_cli_prints_one_warning_line(tmp_path, capsys):
    path = tmp_path / "dark.toml"
    path.write_text(IMAGE + CAMERA + BEHIND)
    assert main(["render", str(path), "-o", str(tmp_path / "out.png")]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert err == [
        f"terrell: warning: {path}: lights: the scene has no [[lights]] and no object emits "
        "(material.emission = 0): every object renders black",
        f"terrell: warning: {path}: camera: no object is in view at t = 0 (check "
        "camera.forward, the objects' positions and the frame's time)",
    ]
