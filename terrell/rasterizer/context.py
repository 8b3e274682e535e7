"""OpenGL context creation, shader loading and the few GL calls moderngl does not wrap.

This package (``terrell.rasterizer``) is the only place that imports moderngl.
"""

from __future__ import annotations

import ctypes
import functools
import os
import sys
from functools import cache
from importlib import resources

import moderngl

from ..errors import RenderError

__all__ = [
    "create_context",
    "GLExtras",
    "load_shader",
    "register_includes",
    "gl_info",
    "gl_features",
]

GL_LOWER_LEFT = 0x8CA1
GL_ZERO_TO_ONE = 0x935F
GL_MAX_TESS_GEN_LEVEL = 0x8E7E
GL_MULTISAMPLE = 0x809D
GL_DEPTH_COMPONENT32F = 0x8CAC
GL_DEPTH_ATTACHMENT = 0x8D00
GL_RENDERBUFFER = 0x8D41
GL_FRAMEBUFFER = 0x8D40
GL_FRAMEBUFFER_COMPLETE = 0x8CD5
GL_TEXTURE_SAMPLES = 0x9106
GL_SUBPIXEL_BITS = 0x0D50
GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT = 0x90DF

SHADER_INCLUDES = (
    "relativity.glsl",
    "object.glsl",
    "motion.glsl",
    "spectral.glsl",
    "albedo.glsl",
    "shading.glsl",
    "projected.glsl",
    "texel_arrays.glsl",
    "mesh_bases.glsl",
)


def create_context() -> moderngl.Context:
    """A standalone (headless) OpenGL 4.5 core context.

    On Linux this uses EGL (Mesa llvmpipe where there is no GPU). Set ``TERRELL_GL_BACKEND``
    to force another glcontext backend (e.g. ``x11``).

    Raises
    ------
    RenderError
        If no OpenGL 4.5 context can be created.
    """
    backend = os.environ.get("TERRELL_GL_BACKEND")
    if backend is None and sys.platform.startswith("linux"):
        backend = "egl"
    kwargs = {"backend": backend} if backend else {}
    try:
        return moderngl.create_standalone_context(require=450, **kwargs)
    except Exception as exc:  # moderngl/glcontext raise plain Exceptions
        raise RenderError(
            f"cannot create an OpenGL 4.5 context ({backend or 'default'} backend): "
            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}; "
            "on Linux install Mesa's EGL driver, OpenGL 4.5 on any machine with llvmpipe "
            "(Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri; ./run.sh does it)"
        ) from None


