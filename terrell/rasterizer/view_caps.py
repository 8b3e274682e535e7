"""The caps of view culling and of the camera's image plane, kept by what they depend on.

:func:`~terrell.physics.projection.outside_view_caps` and
:func:`~terrell.physics.projection.behind_camera_cap` depend on the camera's velocity, view
direction, field of view and image size (and, for an object in uniform motion, on its
velocity), not on where the camera is or when: a camera that keeps its velocity and view from
frame to frame, as most do, has the same caps every frame. They cost about 0.3 ms of NumPy
each, so they are computed once per such key.
"""

from __future__ import annotations

import numpy as np

from ..physics.projection import FrameCamera, behind_camera_cap, outside_view_caps
from ..tolerances import VIEW_CULL_MARGIN_PX

__all__ = ["ViewCaps"]

#: Keys kept before the cache starts again (a camera that turns makes a key a frame).
_KEPT = 64


def _key(cam: FrameCamera, frame_velocity) -> tuple:
    def vec(v) -> bytes:
        return np.asarray(v, dtype=np.float64).tobytes()

    moving = None if frame_velocity is None else vec(frame_velocity)
    view = (vec(cam.velocity), vec(cam.forward), vec(cam.up))
    return (*view, float(cam.fov_y), int(cam.width), int(cam.height), moving)


class ViewCaps:
    """Value-keyed :func:`outside_view_caps` (margin ``VIEW_CULL_MARGIN_PX``) and
    :func:`behind_camera_cap`."""

    def __init__(self):
        self._outside: dict[tuple, np.ndarray] = {}
        self._behind: dict[tuple, tuple[float, float, float, float]] = {}

    def outside(self, cam: FrameCamera, frame_velocity: np.ndarray | None = None) -> np.ndarray:
        """``(4, 4)``: the caps (k, c) of the directions seen beyond each image edge, in the
        world frame or the frame moving with ``frame_velocity``."""
        key = _key(cam, frame_velocity)
        caps = self._outside.get(key)
        if caps is None:
            if len(self._outside) >= _KEPT:
                self._outside.clear()
            caps = outside_view_caps(cam, VIEW_CULL_MARGIN_PX, frame_velocity)
            caps.setflags(write=False)
            self._outside[key] = caps
        return caps

    def behind(self, cam: FrameCamera) -> tuple[float, float, float, float]:
        """(k, c): the world directions seen behind the camera's image plane."""
        key = _key(cam, None)
        cap = self._behind.get(key)
        if cap is None:
            if len(self._behind) >= _KEPT:
                self._behind.clear()
            axis, c = behind_camera_cap(cam)
            cap = self._behind[key] = (*(float(x) for x in axis), float(c))
        return cap
