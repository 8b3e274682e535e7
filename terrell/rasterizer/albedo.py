"""Per-pixel RGB albedo on the GPU: vertex colours, textures and the basis' Doppler tables.

An object with vertex colours or a texture (:func:`terrell.scene.appearance.object_albedo`)
is drawn with the shader define ``ALBEDO_BASIS`` (albedo.glsl): its vertices carry a colour
and (u, v, layer) in a storage buffer; its textures (one per part of the mesh, the layers of a
texture array: a vertex samples layer ``layer - 1``, none for 0) are decoded from sRGB on the
CPU to linear half floats, mip-mapped, trilinearly (and on GPUs other than llvmpipe
anisotropically) filtered, and each shaded term is
the albedo-weighted sum of the three Mallett-Yuksel basis spectra's terms — three rows of the
1-D Doppler table per light at rest, three 2-D layers per light when it moves. The basis rows
are shared by every such object. Such objects are shaded per pixel (no Gouraud, no corner
shading, not deferred).
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from ..physics.reflectance import srgb_decode
from ..scene.appearance import Albedo, object_albedo
from .baseline import rest_frame_rgb
from .lut import SpectralLUT, SpectralLUT2D, emission_key, reflected_key
from .resource_cache import ResourceCache

__all__ = ["ALBEDO_BINDING", "ALBEDO_TEXTURE_UNIT", "AlbedoDraw", "AlbedoResources"]

#: Storage-buffer binding of the per-vertex albedo (albedo.glsl) and the texture unit.
ALBEDO_BINDING = 26
ALBEDO_TEXTURE_UNIT = 6
_MAX_LIGHTS = 8
_BASIS = (("rgb", (1.0, 0.0, 0.0)), ("rgb", (0.0, 1.0, 0.0)), ("rgb", (0.0, 0.0, 1.0)))


@dataclass
class AlbedoDraw:
    """What one object's draw needs: shader defines, uniforms, the buffer and texture."""

    defines: tuple[str, ...]
    uniforms: dict[str, object]
    buffer: moderngl.Buffer
    texture: moderngl.TextureArray | None


def _release_buffers(per_mesh: dict) -> None:
    for _, buffer in per_mesh.values():
        if buffer is not None:
            buffer.release()


