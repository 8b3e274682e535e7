"""The sky: stars and an environment map infinitely far away, at rest in the world frame.

CPU reference of ``terrell/rasterizer/shaders/sky_stars.*.glsl`` and ``sky_map.frag.glsl``
(docs/sky.md). Light from infinitely far has no delay and no parallax: a world direction k
(towards the source) is seen by a camera moving with β along the aberrated direction
D ∝ spatial part of L(β)(−1, k) (eq 4–5 with q = k), with Doppler factor η = γ(1 + β·k)
(= 1/(γ(1 − β·D))). A source at rest of temperature T is received as a blackbody at ηT.

Aberration of solid angle: with θ the world angle of k from the motion and θ' the seen one,
cos θ' = (cos θ + β)/(1 + β cos θ), so d cos θ'/d cos θ = (1 − β²)/(1 + β cos θ)² = 1/η²,
and (azimuth unchanged) dΩ'/dΩ = 1/η². Stars uniform in the world (density N/4π per
steradian) are seen with density N η²/4π: crowded and blue ahead, sparse and red behind.

A point source's received flux is its radiance times its solid angle: the radiance of the
blackbody at ηT (η⁴ times brighter bolometrically) over a solid angle 1/η² as large, so the
bolometric flux goes as η².

Effect switches (docs/appearance.md), as for every emitter: the radiance of each star and
texel goes through :func:`terrell.physics.effects.colour_effect_ln_xyz` (gain η⁴), the
aberrated solid angle Ω/η² stays (geometry, as the objects' aberrated sizes do). The
"measured" view shows each star where it is at the camera's time in the camera's frame: for
a point at rest in the world its direction k with the part along the motion contracted by
1/γ (the limit R → ∞ of ``effects.measured_positions``), rest colours; the "classical" view
shows k itself, rest colours.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..tolerances import SPEED_EPS
from . import spectra
from .effects import colour_effect_ln_xyz
from .light import camera_frame_directions
from .projection import FrameCamera

__all__ = [
    "REFERENCE_TEMPERATURE",
    "STAR_TEMPERATURE_RANGE",
    "STAR_FLUX_RANGE",
    "StarField",
    "star_field",
    "seen_directions",
    "blackbody_luminance",
    "star_flux_xyz",
    "cone_fraction_seen",
    "cone_fraction_measured",
    "measured_directions",
    "sky_directions",
    "pixel_coordinates",
    "pixel_solid_angle",
    "splat_stars",
    "equirectangular_uv",
    "pixel_directions",
    "map_colour_temperature",
    "shifted_map_xyz",
]

#: The blackbody of the Doppler-table row every star and map texel reads: XYZ of the
#: blackbody at T seen with η is the row's at ln(ηT / REFERENCE_TEMPERATURE).
REFERENCE_TEMPERATURE = 6500.0
#: Star temperatures (K): log10 T normal about log10(STAR_TEMPERATURE_MODE) with
#: STAR_LOG_TEMPERATURE_SIGMA dex, truncated to this range (M dwarfs to early B stars).
STAR_TEMPERATURE_RANGE = (3000.0, 30000.0)
STAR_TEMPERATURE_MODE = 6000.0
STAR_LOG_TEMPERATURE_SIGMA = 0.2
#: Star fluxes: N(> F) ∝ F^(-3/2) (uniform density in Euclidean space), from the faintest
#: flux F_min to STAR_FLUX_RANGE F_min (7.5 magnitudes).
STAR_FLUX_SLOPE = 1.5
STAR_FLUX_RANGE = 1.0e3
#: The map texels' colour temperatures are kept within this range (K).
MAP_TEMPERATURE_RANGE = (1000.0, 100000.0)


@dataclass(frozen=True)
class StarField:
    """Stars at rest in the world frame, infinitely far.

    Attributes
    ----------
    directions : (n, 3) float
        Unit world directions towards the stars.
    temperatures : (n,) float
        Blackbody temperatures, K.
    fluxes : (n,) float
        Luminous flux at rest, radiance unit × steradian (the luminance Y of the star's
        disc times its solid angle).
    solid_angles : (n,) float
        The discs' solid angles at rest, sr: fluxes / Y(B(T)) (:func:`blackbody_luminance`,
        to 1e-6).
    """

    directions: np.ndarray
    temperatures: np.ndarray
    fluxes: np.ndarray
    solid_angles: np.ndarray

    def __len__(self) -> int:
        return len(self.temperatures)


def blackbody_luminance(temperature: np.ndarray) -> np.ndarray:
    """Luminance Y ``(n,)`` of blackbodies at rest (project units: 1 at 6500 K)."""
    t = np.atleast_1d(np.asarray(temperature, dtype=np.float64))
    return spectra.blackbody_xyz(REFERENCE_TEMPERATURE, t / REFERENCE_TEMPERATURE)[:, 1]


def star_field(count: int, seed: int = 0, faintest_flux: float = 2.0e-6) -> StarField:
    """A procedural star field, the same for the same ``(count, seed, faintest_flux)``.

    Directions uniform on the sphere (normalised Gaussian vectors), temperatures
    log-normal (:data:`STAR_TEMPERATURE_MODE`, :data:`STAR_LOG_TEMPERATURE_SIGMA` dex,
    truncated to :data:`STAR_TEMPERATURE_RANGE`), fluxes a power law N(> F) ∝ F^-1.5 from
    ``faintest_flux`` to :data:`STAR_FLUX_RANGE` times it; drawn in that order from
    ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    count : int
        Number of stars, >= 0.
    seed : int
    faintest_flux : float
        Luminous flux of the faintest star at rest (radiance unit × sr).
    """
    rng = np.random.default_rng(seed)
    v = rng.standard_normal((count, 3))
    norm = np.linalg.norm(v, axis=1)
    v = v / np.where(norm > 0.0, norm, 1.0)[:, None]
    lo, hi = np.log10(STAR_TEMPERATURE_RANGE)
    log_t = np.empty(count)
    todo = np.arange(count)
    while todo.size:  # truncated normal by rejection (deterministic for the generator)
        draw = rng.normal(np.log10(STAR_TEMPERATURE_MODE), STAR_LOG_TEMPERATURE_SIGMA, todo.size)
        ok = (draw >= lo) & (draw <= hi)
        log_t[todo[ok]] = draw[ok]
        todo = todo[~ok]
    temperatures = 10.0**log_t
    u_min = STAR_FLUX_RANGE**-STAR_FLUX_SLOPE
    u = u_min + (1.0 - u_min) * (1.0 - rng.random(count))  # in (u_min, 1]
    fluxes = faintest_flux * u ** (-1.0 / STAR_FLUX_SLOPE)
    solid_angles = fluxes / _star_luminance(temperatures)
    return StarField(v, temperatures, fluxes, solid_angles)


@lru_cache(maxsize=1)
def _star_luminance_table() -> tuple[np.ndarray, np.ndarray]:
    log_t = np.linspace(*np.log(STAR_TEMPERATURE_RANGE), 4096)
    return log_t, np.log(blackbody_luminance(np.exp(log_t)))


def _star_luminance(temperatures: np.ndarray) -> np.ndarray:
    """:func:`blackbody_luminance` within STAR_TEMPERATURE_RANGE, from a table of 4096
    samples in ln T interpolated in ln Y (relative error below 1e-6; a million stars in
    tens of milliseconds instead of a spectral sum each)."""
    log_t, log_y = _star_luminance_table()
    return np.exp(np.interp(np.log(temperatures), log_t, log_y))


def seen_directions(
    world_directions: np.ndarray, beta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Aberration of light from infinitely far: camera-frame unit directions ``(n, 3)`` and
    Doppler factors ``(n,)`` of world directions ``(n, 3)`` for a camera moving with
    ``beta`` (eq 4–5 with q = k; the sky shader's ``camera_frame``)."""
    Q, eta = camera_frame_directions(np.asarray(world_directions, dtype=np.float64), beta)
    return Q / np.linalg.norm(Q, axis=1, keepdims=True), eta


