"""Relativistic perspective projection (PAPER.md §3, eq 3–8) and tessellation factors (eq 9–11).

This module is the float64 CPU reference of the GPU shaders in ``terrell/rasterizer/shaders``;
the tests hold the GPU to it.

Conventions. The camera's orthonormal basis in its own frame is right = F × U, up = U and
back = −F. View coordinates are (Q·right, Q·up, Q·back). The projection is perspective with an
infinitely distant far plane and *reversed* depth in [0, 1]: clip = (x·f/aspect, y·f, near, −z)
with f = 1/tan(fov_y/2), so depth D = near / distance-along-F is 1 at the near plane and → 0 at
infinity (eq 8 with reversed-Z; more precise than the usual mapping). Pixel coordinates put
(0, 0) at the top-left corner of the image, x to the right, y down; pixel centres are at
half-integers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tolerances import BEHIND_CAMERA_W, VIEW_CULL_MARGIN_PX, VIEW_CULL_MAX_SPREAD
from .light import camera_frame_directions
from .lorentz import boost

__all__ = [
    "FrameCamera",
    "behind_camera_cap",
    "seen_half_space_cap",
    "outside_view_caps",
    "outside_view",
    "balls_outside_view",
    "arc_reaches_cap",
    "contains_direction",
    "crossing_edge_factor",
    "edge_magnification",
    "project_points",
    "clip_to_pixels",
    "edge_tessellation_factor",
    "triangle_tessellation_factors",
    "TESSELLATION_MODES",
]

TESSELLATION_MODES = ("adaptive", "outline", "off")


@dataclass(frozen=True)
class FrameCamera:
    """The camera at the world time t̂ of one frame.

    Attributes
    ----------
    position : (3,) float
        f(t̂), world frame.
    velocity : (3,) float
        df/dt(t̂), units of c.
    forward, up : (3,) float
        Unit view direction F(t̂) and up U(t̂) (orthogonal), camera frame.
    fov_y : float
        Vertical field of view, degrees.
    width, height : int
        Image size in pixels.
    near : float
        Near-plane distance in the camera frame.
    time : float
        t̂.
    """

    position: np.ndarray
    velocity: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    fov_y: float
    width: int
    height: int
    near: float = 0.01
    time: float = 0.0

    @property
    def aspect(self) -> float:
        """Width / height of the image (square pixels)."""
        return self.width / self.height

    @property
    def focal(self) -> float:
        """f = 1 / tan(fov_y / 2)."""
        return 1.0 / np.tan(np.radians(self.fov_y) / 2.0)

    def view_rotation(self) -> np.ndarray:
        """(3, 3) float: rows right, up, back — camera frame → view coordinates (M_view)."""
        f = np.asarray(self.forward, dtype=np.float64)
        u = np.asarray(self.up, dtype=np.float64)
        return np.stack([_cross(f, u), u, -f])

    def projection_matrix(self) -> np.ndarray:
        """(4, 4) float M_proj: infinite far plane, reversed depth, depth range [0, 1]."""
        f = self.focal
        m = np.zeros((4, 4))
        m[0, 0] = f / self.aspect
        m[1, 1] = f
        m[2, 3] = self.near
        m[3, 2] = -1.0
        return m


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of ``(..., 3)`` arrays, the same values without its axis bookkeeping
    (which cost most of a frame's camera set-up: it runs several times per frame)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def seen_half_space_cap(
    cam: FrameCamera, normal: np.ndarray, frame_velocity: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """The world-frame directions that the moving camera sees in the half space Q·N > 0.

    The camera-frame half space of directions Q (towards the source) with Q·N > 0 is, seen
    from the camera's event in the world frame, a spherical cap {d : k·d > c} (aberration maps
    circles on the direction sphere to circles). Found by mapping three directions of its
    boundary circle back with L(−β) (and on with L(β_frame) into another frame).

    Parameters
    ----------
    cam : FrameCamera
    normal : (3,) float
        N, camera frame (not necessarily unit).
    frame_velocity : (3,) float, optional
        The directions d in the frame moving with this velocity (world frame, units of c),
        e.g. an object's rest frame, instead of the world frame.

    Returns
    -------
    k : (3,) float
        Unit axis of the cap.
    c : float
        Its boundary, ``k·d = c``.
    """
    cap = _half_space_caps(cam, np.asarray(normal, dtype=np.float64)[None], frame_velocity)[0]
    return cap[:3], float(cap[3])


def _half_space_caps(
    cam: FrameCamera, normals: np.ndarray, frame_velocity: np.ndarray | None
) -> np.ndarray:
    """:func:`seen_half_space_cap` of ``(m, 3)`` normals at once: ``(m, 4)`` rows (k, c)."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    a = _cross(n, helper)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = _cross(n, a)
    ang = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])
    ring = np.cos(ang)[None, :, None] * a[:, None] + np.sin(ang)[None, :, None] * b[:, None]
    dirs = np.concatenate([ring, n[:, None]], axis=1).reshape(-1, 3)  # (4 m, 3)
    null = np.concatenate([-np.ones((len(dirs), 1)), dirs], axis=1)
    world = boost(null, -np.asarray(cam.velocity, dtype=np.float64))
    if frame_velocity is not None:
        world = boost(world, np.asarray(frame_velocity, dtype=np.float64))
    world = world[:, 1:] / np.linalg.norm(world[:, 1:], axis=1, keepdims=True)
    world = world.reshape(-1, 4, 3)
    k = _cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
    k /= np.linalg.norm(k, axis=1, keepdims=True)
    c = np.einsum("ij,ij->i", k, world[:, 0])
    # orient each cap to contain the image of N itself
    flip = np.where(np.einsum("ij,ij->i", k, world[:, 3]) < c, -1.0, 1.0)
    return np.concatenate([k * flip[:, None], (c * flip)[:, None]], axis=1)


