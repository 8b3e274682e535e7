"""The notebook widget, driven headless: its frames are the renderer's, its keys act."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.animation import display_pixels
from terrell.demo import examples_dir
from terrell.image import auto_exposure
from terrell.notebook import turned_view
from terrell.scene import load_scene

# fig. 3's triangle passed at 0.33c (its [animation]: speed 2, 30 fps: a key step of 1/15).
SCENE = examples_dir() / "fig03_triangle_beta033.toml"


def test_turned_view_is_orthonormal_and_turns_by_the_angles():
    f, u = turned_view(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 90.0, 0.0)
    np.testing.assert_allclose(f, [-1.0, 0.0, 0.0], atol=1e-12)  # yaw left
    f, u = turned_view(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 30.0, 20.0)
    assert (
        abs(f @ u) < 1e-12
        and np.isclose(np.linalg.norm(f), 1)
        and np.isclose(u[1], np.cos(np.radians(20)))
    )
    assert np.isclose(f[1], np.sin(np.radians(20.0)))


def test_widget_frames_follow_time_and_keys(gl):
    pytest.importorskip("jupyter_rfb")
    from terrell.notebook import SceneWidget

    scene = load_scene(SCENE)
    widget = SceneWidget(scene, renderer=gl, exposure=0.0)
    widget.handle_event({"type": "resize", "width": 24, "height": 16, "ratio": 2.0})
    assert widget.size == (48, 32)
    t0, ev0 = scene.camera.time, 0.0

    def rendered(s, t, ev=ev0):
        return display_pixels(gl.render(s, time=t, size=(48, 32)).image, ev)

    frame = widget.get_frame()
    assert frame.shape == (32, 48, 3) and frame.dtype == np.uint8 and frame.max() > 0
    assert np.array_equal(frame, rendered(scene, t0))
    widget.press("]")  # one frame step: speed / fps = 2 / 30
    t1 = t0 + 2.0 / 30.0
    assert widget.time == pytest.approx(t1)
    assert np.array_equal(widget.get_frame(), rendered(scene, widget.time))
    widget.handle_event({"type": "key_down", "key": "ArrowLeft", "modifiers": ()})
    widget.press("E")
    turned = widget.get_frame()
    assert widget.yaw == 5.0 and widget.exposure == ev0 + 0.5
    assert np.array_equal(turned, rendered(widget.view_scene(), widget.time, ev0 + 0.5))
    assert not np.array_equal(turned, rendered(scene, widget.time, ev0 + 0.5))
    widget.press(" ")
    assert widget.playing
    widget.get_frame()
    widget.get_frame()
    assert widget.time > t1  # the wall clock moved world time on
    widget.press(" ")  # pause
    widget.press("r")
    assert (widget.time, widget.yaw, widget.exposure) == (t0, 0.0, ev0)
    assert f"t̂ = {t0:.3f}" in widget.status()
    widget.press("a")  # auto exposure: the first frame takes the image's own key value
    first = gl.render(scene, time=t0, size=(48, 32)).image
    frame = widget.get_frame()
    assert widget.shown_exposure == auto_exposure(first, scene.image.background)
    assert np.array_equal(frame, display_pixels(first, widget.shown_exposure))
    widget.press("E")  # half a stop up from the exposure shown
    assert widget.exposure == pytest.approx(auto_exposure(first, scene.image.background) + 0.5)
