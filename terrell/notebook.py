"""Notebooks: an interactive view of a scene, rendered in the kernel's EGL context.

:class:`SceneWidget` is a `jupyter-rfb <https://jupyter-rfb.readthedocs.io>`_ remote frame
buffer (the ``notebook`` extra: ``pip install 'terrell[notebook]'``): the kernel renders each
frame with a :class:`~terrell.rasterizer.Renderer` and sends it to the browser; key presses in
the widget come back as events. Videos show inline without it: the result of
:func:`terrell.animate` displays as an HTML5 ``<video>`` (see :func:`terrell.show_animation`).

Keys (click the widget first):

========================  ===============================================================
``space``                 play / pause (world time runs at ``speed`` per second)
``]`` / ``[``             step world time forward / back by ``step``
``.`` / ``,``             speed × 2 / ÷ 2
``ArrowLeft/Right``       turn the view left / right (yaw about the camera's up), 5°
``ArrowUp/Down``          turn the view up / down (pitch), 5°
``e`` / ``E``             exposure −½ / +½ EV (from the one shown)
``a``                     auto exposure (adapting smoothly from frame to frame)
``r``                     back to the scene's time, view and exposure
========================  ===============================================================

The camera's worldline is the scene's (its position and velocity at t̂); turning changes only
where it looks, in its own frame.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from typing import TYPE_CHECKING

import numpy as np

from .animation import display_pixels
from .errors import TerrellError
from .image import AUTO, AutoExposure
from .physics.worldlines import Orientation

if TYPE_CHECKING:
    from .rasterizer import Renderer
    from .scene import Scene

try:
    from jupyter_rfb import RemoteFrameBuffer
except ImportError:  # the notebook extra is not installed
    RemoteFrameBuffer = None

__all__ = ["SceneWidget", "turned_view"]

#: Degrees the view turns per arrow key.
TURN_STEP_DEG = 5.0
#: Largest side of a frame rendered for the widget, pixels (llvmpipe's speed).
MAX_WIDGET_SIZE = 1280


def _rotate(v: np.ndarray, axis: np.ndarray, degrees: float) -> np.ndarray:
    """Rodrigues' rotation of ``v`` (3,) about the unit ``axis`` (3,) by ``degrees``."""
    a = math.radians(degrees)
    return v * math.cos(a) + np.cross(axis, v) * math.sin(a) + axis * (axis @ v) * (1 - math.cos(a))


def turned_view(
    forward: np.ndarray, up: np.ndarray, yaw: float, pitch: float
) -> tuple[np.ndarray, np.ndarray]:
    """The view direction and up vector turned by ``yaw`` degrees about ``up`` (positive:
    to the left) and then ``pitch`` degrees about the right-hand axis (positive: up).

    Parameters
    ----------
    forward, up : (3,) float
        Unit, orthogonal (camera frame).

    Returns
    -------
    forward, up : (3,) float
        Unit, orthogonal.
    """
    f = np.asarray(forward, dtype=np.float64)
    u = np.asarray(up, dtype=np.float64)
    f = _rotate(f, u, yaw)
    right = np.cross(f, u)
    right /= np.linalg.norm(right)
    f = _rotate(f, right, pitch)
    u = _rotate(u, right, pitch)
    return f / np.linalg.norm(f), u / np.linalg.norm(u)


_Base = RemoteFrameBuffer if RemoteFrameBuffer is not None else object


