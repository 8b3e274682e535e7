"""A mesh file's own colours: vertex colours, material colour factors and a base-colour texture.

Read from trimesh's visuals (docs/appearance.md):

* glTF/GLB: ``baseColorFactor`` and ``baseColorTexture`` of the PBR material, vertex colours
  ``COLOR_0`` (linear, as the glTF specification defines them);
* OBJ + MTL: ``Kd`` (taken as linear, like glTF's factor) and ``map_Kd``;
* PLY (and OFF): per-vertex colours, taken as sRGB-encoded 8-bit values.

Face colours are not read (they would need the vertices split). A file whose pieces (glTF
primitives, OBJ ``usemtl`` groups) carry different textures keeps each piece's own: the
distinct images become the layers of one ``(layers, h, w, 4)`` stack (resampled to the largest
width and height among them, so that they fit one GPU texture array) and each vertex's third
UV component names its layer plus one (0: untextured). Images are sRGB; they are kept as 8-bit
RGBA arrays and decoded when uploaded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.reflectance import srgb_decode

__all__ = ["MAX_STACK_TEXELS", "MeshColours", "combine_pieces", "piece_colours", "stack"]


@dataclass
class MeshColours:
    """The colours of one piece (or of a whole mesh once combined).

    Attributes
    ----------
    colors : (n, 3) float or None
        Linear albedo per vertex (vertex colour times the material's factor).
    uvs : (n, 3) float or None
        (u, v, layer) per vertex: the file's texture coordinates (glTF convention, v down
        the image) and 1 + the index of the texture layer the vertex samples (0: none).
    texture : (h, w, 4) or (layers, h, w, 4) uint8 or None
        sRGB RGBA image (one texture), or a stack of them (a piece's own: (h, w, 4)).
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
    piece has no colours, untextured where it has no texture; every piece keeps its own
    texture (one image: ``(h, w, 4)``; several distinct ones: a ``(layers, h, w, 4)`` stack,
    the vertices' third UV component 1 + their piece's layer)."""
    total = int(sum(sizes))
    out = MeshColours()
    if any(p.colors is not None for p in pieces):
        out.colors = np.concatenate(
            [
                p.colors if p.colors is not None else np.ones((n, 3))
                for p, n in zip(pieces, sizes, strict=True)
            ]
        )
    images: list[np.ndarray] = []  # the distinct textures, in the order the pieces use them
    layer_of: list[int] = []  # per piece: 1 + its layer, 0 for none
    for p in pieces:
        if p.texture is None:
            layer_of.append(0)
            continue
        same = [i for i, im in enumerate(images) if im is p.texture or _same_image(im, p.texture)]
        if not same:
            images.append(p.texture)
            same = [len(images) - 1]
        layer_of.append(same[0] + 1)
    if any(p.uvs is not None for p in pieces):
        parts = []
        for p, n, layer in zip(pieces, sizes, layer_of, strict=True):
            uvs = np.zeros((n, 3)) if p.uvs is None else p.uvs.copy()
            uvs[:, 2] = float(layer)
            parts.append(uvs)
        out.uvs = np.concatenate(parts)
        out.texture = None if not images else images[0] if len(images) == 1 else stack(images)
    assert out.colors is None or len(out.colors) == total
    return out


def _same_image(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a, b)


#: At most this many texels in a stack of textures (256 MB as the GPU's half-float RGBA): a
#: larger common size is scaled down to fit.
MAX_STACK_TEXELS = 2**25


def stack(images: list[np.ndarray]) -> np.ndarray:
    """sRGB RGBA images ``(h_i, w_i, 4) uint8`` as one ``(layers, h, w, 4)`` stack, h and w
    the largest among them (scaled down, keeping their ratio, to at most
    :data:`MAX_STACK_TEXELS` in all); an image of another size is resampled to it (on the
    sRGB-decoded values, re-encoded to 8 bits: bilinear where it grows, as the GPU magnifies,
    box-averaged where it shrinks, as a mip-map level), which keeps its texture coordinates."""
    from PIL import Image

    from ..image import srgb_encode

    h = max(im.shape[0] for im in images)
    w = max(im.shape[1] for im in images)
    scale = min(1.0, float(np.sqrt(MAX_STACK_TEXELS / (len(images) * h * w))))
    h, w = max(1, int(h * scale)), max(1, int(w * scale))
    layers = []
    for im in images:
        if im.shape[:2] != (h, w):
            linear = srgb_decode(im[..., :3] / 255.0).astype(np.float32)
            grows = im.shape[0] <= h and im.shape[1] <= w
            resample = Image.Resampling.BILINEAR if grows else Image.Resampling.BOX
            channels = [
                np.asarray(Image.fromarray(c, mode="F").resize((w, h), resample))
                for c in [*np.moveaxis(linear, -1, 0), im[..., 3].astype(np.float32) / 255.0]
            ]
            rgb = srgb_encode(np.clip(np.stack(channels[:3], axis=-1), 0.0, 1.0))
            alpha = np.clip(channels[3], 0.0, 1.0)[..., None]
            im = np.round(np.concatenate([rgb, alpha], axis=-1) * 255.0).astype(np.uint8)
        layers.append(im)
    return np.stack(layers)
