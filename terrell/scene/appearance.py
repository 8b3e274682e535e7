"""Appearance settings of a scene: RGB material colours and textures, and the effect switches.

Plain data and their checks (no GPU). The loader calls :func:`material_colour` for each
``[objects.material]`` table and :func:`effects_from_table` for ``[effects]``;
``docs/appearance.md`` describes both.
"""

from __future__ import annotations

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
    "Effects",
    "check_color",
    "effects_from_table",
    "material_colour",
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


def validate_effects(effects: Any, where: str = "effects") -> None:
    """Raise :class:`SceneError` unless ``effects`` is a valid :class:`Effects`."""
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
    """The RGB part of an ``[objects.material]`` table: ``color`` and ``texture`` keyword
    arguments of :class:`terrell.scene.model.Material` (only those given).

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
    if "texture" in table:
        value = table["texture"]
        if not isinstance(value, str) or not value.strip():
            raise SceneError("must be an image file path (a string)", f"{where}.texture")
        file = Path(value).expanduser()
        file = file if file.is_absolute() else base / file
        if not file.is_file():
            raise SceneError(f"texture file not found: {file}", f"{where}.texture")
        out["texture"] = str(file)
    return out
