"""Specialised shader programs: one compiled variant per combination of per-draw constants.

The shaders branch on per-draw uniforms (the object's motion kind, Phong or Gouraud, plain or
tessellated path, colour or identification output, ...). A GPU would take one side of such a
branch for the whole draw, but Mesa's llvmpipe runs shaders as SIMD code under execution
masks and pays for both sides: the moving-object code made the fragment stage of an object at
rest about twice as expensive as the plain pipeline's (CHANGELOG.md). So every such
uniform is declared with the pattern

.. code-block:: glsl

    #ifdef CONST_u_motion_kind
    const int u_motion_kind = CONST_u_motion_kind;
    #else
    uniform int u_motion_kind;
    #endif

and a program is compiled for each combination the renderer meets, with ``#define
CONST_<name> <value>`` lines after ``#version``: the compiler folds the branches away. A
uniform that is a constant in a variant is absent from it, so setting it is skipped
(:func:`set_uniform_on`). Variants are compiled on first use and kept until :meth:`release`.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping

import moderngl
import numpy as np

from ..errors import RenderError
from .context import load_shader
from .object_records import RecordLayout, expand_includes, with_object_records

__all__ = ["ShaderVariants", "set_uniform", "specialize"]

Constants = Mapping[str, int | float]


def _glsl_literal(value: int | float | bool) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    return text if any(c in text for c in ".e") else text + ".0"


def specialize(source: str, constants: Constants = (), defines: tuple[str, ...] = ()) -> str:
    """``source`` with ``#define CONST_<name> <value>`` (and plain ``#define``) lines inserted
    after its ``#version`` line.

    Parameters
    ----------
    source : str
        GLSL source whose first line is ``#version``.
    constants : mapping of str to int or float
        Uniform names (``u_motion_kind``) and the constant each takes in this variant.
    defines : tuple of str
        Further macros to define (e.g. ``REST_FRAME_COLOURS``).
    """
    first, _, rest = source.partition("\n")
    if not first.startswith("#version"):
        raise ValueError("a shader source must start with its #version line")
    lines = [
        f"#define CONST_{name} {_glsl_literal(value)}"
        for name, value in sorted(dict(constants).items())
    ]
    lines += [f"#define {name}" for name in sorted(defines)]
    return "\n".join([first, *lines, rest])


#: The values last written to each program's uniforms (a program keeps its uniforms' values
#: between draws, so an unchanged one need not be written again; most of a frame's uniforms
#: are: material, lights, tables).
_WRITTEN: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_CACHED_TYPES = (bytes, int, float, bool, tuple, str)


def set_uniform(program: moderngl.Program | moderngl.ComputeShader, name: str, value) -> None:
    """Set a uniform if the linker kept it (unused uniforms are optimised away), unless it
    already holds ``value``.

    ``bytes`` are an array's data: an array the linker shortened (a specialised program uses
    fewer elements) takes the leading elements.
    """
    uniform = program.get(name, None)
    if uniform is None:
        return
    written = _WRITTEN.get(program)
    if written is None:
        written = _WRITTEN[program] = {}
    cacheable = isinstance(value, _CACHED_TYPES)
    if cacheable and name in written and written[name] == value:
        return
    if isinstance(value, bytes):
        uniform.write(value[: uniform.array_length * uniform.element_size])
    else:
        uniform.value = value
    if cacheable:
        written[name] = value
    else:
        written.pop(name, None)


def _key(stages: tuple[str | None, ...], constants: Constants, defines: tuple[str, ...]):
    return stages, tuple(sorted(dict(constants).items())), tuple(sorted(defines))


class ShaderVariants:
    """Compiles and caches specialised programs of one context."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._programs: dict[tuple, moderngl.Program | moderngl.ComputeShader] = {}
        self._layouts: dict[tuple, RecordLayout] = {}  # of the compute shaders

    def __len__(self) -> int:
        return len(self._programs)

    def program(
        self,
        vertex: str,
        fragment: str,
        tess_control: str | None = None,
        tess_evaluation: str | None = None,
        constants: Constants = (),
        defines: tuple[str, ...] = (),
    ) -> moderngl.Program:
        """The program of these shader files (names in ``shaders/``), specialised."""
        key = _key((vertex, tess_control, tess_evaluation, fragment), constants, defines)
        prog = self._programs.get(key)
        if prog is None:

            def src(name):
                return None if name is None else specialize(load_shader(name), constants, defines)

            prog = self._compile(
                lambda: self.ctx.program(
                    vertex_shader=src(vertex),
                    tess_control_shader=src(tess_control),
                    tess_evaluation_shader=src(tess_evaluation),
                    fragment_shader=src(fragment),
                )
            )
            self._programs[key] = prog
        return prog

    def compute(
        self, name: str, constants: Constants = (), defines: tuple[str, ...] = ()
    ) -> tuple[moderngl.ComputeShader, RecordLayout]:
        """The compute shader of file ``name``, specialised, with its plain uniforms read from
        per-object records (object_records.py), and the records' layout."""
        key = _key((name,), constants, defines)
        prog = self._programs.get(key)
        if prog is None:
            source = expand_includes(specialize(load_shader(name), constants, defines), load_shader)
            limit = int(self.ctx.info.get("GL_MAX_UNIFORM_BLOCK_SIZE", 16384))
            source, layout = with_object_records(source, limit)
            prog = self._compile(lambda: self.ctx.compute_shader(source))
            self._programs[key] = prog
            self._layouts[key] = layout
        return prog, self._layouts[key]

    @staticmethod
    def _compile(build):
        try:
            return build()
        except moderngl.Error as exc:
            raise RenderError(f"shader compilation failed: {exc}") from None

    def release(self) -> None:
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
        self._layouts.clear()


def set_uniform_on(program: moderngl.Program | tuple, name: str, value) -> None:
    """:func:`set_uniform`; ``program`` may be a tuple of programs that share the uniform
    (None entries skipped)."""
    if isinstance(program, tuple):
        for p in program:
            if p is not None:
                set_uniform_on(p, name, value)
        return
    set_uniform(program, name, value)


def mat3_bytes(m: np.ndarray) -> bytes:
    """A row-major (3, 3) matrix as the column-major float32 bytes GLSL expects."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype="f4").tobytes()


def caps_bytes(caps: np.ndarray | None) -> bytes:
    """``u_outside_caps``: the (4, 4) caps of view culling, or caps that cull nothing."""
    if caps is None:
        caps = np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))
    return np.asarray(caps, dtype="f4").tobytes()
