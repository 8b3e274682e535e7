"""Framing: the camera of one frame, and when an object is in view.

:func:`frame_camera` evaluates a scene's camera at the world time t̂. :func:`when_seen` finds the
camera times at which an object appears inside the view, taking light-travel delay and
aberration into account (at 0.99c a user cannot guess them), to choose the frames of an
animation.
"""

from __future__ import annotations

import numpy as np

from ..errors import SceneError
from ..physics.light import camera_frame_directions
from ..physics.motion import AtRest, vertex_positions, vertex_velocities
from ..physics.projection import FrameCamera
from ..physics.retarded import retarded_time_newton
from .model import MAX_IMAGE_SIZE, Scene, SceneObject, check_int, check_time, describe

__all__ = [
    "frame_camera",
    "surface_points",
    "apparent_view_positions",
    "apparent_size",
    "in_view",
    "when_seen",
]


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

    Raises
    ------
    SceneError
        For a ``time`` or ``size`` the scene file could not give (field ``time``, ``size``).
    """
    cam = scene.camera
    t = float(cam.time if time is None else check_time(time, "time"))
    if size is None:
        width, height = scene.image.width, scene.image.height
    else:
        if not isinstance(size, (tuple, list, np.ndarray)) or len(size) != 2:
            raise SceneError(f"must be (width, height), got {describe(size)}", "size")
        width, height = (check_int(_integral(n), "size", low=1, high=MAX_IMAGE_SIZE) for n in size)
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


def _integral(n):
    """``n`` as an int where it is a whole float (a window size from a GUI toolkit)."""
    return int(n) if isinstance(n, float) and n.is_integer() else n


#: Points of an object's surface that :func:`in_view` follows (vertices and points inside
#: the triangles, so that a huge triangle crossing the view counts even with no vertex in it).
SURFACE_SAMPLES = 1024


def surface_points(obj: SceneObject, samples: int = SURFACE_SAMPLES) -> np.ndarray:
    """About ``samples`` points ``(m, 3)`` on the surface of ``obj``, object frame.

    Up to ``samples`` evenly spaced triangles of the mesh, each sampled on a barycentric grid
    of order k (its corners for k = 1; (k+1)(k+2)/2 points), k chosen so that the total is
    about ``samples``.
    """
    positions = np.asarray(obj.mesh.positions, dtype=np.float64)
    triangles = np.asarray(obj.mesh.triangles, dtype=np.int64)
    if len(triangles) > samples // 3:
        pick = np.linspace(0, len(triangles) - 1, samples // 3).astype(np.int64)
        triangles = triangles[pick]
    k = 1
    while (k + 2) * (k + 3) // 2 * len(triangles) <= samples:
        k += 1
    i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
    keep = i + j <= k
    a, b = i[keep] / k, j[keep] / k
    weights = np.stack([a, b, 1.0 - a - b], axis=1)  # (points per triangle, 3)
    corners = positions[triangles]  # (t, 3, 3)
    points = np.einsum("pc,tcx->tpx", weights, corners).reshape(-1, 3)
    return np.unique(points, axis=0)


def _object_named(scene: Scene, obj: SceneObject | str | int) -> SceneObject:
    if isinstance(obj, SceneObject):
        return obj
    if isinstance(obj, int):
        return scene.objects[obj]
    for candidate in scene.objects:
        if candidate.name == obj:
            return candidate
    names = ", ".join(o.name for o in scene.objects)
    raise KeyError(f"no object named {obj!r} in the scene (objects: {names})")


def apparent_view_positions(scene: Scene, obj: SceneObject, time: float, points: np.ndarray):
    """Where ``points`` of ``obj`` appear to the camera at world time t̂ (eq 3–5, eq 13).

    Each point is taken at its retarded time (the emission time of the light reaching the
    camera at t̂: closed form for an object at rest, else Newton from guess (1)), its position
    relative to the camera boosted into the camera's frame.

    Parameters
    ----------
    scene : Scene
    obj : SceneObject
    time : float
        World time t̂.
    points : (m, 3) float
        Object-frame points (``surface_points``).

    Returns
    -------
    (m, 3) float
        Apparent positions in view coordinates (right, up, back: in front of the camera z < 0).
    """
    cam = frame_camera(scene, time)
    f = cam.position
    motion, spin = obj.motion, obj.spin
    if isinstance(motion, AtRest) and getattr(spin, "is_fixed", False):
        world = vertex_positions(points, 0.0, motion, spin)
    else:
        n = len(points)
        solution = retarded_time_newton(
            lambda t: vertex_positions(points, t, motion, spin),
            lambda t: vertex_velocities(points, t, motion, spin),
            f,
            np.full(n, cam.time),
            np.full(n, cam.time),
            scene.retarded_time.tolerance,
        )
        world = vertex_positions(points, solution.time, motion, spin)
    q, _ = camera_frame_directions(world - f, cam.velocity)
    return q @ cam.view_rotation().T


def apparent_size(
    scene: Scene,
    obj: SceneObject | str | int,
    time: float,
    points: np.ndarray | None = None,
) -> float:
    """How much of the image ``obj`` takes at world time t̂: 0 (not in view) to 1.

    The larger side of the bounding box of the object's points that appear inside the view,
    as a fraction of the image's width or height. The points are a sample of the surface
    (``surface_points``): where only a thin sliver of a big triangle shows, the box can be
    smaller than the object's pixels by up to the sample spacing. A point whose retarded time
    cannot be found (its worldline reaches c within the search) counts as not seen.

    Parameters
    ----------
    scene : Scene
    obj : SceneObject, name or index
    time : float
        World time t̂.
    points : (m, 3) float, optional
        Object-frame points to follow; default ``surface_points``.
    """
    extent = _view_extent(scene, _object_named(scene, obj), time, points)
    return 0.0 if extent is None else extent


def _view_extent(
    scene: Scene, obj: SceneObject, time: float, points: np.ndarray | None
) -> float | None:
    """:func:`apparent_size`, None when no point is in view."""
    pts = surface_points(obj) if points is None else points
    try:
        view = apparent_view_positions(scene, obj, time, pts)
    except ValueError:  # a motion that reaches c at the times searched
        return None
    cam = frame_camera(scene, time)
    depth = -view[:, 2]
    front = depth > cam.near
    if not np.any(front):
        return None
    x = view[front, 0] / depth[front] * (cam.focal / cam.aspect)  # eq 6-7: [-1, 1] across
    y = view[front, 1] / depth[front] * cam.focal
    inside = (np.abs(x) <= 1.0) & (np.abs(y) <= 1.0)
    if not np.any(inside):
        return None
    x, y = x[inside], y[inside]
    return float(max(x.max() - x.min(), y.max() - y.min()) / 2.0)


def in_view(
    scene: Scene,
    obj: SceneObject | str | int,
    time: float,
    min_size: float = 0.0,
    points: np.ndarray | None = None,
) -> bool:
    """Whether ``obj`` appears in the view at world time t̂, taking at least ``min_size`` of
    the image (:func:`apparent_size`; 0: any point of it in view)."""
    extent = _view_extent(scene, _object_named(scene, obj), time, points)
    return extent is not None and extent >= min_size


def _default_window(scene: Scene, obj: SceneObject) -> tuple[float, float]:
    """Camera times around ``camera.time`` wide enough for the camera to pass the object."""
    t = float(scene.camera.time)
    f = scene.camera.position_at(t)
    g = np.asarray(obj.motion.position(t), dtype=np.float64)
    radius = float(np.max(np.linalg.norm(np.asarray(obj.mesh.positions), axis=1)))
    reach = float(np.linalg.norm(g - f)) + radius
    v = float(np.linalg.norm(scene.camera.velocity_at(t)))
    span = 4.0 * reach / max(v, 0.25)
    return t - span, t + span


def when_seen(
    scene: Scene,
    obj: SceneObject | str | int,
    start: float | None = None,
    end: float | None = None,
    step: float | None = None,
    min_size: float = 0.05,
) -> list[tuple[float, float]]:
    """The camera times t̂ at which ``obj`` is in view, as intervals.

    Samples :func:`in_view` (at least ``min_size`` of the image) every ``step`` from ``start``
    to ``end`` and refines each edge of an interval by bisection to step/64. An object can be
    seen where a straight line of sight would not suggest it: at 0.99c aberration brings
    into a view 40° off the motion what lies behind the camera in the world frame.

    Parameters
    ----------
    scene : Scene
    obj : SceneObject, name or index
    start, end : float, optional
        The camera times searched; default camera.time ± 4 (distance + size) / max(|v|, 0.25),
        from the camera to the object at camera.time.
    step : float, optional
        Sampling step; default (end − start) / 200. An appearance shorter than a step can be
        missed.
    min_size : float
        Smallest :func:`apparent_size` that counts as seen (default 5 % of the image: far
        objects squeezed into a few pixels by aberration do not count; 0: any point in view).

    Returns
    -------
    list of (float, float)
        (first, last) camera times of each interval in which the object is seen, in order;
        empty if it is never seen.
    """
    o = _object_named(scene, obj)
    lo, hi = _default_window(scene, o)
    start = lo if start is None else float(start)
    end = hi if end is None else float(end)
    if not end > start:
        raise ValueError(f"end {end:g} must be after start {start:g}")
    step = (end - start) / 200.0 if step is None else float(step)
    if not step > 0.0:
        raise ValueError(f"step must be > 0, got {step:g}")
    pts = surface_points(o)
    times = np.append(np.arange(start, end, step), end)
    seen = np.array([in_view(scene, o, t, min_size, pts) for t in times])

    def edge(a: float, b: float, seen_at_a: bool) -> float:
        """The change from seen_at_a between a and b, to step/64: the last seen time."""
        for _ in range(6):
            m = 0.5 * (a + b)
            if in_view(scene, o, m, min_size, pts) == seen_at_a:
                a = m
            else:
                b = m
        return a if seen_at_a else b

    intervals = []
    first: float | None = times[0] if seen[0] else None
    for k in range(1, len(times)):
        if seen[k] and not seen[k - 1]:
            first = edge(times[k - 1], times[k], False)
        elif seen[k - 1] and not seen[k]:
            intervals.append((float(first), float(edge(times[k - 1], times[k], True))))
            first = None
    if first is not None:
        intervals.append((float(first), float(times[-1])))
    return intervals
