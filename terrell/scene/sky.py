"""The ``[sky]`` of a scene: a procedural star field and/or an equirectangular environment map,
infinitely far away and at rest in the world frame (docs/sky.md).

Plain data and file reading; the GPU pass is ``terrell.rasterizer.sky``, its CPU reference
``terrell.physics.sky``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneError
from .model import check_bool, check_int, check_real, describe

__all__ = ["SKY_FIELDS", "Sky", "read_sky_map", "sky_from_table", "validate_sky", "write_hdr"]

SKY_FIELDS = ("stars", "star_count", "seed", "star_brightness", "map", "map_brightness")
#: Largest star count (the stars are one vertex each; a million draw in a few ms).
MAX_STARS = 2_000_000
#: Luminous flux of the faintest star at rest for star_brightness = 1 (radiance unit × sr):
#: about 0.35 in the radiance unit on the pixels of a 640 × 480, 60° image.
FAINTEST_FLUX = 2.0e-6
MAP_SUFFIXES = (".hdr", ".pic", ".exr", ".png", ".jpg", ".jpeg", ".npy")


@dataclass
class Sky:
    """Light from infinitely far, at rest in the world frame.

    Attributes
    ----------
    stars : bool
        Draw a procedural star field (``terrell.physics.sky.star_field``).
    star_count : int
        Number of stars over the whole sphere.
    seed : int
        Seed of the star field (the same seed gives the same sky).
    star_brightness : float
        Scale of every star's flux (1: the faintest has FAINTEST_FLUX).
    map : str or None
        The environment map's file as given (for messages); its pixels are ``map_image``.
        Built in Python with ``map`` and no ``map_image``, the file is read (relative to the
        working directory).
    map_image : (h, w, 3) float32 or None
        Equirectangular linear RGB radiance (project units), row 0 the zenith (+y), the
        middle column towards −z (``terrell.physics.sky.equirectangular_uv``).
    map_brightness : float
        Scale of the map's radiance.
    """

    stars: bool = False
    star_count: int = 4000
    seed: int = 0
    star_brightness: float = 1.0
    map: str | None = None
    map_image: np.ndarray | None = None
    map_brightness: float = 1.0

    def __post_init__(self) -> None:
        if self.map is not None and self.map_image is None:
            self.map_image = read_sky_map(Path(self.map), str(self.map), "sky.map")

    @property
    def visible(self) -> bool:
        """Whether anything is drawn (stars on with a star, or a map)."""
        return (self.stars and self.star_count > 0) or self.map_image is not None


def sky_from_table(value: Any, base: Path) -> Sky:
    """The ``[sky]`` table of a scene file; ``map`` is read relative to ``base``."""
    if not isinstance(value, Mapping):
        raise SceneError(f"must be a table, got {describe(value)}", "sky")
    for key in value:
        if key not in SKY_FIELDS:
            raise SceneError(
                f"unknown field (expected one of: {', '.join(SKY_FIELDS)})", f"sky.{key}"
            )
    d = Sky()
    sky = Sky(
        stars=check_bool(value.get("stars", d.stars), "sky.stars"),
        star_count=check_int(
            value.get("star_count", d.star_count), "sky.star_count", low=0, high=MAX_STARS
        ),
        seed=check_int(value.get("seed", d.seed), "sky.seed", low=0),
        star_brightness=check_real(
            value.get("star_brightness", d.star_brightness), "sky.star_brightness", low=0.0
        ),
        map_brightness=check_real(
            value.get("map_brightness", d.map_brightness), "sky.map_brightness", low=0.0
        ),
    )
    if "map" in value:
        shown = value["map"]
        if not isinstance(shown, str) or not shown:
            raise SceneError(f"must be a file name, got {describe(shown)}", "sky.map")
        sky.map = shown
        sky.map_image = read_sky_map(base / shown, shown, "sky.map")
    if "stars" not in value and "map" not in value:
        sky.stars = True  # a [sky] table with neither: the star field
    return sky


def validate_sky(sky: Any) -> None:
    """Check a :class:`Sky` built in Python (the loader's checks and messages)."""
    if not isinstance(sky, Sky):
        raise SceneError(f"must be a Sky, got {describe(sky)}", "sky")
    check_bool(sky.stars, "sky.stars")
    check_int(sky.star_count, "sky.star_count", low=0, high=MAX_STARS)
    check_int(sky.seed, "sky.seed", low=0)
    check_real(sky.star_brightness, "sky.star_brightness", low=0.0)
    check_real(sky.map_brightness, "sky.map_brightness", low=0.0)
    if sky.map_image is not None:
        _check_map(np.asarray(sky.map_image), "sky.map_image")


def _check_map(rgb: np.ndarray, field: str) -> np.ndarray:
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[0] < 1 or rgb.shape[1] < 2:
        raise SceneError(f"must be an (h, w, 3) RGB image, got shape {rgb.shape}", field)
    if not np.all(np.isfinite(rgb)):
        raise SceneError("has non-finite (NaN or inf) pixels", field)
    if np.any(rgb < 0.0):
        raise SceneError("has negative pixels (radiance must be >= 0)", field)
    return rgb


def read_sky_map(path: Path, shown: str | None = None, field: str = "sky.map") -> np.ndarray:
    """Read an equirectangular map as linear RGB ``(h, w, 3) float32``.

    Radiance ``.hdr``/``.pic`` (RGBE, flat or run-length encoded), OpenEXR ``.exr`` (with
    the ``OpenEXR`` package), ``.png``/``.jpg`` (sRGB-encoded, decoded to linear, values
    0..1) and ``.npy`` (a linear float array). Any failure is a one-line SceneError naming
    ``field``.
    """
    path = Path(path)
    shown = str(path) if shown is None else shown
    suffix = path.suffix.lower()
    if suffix not in MAP_SUFFIXES:
        raise SceneError(
            f"cannot read sky map {shown!r}: unsupported format '{path.suffix}' "
            f"(use {', '.join(MAP_SUFFIXES)})",
            field,
        )
    if not path.is_file():
        raise SceneError(f"cannot read sky map {shown!r}: file not found", field)
    try:
        if suffix in (".hdr", ".pic"):
            rgb = _read_hdr(path.read_bytes())
        elif suffix == ".exr":
            rgb = _read_exr(path)
        elif suffix == ".npy":
            rgb = np.load(path, allow_pickle=False)
        else:
            rgb = _read_srgb(path)
    except SceneError:
        raise
    except Exception as exc:  # a malformed file: one line, no traceback
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SceneError(f"cannot read sky map {shown!r}: {reason}", field) from None
    rgb = np.asarray(rgb, dtype=np.float32)
    return _check_map(rgb, field)


def _read_srgb(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as img:
        v = np.asarray(img.convert("RGB"), dtype=np.float64) / 255.0
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _read_exr(path: Path) -> np.ndarray:
    try:
        import OpenEXR  # optional: pip install OpenEXR
    except ImportError:
        raise ValueError("reading .exr needs the OpenEXR package (pip install OpenEXR)") from None
    with OpenEXR.File(str(path)) as exr:
        channels = exr.channels()
        if "RGB" in channels:
            return np.asarray(channels["RGB"].pixels, dtype=np.float64)[..., :3]
        return np.stack([np.asarray(channels[c].pixels) for c in "RGB"], axis=-1)


_HDR_SIZE = re.compile(rb"^([-+])Y (\d+) ([-+])X (\d+)$")


def _read_hdr(data: bytes) -> np.ndarray:
    """Decode a Radiance RGBE picture: header, resolution line, flat or new-style RLE rows."""
    if not (data.startswith(b"#?RADIANCE") or data.startswith(b"#?RGBE")):
        raise ValueError("not a Radiance HDR file (no '#?RADIANCE' header)")
    end = data.find(b"\n\n")
    if end < 0:
        raise ValueError("truncated header")
    header = data[:end].split(b"\n")
    for line in header:
        if line.startswith(b"FORMAT=") and line.strip() != b"FORMAT=32-bit_rle_rgbe":
            raise ValueError(f"unsupported {line.decode(errors='replace')} (RGBE only)")
    rest = data[end + 2 :]
    nl = rest.find(b"\n")
    m = _HDR_SIZE.match(rest[:nl].strip())
    if m is None:
        raise ValueError("unsupported resolution line (only -Y h +X w)")
    if m.group(1) != b"-" or m.group(3) != b"+":
        raise ValueError("unsupported orientation (only -Y h +X w)")
    h, w = int(m.group(2)), int(m.group(4))
    buf = np.frombuffer(rest[nl + 1 :], dtype=np.uint8)
    rgbe = np.empty((h, w, 4), dtype=np.uint8)
    pos = 0
    for y in range(h):
        rle = (
            8 <= w < 32768
            and pos + 4 <= buf.size
            and buf[pos] == 2
            and buf[pos + 1] == 2
            and (int(buf[pos + 2]) << 8 | int(buf[pos + 3])) == w
        )
        if not rle:  # flat rows (the whole rest of the file is flat)
            flat = buf[pos : pos + (h - y) * w * 4]
            if flat.size != (h - y) * w * 4:
                raise ValueError("truncated pixel data")
            rgbe[y:] = flat.reshape(h - y, w, 4)
            break
        pos += 4
        for c in range(4):
            x = 0
            while x < w:
                if pos >= buf.size:
                    raise ValueError("truncated pixel data")
                n = int(buf[pos])
                pos += 1
                if n > 128:  # a run
                    n -= 128
                    if x + n > w or pos >= buf.size:
                        raise ValueError("bad run length")
                    rgbe[y, x : x + n, c] = buf[pos]
                    pos += 1
                else:
                    if n == 0 or x + n > w or pos + n > buf.size:
                        raise ValueError("bad run length")
                    rgbe[y, x : x + n, c] = buf[pos : pos + n]
                    pos += n
                x += n
    e = rgbe[..., 3].astype(np.int32)
    scale = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)  # (mantissa + 0.5) 2^(e - 128 - 8)
    return (rgbe[..., :3].astype(np.float64) + 0.5) * scale[..., None] * (e > 0)[..., None]


def write_hdr(path: Path, rgb: np.ndarray) -> None:
    """Write linear RGB ``(h, w, 3)`` >= 0 as a flat (not run-length encoded) Radiance HDR."""
    rgb = np.asarray(rgb, dtype=np.float64)
    h, w = rgb.shape[:2]
    peak = rgb.max(axis=-1)
    mantissa, exponent = np.frexp(peak)  # peak = mantissa 2^exponent, mantissa in [0.5, 1)
    lit = peak > 1e-32
    scale = np.where(lit, np.ldexp(1.0, 8 - exponent), 0.0)
    out = np.zeros((h, w, 4), dtype=np.uint8)
    out[..., :3] = np.clip(np.floor(rgb * scale[..., None]), 0, 255).astype(np.uint8)
    out[..., 3] = np.where(lit, exponent + 128, 0).astype(np.uint8)
    head = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode()
    Path(path).write_bytes(head + out.tobytes())