def measured_directions(world_directions: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Camera-frame unit directions ``(n, 3)`` of points at rest in the world infinitely far
    along ``world_directions`` ``(n, 3)``, at the camera's time in the frame moving with
    ``beta`` (the "measured" view): k with its part along n = β/|β| contracted by 1/γ."""
    k = np.asarray(world_directions, dtype=np.float64)
    beta = np.asarray(beta, dtype=np.float64)
    b = float(np.linalg.norm(beta))
    if b < SPEED_EPS:
        return k / np.linalg.norm(k, axis=1, keepdims=True)
    n = beta / b
    inv_gamma = np.sqrt((1.0 - b) * (1.0 + b))
    m = k - (1.0 - inv_gamma) * (k @ n)[:, None] * n
    return m / np.linalg.norm(m, axis=1, keepdims=True)


def sky_directions(
    world_directions: np.ndarray, beta: np.ndarray, view: str = "seen"
) -> tuple[np.ndarray, np.ndarray]:
    """Camera-frame unit directions ``(n, 3)`` and Doppler factors ``(n,)`` of sources
    infinitely far in a view ("seen": :func:`seen_directions`; "measured":
    :func:`measured_directions`, η = 1; "classical": the world directions, η = 1)."""
    k = np.asarray(world_directions, dtype=np.float64)
    if view == "seen":
        return seen_directions(k, beta)
    if view == "measured":
        return measured_directions(k, beta), np.ones(len(k))
    if view == "classical":
        return k / np.linalg.norm(k, axis=1, keepdims=True), np.ones(len(k))
    raise ValueError(f"sky_directions: unknown view {view!r}")


def star_flux_xyz(
    field: StarField, eta: np.ndarray, doppler: bool = True, searchlight: bool = True
) -> np.ndarray:
    """Received XYZ flux ``(n, 3)`` (radiance unit × sr) of each star seen with Doppler
    factor ``eta`` ``(n,)``: the blackbody at ηT over the aberrated solid angle Ω/η².

    ``doppler`` / ``searchlight`` False: the disc's radiance switched as every emitter's
    (:func:`terrell.physics.effects.colour_effect_ln_xyz`, gain η⁴) — without Doppler
    XYZ_B(T) η⁴, without searchlight XYZ_B(ηT) at the luminance Y_B(T) — still over Ω/η².
    """
    eta = np.asarray(eta, dtype=np.float64)
    t = field.temperatures / REFERENCE_TEMPERATURE
    ln_shifted = np.log(spectra.blackbody_xyz(REFERENCE_TEMPERATURE, eta * t))
    ln_rest = np.log(spectra.blackbody_xyz(REFERENCE_TEMPERATURE, t))
    ln_xyz = colour_effect_ln_xyz(ln_shifted, ln_rest, 4.0 * np.log(eta), doppler, searchlight)
    return np.exp(ln_xyz) * (field.solid_angles / eta**2)[:, None]


def cone_fraction_measured(cos_half_angle: float, beta: float) -> float:
    """The share of stars uniform in the world within half angle θ_m < 90° of the direction
    of motion in the measured view: (1 − cos θ)/2 with tan θ = tan θ_m / γ (the contraction
    of :func:`measured_directions`)."""
    c = float(cos_half_angle)
    tan_world = np.sqrt(1.0 - c * c) / c * np.sqrt((1.0 - beta) * (1.0 + beta))
    return 0.5 * (1.0 - 1.0 / np.sqrt(1.0 + tan_world**2))


def cone_fraction_seen(cos_half_angle: float, beta: float) -> float:
    """The share of stars uniform in the world seen within half angle θ' of the direction
    of motion: (1 − cos θ)/2 with cos θ = (cos θ' − β)/(1 − β cos θ') (inverse aberration).
    For the cone around the direction opposite the motion, pass −β."""
    c = float(cos_half_angle)
    cos_world = (c - beta) / (1.0 - beta * c)
    return 0.5 * (1.0 - cos_world)


def pixel_coordinates(cam: FrameCamera, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel positions ``(n, 2)`` (x right, y down, (0, 0) the top-left image corner) of
    camera-frame directions ``(n, 3)``, and which are in front of the camera ``(n,)``."""
    view = np.asarray(directions, dtype=np.float64) @ cam.view_rotation().T
    depth = -view[:, 2]
    front = depth > 0.0
    d = np.where(front, depth, 1.0)
    x = view[:, 0] * cam.focal / cam.aspect / d
    y = view[:, 1] * cam.focal / d
    return np.stack([(x + 1.0) * 0.5 * cam.width, (1.0 - y) * 0.5 * cam.height], axis=1), front


def pixel_solid_angle(cam: FrameCamera, directions: np.ndarray) -> np.ndarray:
    """Solid angle ``(n,)`` of one pixel seen along camera-frame unit directions: cos³ψ/f_px²,
    ψ the angle from the view axis, f_px = focal · height / 2."""
    cos_axis = np.asarray(directions, dtype=np.float64) @ np.asarray(cam.forward, dtype=np.float64)
    f_px = cam.focal * cam.height / 2.0
    return np.maximum(cos_axis, 0.0) ** 3 / f_px**2


def splat_stars(
    cam: FrameCamera,
    field: StarField,
    doppler: bool = True,
    searchlight: bool = True,
    view: str = "seen",
) -> np.ndarray:
    """The star pass's picture ``(height, width, 3)`` linear sRGB, CPU reference, with the
    effect switches ``doppler``, ``searchlight`` and ``view`` (:func:`sky_directions`,
    :func:`star_flux_xyz`).

    Each star in front of the camera is spread over the 2 × 2 pixels around its position
    with bilinear (tent) weights (1 − |dx|)(1 − |dy|), which add up to 1, so that the image
    holds its flux exactly: pixel radiance = weight · flux / pixel solid angle.
    """
    img = np.zeros((cam.height, cam.width, 3))
    if len(field) == 0:
        return img
    seen, eta = sky_directions(field.directions, cam.velocity, view)
    px, front = pixel_coordinates(cam, seen)
    flux = star_flux_xyz(field, eta, doppler, searchlight)
    radiance = flux / np.maximum(pixel_solid_angle(cam, seen), 1e-300)[:, None]
    rgb = spectra.xyz_to_linear_srgb(radiance)
    base = np.floor(px - 0.5).astype(np.int64)  # the pixel whose centre is left/above
    for oy in (0, 1):
        for ox in (0, 1):
            ix, iy = base[:, 0] + ox, base[:, 1] + oy
            wx = 1.0 - np.abs(ix + 0.5 - px[:, 0])
            wy = 1.0 - np.abs(iy + 0.5 - px[:, 1])
            ok = front & (ix >= 0) & (iy >= 0) & (ix < cam.width) & (iy < cam.height)
            w = np.clip(wx, 0.0, 1.0) * np.clip(wy, 0.0, 1.0)
            np.add.at(img, (iy[ok], ix[ok]), rgb[ok] * w[ok, None])
    return img


def equirectangular_uv(world_directions: np.ndarray) -> np.ndarray:
    """Map coordinates ``(n, 2)`` in [0, 1] of unit world directions: u = 1/2 + φ/2π with
    the longitude φ = atan2(x, −z) (u = 1/2 along −z, increasing towards +x), v = ϑ/π with
    ϑ the angle from +y (v = 0: the top row, the zenith)."""
    d = np.asarray(world_directions, dtype=np.float64)
    u = 0.5 + np.arctan2(d[:, 0], -d[:, 2]) / (2.0 * np.pi)
    v = np.arccos(np.clip(d[:, 1], -1.0, 1.0)) / np.pi
    return np.stack([u, v], axis=1)


def pixel_directions(cam: FrameCamera) -> np.ndarray:
    """Camera-frame unit directions ``(height, width, 3)`` through the pixel centres."""
    x = ((np.arange(cam.width) + 0.5) / cam.width * 2.0 - 1.0) * cam.aspect / cam.focal
    y = (1.0 - (np.arange(cam.height) + 0.5) / cam.height * 2.0) / cam.focal
    view = np.stack(np.broadcast_arrays(x[None, :], y[:, None], -1.0), axis=-1)
    d = view @ cam.view_rotation()  # view -> camera frame (the rotation's transpose)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


@lru_cache(maxsize=1)
def _z_over_x_table() -> tuple[np.ndarray, np.ndarray]:
    """ln T grid and the blackbody's Z/X there (increasing in T)."""
    log_t = np.linspace(*np.log(MAP_TEMPERATURE_RANGE), 512)
    xyz = spectra.blackbody_xyz(REFERENCE_TEMPERATURE, np.exp(log_t) / REFERENCE_TEMPERATURE)
    return log_t, xyz[:, 2] / xyz[:, 0]


def map_colour_temperature(xyz: np.ndarray) -> np.ndarray:
    """Each map texel's colour temperature ``(n,)``, K: the blackbody's with the same Z/X,
    within :data:`MAP_TEMPERATURE_RANGE` (a texel with X = 0 gets the top, Z = 0 the
    bottom)."""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    log_t, ratio = _z_over_x_table()
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(xyz[:, 0] > 0.0, xyz[:, 2] / np.where(xyz[:, 0] > 0, xyz[:, 0], 1.0), np.inf)
    return np.exp(np.interp(r, ratio, log_t))


def shifted_map_xyz(
    xyz: np.ndarray,
    temperature: np.ndarray,
    eta: np.ndarray,
    doppler: bool = True,
    searchlight: bool = True,
) -> np.ndarray:
    """XYZ ``(n, 3)`` received from map texels of rest XYZ ``(n, 3)`` and colour temperature
    ``(n,)`` seen with Doppler factor ``eta`` ``(n,)``: each component scaled by the
    blackbody's, XYZ ⊙ XYZ_B(ηT) / XYZ_B(T) (exact for a texel of a blackbody's colour:
    the blackbody at ηT, brightness included; docs/sky.md).

    ``doppler`` / ``searchlight`` False: the scale switched as every emitter's
    (:func:`terrell.physics.effects.colour_effect_ln_xyz` against the texel, gain η⁴):
    without Doppler XYZ η⁴, without searchlight the shifted XYZ at the texel's own Y."""
    t = np.asarray(temperature, dtype=np.float64) / REFERENCE_TEMPERATURE
    eta = np.asarray(eta, dtype=np.float64)
    rest = spectra.blackbody_xyz(REFERENCE_TEMPERATURE, t)
    seen = spectra.blackbody_xyz(REFERENCE_TEMPERATURE, eta * t)
    ln_scale = colour_effect_ln_xyz(
        np.log(seen / rest), np.zeros_like(rest), 4.0 * np.log(eta), doppler, searchlight
    )
    return np.asarray(xyz, dtype=np.float64) * np.exp(ln_scale)
