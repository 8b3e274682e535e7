"""Render targets: the multisampled float colour and reversed-Z float depth framebuffer of a
frame, its one-sample resolve, and the few kept between frames."""

from __future__ import annotations

import moderngl
import numpy as np

from .context import GL_SUBPIXEL_BITS, GLExtras
from .sample_pattern import coverage_uniforms, measure_sample_positions

__all__ = ["RenderTarget", "RenderTargets"]

_KEPT_TARGETS = 2  # render targets kept between frames (RenderTargets.get)


class RenderTarget:
    """Multisampled float colour + float depth framebuffer and its resolve target.

    The colour attachment is a texture, so that the deferred pass can read its samples."""

    def __init__(self, ctx: moderngl.Context, gl: GLExtras, size: tuple[int, int], samples: int):
        self.key = (size, samples)
        self.ctx, self.gl = ctx, gl
        self.color = ctx.texture(size, 4, samples=samples, dtype="f4")
        #: the samples the driver allocated (llvmpipe gives 4 for 2): the deferred pass reads
        #: them all
        self.allocated_samples = gl.texture_samples(self.color) if samples > 0 else 0
        self.depth_placeholder = ctx.depth_renderbuffer(size, samples=samples)
        self.fbo = ctx.framebuffer([self.color], self.depth_placeholder)
        self.depth = gl.attach_float_depth(self.fbo, size, samples)
        self.resolved_color = self.resolved = None
        self.motion = self._motion_fbo = None  # motion_fbo(), made on first use
        self._readback: np.ndarray | None = None  # read()'s buffer
        if samples > 0:
            self._make_resolved()

    def _make_resolved(self) -> None:
        self.resolved_color = self.ctx.texture(self.key[0], 4, dtype="f4")
        self.resolved = self.ctx.framebuffer([self.resolved_color])

    def motion_fbo(self) -> moderngl.Framebuffer:
        """The framebuffer of the draws of accelerated objects shaded in the deferred pass:
        the colour and depth attachments and, second, :attr:`motion` (per sample: the velocity
        of the comoving frame at emission, (beta, 1/gamma), of the record in the colour)."""
        if self._motion_fbo is None:
            samples = self.key[1]
            self.motion = self.ctx.texture(self.key[0], 4, samples=samples, dtype="f4")
            self._motion_fbo = self.ctx.framebuffer(
                [self.color, self.motion], self.depth_placeholder
            )
            self.gl.attach_depth(self._motion_fbo, self.depth)
        return self._motion_fbo

    def shaded_output(self) -> moderngl.Framebuffer:
        """The one-sample framebuffer the deferred pass writes the image into."""
        if self.resolved is None:
            self._make_resolved()
        return self.resolved

    def resolve(self, shaded: bool = False) -> tuple[moderngl.Framebuffer, moderngl.Texture]:
        """The one-sample image and its texture: resolved from the multisampled colour, or
        (``shaded``) as the deferred pass wrote it."""
        if shaded:
            return self.resolved, self.resolved_color
        if self.key[1] > 0:
            self.ctx.copy_framebuffer(self.resolved, self.fbo)
            return self.resolved, self.resolved_color
        return self.fbo, self.color

    def read(self, shaded: bool = False) -> np.ndarray:
        """The image (:meth:`resolve`) read back, top row first."""
        w, h = self.key[0]
        src, _ = self.resolve(shaded)
        # RGB only, so that the flip below copies whole rows (4.7 ms less a 1280x720 frame
        # on llvmpipe than dropping alpha here), into a buffer kept for the next frame (a new
        # 11 MB one each frame cost 2.3 ms more: the allocation's page faults)
        if self._readback is None:
            self._readback = np.empty((h, w, 3), dtype="f4")
        src.read_into(self._readback, components=3, dtype="f4")
        return self._readback[::-1].copy()  # GL rows start at the bottom

    def release(self) -> None:
        for fbo in (self.fbo, self._motion_fbo):
            if fbo is not None:
                fbo.release()
        self.gl.delete_renderbuffer(self.depth)
        for obj in (
            self.color,
            self.motion,
            self.depth_placeholder,
            self.resolved,
            self.resolved_color,
        ):
            if obj is not None:
                obj.release()


class RenderTargets:
    """The render targets of the last two (size, samples) keys, least recently used first
    (a frame with ``ids=True`` uses two: its multisampled colour and the one-sample ID pass)."""

    def __init__(self, ctx: moderngl.Context, gl: GLExtras):
        self.ctx, self.gl = ctx, gl
        self._targets: dict[tuple, RenderTarget] = {}
        self._coverage: dict[int, dict[str, object]] = {}  # by sample count
        self._subpixel_bits = gl.get_integer(GL_SUBPIXEL_BITS)  # the coverage test's margin

    def coverage(self, target: RenderTarget) -> dict[str, object]:
        """The coverage test's uniforms for draws into ``target`` (sample_pattern.py: its
        pixels' sample positions, measured once per sample count; the test off where the
        driver gave none usable)."""
        samples = target.key[1]
        if samples not in self._coverage:
            positions = measure_sample_positions(self.ctx, samples)
            self._coverage[samples] = coverage_uniforms(positions, self._subpixel_bits)
            target.fbo.use()
        return self._coverage[samples]

    def get(self, size: tuple[int, int], samples: int) -> RenderTarget:
        """The target of this size and sample count (made if new)."""
        samples = min(samples, self.ctx.max_samples) if samples > 1 else 0
        key = (size, samples)
        target = self._targets.pop(key, None)
        if target is None:
            target = RenderTarget(self.ctx, self.gl, size, samples)
            # moderngl rebinds the framebuffer bound before; never leave a deleted one bound
            target.fbo.use()
            while len(self._targets) >= _KEPT_TARGETS:
                self._targets.pop(next(iter(self._targets))).release()  # least recently used
        self._targets[key] = target  # most recently used last
        return target

    def release(self) -> None:
        for target in self._targets.values():
            target.release()
        self._targets.clear()
