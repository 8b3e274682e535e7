"""The draw pass: each planned object's split drawn with its specialised programs.

The plain triangles of compute shader (2)'s split are drawn as indexed triangles (those under
a pixel shaded at their corners), the tessellated ones as patches (the control stage reads the
factors, the hardware tessellator splits, the evaluation stage interpolates in the object frame
and projects, eq 3–8), those that may wrap around the camera as patches with the fragment
check; an object at rest seen by a camera at rest directly with its own index buffer. Each
draw is shaded with Phong in the world frame and the exact spectral shift, or writes a record
for the deferred pass; a primitives-generated query is kept around each object's draw.
"""

from __future__ import annotations

import moderngl

from ..scene.model import Scene
from .compute_pass import all_at_rest
from .context import GLExtras
from .effects import effect_defines
from .frame_plan import ObjectPlan
from .programs import ShaderVariants, set_uniform_on
from .targets import RenderTarget

__all__ = ["DrawPass"]

_WIREFRAME_DEPTH_SCALE = 1.0005


class DrawPass:
    """The draw programs' variants and the reusable primitives queries of a frame's draws."""

    def __init__(self, ctx: moderngl.Context, gl: GLExtras, programs: ShaderVariants):
        self.ctx, self.gl, self.programs = ctx, gl, programs
        # Primitives-generated queries, one per object of a frame, reused from frame to frame:
        # moderngl cannot delete a query, so one made per draw would stay allocated in the
        # driver for the context's lifetime.
        self._queries: list[moderngl.Query] = []

    def query(self, index: int) -> moderngl.Query:
        """The reusable primitives-generated query of a frame's ``index``-th draw."""
        while len(self._queries) <= index:
            self._queries.append(self.ctx.query(primitives=True, samples=True))
        return self._queries[index]

    @staticmethod
    def constants(
        motion: dict,
        gouraud: bool,
        emission: bool,
        output: str = "colour",
        direct: bool = False,
        n_lights: int | None = None,
        deferred: bool = False,
    ) -> dict[str, int | float]:
        """The draw programs' constants; ``output`` is "colour", "ids" or "wireframe";
        ``direct``: the direct path (camera and object at rest); ``n_lights``: the number of
        lights (the light loop is unrolled for it); ``deferred``: the fragment stage writes
        the object's records for the deferred pass instead of colours."""
        colour = output == "colour"
        lights = {"u_n_lights": n_lights} if colour and n_lights is not None else {}
        return {
            **motion,
            **lights,
            "u_gouraud": int(gouraud and colour),
            "u_has_emission": int(emission and colour),
            "u_output_ids": int(output == "ids"),
            "u_wireframe": int(output == "wireframe"),
            "u_direct": int(direct),
            "u_deferred": int(deferred and colour),
        }

    def programs_for(self, constants: dict, defines: tuple[str, ...]) -> tuple:
        """(tessellated, plain, tessellated with the wrap check, plain shaded at the corners)
        programs of one specialisation; for the direct path only the plain one (the others
        None)."""

        def tessellated(wrap_check: int):
            return self.programs.program(
                "surface.vert.glsl",
                "surface.frag.glsl",
                "surface.tesc.glsl",
                "surface.tese.glsl",
                constants={**constants, "u_plain_path": 0, "u_wrap_check": wrap_check},
                defines=defines,
            )

        deferred = constants["u_deferred"]

        def plain(corner_list: int):
            colour = not (constants["u_output_ids"] or constants["u_wireframe"])
            # corner shading saves shading work in the draw; a deferred record needs none
            per_pixel = deferred or "ALBEDO_BASIS" in defines  # albedo.py: no corner shading
            shading = {"u_gouraud": 1} if corner_list and colour and not per_pixel else {}
            return self.programs.program(
                "plain_surface.vert.glsl",
                "surface.frag.glsl",
                constants={
                    **constants,
                    **shading,
                    "u_plain_path": 1,
                    "u_wrap_check": 0,
                    "u_corner_list": corner_list,
                },
                defines=defines,
            )

        if constants["u_direct"]:
            return None, plain(0), None, None
        return tessellated(0), plain(0), tessellated(1), plain(1)

    @staticmethod
    def colour_defines(motion: dict) -> tuple[str, ...]:
        """An object at rest seen by a camera at rest: η = 1, the colours are constants."""
        return ("REST_FRAME_COLOURS",) if all_at_rest(motion) else ()

    def run(
        self,
        scene: Scene,
        plans: list[ObjectPlan],
        looks: list,
        frame_uniforms: dict,
        target: RenderTarget,
        wire: bool,
        renderer,
        tessellation: str = "adaptive",
    ) -> list[dict[str, object]]:
        """Draw every planned object (its primitives query around its draw) into ``target``;
        returns the materials of those shaded in the deferred pass, by slot (``tessellation``:
        the frame's mode, for the deferred choice's counts)."""
        ctx = self.ctx
        ctx.patch_vertices = 3
        gouraud = getattr(scene.image, "shading", "phong") == "gouraud"
        deferred_materials: list[dict[str, object]] = []  # by slot
        mode = renderer.deferred_shading
        can_defer = [
            look is not None
            and look[1] is None  # a textured object is shaded in its draws
            and renderer.deferred.can_defer(mode, plan.motion, look[0], gouraud)
            for plan, look in zip(plans, looks, strict=True)
        ]
        defer = renderer.deferred.frame_wants(
            mode,
            [p for p, c in zip(plans, can_defer, strict=True) if c],
            target,
            tessellation,
            renderer.profile,
        )
        for plan, look, deferred in zip(plans, looks, can_defer, strict=True):
            deferred = deferred and defer
            if look is None:  # unseen or culled: an empty query keeps the stats in order
                with self.query(plan.index):
                    pass
                continue
            mat, albedo = look
            gm, motion, obj_uniforms = plan.gpu, plan.motion, plan.uniforms
            renderer.moving.bind()
            defines = self.colour_defines(motion) + effect_defines(scene)
            if albedo is not None:  # shaded per pixel, in the draws
                defines += albedo.defines
                mat = {**mat, **albedo.uniforms}
                renderer.albedo.bind(albedo)
            emits = float(mat["u_emission"]) > 0.0
            draw = gm.draw_direct if plan.direct else gm.draw
            constants = self.constants(
                motion,
                gouraud and albedo is None,
                emits,
                direct=plan.direct,
                n_lights=len(scene.lights),
                deferred=deferred,
            )
            prog = self.programs_for(constants, defines)
            uniforms = {**frame_uniforms, **obj_uniforms, **mat}
            if deferred:
                uniforms["u_deferred_slot"] = len(deferred_materials)
                deferred_materials.append({**mat, **obj_uniforms})
            for name, value in {**uniforms, "u_depth_scale": 1.0}.items():
                set_uniform_on(prog, name, value)
            cull = plan.direct and plan.uniforms["u_cull_back"]  # (compute shader (2) does
            if cull:  # the others' culling) the direct path's: the rasterizer's
                ctx.front_face, ctx.cull_face = "ccw", "back"
                ctx.enable(moderngl.CULL_FACE)
            fbo = renderer.deferred.draw_target(motion, target) if deferred else target.fbo
            if fbo is not target.fbo:
                fbo.use()
            with self.query(plan.index):
                for _ in range(draw(prog)):  # llvmpipe's batches of tessellated triangles
                    renderer.profile.sync("tessellation batches")
            if fbo is not target.fbo:
                target.fbo.use()
            if cull:
                ctx.disable(moderngl.CULL_FACE)
            if wire:
                self.wireframe(plan, uniforms, draw)
        return deferred_materials

    def wireframe(self, plan: ObjectPlan, uniforms: dict, draw) -> None:
        """The wireframe overlay of one object's draw."""
        ctx = self.ctx
        constants = self.constants(plan.motion, False, False, "wireframe", plan.direct)
        prog = self.programs_for(constants, ())
        for name, value in {**uniforms, "u_depth_scale": _WIREFRAME_DEPTH_SCALE}.items():
            set_uniform_on(prog, name, value)
        # Twice: as with one sample, where each line pixel covers all its samples, then
        # multisampled. The second alone leaves a pixel a resolve of a sample or two of the
        # line, which the tone map all but erases on a bright surface (Reinhard compresses
        # 75 % and 100 % of a bright radiance to nearly the same grey): the overlay looked
        # dotted; the first alone drops the segments shorter than a pixel (the diamond-exit
        # rule), which dense tessellations are made of.
        ctx.wireframe = True
        ctx.depth_func = ">="
        self.gl.multisample(False)
        draw(prog)
        self.gl.multisample(True)
        draw(prog)
        ctx.wireframe = False
        ctx.depth_func = ">"