class AlbedoResources:
    """Per-vertex albedo buffers and textures of one context, kept across frames."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        # by mesh (weakly: released with it), then (material texture, mesh colours used)
        self._albedos: ResourceCache[dict[tuple, tuple[Albedo | None, moderngl.Buffer | None]]]
        self._albedos = ResourceCache(_release_buffers)
        self._textures: dict[int, tuple[np.ndarray, moderngl.TextureArray]] = {}  # by id(image)
        self._llvmpipe = "llvmpipe" in str(ctx.info.get("GL_RENDERER", "")).lower()

    def prepare(
        self, scene, obj, lut: SpectralLUT, lut2d: SpectralLUT2D, moving: bool
    ) -> AlbedoDraw | None:
        """The draw settings of ``obj``'s per-pixel albedo, or None if it has none.

        Allocates the basis' table rows (and, for a moving object, 2-D layers) under each
        light: call before the tables are synced.
        """
        albedo, buffer = self._albedo(obj)
        if albedo is None:
            return None
        rows = np.zeros(3 * _MAX_LIGHTS, "i4")
        layers = np.zeros(3 * _MAX_LIGHTS, "i4")
        rest = np.zeros((3 * _MAX_LIGHTS, 3), "f4")
        for i, light in enumerate(scene.lights):
            for k, basis in enumerate(_BASIS):
                rows[3 * i + k] = lut.row(reflected_key(basis, light))
                rest[3 * i + k] = rest_frame_rgb(reflected_key(basis, light))
                if moving:
                    layers[3 * i + k] = lut2d.layer(basis, light)
        emission_rows = tuple(lut.row(emission_key(basis)) for basis in _BASIS)
        rest_emission = np.array([rest_frame_rgb(emission_key(b)) for b in _BASIS], "f4")
        uniforms = {
            "u_albedo_factor": tuple(float(c) for c in albedo.factor),  # the material's color
            "u_row_basis": rows.tobytes(),
            "u_layer_basis": layers.tobytes(),
            "u_row_emission_basis": emission_rows,
            "u_rest_basis_rgb": rest.tobytes(),
            "u_rest_emission_basis_rgb": rest_emission.tobytes(),
            "u_albedo_texture": ALBEDO_TEXTURE_UNIT,
        }
        texture = None if albedo.texture is None else self._texture(albedo.texture)
        defines = ("ALBEDO_BASIS",) + (("ALBEDO_TEXTURE",) if texture is not None else ())
        return AlbedoDraw(defines, uniforms, buffer, texture)

    @staticmethod
    def bind(draw: AlbedoDraw) -> None:
        """Bind the object's vertex albedo and texture for its draws."""
        draw.buffer.bind_to_storage_buffer(ALBEDO_BINDING)
        if draw.texture is not None:
            draw.texture.use(ALBEDO_TEXTURE_UNIT)

    def _albedo(self, obj) -> tuple[Albedo | None, moderngl.Buffer | None]:
        """The object's albedo and vertex buffer, built once per mesh and material choice."""
        mat = obj.material
        key = (mat.texture, mat.color is None and getattr(mat, "mesh_colors", True))
        per_mesh = self._albedos.get(obj.mesh)
        if per_mesh is None:
            per_mesh = self._albedos.put(obj.mesh, {})
        entry = per_mesh.get(key)
        if entry is None:
            albedo = object_albedo(obj)
            buffer = None
            if albedo is not None:
                data = np.zeros((len(albedo.colors), 8), dtype="f4")
                data[:, :3] = albedo.colors
                data[:, 3] = 1.0
                data[:, 4:7] = albedo.uvs
                buffer = self.ctx.buffer(data.tobytes())
            entry = (albedo, buffer)
            per_mesh[key] = entry
        albedo = entry[0]
        if albedo is not None and mat.color is not None:
            albedo = Albedo(tuple(mat.color), albedo.colors, albedo.uvs, albedo.texture)
        return albedo, entry[1]

    def _texture(self, image: np.ndarray) -> moderngl.TextureArray:
        """The texture array of an sRGB image ``(h, w, 4)`` or stack ``(layers, h, w, 4)``:
        linear RGBA half floats (the sRGB decode before filtering, as an SRGB8_ALPHA8 texture
        would do it; 11-bit mantissas, 5e-4 relative), mip-mapped, repeating."""
        entry = self._textures.get(id(image))
        if entry is None or entry[0] is not image:
            layers = image[None] if image.ndim == 3 else image
            n, h, w = layers.shape[:3]
            linear = np.empty(layers.shape, dtype="f2")
            for layer, texels in zip(linear, layers, strict=True):  # one layer's temporaries
                layer[..., :3] = srgb_decode(texels[..., :3] / 255.0)
                layer[..., 3] = texels[..., 3] / 255.0
            texture = self.ctx.texture_array((w, h, n), 4, linear.tobytes(), dtype="f2")
            texture.build_mipmaps()
            texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            # anisotropic filtering, except on llvmpipe: its anisotropic path blurs magnified
            # texels (a 2 x 2 checker seen face on: 20 % of the neighbour at a texel centre)
            texture.anisotropy = 1.0 if self._llvmpipe else 16.0
            texture.repeat_x = texture.repeat_y = True
            if entry is not None:
                entry[1].release()
            entry = (image, texture)
            self._textures[id(image)] = entry
        return entry[1]

    def release(self) -> None:
        for _, texture in self._textures.values():
            texture.release()
        self._albedos.clear()
        self._textures.clear()
