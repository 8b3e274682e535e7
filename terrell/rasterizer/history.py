"""Replaying the retarded-time history, so that a renderer can start an animation midway.

The paper's initial guesses (2) and (3) start each vertex's retarded-time iteration from the
delays of the last one or two frames (:mod:`terrell.rasterizer.moving` keeps them). The
iteration stops within the tolerance of eq 15, so the delay it returns depends, in its last
bits, on where it started, and so on every earlier frame of the animation: a renderer that
renders only the two frames before frame k gets a slightly different history (at 96x64,
frame 4 of ``moving_camera_and_objects.toml``: 3 of 18,432 values differ, by 2.7e-7).

:func:`replay_history` runs compute shader (1) alone (eq 14, 15), as the main pass of
:meth:`Renderer.render` runs it, for the objects whose delays depend on the history; after
replaying frames 0 … k−1, frame k renders bit for bit as in one renderer that rendered them
all. A replayed frame costs about 5 % of a rendered one (the motion table and the compute
pass; no tessellation, no draws, no read-back).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..scene.framing import frame_camera
from .motion_table import classify_motion
from .moving import MovingObjects

if TYPE_CHECKING:
    from ..scene import Scene
    from .renderer import Renderer

__all__ = ["history_objects", "uses_history", "replay_history"]


def history_objects(scene: Scene) -> list:
    """The objects of ``scene`` whose retarded-time solution depends on earlier frames: moving,
    solved by iteration (not the closed form) from the previous frame's delays (guess 2 or 3,
    not ``"current"``)."""
    settings = getattr(scene, "retarded_time", None)
    if getattr(settings, "initial_guess", "extrapolate") == "current":
        return []
    return [
        obj
        for obj in scene.objects
        if classify_motion(obj)[0] != "static"
        and MovingObjects.solver_for(obj, settings) != "closed-form"
    ]


def uses_history(scene: Scene) -> bool:
    """Whether a frame of ``scene`` depends on the frames rendered before it."""
    return bool(history_objects(scene))


def replay_history(
    renderer: Renderer, scene: Scene, time: float, size: tuple[int, int] | None = None
) -> None:
    """Advance ``renderer``'s retarded-time history by the frame at world time ``time``,
    without rendering it: what ``renderer.render(scene, time=time, size=size)`` leaves in the
    history, bit for bit.

    Parameters
    ----------
    renderer : Renderer
    scene : Scene
    time : float
        World time t̂ of the frame.
    size : (int, int), optional
        (width, height) of the frame (as given to :meth:`Renderer.render`).
    """
    objects = history_objects(scene)
    if not objects:
        return
    cam = frame_camera(scene, time, size)
    r = renderer
    with r.ctx:
        cam_uniforms = r._camera_uniforms(cam, r._max_factor(scene))
        keep = {id(obj) for obj in objects}
        plans = [
            p for p in r._plan_frame(scene, cam, cam_uniforms, advance=True) if id(p.obj) in keep
        ]
        r._run_compute(plans, cam, cam_uniforms, scene.image.tessellation, project_only=True)
