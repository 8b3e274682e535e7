"""An independent relativistic ray tracer: the ground truth for the rasterizer.

For every pixel centre the camera-frame direction D is mapped to a world-frame light ray
X(λ) = (t̂ − λ, f(t̂) + λ d) going back in time from the camera event (:mod:`.camera`). What
the camera sees there is the first object event on that ray (the smallest λ, i.e. the latest
emission), beyond the camera's near plane. It shares only :mod:`terrell.physics` and
:mod:`terrell.scene` with the rasterizer: no projection, tessellation, shader or look-up table.

Objects, by motion:

* **At rest or in uniform motion without spin** (``motion.is_uniform`` and a fixed
  orientation, or no ``motion`` attribute at all): exact. The camera event and the null
  vector are taken into the object's rest frame by the Poincaré transformation
  X' = L(u)(X − (0, p)) (p = g(0), u the velocity), where the mesh rests at R·P (eq 12's
  object frame); the straight ray X'(λ) = X'_c + λ L(u) k is intersected with it.
* **Accelerated or spinning** (PAPER.md eq 13): the vertex worldlines h(P, t) =
  g(t) + A(t) P are affine in the object-frame position P at each world time
  (A = contraction · rotation, read from ``terrell.physics.motion.vertex_positions``). A
  point of the ray at λ lies on the object where P(λ) = A(t̂ − λ)⁻¹ (f + λd − g(t̂ − λ)) lies
  on the static object-frame mesh, so the past light cone is intersected exactly by tracing
  the *curved* ray P(λ) through the static mesh: P(λ) is sampled on a λ grid shared by all
  rays (refined until no chord deviates from the curve by more than
  :data:`CHORD_TOLERANCE_PX` of a pixel), the chords are traced with the ray engine, and
  the hit on the first chord that hits is solved on the exact curve by safeguarded regula
  falsi on the hit triangle's plane (a bracketed root, so it always converges; stopped at
  1e-13 relative). This is exact up to that chord tolerance at silhouettes. For uniform
  motion without spin P(λ) is a straight line and the two methods agree (tested).

Shading (docs/colour.md): objects at rest in the world frame by :mod:`.shading` (world-frame
Phong, exact spectral Doppler shift); moving objects in their rest frame (PAPER.md §4.3) by
``terrell.physics.shading.shade_points`` (brute-force spectra) when that module exists.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..physics.lorentz import boost
from ..physics.projection import FrameCamera
from ..scene.framing import frame_camera
from .camera import CameraRays, camera_rays, pixel_directions, world_rays
from .engine import Hits, MeshIntersector
from .shading import emission_strength, shade_moving, shade_static

__all__ = [
    "ReferenceImage",
    "RayResult",
    "trace",
    "trace_rays",
    "object_kind",
    "CHORD_TOLERANCE_PX",
]

#: Largest allowed distance between a chord of a curved (accelerated-object) ray and the
#: curve, in pixels (world-frame angle of the finest pixel, at the chord's distance).
CHORD_TOLERANCE_PX = 1e-2
#: Cap on the λ nodes of one curved object (exceeding it raises RuntimeError).
MAX_CURVE_NODES = 1 << 16
#: Regula-falsi iterations on the exact curve, and its relative stopping width.
_ROOT_ITERATIONS = 60
_ROOT_RTOL = 1e-13
#: Rays × nodes per chunk when sweeping curved rays.
_SWEEP_CHUNK = 4_000_000
#: Cached ray engines (mesh, rotation) -> MeshIntersector.
_ENGINE_CACHE: OrderedDict[tuple, tuple[Any, MeshIntersector]] = OrderedDict()
_ENGINE_CACHE_SIZE = 16


@dataclass
class RayResult:
    """What each of ``n`` rays sees.

    Attributes
    ----------
    rgb : (n, 3) float64
        Linear sRGB (the scene background where no object is hit).
    object_ids, triangle_ids : (n,) int32
        Index of the object in ``scene.objects`` and of its mesh triangle; -1 for none.
    depth : (n,) float64
        World-frame light-travel time λ = t̂ − t_emission of the hit (equal to the
        world-frame distance from f(t̂) to the emission point); ``inf`` for none.
    eta : (n,) float64
        Doppler factor object → camera (received / emitted photon energy); NaN for none.
    colour_defined : (n,) bool
        False for the background and for moving objects when no rest-frame shading is
        available (their ``rgb`` is then 0).
    rays : CameraRays
    """

    rgb: np.ndarray
    object_ids: np.ndarray
    triangle_ids: np.ndarray
    depth: np.ndarray
    eta: np.ndarray
    colour_defined: np.ndarray
    rays: CameraRays


@dataclass
class ReferenceImage:
    """A ray-traced frame (the same layout as the rasterizer's ``RenderResult``).

    Attributes
    ----------
    image : (h, w, 3) float64
        Linear scene-referred sRGB (radiance unit: the 6500 K blackbody's luminance).
    object_ids, triangle_ids : (h, w) int32
        Object index and mesh triangle index at each pixel centre, -1 for none.
    depth : (h, w) float64
        World-frame light-travel time t̂ − t_emission (``inf`` for none).
    eta : (h, w) float64
        Doppler factor object → camera (NaN for none).
    colour_defined : (h, w) bool
        Where ``image`` holds an object's colour (see :class:`RayResult`).
    camera : FrameCamera
    kinds : list of str
        How each object was traced: ``"rest"`` (exact, rest frame) or ``"curved"`` (eq 13).
    """

    image: np.ndarray
    object_ids: np.ndarray
    triangle_ids: np.ndarray
    depth: np.ndarray
    eta: np.ndarray
    colour_defined: np.ndarray
    camera: FrameCamera
    kinds: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------------------------
# object placement
# --------------------------------------------------------------------------------------------


def _spin_is_fixed(spin: Any) -> bool:
    return spin is None or bool(getattr(spin, "is_fixed", False))


def object_kind(obj: Any) -> str:
    """``"rest"`` for objects traced exactly in their rest frame, ``"curved"`` otherwise.

    An object without a ``motion`` attribute (the scene model before moving objects) is at
    rest at ``obj.position`` with ``obj.rotation``.
    """
    motion = getattr(obj, "motion", None)
    if motion is None:
        return "rest"
    if bool(getattr(motion, "is_uniform", False)) and _spin_is_fixed(getattr(obj, "spin", None)):
        return "rest"
    return "curved"


def _rest_placement(obj: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p, u, R): origin at t = 0, constant velocity and rotation of a "rest" object."""
    motion = getattr(obj, "motion", None)
    spin = getattr(obj, "spin", None)
    if motion is None:
        p = np.asarray(obj.position, dtype=np.float64)
        u = np.zeros(3)
    else:
        p = np.asarray(motion.position(0.0), dtype=np.float64).reshape(3)
        u = np.asarray(motion.velocity(0.0), dtype=np.float64).reshape(3)
    if spin is None:
        rot = np.asarray(obj.rotation, dtype=np.float64)
    else:
        rot = np.asarray(spin.rotation(0.0), dtype=np.float64).reshape(3, 3)
    return p, u, rot


def _engine(mesh: Any, rotation: np.ndarray | None, backend: str) -> MeshIntersector:
    key = (id(mesh), None if rotation is None else rotation.tobytes(), backend)
    hit = _ENGINE_CACHE.get(key)
    if hit is not None and hit[0] is mesh:
        _ENGINE_CACHE.move_to_end(key)
        return hit[1]
    verts = np.asarray(mesh.positions, dtype=np.float64)
    if rotation is not None:
        verts = verts @ rotation.T
    eng = MeshIntersector(verts, np.asarray(mesh.triangles), backend)
    _ENGINE_CACHE[key] = (mesh, eng)
    while len(_ENGINE_CACHE) > _ENGINE_CACHE_SIZE:
        _ENGINE_CACHE.popitem(last=False)
    return eng


@dataclass
class _ObjectHits:
    """Hits of all rays on one object (λ = inf where missed) and what shading needs."""

    lam: np.ndarray
    hits: Hits
    velocity: np.ndarray | None = None  # (n, 3) object velocity at emission ("curved")
    rotation: np.ndarray | None = None  # (n, 3, 3) rotation at emission ("curved")
    eta: np.ndarray | None = None  # (n,) Doppler factor object -> camera


def _trace_rest(obj: Any, rays: CameraRays, lam_near: np.ndarray, backend: str) -> _ObjectHits:
    p, u, rot = _rest_placement(obj)
    eng = _engine(obj.mesh, rot, backend)
    rel = rays.origin - np.concatenate([[0.0], p])
    origin = boost(rel, u)[1:]
    k = boost(rays.world_null, u)
    a = np.linalg.norm(k[:, 1:], axis=1)  # rest-frame spatial length per unit λ
    dirs = k[:, 1:] / a[:, None]
    hits = eng.intersect(np.broadcast_to(origin, dirs.shape), dirs, t_min=lam_near * a)
    lam = hits.distance / a
    # η = (L(β_c) k)_t / (L(u) k)_t with k = (−1, d): camera energy over object energy.
    return _ObjectHits(lam=lam, hits=hits, eta=rays.eta_world / a)


# --------------------------------------------------------------------------------------------
# accelerated objects: curved rays through the static object-frame mesh
# --------------------------------------------------------------------------------------------


class _AffineTrack:
    """g(t) and A(t) of eq 13, h(P, t) = g(t) + A(t) P, from ``vertex_positions``."""

    def __init__(self, motion: Any, spin: Any):
        from ..physics.motion import vertex_positions

        self._vp = vertex_positions
        self.motion, self.spin = motion, spin

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g ``(m, 3)`` and A ``(m, 3, 3)`` at world times ``(m,)``."""
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        m = len(t)
        g = self._vp(np.zeros((m, 3)), t, self.motion, self.spin)
        a = np.empty((m, 3, 3))
        for c in range(3):
            e = np.zeros((m, 3))
            e[:, c] = 1.0
            a[:, :, c] = self._vp(e, t, self.motion, self.spin) - g
        return g, a


def _bisect(fn, lo: float, hi: float, target: float) -> float:
    """Root of a decreasing scalar function ``fn(x) = target`` in [lo, hi]."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if fn(mid) > target:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-14 * max(1.0, abs(hi)):
            break
    return 0.5 * (lo + hi)


def _light_cone_window(
    f: np.ndarray, t_hat: float, motion: Any, radius: float
) -> tuple[float, float]:
    """The λ range in which the past light cone of (t̂, f) can meet the object.

    Every point of the object is within ``radius`` of g(t) (contraction and rotation do not
    lengthen object-frame offsets), so a hit needs |ψ(λ)| <= radius with
    ψ(λ) = |f − g(t̂ − λ)| − λ, which decreases strictly (|dg/dt| < 1).
    """

    def psi(lam: float) -> float:
        g = np.asarray(motion.position(t_hat - lam), dtype=np.float64).reshape(3)
        return float(np.linalg.norm(f - g)) - lam

    hi = max(1.0, 2.0 * (psi(0.0) + radius))
    for _ in range(200):
        if psi(hi) < -radius:
            break
        hi *= 2.0
    lam_lo = 0.0 if psi(0.0) <= radius else _bisect(psi, 0.0, hi, radius)
    lam_hi = _bisect(psi, lam_lo, hi, -radius)
    return lam_lo, lam_hi


def _curve_points(
    g: np.ndarray, a: np.ndarray, lam: np.ndarray, f: np.ndarray, d: np.ndarray
) -> np.ndarray:
    """P(λ) = A⁻¹ (f + λ d − g): object-frame points of rays ``d`` ``(n, 3)`` at nodes.

    ``g`` ``(m, 3)``, ``a`` ``(m, 3, 3)``, ``lam`` ``(m,)``; returns ``(n, m, 3)``.
    """
    inv = np.linalg.inv(a)  # (m, 3, 3)
    base = np.einsum("mij,mj->mi", inv, f[None, :] - g)  # (m, 3)
    along = np.einsum("mij,nj->nmi", inv, d)  # (n, m, 3)
    return base[None] + lam[None, :, None] * along


def _pixel_angle_world(cam: FrameCamera) -> float:
    """The smallest world-frame angle between neighbouring pixel centres (corners, centre)."""
    xs = np.array([0.5, cam.width - 1.5, 0.5, cam.width - 1.5, cam.width / 2.0])
    ys = np.array([0.5, 0.5, cam.height - 1.5, cam.height - 1.5, cam.height / 2.0])
    angles = []
    for dx, dy in ((1.0, 0.0), (0.0, 1.0)):
        d0 = world_rays(cam, pixel_directions(cam, xs, ys)).world_dirs
        d1 = world_rays(cam, pixel_directions(cam, xs + dx, ys + dy)).world_dirs
        angles.append(np.arccos(np.clip(np.einsum("ij,ij->i", d0, d1), -1.0, 1.0)))
    return float(np.min(angles))


def _candidate_ranges(
    f: np.ndarray,
    d: np.ndarray,
    t_hat: float,
    motion: Any,
    radius: float,
    window: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Per ray, the λ range in which it can meet the object (empty: lo > hi).

    A hit needs φ(λ) = |f + λd − g(t̂ − λ)| <= radius. φ is Lipschitz with constant
    1 + |dg/dt| < 2, so on a grid of spacing Δ <= radius/4, φ >= (φ_j + φ_{j+1})/2 − Δ on
    [λ_j, λ_{j+1}]; intervals where that bound exceeds the radius are skipped.
    """
    lam0, lam1 = window
    m = max(2, int(math.ceil((lam1 - lam0) / (0.25 * radius))) + 1)
    lam_c = np.linspace(lam0, lam1, m)
    delta = lam_c[1] - lam_c[0]
    base = f[None, :] - np.asarray(motion.position(t_hat - lam_c), dtype=np.float64).reshape(m, 3)
    base2 = np.einsum("mi,mi->m", base, base)
    n = len(d)
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    step = max(1, _SWEEP_CHUNK // m)
    for a in range(0, n, step):
        dd = d[a : a + step]
        phi2 = base2[None, :] + 2.0 * lam_c[None, :] * (dd @ base.T) + lam_c[None, :] ** 2
        phi = np.sqrt(np.maximum(phi2, 0.0))
        ok = 0.5 * (phi[:, :-1] + phi[:, 1:]) - delta <= radius
        has = ok.any(axis=1)
        first = np.argmax(ok, axis=1)
        last = m - 2 - np.argmax(ok[:, ::-1], axis=1)
        lo[a : a + step] = np.where(has, lam_c[first], np.inf)
        hi[a : a + step] = np.where(has, lam_c[last + 1], -np.inf)
    return lo, hi


def _curve_nodes(
    track: _AffineTrack,
    rays: CameraRays,
    t_hat: float,
    window: tuple[float, float],
    pixel_angle: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """λ nodes (refined until every chord is within tolerance) with g and A there."""
    f = rays.origin[1:]
    n = len(rays.world_dirs)
    sample = rays.world_dirs[np.unique(np.linspace(0, n - 1, min(n, 256)).astype(int))]
    lam = np.linspace(window[0], window[1], 17)
    g, a = track.at(t_hat - lam)
    while True:
        mid = 0.5 * (lam[1:] + lam[:-1])
        gm, am = track.at(t_hat - mid)
        pts = _curve_points(g, a, lam, f, sample)
        pm = _curve_points(gm, am, mid, f, sample)
        dev = np.linalg.norm(pm - 0.5 * (pts[:, 1:] + pts[:, :-1]), axis=2).max(axis=0)
        tol = CHORD_TOLERANCE_PX * pixel_angle * np.maximum(mid, 1e-12)
        bad = dev > tol
        if not np.any(bad):
            return lam, g, a
        if len(lam) + int(bad.sum()) > MAX_CURVE_NODES:
            raise RuntimeError(
                f"curved-ray tracing needs more than {MAX_CURVE_NODES} light-cone nodes "
                "for this object (a very fast spin or acceleration); use a smaller image"
            )
        order = np.argsort(np.concatenate([lam, mid[bad]]), kind="stable")
        lam = np.concatenate([lam, mid[bad]])[order]
        g = np.concatenate([g, gm[bad]])[order]
        a = np.concatenate([a, am[bad]])[order]


def _trace_curved(
    obj: Any,
    rays: CameraRays,
    lam_near: np.ndarray,
    backend: str,
    cam: FrameCamera,
) -> _ObjectHits:
    motion, spin = obj.motion, getattr(obj, "spin", None)
    if spin is None:
        from ..physics.motion import FixedOrientation

        spin = FixedOrientation(np.asarray(obj.rotation, dtype=np.float64))
    track = _AffineTrack(motion, spin)
    eng = _engine(obj.mesh, None, backend)
    P = np.asarray(obj.mesh.positions, dtype=np.float64)
    radius = float(np.linalg.norm(P, axis=1).max())
    t_hat = float(rays.origin[0])
    f = rays.origin[1:]
    d_all = rays.world_dirs
    n = len(d_all)
    out = Hits.empty(n)
    lam_out = np.full(n, np.inf)
    window = _light_cone_window(f, t_hat, motion, radius)
    lam_nodes, g_nodes, a_nodes = _curve_nodes(track, rays, t_hat, window, _pixel_angle_world(cam))
    seg_lo = np.full(n, -1, np.int64)  # bracketing node of each hit
    ray_lo, ray_hi = _candidate_ranges(f, d_all, t_hat, motion, radius, window)
    alive = ray_lo <= ray_hi
    m = len(lam_nodes)
    step = max(2, _SWEEP_CHUNK // max(1, int(alive.sum())))
    c, r = eng.centre, eng.radius * (1.0 + 1e-6)
    for j0 in range(0, m - 1, step):
        j1 = min(m - 1, j0 + step)
        lam_j0, lam_j1 = lam_nodes[j0], lam_nodes[j1]
        idx = np.flatnonzero(alive & (lam_near < lam_j1) & (ray_lo <= lam_j1) & (ray_hi >= lam_j0))
        if idx.size == 0:
            if not alive.any():
                break
            continue
        pts = _curve_points(
            g_nodes[j0 : j1 + 1], a_nodes[j0 : j1 + 1], lam_nodes[j0 : j1 + 1], f, d_all[idx]
        )
        p0, p1 = pts[:, :-1], pts[:, 1:]  # (k, s, 3) chord ends
        seg = p1 - p0
        len2 = np.einsum("ksi,ksi->ks", seg, seg)
        to_c = c - p0
        along = np.einsum("ksi,ksi->ks", to_c, seg)
        # Squared distance from the sphere's centre to the chord (clamped to its ends).
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.clip(along / len2, 0.0, 1.0)
        gap2 = np.einsum("ksi,ksi->ks", to_c, to_c) - 2.0 * s * along + s * s * len2
        near_sphere = (gap2 <= r * r) & (len2 > 0)
        length = np.sqrt(len2)
        lam_a, lam_b = lam_nodes[j0:j1], lam_nodes[j0 + 1 : j1 + 1]
        near_sphere &= lam_b[None, :] > lam_near[idx, None]
        ki, si = np.nonzero(near_sphere)
        if ki.size == 0:
            continue
        ln = length[ki, si]
        frac = np.clip((lam_near[idx[ki]] - lam_a[si]) / (lam_b[si] - lam_a[si]), 0.0, 1.0)
        h = eng.intersect(
            p0[ki, si], seg[ki, si] / ln[:, None], t_min=frac * ln, t_max=ln * (1.0 + 1e-12)
        )
        got = h.hit
        if not np.any(got):
            continue
        ki, si, hd = ki[got], si[got], h.distance[got]
        order = np.lexsort((hd, si, ki))  # per ray, the first chord, then the nearest hit
        ki, si, hd = ki[order], si[order], hd[order]
        first = np.concatenate([[True], ki[1:] != ki[:-1]])
        rows = np.flatnonzero(got)[order][first]
        ray = idx[ki[first]]
        jj = j0 + si[first]
        frac_hit = hd[first] / length[ki[first], si[first]]
        lam_out[ray] = lam_nodes[jj] + frac_hit * (lam_nodes[jj + 1] - lam_nodes[jj])
        out.triangle[ray] = h.triangle[rows]
        seg_lo[ray] = jj
        alive[ray] = False
    hit = np.flatnonzero(out.triangle >= 0)
    nodes = (lam_nodes, g_nodes, a_nodes)
    lam_out[hit], out.u[hit], out.v[hit] = _refine_on_curve(
        track, eng, t_hat, f, d_all[hit], out.triangle[hit], lam_out[hit], nodes, seg_lo[hit]
    )
    out.distance[hit] = lam_out[hit]
    t_e = t_hat - lam_out[hit]
    vel = np.zeros((n, 3))
    rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    eta = np.full(n, np.nan)
    if hit.size:
        vel[hit] = np.asarray(motion.velocity(t_e), dtype=np.float64).reshape(-1, 3)
        tau = np.asarray(motion.proper_time(t_e), dtype=np.float64).reshape(-1)
        rot[hit] = np.asarray(spin.rotation(tau), dtype=np.float64).reshape(-1, 3, 3)
        eta[hit] = _doppler(rays.eta_world[hit], d_all[hit], vel[hit])
    return _ObjectHits(lam=lam_out, hits=out, velocity=vel, rotation=rot, eta=eta)


def _doppler(eta_world: np.ndarray, d: np.ndarray, beta_o: np.ndarray) -> np.ndarray:
    """η = γ_c (1 + β_c·d) / (γ_o (1 + β_o·d)): photon energy in the camera over the object.

    ``eta_world`` ``(k,)`` is the camera part γ_c (1 + β_c·d) (exact, from the inverse boost
    of each ray); ``d`` ``(k, 3)`` the world ray directions, ``beta_o`` ``(k, 3)`` the object
    velocities at emission.
    """
    b2 = np.einsum("ij,ij->i", beta_o, beta_o)
    inv_gamma_o = np.sqrt((1.0 - np.sqrt(b2)) * (1.0 + np.sqrt(b2)))
    return eta_world * inv_gamma_o / (1.0 + np.einsum("ij,ij->i", beta_o, d))


def _refine_on_curve(
    track: _AffineTrack,
    eng: MeshIntersector,
    t_hat: float,
    f: np.ndarray,
    d: np.ndarray,
    tri: np.ndarray,
    lam0: np.ndarray,
    nodes: tuple[np.ndarray, np.ndarray, np.ndarray],
    seg: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve n·(P(λ) − V0) = 0 on the exact curve within each hit chord's bracket.

    ``d`` ``(k, 3)``: ray directions; ``tri``: hit triangles; ``lam0``: the chord estimates;
    ``nodes``: (λ, g, A) of the node grid; ``seg``: index of each hit's lower node.
    Returns λ, u, v ``(k,)`` (barycentrics of P(λ) in the hit triangle's plane).
    """
    lam_nodes, g_nodes, a_nodes = nodes
    k = len(tri)
    if k == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    corners = eng.corners[tri]  # object frame
    v0 = corners[:, 0]
    e1 = corners[:, 1] - v0
    e2 = corners[:, 2] - v0
    nrm = np.cross(e1, e2)

    def point(lam: np.ndarray, sel: np.ndarray, g=None, a=None) -> np.ndarray:
        """P(λ) of rays ``sel``: A⁻¹ (f + λ d − g) at t = t̂ − λ."""
        if g is None:
            g, a = track.at(t_hat - lam)
        rhs = f[None, :] + lam[:, None] * d[sel] - g
        return np.linalg.solve(a, rhs[..., None])[..., 0]

    def plane(p: np.ndarray, sel: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->i", nrm[sel], p - v0[sel])

    every = np.arange(k)
    lo, hi = lam_nodes[seg], lam_nodes[seg + 1]
    f_lo = plane(point(lo, every, g_nodes[seg], a_nodes[seg]), every)
    f_hi = plane(point(hi, every, g_nodes[seg + 1], a_nodes[seg + 1]), every)
    lam = lam0.copy()
    lam[f_lo == 0.0] = lo[f_lo == 0.0]
    lam[f_hi == 0.0] = hi[f_hi == 0.0]
    # A chord that hits the triangle crosses its plane, so the curve's ends bracket a root.
    todo = np.flatnonzero((f_lo != 0.0) & (f_hi != 0.0) & (np.sign(f_lo) != np.sign(f_hi)))
    a_, b_, fa, fb = lo[todo], hi[todo], f_lo[todo], f_hi[todo]
    side = np.zeros(len(todo), dtype=np.int8)
    for _ in range(_ROOT_ITERATIONS):
        if todo.size == 0:
            break
        x = (a_ * fb - b_ * fa) / (fb - fa)  # regula falsi (Illinois variant below)
        x = np.where((x > a_) & (x < b_), x, 0.5 * (a_ + b_))
        fx = plane(point(x, todo), todo)
        left = np.sign(fx) == np.sign(fa)
        # Illinois: halve the retained end's value when the same end is kept twice.
        fb = np.where(left & (side == 1), 0.5 * fb, fb)
        fa = np.where(~left & (side == -1), 0.5 * fa, fa)
        a_, fa = np.where(left, x, a_), np.where(left, fx, fa)
        b_, fb = np.where(left, b_, x), np.where(left, fb, fx)
        side = np.where(left, 1, -1).astype(np.int8)
        lam[todo] = x
        done = (fx == 0.0) | (b_ - a_ <= _ROOT_RTOL * np.maximum(1.0, np.abs(x)))
        keep = ~done
        todo, a_, b_, fa, fb, side = todo[keep], a_[keep], b_[keep], fa[keep], fb[keep], side[keep]
    p = point(lam, every)
    rel = p - v0
    # Barycentrics of P in the triangle's plane (2×2 normal equations).
    e11, e12, e22 = (np.einsum("ij,ij->i", x, y) for x, y in ((e1, e1), (e1, e2), (e2, e2)))
    r1, r2 = np.einsum("ij,ij->i", rel, e1), np.einsum("ij,ij->i", rel, e2)
    det = e11 * e22 - e12 * e12
    u = (r1 * e22 - r2 * e12) / det
    v = (r2 * e11 - r1 * e12) / det
    return lam, u, v


# --------------------------------------------------------------------------------------------
# the frame
# --------------------------------------------------------------------------------------------


def trace_rays(
    scene: Any,
    cam: FrameCamera,
    rays: CameraRays,
    backend: str = "embree",
    kinds: dict[int, str] | None = None,
    shade: bool = True,
) -> RayResult:
    """Trace and shade arbitrary rays of one camera event.

    Parameters
    ----------
    scene : Scene
    cam : FrameCamera
        The camera of the frame (``terrell.scene.framing.frame_camera``).
    rays : CameraRays
        From :func:`~terrell.reference.camera_rays` or :func:`~terrell.reference.world_rays`
        (any directions).
    backend : {"embree", "numpy"}
        Ray engine (``terrell.reference.engine``).
    kinds : dict, optional
        Force the method of some objects by index (``"curved"`` for a uniformly moving one,
        to cross-check the two methods).
    shade : bool
        Compute colours (default). Without, ``rgb`` is the background everywhere and
        ``colour_defined`` False (IDs, depth and η only; much faster).

    Returns
    -------
    RayResult
    """
    n = len(rays.world_dirs)
    lam_near = rays.near_distance(float(cam.near))
    per_object: list[_ObjectHits] = []
    used_kinds = []
    for i, obj in enumerate(scene.objects):
        kind = (kinds or {}).get(i, object_kind(obj))
        used_kinds.append(kind)
        if kind == "rest":
            per_object.append(_trace_rest(obj, rays, lam_near, backend))
        else:
            per_object.append(_trace_curved(obj, rays, lam_near, backend, cam))
    lam_all = np.stack([o.lam for o in per_object]) if per_object else np.full((1, n), np.inf)
    winner = np.argmin(lam_all, axis=0)
    depth = lam_all[winner, np.arange(n)]
    hit = np.isfinite(depth)
    object_ids = np.where(hit, winner, -1).astype(np.int32)
    triangle_ids = np.full(n, -1, np.int32)
    eta = np.full(n, np.nan)
    rgb = np.zeros((n, 3))
    rgb[~hit] = np.asarray(scene.image.background, dtype=np.float64)
    defined = np.zeros(n, dtype=bool)
    beta_c = np.asarray(cam.velocity, dtype=np.float64)
    for i, (obj, oh) in enumerate(zip(scene.objects, per_object, strict=True)):
        sel = np.flatnonzero(object_ids == i)
        if sel.size == 0:
            continue
        tri = oh.hits.triangle[sel]
        triangle_ids[sel] = tri
        eta[sel] = oh.eta[sel]
        if not shade:
            continue
        u, v = oh.hits.u[sel], oh.hits.v[sel]
        nrm_local = np.asarray(obj.mesh.normals, dtype=np.float64)[
            np.asarray(obj.mesh.triangles)[tri]
        ]
        normal = (
            (1.0 - u - v)[:, None] * nrm_local[:, 0]
            + u[:, None] * nrm_local[:, 1]
            + v[:, None] * nrm_local[:, 2]
        )
        lam = depth[sel]
        t_e = float(cam.time) - lam
        motion = getattr(obj, "motion", None)
        tau = t_e if motion is None else np.asarray(motion.proper_time(t_e)).reshape(-1)
        emission = emission_strength(obj.material, tau)
        d = rays.world_dirs[sel]
        if used_kinds[i] == "rest":
            _, vel, rot = _rest_placement(obj)
            normal = normal @ rot.T
            if not np.any(vel):
                rgb[sel] = shade_static(normal, d, eta[sel], emission, obj.material, scene.lights)
                defined[sel] = True
                continue
            vel = np.broadcast_to(vel, (len(sel), 3))
        else:
            vel = oh.velocity[sel]
            normal = np.einsum("nij,nj->ni", oh.rotation[sel], normal)
        colour = shade_moving(
            lam[:, None] * d, beta_c, vel, normal, emission, obj.material, scene.lights
        )
        if colour is not None:
            rgb[sel] = colour
            defined[sel] = True
    return RayResult(rgb, object_ids, triangle_ids, depth, eta, defined, rays)


def trace(
    scene: Any,
    time: float | None = None,
    size: tuple[int, int] | None = None,
    backend: str = "embree",
    shade: bool = True,
) -> ReferenceImage:
    """Ray-trace one frame of a scene at every pixel centre.

    Parameters
    ----------
    scene : Scene
    time : float, optional
        World time t̂ of the frame (default ``scene.camera.time``).
    size : (int, int), optional
        (width, height), overriding the scene's image size.
    backend : {"embree", "numpy"}
        Ray engine (``terrell.reference.engine``); ``"numpy"`` is brute force, for tiny meshes.
    shade : bool
        Compute colours (default); without, only IDs, depth and η (``image`` is the
        background).

    Returns
    -------
    ReferenceImage
    """
    cam = frame_camera(scene, time, size)
    rays = camera_rays(cam)
    res = trace_rays(scene, cam, rays, backend, shade=shade)
    h, w = cam.height, cam.width
    return ReferenceImage(
        image=res.rgb.reshape(h, w, 3),
        object_ids=res.object_ids.reshape(h, w),
        triangle_ids=res.triangle_ids.reshape(h, w),
        depth=res.depth.reshape(h, w),
        eta=res.eta.reshape(h, w),
        colour_defined=res.colour_defined.reshape(h, w),
        camera=cam,
        kinds=[object_kind(o) for o in scene.objects],
    )
