"""The relativistic rasterizer: GPU resources owned here, synced from the scene each frame.

A frame (:meth:`Renderer.render`, PAPER.md §3.4, fig. 6) is these passes:

1. **plan** (CPU, :mod:`~terrell.rasterizer.frame_plan`): each object's buffers, uniforms,
   motion table and path — unseen, culled (:meth:`MovingObjects.bounds`), direct (camera
   and object at rest) or computed — and its material's Doppler-table rows;
2. **compute** (:mod:`~terrell.rasterizer.compute_pass`): compute shader (1) projects every
   vertex once (eq 3–7, retarded time eq 14–15), compute shader (2) computes each edge's
   tessellation factor (eq 10 / 11), then per triangle the inner factor, the culling and the
   split of the draw into four lists with indirect commands (docs/conventions.md), each stage
   for all objects before the next;
3. **draw** (:mod:`~terrell.rasterizer.draw_pass`): the lists (untessellated triangles
   directly, the others as patches: the control stage reads the factors, the hardware
   tessellator splits, the evaluation stage interpolates in the object frame and projects),
   shaded with Phong in the world frame and the exact spectral shift — or, for dense objects
   at rest (camera moving) or in uniform motion, writing a record;
4. **sky** (:mod:`~terrell.rasterizer.sky`) behind the objects;
5. **deferred** (:mod:`~terrell.rasterizer.deferred`): a full-screen pass shading the
   records (:attr:`Renderer.deferred_shading`);
6. **finish**: statistics (one read of the counters and queries), resolve and read-back.

Every stage is compiled per combination of per-draw settings
(:mod:`terrell.rasterizer.programs`). The image is rendered into a float framebuffer (linear
scene-referred RGB) with a 32-bit float reversed-Z depth buffer and optional MSAA
(:mod:`~terrell.rasterizer.targets`). A :class:`~terrell.rasterizer.frame_profile.FrameProfile`
set as :attr:`Renderer.profile` times the passes.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import moderngl
import numpy as np

from ..diagnostics import warn_frame
from ..errors import RenderError
from ..physics import spectra
from ..physics.lorentz import one_minus_beta_squared
from ..physics.projection import (
    TESSELLATION_MODES,
    FrameCamera,
    edge_magnification,
)
from ..scene.framing import frame_camera
from ..scene.meshes import Mesh
from ..scene.model import MSAA_SAMPLES, Scene, validate_scene
from ..scene.ranges import MAX_LIGHTS
from ..tolerances import (
    BEHIND_CAMERA_W,
    MAX_FRAGMENT_ERROR_FRACTION,
    MAX_FRAGMENT_ERROR_PX,
    SPEED_EPS,
    VERTEX_SHADING_BELOW_PX,
    VIEW_CULL_MAX_SPREAD,
)
from .albedo import AlbedoResources
from .baseline import PlainPipeline, rest_frame_rgb
from .compute_pass import ComputePass, all_at_rest
from .context import (
    GLExtras,
    create_context,
    gl_info,
    load_shader,
    register_includes,
    with_context_current,
)
from .deferred import DeferredPass
from .draw_pass import DrawPass
from .effects import render_view
from .frame_guard import restores_on_failure, warn_unseen
from .frame_plan import ObjectPlan
from .frame_profile import NO_PROFILE
from .gpu_mesh import GPUMesh, MeshArrays, MeshUses, WorkArrays, storage_alignment
from .lut import (
    LUT_2D_UNIT,
    SpectralLUT,
    SpectralLUT2D,
    emission_key,
    light_row_key,
    reflected_key,
)
from .motion_table import NoRetardedTime
from .moving import MovingObjects
from .programs import ShaderVariants, caps_bytes, mat3_bytes, set_uniform_on
from .resource_cache import ResourceCache
from .result import ObjectStats, RenderResult
from .sample_pattern import NO_COVERAGE
from .sky import SkyPass
from .targets import RenderTarget, RenderTargets
from .view_caps import ViewCaps

__all__ = ["Renderer", "RenderResult", "ObjectStats", "MAX_LIGHTS"]

_MODE_CODE = {"off": 0, "adaptive": 1, "outline": 2}


def _samples(samples) -> int:
    """The ``samples`` argument of a frame, as ``image.samples`` allows it."""
    integral = isinstance(samples, numbers.Integral) and not isinstance(samples, bool)
    if not (integral and samples in MSAA_SAMPLES):
        raise RenderError(
            f"samples: expected one of {', '.join(map(str, MSAA_SAMPLES))}, got {samples!r}"
        )
    return int(samples)


class Renderer:
    """Owns an OpenGL context and the GPU resources; renders scenes frame by frame.

    Parameters
    ----------
    ctx : moderngl.Context, optional
        An existing OpenGL 4.5 context (e.g. a window's). By default a standalone headless
        context is created (EGL on Linux).

    Examples
    --------
    >>> renderer = Renderer()                          # doctest: +SKIP
    >>> result = renderer.render(scene, time=2.0)      # doctest: +SKIP
    >>> result.image.shape                             # doctest: +SKIP
    (480, 640, 3)
    """

    def __init__(self, ctx: moderngl.Context | None = None):
        self.ctx = ctx if ctx is not None else create_context()
        self._owns_ctx = ctx is None
        self._setup()

    @with_context_current
    def _setup(self) -> None:
        """GL state, programs and tables (the context current: it may be another's)."""
        self.gl = GLExtras(self.ctx)
        self.gl.use_reversed_depth()
        self.max_tessellation_level = self.gl.max_tessellation_level
        #: Untessellated triangles with every edge shorter than this (pixels) are shaded at
        #: their corners (tolerances.VERTEX_SHADING_BELOW_PX); 0: always per pixel.
        self.vertex_shading_below_px = VERTEX_SHADING_BELOW_PX
        #: Camera and object at rest: draw the mesh directly, projected in the vertex stage,
        #: without the compute passes (False: always through them, as when anything moves).
        self.direct_at_rest = True
        #: Shade objects at rest seen by a moving camera, and moving objects (Phong, not
        #: blinking; deferred.py), in a deferred pass after the draws, once per
        #: distinct record of each pixel, instead of in their draws: True, False, or "auto"
        #: (the default): when an object's split draws many primitives per pixel
        #: (tolerances.DEFERRED_PRIMITIVES_PER_PIXEL; DEFERRED_FLAT_PRIMITIVES_PER_PIXEL
        #: tessellated ones for a mesh of flat faces). The pass costs about one full-screen
        #: shading; dense meshes cost the draws much more than that (docs/benchmarks.md).
        self.deferred_shading: bool | str = "auto"
        #: Skip the triangles of objects at rest that show nothing within
        #: tolerances.VIEW_CULL_MARGIN_PX of the image (compute shader (2)); False: draw
        #: them all (the picture is the same).
        self.view_culling = True
        #: Leave out the untessellated triangles seen from behind of closed meshes (every
        #: edge shared by two triangles, wound counter-clockwise seen from outside) while
        #: the camera is outside them: a closed opaque surface hides them (compute shader
        #: (2)); False: draw them (the picture is the same).
        self.back_face_culling = True
        #: Leave out the untessellated triangles that cover no sample point of any pixel
        #: (compute shader (2), sample_pattern.py): they make no fragment; False: draw them
        #: (the picture is the same).
        self.coverage_culling = True
        register_includes(self.ctx)
        self.programs = ShaderVariants(self.ctx)
        self.compute = ComputePass(self.ctx, self.programs)
        self.draw = DrawPass(self.ctx, self.gl, self.programs)
        #: a FrameProfile (frame_profile.py) to record where each frame's time goes
        self.profile = NO_PROFILE
        # The most common variants (an object at rest, Phong) now, so that a broken shader
        # fails here; the others are compiled when first needed.
        rest = {"u_motion_kind": 0}
        self.compute.programs_for(rest, "adaptive")
        self.draw.programs_for(self.draw.constants(rest, gouraud=False, emission=False), ())
        self.lut = SpectralLUT(self.ctx)
        self.lut2d = SpectralLUT2D(self.ctx)
        self.moving = MovingObjects(self.ctx)
        self.sky = SkyPass(self.ctx, self.gl, self.programs, self.lut)
        self.albedo = AlbedoResources(self.ctx)  # vertex colours and textures (albedo.py)
        self.lut2d.sync()
        #: the meshes' GPU buffers, released once the program drops the Mesh (weak keys)
        #: every mesh's gathered arrays and every object's work buffers, regions of shared
        #: arrays (gpu_mesh.py), so that a compute stage is one dispatch for a batch
        self.mesh_arrays = MeshArrays(self.ctx)
        self.work_arrays = WorkArrays(self.ctx, storage_alignment(self.gl))
        self._meshes: ResourceCache[MeshUses] = ResourceCache(self._release_mesh)
        self._targets = RenderTargets(self.ctx, self.gl)
        self._plain: PlainPipeline | None = None
        self.deferred = DeferredPass(self.ctx, self.programs)
        self._caps: tuple[FrameCamera | None, dict[str, object]] = (None, {})  # _camera_caps
        self._view_caps = ViewCaps()
        #: Number of objects the last frame shaded in the deferred pass.
        self.last_frame_deferred = 0

    # -- resources -------------------------------------------------------------------------

    def _gpu_mesh(self, mesh: Mesh, use: int = 0) -> GPUMesh:
        """The buffers of ``mesh`` for its ``use``-th object in a frame (gpu_mesh.py)."""
        uses = self._meshes.get(mesh)
        if uses is None:
            uses = self._meshes.put(
                mesh, MeshUses(self.ctx, mesh, self.mesh_arrays, self.work_arrays)
            )
        return uses.use(use)

    def _release_mesh(self, uses: MeshUses) -> None:
        if self._plain is not None:
            for gm in uses.uses:
                self._plain.forget(gm)
        uses.release()

    def _primitives_query(self, index: int) -> moderngl.Query:
        """The reusable primitives-generated query of a frame's ``index``-th draw."""
        return self.draw.query(index)

    def _render_target(self, size: tuple[int, int], samples: int) -> RenderTarget:
        """The render target of this size and sample count (targets.py: the last two kept)."""
        return self._targets.get(size, samples)

    def forget_history(self) -> None:
        """Forget the retarded-time history of moving objects (initial guesses 2 and 3)."""
        self.moving.forget_history()

    def forget_mesh(self, mesh: Mesh) -> None:
        """Release the GPU buffers of one mesh (if it has any)."""
        self._meshes.discard(mesh)

    def forget_meshes(self) -> None:
        """Release the GPU buffers of every mesh seen so far (those of meshes the program no
        longer holds are released at the next frame without this)."""
        self._meshes.clear()

    def release(self) -> None:
        """Release all GPU resources (and the context, if this renderer created it)."""
        with self.ctx:
            self._release_resources()
        if self._owns_ctx:
            self.ctx.release()

    def _release_resources(self) -> None:
        self.forget_meshes()
        self.mesh_arrays.release()
        self.work_arrays.release()
        self._targets.release()
        self.lut.release()
        self.lut2d.release()
        self.moving.release()
        self.sky.release()
        self.albedo.release()
        if self._plain is not None:
            self._plain.release()
        self.deferred.release()
        self.compute.release()
        self.programs.release()

    @with_context_current
    def info(self) -> dict[str, object]:
        """GL renderer, version and limits."""
        return gl_info(self.ctx)

    # -- uniforms --------------------------------------------------------------------------

    def _camera_uniforms(self, cam: FrameCamera, max_factor: int) -> dict[str, object]:
        beta = np.asarray(cam.velocity, dtype=np.float64)
        b = float(np.linalg.norm(beta))
        if b < SPEED_EPS:
            n, b, g, inv_g2 = (0.0, 0.0, 0.0), 0.0, 1.0, 1.0
        else:
            inv_g2 = one_minus_beta_squared(beta)
            n, g = tuple(beta / b), 1.0 / math.sqrt(inv_g2)
        return {
            "u_beta_dir": n,
            "u_beta": b,
            "u_gamma": g,
            "u_inv_gamma2": inv_g2,
            "u_view": mat3_bytes(cam.view_rotation()),
            "u_proj": (cam.focal / cam.aspect, cam.focal, cam.near),
            "u_viewport": (float(cam.width), float(cam.height)),
            "u_max_factor": float(max_factor),
            "u_front_w": cam.near * (1.0 + BEHIND_CAMERA_W),
            "u_focal_px": cam.focal * cam.height / 2.0,
            "u_edge_magnification": edge_magnification(cam),
            "u_view_cull_max_spread": VIEW_CULL_MAX_SPREAD,
            "u_vertex_shading_px": float(self.vertex_shading_below_px),
            "u_max_fragment_error": max(
                MAX_FRAGMENT_ERROR_PX,
                MAX_FRAGMENT_ERROR_FRACTION * math.hypot(cam.width, cam.height),
            ),
        }

    def _world_caps(self, cam: FrameCamera) -> np.ndarray:
        """The world-frame directions seen beyond each image edge (object view culling)."""
        return self._view_caps.outside(cam)

    def _camera_caps(self, cam: FrameCamera) -> dict[str, object]:
        """Compute shader (2)'s caps of the camera ``cam``: the directions seen behind it and
        (objects at rest: the world frame's) beyond each image edge; _object_uniforms sets a
        moving object's own. Computed when an object first needs them in a frame (the direct
        path at rest does not), kept for the rest of it."""
        if self._caps[0] is not cam:
            outside = self._view_caps.outside(cam) if self.view_culling else None
            caps = {
                "u_behind_cap": self._view_caps.behind(cam),
                "u_outside_caps": caps_bytes(outside),
            }
            self._caps = (cam, caps)
        return self._caps[1]

    # -- specialised programs (render/programs.py) -------------------------------------------

    @staticmethod
    def _motion_constants(obj_uniforms: dict[str, object], cam_uniforms: dict[str, object]):
        """The per-object constants every stage is specialised on: the motion kind (and for
        moving objects the spin kind and solver), and a camera at rest."""
        kind = int(obj_uniforms["u_motion_kind"])
        constants: dict[str, int | float] = {"u_motion_kind": kind}
        if kind != 0:
            constants["u_spin_kind"] = int(obj_uniforms["u_spin_kind"])
            constants["u_solver"] = int(obj_uniforms["u_solver"])
            if obj_uniforms.get("u_retarded_double"):  # motion.glsl's float64 path
                constants["u_retarded_double"] = 1
        if cam_uniforms["u_beta"] == 0.0:
            constants["u_beta"] = 0.0
        return constants

    def _is_direct(self, motion: dict) -> bool:
        """Camera and object at rest: the mesh is drawn directly with the ordinary
        perspective transform in the vertex stage, without compute passes (eq 3-7 reduce to
        it, and no edge needs splitting)."""
        return self.direct_at_rest and all_at_rest(motion)

    # -- the frame's plan (frame_plan.py) ----------------------------------------------------

    def _plan_frame(
        self, scene: Scene, cam: FrameCamera, cam_uniforms: dict, advance: bool, force: bool = False
    ) -> list[ObjectPlan]:
        """Each object's plan: its buffers, uniforms, specialisation and path (the CPU side
        of the frame, before any dispatch). ``force``: the compute stages also for the
        direct path and culled objects (:meth:`project` reads their results)."""
        uses: dict[int, int] = {}  # by mesh: objects so far (each gets its own work buffers)
        plans = []
        slots = 0
        for index, obj in enumerate(scene.objects):
            k = uses.get(id(obj.mesh), 0)
            uses[id(obj.mesh)] = k + 1
            plan = ObjectPlan(index, obj, self._gpu_mesh(obj.mesh, k))
            with self.profile.object(obj.name):
                try:
                    plan.uniforms = self._object_uniforms(scene, obj, plan.gpu, cam, advance)
                    plan.uniforms.update(plan.gpu.work_uniforms())
                except NoRetardedTime as exc:  # it cannot be seen at this t̂: warn, draw nothing
                    if force:
                        raise
                    if advance:
                        warn_unseen(scene, obj, exc)
                    plan.unseen = True
                    plans.append(plan)
                    continue
                plan.motion = self._motion_constants(plan.uniforms, cam_uniforms)
                plan.moving = plan.uniforms["u_motion_kind"] != 0
                if plan.moving:
                    plan.counter_slot = slots
                    plan.uniforms["u_counter_slot"] = slots
                    slots += 1
                plan.direct = self._is_direct(plan.motion) and not force
                bounds = self.moving.bounds(obj, plan.uniforms, plan.gpu.radius)
                if self.view_culling and not force:
                    plan.culled = self.moving.outside_view(bounds, self._world_caps(cam))
                    if plan.culled:
                        self.moving.skip_frame(obj)
                # a closed mesh seen from outside: its triangles seen from behind are hidden
                plan.uniforms.update(
                    self.moving.back_face_uniforms(
                        obj,
                        plan.gpu,
                        self.back_face_culling and not force,  # project(): all factors
                        bounds is not None,
                        cam.time,
                        cam.position,
                    )
                )
            plans.append(plan)
        self.moving.begin_frame(slots)
        return plans

    def _run_compute(
        self,
        plans: list[ObjectPlan],
        cam: FrameCamera,
        cam_uniforms: dict,
        mode: str,
        project_only: bool = False,
        coverage: dict | None = None,
    ) -> None:
        """The compute stages of every planned object (compute_pass.py); ``coverage``: the
        coverage test's uniforms for the draw target (RenderTargets.coverage), None to draw
        every triangle."""
        frame = {**self._camera_caps(cam), **cam_uniforms, **(coverage or NO_COVERAGE)}
        self.compute.run(plans, frame, mode, self.moving.bind, self.profile, project_only)

    def _object_uniforms(
        self, scene: Scene, obj, gm: GPUMesh, cam: FrameCamera, advance: bool
    ) -> dict[str, object]:
        settings = getattr(scene, "retarded_time", None)
        uniforms = self.moving.uniforms(obj, gm.n_vertices, gm.radius, cam, settings, advance)
        if int(uniforms["u_motion_kind"]) != 0:
            # View culling's caps in the rest frame of an object in uniform motion without
            # spin (projection.py: outside_view_caps); none for the others
            caps = None
            uniform_motion = uniforms["u_motion_kind"] == 1 and uniforms["u_spin_kind"] == 0
            if self.view_culling and uniform_motion:
                velocity = np.asarray(uniforms["u_object_velocity"], dtype=np.float64)
                caps = self._view_caps.outside(cam, velocity)
            uniforms["u_outside_caps"] = caps_bytes(caps)
        return uniforms

    def _max_factor(self, scene: Scene) -> int:
        cap = scene.image.max_tessellation
        return int(min(self.max_tessellation_level, cap if cap else self.max_tessellation_level))

    def _shading_uniforms(self, scene: Scene) -> dict[str, object]:
        lights = scene.lights
        if len(lights) > MAX_LIGHTS:
            where = f"{scene.path}: " if getattr(scene, "path", None) else ""
            raise RenderError(
                f"{where}lights: at most {MAX_LIGHTS} lights are supported, got {len(lights)}"
            )
        to_light = np.zeros((MAX_LIGHTS, 3), "f4")
        intensity = np.zeros(MAX_LIGHTS, "f4")
        light_rows = np.zeros(MAX_LIGHTS, "i4")
        for i, light in enumerate(lights):
            d = np.asarray(light.direction, dtype=np.float64)
            to_light[i] = -d / np.linalg.norm(d)
            intensity[i] = light.intensity
            light_rows[i] = self.lut.row(light_row_key(light))
        return {
            "u_n_lights": len(lights),
            "u_light_to": to_light.tobytes(),
            "u_light_intensity": intensity.tobytes(),
            "u_row_light": light_rows.tobytes(),
            "u_xyz_to_rgb": mat3_bytes(spectra.XYZ_TO_LINEAR_SRGB),
        }

    def _material_uniforms(self, scene: Scene, material, moving: bool) -> dict[str, object]:
        rows = np.zeros(MAX_LIGHTS, "i4")
        for i, light in enumerate(scene.lights):
            rows[i] = self.lut.row(reflected_key(material, light))
        emission_row = self.lut.row(emission_key(material))
        layers = np.zeros(MAX_LIGHTS, "i4")
        if moving:
            for i, light in enumerate(scene.lights):
                layers[i] = self.lut2d.layer(material, light)
        rest_reflected = np.zeros((MAX_LIGHTS, 3), "f4")
        rest_light = np.zeros((MAX_LIGHTS, 3), "f4")
        for i, light in enumerate(scene.lights):
            rest_reflected[i] = rest_frame_rgb(reflected_key(material, light))
            rest_light[i] = rest_frame_rgb(light_row_key(light))
        return {
            "u_rest_reflected_rgb": rest_reflected.tobytes(),
            "u_rest_light_rgb": rest_light.tobytes(),
            "u_rest_emission_rgb": rest_frame_rgb(emission_key(material)),
            "u_layer_reflected": layers.tobytes(),
            "u_blink": (
                float(getattr(material, "blink_period", 0.0)),
                float(getattr(material, "blink_duty", 0.5)),
            ),
            "u_row_reflected": rows.tobytes(),
            "u_row_emission": emission_row,
            "u_phong": (
                float(material.ambient),
                float(material.diffuse),
                float(material.specular),
                float(material.shininess),
            ),
            "u_emission": float(material.emission),
        }

    @with_context_current
    @restores_on_failure
    def render(
        self,
        scene: Scene,
        time: float | None = None,
        size: tuple[int, int] | None = None,
        tessellation: str | None = None,
        wireframe: bool | None = None,
        samples: int | None = None,
        ids: bool = False,
        read: bool = True,
    ) -> RenderResult:
        """Render one frame.

        Parameters
        ----------
        scene : Scene
        time : float, optional
            World time t̂ of the frame (default ``scene.camera.time``).
        size : (int, int), optional
            (width, height) overriding the scene's image size.
        tessellation : {"adaptive", "outline", "off"}, optional
            Overrides ``scene.image.tessellation``.
        wireframe : bool, optional
            Overlay the tessellated triangles (default ``scene.image.wireframe``).
        samples : int, optional
            MSAA samples (default ``scene.image.samples``).
        ids : bool
            Also render an identification pass (one sample per pixel, no wireframe):
            ``.object_ids`` and ``.triangle_ids``, ``(height, width) int32``, -1 where no object
            covers the pixel centre.
        read : bool
            Read the image back (default). False: leave it on the GPU, ``.texture`` (for a
            window that displays it; ``.image`` is None).

        Returns
        -------
        RenderResult
            ``.image`` is ``(height, width, 3) float32`` linear RGB, finite.

        Warns
        -----
        terrell.errors.SceneWarning
            No light and no emission, or nothing in view (``terrell.diagnostics``).
        """
        validate_scene(scene)  # scenes built in Python get the loader's checks and messages
        if scene.effects.view != "seen":  # measured / classical: a static scene (effects.py)
            options = {"tessellation": tessellation, "wireframe": wireframe, "samples": samples}
            return render_view(self, scene, time, size, ids=ids, **options)
        mode = tessellation or scene.image.tessellation
        if mode not in TESSELLATION_MODES:
            raise RenderError(
                f"unknown tessellation mode {mode!r} (expected one of: "
                f"{', '.join(TESSELLATION_MODES)})"
            )
        wire = scene.image.wireframe if wireframe is None else wireframe
        cam = frame_camera(scene, time, size)
        target = self._render_target(
            (cam.width, cam.height), scene.image.samples if samples is None else _samples(samples)
        )
        profile = self.profile
        profile.begin_frame()
        try:
            with profile.stage("prepare"):
                cam_uniforms = self._camera_uniforms(cam, self._max_factor(scene))
                plans = self._plan_frame(scene, cam, cam_uniforms, advance=True)
                shading = self._shading_uniforms(scene)  # the lights' Doppler-table rows
                looks = [self._object_look(scene, p) for p in plans]  # the materials' rows
                self.lut.sync()
                self.lut2d.sync()
                frame_uniforms = self._frame_uniforms(scene, cam_uniforms, shading)
            # a wireframe draws its triangles' edges whatever samples they cover
            covers = self.coverage_culling and not wire
            coverage = self._targets.coverage(target) if covers else None
            self._run_compute(plans, cam, cam_uniforms, mode, coverage=coverage)
            self._begin_frame(scene, target)
            with profile.stage("draw"):
                deferred = self.draw.run(
                    scene, plans, looks, frame_uniforms, target, wire, self, mode
                )
            with profile.stage("sky"):  # behind the objects (rasterizer/sky.py)
                self.sky.draw(scene, target.fbo, frame_uniforms)
            if deferred:
                with profile.stage("deferred"):
                    self.deferred.run(scene, target, frame_uniforms, deferred)
            self.last_frame_deferred = len(deferred)
            with profile.stage("finish"):
                self.deferred.record_counts(profile)  # for the next frame's choice
                result = RenderResult(
                    image=None,
                    camera=cam,
                    tessellation=mode,
                    objects=self._frame_stats(scene, plans),
                    exposure=scene.image.exposure,
                    background=scene.image.background,
                )
                shaded = bool(deferred)
                if read:
                    result.image = self._read(target, shaded)
                else:
                    result.texture = target.resolve(shaded)[1]
        finally:
            profile.end_frame()
        if ids:
            result.object_ids, result.triangle_ids = self._render_ids(scene, cam, mode)
        warn_frame(scene, result, stacklevel=5)  # render, 2 decorators, caller
        return result

    def _frame_uniforms(self, scene: Scene, cam_uniforms: dict, shading: dict) -> dict:
        """The uniforms every draw of the frame shares: camera, lights, Doppler tables (once
        every row of the frame is in them)."""
        self.lut2d.texture.use(LUT_2D_UNIT)
        return {
            **cam_uniforms,
            **shading,
            **self.lut.uniforms(),
            **self.lut2d.uniforms(),
            "u_lut2d": LUT_2D_UNIT,
            "u_wireframe_color": tuple(float(c) for c in scene.image.wireframe_color),
        }

    def _object_look(self, scene: Scene, plan: ObjectPlan):
        """(material uniforms, albedo) of a drawn object (its Doppler-table rows; albedo.py:
        vertex colours and textures), None for one not drawn."""
        if not plan.draws:
            return None
        obj = plan.obj
        moving = self.moving.kinds(obj)[0] != "static"
        mat = self._material_uniforms(scene, obj.material, moving)
        albedo = self.albedo.prepare(scene, obj, self.lut, self.lut2d, moving)
        return mat, albedo

    def _frame_stats(self, scene: Scene, plans: list[ObjectPlan]) -> list[ObjectStats]:
        """Each object's statistics: its primitives query and retarded-time counters, read
        once every draw is queued (one wait for the GPU, then the rest are ready)."""
        settings = getattr(scene, "retarded_time", None)
        slots = sum(p.moving for p in plans)
        self.profile.sync("counters")
        counters = self.moving.read_counters(slots)
        stats = []
        for plan in plans:
            query = self._primitives_query(plan.index)
            self.profile.sync("query")
            retarded = None
            if plan.moving:
                row = np.zeros(4, "u4") if plan.culled else counters[plan.counter_slot]
                retarded = self.moving.stats(plan.obj, plan.gpu.n_vertices, settings, row)
            primitives, visible = (
                (query.primitives, query.samples > 0) if plan.draws else (0, False)
            )
            triangles = plan.gpu.n_triangles
            stats.append(ObjectStats(plan.obj.name, triangles, int(primitives), retarded, visible))
        return stats

    def _render_ids(self, scene: Scene, cam: FrameCamera, mode: str):
        """Identification pass; the compute buffers of every object are recomputed."""
        target = self._render_target((cam.width, cam.height), 0)
        cam_uniforms = self._camera_uniforms(cam, self._max_factor(scene))
        plans = self._plan_frame(scene, cam, cam_uniforms, advance=False)
        coverage = self._targets.coverage(target) if self.coverage_culling else None
        self._run_compute(plans, cam, cam_uniforms, mode, coverage=coverage)
        target.fbo.use()
        target.fbo.clear(-1.0, -1.0, 0.0, 0.0, depth=0.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = ">"
        for plan in plans:
            if not plan.draws:
                continue
            self.moving.bind()
            constants = self.draw.constants(plan.motion, False, False, "ids", plan.direct)
            prog = self.draw.programs_for(constants, ())
            uniforms = {**cam_uniforms, **plan.uniforms, "u_depth_scale": 1.0}
            for name, value in {**uniforms, "u_object_index": plan.index}.items():
                set_uniform_on(prog, name, value)
            (plan.gpu.draw_direct if plan.direct else plan.gpu.draw)(prog)
        data = target.read()
        return data[..., 0].astype(np.int32), data[..., 1].astype(np.int32)

    def _begin_frame(self, scene: Scene, target: RenderTarget) -> None:
        target.fbo.use()
        bg = tuple(float(c) for c in scene.image.background)
        target.fbo.clear(*bg, -1.0, depth=0.0)  # alpha -1: a shaded sample (deferred pass)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        self.ctx.depth_func = ">"  # reversed Z: larger depth is nearer

    @staticmethod
    def _read(target: RenderTarget, shaded: bool = False) -> np.ndarray:
        image = target.read(shaded)
        if not np.all(np.isfinite(image)):  # the shaders guard against this; never hide it
            raise RenderError("the GPU produced non-finite pixel values")
        return image

    @with_context_current
    @restores_on_failure
    def render_plain(
        self,
        scene: Scene,
        time: float | None = None,
        size: tuple[int, int] | None = None,
        samples: int | None = None,
    ) -> RenderResult:
        """Render with the plain non-relativistic pipeline (``terrell.rasterizer.baseline``).

        The camera's velocity is ignored: ordinary perspective from f(t̂), RGB Phong with the
        rest-frame colours, no tessellation; a sky as seen at rest. At β = 0 it equals
        :meth:`render`. It is the baseline of ``terrell bench`` (docs/benchmarks.md).

        Parameters
        ----------
        scene : Scene
        time : float, optional
            World time t̂ of the frame (default ``scene.camera.time``).
        size : (int, int), optional
            (width, height) in pixels overriding the scene's image size.
        samples : int, optional
            MSAA samples (default ``scene.image.samples``).

        Returns
        -------
        RenderResult
            ``.image`` is ``(height, width, 3) float32`` linear RGB; ``.tessellation`` is
            ``"off"``.
        """
        validate_scene(scene)  # as render() does
        cam = frame_camera(scene, time, size)
        target = self._render_target(
            (cam.width, cam.height), scene.image.samples if samples is None else _samples(samples)
        )
        if self._plain is None:
            self._plain = PlainPipeline(
                self.ctx, load_shader("plain.vert.glsl"), load_shader("plain.frag.glsl")
            )
        plain = self._plain
        self._begin_frame(scene, target)
        plain.set_lights(scene)
        triangles = []
        for index, obj in enumerate(scene.objects):
            gm = self._gpu_mesh(obj.mesh)
            plain.set_object(scene, obj, cam)
            with self._primitives_query(index):
                plain.vao(gm).render(moderngl.TRIANGLES)
            triangles.append(gm.n_triangles)
        rest = dataclasses.replace(cam, velocity=np.zeros(3))  # the sky unshifted, unaberrated
        sky = {**self._camera_uniforms(rest, 1), **self._shading_uniforms(scene)}
        self.sky.draw(scene, target.fbo, {**sky, **self.lut.uniforms()})
        stats = [
            ObjectStats(obj.name, n, int(self._primitives_query(i).primitives))
            for i, (obj, n) in enumerate(zip(scene.objects, triangles, strict=True))
        ]
        return RenderResult(
            image=self._read(target),
            camera=cam,
            tessellation="off",
            objects=stats,
            exposure=scene.image.exposure,
            background=scene.image.background,
        )

    @with_context_current
    @restores_on_failure
    def project(
        self,
        scene: Scene,
        time: float | None = None,
        size: tuple[int, int] | None = None,
        tessellation: str | None = None,
        advance: bool = False,
    ) -> list[dict[str, np.ndarray]]:
        """Run only the compute stages and read their results back (for tests and tools).

        Parameters
        ----------
        scene : Scene
        time : float, optional
            World time t̂ (default ``scene.camera.time``).
        size : (int, int), optional
            (width, height) in pixels (default the scene's).
        tessellation : {"adaptive", "outline", "off"}, optional
            Default ``scene.image.tessellation``.
        advance : bool
            Count this as a new frame for the retarded-time history (initial guesses 2, 3).

        Returns
        -------
        list of dict, one per object, with ``clip`` (n, 4), ``eta`` (n,) (the camera's
        Doppler factor against the world frame), ``delay`` (n,) (t̂ − t of the emission),
        ``iterations`` (n,), ``converged`` (n,) bool, ``emission_offset`` (n, 3)
        (h(t) − f(t̂)) and ``factors`` (m, 4) (outer factors of the edges opposite corners
        0, 1, 2, and the inner factor).
        """
        mode = tessellation or scene.image.tessellation
        cam = frame_camera(scene, time, size)
        cam_uniforms = self._camera_uniforms(cam, self._max_factor(scene))
        plans = self._plan_frame(scene, cam, cam_uniforms, advance=advance, force=True)
        self._run_compute(plans, cam, cam_uniforms, mode)
        out = []
        for plan in plans:
            gm = plan.gpu
            proj = gm.read_projected()[: gm.n_vertices]
            fac = gm.read_factors()
            out.append(
                {
                    "clip": proj[:, :4].copy(),
                    "eta": proj[:, 4].copy(),
                    "delay": proj[:, 5].copy(),
                    "iterations": proj[:, 6].astype(np.int64),
                    "converged": proj[:, 7] > 0.5,
                    "emission_offset": proj[:, 8:11].copy(),
                    "factors": fac,
                }
            )
        return out
