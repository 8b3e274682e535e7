"""The camera of one frame: a scene's camera evaluated at the world time t̂."""

from __future__ import annotations

from ..physics.projection import FrameCamera
from .model import Scene

__all__ = ["frame_camera"]


def frame_camera(
    scene: Scene, time: float | None = None, size: tuple[int, int] | None = None
) -> FrameCamera:
    """Evaluate the scene's camera worldline and orientation at t̂.

    Parameters
    ----------
    scene : Scene
    time : float, optional
        World time t̂ of the frame; default ``scene.camera.time``.
    size : (int, int), optional
        (width, height) in pixels; default the scene's image size.
    """
    cam = scene.camera
    t = float(cam.time if time is None else time)
    width, height = size if size is not None else (scene.image.width, scene.image.height)
    return FrameCamera(
        position=cam.position_at(t),
        velocity=cam.velocity_at(t),
        forward=cam.forward_at(t),
        up=cam.up_at(t),
        fov_y=float(cam.fov_y),
        width=int(width),
        height=int(height),
        near=float(cam.near),
        time=t,
    )
