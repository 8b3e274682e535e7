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
    "AUTO",
    "AutoExposure",
    "LUMINANCE_WEIGHTS",
    "auto_exposure",
    "display_uint8",
    "encode_uint8",
    "log_average_luminance",
    "resolve_exposure",
    "srgb_encode",
    "to_uint8",
    "tone_curve",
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


#: The exposure setting that picks the exposure from the image (:func:`auto_exposure`).
AUTO = "auto"
#: Reinhard's key value: the log-average luminance of the non-background pixels is mapped to
#: this scene-referred luminance (E. Reinhard et al., *Photographic tone reproduction for
#: digital images*, SIGGRAPH 2002, eq 1-2).
AUTO_KEY = 0.18
#: Pixels darker than this fraction of the 99th-percentile luminance count at that floor in
#: the log-average (17 stops: they are black on any display), so that physically black
#: pixels (a receding side at 0.99c, Y ~ 1e-21) do not pull the key down without bound.
AUTO_FLOOR = 2.0**-17
#: Auto exposure shows the brightest percent of the picture at least at this scene luminance
#: (display luminance 0.48 on the default curve, sRGB 184 of 255).
AUTO_WHITE = 2.0
#: Auto exposure is kept within this range of EV stops.
AUTO_RANGE_EV = (-40.0, 80.0)

#: The tone curve's contrast: the slope p of display luminance against scene luminance in
#: log-log space at the dark end, and of the logistic in ln L (Reinhard's curve is p = 1).
CONTRAST = 0.6
#: Mid-grey anchor: scene luminance 0.18 (the auto key) is shown at display luminance 0.18
#: (sRGB 118 of 255), whatever the contrast.
MID_GREY = 0.18

TONE_CURVES = ("log-logistic", "reinhard")


def _curve_scale(contrast: float) -> float:
    """s of Y_d = L**p / (L**p + s) putting MID_GREY on itself: s = m**p (1 - m) / m."""
    return MID_GREY**contrast * (1.0 - MID_GREY) / MID_GREY


def tone_curve(luminance: np.ndarray, curve: str = "log-logistic") -> np.ndarray:
    """Display luminance ``Y_d`` in [0, 1) of exposed scene luminance ``L`` >= 0.

    * ``"log-logistic"`` (default): Y_d = L**p / (L**p + s) with p = ``CONTRAST`` and
      s = 0.18**p * 0.82 / 0.18, i.e. the logistic function of p ln L: a filmic S-curve in
      log luminance with a toe and a shoulder, symmetric about mid grey (0.18 -> 0.18).
      Each decade of scene luminance takes the same share of the display range near mid grey,
      so three decades below and above the key both stay visible.
    * ``"reinhard"``: Y_d = L / (1 + L).

    Both are strictly increasing, 0 at 0 and below 1.
    """
    y = np.maximum(np.asarray(luminance, dtype=np.float64), 0.0)
    if curve == "reinhard":
        return y / (1.0 + y)
    if curve != "log-logistic":
        raise ValueError(
            f"unknown tone curve {curve!r} (expected one of: {', '.join(TONE_CURVES)})"
        )
    with np.errstate(divide="ignore", under="ignore"):
        lp = np.where(y > 0.0, np.exp(CONTRAST * np.log(np.where(y > 0.0, y, 1.0))), 0.0)
    return lp / (lp + _curve_scale(CONTRAST))


