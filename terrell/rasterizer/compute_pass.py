"""The compute stages of a frame for all its objects (PAPER.md §3.4, fig. 6, steps 1–2).

Compute shader (1) projects every vertex once (eq 3–7; for a moving object it first solves
its retarded time, eq 14–15); compute shader (2) computes each edge's tessellation factor
(eq 10 / 11, with a retarded-time solve at its midpoint), then per triangle the inner
factor, view culling and the draw split. Each stage is dispatched for every object of the
frame before the next stage starts, so that the GPU synchronises once per stage, where a
later stage reads what an earlier one wrote (a memory barrier), not once per object; nothing
is read back here.
"""

from __future__ import annotations

from collections.abc import Sequence

import moderngl

from .frame_plan import ObjectPlan
from .frame_profile import NO_PROFILE
from .gpu_mesh import PROJECTED_TEXELS, WORKGROUP
from .programs import ShaderVariants, set_uniform_on

__all__ = ["ComputePass", "MODE_CODE"]

MODE_CODE = {"off": 0, "adaptive": 1, "outline": 2}


def _groups(count: int) -> int:
    return max(1, -(-count // WORKGROUP))


def all_at_rest(motion: dict) -> bool:
    """The object and the camera are both at rest (the motion constants of a plan)."""
    return motion["u_motion_kind"] == 0 and "u_beta" in motion


class ComputePass:
    """Compiles and dispatches compute shaders (1) and (2)."""

    def __init__(self, ctx: moderngl.Context, programs: ShaderVariants):
        self.ctx, self.programs = ctx, programs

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
        """Run the stages for ``plans`` (those with ``plan.computes``), stage by stage.

        Parameters
        ----------
        plans : sequence of ObjectPlan
        frame_uniforms : dict
            The camera's uniforms and caps (every object's are in its plan).
        mode : {"adaptive", "outline", "off"}
        bind_motion : callable
            ``bind_motion(plan)`` binds the object's retarded-time history, counters and
            motion table (:meth:`MovingObjects.bind`).
        project_only : bool
            Only compute shader (1) (the retarded-time history replay).
        """
        ctx = self.ctx
        work = [(p, self.programs_for(p.motion, mode)) for p in plans if p.computes]
        if not work:
            return

        def use(program, p: ObjectPlan, count: int) -> None:
            # programs are shared by the objects of one specialisation: set before each
            for name, value in {**frame_uniforms, **p.uniforms, "u_count": count}.items():
                set_uniform_on(program, name, value)

        with profile.stage("project"):
            for p, (project, _, _) in work:
                bind_motion(p)
                p.gpu.use_texels("positions")
                p.gpu.bind_images(*PROJECTED_TEXELS)
                use(project, p, p.gpu.n_vertices)
                project.run(group_x=_groups(p.gpu.n_vertices))
            # the later stages fetch what it wrote (texel arrays written through images)
            ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)
        if project_only:
            return
        with profile.stage("edges"):
            edge_work = [(p, edges) for p, (_, edges, _) in work if edges is not None]
            for p, edges in edge_work:
                bind_motion(p)
                p.gpu.use_texels("positions", "edges", "face_planes", *PROJECTED_TEXELS)
                p.gpu.bind_images("edge_factors")
                use(edges, p, p.gpu.n_edges)
                edges.run(group_x=_groups(p.gpu.n_edges))
            if edge_work:
                ctx.memory_barrier(moderngl.TEXTURE_FETCH_BARRIER_BIT)
        with profile.stage("factors"):
            for p, (_, _, factors) in work:
                bind_motion(p)
                p.gpu.bind("factors")
                p.gpu.use_texels("corners", "triangle_edges", "face_planes", "edge_factors")
                p.gpu.use_texels(*PROJECTED_TEXELS)
                use(factors, p, p.gpu.n_triangles)
                p.gpu.reset_draws()
                factors.run(group_x=_groups(p.gpu.n_triangles))
            # the lists feed storage reads and the indirect commands feed the draws
            ctx.memory_barrier(moderngl.ALL_BARRIER_BITS)
