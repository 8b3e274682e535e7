"""The plain, non-relativistic pipeline: the reference the relativistic renderer is held to.

It draws the same triangles with an ordinary model-view-projection vertex transform and RGB
Phong with the rest-frame colours (no tessellation, no Doppler shift), into the same kind of
framebuffer. At β = 0 the relativistic renderer must produce the same picture; the benchmark
(``terrell bench``) uses it as the baseline frame time.
"""

from __future__ import annotations

from functools import lru_cache

import moderngl
import numpy as np

from ..physics import spectra
from ..physics.projection import FrameCamera
from .lut import emission_key, light_row_key, reflected_key, rest_frame_xyz
from .programs import set_uniform, specialize

__all__ = ["PlainPipeline", "rest_frame_rgb"]


@lru_cache(maxsize=512)
def rest_frame_rgb(key: tuple) -> tuple[float, float, float]:
    """Linear sRGB of a rest-frame spectrum key (as used by the spectral LUT) at η = 1."""
    return tuple(float(c) for c in spectra.xyz_to_linear_srgb(np.asarray(rest_frame_xyz(key))))


def _mat4(m: np.ndarray) -> bytes:
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype="f4").tobytes()


class PlainPipeline:
    """Ordinary rasterization of a scene (shares the Renderer's context and buffers).

    Like the relativistic programs, and like common engines, the fragment program is compiled
    per number of lights (:meth:`use_lights`), so that the light loop is unrolled in both.
    """

    def __init__(self, ctx: moderngl.Context, vertex_shader: str, fragment_shader: str):
        self.ctx = ctx
        self._sources = (vertex_shader, fragment_shader)
        self._programs: dict[int, moderngl.Program] = {}
        self._vaos: dict[tuple[int, int], moderngl.VertexArray] = {}
        self.program = self.use_lights(1)

    def use_lights(self, n: int) -> moderngl.Program:
        """Make the program specialised for ``n`` lights current (compiled on first use)."""
        prog = self._programs.get(n)
        if prog is None:
            vs, fs = (specialize(src, {"u_n_lights": n}) for src in self._sources)
            prog = self.ctx.program(vertex_shader=vs, fragment_shader=fs)
            self._programs[n] = prog
        self.program = prog
        return prog

    def vao(self, gpu_mesh) -> moderngl.VertexArray:
        key = (id(self.program), id(gpu_mesh))
        vao = self._vaos.get(key)
        if vao is None:
            vao = self.ctx.vertex_array(
                self.program,
                [(gpu_mesh.vbo, "3f 3f", "in_position", "in_normal")],
                index_buffer=gpu_mesh.ibo,
                skip_errors=True,
            )
            self._vaos[key] = vao
        return vao

    def forget(self, gpu_mesh) -> None:
        for key in [k for k in self._vaos if k[1] == id(gpu_mesh)]:
            self._vaos.pop(key).release()

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()

    def set_uniform(self, name: str, value) -> None:
        set_uniform(self.program, name, value)

    def set_lights(self, scene) -> None:
        n = len(scene.lights)
        self.use_lights(n)
        to_light = np.zeros((8, 3), "f4")
        light_rgb = np.zeros((8, 3), "f4")
        for i, light in enumerate(scene.lights):
            d = np.asarray(light.direction, dtype=np.float64)
            to_light[i] = -d / np.linalg.norm(d)
            light_rgb[i] = np.multiply(rest_frame_rgb(light_row_key(light)), light.intensity)
        self.set_uniform("u_n_lights", n)
        self.set_uniform("u_light_to", to_light.tobytes())
        self.set_uniform("u_light_rgb", light_rgb.tobytes())

    def set_object(self, scene, obj, cam: FrameCamera) -> None:
        mat = obj.material
        reflected = np.zeros((8, 3), "f4")
        for i, light in enumerate(scene.lights):
            key = reflected_key(mat, light)
            reflected[i] = np.multiply(rest_frame_rgb(key), light.intensity)
        emission = np.multiply(rest_frame_rgb(emission_key(mat)), mat.emission)
        offset = np.asarray(obj.position, dtype=np.float64) - np.asarray(cam.position)
        model_view = np.eye(4)
        model_view[:3, :3] = cam.view_rotation() @ obj.rotation
        model_view[:3, 3] = cam.view_rotation() @ offset
        self.set_uniform("u_mvp", _mat4(cam.projection_matrix() @ model_view))
        rot = np.ascontiguousarray(np.asarray(obj.rotation, dtype=np.float64).T, dtype="f4")
        self.set_uniform("u_rotation", rot.tobytes())
        self.set_uniform("u_offset", tuple(offset))
        self.set_uniform("u_reflected_rgb", reflected.tobytes())
        self.set_uniform("u_emission_rgb", tuple(float(c) for c in emission))
        self.set_uniform(
            "u_phong",
            (float(mat.ambient), float(mat.diffuse), float(mat.specular), float(mat.shininess)),
        )