def background_mask(linear_rgb: np.ndarray, background=None) -> np.ndarray:
    """``(h, w)`` bool: the pixels exactly equal to ``background`` (float32 linear RGB, the
    colour the renderer clears to); all False without a background."""
    rgb = np.asarray(linear_rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image must have shape (h, w, 3), got {rgb.shape}")
    if background is None:
        return np.zeros(rgb.shape[:2], dtype=bool)
    # float32 == float32 is == of their (exact) float64 values; one channel at a time.
    bg = np.asarray(background, dtype=np.float32)
    rgb = rgb.astype(np.float32, copy=False)
    mask = rgb[..., 0] == bg[0]
    mask &= rgb[..., 1] == bg[1]
    mask &= rgb[..., 2] == bg[2]
    return mask


def _key_luminances(linear_rgb: np.ndarray, background=None) -> np.ndarray | None:
    """The luminances the auto exposure counts: those > 0 of the pixels not equal to
    ``background`` (all pixels when no other is lit), clamped below at AUTO_FLOOR times
    their 99th percentile; None when no pixel is lit."""
    rgb = _as_rgb_image(linear_rgb)
    y = rgb @ LUMINANCE_WEIGHTS
    keep = ~background_mask(linear_rgb, background)
    if not np.any(keep & (y > 0.0)):
        keep = np.ones_like(keep)
    y = y[keep]
    y = y[y > 0.0]
    if y.size == 0:
        return None
    return np.maximum(y, AUTO_FLOOR * float(np.percentile(y, 99.0)))


def log_average_luminance(linear_rgb: np.ndarray, background=None) -> float | None:
    """Reinhard's log-average luminance exp(mean ln Y) of the lit, non-background pixels.

    Pixels equal to ``background`` are left out (when any other pixel is lit); luminances
    are clamped below at ``AUTO_FLOOR`` times the 99th percentile. ``None`` when no pixel
    has Y > 0.
    """
    y = _key_luminances(linear_rgb, background)
    return None if y is None else float(np.exp(np.mean(np.log(y))))


def auto_exposure(linear_rgb: np.ndarray, background=None, key: float = AUTO_KEY) -> float:
    """The key-value exposure of an image in EV stops (0 for a black image):

        EV = max(log2(key / Ȳ), log2(AUTO_WHITE / Y_99)),

    Ȳ the :func:`log_average_luminance` and Y_99 the 99th percentile of the luminance of the
    lit non-background pixels. The first term is Reinhard's key value; the second keeps a
    picture of low dynamic range (one uniformly bright emitter) from being shown as a dull
    mid grey: its brightest percent is shown at scene luminance at least AUTO_WHITE.

    Parameters
    ----------
    linear_rgb : (h, w, 3) float
        Scene-referred linear sRGB.
    background : (3,) float, optional
        The scene's background colour; pixels exactly equal to it are not counted.
    key : float
        The scene-referred luminance the log-average is mapped to.

    Returns
    -------
    float
        EV stops, within ``AUTO_RANGE_EV``.
    """
    y = _key_luminances(linear_rgb, background)
    if y is None:
        return 0.0
    by_key = np.log2(key) - np.mean(np.log2(y))
    by_white = np.log2(AUTO_WHITE / float(np.percentile(y, 99.0)))
    lo, hi = AUTO_RANGE_EV
    return float(np.clip(max(by_key, by_white), lo, hi))


def resolve_exposure(exposure, linear_rgb: np.ndarray, background=None) -> float:
    """EV stops of an exposure setting: a number as it is, ``"auto"`` by
    :func:`auto_exposure` of the image (``None`` is ``"auto"``)."""
    if exposure is None or (isinstance(exposure, str) and exposure == AUTO):
        return auto_exposure(linear_rgb, background)
    if isinstance(exposure, str):
        raise ValueError(f"exposure must be a number of EV stops or 'auto', got {exposure!r}")
    return float(exposure)


class AutoExposure:
    """Auto exposure for a sequence of frames, adapting smoothly (no flicker).

    Each frame's target is :func:`auto_exposure`; the exposure follows it by exponential
    smoothing in log space (EV) with time constant ``time_constant`` frames,

        ev_k = ev_(k-1) + clip((1 - exp(-1/time_constant)) (target_k - ev_(k-1)),
                               -max_step, max_step),

    so it changes by at most ``max_step`` stops per frame. The first frame takes its target.
    ``fixed``: a constant exposure (EV) instead (``update`` then returns it every frame).

    Examples
    --------
    >>> auto = AutoExposure()                          # doctest: +SKIP
    >>> for t in times:                                # doctest: +SKIP
    ...     result = renderer.render(scene, time=t)
    ...     write_image(f"f{t}.png", result.image, exposure_ev=auto.update(result.image))
    """

    def __init__(
        self,
        time_constant: float = 8.0,
        max_step: float = 0.25,
        fixed: float | None = None,
        key: float = AUTO_KEY,
    ):
        if not time_constant > 0.0 or not max_step > 0.0:
            raise ValueError("AutoExposure: time_constant and max_step must be > 0")
        self.time_constant = float(time_constant)
        self.max_step = float(max_step)
        self.fixed = None if fixed is None else float(fixed)
        self.key = float(key)
        self.ev: float | None = None

    def reset(self) -> None:
        """Forget the history: the next frame takes its own target."""
        self.ev = None

    def update(self, linear_rgb: np.ndarray, background=None) -> float:
        """The exposure (EV stops) of the next frame ``(h, w, 3)`` (pixels equal to
        ``background`` left out of its key)."""
        if self.fixed is not None:
            self.ev = self.fixed
            return self.fixed
        target = auto_exposure(linear_rgb, background, self.key)
        if self.ev is None:
            self.ev = target
        else:
            gain = 1.0 - np.exp(-1.0 / self.time_constant)
            step = float(np.clip(gain * (target - self.ev), -self.max_step, self.max_step))
            self.ev += step
        return self.ev


def tone_map(
    linear_rgb: np.ndarray,
    exposure_ev: float | str = 0.0,
    background=None,
    curve: str = "log-logistic",
) -> np.ndarray:
    """Map scene-referred linear sRGB to display-referred linear sRGB in [0, 1].

    Hue-preserving compression of luminance. Per pixel, with luminance weights
    w = (0.2126, 0.7152, 0.0722) (:data:`LUMINANCE_WEIGHTS`):

    1. Exposure: c = 2**exposure_ev * rgb, Y = w . c (``"auto"``: :func:`auto_exposure`,
       leaving out the pixels equal to ``background``).
    2. Gamut: if a channel is negative, desaturate towards grey of the same luminance,
       c <- Y + s (c - Y) with the largest s in [0, 1] that makes every channel >= 0
       (s = min over negative channels of Y / (Y - c_k)). Y is unchanged. A pixel with
       Y <= 0 becomes black.
    3. Luminance compression: c <- c * Y_d / Y with Y_d = :func:`tone_curve` (Y) (default:
       the log-logistic curve Y_d = Y**p / (Y**p + s), p = 0.6, mid grey 0.18 kept).
       Chromaticity (the ratios of the channels) is unchanged; Y_d < 1 and is strictly
       increasing in Y.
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
    exposure_ev : float or "auto", optional
        Exposure in stops; the input is scaled by 2**exposure_ev first.
    background : (3,) float, optional
        For ``"auto"``: the background colour, whose pixels the key leaves out.
    curve : {"log-logistic", "reinhard"}
        The luminance compression of step 3.

    Returns
    -------
    (h, w, 3) float
        Display-referred linear sRGB in [0, 1] (encode with :func:`srgb_encode`).
    """
    return np.clip(_tone_map_unclipped(linear_rgb, exposure_ev, background, curve), 0.0, 1.0)


def _tone_map_unclipped(
    linear_rgb, exposure_ev, background, curve, rows: int = 16, each_rows=None
) -> np.ndarray:
    """:func:`tone_map` before its final clip to [0, 1] (a new float64 array; values outside
    [0, 1] only by rounding). The same floating-point operations as the steps in
    :func:`tone_map`'s docstring, element by element, done in place and only on the pixels
    they change: multiplying by s = 1 or dividing by max(peak, 1) = 1 is exact, so skipping
    those pixels gives the same bits. ``each_rows(start, c_rows)`` is called on each block of
    ``rows`` rows once it is done."""
    rgb = np.asarray(linear_rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image must have shape (h, w, 3), got {rgb.shape}")
    ev = float(resolve_exposure(exposure_ev, rgb, background))
    if not np.isfinite(ev):
        raise ValueError(f"exposure must be finite, got {ev!r}")
    # Beyond +1000 EV every lit pixel of a float32 image (>= 1.4e-45) is exposed past 1e256,
    # where the tone curves are 1 to float64 precision; the exposure is applied up to there,
    # so that 2**ev never overflows. A pixel whose exposed value still overflows keeps its
    # channel ratios at 1e300 (equally saturated).
    with np.errstate(over="ignore", under="ignore"):
        c = np.multiply(rgb, float(np.exp2(np.clip(ev, -1100.0, 1000.0))), dtype=np.float64)
    if not np.isfinite(c).all():
        over = ~np.all(np.isfinite(c), axis=-1)
        rgb = rgb.astype(np.float64)
        c[over] = rgb[over] / np.abs(rgb[over]).max(axis=-1, keepdims=True) * 1e300
    y = c @ LUMINANCE_WEIGHTS
    for start in range(0, c.shape[0], rows):
        _compress(c[start : start + rows], y[start : start + rows], curve)
        if each_rows is not None:
            each_rows(start, c[start : start + rows])
    return c


def _compress(c: np.ndarray, y: np.ndarray, curve: str) -> None:
    """Steps 2-4 of :func:`tone_map` in place on exposed rows ``c`` (k, w, 3) of luminance
    ``y`` (k, w) (a few rows at a time, so that the temporaries stay in the cache)."""
    lit = y > 0.0
    all_lit = bool(lit.all())
    y_safe = y if all_lit else np.where(lit, y, 1.0)
    y3 = y_safe[..., None]
    # Step 2: desaturate negative channels towards (Y, Y, Y): c <- Y + s (c - Y).
    neg = c < 0.0
    c -= y3
    if neg.any():
        rows = np.any(neg, axis=-1)
        n, cn, yn = neg[rows], c[rows], y_safe[rows][:, None]
        # Y - c_k > Y > 0 where the channel is negative (cn holds c - Y).
        s = np.min(np.where(n, yn / np.where(n, -cn, 1.0), 1.0), axis=-1)
        c[rows] = s[:, None] * cn
    c += y3
    # Step 3: the tone curve on luminance, applied as a common scale factor Y_d / Y.
    if curve == "log-logistic":
        with np.errstate(under="ignore"):
            lp = np.exp(CONTRAST * np.log(y_safe))  # y_safe > 0
        scale = lp / (lp + _curve_scale(CONTRAST)) / y_safe
    else:
        scale = tone_curve(y_safe, curve) / y_safe
    c *= scale[..., None]
    # Step 4: bring channels above 1 back into range keeping the ratios.
    peak = np.maximum(np.maximum(c[..., 0], c[..., 1]), c[..., 2])
    bright = peak > 1.0
    if bright.any():
        c[bright] /= peak[bright][:, None]
    if not all_lit:
        np.copyto(c, 0.0, where=~lit[..., None])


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


#: Buckets of the display-linear range [0, 1] in the 8-bit encoding table (a power of two,
#: so that the bucket index floor(L * 2**12) is exact); each holds at most one step of the
#: 8-bit output (the narrowest step, at the dark end, is 1 / (255 * 12.92) = 3.0e-4 wide).
_ENCODE_BUCKETS = 2**12
_encode_table: tuple[np.ndarray, np.ndarray] | None = None


def _encode_thresholds() -> np.ndarray:
    """(255,) float64: for k = 1..255 the smallest float64 L in [0, 1] with
    to_uint8(srgb_encode(L)) >= k, found by bisection on the bit patterns (the order of
    non-negative float64 is the order of their bits as int64)."""
    lo = np.zeros(255, dtype=np.int64)  # encodes below k
    hi = np.full(255, np.float64(1.0).view(np.int64))  # encodes to >= k
    k = np.arange(1, 256)
    while np.any(hi - lo > 1):
        mid = lo + (hi - lo) // 2
        above = to_uint8(srgb_encode(mid.view(np.float64))) >= k
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    return hi.view(np.float64)


def _encode_lookup() -> tuple[np.ndarray, np.ndarray]:
    """The 8-bit encoding table: per bucket i (lower edge e_i = i / _ENCODE_BUCKETS, and one
    more bucket for L >= 1) the output at e_i and the next step's threshold (inf if none)."""
    global _encode_table
    if _encode_table is None:
        with np.errstate(under="ignore"):  # the bisection passes through subnormals
            thresholds = _encode_thresholds()
        edges = np.arange(_ENCODE_BUCKETS + 1, dtype=np.float64) / _ENCODE_BUCKETS
        base = np.searchsorted(thresholds, edges, side="right")
        upper = np.append(thresholds, np.inf)
        # One step per bucket at most, so that one comparison finds the output.
        if not np.all(upper[np.minimum(base + 1, 255)][:-1] >= edges[1:]):
            raise AssertionError("sRGB table: a bucket holds two steps of the 8-bit output")
        _encode_table = (base.astype(np.uint8), upper[base])
    return _encode_table


def encode_uint8(linear01: np.ndarray) -> np.ndarray:
    """``to_uint8(srgb_encode(linear01))``, bit for bit, by table look-up.

    The 8-bit output is a step function of the display-linear value; its 255 steps are
    computed once (float64, by bisection with :func:`srgb_encode` and :func:`to_uint8`), and
    each value is found in a table of ``2**12`` buckets of [0, 1] with one comparison.
    NaN gives 0.

    Parameters
    ----------
    linear01 : (...) float
        Display-referred linear values (clipped to [0, 1]).

    Returns
    -------
    (...) uint8
    """
    lin = np.asarray(linear01, dtype=np.float64)
    base, upper = _encode_lookup()
    with np.errstate(over="ignore", invalid="ignore"):
        t = lin * float(_ENCODE_BUCKETS)  # exact below 1: a power of two
        np.minimum(t, float(_ENCODE_BUCKETS), out=t)
        i = t.astype(np.intp)  # floor for t >= 0; NaN and t < 0 are clipped to bucket 0
        np.clip(i, 0, _ENCODE_BUCKETS, out=i)
        out = base[i]
        out += lin >= upper[i]
    return out


def display_uint8(
    linear_rgb: np.ndarray,
    exposure_ev: float | str = AUTO,
    background=None,
    curve: str = "log-logistic",
) -> np.ndarray:
    """(h, w, 3) uint8: ``to_uint8(srgb_encode(tone_map(linear_rgb, exposure_ev, background,
    curve)))`` bit for bit (:func:`tone_map` without its copies, :func:`encode_uint8`): the
    pixels of a PNG."""
    out = np.empty(np.shape(linear_rgb), dtype=np.uint8)

    def encode_rows(start: int, c_rows: np.ndarray) -> None:
        out[start : start + c_rows.shape[0]] = encode_uint8(c_rows)

    _tone_map_unclipped(linear_rgb, exposure_ev, background, curve, each_rows=encode_rows)
    return out


_FORMATS = {".npy": "npy", ".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg"}


def write_image(
    path: str | os.PathLike[str] | BinaryIO,
    linear_rgb: np.ndarray,
    exposure_ev: float | str = AUTO,
    format: str | None = None,
    background=None,
) -> None:
    """Write a rendered image.

    * ``npy``: the linear scene-referred RGB as float32 (h, w, 3), unchanged
      (``exposure_ev`` is not applied).
    * ``png``, ``jpeg``: ``to_uint8(srgb_encode(tone_map(rgb, exposure_ev, background)))``,
      8-bit RGB (JPEG at quality 95).

    Parameters
    ----------
    path : str, PathLike or binary file object
        Output file. For a path the format is chosen by its extension (case-insensitive)
        unless ``format`` is given; a file object (anything with ``write``) needs ``format``
        or a ``name`` attribute with an extension.
    linear_rgb : (h, w, 3) float
        Scene-referred linear sRGB, finite.
    exposure_ev : float or "auto", optional
        Exposure in stops for the 8-bit formats; ``"auto"`` (the default):
        :func:`auto_exposure` of the image.
    format : {"png", "jpeg", "jpg", "npy"}, optional
        Overrides the extension.
    background : (3,) float, optional
        The scene's background colour, left out of the auto exposure's key.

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
    pixels = display_uint8(rgb, exposure_ev, background)
    image = Image.fromarray(pixels)
    if kind == "png":
        image.save(target, format="PNG")
    else:
        image.save(target, format="JPEG", quality=_JPEG_QUALITY)