class GLExtras:
    """GL entry points used through ctypes: clip control, a float depth buffer, limits."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        loader = ctx.mglo._context
        # glcontext's loaders (standalone contexts) have load(); moderngl's DefaultLoader (a
        # window's context, e.g. moderngl-window's) has load_opengl_function()
        load = getattr(loader, "load", None) or loader.load_opengl_function

        def fn(name: str, restype, *argtypes):
            ptr = load(name)
            if not ptr:
                raise RenderError(f"the OpenGL driver lacks {name} (OpenGL 4.5 is required)")
            return ctypes.CFUNCTYPE(restype, *argtypes)(ptr)

        u, i, p = ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_uint)
        self._clip_control = fn("glClipControl", None, u, u)
        self._enable = fn("glEnable", None, u)
        self._disable = fn("glDisable", None, u)
        self._get_integerv = fn("glGetIntegerv", None, u, ctypes.POINTER(ctypes.c_int))
        self._create_renderbuffers = fn("glCreateRenderbuffers", None, i, p)
        self._delete_renderbuffers = fn("glDeleteRenderbuffers", None, i, p)
        self._rb_storage_ms = fn("glNamedRenderbufferStorageMultisample", None, u, i, u, i, i)
        self._fb_renderbuffer = fn("glNamedFramebufferRenderbuffer", None, u, u, u, u)
        self._fb_status = fn("glCheckNamedFramebufferStatus", u, u, u)
        self._texture_level_parameter = fn(
            "glGetTextureLevelParameteriv", None, u, i, u, ctypes.POINTER(ctypes.c_int)
        )

    def multisample(self, on: bool) -> None:
        """GL_MULTISAMPLE on or off: off, a multisampled target is rasterised as with one
        sample at the pixel centre, and each fragment covers all of its pixel's samples."""
        (self._enable if on else self._disable)(GL_MULTISAMPLE)

    def use_reversed_depth(self) -> None:
        """Clip-space depth in [0, 1] (glClipControl), for reversed-Z with a float depth buffer."""
        self._clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE)

    def get_integer(self, pname: int) -> int:
        v = ctypes.c_int(0)
        self._get_integerv(pname, ctypes.byref(v))
        return int(v.value)

    def texture_samples(self, texture: moderngl.Texture) -> int:
        """The samples a multisampled texture really has (a driver may give more than asked)."""
        v = ctypes.c_int(0)
        self._texture_level_parameter(texture.glo, 0, GL_TEXTURE_SAMPLES, ctypes.byref(v))
        return int(v.value)

    @property
    def max_tessellation_level(self) -> int:
        return self.get_integer(GL_MAX_TESS_GEN_LEVEL)

    def attach_float_depth(self, fbo: moderngl.Framebuffer, size: tuple[int, int], samples: int):
        """Replace ``fbo``'s depth attachment by a 32-bit float one; return its GL name."""
        rb = ctypes.c_uint(0)
        self._create_renderbuffers(1, ctypes.byref(rb))
        self._rb_storage_ms(rb.value, samples, GL_DEPTH_COMPONENT32F, size[0], size[1])
        self.attach_depth(fbo, rb.value)
        return rb.value

    def attach_depth(self, fbo: moderngl.Framebuffer, name: int) -> None:
        """Attach the depth renderbuffer ``name`` (:meth:`attach_float_depth`) to ``fbo``."""
        self._fb_renderbuffer(fbo.glo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, name)
        status = self._fb_status(fbo.glo, GL_FRAMEBUFFER)
        if status != GL_FRAMEBUFFER_COMPLETE:
            raise RenderError(f"float depth framebuffer incomplete (status 0x{status:x})")

    def delete_renderbuffer(self, name: int) -> None:
        rb = ctypes.c_uint(name)
        self._delete_renderbuffers(1, ctypes.byref(rb))


@cache
def load_shader(name: str) -> str:
    """Source text of a packaged shader file in ``terrell/rasterizer/shaders``."""
    return resources.files(__package__).joinpath("shaders", name).read_text(encoding="utf-8")


def register_includes(ctx: moderngl.Context) -> None:
    """Make the shared GLSL files available to ``#include "name"``."""
    for name in SHADER_INCLUDES:
        ctx.includes[name] = load_shader(name)


def gl_info(ctx: moderngl.Context) -> dict[str, object]:
    """The GL renderer, version and the limits terrell relies on."""
    extras = GLExtras(ctx)
    info = ctx.info
    return {
        "GL_VENDOR": info.get("GL_VENDOR"),
        "GL_RENDERER": info.get("GL_RENDERER"),
        "GL_VERSION": info.get("GL_VERSION"),
        "GL_SHADING_LANGUAGE_VERSION": info.get("GL_SHADING_LANGUAGE_VERSION"),
        "GL_MAX_TESS_GEN_LEVEL": extras.max_tessellation_level,
        "GL_MAX_TEXTURE_SIZE": info.get("GL_MAX_TEXTURE_SIZE"),
        "GL_MAX_SAMPLES": ctx.max_samples,
        "GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS": info.get("GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS"),
        "GL_MAX_SHADER_STORAGE_BLOCK_SIZE": info.get("GL_MAX_SHADER_STORAGE_BLOCK_SIZE"),
        "features": ", ".join(gl_features(ctx)),
    }


def gl_features(ctx: moderngl.Context) -> list[str]:
    """What this context offers of what terrell uses: ``"name: yes"`` / ``"name: no"``."""
    version = int(getattr(ctx, "version_code", 0) or 0)
    extensions = getattr(ctx, "extensions", set()) or set()
    have = {
        "OpenGL 4.5": version >= 450,
        "tessellation": version >= 400,
        "compute shaders": version >= 430,
        "fp64": version >= 400 or "GL_ARB_gpu_shader_fp64" in extensions,
        "MSAA": int(ctx.max_samples or 0) > 1,
    }
    return [f"{name}: {'yes' if ok else 'no'}" for name, ok in have.items()]


def with_context_current(method):
    """Run a method of an object with a ``ctx`` with that context current (several renderers
    and windows may coexist)."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with self.ctx:
            return method(self, *args, **kwargs)

    return wrapper
