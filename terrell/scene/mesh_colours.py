"""A mesh file's own colours: vertex colours, material colour factors and a base-colour texture.

Read from trimesh's visuals (docs/appearance.md):

* glTF/GLB: ``baseColorFactor`` and ``baseColorTexture`` of the PBR material, vertex colours
  ``COLOR_0`` (linear, as the glTF specification defines them);
* OBJ + MTL: ``Kd`` (taken as linear, like glTF's factor) and ``map_Kd``;
* PLY (and OFF): per-vertex colours, taken as sRGB-encoded 8-bit values.

Face colours are not read (they would need the vertices split). A file whose pieces carry
different textures keeps the first piece's texture; the other pieces get their colour factor
only. Images are sRGB; they are kept as 8-bit RGBA arrays and decoded on the GPU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.reflectance import srgb_decode

__all__ = ["MeshColours", "combine_pieces", "piece_colours"]


@dataclass
class MeshColours:
    """The colours of one piece (or of a whole mesh once combined).

    Attributes
    ----------
    colors : (n, 3) float or None
        Linear albedo per vertex (vertex colour times the material's factor).
    uvs : (n, 3) float or None
        (u, v, textured) per vertex: the file's texture coordinates (glTF convention, v down
        the image) and 1 where the vertex samples ``texture``, 0 where it does not.
    texture : (h, w, 4) uint8 or None
        sRGB RGBA image.
    """

    colors: np.ndarray | None = None
    uvs: np.ndarray | None = None
    texture: np.ndarray | None = None


def _factor(material) -> np.ndarray | None:
    for name in ("baseColorFactor", "diffuse"):
        value = getattr(material, name, None)
        if value is not None:
            f = np.asarray(value, dtype=np.float64).reshape(-1)[:3]
            if f.size == 3:
                return (
                    f / 255.0
                    if f.max() > 1.0 or np.issubdtype(np.asarray(value).dtype, np.integer)
                    else f
                )
    return None


def _image(material) -> np.ndarray | None:
    for name in ("baseColorTexture", "image"):
        image = getattr(material, name, None)
        if image is not None and hasattr(image, "convert"):
            return np.asarray(image.convert("RGBA"), dtype=np.uint8)
    return None


def _has_placeholder(material) -> bool:
    """trimesh gives a mesh with UVs but no material its grey placeholder material
    (``trimesh.visual.material.empty_material``): not a colour of the file."""
    from trimesh.visual.material import color_image

    image = getattr(material, "image", None)
    if image is None or not hasattr(image, "convert"):
        return False
    rgba = np.asarray(image.convert("RGBA"), dtype=np.uint8)
    placeholder = np.asarray(color_image().convert("RGBA"), dtype=np.uint8)
    return rgba.shape == placeholder.shape and np.array_equal(rgba, placeholder)


def piece_colours(geom, n_vertices: int, linear_vertex_colours: bool) -> MeshColours:
    """The colours of one trimesh geometry with ``n_vertices`` vertices.

    Parameters
    ----------
    geom : trimesh.Trimesh
    n_vertices : int
    linear_vertex_colours : bool
        True for glTF (COLOR_0 is linear); False: 8-bit vertex colours are sRGB-encoded.
    """
    visual = getattr(geom, "visual", None)
    kind = getattr(visual, "kind", None)
    out = MeshColours()
    if kind == "texture":
        material = getattr(visual, "material", None)
        uv = getattr(visual, "uv", None)
        if uv is not None and len(uv) == n_vertices:
            # (u, 1 - v): trimesh flips v to OpenGL's convention; rows count from the top
            out.uvs = np.column_stack([uv[:, 0], 1.0 - uv[:, 1], np.zeros(n_vertices)])
        if _has_placeholder(material):
            return out  # UVs but no material in the file: no colours
        factor = _factor(material)
        if factor is not None and not np.allclose(factor, 1.0):
            out.colors = np.tile(np.clip(factor, 0.0, 1.0), (n_vertices, 1))
        image = _image(material)
        if image is not None and out.uvs is not None:
            out.texture = image
            out.uvs[:, 2] = 1.0
    elif kind == "vertex":
        rgba = np.asarray(visual.vertex_colors, dtype=np.float64).reshape(-1, 4)
        if len(rgba) == n_vertices:
            rgb = rgba[:, :3] / 255.0
            out.colors = rgb if linear_vertex_colours else srgb_decode(rgb)
    return out


def combine_pieces(pieces: list[MeshColours], sizes: list[int]) -> MeshColours:
    """The colours of pieces concatenated in order (``sizes`` vertices each): white where a
    piece has no colours, untextured where it has none or another piece's texture."""
    total = int(sum(sizes))
    out = MeshColours()
    if any(p.colors is not None for p in pieces):
        out.colors = np.concatenate(
            [
                p.colors if p.colors is not None else np.ones((n, 3))
                for p, n in zip(pieces, sizes, strict=True)
            ]
        )
    textured = [p for p in pieces if p.texture is not None]
    first = textured[0].texture if textured else None
    if any(p.uvs is not None for p in pieces):
        parts = []
        for p, n in zip(pieces, sizes, strict=True):
            uvs = np.zeros((n, 3)) if p.uvs is None else p.uvs.copy()
            if p.texture is not first:
                uvs[:, 2] = 0.0  # another texture than the one kept: untextured
            parts.append(uvs)
        out.uvs = np.concatenate(parts)
        out.texture = first
    assert out.colors is None or len(out.colors) == total
    return out
