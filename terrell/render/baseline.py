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
from .lut import rest_frame_xyz

__all__ = ["PlainPipeline", "rest_frame_rgb"]


@lru_cache(maxsize=512)
def rest_frame_rgb(key: tuple) -> tuple[float, float, float]:
    """Linear sRGB of a rest-frame spectrum key (as used by the spectral LUT) at η = 1."""
    return tuple(float(c) for c in spectra.xyz_to_linear_srgb(np.asarray(rest_frame_xyz(key))))


def _mat4(m: np.ndarray) -> bytes:
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype="f4").tobytes()


class PlainPipeline:
    """Ordinary rasterization of a scene (shares the Renderer's context and buffers)."""

    def __init__(self, ctx: moderngl.Context, vertex_shader: str, fragment_shader: str):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=vertex_shader, fragment_shader=fragment_shader)
        self._vaos: dict[int, moderngl.VertexArray] = {}

    def vao(self, gpu_mesh) -> moderngl.VertexArray:
        vao = self._vaos.get(id(gpu_mesh))
        if vao is None:
            vao = self.ctx.vertex_array(
                self.program,
                [(gpu_mesh.vbo, "3f 3f", "in_position", "in_normal")],
                index_buffer=gpu_mesh.ibo,
            )
            self._vaos[id(gpu_mesh)] = vao
        return vao

    def forget(self, gpu_mesh) -> None:
        vao = self._vaos.pop(id(gpu_mesh), None)
        if vao is not None:
            vao.release()

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        self.program.release()

    def set_uniform(self, name: str, value) -> None:
        uniform = self.program.get(name, None)
        if uniform is None:
            return
        if isinstance(value, bytes):
            uniform.write(value)
        else:
            uniform.value = value

    def set_lights(self, scene) -> None:
        n = len(scene.lights)
        to_light = np.zeros((8, 3), "f4")
        light_rgb = np.zeros((8, 3), "f4")
        for i, light in enumerate(scene.lights):
            d = np.asarray(light.direction, dtype=np.float64)
            to_light[i] = -d / np.linalg.norm(d)
            light_rgb[i] = np.multiply(
                rest_frame_rgb(("light", float(light.temperature))), light.intensity
            )
        self.set_uniform("u_n_lights", n)
        self.set_uniform("u_light_to", to_light.tobytes())
        self.set_uniform("u_light_rgb", light_rgb.tobytes())

    def set_object(self, scene, obj, cam: FrameCamera) -> None:
        mat = obj.material
        reflected = np.zeros((8, 3), "f4")
        for i, light in enumerate(scene.lights):
            key = ("reflected", float(mat.temperature), float(light.temperature))
            reflected[i] = np.multiply(rest_frame_rgb(key), light.intensity)
        emission = np.multiply(rest_frame_rgb(("emission", float(mat.temperature))), mat.emission)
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
