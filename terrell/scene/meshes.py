"""Triangle meshes: the paper's built-in objects and user mesh files.

Every mesh lives in its **object frame** (the object's rest frame, PAPER.md §1) with the object
origin at the coordinate origin, y up, triangles wound counter-clockwise seen from outside
(right-handed, so the geometric normal ``(b - a) x (c - a)`` points outwards) and unit vertex
normals. The renderer uploads the arrays as they are: positions ``(n, 3) float32``, normals
``(n, 3) float32`` and triangle indices ``(m, 3) uint32``.

Built-in shapes (the objects of the paper's tables 1 and 2, see ``docs/meshes.md``):

- :func:`cube` -- 12 triangles;
- :func:`uv_sphere` -- 1,520 triangles for 40 slices x 20 stacks;
- :func:`grid` -- the "grid pattern", 40,000 triangles of thin line strips;
- :func:`train` -- a procedural 10-car train, 477,640 triangles for 10 cars.

:func:`load_mesh` reads OBJ, glTF/GLB, PLY, STL and OFF files through trimesh. Problems with a
file are reported as :class:`MeshError` with a one-line reason.

This module does not touch OpenGL.
"""

from __future__ import annotations

import contextlib
import functools
import io
import logging
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import TerrellError
from ..physics.motion import spin_speed_points
from ..physics.vertex_speed import extreme_vertices
from .mesh_colours import combine_pieces, piece_colours

__all__ = [
    "BUILTIN_SHAPES",
    "Mesh",
    "MeshError",
    "SUPPORTED_EXTENSIONS",
    "builtin_mesh",
    "cube",
    "grid",
    "load_mesh",
    "train",
    "uv_sphere",
]

#: Names accepted by :func:`builtin_mesh`, in the order of the paper's table 1.
BUILTIN_SHAPES: tuple[str, ...] = ("cube", "sphere", "grid", "train")

#: File extensions :func:`load_mesh` reads (lower case, with the dot).
SUPPORTED_EXTENSIONS: tuple[str, ...] = (".obj", ".gltf", ".glb", ".ply", ".stl", ".off")

_FORMAT_NAMES = {
    ".obj": "OBJ",
    ".gltf": "glTF",
    ".glb": "GLB",
    ".ply": "PLY",
    ".stl": "STL",
    ".off": "OFF",
}


class MeshError(TerrellError, ValueError):
    """A mesh (file or arrays) cannot be used.

    ``str(err)`` is a one-line reason such as ``"cannot read mesh: file not found"``; the file,
    when there is one, is kept in ``err.path`` so that callers can prefix it.

    Parameters
    ----------
    reason : str
        What is wrong, one line.
    path : str or os.PathLike, optional
        The mesh file concerned.
    """

    def __init__(self, reason: str, path: str | os.PathLike | None = None):
        self.reason = " ".join(str(reason).split())
        self.path = None if path is None else str(path)
        super().__init__(self.reason)


# ---------------------------------------------------------------------------------------------
# The mesh container
# ---------------------------------------------------------------------------------------------


def _readonly(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class Mesh:
    """An indexed triangle mesh in its object frame.

    The constructor copies and converts the arrays, normalises the normals and makes the stored
    arrays read-only, so a ``Mesh`` can be shared (the built-ins are cached).

    Parameters
    ----------
    positions : (n, 3) float32
        Vertex positions in the object frame (the object's rest frame); the coordinate origin
        is the object origin. y is up.
    normals : (n, 3) float32
        Unit vertex normals (normalised on construction).
    triangles : (m, 3) uint32
        Vertex indices, counter-clockwise seen from outside (right-handed, outward normals).
    name : str
        A label for messages and statistics.
    colors : (n, 3) float32 or None
        The mesh's own linear RGB albedo per vertex, in [0, 1] (vertex colours times its
        material's colour factor; :mod:`terrell.scene.mesh_colours`).
    uvs : (n, 3) float32 or None
        (u, v, layer) per vertex: texture coordinates with v counted down the image from its
        top row, and 1 + the index of the ``texture`` layer the vertex samples (0: none; 1 for
        a single image; a material texture given in the scene file covers every vertex).
    texture : (h, w, 4) or (layers, h, w, 4) uint8 or None
        The mesh's base-colour image, sRGB-encoded RGBA, rows from the top; a stack of them
        when its parts have their own (:mod:`terrell.scene.mesh_colours`).

    Raises
    ------
    MeshError
        If the shapes do not match, there are no triangles, an index is out of range, or a
        position or normal is not finite (or a normal has zero length).
    """

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    name: str = ""
    colors: np.ndarray | None = None
    uvs: np.ndarray | None = None
    texture: np.ndarray | None = None

    def __post_init__(self) -> None:
        with np.errstate(over="ignore", invalid="ignore"):  # beyond float32: inf, refused below
            positions = np.array(self.positions, dtype=np.float32, order="C", copy=True)
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise MeshError(f"mesh positions must have shape (n, 3), got {positions.shape}")
        if not np.all(np.isfinite(positions)):
            raise MeshError("mesh has non-finite vertex positions (or beyond float32's 3.4e38)")
        normals = np.asarray(self.normals, dtype=np.float64)
        if normals.shape != positions.shape:
            raise MeshError(f"mesh normals must have shape {positions.shape}, got {normals.shape}")
        with np.errstate(invalid="ignore", over="ignore"):
            lengths = np.linalg.norm(normals, axis=1)
        if not np.all(np.isfinite(lengths)) or np.any(lengths <= 1e-30):
            raise MeshError("mesh has non-finite or zero-length vertex normals")
        normals = np.ascontiguousarray(normals / lengths[:, None], dtype=np.float32)
        triangles = np.asarray(self.triangles)
        if triangles.size == 0:
            raise MeshError("mesh has no triangles")
        if triangles.ndim != 2 or triangles.shape[1] != 3:
            raise MeshError(f"mesh triangles must have shape (m, 3), got {triangles.shape}")
        if not np.issubdtype(triangles.dtype, np.integer):
            raise MeshError(f"mesh triangle indices must be integers, got {triangles.dtype}")
        if int(triangles.min()) < 0 or int(triangles.max()) >= len(positions):
            raise MeshError("mesh has triangle indices out of range")
        triangles = np.array(triangles, dtype=np.uint32, order="C", copy=True)
        object.__setattr__(self, "positions", _readonly(positions))
        object.__setattr__(self, "normals", _readonly(normals))
        object.__setattr__(self, "triangles", _readonly(triangles))
        object.__setattr__(self, "name", str(self.name))
        self._check_colours(len(positions))

    def _check_colours(self, n: int) -> None:
        if self.colors is not None:
            colors = np.array(self.colors, dtype=np.float32, order="C", copy=True)
            if colors.shape != (n, 3) or not np.all(np.isfinite(colors)):
                raise MeshError(f"mesh colors must be finite with shape ({n}, 3)")
            object.__setattr__(self, "colors", _readonly(np.clip(colors, 0.0, 1.0)))
        if self.texture is not None and self.uvs is None:
            raise MeshError("a mesh texture needs uvs")
        if self.uvs is not None:
            uvs = np.array(self.uvs, dtype=np.float32, order="C", copy=True)
            if uvs.shape != (n, 3) or not np.all(np.isfinite(uvs)):
                raise MeshError(f"mesh uvs must be finite (u, v, layer) with shape ({n}, 3)")
            object.__setattr__(self, "uvs", _readonly(uvs))
        if self.texture is not None:
            texture = np.array(self.texture, dtype=np.uint8, order="C", copy=True)
            if texture.ndim not in (3, 4) or texture.shape[-1] != 4 or min(texture.shape) < 1:
                raise MeshError("a mesh texture must be an (h, w, 4) RGBA image or a stack of them")
            layers = 1 if texture.ndim == 3 else texture.shape[0]
            layer = self.uvs[:, 2]
            if layer.min() < 0.0 or layer.max() > layers or np.any(layer != np.round(layer)):
                raise MeshError(f"mesh uvs' third component must be 0 or a layer 1..{layers}")
            object.__setattr__(self, "texture", _readonly(texture))

    @property
    def has_colours(self) -> bool:
        """Whether the mesh carries its own colours (vertex colours or a texture)."""
        return self.colors is not None or self.texture is not None

    def __repr__(self) -> str:
        return (
            f"Mesh(name={self.name!r}, n_vertices={self.n_vertices}, "
            f"n_triangles={self.n_triangles})"
        )

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``n``."""
        return int(self.positions.shape[0])

    @property
    def n_triangles(self) -> int:
        """Number of triangles ``m``."""
        return int(self.triangles.shape[0])

    @cached_property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box ``(2, 3) float64``: row 0 the minimum, row 1 the maximum."""
        box = np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])
        return _readonly(box.astype(np.float64))

    @cached_property
    def outer_vertices(self) -> np.ndarray:
        """The vertices a speed check evaluates (``(m, 3) float64``, m <= 538): the outermost
        along 13 axes and a sample of the rest (terrell.physics.vertex_speed.extreme_vertices)."""
        return _readonly(extreme_vertices(self.positions))

    def spin_points(self, axis) -> np.ndarray:
        """The vertices at which a spin about the object-frame ``axis`` moves the mesh fastest
        (:func:`terrell.physics.motion.spin_speed_points`), kept per axis with the mesh."""
        key = tuple(float(c) for c in np.asarray(axis, dtype=np.float64))
        cache = self.__dict__.setdefault("_spin_points", {})
        if key not in cache:
            cache[key] = _readonly(spin_speed_points(self.positions, np.asarray(key)))
        return cache[key]

    def scaled(self, factor: float) -> Mesh:
        """Return the mesh scaled uniformly about the object origin.

        Parameters
        ----------
        factor : float
            Positive, finite scale factor. Normals and winding are unchanged.

        Returns
        -------
        Mesh
            A new mesh with ``positions * factor``.
        """
        factor = float(factor)
        if not (np.isfinite(factor) and factor > 0.0):
            raise ValueError(f"scale factor must be positive and finite, got {factor}")
        positions = self.positions.astype(np.float64) * factor
        return Mesh(
            positions, self.normals, self.triangles, self.name, self.colors, self.uvs, self.texture
        )