def behind_camera_cap(cam: FrameCamera) -> tuple[np.ndarray, float]:
    """The world-frame directions that the moving camera sees behind its image plane.

    Returns the cap (k, c) of :func:`seen_half_space_cap` for the camera-frame half space
    Q·F ≤ 0.
    """
    return seen_half_space_cap(cam, -np.asarray(cam.forward, dtype=np.float64))


def outside_view_caps(
    cam: FrameCamera,
    margin_px: float = VIEW_CULL_MARGIN_PX,
    frame_velocity: np.ndarray | None = None,
) -> np.ndarray:
    """The world-frame directions seen beyond each edge of the image.

    Beyond the right edge, widened by ``margin_px``, are the camera-frame directions with
    view coordinates x·f/aspect > a·(−z), a = 1 + 2 margin/width, a half space through the
    camera; likewise the left, top and bottom edges. Each is a cap of
    :func:`seen_half_space_cap` (in the frame moving with ``frame_velocity`` if given).

    Returns
    -------
    (4, 4) float
        One row (k, c) per edge (right, left, top, bottom): the cap {d : k·d > c}.
    """
    f = cam.focal
    ax = 1.0 + 2.0 * margin_px / cam.width
    ay = 1.0 + 2.0 * margin_px / cam.height
    normals_view = np.array(
        [[f / cam.aspect, 0.0, ax], [-f / cam.aspect, 0.0, ax], [0.0, f, ay], [0.0, -f, ay]]
    )
    normals = normals_view @ cam.view_rotation()  # view -> camera frame: R^T N
    return _half_space_caps(cam, normals, frame_velocity)


