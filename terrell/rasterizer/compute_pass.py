"""The compute stages of a frame for all its objects (PAPER.md §3.4, fig. 6, steps 1–2).

Compute shader (1) projects every vertex once (eq 3–7; for a moving object it first solves
its retarded time, eq 14–15); compute shader (2) computes each edge's tessellation factor
(eq 10 / 11, with a retarded-time solve at its midpoint), then per triangle the inner
factor, view culling and the draw split. Each stage runs for every object of the frame
before the next stage starts, so that the GPU synchronises once per stage, where a later
stage reads what an earlier one wrote (a memory barrier), not once per object; nothing is
read back here. The objects that share a specialisation are one batch: a stage is one
dispatch for all of them (objects of very different sizes: one per size class), a row of
work groups per object, each object's uniforms a record (object_records.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import moderngl

from .frame_plan import ObjectPlan
from .frame_profile import NO_PROFILE
from .gpu_mesh import PROJECTED_TEXELS, WORKGROUP
from .object_records import RECORDS_BINDING
from .programs import ShaderVariants

__all__ = ["ComputePass", "MODE_CODE", "batches"]

MODE_CODE = {"off": 0, "adaptive": 1, "outline": 2}


#: Idle work groups a row may have whatever its object's size (each ends at once: on llvmpipe
#: a few microseconds).
_IDLE = 64


def _groups(count: int) -> int:
    return max(1, -(-count // WORKGROUP))


def all_at_rest(motion: dict) -> bool:
    """The object and the camera are both at rest (the motion constants of a plan)."""
    return motion.get("u_motion_kind") == 0 and "u_beta" in motion


class ComputePass:
    """Compiles and dispatches compute shaders (1) and (2)."""

    def __init__(self, ctx: moderngl.Context, programs: ShaderVariants):
        self.ctx, self.programs = ctx, programs
        self._records: list[moderngl.Buffer] = []  # per dispatch of a frame (_records_buffer)
        self._next_records = 0
        self._profile = NO_PROFILE

    def programs_for(self, motion: dict, mode: str) -> tuple:
        """(project, edge pass or None, triangle pass) of one specialisation."""
        if all_at_rest(motion):
            # Camera and object at rest: the projection is the ordinary perspective, every
            # edge is drawn exactly straight and eq 10/11 find nothing to split (S = S'
            # exactly); the factor pass only needs to split the draw.
            mode = "off"
        project = self.programs.compute("project_vertices.comp.glsl", motion)
        constants = {**motion, "u_mode": MODE_CODE[mode]}
        factors = self.programs.compute("tessellation_factors.comp.glsl", constants)
        edges = None
        if mode != "off":
            edges = self.programs.compute(
                "tessellation_factors.comp.glsl", constants, defines=("EDGE_PASS",)
            )
        return project, edges, factors

    def run(
        self,
        plans: Sequence[ObjectPlan],
        frame_uniforms: dict,
        mode: str,
        bind_motion,
        profile=NO_PROFILE,
        project_only: bool = False,
    ) -> None:
        """Run the stages for ``plans`` (those with ``plan.computes``), stage by stage, one
        dispatch per batch (:func:`batches`).

        Parameters
        ----------
        plans : sequence of ObjectPlan
        frame_uniforms : dict
            The camera's uniforms and caps (every object's are in its plan).
        mode : {"adaptive", "outline", "off"}
        bind_motion : callable
            ``bind_motion()`` binds the retarded-time histories, counters and motion tables
            (:meth:`MovingObjects.bind`).
        project_only : bool
            Only compute shader (1) (the retarded-time history replay).
        """
        ctx = self.ctx
        work = batches([(p, self.programs_for(p.motion, mode)) for p in plans if p.computes])
        if not work:
            return
        self._next_records = 0
        self._profile = profile
        bind_motion()
        with profile.stage("project"):
            for group, (project, _, _) in work:
                gpu = group[0].gpu  # the arrays every object of the batch shares
                gpu.use_texels("positions")
                gpu.bind_images(*PROJECTED_TEXELS)
                self._dispatch(project, group, frame_uniforms, [p.gpu.n_vertices for p in group])
            # the later stages fetch what it wrote (texel arrays written through images)
            ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)
        if project_only:
            return
        with profile.stage("edges"):
            edge_work = [(group, edges) for group, (_, edges, _) in work if edges is not None]
            for group, edges in edge_work:
                gpu = group[0].gpu
                gpu.use_texels("positions", "edges", "face_planes", *PROJECTED_TEXELS)
                gpu.bind_images("edge_factors")
                self._dispatch(edges, group, frame_uniforms, [p.gpu.n_edges for p in group])
            if edge_work:
                ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)
        with profile.stage("factors"):
            for group, (_, _, factors) in work:
                gpu = group[0].gpu
                gpu.bind_whole("factors")
                gpu.use_texels("corners", "triangle_edges", "face_planes", "edge_factors")
                gpu.use_texels(*PROJECTED_TEXELS)
                for p in group:
                    p.gpu.reset_draws()
                gpu.bind_split()
                self._dispatch(factors, group, frame_uniforms, [p.gpu.n_triangles for p in group])
            # the lists feed storage reads and the indirect commands feed the draws
            ctx.memory_barrier(moderngl.ALL_BARRIER_BITS)

    def _dispatch(
        self, shader: tuple, group: list[ObjectPlan], frame: dict, counts: list[int]
    ) -> None:
        """Dispatches of ``shader`` (program, record layout) for the objects of ``group``,
        ``counts[k]`` invocations for object k: a row of work groups per object (``y``), as
        many in ``x`` as the largest object of the dispatch needs; an object's beyond its
        count end at once. The objects go largest first, and one goes to a new dispatch
        when the records block is full or its row would have more idle work groups than
        busy ones (and more than ``_IDLE``)."""
        program, layout = shader
        order = sorted(range(len(group)), key=lambda k: -counts[k])
        k = 0
        while k < len(order):
            chunk = [order[k]]
            widest = _groups(counts[order[k]])
            k += 1
            while (
                k < len(order)
                and len(chunk) < layout.capacity
                and widest - _groups(counts[order[k]]) <= max(_groups(counts[order[k]]), _IDLE)
            ):
                chunk.append(order[k])
                k += 1
            records = [{**frame, **group[j].uniforms, "u_count": counts[j]} for j in chunk]
            self._records_buffer(layout.size, layout.pack(records)).bind_to_uniform_block(
                RECORDS_BINDING
            )
            program.run(group_x=widest, group_y=len(chunk))
            self._profile.dispatch()

    def _records_buffer(self, size: int, records: bytes) -> moderngl.Buffer:
        """The frame's next records buffer (one per dispatch, kept for the next frames), at
        least ``size`` bytes (the block's size), holding ``records``."""
        k = self._next_records
        self._next_records += 1
        if k == len(self._records):
            self._records.append(self.ctx.buffer(reserve=size))
        elif self._records[k].size < size:
            self._records[k].release()
            self._records[k] = self.ctx.buffer(reserve=size)
        self._records[k].write(records)
        return self._records[k]

    def release(self) -> None:
        for buffer in self._records:
            buffer.release()
        self._records.clear()


def batches(work: list[tuple[ObjectPlan, tuple]]) -> list[tuple[list[ObjectPlan], tuple]]:
    """The objects of ``work`` (each with its programs) in batches that one dispatch of a
    stage runs together: those with the same programs (the meshes' arrays and the work
    buffers are shared, gpu_mesh.py), in the order of their first object."""
    groups: dict[tuple, tuple[list[ObjectPlan], tuple]] = {}
    for p, programs in work:
        key = tuple(id(prog[0]) if prog else None for prog in programs)
        if key not in groups:
            groups[key] = ([], programs)
        groups[key][0].append(p)
    return list(groups.values())
