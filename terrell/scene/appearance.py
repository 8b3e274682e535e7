"""Appearance settings of a scene: RGB material colours and textures, and the effect switches.

Plain data and their checks (no GPU). The loader calls :func:`material_colour` for each
``[objects.material]`` table and :func:`effects_from_table` for ``[effects]``;
``docs/appearance.md`` describes both.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneError
from ..physics.reflectance import srgb_decode

__all__ = [
    "EFFECTS_FIELDS",
    "VIEWS",
    "Albedo",
    "Effects",
    "box_uvs",
    "check_color",
    "effects_from_table",
    "load_texture",
    "material_colour",
    "object_albedo",
    "parse_color",
    "validate_effects",
]

#: Values of ``effects.view``.
VIEWS = ("seen", "measured", "classical")
EFFECTS_FIELDS = ("doppler", "searchlight", "view")
_HEX = re.compile(r"#([0-9a-fA-F]{6})")


@dataclass(frozen=True)
class Effects:
    """Which relativistic effects a picture shows (all on by default: the exact picture).

    Attributes
    ----------
    doppler : bool
        False: no wavelength shift; every colour as in its source's rest frame.
    searchlight : bool
        False: no change of brightness by the Doppler factor (the eta^4 beaming of a source,
        eta_L^2 of the light reaching a moving object); colours are still shifted.
    view : {"seen", "measured", "classical"}
        "seen": what the camera sees (light-travel time, aberration; the default).
        "measured": every point where it is at the camera's time in the camera's rest frame,
        drawn by plain perspective (Lorentz contraction without light-travel time), rest
        colours. "classical": Galilean, no relativity at all: positions at the frame's world
        time, no contraction, no delay, no Doppler shift.
    """

    doppler: bool = True
    searchlight: bool = True
    view: str = "seen"

    def toggled(self, switch: str) -> Effects:
        """These effects with one switch changed: ``"doppler"`` or ``"searchlight"`` flipped,
        ``"view"`` the next of seen -> measured -> classical -> seen. The hook for a viewer's
        keys: ``scene = scene.replace(effects=scene.effects.toggled("doppler"))``."""
        if switch in ("doppler", "searchlight"):
            return dataclasses.replace(self, **{switch: not getattr(self, switch)})
        if switch == "view":
            return dataclasses.replace(self, view=VIEWS[(VIEWS.index(self.view) + 1) % 3])
        raise ValueError(f"unknown effect switch {switch!r} (doppler, searchlight or view)")


def validate_effects(effects: Any, where: str = "effects") -> None:
    """Raise :class:`terrell.errors.SceneError` unless ``effects`` is a valid :class:`Effects`."""
    if not isinstance(effects, Effects):
        raise SceneError(f"must be an Effects, got {type(effects).__name__}", where)
    for name in ("doppler", "searchlight"):
        if not isinstance(getattr(effects, name), bool):
            raise SceneError("must be true or false", f"{where}.{name}")
    if effects.view not in VIEWS:
        raise SceneError(
            f"unknown view {effects.view!r} (expected one of: {', '.join(VIEWS)})", f"{where}.view"
        )


def effects_from_table(table: Any, where: str = "effects") -> Effects:
    """The ``[effects]`` table of a scene file as :class:`Effects` (missing keys: defaults)."""
    if not isinstance(table, dict):
        raise SceneError("must be a table", where)
    unknown = sorted(set(table) - set(EFFECTS_FIELDS))
    if unknown:
        raise SceneError(
            f"unknown field (expected one of: {', '.join(EFFECTS_FIELDS)})", f"{where}.{unknown[0]}"
        )
    effects = Effects(**table)
    validate_effects(effects, where)
    return effects


def check_color(value: Any, field_name: str) -> tuple[float, float, float]:
    """Check a linear sRGB albedo: 3 finite numbers in [0, 1]; return it as a tuple."""
    try:
        c = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        c = None
    if c is None or c.shape != (3,) or isinstance(value, str):
        raise SceneError(
            'must be [r, g, b] (linear, 0 to 1) or "#rrggbb" (sRGB-encoded)', field_name
        )
    if not np.all(np.isfinite(c)) or np.any(c < 0.0) or np.any(c > 1.0):
        raise SceneError(f"each channel must be in [0, 1], got {list(value)}", field_name)
    return tuple(float(v) for v in c)


def parse_color(value: Any, field_name: str) -> tuple[float, float, float]:
    """A scene file's colour: ``[r, g, b]`` (linear sRGB, 0..1, as glTF's baseColorFactor) or
    ``"#rrggbb"`` (sRGB-encoded, as CSS; decoded to linear).

    Returns
    -------
    (3,) tuple of float
        Linear sRGB in [0, 1].
    """
    if isinstance(value, str):
        match = _HEX.fullmatch(value.strip())
        if match is None:
            raise SceneError(f'must be "#rrggbb" (6 hex digits), got {value!r}', field_name)
        encoded = np.array([int(match.group(1)[i : i + 2], 16) for i in (0, 2, 4)]) / 255.0
        return tuple(float(v) for v in np.clip(srgb_decode(encoded), 0.0, 1.0))
    return check_color(value, field_name)


def material_colour(table: dict, where: str, base: Path) -> dict[str, Any]:
    """The colour part of an ``[objects.material]`` table: ``color``, ``texture`` and
    ``mesh_colors`` keyword arguments of :class:`terrell.scene.model.Material` (only those
    that differ from the defaults).

    A material is either RGB (``color`` and/or ``texture``) or a blackbody (``temperature``):
    both is an error. ``texture`` is a path relative to the scene file; it must exist.
    """
    rgb_keys = [k for k in ("color", "texture") if k in table]
    if rgb_keys and "temperature" in table:
        raise SceneError(
            "give either temperature (a blackbody colour) or color/texture (an RGB albedo), "
            "not both",
            f"{where}.{rgb_keys[0]}",
        )
    out: dict[str, Any] = {}
    if "color" in table:
        out["color"] = parse_color(table["color"], f"{where}.color")
    if "temperature" in table:
        out["mesh_colors"] = False  # a blackbody colour, whatever colours the mesh has
    if "texture" in table:
        value = table["texture"]
        if not isinstance(value, str) or not value.strip():
            raise SceneError("must be an image file path (a string)", f"{where}.texture")
        file = Path(value).expanduser()
        file = file if file.is_absolute() else base / file
        if not file.is_file():
            raise SceneError(f"texture file not found: {file}", f"{where}.texture")
        load_texture(str(file), f"{where}.texture")  # read now: a bad image is a scene error
        out["texture"] = str(file)
    return out


# --- per-vertex albedo: vertex colours and textures ------------------------------------------
@dataclass(frozen=True, eq=False)
class Albedo:
    """The per-point RGB albedo of an object: factor x vertex colour x texel.

    Attributes
    ----------
    factor : (3,) tuple of float
        Linear RGB (the material's ``color``, white if it has none).
    colors : (n, 3) float32
        Linear vertex colours (white where the mesh has none or the material overrides them).
    uvs : (n, 3) float32
        (u, v, layer) per vertex (v down the image; layer 0: no texel, k: layer k - 1 of
        ``texture``).
    texture : (h, w, 4) or (layers, h, w, 4) uint8 or None
        sRGB RGBA image, rows from the top, or a stack of them (a mesh whose parts have their
        own textures).
    """

    factor: tuple[float, float, float]
    colors: np.ndarray
    uvs: np.ndarray
    texture: np.ndarray | None


_TEXTURES: dict[str, np.ndarray] = {}


def load_texture(path: str, field_name: str = "material.texture") -> np.ndarray:
    """An image file as an sRGB RGBA ``(h, w, 4) uint8`` array (read once, cached by path).

    Raises
    ------
    SceneError
        If the file cannot be read as an image.
    """
    image = _TEXTURES.get(path)
    if image is None:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as img:
                image = np.asarray(img.convert("RGBA"), dtype=np.uint8)
        except (OSError, UnidentifiedImageError) as exc:
            reason = f"cannot read the texture image {path}: {type(exc).__name__}"
            raise SceneError(reason, field_name) from None
        image.flags.writeable = False
        _TEXTURES[path] = image
    return image


def box_uvs(positions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Box-projected texture coordinates for a mesh without its own: each vertex projected
    along its normal's dominant axis onto the other two, scaled to the mesh's bounding box,
    so that a texture covers each face of a box once (u along the first remaining axis in
    x, y, z order, v down the second; every vertex textured).

    Returns
    -------
    (n, 3) float32
        (u, v, 1).
    """
    p = np.asarray(positions, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    unit = (p - lo) / np.where(hi > lo, hi - lo, 1.0)
    axis = np.argmax(np.abs(n), axis=1)
    others = np.array([[1, 2], [0, 2], [0, 1]])[axis]
    rows = np.arange(len(p))
    u = unit[rows, others[:, 0]]
    v = 1.0 - unit[rows, others[:, 1]]
    return np.column_stack([u, v, np.ones(len(p))]).astype(np.float32)


def object_albedo(obj) -> Albedo | None:
    """The per-point albedo of a scene object, or None when it has none (a blackbody colour,
    or one uniform RGB ``color`` that the material's own Doppler tables shade).

    The scene file's material overrides the mesh's colours: a material ``texture`` replaces
    the mesh's (with the mesh's UVs, or box-projected ones); a material ``color`` (with or
    without a texture) drops the mesh's vertex colours; a material ``temperature`` (recorded
    as ``mesh_colors = False``) makes the object a blackbody colour. With neither, a mesh
    with its own colours is shaded with them.
    """
    mat, mesh = obj.material, obj.mesh
    n = mesh.n_vertices
    white = np.ones((n, 3), dtype=np.float32)
    if mat.texture is not None:
        uvs = mesh.uvs if mesh.uvs is not None else box_uvs(mesh.positions, mesh.normals)
        if mesh.uvs is not None:
            uvs = uvs.copy()
            uvs[:, 2] = 1.0  # the material's texture covers the whole mesh
        factor = mat.color if mat.color is not None else (1.0, 1.0, 1.0)
        return Albedo(tuple(factor), white, uvs, load_texture(mat.texture))
    if mat.color is not None or not getattr(mat, "mesh_colors", True) or not mesh.has_colours:
        return None
    colors = mesh.colors if mesh.colors is not None else white
    uvs = mesh.uvs if mesh.uvs is not None else np.zeros((n, 3), dtype=np.float32)
    return Albedo((1.0, 1.0, 1.0), colors, uvs, mesh.texture)
