"""The deferred pass: dense frames' objects shaded once per pixel after the draws.

An object at rest seen by a moving camera, or a moving one, can be shaded from each pixel's
direction, the normal at emission, the material and the velocity of its comoving frame at
emission alone; when the frame is dense (:meth:`DeferredPass.frame_wants`), its draws write
a record per sample instead of a colour (an accelerated object's velocity in a second
attachment, :meth:`DeferredPass.draw_target`), and a full-screen pass (deferred.frag.glsl)
shades each distinct record of a pixel once, with its material from a storage buffer of
records (:data:`_DEFERRED_MATERIAL`, by slot).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import RenderError
from ..scene.model import Scene
from ..scene.ranges import MAX_LIGHTS
from ..tolerances import (
    DEFERRED_FLAT_PRIMITIVES_PER_PIXEL,
    DEFERRED_NORMAL_MERGE,
    DEFERRED_PRIMITIVES_PER_PIXEL,
)
from .effects import effect_defines
from .frame_plan import ObjectPlan
from .frame_profile import NO_PROFILE
from .programs import ShaderVariants, set_uniform_on
from .resource_cache import ResourceCache
from .targets import RenderTarget

__all__ = ["DeferredPass"]

_GBUFFER_UNIT = 3  # texture unit of the draws' samples in the deferred pass (2: the 2-D LUT)
_MOTION_UNIT = 4  # texture unit of their motion attachment (accelerated objects' velocities)
#: One material record of the deferred pass (std430 layout of DeferredMaterial).
_DEFERRED_MATERIAL = np.dtype(
    [
        ("phong", "f4", 4),
        ("emission", "f4", 4),
        ("motion", "f4", 4),
        ("rows_reflected", "i4", MAX_LIGHTS),
        ("layers_reflected", "i4", MAX_LIGHTS),
    ]
)


class DeferredPass:
    """The deferred pass's program variants, records buffer and vertex arrays."""

    def __init__(self, ctx: moderngl.Context, programs: ShaderVariants):
        self.ctx, self.programs = ctx, programs
        self._records: moderngl.Buffer | None = None
        self._vaos: dict[int, moderngl.VertexArray] = {}  # by program
        #: by object: its split's counts in its last frame, and what they were counted for
        #: (image size, mesh): frame_wants takes them a frame late
        self._split_counts: ResourceCache[tuple] = ResourceCache(lambda _: None)
        self._candidates: list[ObjectPlan] = []  # this frame's, for record_counts
        self._frame_key: tuple = ()  # what this frame's counts are counted for

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        if self._records is not None:
            self._records.release()
            self._records = None

    @staticmethod
    def can_defer(mode: bool | str, motion: dict, material: dict, gouraud: bool) -> bool:
        """Whether this object may be shaded in the deferred pass (``mode``:
        :attr:`Renderer.deferred_shading`, not False).

        An object at rest seen by a moving camera or a moving one (uniformly, accelerated,
        spinning), Phong-shaded and not blinking, can be: its shading needs only each pixel's
        direction, the normal at emission and the material, and the velocity of a moving
        object's comoving frame at emission (the material's in uniform motion; an accelerated
        object's draws write it per sample, :meth:`draw_target`). (A textured one is shaded
        in its draws: the caller's check.)
        """
        if mode not in (True, False, "auto"):
            raise RenderError(
                f"Renderer.deferred_shading: expected True, False or 'auto', got {mode!r}"
            )
        if not mode or gouraud:
            return False
        if motion["u_motion_kind"] == 0 and "u_beta" in motion:
            return False  # camera and object at rest: the rest-frame colours (direct path)
        return not material["u_blink"][0] > 0.0  # a blinking clock needs each point's delay

    def frame_wants(
        self,
        mode: bool | str,
        candidates: list[ObjectPlan],
        target: RenderTarget,
        tessellation: str = "adaptive",
        profile=NO_PROFILE,
    ) -> bool:
        """Whether the frame shades its ``candidates`` (the plans of the objects that
        :meth:`can_defer`) in the deferred pass: always for ``mode`` True; for ``"auto"``
        when their splits together draw at least DEFERRED_PRIMITIVES_PER_PIXEL primitives per
        image pixel, or when one mesh of flat faces has tessellated triangles making
        DEFERRED_FLAT_PRIMITIVES_PER_PIXEL (the pieces of a flat face: one record in the
        pass). The pass costs about the same per pixel for one object or many, so the
        objects' sum decides, for all of them.

        The counts are an object's last frame's (:meth:`record_counts`, read once its draws
        were queued), so that the CPU does not wait for the compute pass before it queues
        the draws; an object's first frame, or one with another image size, sample count,
        mesh or ``tessellation`` mode than its last, reads them after the compute pass: two
        reads, ``profile``'s "split" syncs. The choice changes only the speed, and the
        colours within the two paths' agreement (docs/conventions.md).
        """
        self._candidates = list(candidates) if mode == "auto" else []
        self._frame_key = (target.key, tessellation)
        if not candidates:
            return False
        if mode is True:
            return True
        pixels = target.key[0][0] * target.key[0][1]
        total = 0
        for plan in candidates:
            counts = self._last_counts(plan)
            if counts is None:
                profile.sync("split")
                profile.sync("split")
                counts = plan.gpu.estimated_primitives()
            primitives, tessellated = counts
            if plan.gpu.flat_faces and tessellated >= DEFERRED_FLAT_PRIMITIVES_PER_PIXEL * pixels:
                return True
            total += primitives
        return total >= DEFERRED_PRIMITIVES_PER_PIXEL * pixels

    def _last_counts(self, plan: ObjectPlan) -> tuple[int, int] | None:
        kept = self._split_counts.get(plan.obj)
        if kept is None or kept[0] != self._count_key(plan):
            return None
        return kept[1]

    def _count_key(self, plan: ObjectPlan) -> tuple:
        return (*self._frame_key, id(plan.obj.mesh), plan.gpu.n_triangles)

    def record_counts(self, profile=NO_PROFILE) -> None:
        """Read this frame's candidates' split counts for their next frames (call once the
        frame's draws are queued: ``profile``'s "split, after the draws" reads)."""
        for plan in self._candidates:
            profile.sync("split, after the draws")
            profile.sync("split, after the draws")
            counts = plan.gpu.estimated_primitives()
            self._split_counts.put(plan.obj, (self._count_key(plan), counts))
        self._candidates = []

    @staticmethod
    def draw_target(motion: dict, target: RenderTarget) -> moderngl.Framebuffer:
        """The framebuffer of a deferred object's draws: with the motion attachment for an
        accelerated object (its records' velocities, per sample), else the colour's."""
        return target.motion_fbo() if motion["u_motion_kind"] == 2 else target.fbo

    def run(
        self, scene: Scene, target: RenderTarget, frame_uniforms: dict, materials: list[dict]
    ) -> None:
        """Shade the records the draws wrote (deferred.frag.glsl) into the one-sample image."""
        records = np.zeros(len(materials), dtype=_DEFERRED_MATERIAL)
        kinds = [int(mat["u_motion_kind"]) for mat in materials]
        for slot, mat in enumerate(materials):
            records[slot]["phong"] = mat["u_phong"]
            kind = kinds[slot]  # 2: the velocity per sample, in target.motion
            records[slot]["emission"] = (mat["u_emission"], mat["u_row_emission"], kind, 0.0)
            records[slot]["rows_reflected"] = np.frombuffer(mat["u_row_reflected"], "i4")
            records[slot]["layers_reflected"] = np.frombuffer(mat["u_layer_reflected"], "i4")
            if kind == 1:  # uniform motion: the velocity and 1/gamma formed in float64
                velocity = mat["u_object_velocity"]
                records[slot]["motion"] = (*velocity, mat["u_object_inv_gamma"])
            else:
                records[slot]["motion"] = (0.0, 0.0, 0.0, 1.0)
        if self._records is None or self._records.size < records.nbytes:
            if self._records is not None:
                self._records.release()
            self._records = self.ctx.buffer(reserve=max(records.nbytes, 4096))
        self._records.write(records.tobytes())
        self._records.bind_to_storage_buffer(16)
        samples = target.allocated_samples
        accelerated = 2 in kinds
        prog = self.programs.program(
            "fullscreen.vert.glsl",
            "deferred.frag.glsl",
            constants={
                "u_motion_kind": 0,
                "u_n_lights": len(scene.lights),
                "SAMPLES": samples,
                "DEFERRED_MOVING": int(any(kinds)),  # the branches the records need
                "DEFERRED_REST": int(not all(kinds)),
                "DEFERRED_ACCELERATED": int(accelerated),
            },
            defines=("DEFERRED_RESOLVE", *effect_defines(scene)),
        )
        for name, value in frame_uniforms.items():
            set_uniform_on(prog, name, value)
        set_uniform_on(prog, "u_gbuffer", _GBUFFER_UNIT)
        set_uniform_on(prog, "u_record_merge", DEFERRED_NORMAL_MERGE)
        target.color.use(_GBUFFER_UNIT)
        if accelerated:
            set_uniform_on(prog, "u_gbuffer_motion", _MOTION_UNIT)
            target.motion.use(_MOTION_UNIT)
        target.shaded_output().use()
        self.ctx.disable(moderngl.DEPTH_TEST)
        vao = self._vaos.get(id(prog))
        if vao is None:
            vao = self._vaos[id(prog)] = self.ctx.vertex_array(prog, [])
        vao.render(moderngl.TRIANGLES, vertices=3)
