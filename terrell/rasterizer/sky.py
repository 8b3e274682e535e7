"""The sky pass: stars and an environment map behind every object (docs/sky.md).

Drawn after the objects' draws (before the deferred pass) into the same multisampled target,
with the depth test ``>=`` against the cleared far depth 0 (reversed Z) and no depth writes,
so that it shows only where no object is; added to the background colour, the alpha (the
deferred pass's "shaded" mark) kept. Shaders: ``sky_map.frag.glsl`` (a full-screen pass) and
``sky_stars.*.glsl`` (one point per star). CPU reference: :mod:`terrell.physics.sky`.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..physics import spectra
from ..physics.sky import REFERENCE_TEMPERATURE, map_colour_temperature, star_field
from ..scene.sky import FAINTEST_FLUX, Sky
from ..tolerances import SPEED_EPS
from .context import GLExtras
from .effects import effect_defines
from .lut import SpectralLUT
from .programs import ShaderVariants, set_uniform

__all__ = ["SkyPass", "MAP_UNIT", "contraction_uniform"]

#: Texture unit of the environment map.
MAP_UNIT = 4
#: The Doppler-table row every star and texel reads (the blackbody at ηT is this row at
#: ln(ηT / REFERENCE_TEMPERATURE)).
_ROW_KEY = ("emission", REFERENCE_TEMPERATURE)


def map_texels(rgb: np.ndarray) -> np.ndarray:
    """The map texture's texels ``(h, w, 4) float32``: XYZ and ln(T / T_ref) of each pixel's
    colour temperature (:func:`terrell.physics.sky.map_colour_temperature`)."""
    rgb = np.asarray(rgb, dtype=np.float64)
    xyz = spectra.linear_srgb_to_xyz(rgb.reshape(-1, 3))
    log_t = np.log(map_colour_temperature(xyz) / REFERENCE_TEMPERATURE)
    return np.concatenate([xyz, log_t[:, None]], axis=1).reshape(*rgb.shape[:2], 4).astype("f4")


def contraction_uniform(velocity: np.ndarray | None) -> tuple[float, float, float, float]:
    """``u_contraction`` of the sky shaders: (n, 1/γ) of the measured view's camera velocity,
    (0, 0, 0, 1) (no contraction) without one or at rest."""
    if velocity is None:
        return (0.0, 0.0, 0.0, 1.0)
    beta = np.asarray(velocity, dtype=np.float64)
    b = float(np.linalg.norm(beta))
    if b < SPEED_EPS:
        return (0.0, 0.0, 0.0, 1.0)
    n = beta / b
    return (float(n[0]), float(n[1]), float(n[2]), float(np.sqrt((1.0 - b) * (1.0 + b))))


class SkyPass:
    """GPU resources of the sky: the star vertex buffer and the map texture, kept while the
    scene's sky stays the same."""

    def __init__(
        self, ctx: moderngl.Context, gl: GLExtras, programs: ShaderVariants, lut: SpectralLUT
    ):
        self.ctx, self.gl, self.programs, self.lut = ctx, gl, programs, lut
        self._stars: tuple[tuple, moderngl.Buffer, int] | None = None
        self._map: tuple[int, np.ndarray, moderngl.Texture] | None = None
        self._vaos: dict[tuple[int, int], moderngl.VertexArray] = {}
        #: The measured view's camera velocity (world frame; :func:`render_view` sets it while
        #: it draws the static scene): the sky at the directions contracted along it by 1/γ.
        self.measured_velocity: np.ndarray | None = None

    def draw(self, scene, fbo: moderngl.Framebuffer, uniforms: dict[str, object]) -> bool:
        """Draw ``scene.sky`` (if any) into ``fbo`` behind what is drawn; ``uniforms``: the
        frame's camera and table uniforms. Returns whether anything was drawn."""
        sky = getattr(scene, "sky", None)
        if not isinstance(sky, Sky) or not sky.visible:
            return False
        row = self.lut.row(_ROW_KEY)
        self.lut.sync()
        defines = effect_defines(scene)
        uniforms = {**uniforms, "u_contraction": contraction_uniform(self.measured_velocity)}
        ctx = self.ctx
        fbo.use()
        fbo.depth_mask = False
        ctx.enable(moderngl.BLEND | moderngl.DEPTH_TEST)
        ctx.blend_func = (moderngl.ONE, moderngl.ONE, moderngl.ZERO, moderngl.ONE)
        ctx.depth_func = ">="  # reversed Z: only where the depth is still the far 0
        try:
            if sky.map_image is not None:
                self._draw_map(sky, row, uniforms, defines)
            if sky.stars and sky.star_count > 0:
                self._draw_stars(sky, row, uniforms, defines)
        finally:
            ctx.blend_func = moderngl.DEFAULT_BLENDING
            ctx.disable(moderngl.BLEND)
            ctx.depth_func = ">"
            fbo.depth_mask = True
        return True

    def _program(
        self, vertex: str, fragment: str, row: int, uniforms: dict, brightness: float, defines
    ):
        prog = self.programs.program(vertex, fragment, defines=defines)
        for name, value in uniforms.items():
            set_uniform(prog, name, value)
        set_uniform(prog, "u_row", row)
        set_uniform(prog, "u_brightness", float(brightness))
        return prog

    def _vao(self, prog: moderngl.Program, buffer: moderngl.Buffer | None) -> moderngl.VertexArray:
        key = (id(prog), id(buffer))
        vao = self._vaos.get(key)
        if vao is None:
            content = [] if buffer is None else [(buffer, "3f 2f", "in_direction", "in_star")]
            vao = self._vaos[key] = self.ctx.vertex_array(prog, content)
        return vao

    def _draw_map(self, sky: Sky, row: int, uniforms: dict, defines: tuple[str, ...]) -> None:
        image = sky.map_image
        if self._map is None or self._map[1] is not image:
            if self._map is not None:
                self._map[2].release()
            texels = map_texels(image)
            h, w = texels.shape[:2]
            tex = self.ctx.texture((w, h), 4, np.ascontiguousarray(texels).tobytes(), dtype="f4")
            tex.repeat_x, tex.repeat_y = True, False
            tex.build_mipmaps()
            tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            tex.anisotropy = 16.0
            self._map = (id(image), image, tex)
        prog = self._program(
            "fullscreen.vert.glsl", "sky_map.frag.glsl", row, uniforms, sky.map_brightness, defines
        )
        self._map[2].use(MAP_UNIT)
        set_uniform(prog, "u_map", MAP_UNIT)
        self._vao(prog, None).render(moderngl.TRIANGLES, vertices=3)

    def _draw_stars(self, sky: Sky, row: int, uniforms: dict, defines: tuple[str, ...]) -> None:
        key = (sky.star_count, sky.seed)
        if self._stars is None or self._stars[0] != key:
            self._release_stars()
            field = star_field(sky.star_count, sky.seed, FAINTEST_FLUX)
            data = np.concatenate(
                [
                    field.directions,
                    np.log(field.temperatures / REFERENCE_TEMPERATURE)[:, None],
                    field.solid_angles[:, None],
                ],
                axis=1,
            )
            self._stars = (
                key,
                self.ctx.buffer(np.ascontiguousarray(data, dtype="f4").tobytes()),
                len(field),
            )
        prog = self._program(
            "sky_stars.vert.glsl",
            "sky_stars.frag.glsl",
            row,
            uniforms,
            sky.star_brightness,
            defines,
        )
        self.ctx.point_size = 2.0  # the 2 x 2 pixels around each star (the tent splat)
        self.gl.multisample(False)  # each fragment covers its pixel's samples, the flux kept
        try:
            self._vao(prog, self._stars[1]).render(moderngl.POINTS, vertices=self._stars[2])
        finally:
            self.gl.multisample(True)

    def _release_stars(self) -> None:
        if self._stars is None:
            return
        buffer = self._stars[1]
        for key in [k for k in self._vaos if k[1] == id(buffer)]:
            self._vaos.pop(key).release()
        buffer.release()
        self._stars = None

    def release(self) -> None:
        self._release_stars()
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        if self._map is not None:
            self._map[2].release()
            self._map = None
