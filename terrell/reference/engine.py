"""Ray–triangle intersection for the reference tracer: Embree for speed, float64 for accuracy.

:class:`MeshIntersector` finds, for many rays at once, the first triangle of one static mesh
that each ray hits. Two back ends give the same answers:

* ``"embree"`` (default) — Intel Embree 4 through the ``embreex`` bindings: a BVH built once
  per mesh, traversed in float32. To keep float32 harmless, the mesh is stored relative to
  the centre of its bounding sphere and every ray is started where it enters that sphere.
* ``"numpy"`` — brute force over every triangle, in chunks; for tests and tiny meshes.

Whichever back end picks the triangle, the hit itself (distance and barycentric coordinates)
is then recomputed in float64 with the Möller–Trumbore formulas, so the distances do not
carry float32 rounding. Triangles are two-sided (no culling), as the rasterizer draws them.
Near a shared edge float32 may pick either neighbour; both are the same surface there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Hits", "MeshIntersector", "ray_triangle", "BACKENDS"]

BACKENDS = ("embree", "numpy")

#: Rays × triangles per chunk of the brute-force back end.
_NUMPY_CHUNK = 2_000_000


@dataclass
class Hits:
    """First hits of ``k`` rays.

    Attributes
    ----------
    distance : (k,) float64
        Ray parameter of the hit (in units of the direction's length); ``inf`` for a miss.
    triangle : (k,) int64
        Index of the hit triangle, -1 for a miss.
    u, v : (k,) float64
        Barycentric coordinates of the hit: point = (1 − u − v) V0 + u V1 + v V2 (0 on a miss).
    """

    distance: np.ndarray
    triangle: np.ndarray
    u: np.ndarray
    v: np.ndarray

    @classmethod
    def empty(cls, k: int) -> Hits:
        """``k`` rays that hit nothing (t = inf, triangle −1)."""
        return cls(np.full(k, np.inf), np.full(k, -1, np.int64), np.zeros(k), np.zeros(k))

    @property
    def hit(self) -> np.ndarray:
        """(k,) bool: whether each ray hit."""
        return self.triangle >= 0


def ray_triangle(
    origins: np.ndarray, directions: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Möller–Trumbore ray–plane intersection in float64, without the inside test.

    Parameters
    ----------
    origins, directions : (k, 3) float
        Rays (directions need not be unit).
    v0, v1, v2 : (k, 3) float
        One triangle per ray.

    Returns
    -------
    t : (k,) float
        Ray parameter where the ray meets the triangle's plane (``inf`` when parallel).
    u, v : (k,) float
        Barycentric coordinates of that point (inside the triangle iff u, v >= 0, u + v <= 1).
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    e1 = v1 - v0
    e2 = v2 - v0
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    s = o - v0
    q = np.cross(s, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(det != 0.0, 1.0 / np.where(det != 0.0, det, 1.0), np.nan)
        u = np.einsum("ij,ij->i", s, p) * inv
        v = np.einsum("ij,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
    bad = ~np.isfinite(t)
    return np.where(bad, np.inf, t), np.where(bad, 0.0, u), np.where(bad, 0.0, v)


class MeshIntersector:
    """First-hit queries against one static triangle mesh.

    Parameters
    ----------
    vertices : (n, 3) float
        Vertex positions (any frame; the rays must be given in the same one).
    triangles : (m, 3) int
        Vertex indices of each triangle.
    backend : {"embree", "numpy"}
        See the module docstring.
    """

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray, backend: str = "embree"):
        if backend not in BACKENDS:
            choices = ", ".join(BACKENDS)
            raise ValueError(f"unknown backend {backend!r} (expected one of: {choices})")
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        self.triangles = np.ascontiguousarray(triangles, dtype=np.int64)
        self.backend = backend
        self.corners = self.vertices[self.triangles]  # (m, 3, 3)
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.centre = 0.5 * (lo + hi)
        self.radius = float(np.linalg.norm(self.vertices - self.centre, axis=1).max())
        self._embree = None
        if backend == "embree":
            self._embree = self._build_embree()

    def _build_embree(self):
        try:
            from embreex import mesh_construction, rtcore_scene
        except ImportError as exc:  # pragma: no cover - embreex is a dependency
            raise ImportError(
                "the reference tracer needs embreex (pip install 'embreex>=4.3,<5'), or "
                "use backend='numpy' for small meshes"
            ) from exc
        scene = rtcore_scene.EmbreeScene()
        local = np.ascontiguousarray(self.vertices - self.centre, dtype=np.float32)
        mesh_construction.TriangleMesh(scene, local, self.triangles.astype(np.int32))
        return scene

    def intersect(
        self,
        origins: np.ndarray,
        directions: np.ndarray,
        t_min: np.ndarray | float = 0.0,
        t_max: np.ndarray | float = np.inf,
    ) -> Hits:
        """First hit of each ray with ``t_min < t <= t_max``.

        Parameters
        ----------
        origins : (k, 3) float
        directions : (k, 3) float
            Unit directions (the distances returned are then lengths).
        t_min, t_max : float or (k,) float
            Range of the ray parameter searched.

        Returns
        -------
        Hits
        """
        o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        k = len(o)
        t_min = np.broadcast_to(np.asarray(t_min, dtype=np.float64), (k,))
        t_max = np.broadcast_to(np.asarray(t_max, dtype=np.float64), (k,))
        out = Hits.empty(k)
        if k == 0:
            return out
        # Clip every ray to the mesh's bounding sphere (a small margin covers rounding).
        oc = o - self.centre
        b = np.einsum("ij,ij->i", oc, d)
        r = self.radius * (1.0 + 1e-6) + 1e-9
        disc = b * b - (np.einsum("ij,ij->i", oc, oc) - r * r)
        root = np.sqrt(np.maximum(disc, 0.0))
        s0 = np.maximum(t_min, -b - root)
        s1 = np.minimum(t_max, -b + root)
        live = np.flatnonzero((disc >= 0.0) & (s1 >= s0))
        if live.size == 0:
            return out
        if self.backend == "embree":
            tri = self._embree_candidates(oc[live], d[live], s0[live], s1[live])
        else:
            tri = self._numpy_candidates(o[live], d[live], s0[live], s1[live])
        got = tri >= 0
        idx, tri = live[got], tri[got]
        c = self.corners[tri]
        t, u, v = ray_triangle(o[idx], d[idx], c[:, 0], c[:, 1], c[:, 2])
        ok = np.isfinite(t)
        idx, tri, t, u, v = idx[ok], tri[ok], t[ok], u[ok], v[ok]
        out.distance[idx] = t
        out.triangle[idx] = tri
        out.u[idx] = u
        out.v[idx] = v
        return out

    def _embree_candidates(
        self, oc: np.ndarray, d: np.ndarray, s0: np.ndarray, s1: np.ndarray
    ) -> np.ndarray:
        start = np.ascontiguousarray(oc + s0[:, None] * d, dtype=np.float32)
        dirs = np.ascontiguousarray(d, dtype=np.float32)
        far = np.ascontiguousarray(np.minimum(s1 - s0, 3.0e38), dtype=np.float32)
        res = self._embree.run(start, dirs, dists=far, output=1)
        return res["primID"].astype(np.int64)

    def _numpy_candidates(
        self, o: np.ndarray, d: np.ndarray, s0: np.ndarray, s1: np.ndarray
    ) -> np.ndarray:
        m = len(self.triangles)
        v0, v1, v2 = (self.corners[:, i] for i in range(3))
        best_t = np.full(len(o), np.inf)
        best = np.full(len(o), -1, np.int64)
        step = max(1, _NUMPY_CHUNK // m)
        for a in range(0, len(o), step):
            sl = slice(a, a + step)
            n = len(o[sl])
            oo = np.repeat(o[sl], m, axis=0)
            dd = np.repeat(d[sl], m, axis=0)
            t, u, v = ray_triangle(
                oo, dd, np.tile(v0, (n, 1)), np.tile(v1, (n, 1)), np.tile(v2, (n, 1))
            )
            t = t.reshape(n, m)
            inside = (u.reshape(n, m) >= 0) & (v.reshape(n, m) >= 0)
            inside &= (u + v).reshape(n, m) <= 1.0
            inside &= (t >= s0[sl, None]) & (t <= s1[sl, None])
            t = np.where(inside, t, np.inf)
            j = np.argmin(t, axis=1)
            tj = t[np.arange(n), j]
            best_t[sl] = tj
            best[sl] = np.where(np.isfinite(tj), j, -1)
        return best