def outside_view(corners_dir: np.ndarray, caps: np.ndarray) -> np.ndarray:
    """Whether flat triangles at rest show nothing inside the view.

    The directions a flat triangle at rest shows (from the camera's event, world frame; for a
    triangle in uniform motion, in its rest frame) form the spherical triangle of its corner
    directions, bounded by great-circle arcs. It shows
    nothing inside the view when, for one cap of :func:`outside_view_caps`, no arc reaches the
    rest of the sphere (the cap's complement, a cap about −k) and the triangle does not
    surround that complement either. Triangles wider than 60° are never culled (the test
    picks the smaller of the two spherical triangles).

    Parameters
    ----------
    corners_dir : (m, 3, 3) float
        Unit directions of the corners from the camera's position, world frame.
    caps : (4, 4) float
        :func:`outside_view_caps`.

    Returns
    -------
    (m,) bool
    """
    d = np.asarray(corners_dir, dtype=np.float64)
    spread = np.maximum(
        np.linalg.norm(d[:, 1] - d[:, 0], axis=1), np.linalg.norm(d[:, 2] - d[:, 0], axis=1)
    )
    culled = np.zeros(len(d), dtype=bool)
    for row in np.asarray(caps, dtype=np.float64):
        k, c = row[:3], float(row[3])
        inside = contains_direction(-k, d)
        for e in range(3):
            inside |= arc_reaches_cap(-k, -c, d[:, (e + 1) % 3], d[:, (e + 2) % 3])
        culled |= ~inside
    return culled & (spread < VIEW_CULL_MAX_SPREAD)


