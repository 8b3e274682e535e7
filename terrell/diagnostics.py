"""Warnings instead of silently black pictures (:class:`terrell.errors.SceneWarning`).

:meth:`terrell.rasterizer.Renderer.render` (and so :func:`terrell.render`) calls
:func:`warn_frame` after each frame; ``terrell render`` prints each warning as one line.
"""

from __future__ import annotations

import warnings
from typing import Any

from .errors import SceneWarning

__all__ = ["frame_warnings", "scene_warnings", "warn_frame"]


def _where(scene: Any) -> str:
    path = getattr(scene, "path", None)
    return f"{path}: " if path is not None else ""


def scene_warnings(scene: Any) -> list[str]:
    """One line per problem of the scene itself: no lights and no emitting object (every
    object renders black; a sky, if any, does not light objects)."""
    lights = list(getattr(scene, "lights", []) or [])
    emitting = [
        obj
        for obj in getattr(scene, "objects", [])
        if float(getattr(getattr(obj, "material", None), "emission", 0.0) or 0.0) > 0.0
    ]
    if not lights and not emitting:
        return [
            f"{_where(scene)}lights: the scene has no [[lights]] and no object emits "
            "(material.emission = 0): every object renders black"
        ]
    return []


def frame_warnings(scene: Any, result: Any) -> list[str]:
    """:func:`scene_warnings` and the problems of one rendered frame: no object in view
    (no object left a sample in the image, by the renderer's occlusion queries,
    ``ObjectStats.visible``) and no sky either."""
    lines = scene_warnings(scene)
    stats = list(getattr(result, "objects", []) or [])
    sky = getattr(scene, "sky", None)
    if sky is not None and sky.visible:
        return lines  # the sky shows: not a black picture
    if stats and not any(getattr(s, "visible", True) for s in stats):
        cam = result.camera
        lines.append(
            f"{_where(scene)}camera: no object is in view at t = {cam.time:g} "
            "(check camera.forward, the objects' positions and the frame's time)"
        )
    return lines


def warn_frame(scene: Any, result: Any, stacklevel: int = 4) -> None:
    """``warnings.warn`` each of :func:`frame_warnings` as a :class:`SceneWarning`."""
    for line in frame_warnings(scene, result):
        warnings.warn(line, SceneWarning, stacklevel=stacklevel)
