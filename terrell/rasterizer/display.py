"""Showing rendered frames in a window: tone mapping on the GPU, overlays, screenshots.

The interactive viewer (:mod:`terrell.viewer`) renders with ``Renderer.render(...,
read=False)`` and shows the frame's texture with :meth:`Display.show`: one full-screen pass
that scales the image to the window (bilinear when it was rendered smaller), tone maps and
sRGB-encodes it as :func:`terrell.image.tone_map` and :func:`~terrell.image.srgb_encode` do
for a PNG — nothing is read back to the CPU. The tone curve comes from ``tone_map`` itself:
a table of the display luminance of grey pixels, in ln Y (:data:`CURVE_LOG_RANGE`), which
the shader interpolates linearly (error below 1e-4 of the display range). Text (the viewer's
HUD) is drawn into an RGBA image and blended over with :meth:`Display.overlay`.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..image import LUMINANCE_WEIGHTS, tone_map
from .context import load_shader, with_context_current
from .programs import set_uniform

__all__ = ["Display"]

_NON_FINITE_BINDING = 20  # display.frag.glsl's counter of non-finite texels
_IMAGE_UNIT = 0
_OVERLAY_UNIT = 1
_CURVE_UNIT = 2
#: ln Y range and samples of the tone-curve table (Y_d of Y, scene luminance after exposure).
CURVE_LOG_RANGE = (-25.0, 25.0)
CURVE_SAMPLES = 4096


def tone_curve_table() -> np.ndarray:
    """Display luminance of grey pixels of luminance exp(ln Y) on CURVE_LOG_RANGE,
    ``(CURVE_SAMPLES,) float32``: :func:`terrell.image.tone_map` at exposure 0 (a grey pixel
    keeps its ratios, so each channel is the curve's Y_d)."""
    log_y = np.linspace(*CURVE_LOG_RANGE, CURVE_SAMPLES)
    grey = np.repeat(np.exp(log_y)[None, :, None], 3, axis=-1)
    return tone_map(grey, 0.0)[0, :, 1].astype(np.float32)


class Display:
    """Draws frames and overlays into a framebuffer of ``ctx`` (a window's, usually).

    Parameters
    ----------
    ctx : moderngl.Context
        The context the frames were rendered in (the window's, shared with the Renderer).
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._setup()

    @with_context_current
    def _setup(self) -> None:
        ctx = self.ctx
        self._tone = ctx.program(
            vertex_shader=load_shader("fullscreen.vert.glsl"),
            fragment_shader=load_shader("display.frag.glsl"),
        )
        self._overlay = ctx.program(
            vertex_shader=load_shader("overlay.vert.glsl"),
            fragment_shader=load_shader("overlay.frag.glsl"),
        )
        self._tone_vao = ctx.vertex_array(self._tone, [])
        self._overlay_vao = ctx.vertex_array(self._overlay, [])
        self._counter = ctx.buffer(bytes(16))
        self._textures: dict[str, moderngl.Texture] = {}
        self._scaled: dict[tuple[int, int], moderngl.Texture] = {}  # show(): a smaller frame
        self._scaled_fbo: moderngl.Framebuffer | None = None
        self._curve = ctx.texture((CURVE_SAMPLES, 1), 1, tone_curve_table().tobytes(), dtype="f4")
        self._curve.filter = (moderngl.NEAREST, moderngl.NEAREST)
        lo, hi = CURVE_LOG_RANGE
        step = (hi - lo) / (CURVE_SAMPLES - 1)
        set_uniform(self._tone, "u_curve", _CURVE_UNIT)
        set_uniform(self._tone, "u_curve_range", (lo, step, float(CURVE_SAMPLES - 1)))
        set_uniform(self._tone, "u_luminance", tuple(float(w) for w in LUMINANCE_WEIGHTS))
        set_uniform(self._tone, "u_image", _IMAGE_UNIT)
        set_uniform(self._overlay, "u_overlay", _OVERLAY_UNIT)

    @with_context_current
    def show(
        self,
        texture: moderngl.Texture,
        framebuffer: moderngl.Framebuffer,
        exposure: float = 0.0,
    ) -> None:
        """Draw ``texture`` (linear RGB, e.g. ``RenderResult.texture``) over all of
        ``framebuffer``, tone mapped with ``exposure`` (EV stops) and sRGB encoded.

        A texture smaller than the framebuffer (dynamic resolution) is tone mapped at its own
        size into an 8-bit image, which is then scaled up (bilinear): the pass costs in
        proportion to the pixels rendered, not to the window's.
        """
        ctx = self.ctx
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        if texture.size == framebuffer.size:
            self._tone_map(texture, framebuffer, exposure)
            return
        small = self._scaled.get(texture.size)
        if small is None:
            for old in self._scaled.values():  # one size at a time
                old.release()
            if self._scaled_fbo is not None:
                self._scaled_fbo.release()
            self._scaled = {texture.size: ctx.texture(texture.size, 4)}
            small = self._scaled[texture.size]
            small.filter = (moderngl.LINEAR, moderngl.LINEAR)
            small.repeat_x = small.repeat_y = False
            self._scaled_fbo = ctx.framebuffer([small])
        self._tone_map(texture, self._scaled_fbo, exposure)
        width, height = framebuffer.size
        self._draw_rect(small, framebuffer, (0.0, 0.0, float(width), float(height)))

    def _tone_map(
        self, texture: moderngl.Texture, framebuffer: moderngl.Framebuffer, exposure: float
    ) -> None:
        ctx = self.ctx
        width, height = framebuffer.size
        framebuffer.use()
        ctx.viewport = (0, 0, width, height)
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        texture.repeat_x = texture.repeat_y = False
        texture.use(_IMAGE_UNIT)
        self._curve.use(_CURVE_UNIT)
        self._counter.bind_to_storage_buffer(_NON_FINITE_BINDING)
        set_uniform(self._tone, "u_viewport_origin", (0.0, 0.0))
        set_uniform(self._tone, "u_viewport_size", (float(width), float(height)))
        set_uniform(self._tone, "u_exposure_scale", float(2.0 ** float(exposure)))
        self._tone_vao.render(moderngl.TRIANGLES, vertices=3)

    @with_context_current
    def overlay(
        self,
        name: str,
        rgba: np.ndarray | None,
        framebuffer: moderngl.Framebuffer,
        position: tuple[int, int],
    ) -> None:
        """Blend an 8-bit sRGB RGBA image (``(h, w, 4) uint8``, first row at the top) over
        ``framebuffer`` with its top-left corner at ``position`` (pixels from the top left).

        The image is uploaded when ``rgba`` is given and kept under ``name``; ``rgba`` None
        draws the kept one again.
        """
        ctx = self.ctx
        tex = self._textures.get(name)
        if rgba is not None:
            rgba = np.ascontiguousarray(rgba, dtype=np.uint8)
            h, w = rgba.shape[:2]
            if tex is None or tex.size != (w, h):
                if tex is not None:
                    tex.release()
                tex = self._textures[name] = ctx.texture((w, h), 4)
                tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            tex.write(rgba[::-1].tobytes())  # GL rows start at the bottom
        if tex is None:
            return
        height = framebuffer.size[1]
        w, h = tex.size
        x, y = position
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._draw_rect(tex, framebuffer, (float(x), float(height - y - h), float(w), float(h)))
        ctx.disable(moderngl.BLEND)

    def _draw_rect(
        self,
        tex: moderngl.Texture,
        framebuffer: moderngl.Framebuffer,
        rect: tuple[float, float, float, float],
    ) -> None:
        """Draw ``tex`` into ``rect`` (x, y from the bottom left, width, height; pixels)."""
        width, height = framebuffer.size
        framebuffer.use()
        self.ctx.viewport = (0, 0, width, height)
        tex.use(_OVERLAY_UNIT)
        set_uniform(self._overlay, "u_rect", rect)
        set_uniform(self._overlay, "u_window", (float(width), float(height)))
        self._overlay_vao.render(moderngl.TRIANGLE_STRIP, vertices=4)

    @with_context_current
    def small_image(self, texture: moderngl.Texture, max_width: int = 160) -> np.ndarray:
        """The frame in ``texture`` reduced on the GPU (mipmaps: box-filtered halvings) to at
        most ``max_width`` pixels wide and read back, ``(h, w, 3) float32``, top row first:
        what the viewer's automatic exposure looks at (a few hundred kB, twice a second)."""
        width, height = texture.size
        level = 0
        while (width >> level) > max_width and (height >> level) > 1:
            level += 1
        texture.build_mipmaps(0, level)
        w, h = max(width >> level, 1), max(height >> level, 1)
        data = np.frombuffer(texture.read(level=level), np.float32).reshape(h, w, 4)
        return data[::-1, :, :3].copy()

    @with_context_current
    def non_finite_texels(self) -> int:
        """Texels found NaN or infinite (and shown black) since the last call; reads 4 bytes."""
        count = int(np.frombuffer(self._counter.read(4), "u4")[0])
        if count:
            self._counter.write(bytes(4))
        return count

    @with_context_current
    def screenshot(self, framebuffer: moderngl.Framebuffer) -> np.ndarray:
        """The framebuffer's pixels, ``(h, w, 3) uint8``, first row at the top."""
        width, height = framebuffer.size
        data = framebuffer.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(height, width, 3)[::-1].copy()

    @with_context_current
    def release(self) -> None:
        for obj in (
            self._tone_vao,
            self._overlay_vao,
            self._tone,
            self._overlay,
            self._counter,
            self._curve,
        ):
            obj.release()
        for tex in (*self._textures.values(), *self._scaled.values()):
            tex.release()
        self._textures.clear()
        self._scaled.clear()
        if self._scaled_fbo is not None:
            self._scaled_fbo.release()