def arc_reaches_cap(k: np.ndarray, c: float, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Whether great-circle arcs between unit directions reach the cap {d : k·d > c}.

    Parameters
    ----------
    k : (3,) float
    c : float
    u, v : (m, 3) float
        Unit directions of the arcs' ends (the shorter arc between them).

    Returns
    -------
    (m,) bool
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    reach = (u @ k > c) | (v @ k > c)
    m = np.cross(u, v)
    mlen = np.linalg.norm(m, axis=1, keepdims=True)
    m = m / np.where(mlen > 1e-12, mlen, 1.0)
    p = k - (m @ k)[:, None] * m
    plen = np.linalg.norm(p, axis=1, keepdims=True)
    p = p / np.where(plen > 1e-12, plen, 1.0)
    between = (np.einsum("ij,ij->i", np.cross(u, p), m) >= 0) & (
        np.einsum("ij,ij->i", np.cross(p, v), m) >= 0
    )
    ok = between & (mlen[:, 0] > 1e-12) & (plen[:, 0] > 1e-12)
    return reach | (ok & (p @ k > c))


def contains_direction(k: np.ndarray, corners_dir: np.ndarray) -> np.ndarray:
    """Whether flat triangles (unit corner directions ``(m, 3, 3)``) surround direction k."""
    d = np.asarray(corners_dir, dtype=np.float64)
    s = np.stack([np.cross(d[:, i], d[:, (i + 1) % 3]) @ k for i in range(3)], axis=1)
    return ((s >= 0).all(axis=1) | (s <= 0).all(axis=1)) & (d.sum(axis=1) @ k > 0)


def project_points(points_world: np.ndarray, cam: FrameCamera) -> tuple[np.ndarray, np.ndarray]:
    """Eq 3–6: world positions → clip coordinates R and Doppler factors η.

    Parameters
    ----------
    points_world : (n, 3) float
        p + P_i, world frame (objects at rest).
    cam : FrameCamera

    Returns
    -------
    clip : (n, 4) float
        R = M_proj · M_view · (Q, 1).
    eta : (n,) float
    """
    q = np.asarray(points_world, dtype=np.float64) - np.asarray(cam.position)  # eq 3
    Q, eta = camera_frame_directions(q, cam.velocity)  # eq 4, 5
    view = Q @ cam.view_rotation().T
    clip = np.concatenate([view, np.ones((len(view), 1))], axis=1) @ cam.projection_matrix().T
    return clip, eta  # eq 6


def clip_to_pixels(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """Eq 7 in pixels: (R_X/R_W, R_Y/R_W) → (x right, y down) with (0, 0) the top-left corner.

    Parameters
    ----------
    clip : (n, 4) float
    width, height : int

    Returns
    -------
    (n, 2) float
    """
    clip = np.asarray(clip, dtype=np.float64)
    ndc = clip[:, :2] / clip[:, 3:4]
    return np.stack([(ndc[:, 0] + 1.0) * 0.5 * width, (1.0 - ndc[:, 1]) * 0.5 * height], axis=1)


def edge_tessellation_factor(
    s_minus: np.ndarray,
    s_mid: np.ndarray,
    s_plus: np.ndarray,
    mode: str = "adaptive",
    max_factor: int = 64,
    s_drawn: np.ndarray | None = None,
) -> np.ndarray:
    """Tessellation factor of edges from their projected ends and midpoint (eq 9–11).

    Parameters
    ----------
    s_minus, s_mid, s_plus : (n, 2) float
        Pixel positions of P−, P and P+ (the edge's ends and its object-frame midpoint).
    mode : {"adaptive", "outline", "off"}
        "adaptive": E = |S − S'| (eq 9, 10). "outline": only the distance from S to the
        straight line S− S+ (eq 11, "ignoring the lateral slide"). "off": 1.
    max_factor : int
        Clamp (the hardware's GL_MAX_TESS_GEN_LEVEL or a user cap).
    s_drawn : (n, 2) float, optional
        S', the pixel where the straight edge shows the midpoint. The paper takes the screen
        midpoint (S+ + S−)/2 (the default). The rasterizer interpolates perspective-correctly,
        so it really draws the object-frame midpoint at the projection of the clip-space
        midpoint (R+ + R−)/2; :func:`triangle_tessellation_factors` passes that. It lies on
        the line S− S+ too, so eq 11 is unchanged; eq 10 then counts only the lateral slide
        relativity causes, not the perspective foreshortening a straight edge draws exactly
        (at β = 0 every factor is 1).

    Returns
    -------
    (n,) float
        T = ⌈2 √E⌉ (eq 10), clamped to [1, max_factor].
    """
    s_minus, s_mid, s_plus = (np.asarray(a, dtype=np.float64) for a in (s_minus, s_mid, s_plus))
    if mode == "off":
        return np.ones(len(s_mid))
    s_prime = 0.5 * (s_plus + s_minus) if s_drawn is None else np.asarray(s_drawn, np.float64)
    dev = s_mid - s_prime  # S − S'
    if mode == "adaptive":
        err = np.linalg.norm(dev, axis=-1)  # eq 9
    elif mode == "outline":
        d = s_plus - s_minus
        length = np.linalg.norm(d, axis=-1)
        cross = np.abs(d[:, 0] * dev[:, 1] - d[:, 1] * dev[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            err = np.where(length > 0, cross / np.where(length > 0, length, 1.0), 0.0)
        # A degenerate (zero-length on screen) edge falls back to the full deviation.
        err = np.where(length > 0, err, np.linalg.norm(dev, axis=-1))
    else:
        raise ValueError(f"unknown tessellation mode {mode!r}")
    return np.clip(np.ceil(2.0 * np.sqrt(err)), 1.0, float(max_factor))  # eq 10 / 11


def edge_magnification(cam: FrameCamera) -> float:
    """Largest magnification of the perspective inside the view: 1/cos² of its half diagonal."""
    t = np.tan(np.radians(cam.fov_y) / 2.0)
    return 1.0 + t * t * (1.0 + cam.aspect * cam.aspect)


def crossing_edge_factor(
    Q_minus: np.ndarray,
    Q_mid: np.ndarray,
    Q_plus: np.ndarray,
    cam: FrameCamera,
    max_factor: int = 64,
) -> np.ndarray:
    """Factor of edges that cross the image plane (they have no usable pixel positions).

    The error is measured on the direction sphere: the angle from the midpoint's apparent
    direction to the great circle through the ends' directions, in pixels at the image centre
    times :func:`edge_magnification` (the most the perspective stretches an angle inside the
    view), times 4 (the midpoint alone underestimates an arc that swings through the image
    plane), then eq 10. Straight edges (e.g. every edge at β = 0) get 1.

    Parameters
    ----------
    Q_minus, Q_mid, Q_plus : (n, 3) float
        Camera-frame apparent positions of the ends and the object-frame midpoint.
    cam : FrameCamera
    max_factor : int

    Returns
    -------
    (n,) float
    """
    a = Q_minus / np.linalg.norm(Q_minus, axis=-1, keepdims=True)
    b = Q_plus / np.linalg.norm(Q_plus, axis=-1, keepdims=True)
    m = Q_mid / np.linalg.norm(Q_mid, axis=-1, keepdims=True)
    n = np.cross(a, b)
    nlen = np.linalg.norm(n, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.arcsin(np.minimum(np.abs(np.einsum("ij,ij->i", m, n)) / nlen, 1.0))
    px = err * cam.focal * cam.height / 2.0 * edge_magnification(cam)
    # x4 error: the midpoint alone underestimates an arc that swings through the image plane
    factor = np.clip(np.ceil(2.0 * np.sqrt(4.0 * np.where(nlen > 1e-9, px, 0.0))), 1.0, max_factor)
    return np.where(nlen > 1e-9, factor, float(max_factor))


def triangle_tessellation_factors(
    corners_world: np.ndarray,
    cam: FrameCamera,
    mode: str = "adaptive",
    max_factor: int = 64,
    view_margin_px: float | None = VIEW_CULL_MARGIN_PX,
) -> np.ndarray:
    """Outer and inner factors of triangles from their 6 points (paper fig. 2).

    Parameters
    ----------
    corners_world : (m, 3, 3) float
        Triangle corners (world frame).
    cam : FrameCamera
    mode, max_factor : see :func:`edge_tessellation_factor`.
    view_margin_px : float or None
        Triangles that show nothing within this many pixels of the image
        (:func:`outside_view`) get 0 (culled); None: none are.

    Returns
    -------
    (m, 4) float
        Outer factors for the edges opposite corners 0, 1, 2 (the GL convention: outer[i] is
        the edge between corners i+1 and i+2) and the inner factor (their mean). An edge that
        reaches both sides of the camera's image plane (one of its points behind the near
        plane, or its arc reaching the cap of :func:`behind_camera_cap`) gets the factor of
        :func:`crossing_edge_factor`; an edge wholly behind gets 1 (it is clipped); a triangle
        around the direction straight behind the view gets the inner factor ``max_factor``,
        one with a curved edge across the image plane or an edge at the cap the largest of its
        edge factors;
        one wholly behind gets 0 (culled).
    """
    c = np.asarray(corners_world, dtype=np.float64)
    m = len(c)
    a_idx = np.array([1, 2, 0])
    b_idx = np.array([2, 0, 1])
    ends_a = c[:, a_idx]
    ends_b = c[:, b_idx]
    mids = 0.5 * (ends_a + ends_b)
    pts = np.concatenate([ends_a, mids, ends_b], axis=1).reshape(-1, 3)
    clip, _ = project_points(pts, cam)
    w = clip[:, 3].reshape(m, 9)
    front = w > cam.near * (1.0 + BEHIND_CAMERA_W)
    with np.errstate(divide="ignore", invalid="ignore"):
        px = clip_to_pixels(np.where(front.reshape(-1, 1), clip, 1.0), cam.width, cam.height)
    px = px.reshape(m, 3, 3, 2)  # (tri, {a, mid, b}, edge, xy)
    # where the rasterizer draws each object-frame midpoint: the clip-space midpoint projected
    clip9 = clip.reshape(m, 3, 3, 4)
    drawn_clip = 0.5 * (clip9[:, 0] + clip9[:, 2]).reshape(-1, 4)
    drawn_front = (front[:, :3] & front[:, 6:]).reshape(-1, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        drawn = clip_to_pixels(np.where(drawn_front, drawn_clip, 1.0), cam.width, cam.height)
    drawn = drawn.reshape(m, 3, 2)
    out = np.empty((m, 4))
    for e in range(3):
        out[:, e] = edge_tessellation_factor(
            px[:, 0, e], px[:, 1, e], px[:, 2, e], mode, max_factor, s_drawn=drawn[:, e]
        )
    out[:, 3] = out[:, :3].mean(axis=1)
    if mode == "off":
        return out
    rel = c - np.asarray(cam.position, dtype=np.float64)
    dirs = rel / np.linalg.norm(rel, axis=2, keepdims=True)
    k, cap = behind_camera_cap(cam)
    surrounds_behind = contains_direction(k, dirs)
    curved_crossing = np.zeros(m, dtype=bool)
    reaches_front = contains_direction(-k, dirs)
    for e in range(3):
        # An edge's factor depends on the edge alone, so neighbours agree (no cracks).
        ua, ub = dirs[:, a_idx[e]], dirs[:, b_idx[e]]
        pts_front = front[:, [e, 3 + e, 6 + e]]
        edge_behind = ~pts_front.all(axis=1) | arc_reaches_cap(k, cap, ua, ub)
        edge_front = pts_front.any(axis=1) | arc_reaches_cap(-k, -cap, ua, ub)
        q3 = pts.reshape(m, 9, 3)[:, [e, 3 + e, 6 + e]] - np.asarray(cam.position)
        Q3 = camera_frame_directions(q3.reshape(-1, 3), cam.velocity)[0].reshape(m, 3, 3)
        crossing = crossing_edge_factor(Q3[:, 0], Q3[:, 1], Q3[:, 2], cam, max_factor)
        out[:, e] = np.where(edge_behind, np.where(edge_front, crossing, 1.0), out[:, e])
        curved_crossing |= edge_behind & edge_front & (crossing > 1.0)
        reaches_front |= edge_front
    # A triangle around the direction straight behind the view wraps around the camera: its
    # interior needs all the subdivision there is, whatever its edges need.
    # One with a curved edge across the image plane, or with an edge at the factor cap (eq 10's
    # error model saturates; a coarser interior would cross the true outline next to that
    # edge), gets the largest of its edge factors; otherwise the paper's mean of the three.
    largest = out[:, :3].max(axis=1)
    inner = np.where(curved_crossing | (largest >= max_factor), largest, out[:, :3].mean(axis=1))
    out[:, 3] = np.where(surrounds_behind & reaches_front, float(max_factor), inner)
    out[~reaches_front] = 0.0
    if view_margin_px is not None:
        out[outside_view(dirs, outside_view_caps(cam, view_margin_px))] = 0.0
    return out


def balls_outside_view(centres: np.ndarray, radius: float, caps: np.ndarray) -> bool:
    """Whether every point of the balls lies in one of the caps (object view culling).

    A ball of ``radius`` about c (relative to the camera event, c ≠ 0) is seen from the camera
    as the cone of directions within asin(radius / |c|) of ĉ; the cone lies in the cap
    {d : k·d > c₀} when its angle from k plus that half-angle is below acos c₀. A set of balls
    that bounds every point an object can show (its emission points at all the delays its
    vertices can have: the renderer's object culling) shows nothing in the view when all
    its balls lie in the same cap of :func:`outside_view_caps`.

    Parameters
    ----------
    centres : (n, 3) float
        Ball centres relative to the camera event (world frame).
    radius : float
        Their common radius (>= 0).
    caps : (m, 4) float
        Rows (k, c₀), k unit.

    Returns
    -------
    bool
        False when a ball holds the camera or reaches every cap's boundary.
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    dist = np.linalg.norm(c, axis=1)
    if len(c) == 0 or not np.all(np.isfinite(dist)) or np.any(dist <= radius):
        return False
    half = np.arcsin(np.minimum(1.0, radius / dist))  # (n,)
    axes = c / dist[:, None]
    k = np.asarray(caps, dtype=np.float64)[:, :3]
    cap_angle = np.arccos(np.clip(np.asarray(caps, dtype=np.float64)[:, 3], -1.0, 1.0))  # (m,)
    angle = np.arccos(np.clip(axes @ k.T, -1.0, 1.0))  # (n, m)
    inside = angle + half[:, None] < cap_angle[None, :]
    return bool(np.any(np.all(inside, axis=0)))