# ---------------------------------------------------------------------------------------------
# Internal geometry helpers (float64, int64) used to build the procedural shapes
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Geom:
    """Unvalidated float64 geometry: positions (n, 3), normals (n, 3), triangles (m, 3) int64."""

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray

    def transformed(
        self, matrix: np.ndarray | None = None, offset: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> _Geom:
        """Apply ``x -> matrix @ x + offset`` with an orthogonal ``matrix`` (3, 3)."""
        m = np.eye(3) if matrix is None else np.asarray(matrix, dtype=np.float64)
        positions = self.positions @ m.T + np.asarray(offset, dtype=np.float64)
        normals = self.normals @ m.T
        triangles = self.triangles
        if np.linalg.det(m) < 0.0:
            triangles = triangles[:, [0, 2, 1]]
        return _Geom(positions, normals, triangles)

    def translated(self, offset: Sequence[float]) -> _Geom:
        """Return the geometry moved by ``offset`` (3,)."""
        return _Geom(self.positions + np.asarray(offset, float), self.normals, self.triangles)


def _concat(geoms: Sequence[_Geom]) -> _Geom:
    """Concatenate geometries into one (indices shifted)."""
    offsets = np.cumsum([0] + [len(g.positions) for g in geoms[:-1]])
    return _Geom(
        np.concatenate([g.positions for g in geoms]),
        np.concatenate([g.normals for g in geoms]),
        np.concatenate([g.triangles + o for g, o in zip(geoms, offsets, strict=True)]),
    )


def _tiled(geom: _Geom, offsets: np.ndarray) -> _Geom:
    """Copies of ``geom`` translated by each row of ``offsets`` (k, 3), vectorised."""
    offsets = np.asarray(offsets, dtype=np.float64).reshape(-1, 3)
    k, n = len(offsets), len(geom.positions)
    positions = (geom.positions[None, :, :] + offsets[:, None, :]).reshape(-1, 3)
    normals = np.broadcast_to(geom.normals, (k, n, 3)).reshape(-1, 3)
    shift = (np.arange(k, dtype=np.int64) * n)[:, None, None]
    triangles = (geom.triangles[None, :, :] + shift).reshape(-1, 3)
    return _Geom(positions, normals, triangles)


_MIRROR_Z = np.diag([1.0, 1.0, -1.0])


def _vertex_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (n, 3), unit length, from faces sharing each vertex."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    n = len(positions)
    flat = triangles.reshape(-1)
    acc = np.stack(
        [np.bincount(flat, weights=np.repeat(face[:, k], 3), minlength=n) for k in range(3)],
        axis=1,
    )
    return acc / np.linalg.norm(acc, axis=1, keepdims=True)


def _grid_triangles(rows: int, cols: int, wrap: bool) -> np.ndarray:
    """Two triangles per quad of a ``rows x cols`` vertex grid (row-major); (m, 3) int64."""
    r = np.arange(rows - 1, dtype=np.int64)[:, None]
    c = np.arange(cols if wrap else cols - 1, dtype=np.int64)[None, :]
    c1 = (c + 1) % cols
    a, b, cc, d = r * cols + c, (r + 1) * cols + c, (r + 1) * cols + c1, r * cols + c1
    quads = np.stack([np.stack([a, b, cc], -1), np.stack([a, cc, d], -1)], axis=2)
    return quads.reshape(-1, 3)


@dataclass(frozen=True, eq=False)
class _Sheet:
    """A smoothing group: a grid of rows (R, C, 3), optionally wrapped and closed by pole fans.

    ``start`` / ``end`` are pole points (3,) joined by a triangle fan to the first / last row.
    """

    rows: np.ndarray
    wrap: bool = False
    start: np.ndarray | None = None
    end: np.ndarray | None = None

    def build(self) -> tuple[np.ndarray, np.ndarray]:
        rows = np.asarray(self.rows, dtype=np.float64)
        n_rows, n_cols = rows.shape[:2]
        points = [rows.reshape(-1, 3)]
        tris = [_grid_triangles(n_rows, n_cols, self.wrap)] if n_rows > 1 else []
        cols = np.arange(n_cols if self.wrap else n_cols - 1, dtype=np.int64)
        nxt = (cols + 1) % n_cols
        count = n_rows * n_cols
        if self.start is not None:
            points.append(np.asarray(self.start, dtype=np.float64).reshape(1, 3))
            tris.append(np.stack([np.full_like(cols, count), cols, nxt], axis=1))
            count += 1
        if self.end is not None:
            points.append(np.asarray(self.end, dtype=np.float64).reshape(1, 3))
            last = (n_rows - 1) * n_cols
            tris.append(np.stack([last + cols, np.full_like(cols, count), last + nxt], axis=1))
        return np.concatenate(points), np.concatenate(tris)


def _signed_volume(positions: np.ndarray, triangles: np.ndarray) -> float:
    """Enclosed volume by the divergence theorem (positive for outward winding)."""
    p = positions - positions.mean(axis=0)
    a, b, c = (p[triangles[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def _solid(sheets: Sequence[_Sheet]) -> _Geom:
    """Assemble sheets that together bound a closed solid, wound outwards.

    The sheets' boundaries must coincide exactly (bitwise equal points). Sheets are flipped so
    that every shared edge is traversed in opposite directions, then the whole part is flipped
    if its enclosed volume is negative. Normals are smooth within a sheet and sharp between
    sheets.
    """
    built = [s.build() for s in sheets]
    offsets = np.cumsum([0] + [len(p) for p, _ in built[:-1]])
    positions = np.concatenate([p for p, _ in built])
    triangles = np.concatenate([t + o for (_, t), o in zip(built, offsets, strict=True)])
    sheet_of = np.repeat(np.arange(len(built)), [len(t) for _, t in built])

    # Weld coincident points (+0.0 turns -0.0 into 0.0) and pair up the edges.
    _, weld = np.unique(positions + 0.0, axis=0, return_inverse=True)
    welded = weld.reshape(-1)[triangles]
    edges = welded[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)
    lo, hi = edges.min(axis=1), edges.max(axis=1)
    forward = edges[:, 0] < edges[:, 1]
    order = np.argsort(lo * (int(weld.max()) + 1) + hi, kind="stable")
    key = (lo * (int(weld.max()) + 1) + hi)[order]
    if len(key) % 2 or np.any(key[0::2] != key[1::2]) or np.any(key[2::2] == key[1:-1:2]):
        raise AssertionError("internal error: procedural part is not a closed 2-manifold")
    edge_sheet = np.repeat(sheet_of, 3)[order].reshape(-1, 2)
    edge_forward = forward[order].reshape(-1, 2)
    same_dir = edge_forward[:, 0] == edge_forward[:, 1]
    inner = edge_sheet[:, 0] == edge_sheet[:, 1]
    if np.any(same_dir & inner):
        raise AssertionError("internal error: inconsistent winding inside a sheet")
    relations = np.unique(
        np.column_stack([edge_sheet[~inner], same_dir[~inner].astype(np.int64)]), axis=0
    )
    flip = np.full(len(built), -1, dtype=np.int64)
    flip[0] = 0
    pending = [0]
    while pending:
        s = pending.pop()
        for a, b, rel in relations[(relations[:, 0] == s) | (relations[:, 1] == s)]:
            other = b if a == s else a
            want = flip[s] ^ rel
            if flip[other] < 0:
                flip[other] = want
                pending.append(int(other))
            elif flip[other] != want:
                raise AssertionError("internal error: non-orientable procedural part")
    if np.any(flip < 0):
        raise AssertionError("internal error: procedural part falls apart")
    flipped = flip[sheet_of].astype(bool)
    triangles[flipped] = triangles[flipped][:, [0, 2, 1]]
    if _signed_volume(positions, triangles) < 0.0:
        triangles = triangles[:, [0, 2, 1]]

    normals = np.empty_like(positions)
    for (points, _), o, s in zip(built, offsets, range(len(built)), strict=True):
        local = triangles[sheet_of == s] - o
        normals[o : o + len(points)] = _vertex_normals(points, local)
    return _Geom(positions, normals, triangles)


def _frame(axis: Sequence[float], ref: Sequence[float]) -> tuple[np.ndarray, ...]:
    """Orthonormal (axis, e1, e2) with e1 in the plane of ``axis`` and ``ref``."""
    u = np.asarray(axis, dtype=np.float64)
    u = u / np.linalg.norm(u)
    e1 = np.asarray(ref, dtype=np.float64) - np.dot(ref, u) * u
    e1 = e1 / np.linalg.norm(e1)
    return u, e1, np.cross(u, e1)


def _lathe(
    runs: Sequence[Sequence[tuple[float, float]]],
    segments: int,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    axis: Sequence[float] = (0.0, 1.0, 0.0),
    ref: Sequence[float] = (1.0, 0.0, 0.0),
) -> _Geom:
    """Closed surface of revolution.

    ``runs`` are smooth pieces of the meridian, each a list of ``(radius, height)`` points;
    consecutive runs share their end points (sharp creases). The first point of the first run
    and the last point of the last run lie on the axis (radius 0). ``segments`` points per ring,
    starting in the ``ref`` direction.
    """
    u, e1, e2 = _frame(axis, ref)
    o = np.asarray(origin, dtype=np.float64)
    phi = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    sheets = []
    previous = None
    for run in runs:
        pts = np.array(run, dtype=np.float64)
        if previous is not None:
            if not np.allclose(pts[0], previous, rtol=0.0, atol=1e-9):
                raise AssertionError("internal error: lathe runs do not join")
            pts[0] = previous  # bitwise equal, so that the runs share their rims
        previous = pts[-1].copy()
        start = end = None
        if pts[0, 0] == 0.0:
            start, pts = o + pts[0, 1] * u, pts[1:]
        if pts[-1, 0] == 0.0:
            end, pts = o + pts[-1, 1] * u, pts[:-1]
        rows = o + pts[:, 1, None, None] * u + pts[:, 0, None, None] * ring[None, :, :]
        sheets.append(_Sheet(rows, wrap=True, start=start, end=end))
    return _solid(sheets)


def _cylinder(
    radius: float,
    start: Sequence[float],
    end: Sequence[float],
    segments: int,
    ref: Sequence[float] = (0.0, 1.0, 0.0),
) -> _Geom:
    """Closed cylinder from ``start`` to ``end`` (flat caps, sharp rims)."""
    s, e = np.asarray(start, float), np.asarray(end, float)
    length = float(np.linalg.norm(e - s))
    runs = [[(0.0, 0.0), (radius, 0.0)], [(radius, 0.0), (radius, length)]]
    runs.append([(radius, length), (0.0, length)])
    return _lathe(runs, segments, origin=s, axis=e - s, ref=ref)


def _box(lo: Sequence[float], hi: Sequence[float]) -> _Geom:
    """Axis-aligned box with flat faces: 24 vertices, 12 triangles."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    xs, ys, zs = np.meshgrid(*np.stack([lo, hi], axis=1), indexing="ij")
    corner = np.stack([xs, ys, zs], axis=-1)  # (2, 2, 2, 3), corner[i, j, k]
    faces = [
        corner[0],
        corner[1],
        corner[:, 0],
        corner[:, 1],
        corner[:, :, 0],
        corner[:, :, 1],
    ]
    return _solid([_Sheet(f) for f in faces])


def _rounded_rect(width: float, height: float, radius: float, seg: int) -> np.ndarray:
    """Counter-clockwise rounded rectangle centred at 0: (4 * (seg + 1), 2) points."""
    hw, hh = width / 2.0 - radius, height / 2.0 - radius
    centres = np.array([[hw, hh], [-hw, hh], [-hw, -hh], [hw, -hh]])
    t = np.linspace(0.0, np.pi / 2.0, seg + 1)
    arcs = [
        c + radius * np.column_stack([np.cos(t + q * np.pi / 2), np.sin(t + q * np.pi / 2)])
        for q, c in enumerate(centres)
    ]
    return np.concatenate(arcs)


def _on_wall(loop: np.ndarray, w: float, centre: Sequence[float]) -> np.ndarray:
    """Lift a 2-D loop (k, 2) in the (x, y) wall plane to 3-D at wall offset ``w``: (k, 3)."""
    return np.column_stack(
        [loop[:, 0] + centre[0], loop[:, 1] + centre[1], np.full(len(loop), w + centre[2])]
    )


def _wall_frame(
    outer: np.ndarray, inner: np.ndarray, w0: float, w1: float, centre: Sequence[float]
) -> _Geom:
    """A picture-frame ring between two matching loops, from wall offset w0 to w1."""
    o0, o1 = _on_wall(outer, w0, centre), _on_wall(outer, w1, centre)
    i0, i1 = _on_wall(inner, w0, centre), _on_wall(inner, w1, centre)
    pairs = [(o0, o1), (o1, i1), (i1, i0), (i0, o0)]
    return _solid([_Sheet(np.stack(p), wrap=True) for p in pairs])


def _wall_slab(loop: np.ndarray, w0: float, w1: float, centre: Sequence[float]) -> _Geom:
    """A flat convex slab (panel, pane) from wall offset w0 to w1."""
    l0, l1 = _on_wall(loop, w0, centre), _on_wall(loop, w1, centre)
    return _solid(
        [
            _Sheet(l0[None], wrap=True, start=l0.mean(axis=0)),
            _Sheet(np.stack([l0, l1]), wrap=True),
            _Sheet(l1[None], wrap=True, end=l1.mean(axis=0)),
        ]
    )


def _extrusion(sections: np.ndarray, end_pole: np.ndarray | None = None) -> _Geom:
    """Closed loft through convex sections (R, P, 3), flat caps (or a pole at the far end)."""
    first = sections[0]
    sheets = [
        _Sheet(first[None], wrap=True, start=first.mean(axis=0)),
        _Sheet(sections, wrap=True, end=end_pole),
    ]
    if end_pole is None:
        last = sections[-1]
        sheets.append(_Sheet(last[None], wrap=True, end=last.mean(axis=0)))
    return _solid(sheets)


# ---------------------------------------------------------------------------------------------
# Cube, sphere, grid
# ---------------------------------------------------------------------------------------------


def _check_positive(value: float, what: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ValueError(f"{what} must be positive and finite, got {value}")
    return value


def _to_mesh(geom: _Geom, name: str) -> Mesh:
    return Mesh(geom.positions, geom.normals, geom.triangles, name)


def cube(size: float = 1.0) -> Mesh:
    """Axis-aligned cube centred at the origin.

    Parameters
    ----------
    size : float
        Edge length.

    Returns
    -------
    Mesh
        24 vertices (4 per face, flat normals), 12 triangles; volume ``size**3``.
    """
    return _cube(_check_positive(size, "cube size"))


@functools.lru_cache(maxsize=16)
def _cube(size: float) -> Mesh:
    h = size / 2.0
    return _to_mesh(_box((-h, -h, -h), (h, h, h)), "cube")


def uv_sphere(radius: float = 1.0, slices: int = 40, stacks: int = 20) -> Mesh:
    """Latitude-longitude sphere centred at the origin, poles on the y axis.

    Parameters
    ----------
    radius : float
        Radius; every vertex lies on the sphere.
    slices : int
        Segments around the y axis (>= 3).
    stacks : int
        Segments from pole to pole (>= 2).

    Returns
    -------
    Mesh
        ``2 + slices * (stacks - 1)`` vertices with smooth normals ``position / radius`` and
        ``2 * slices * (stacks - 1)`` triangles (two pole fans plus quads): 1,520 for 40 x 20.
    """
    radius = _check_positive(radius, "sphere radius")
    if int(slices) != slices or slices < 3 or int(stacks) != stacks or stacks < 2:
        raise ValueError(f"sphere needs slices >= 3 and stacks >= 2, got {slices}, {stacks}")
    return _uv_sphere(radius, int(slices), int(stacks))


@functools.lru_cache(maxsize=16)
def _uv_sphere(radius: float, slices: int, stacks: int) -> Mesh:
    theta = np.pi * np.arange(1, stacks) / stacks
    phi = 2.0 * np.pi * np.arange(slices) / slices
    # Direction (sin(theta) cos(phi), cos(theta), -sin(theta) sin(phi)): counter-clockwise seen
    # from +y, so the grid below is wound outwards.
    rows = np.stack(
        [
            np.sin(theta)[:, None] * np.cos(phi)[None, :],
            np.broadcast_to(np.cos(theta)[:, None], (stacks - 1, slices)),
            -np.sin(theta)[:, None] * np.sin(phi)[None, :],
        ],
        axis=-1,
    )
    poles = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    unit, triangles = _Sheet(rows, wrap=True, start=poles[0], end=poles[1]).build()
    return Mesh(unit * radius, unit, triangles, "sphere")


#: Grid design: lines per direction, quads per line, line spacing, line width (unit scale).
GRID_LINES = 100
GRID_QUADS_PER_LINE = 100
GRID_SPACING = 1.0
GRID_LINE_WIDTH = 0.1


def grid(scale: float = 1.0) -> Mesh:
    """The paper's "grid pattern": a flat lattice of thin line strips in the x-z plane.

    100 lines run along x and 100 along z, at ``z`` (respectively ``x``) = -49.5, -48.5, ...,
    49.5; each line is 100 long (from -50 to 50), 0.1 wide and made of 100 quads, so long
    straight lines are cut into short segments. All at y = 0, facing +y (one-sided).

    Parameters
    ----------
    scale : float
        Multiplies every length; the grid spans ``[-50, 50]^2 * scale``.

    Returns
    -------
    Mesh
        40,400 vertices, 200 x 100 x 2 = 40,000 triangles, normals +y.
    """
    return _grid(_check_positive(scale, "grid scale"))


@functools.lru_cache(maxsize=16)
def _grid(scale: float) -> Mesh:
    n, q = GRID_LINES, GRID_QUADS_PER_LINE
    half_len = n * GRID_SPACING / 2.0
    centres = (np.arange(n) - (n - 1) / 2.0) * GRID_SPACING
    along = np.linspace(-half_len, half_len, q + 1)
    across = np.array([-GRID_LINE_WIDTH / 2.0, GRID_LINE_WIDTH / 2.0])
    # Lines along x at z = c: rows over z offset, columns over x.
    a_c, a_w, a_s = np.meshgrid(centres, across, along, indexing="ij")  # (n, 2, q + 1)
    x_lines = np.stack([a_s, np.zeros_like(a_s), a_c + a_w], axis=-1)
    z_lines = np.stack([a_c + a_w, np.zeros_like(a_s), a_s], axis=-1)
    per_line = _grid_triangles(2, q + 1, wrap=False)
    strips = np.concatenate([x_lines, z_lines]).reshape(2 * n, 2 * (q + 1), 3)
    positions = strips.reshape(-1, 3) * scale
    shift = (np.arange(2 * n, dtype=np.int64) * 2 * (q + 1))[:, None, None]
    triangles = (per_line[None] + shift).reshape(-1, 3)
    # Make every triangle face +y: (b - a) x (c - a) must have a positive y component.
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    down = np.cross(b - a, c - a)[:, 1] < 0.0
    triangles[down] = triangles[down][:, [0, 2, 1]]
    normals = np.broadcast_to(np.array([0.0, 1.0, 0.0]), positions.shape)
    return Mesh(positions, normals, triangles, "grid")


# ---------------------------------------------------------------------------------------------
# The train
# ---------------------------------------------------------------------------------------------

#: Car pitch (coupling centre to coupling centre) along x, unit scale.
CAR_PITCH = 20.0
#: Body length, half width and roof height of a car, unit scale.
BODY_LENGTH = 19.0
BODY_HALF_WIDTH = 1.47
ROOF_TOP = 3.85
#: Overall height of a car (top of the roof ventilators), unit scale. The overall width is
#: 3.0: the window and door frames stand 0.03 proud of the body sides.
TRAIN_HEIGHT = 4.0

_FLOOR = 1.10  # underside of the body
_SIDE_LOW, _SIDE_HIGH = 1.35, 3.30  # flat part of the side walls (windows and doors)
_WHEEL_RADIUS = 0.47  # flange tip; the axles run at this height, so wheels touch y = 0
_BOGIE_X = 6.6
_AXLE_HALF_BASE = 1.25
_WHEEL_Z = 0.75

# Resolutions: tuned so that 10 cars give exactly 477,640 triangles (see tests).
_PROFILE_BOTTOM, _PROFILE_CORNER, _PROFILE_SIDE, _PROFILE_ROOF = 7, 8, 12, 28
_BODY_SEGMENTS = 44
_NOSE_BODY_SEGMENTS, _NOSE_SEGMENTS = 42, 24
_WHEEL_SEGMENTS = 48
_SPRING_PER_TURN = 10
_WINDOW_CORNER_SEGMENTS = 4
_SCREEN_HALF_COLUMNS, _SCREEN_ROWS = 14, 19
_BELLOWS_ROWS, _BELLOWS_CORNER = 49, 6


def _body_profile() -> np.ndarray:
    """Closed convex body cross-section (P, 2) as (z, y), counter-clockwise seen from +x."""
    w = BODY_HALF_WIDTH
    r_corner_z, r_corner_y = 0.10, _SIDE_LOW - _FLOOR
    bottom_z = np.linspace(0.0, w - r_corner_z, _PROFILE_BOTTOM)
    bottom = np.column_stack([bottom_z, np.full_like(bottom_z, _FLOOR)])
    s = np.linspace(-np.pi / 2.0, 0.0, _PROFILE_CORNER + 1)[1:]
    corner = np.column_stack(
        [w - r_corner_z + r_corner_z * np.cos(s), _SIDE_LOW + r_corner_y * np.sin(s)]
    )
    side_y = np.linspace(_SIDE_LOW, _SIDE_HIGH, _PROFILE_SIDE + 1)[1:]
    side = np.column_stack([np.full_like(side_y, w), side_y])
    # Superellipse roof |z/w|^4 + |(y - side_high)/b|^4 = 1: vertical at the eaves, flat on top.
    b = ROOF_TOP - _SIDE_HIGH
    t = np.linspace(0.0, np.pi / 2.0, _PROFILE_ROOF + 1)[1:]
    roof = np.column_stack([w * np.sqrt(np.cos(t).clip(0.0)), _SIDE_HIGH + b * np.sqrt(np.sin(t))])
    roof[-1] = (0.0, ROOF_TOP)
    half = np.concatenate([bottom, corner, side, roof])  # from bottom centre to roof centre
    other = half[-2:0:-1] * np.array([-1.0, 1.0])
    return np.concatenate([half, other])


def _sections(profile: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Body sections (len(xs), P, 3) at the given x positions."""
    p = np.broadcast_to(profile, (len(xs), *profile.shape))
    return np.stack([np.broadcast_to(xs[:, None], p.shape[:2]), p[..., 1], p[..., 0]], axis=-1)


def _nose_sections(
    profile: np.ndarray, x0: float, length: float, n: int
) -> tuple[np.ndarray, np.ndarray, Callable[..., np.ndarray]]:
    """Streamlined nose from x0 to x0 + length: sections for angles 0 < a < pi/2 and the tip."""
    centre_y = 1.75

    def section(angle: np.ndarray, cols: np.ndarray | slice = slice(None)) -> np.ndarray:
        angle = np.asarray(angle, dtype=np.float64)
        sy = np.cos(angle)[:, None]
        sz = np.sqrt(np.cos(angle))[:, None]
        prof = profile[cols]
        x = np.broadcast_to((x0 + length * np.sin(angle))[:, None], (len(angle), len(prof)))
        y = centre_y + (prof[None, :, 1] - centre_y) * sy
        z = prof[None, :, 0] * sz
        return np.stack([x, y, z], axis=-1)

    angles = np.pi / 2.0 * np.arange(1, n) / n
    return section(angles), np.array([x0 + length, centre_y, 0.0]), section


def _wheel() -> _Geom:
    """One wheel around the +z axis through the origin; the flange is on the -z side."""
    web_r = np.linspace(0.10, 0.38, 5)
    web_out = 0.06 - 0.025 * np.sin(np.linspace(0.0, np.pi / 2.0, 5))
    web_in = -0.04 - 0.03 * np.sin(np.linspace(0.0, np.pi / 2.0, 5))
    flange_t = np.linspace(0.0, np.pi, 7)
    flange = np.column_stack([0.44 + 0.03 * np.sin(flange_t), -0.055 + 0.015 * np.cos(flange_t)])
    flange[0], flange[3], flange[-1] = (0.44, -0.04), (_WHEEL_RADIUS, -0.055), (0.44, -0.07)
    tread = np.column_stack([np.linspace(0.43, 0.44, 3), np.linspace(0.07, -0.04, 3)])
    runs = [
        [(0.0, 0.11), (0.10, 0.11)],
        [(0.10, 0.11), (0.10, 0.06)],
        list(zip(web_r, web_out, strict=True)),
        [(0.38, 0.035), (0.39, 0.07)],
        [(0.39, 0.07), (0.43, 0.07)],
        [tuple(p) for p in tread],
        [tuple(p) for p in flange],
        [(0.44, -0.07), (0.38, -0.07)],
        list(zip(web_r[::-1], web_in[::-1], strict=True)),
        [(0.10, -0.04), (0.10, -0.11)],
        [(0.10, -0.11), (0.0, -0.11)],
    ]
    # Rings start in the -y direction, so the flange tip's first point is the lowest point.
    return _lathe(runs, _WHEEL_SEGMENTS, axis=(0.0, 0.0, 1.0), ref=(0.0, -1.0, 0.0))


def _spring(centre: Sequence[float], y0: float, y1: float) -> _Geom:
    """Helical coil spring (a swept tube) standing on the x-z point ``centre`` from y0 to y1."""
    coil_r, wire_r, turns, per_turn, around = 0.075, 0.016, 3.5, _SPRING_PER_TURN, 8
    n = int(round(turns * per_turn)) + 1
    t = np.linspace(0.0, 2.0 * np.pi * turns, n)
    pitch = (y1 - y0 - 2.0 * wire_r) / (2.0 * np.pi * turns)
    cx, cz = float(centre[0]), float(centre[1])
    line = np.column_stack(
        [cx + coil_r * np.cos(t), y0 + wire_r + pitch * t, cz + coil_r * np.sin(t)]
    )
    tangent = np.column_stack([-coil_r * np.sin(t), np.full_like(t, pitch), coil_r * np.cos(t)])
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.column_stack([-np.cos(t), np.zeros_like(t), -np.sin(t)])
    binormal = np.cross(tangent, normal)
    psi = 2.0 * np.pi * np.arange(around) / around
    rings = line[:, None, :] + wire_r * (
        np.cos(psi)[None, :, None] * normal[:, None, :]
        + np.sin(psi)[None, :, None] * binormal[:, None, :]
    )
    return _extrusion(rings)


def _mirrored_pair(geom: _Geom) -> _Geom:
    """``geom`` and its mirror image in the plane z = 0."""
    return _concat([geom, geom.transformed(_MIRROR_Z)])


def _bogie() -> _Geom:
    """A two-axle bogie centred at x = 0: wheels, axles, axle boxes, springs, frame."""
    wheel = _wheel()
    parts = []
    for xa in (-_AXLE_HALF_BASE, _AXLE_HALF_BASE):
        hub = (xa, _WHEEL_RADIUS)
        parts.append(_mirrored_pair(wheel.translated((hub[0], hub[1], _WHEEL_Z))))
        parts.append(_cylinder(0.085, (*hub, -0.95), (*hub, 0.95), 32))
        parts.append(_mirrored_pair(_cylinder(0.13, (*hub, 0.85), (*hub, 1.07), 32)))
        parts.append(_mirrored_pair(_spring((xa, 0.96), 0.57, 0.75)))
    parts.append(_mirrored_pair(_box((-1.7, 0.72, 0.89), (1.7, 0.90, 1.03))))
    parts.append(_box((-0.25, 0.70, -0.92), (0.25, 0.88, 0.92)))
    bulge = 0.88 + 0.24 * np.linspace(0.0, 1.0, 7)
    air_spring = [
        [(0.0, 0.88), (0.16, 0.88)],
        list(zip(0.16 + 0.06 * np.sin(np.linspace(0.0, np.pi, 7)), bulge, strict=True)),
        [(0.16, 1.12), (0.16, 1.14)],
        [(0.16, 1.14), (0.0, 1.14)],
    ]
    air_spring[1][0], air_spring[1][-1] = (0.16, 0.88), (0.16, 1.12)
    parts.append(_mirrored_pair(_lathe(air_spring, 32, origin=(0.0, 0.0, 0.96))))
    return _concat(parts)


def _side_fittings(windows: Sequence[float], doors: Sequence[float]) -> _Geom:
    """Window frames, panes and doors on both side walls at the given x centres."""
    wall = (0.0, 0.0, BODY_HALF_WIDTH)
    window_y, door_y = 2.55, (_SIDE_LOW + _SIDE_HIGH) / 2.0 + 0.01
    seg = _WINDOW_CORNER_SEGMENTS
    window = _concat(
        [
            _wall_frame(
                _rounded_rect(1.30, 0.95, 0.15, seg),
                _rounded_rect(1.14, 0.79, 0.07, seg),
                -0.005,
                0.03,
                (0.0, window_y, wall[2]),
            ),
            _wall_slab(_rounded_rect(1.18, 0.83, 0.09, seg), -0.01, 0.008, (0, window_y, wall[2])),
        ]
    )
    door = _concat(
        [
            _wall_frame(
                _rounded_rect(1.16, 1.88, 0.08, seg),
                _rounded_rect(1.00, 1.80, 0.04, seg),
                -0.005,
                0.03,
                (0.0, door_y, wall[2]),
            ),
            _wall_slab(_rounded_rect(0.97, 1.77, 0.03, seg), -0.01, 0.012, (0, door_y, wall[2])),
            _wall_frame(
                _rounded_rect(0.56, 0.70, 0.10, seg),
                _rounded_rect(0.46, 0.60, 0.05, seg),
                0.0,
                0.028,
                (0.0, door_y + 0.45, wall[2]),
            ),
            _wall_slab(
                _rounded_rect(0.48, 0.62, 0.06, seg), 0.002, 0.02, (0, door_y + 0.45, wall[2])
            ),
            _box((0.36, door_y - 0.10, wall[2]), (0.40, door_y + 0.10, wall[2] + 0.03)),
        ]
    )
    one_side = _concat(
        [_tiled(window, [(x, 0.0, 0.0) for x in windows])]
        + ([_tiled(door, [(x, 0.0, 0.0) for x in doors])] if len(doors) else [])
    )
    return _mirrored_pair(one_side)


def _roof_vent(x: float) -> _Geom:
    """Mushroom-shaped roof ventilator on the roof centre line at ``x``, up to y = 4."""
    t = np.linspace(0.0, np.pi / 2.0, 8)
    dome = list(zip(0.34 * np.cos(t), 3.93 + (TRAIN_HEIGHT - 3.93) * np.sin(t), strict=True))
    dome[-1] = (0.0, TRAIN_HEIGHT)
    runs = [
        [(0.0, 3.78), (0.28, 3.78)],
        [(0.28, 3.78), (0.28, 3.90)],
        [(0.28, 3.90), (0.34, 3.90)],
        [(0.34, 3.90), (0.34, 3.93)],
        dome,
    ]
    return _lathe(runs, 32, origin=(x, 0.0, 0.0))


def _air_tank(x0: float, x1: float, z: float) -> _Geom:
    """Cylindrical air reservoir with hemispherical ends, along x under the floor."""
    radius, length = 0.2, x1 - x0
    t = np.linspace(0.0, np.pi / 2.0, 7)
    start = np.column_stack([radius * np.sin(t), radius - radius * np.cos(t)])
    middle = np.column_stack([np.full(3, radius), np.linspace(radius, length - radius, 5)[1:-1]])
    end = np.column_stack([radius * np.cos(t), length - radius + radius * np.sin(t)])
    start[-1], end[-1] = (radius, radius), (0.0, length)  # exact rim and pole
    run = np.concatenate([start, middle, end])
    return _lathe([run], 32, origin=(x0, 0.80, z), axis=(1.0, 0.0, 0.0), ref=(0.0, 1.0, 0.0))


def _underframe() -> _Geom:
    """Equipment boxes and air tanks between the bogies."""
    return _concat(
        [
            _box((-4.4, 0.62, -1.0), (-1.8, 1.12, 1.0)),
            _box((-1.2, 0.55, -0.8), (1.6, 1.12, 0.8)),
            _box((2.2, 0.66, -1.05), (4.4, 1.12, 1.05)),
            _mirrored_pair(_air_tank(-1.0, 1.4, 1.1)),
        ]
    )


def _nose_frames(
    section: Callable[..., np.ndarray], angles: np.ndarray, cols: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Points and outward unit normals (A, C, 3) of the nose surface on an (angle, column) grid."""
    eps = 1e-4
    p = section(angles, cols)
    d_angle = section(angles + eps, cols) - section(angles - eps, cols)
    d_col = section(angles, cols + 1) - section(angles, cols - 1)
    n = np.cross(d_angle, d_col)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    outward = p - np.array([0.0, 1.75, 0.0])
    outward[..., 0] = 1.0
    n *= np.where(np.einsum("...i,...i->...", n, outward) < 0.0, -1.0, 1.0)[..., None]
    return p, n


def _patch_slab(front: np.ndarray, back: np.ndarray) -> _Geom:
    """Closed slab between two matching curved grids (A, C, 3)."""
    sheets = [_Sheet(front), _Sheet(back)]
    for edge in (np.s_[0, :], np.s_[-1, :], np.s_[:, 0], np.s_[:, -1]):
        sheets.append(_Sheet(np.stack([front[edge], back[edge]])))
    return _solid(sheets)


def _car(cab: bool) -> _Geom:
    """One car centred at x = 0 (a cab car has its streamlined nose towards +x)."""
    profile = _body_profile()
    half = BODY_LENGTH / 2.0
    windows = -6.125 + 1.75 * np.arange(8)
    parts = [_tiled(_bogie(), [(-_BOGIE_X, 0, 0), (_BOGIE_X, 0, 0)]), _underframe()]
    if not cab:
        body = _extrusion(_sections(profile, np.linspace(-half, half, _BODY_SEGMENTS + 1)))
        parts += [body, _side_fittings(windows, (-8.2, 8.2))]
        parts += [_roof_vent(x) for x in (-6.0, 0.0, 6.0)]
        return _concat(parts)
    nose_x0 = 6.0
    straight = _sections(profile, np.linspace(-half, nose_x0, _NOSE_BODY_SEGMENTS + 1))
    nose, tip, section = _nose_sections(profile, nose_x0, half - nose_x0, _NOSE_SEGMENTS)
    parts += [_extrusion(np.concatenate([straight, nose]), end_pole=tip)]
    parts += [_side_fittings(windows[:6], (-8.2, 4.5))]
    parts += [_roof_vent(x) for x in (-6.0, 0.0)]
    # Windscreen: a curved pane standing proud of the nose, around the roof centre line.
    top = len(profile) // 2
    cols = np.arange(top - _SCREEN_HALF_COLUMNS, top + _SCREEN_HALF_COLUMNS + 1)
    angles = np.linspace(0.30, 0.80, _SCREEN_ROWS)
    p, n = _nose_frames(section, angles, cols)
    parts.append(_patch_slab(p + 0.035 * n, p - 0.03 * n))
    # Headlights low on the nose, one each side.
    t = np.linspace(0.0, np.pi / 2.0, 6)
    lens = list(zip(0.13 * np.cos(t), 0.03 + 0.04 * np.sin(t), strict=True))
    lens[-1] = (0.0, 0.07)
    light = [[(0.0, -0.06), (0.13, -0.06)], [(0.13, -0.06), (0.13, 0.03)], lens]
    for col in (20, len(profile) - 20):
        p, n = _nose_frames(section, np.array([1.15]), np.array([col]))
        parts.append(_lathe(light, 32, origin=p[0, 0], axis=n[0, 0], ref=(0.0, 1.0, 0.0)))
    return _concat(parts)


def _coupling() -> _Geom:
    """Gangway bellows, drawbar and coupler head between two cars, centred at x = 0."""
    gap = CAR_PITCH - BODY_LENGTH
    xs = np.linspace(-gap / 2.0 - 0.02, gap / 2.0 + 0.02, _BELLOWS_ROWS)
    ribs = 0.05 * (1.0 - np.cos(2.0 * np.pi * 8 * (xs - xs[0]) / (xs[-1] - xs[0]))) / 2.0
    loops = np.stack(
        [_rounded_rect(1.3 + 2 * d, 2.2 + 2 * d, 0.25 + d, _BELLOWS_CORNER) for d in ribs]
    )
    sections = np.stack(
        [np.broadcast_to(xs[:, None], loops.shape[:2]), 2.45 + loops[..., 1], loops[..., 0]],
        axis=-1,
    )
    return _concat(
        [
            _extrusion(sections),
            _cylinder(0.09, (-gap / 2.0 - 0.12, 1.20, 0.0), (gap / 2.0 + 0.12, 1.20, 0.0), 32),
            _box((-0.15, 1.07, -0.2), (0.15, 1.33, 0.2)),
        ]
    )


def _tail_coupler() -> _Geom:
    """Coupler stub at the rear end (-x) of the last car, in that car's coordinates."""
    half = BODY_LENGTH / 2.0
    return _concat(
        [
            _cylinder(0.09, (-half + 0.12, 1.20, 0.0), (-half - 0.35, 1.20, 0.0), 32),
            _box((-half - 0.50, 1.07, -0.2), (-half - 0.30, 1.33, 0.2)),
        ]
    )


def train(scale: float = 1.0, cars: int = 10) -> Mesh:
    """The paper's train: ``cars`` coupled cars along the x axis, procedural and deterministic.

    The first car (at +x, the direction of motion) has a streamlined cab nose; the train is
    centred on the origin in x and z, y is up and the wheels touch y = 0. At unit scale a car is
    20 long (coupling to coupling; body 19), 3.0 wide and 4.0 tall, in metre-like units (see
    ``docs/meshes.md``).

    Parameters
    ----------
    scale : float
        Multiplies every length.
    cars : int
        Number of cars (>= 1).

    Returns
    -------
    Mesh
        477,640 triangles for 10 cars. The arrays are read-only and cached.
    """
    scale = _check_positive(scale, "train scale")
    if int(cars) != cars or cars < 1:
        raise ValueError(f"train needs cars >= 1, got {cars}")
    return _train(scale, int(cars))


@functools.lru_cache(maxsize=4)
def _train(scale: float, cars: int) -> Mesh:
    if scale != 1.0:
        return _train(1.0, cars).scaled(scale)
    centres = -CAR_PITCH * np.arange(cars)
    parts = [_car(cab=True)]
    if cars > 1:
        cars_x = np.zeros((cars - 1, 3))
        cars_x[:, 0] = centres[1:]
        gaps_x = cars_x + (CAR_PITCH / 2.0, 0.0, 0.0)  # between car i - 1 and car i
        parts += [_tiled(_car(cab=False), cars_x), _tiled(_coupling(), gaps_x)]
    parts.append(_tail_coupler().translated((centres[-1], 0.0, 0.0)))
    geom = _concat(parts)
    lo, hi = geom.positions.min(axis=0), geom.positions.max(axis=0)
    geom = geom.translated((-(lo[0] + hi[0]) / 2.0, 0.0, 0.0))
    return _to_mesh(geom, "train")


# ---------------------------------------------------------------------------------------------
# Built-in lookup and mesh files
# ---------------------------------------------------------------------------------------------


def builtin_mesh(shape: str, size: float, cars: int | None = None) -> Mesh:
    """Return a built-in mesh by name.

    Parameters
    ----------
    shape : str
        One of :data:`BUILTIN_SHAPES`: ``"cube"``, ``"sphere"``, ``"grid"``, ``"train"``.
    size : float
        Passed as the shape's first argument: the cube's edge length, the sphere's radius, the
        grid's or the train's scale factor.
    cars : int, optional
        Number of cars of a train (default 10).

    Returns
    -------
    Mesh
        The cached, read-only mesh.

    Raises
    ------
    ValueError
        For an unknown shape or a size that is not positive and finite.
    """
    makers = {"cube": cube, "sphere": uv_sphere, "grid": grid, "train": train}
    if shape not in makers:
        raise ValueError(f"unknown shape {shape!r} (expected one of: {', '.join(BUILTIN_SHAPES)})")
    if shape == "train" and cars is not None:
        return train(size, cars)
    return makers[shape](size)


def load_mesh(path: str | os.PathLike) -> Mesh:
    """Read a triangle mesh file with trimesh.

    OBJ, glTF (``.gltf`` with its buffers beside it), GLB, PLY, STL and OFF are read. Scenes
    (several meshes, node transforms) are flattened into one mesh with their transforms
    applied; polygons are triangulated. Vertex normals come from the file when it has them
    and are computed from the faces otherwise. Nothing is fetched over the network.

    Parameters
    ----------
    path : str or os.PathLike
        The mesh file; the format is chosen by its extension.

    Returns
    -------
    Mesh
        Positions and normals as float32, triangles as uint32, named after the file stem.

    Raises
    ------
    MeshError
        With a one-line reason: ``"cannot read mesh: file not found"``, ``"unsupported mesh
        format '.xyz' (...)"``, ``"cannot read mesh: not a valid PLY file"``, ``"mesh has no
        triangles"``, ``"mesh has non-finite vertex positions"``...
    """
    file = Path(path)
    if not file.exists():
        raise MeshError("cannot read mesh: file not found", file)
    if file.is_dir():
        raise MeshError("cannot read mesh: is a directory", file)
    ext = file.suffix.lower()
    if ext not in SUPPORTED_EXTENSIONS:
        raise MeshError(
            f"unsupported mesh format {ext!r} (expected one of: {', '.join(SUPPORTED_EXTENSIONS)})",
            file,
        )
    try:
        if file.stat().st_size == 0:
            raise MeshError("mesh has no triangles (the file is empty)", file)
        with open(file, "rb"):
            pass
    except PermissionError:
        raise MeshError("cannot read mesh: permission denied", file) from None
    except OSError as exc:
        raise MeshError(f"cannot read mesh: {exc.strerror or 'input/output error'}", file) from None
    positions, normals, triangles, colours = _read_with_trimesh(file, ext)
    mesh = _clean_loaded(positions, normals, triangles, file)
    if colours.colors is None and colours.uvs is None:
        return mesh
    return Mesh(
        mesh.positions,
        mesh.normals,
        mesh.triangles,
        mesh.name,
        colours.colors,
        colours.uvs,
        colours.texture,
    )


def _read_with_trimesh(file: Path, ext: str) -> tuple:
    """Load ``file`` through trimesh, silently; return float64 positions, normals, int faces
    and the file's colours (:class:`terrell.scene.mesh_colours.MeshColours`).

    A scene is flattened here rather than with trimesh's own concatenation, which drops the
    normals stored in the file. Normals are (0, 0, 0) where the file has none.
    """
    import trimesh  # imported here: trimesh takes a while to import and most scenes need none

    fmt = _FORMAT_NAMES[ext]
    logger = logging.getLogger("trimesh")
    level = logger.level
    sink = io.StringIO()
    try:
        logger.setLevel(logging.CRITICAL + 1)
        with (
            warnings.catch_warnings(),
            np.errstate(all="ignore"),
            contextlib.redirect_stdout(sink),
            contextlib.redirect_stderr(sink),
        ):
            warnings.simplefilter("ignore")
            resolver = trimesh.resolvers.FilePathResolver(str(file))  # local files only
            loaded = trimesh.load(str(file), file_type=ext[1:], resolver=resolver, process=False)
            pieces = []
            if isinstance(loaded, trimesh.Scene):
                for node in loaded.graph.nodes_geometry:
                    matrix, name = loaded.graph[node]
                    geom = loaded.geometry.get(name)
                    if isinstance(geom, trimesh.Trimesh):
                        pieces.append((geom, np.asarray(matrix, dtype=np.float64)))
            elif isinstance(loaded, trimesh.Trimesh):
                pieces.append((loaded, np.eye(4)))
            arrays = [_flatten_piece(geom, matrix) for geom, matrix in pieces]
            linear = ext in (".gltf", ".glb")  # COLOR_0 is linear; PLY/OFF colours are sRGB
            colours = [
                piece_colours(geom, len(a[0]), linear)
                for (geom, _), a in zip(pieces, arrays, strict=True)
            ]
    except MemoryError:
        raise MeshError("cannot read mesh: out of memory", file) from None
    except Exception:  # whatever a reader raises on malformed input
        raise MeshError(f"cannot read mesh: not a valid {fmt} file", file) from None
    finally:
        logger.setLevel(level)
    kept = [i for i, a in enumerate(arrays) if len(a[2])]
    arrays = [arrays[i] for i in kept]
    if not arrays:
        raise MeshError("mesh has no triangles", file)
    offsets = np.cumsum([0] + [len(a[0]) for a in arrays[:-1]])
    return (
        np.concatenate([a[0] for a in arrays]),
        np.concatenate([a[1] for a in arrays]),
        np.concatenate([a[2] + o for a, o in zip(arrays, offsets, strict=True)]),
        combine_pieces([colours[i] for i in kept], [len(a[0]) for a in arrays]),
    )


def _flatten_piece(geom: object, matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (n, 3), normals (n, 3) (zeros if the file has none) and faces (m, 3) of one
    trimesh geometry placed by the 4 x 4 ``matrix``."""
    vertices = np.asarray(geom.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(geom.faces, dtype=np.int64).reshape(-1, 3)
    linear = matrix[:3, :3]
    vertices = vertices @ linear.T + matrix[:3, 3]
    # Normals read from the file sit in trimesh's cache; reading the property would instead
    # compute them (noisily, without scipy), so ask the cache.
    cache = getattr(geom, "_cache", None)
    normals = np.zeros_like(vertices)
    if cache is not None and "vertex_normals" in cache:
        stored = np.asarray(geom.vertex_normals, dtype=np.float64).reshape(-1, 3)
        if stored.shape == vertices.shape:
            normals = stored @ np.linalg.inv(linear)  # inverse transpose, row vectors
    if np.linalg.det(linear) < 0.0:
        faces = faces[:, [0, 2, 1]]
    return vertices, normals, faces


def _clean_loaded(
    positions: np.ndarray, normals: np.ndarray, triangles: np.ndarray, file: Path
) -> Mesh:
    """Validate loaded arrays, drop degenerate faces, repair normals; build the Mesh."""
    if positions.ndim != 2 or positions.shape[1] != 3 or len(positions) == 0:
        raise MeshError("mesh has no triangles", file)
    if not np.all(np.isfinite(positions)):
        raise MeshError("mesh has non-finite vertex positions", file)
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise MeshError("mesh has no triangles", file)
    if len(triangles) and (triangles.min() < 0 or triangles.max() >= len(positions)):
        raise MeshError("mesh has face indices out of range", file)
    if len(positions) >= 2**32:
        raise MeshError("mesh has too many vertices (at most 2**32 - 1)", file)
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    area2 = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    triangles = triangles[area2 > 0.0]
    if len(triangles) == 0:
        raise MeshError("mesh has no triangles", file)
    if normals.shape != positions.shape:
        normals = np.zeros_like(positions)
    with np.errstate(all="ignore"):
        lengths = np.linalg.norm(normals, axis=1)
        bad = ~(np.isfinite(lengths) & (lengths > 1e-12))
        if np.any(bad):
            computed = _vertex_normals(positions, triangles)
            normals = normals.copy()
            normals[bad] = computed[bad]
            still = ~np.all(np.isfinite(normals), axis=1) | (np.linalg.norm(normals, axis=1) == 0)
            normals[still] = (0.0, 1.0, 0.0)  # unreferenced vertices: any unit vector
    return Mesh(positions, normals, triangles, file.stem)
