"""A mesh's GPU buffers: vertices, triangles, compute shader (1)'s projected vertices and
compute shader (2)'s tessellation factors and draw split (PAPER.md §3.4, fig. 6), and the
draws of the split's four lists."""

from __future__ import annotations

import math

import moderngl
import numpy as np

from ..scene.meshes import Mesh
from ..tolerances import DEFERRED_NORMAL_MERGE, TESSELLATION_BATCH_PRIMITIVES
from .context import GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, GLExtras
from .pools import BufferPool, TexelPool
from .texel_arrays import TexelArray

__all__ = [
    "GPUMesh",
    "MeshArrays",
    "MeshUses",
    "WorkArrays",
    "storage_alignment",
    "PROJECTED_TEXELS",
    "STORAGE_BINDINGS",
    "WORKGROUP",
    "edge_faces",
    "face_planes",
    "mesh_edges",
]

WORKGROUP = 64  # local_size_x of the compute shaders
#: A mesh's buffers that do not change from frame to frame (shared by its uses).
_VERTEX_BUFFERS = ("vbo", "ibo", "radius", "flat_faces", "closed", "box", "n_edges")
#: Compute shader (1)'s results (projected.glsl), one set per use.
PROJECTED_TEXELS = ("projected_clip", "projected_extra", "projected_rel")
#: The shaders' storage-buffer bindings of a mesh's buffers (the tessellated lists are also
#: bound to binding 8 in turn for their draws).
STORAGE_BINDINGS = {
    "factors": 3,
    "plain_list": 7,
    "tess_list": 8,
    "plain_draw": 9,
    "tess_draw": 10,
    "plain_elements": 11,
    "tess_factors": 12,
    "wrap_list": 13,
    "wrap_factors": 14,
    "wrap_draw": 15,
}
#: The buffers compute shader (2) writes the draw split into.
_SPLIT_BUFFERS = (
    "plain_elements",
    "tess_factors",
    "plain_list",
    "tess_list",
    "plain_draw",
    "tess_draw",
    "wrap_list",
    "wrap_factors",
    "wrap_draw",
)


