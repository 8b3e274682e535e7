"""Output of rendered images: tone mapping, sRGB encoding and files.

The renderer produces linear, scene-referred sRGB in the project's radiance unit (Y = 1 is the
luminance of a 6500 K blackbody, see ``docs/colour.md``). This module turns that into a
display image (``.png``/``.jpg``) or stores it unchanged (``.npy``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import BinaryIO

import numpy as np
from PIL import Image

from terrell.physics.spectra import LINEAR_SRGB_TO_XYZ

__all__ = [
    "LUMINANCE_WEIGHTS",
    "srgb_encode",
    "to_uint8",
    "tone_map",
    "write_image",
]

#: Weights of linear sRGB giving luminance Y (the Y row of the sRGB -> XYZ matrix; they add
#: up to 1, close to the Rec. 709 values 0.2126, 0.7152, 0.0722).
LUMINANCE_WEIGHTS: np.ndarray = np.array(LINEAR_SRGB_TO_XYZ[1], dtype=np.float64)
LUMINANCE_WEIGHTS.setflags(write=False)

_JPEG_QUALITY = 95


def _as_rgb_image(linear_rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(linear_rgb, dtype=np.float64)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image must have shape (h, w, 3), got {rgb.shape}")
    return rgb


def tone_map(linear_rgb: np.ndarray, exposure_ev: float = 0.0) -> np.ndarray:
    """Map scene-referred linear sRGB to display-referred linear sRGB in [0, 1].

    Hue-preserving Reinhard compression on luminance. Per pixel, with luminance weights
    w = (0.2126, 0.7152, 0.0722) (:data:`LUMINANCE_WEIGHTS`):

    1. Exposure: c = 2**exposure_ev * rgb, Y = w . c.
    2. Gamut: if a channel is negative, desaturate towards grey of the same luminance,
       c <- Y + s (c - Y) with the largest s in [0, 1] that makes every channel >= 0
       (s = min over negative channels of Y / (Y - c_k)). Y is unchanged. A pixel with
       Y <= 0 becomes black.
    3. Luminance compression: c <- c * Y_d / Y with Y_d = Y / (1 + Y). Chromaticity (the
       ratios of the channels) is unchanged; Y_d < 1 and is strictly increasing in Y, linear
       (Y_d ~ Y) for dark pixels.
    4. Display range: if max(c) > 1, c <- c / max(c) (hue and saturation kept, only the
       brightness of very bright saturated colours is lowered).

    So a blue-shifted object 1e4 times brighter than white stays blue (its channel ratios
    are kept; it does not bleach to white), and a dim red-shifted object keeps its red
    ratios at low brightness (nothing is clipped to grey or black). The output luminance is
    non-decreasing in the input luminance at fixed chromaticity.

    Parameters
    ----------
    linear_rgb : (h, w, 3) float
        Scene-referred linear sRGB (project radiance units), finite.
    exposure_ev : float, optional
        Exposure in stops; the input is scaled by 2**exposure_ev first.

    Returns
    -------
    (h, w, 3) float
        Display-referred linear sRGB in [0, 1] (encode with :func:`srgb_encode`).
    """
    c = _as_rgb_image(linear_rgb) * (2.0 ** float(exposure_ev))
    y = c @ LUMINANCE_WEIGHTS
    lit = y > 0.0
    y_safe = np.where(lit, y, 1.0)
    # Step 2: desaturate negative channels towards (Y, Y, Y).
    neg = c < 0.0
    denom = np.where(neg, y_safe[..., None] - c, 1.0)  # > Y > 0 where the channel is negative
    s = np.min(np.where(neg, y_safe[..., None] / denom, 1.0), axis=-1)
    c = y_safe[..., None] + s[..., None] * (c - y_safe[..., None])
    # Step 3: Reinhard on luminance, applied as a common scale factor.
    scale = 1.0 / (1.0 + y_safe)  # = Y_d / Y
    c = c * scale[..., None]
    # Step 4: bring channels above 1 back into range keeping the ratios.
    peak = np.max(c, axis=-1)
    c = c / np.maximum(peak, 1.0)[..., None]
    c = np.where(lit[..., None], c, 0.0)
    return np.clip(c, 0.0, 1.0)


def srgb_encode(linear01: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1), linear -> encoded, both in [0, 1].

    V = 12.92 L for L <= 0.0031308, else V = 1.055 L**(1/2.4) - 0.055. Input is clipped to
    [0, 1] first.

    Parameters
    ----------
    linear01 : (...) float
        Display-referred linear values.

    Returns
    -------
    (...) float
        Encoded values in [0, 1].
    """
    lin = np.clip(np.asarray(linear01, dtype=np.float64), 0.0, 1.0)
    power = 1.055 * np.maximum(lin, 0.0031308) ** (1.0 / 2.4) - 0.055
    return np.where(lin <= 0.0031308, 12.92 * lin, power)


def to_uint8(encoded01: np.ndarray) -> np.ndarray:
    """Quantise encoded values in [0, 1] to 8 bits: round(255 * clip(v, 0, 1)).

    Parameters
    ----------
    encoded01 : (...) float

    Returns
    -------
    (...) uint8
    """
    v = np.clip(np.asarray(encoded01, dtype=np.float64), 0.0, 1.0)
    return np.rint(v * 255.0).astype(np.uint8)


_FORMATS = {".npy": "npy", ".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg"}


def write_image(
    path: str | os.PathLike[str] | BinaryIO,
    linear_rgb: np.ndarray,
    exposure_ev: float = 0.0,
    format: str | None = None,
) -> None:
    """Write a rendered image.

    * ``npy``: the linear scene-referred RGB as float32 (h, w, 3), unchanged
      (``exposure_ev`` is not applied).
    * ``png``, ``jpeg``: ``to_uint8(srgb_encode(tone_map(rgb, exposure_ev)))``, 8-bit RGB
      (JPEG at quality 95).

    Parameters
    ----------
    path : str, PathLike or binary file object
        Output file. For a path the format is chosen by its extension (case-insensitive)
        unless ``format`` is given; a file object (anything with ``write``) needs ``format``
        or a ``name`` attribute with an extension.
    linear_rgb : (h, w, 3) float
        Scene-referred linear sRGB, finite.
    exposure_ev : float, optional
        Exposure in stops for the 8-bit formats.
    format : {"png", "jpeg", "jpg", "npy"}, optional
        Overrides the extension.

    Raises
    ------
    ValueError
        ``"<path>: unsupported image format '<ext>' (use .png, .jpg or .npy)"`` for any other
        extension; also for a wrong shape or non-finite values.
    """
    is_file = hasattr(path, "write")
    label = getattr(path, "name", "<file object>") if is_file else str(path)
    if format is not None:
        key = "." + format.lower().lstrip(".")
    else:
        key = Path(str(label)).suffix.lower()
    kind = _FORMATS.get(key)
    if kind is None:
        raise ValueError(
            f"{label}: unsupported image format '{key if format else Path(str(label)).suffix}' "
            "(use .png, .jpg or .npy)"
        )
    rgb = _as_rgb_image(linear_rgb)
    if not np.all(np.isfinite(rgb)):
        raise ValueError(f"{label}: image has non-finite (NaN or inf) values")
    target = path if is_file else Path(path)
    if kind == "npy":
        np.save(target, rgb.astype(np.float32))
        return
    pixels = to_uint8(srgb_encode(tone_map(rgb, exposure_ev)))
    image = Image.fromarray(pixels)
    if kind == "png":
        image.save(target, format="PNG")
    else:
        image.save(target, format="JPEG", quality=_JPEG_QUALITY)