class SceneWidget(_Base):  # type: ignore[misc, valid-type]
    """A scene in a notebook: play, scrub world time and turn the view with keys.

    Parameters
    ----------
    scene : Scene
    time : float, optional
        World time t̂ to show first (default ``scene.camera.time``).
    speed : float, optional
        World time per second while playing (default ``scene.animation.speed``).
    step : float, optional
        World time per ``[``/``]`` key (default speed / fps of ``scene.animation``).
    size : (int, int), optional
        (width, height) of the rendered frames; default the widget's size in the page (the
        scene's image size until the page reports it).
    exposure : float or "auto", optional
        EV stops, or ``"auto"`` (:class:`terrell.image.AutoExposure`); default the scene's
        ``image.exposure``.
    renderer : Renderer, optional
        Default: a new one (an EGL context in the kernel).
    **kwargs
        Passed to ``jupyter_rfb.RemoteFrameBuffer`` (``css_width``, ``css_height``, ...).

    Attributes
    ----------
    time, speed, step, yaw, pitch : float
    exposure : float or "auto"
    shown_exposure : float or None
        EV stops of the last frame.
    playing : bool
    """

    def __init__(
        self,
        scene: Scene,
        time: float | None = None,
        speed: float | None = None,
        step: float | None = None,
        size: tuple[int, int] | None = None,
        exposure: float | str | None = None,
        renderer: Renderer | None = None,
        **kwargs,
    ):
        if RemoteFrameBuffer is None:
            raise TerrellError(
                "the notebook widget needs jupyter-rfb: pip install 'terrell[notebook]'"
            )
        kwargs.setdefault("css_width", f"{scene.image.width}px")
        kwargs.setdefault("css_height", f"{scene.image.height}px")
        super().__init__(**kwargs)
        if renderer is None:
            from .rasterizer import Renderer

            renderer = Renderer()
        self.scene = scene
        self.renderer = renderer
        self._fixed_size = size
        self._page_size: tuple[int, int] | None = None
        settings = scene.animation
        self._start_time = float(scene.camera.time if time is None else time)
        self.time = self._start_time
        self.speed = float(settings.speed if speed is None else speed)
        self.step = float(settings.speed / settings.fps if step is None else step)
        self._scene_exposure = scene.image.exposure if exposure is None else exposure
        self.exposure: float | str = self._scene_exposure
        self._auto = AutoExposure()
        self.shown_exposure: float | None = None
        self.yaw = 0.0
        self.pitch = 0.0
        self.playing = False
        self._clock: float | None = None

    # -- state -----------------------------------------------------------------------------

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the next frame."""
        if self._fixed_size is not None:
            return self._fixed_size
        if self._page_size is not None:
            return self._page_size
        return (self.scene.image.width, self.scene.image.height)

    def view_scene(self) -> Scene:
        """The scene as the widget shows it: the camera turned by ``yaw`` and ``pitch``."""
        cam = self.scene.camera
        if self.yaw == 0.0 and self.pitch == 0.0:
            return self.scene
        forward, up = turned_view(
            cam.forward_at(self.time), cam.up_at(self.time), self.yaw, self.pitch
        )
        camera = dataclasses.replace(cam, orientation=Orientation(forward, up))
        return self.scene.replace(camera=camera)

    def status(self) -> str:
        """One line: world time, speed, playing, view turn, exposure."""
        state = "playing" if self.playing else "paused"
        ev = "?" if self.shown_exposure is None else f"{self.shown_exposure:+.2f}"
        auto = " (auto)" if self.exposure == AUTO else ""
        return (
            f"t̂ = {self.time:.3f}, speed {self.speed:g}/s ({state}), yaw {self.yaw:g}°, "
            f"pitch {self.pitch:g}°, exposure {ev} EV{auto}"
        )

    # -- jupyter-rfb -----------------------------------------------------------------------

    def handle_event(self, event: dict) -> None:
        """Resize and key events (see the module's key table)."""
        kind = event.get("type", event.get("event_type"))
        if kind == "resize":
            ratio = float(event.get("ratio", event.get("pixel_ratio", 1.0)) or 1.0)
            w = int(round(float(event["width"]) * ratio))
            h = int(round(float(event["height"]) * ratio))
            scale = min(1.0, MAX_WIDGET_SIZE / max(w, h, 1))
            self._page_size = (max(1, int(w * scale)), max(1, int(h * scale)))
        elif kind == "key_down":
            self.press(str(event.get("key", "")))

    def press(self, key: str) -> None:
        """Act on one key (the names jupyter-rfb gives: ``" "``, ``"ArrowLeft"``, ``"]"``)."""
        if key in (" ", "Space"):
            self.playing = not self.playing
            self._clock = None
        elif key == "]":
            self.time += self.step
        elif key == "[":
            self.time -= self.step
        elif key == ".":
            self.speed *= 2.0
        elif key == ",":
            self.speed /= 2.0
        elif key == "ArrowLeft":
            self.yaw += TURN_STEP_DEG
        elif key == "ArrowRight":
            self.yaw -= TURN_STEP_DEG
        elif key == "ArrowUp":
            self.pitch = min(89.0, self.pitch + TURN_STEP_DEG)
        elif key == "ArrowDown":
            self.pitch = max(-89.0, self.pitch - TURN_STEP_DEG)
        elif key in ("e", "E"):
            base = self.shown_exposure if self.exposure == AUTO else float(self.exposure)
            self.exposure = (base or 0.0) + (0.5 if key == "E" else -0.5)
        elif key == "a":
            self.exposure = AUTO
            self._auto.reset()
        elif key == "r":
            self.time, self.yaw, self.pitch = self._start_time, 0.0, 0.0
            self.exposure = self._scene_exposure
            self._auto.reset()
        else:
            return
        self.request_draw()

    def get_frame(self) -> np.ndarray:
        """Render the frame at ``time`` (advanced by the wall clock while playing).

        Returns
        -------
        (height, width, 3) uint8
            Tone-mapped sRGB, as ``terrell render`` writes it.
        """
        if self.playing:
            now = _time.monotonic()
            if self._clock is not None:
                self.time += self.speed * (now - self._clock)
            self._clock = now
        result = self.renderer.render(self.view_scene(), time=self.time, size=self.size)
        if self.playing:
            self.request_draw()  # the next frame as soon as this one is shown
        if self.exposure == AUTO:
            ev = self._auto.update(result.image, self.scene.image.background)
        else:
            ev = float(self.exposure)
        self.shown_exposure = ev
        return display_pixels(result.image, ev)