def mesh_edges(triangles: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """The distinct edges of a mesh and each triangle's edges.

    Parameters
    ----------
    triangles : (m, 3) int
    n_vertices : int

    Returns
    -------
    edges : (e, 2) uint32
        Vertex pairs, the lower index first.
    triangle_edges : (m, 3) uint32
        Per triangle, the edge opposite each corner (between corners i+1 and i+2).
    """
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    pairs = np.stack([tri[:, [1, 2, 0]], tri[:, [2, 0, 1]]], axis=-1).reshape(-1, 2)
    pairs.sort(axis=1)
    keys, inverse = np.unique(pairs[:, 0] * max(n_vertices, 1) + pairs[:, 1], return_inverse=True)
    edges = np.stack([keys // max(n_vertices, 1), keys % max(n_vertices, 1)], axis=1)
    return edges.astype(np.uint32), inverse.reshape(-1, 3).astype(np.uint32)


#: edge_faces' entry for an edge whose triangles cannot all be culled (more than two)
NO_FACE = 0xFFFFFFFF


def face_planes(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Each triangle's plane in the object frame: ``(m, 4)`` float64, the unit normal of its
    counter-clockwise winding n and n·a (a its first corner); a point P is in front of it when
    n·P > n·a. Degenerate triangles get (0, 0, 0, 0): nothing is behind them."""
    p = np.asarray(positions, dtype=np.float64)[np.asarray(triangles, dtype=np.int64)]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0.0)
    return np.hstack([n, np.einsum("ij,ij->i", n, p[:, 0])[:, None]])


def edge_faces(triangle_edges: np.ndarray, n_edges: int) -> np.ndarray:
    """The triangles on each edge: ``(e, 2)`` uint32, both entries the triangle for an edge of
    one, :data:`NO_FACE` for an edge of more than two (:func:`mesh_edges`' numbering)."""
    te = np.asarray(triangle_edges, dtype=np.int64).reshape(-1)
    tri = np.repeat(np.arange(len(te) // 3, dtype=np.int64), 3)
    order = np.argsort(te, kind="stable")
    te, tri = te[order], tri[order]
    counts = np.bincount(te, minlength=n_edges)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    out = np.full((n_edges, 2), NO_FACE, dtype=np.uint32)
    some = counts >= 1
    out[some, 0] = tri[first[some]]
    out[some, 1] = tri[first[some] + np.minimum(counts[some], 2) - 1]
    out[counts > 2] = NO_FACE
    return out


def flat_triangle_fraction(mesh: Mesh) -> float:
    """The fraction of the mesh's triangles whose three vertex normals are equal to
    DEFERRED_NORMAL_MERGE of their largest component (as the deferred pass merges records)."""
    if mesh.n_triangles == 0:
        return 0.0
    corners = np.asarray(mesh.normals, dtype=np.float64)[np.asarray(mesh.triangles)]  # (m, 3, 3)
    spread = np.abs(corners - corners[:, :1]).max(axis=(1, 2))
    scale = np.abs(corners[:, 0]).max(axis=1)
    return float(np.mean(spread <= DEFERRED_NORMAL_MERGE * scale))


def closed_outward(mesh: Mesh) -> bool:
    """Whether ``mesh`` is a closed surface wound counter-clockwise seen from outside: with
    its corners welded by position (creases split vertices for their normals), every
    directed edge appears once and its reverse once (a closed, consistently oriented
    2-manifold), and the enclosed signed volume is positive."""
    if mesh.n_triangles == 0:
        return False
    positions = np.asarray(mesh.positions, dtype=np.float64)
    _, welded = np.unique(positions, axis=0, return_inverse=True)
    tri = welded.reshape(-1)[np.asarray(mesh.triangles, dtype=np.int64)]
    if np.any((tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0])):
        return False
    n = int(tri.max()) + 1
    a, b = tri.reshape(-1), tri[:, [1, 2, 0]].reshape(-1)
    keys = np.sort(a * n + b)
    if np.any(keys[1:] == keys[:-1]):
        return False  # a directed edge twice: not consistently oriented
    reverse = b * n + a
    index = np.searchsorted(keys, reverse)
    if np.any(index >= len(keys)) or np.any(keys[np.minimum(index, len(keys) - 1)] != reverse):
        return False  # an edge with one triangle: open
    p = positions[np.asarray(mesh.triangles)]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
    return bool(volume > 0.0)


#: A draw command is 20 bytes (DrawElementsIndirect; a DrawArraysIndirect and the estimate
#: fill as much), and moderngl's ``render_indirect(first=k)`` starts at byte 20 k.
_COMMAND_BYTES = 20


class MeshArrays:
    """Every mesh's arrays that the shaders gather from, each mesh's a region: vertices
    (positions, normals), triangles (corners, edges opposite them, face planes) and edges
    (their vertices and faces), so that a dispatch reaches every mesh of a batch. The indices
    stored in them (corners, edges, faces) are each mesh's own; ``u_mesh_*_base``
    (mesh_bases.glsl) say where a mesh starts."""

    def __init__(self, ctx: moderngl.Context):
        self.vertices = TexelPool(ctx, {"positions": ("f4", 4), "normals": ("f4", 4)}, "meshes")
        self.triangles = TexelPool(
            ctx,
            {"corners": ("u4", 4), "triangle_edges": ("u4", 4), "face_planes": ("f4", 4)},
            "meshes",
        )
        self.edges = TexelPool(ctx, {"edges": ("u4", 4)}, "meshes")

    @property
    def texels(self) -> dict[str, TexelArray]:
        return {**self.vertices.arrays, **self.triangles.arrays, **self.edges.arrays}

    def release(self) -> None:
        for pool in (self.vertices, self.triangles, self.edges):
            pool.release()


class WorkArrays:
    """Every object's work buffers, each object's a region: compute shader (1)'s projected
    vertices, compute shader (2)'s edge factors, factors, draw split and draw commands. One
    dispatch of a stage writes every object of a batch (compute_pass.py), at the bases its
    record gives (:meth:`GPUMesh.work_uniforms`); a draw binds its object's ranges of the
    storage buffers. Each frame writes them anew, so they are not kept when they grow.

    Parameters
    ----------
    alignment : int
        GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT (bytes): each object's storage-buffer
        regions start at a multiple of it.
    """

    #: bytes per triangle of each per-triangle buffer
    TRIANGLE_BYTES = {
        "factors": 16,
        "plain_list": 4,
        "tess_list": 4,
        "wrap_list": 4,
        "tess_factors": 16,
        "wrap_factors": 16,
        "plain_elements": 12,
    }

    def __init__(self, ctx: moderngl.Context, alignment: int):
        projected = {name: ("f4", 4) for name in PROJECTED_TEXELS}
        self.vertices = TexelPool(ctx, projected, "projected vertices", keep=False)
        self.edges = TexelPool(ctx, {"edge_factors": ("f4", 2)}, "edge factors", keep=False)
        #: triangles: a region starts at a multiple of this many (its uint range aligned)
        self.triangle_align = max(16, alignment // 4)
        self.triangles = BufferPool(ctx, self.TRIANGLE_BYTES, 4096, self.triangle_align, keep=False)
        #: bytes of an object's commands (a whole number of commands, aligned)
        self.command_stride = math.lcm(_COMMAND_BYTES, max(4, alignment))
        self.commands = BufferPool(
            ctx,
            dict.fromkeys(("plain_draw", "tess_draw", "wrap_draw"), self.command_stride),
            64,
            keep=False,
        )

    @property
    def texels(self) -> dict[str, TexelArray]:
        return {**self.vertices.arrays, **self.edges.arrays}

    @property
    def buffers(self) -> dict[str, moderngl.Buffer]:
        return {**self.triangles.buffers, **self.commands.buffers}

    @property
    def generation(self) -> int:
        """Changes when the element buffer is made anew (the split draws' vertex arrays)."""
        return self.triangles.generation

    def release(self) -> None:
        for pool in (self.vertices, self.edges, self.triangles, self.commands):
            pool.release()


class GPUMesh:
    """One object's use of a mesh: the mesh's vertex and index buffers and its region of the
    :class:`MeshArrays` (the first use's, ``shared`` by the others), and the object's own
    regions of the :class:`WorkArrays`, so that every object's compute stages can run
    before any draw (:class:`MeshUses`)."""

    def __init__(
        self,
        ctx: moderngl.Context,
        mesh: Mesh | None,
        arrays: MeshArrays,
        work: WorkArrays,
        shared: GPUMesh | None = None,
    ):
        self.ctx, self.arrays, self.work = ctx, arrays, work
        source = mesh if shared is None else shared
        n, m = source.n_vertices, source.n_triangles
        self.n_vertices, self.n_triangles = n, m
        self.owns_vertices = shared is None
        if shared is None:
            pos = np.ascontiguousarray(mesh.positions, dtype="f4")
            nrm = np.ascontiguousarray(mesh.normals, dtype="f4")
            self.vbo = ctx.buffer(np.hstack([pos, nrm]).tobytes())
            tri = np.ascontiguousarray(mesh.triangles, dtype="u4").reshape(-1, 3)
            self.ibo = ctx.buffer(tri.tobytes())
            self.radius = float(np.linalg.norm(mesh.positions, axis=1).max()) if n else 0.0
            #: most triangles are flat (the deferred pass's density threshold: frame_wants)
            self.flat_faces = flat_triangle_fraction(mesh) >= 0.5
            #: a closed surface wound counter-clockwise from outside (back-face culling)
            self.closed = closed_outward(mesh)
            #: the object-frame bounding box, (2, 3): its lower and upper corners
            self.box = (
                np.stack([mesh.positions.min(axis=0), mesh.positions.max(axis=0)]).astype(float)
                if n
                else np.zeros((2, 3))
            )
            # Compute shader (2)'s edge pass: each edge once, its two triangles share the result.
            edges, triangle_edges = mesh_edges(mesh.triangles, n)
            self.n_edges = len(edges)
            # Culling whole faces seen from behind in the object's frame (closed meshes only)
            planes = (
                face_planes(mesh.positions, mesh.triangles) if self.closed else np.zeros((1, 4))
            )
            faces = (
                edge_faces(triangle_edges, self.n_edges)
                if self.closed
                else np.full((self.n_edges, 2), NO_FACE, dtype=np.uint32)
            )
            pad = np.zeros((n, 1), "f4")
            planes = planes if len(planes) == m else np.zeros((m, 4))
            self.mesh_bases = {
                "u_mesh_vertex_base": arrays.vertices.allocate(n),
                "u_mesh_triangle_base": arrays.triangles.allocate(m),
                "u_mesh_edge_base": arrays.edges.allocate(self.n_edges),
            }
            v, t, e = self.mesh_bases.values()
            if n:
                arrays.vertices.write("positions", v, np.hstack([pos, pad + 1.0]))
                arrays.vertices.write("normals", v, np.hstack([nrm, pad]))
            if m:
                arrays.triangles.write("corners", t, np.hstack([tri, np.zeros((m, 1), "u4")]))
                te = np.hstack([triangle_edges, np.zeros((m, 1), "u4")])
                arrays.triangles.write("triangle_edges", t, te)
                arrays.triangles.write("face_planes", t, planes)
            if self.n_edges:
                arrays.edges.write("edges", e, np.hstack([edges, faces]))
        else:
            for name in (*_VERTEX_BUFFERS, "mesh_bases"):
                setattr(self, name, getattr(shared, name))
        # this object's regions of the work arrays
        self.work_starts = (
            work.vertices.allocate(n),
            work.edges.allocate(self.n_edges),
            work.triangles.allocate(m),
            work.commands.allocate(1),
        )
        self.batch_tessellated = "llvmpipe" in str(ctx.info.get("GL_RENDERER", "")).lower()
        # Attribute-less vertex arrays, one per (specialised) program: the vertex stages fetch
        # the corners from the storage buffers.
        self._vaos: dict[tuple, moderngl.VertexArray] = {}
        self._vaos_of = work.generation

    @property
    def texels(self) -> dict[str, TexelArray]:
        """The mesh arrays and the work arrays (by TEXEL_UNITS name)."""
        return {**self.arrays.texels, **self.work.texels}

    def work_uniforms(self) -> dict[str, int]:
        """Where this object's mesh starts in the mesh arrays and its regions of the work
        arrays (mesh_bases.glsl, projected.glsl, tessellation_factors.comp.glsl): its first
        vertex, edge and triangle, and its commands' first uint."""
        vertex, edge, triangle, command = self.work_starts
        return {
            **self.mesh_bases,
            "u_vertex_base": vertex,
            "u_edge_base": edge,
            "u_triangle_base": triangle,
            "u_command_base": command * self.work.command_stride // 4,
        }

    def _range(self, name: str) -> tuple[int, int]:
        """(offset, size) in bytes of this object's region of buffer ``name``."""
        _, _, triangle, command = self.work_starts
        if name in WorkArrays.TRIANGLE_BYTES:
            unit = WorkArrays.TRIANGLE_BYTES[name]
            size = (
                -(-max(1, self.n_triangles) // self.work.triangle_align) * self.work.triangle_align
            )
            return triangle * unit, size * unit
        return command * self.work.command_stride, self.work.command_stride

    def _first_command(self) -> int:
        return self.work_starts[3] * self.work.command_stride // _COMMAND_BYTES

    def vao(self, program: moderngl.Program, index: str | None) -> moderngl.VertexArray:
        """The vertex array of ``program``, indexed by the split's elements (``"split"``, the
        plain path), by the mesh's own triangles (``"mesh"``, the direct path) or not at all
        (``None``, the patches)."""
        if self._vaos_of != self.work.generation:  # the element buffer was made anew
            self.forget_vaos()
            self._vaos_of = self.work.generation
        key = (id(program), index)
        vao = self._vaos.get(key)
        if vao is None:
            if index == "mesh":
                content = [(self.vbo, "3f 3f", "in_position", "in_normal")]
                # skip_errors: a variant that does not shade (IDs, wireframe) has no in_normal
                vao = self.ctx.vertex_array(
                    program, content, index_buffer=self.ibo, skip_errors=True
                )
            elif index == "split":
                elements = self.work.buffers["plain_elements"]
                vao = self.ctx.vertex_array(
                    program, [], index_buffer=elements, index_element_size=4
                )
            else:
                vao = self.ctx.vertex_array(program, [])
            self._vaos[key] = vao
        return vao

    def forget_vaos(self) -> None:
        """Release the vertex arrays (the work buffers they index were replaced)."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    _ARRAYS_RESET = np.array([0, 1, 0, 0], dtype="u4").tobytes()
    _TESS_RESET = np.array([0, 1, 0, 0, 0], dtype="u4").tobytes()

    def bind(self, *names: str) -> None:
        """Bind this object's regions of these work buffers to their storage-buffer bindings
        (STORAGE_BINDINGS): the draws index them from the region's start."""
        for name in names:
            offset, size = self._range(name)
            self.work.buffers[name].bind_to_storage_buffer(
                STORAGE_BINDINGS[name], offset=offset, size=size
            )

    def bind_whole(self, *names: str) -> None:
        """Bind these work buffers whole (the compute stages index every object's region)."""
        for name in names:
            self.work.buffers[name].bind_to_storage_buffer(STORAGE_BINDINGS[name])

    def bind_split(self) -> None:
        """Bind the buffers compute shader (2) writes the split into, whole."""
        self.bind_whole(*_SPLIT_BUFFERS)

    def use_texels(self, *names: str) -> None:
        """Bind these texel arrays to their texture units (texel_arrays.TEXEL_UNITS)."""
        texels = self.texels
        for name in names:
            texels[name].use(name)

    def bind_images(self, *names: str) -> None:
        """Bind these texel arrays for writing at their image units (IMAGE_UNITS)."""
        for name in names:
            self.work.texels[name].bind_image(name)

    def read_projected(self) -> np.ndarray:
        """Compute shader (1)'s results for this object, ``(n, 12)`` float32: clip, extra,
        rel per vertex (projected.glsl; reads the GPU)."""
        start, n = self.work_starts[0], self.n_vertices
        return np.hstack(
            [self.work.texels[name].read()[start : start + n] for name in PROJECTED_TEXELS]
        )

    def read_factors(self) -> np.ndarray:
        """Compute shader (2)'s factors for this object, ``(m, 4)`` float32 (reads the GPU)."""
        offset, _ = self._range("factors")
        raw = self.work.buffers["factors"].read(16 * self.n_triangles, offset=offset)
        return np.frombuffer(raw, "f4").reshape(-1, 4)

    def _read_command(self, name: str, count: int) -> np.ndarray:
        offset, _ = self._range(name)
        return np.frombuffer(self.work.buffers[name].read(4 * count, offset=offset), "u4")

    def reset_draws(self) -> None:
        """Zero this object's indirect commands' counts (compute shader (2) fills them); the
        first indices count from the start of the shared element buffer."""
        m, base = self.n_triangles, self.work_starts[2]
        buffers = self.work.buffers
        commands = np.array([0, 1, 3 * base, 0, 0, 0, 1, 3 * (base + m), 0, 0], dtype="u4")
        buffers["plain_draw"].write(commands.tobytes(), offset=self._range("plain_draw")[0])
        buffers["tess_draw"].write(self._TESS_RESET, offset=self._range("tess_draw")[0])
        buffers["wrap_draw"].write(self._ARRAYS_RESET, offset=self._range("wrap_draw")[0])

    def draw(self, programs: tuple) -> int:
        """Draw the four lists of the split (indirect draws): the plain triangles directly
        (those smaller than a pixel shaded at their corners), the tessellated ones as patches,
        and those that may wrap around the camera as patches with the fragment check.

        ``programs`` is (tessellated, plain, tessellated with the wrap check, plain shaded at
        the corners), uniforms set. Returns the reads of the GPU it waited for (llvmpipe's
        batches of tessellated triangles: :meth:`_draw_patches`).
        """
        buffers, first = self.work.buffers, self._first_command()
        self.bind("factors", "plain_list", "plain_draw")
        self.use_texels("positions", "normals", "corners", *PROJECTED_TEXELS)
        plain = buffers["plain_draw"]
        self.vao(programs[1], "split").render_indirect(plain, moderngl.TRIANGLES, 1, first)
        self.vao(programs[3], "split").render_indirect(plain, moderngl.TRIANGLES, 1, first + 1)
        self.bind("tess_list")
        reads = self._draw_patches(self.vao(programs[0], None), "tess_draw", "tess_factors")
        offset, size = self._range("wrap_list")  # its turn at the tessellated list's binding
        buffers["wrap_list"].bind_to_storage_buffer(
            STORAGE_BINDINGS["tess_list"], offset=offset, size=size
        )
        return reads + self._draw_patches(self.vao(programs[2], None), "wrap_draw", "wrap_factors")

    def draw_direct(self, programs: tuple) -> int:
        """The direct path: the whole mesh with its own index buffer, projected in the vertex
        stage (camera and object at rest; ``programs[1]`` specialised with ``u_direct``).
        Reads nothing back (returns 0)."""
        self.vao(programs[1], "mesh").render(moderngl.TRIANGLES)
        return 0

    def _draw_patches(self, patches, command: str, factors: str) -> int:
        buffer = self.work.buffers[command]
        if not self.batch_tessellated:
            patches.render_indirect(buffer, moderngl.PATCHES, 1, self._first_command())
            return 0
        # Mesa's llvmpipe corrupts tessellated draws that generate more than ~1e5 primitives
        # (patches get mixed up, nondeterministically with several threads): draw the list in
        # batches of at most TESSELLATION_BATCH_PRIMITIVES estimated primitives, which needs
        # the list's length and factors read back (one or two waits for the GPU).
        n = int(self._read_command(command, 1)[0]) // 3
        if n == 0:
            return 1
        offset, _ = self._range(factors)
        f = np.frombuffer(self.work.buffers[factors].read(n * 16, offset=offset), "f4")
        f = f.reshape(-1, 4)
        estimate = 1.5 * np.ceil(f[:, 3]) ** 2 + f[:, :3].sum(axis=1) + 1.0
        batch = np.floor(np.cumsum(estimate) / TESSELLATION_BATCH_PRIMITIVES).astype(np.int64)
        cuts = np.flatnonzero(np.diff(batch)) + 1
        for start, stop in zip(np.r_[0, cuts], np.r_[cuts, n], strict=True):
            patches.render(moderngl.PATCHES, vertices=3 * int(stop - start), first=3 * int(start))
        return 2

    def estimated_primitives(self) -> tuple[int, int]:
        """Primitives the last split will draw, all and those of the tessellated triangles:
        its plain triangles and the tessellated ones' estimate (compute shader (2), as
        :meth:`_draw_patches` estimates them; reads the GPU)."""
        plain = self._read_command("plain_draw", 10)
        tessellated = int(self._read_command("tess_draw", 5)[4])
        return (int(plain[0]) + int(plain[5])) // 3 + tessellated, tessellated

    def draw_counts(self) -> tuple[int, int, int, int]:
        """(plain, tessellated, tessellated that may wrap, plain shaded at the corners)
        triangle counts of the last split (reads the GPU)."""
        plain = self._read_command("plain_draw", 10)
        tess, wrap = (int(self._read_command(b, 1)[0]) // 3 for b in ("tess_draw", "wrap_draw"))
        return int(plain[0]) // 3, tess, wrap, int(plain[5]) // 3

    def release(self) -> None:
        self.forget_vaos()
        work = self.work
        for pool, start in zip(
            (work.vertices, work.edges, work.triangles, work.commands),
            self.work_starts,
            strict=True,
        ):
            pool.free(start)
        if self.owns_vertices:
            self.vbo.release()
            self.ibo.release()
            arrays = self.arrays
            for pool, start in zip(
                (arrays.vertices, arrays.triangles, arrays.edges),
                self.mesh_bases.values(),
                strict=True,
            ):
                pool.free(start)


class MeshUses:
    """The GPU buffers of one mesh for each object of a frame that uses it: use ``k`` is the
    k-th object's (made when first needed), with its own regions of the work arrays; all
    share use 0's vertex and index buffers and its region of the mesh arrays."""

    def __init__(self, ctx: moderngl.Context, mesh: Mesh, arrays: MeshArrays, work: WorkArrays):
        self.ctx, self.arrays, self.work = ctx, arrays, work  # not the mesh: held weakly
        self.uses = [GPUMesh(ctx, mesh, arrays, work)]

    def use(self, k: int) -> GPUMesh:
        while len(self.uses) <= k:
            self.uses.append(GPUMesh(self.ctx, None, self.arrays, self.work, shared=self.uses[0]))
        return self.uses[k]

    def release(self) -> None:
        for gm in reversed(self.uses):  # use 0 owns the shared buffers: last
            gm.release()
        self.uses.clear()


def storage_alignment(gl: GLExtras) -> int:
    """GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT (bytes; 256, the largest drivers ask, unless
    the driver reports a power of two)."""
    value = gl.get_integer(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT)
    return value if 0 < value <= 4096 and value & (value - 1) == 0 else 256
