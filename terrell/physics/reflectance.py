"""RGB reflectance as spectra: Mallett & Yuksel (2019) spectral upsampling, CIELAB ΔE.

An RGB albedo (linear sRGB, each channel in [0, 1]) becomes the reflectance spectrum

    rho(lambda) = r B_r(lambda) + g B_g(lambda) + b B_b(lambda)

with the three basis spectra of I. Mallett and C. Yuksel, *Spectral Primary Decomposition for
Rendering with sRGB Reflectance* (EGSR 2019), packaged as ``data/mallett2019_srgb_basis.csv``
(380-780 nm at 5 nm, from colour-science; ``tools/make_reflectance_data.py``). The basis spectra
lie in [0, 1] and sum to 1, so every albedo in the unit cube gives 0 <= rho <= 1, and under
CIE illuminant D65 rho renders as (r, g, b). rho is *linear* in (r, g, b): a filtered texel,
a mix of vertex colours or a Doppler-shifted colour under any light is the same linear
combination of the three basis results (docs/appearance.md).

**Outside 380-780 nm** (a Doppler factor eta samples rho at lambda' eta, far outside the
visible for eta far from 1) each basis spectrum is extended by its end value: B_k(lambda) =
B_k(380 nm) below and B_k(780 nm) above. At both ends the three are within 0.01 of 1/3, so
there rho ~ (r + g + b) / 3: the surface reflects ultraviolet and infrared light neutrally,
as much as its mean visible albedo. This is an assumption (real materials differ there: most
paints absorb UV, most pigments reflect IR); it is what a blue-shifted infrared or a
red-shifted ultraviolet reflection shows.

Wavelengths in nm. Spectra in project units (``spectra.py``: Y = 1 for the 6500 K blackbody).
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

import numpy as np

from . import spectra

__all__ = [
    "BASIS_RANGE_NM",
    "D65_TAIL_TEMPERATURE",
    "LIGHT_SPECTRA",
    "LightKey",
    "RGB_EMISSION_WHITE_K",
    "SurfaceKey",
    "basis_reflectance",
    "cie_d65_spectrum",
    "delta_e_cie76",
    "doppler_lut_2d_of_surface",
    "emission_spectrum_of",
    "light_key",
    "light_source_spectrum",
    "reflected_spectrum_of",
    "rgb_reflectance",
    "rgb_reflected_spectrum",
    "srgb_decode",
    "surface_key",
    "surface_reflectance_of",
    "xyz_to_lab",
]

#: Wavelength range (nm) of the tabulated basis; beyond it the end values are kept.
BASIS_RANGE_NM = (380.0, 780.0)

_BASIS_RESOURCE = "data/mallett2019_srgb_basis.csv"
_D65_RESOURCE = "data/cie_d65.csv"


def _load_table(resource: str, n_columns: int) -> tuple[np.ndarray, np.ndarray]:
    text = resources.files("terrell.physics").joinpath(resource).read_text("utf-8")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if lines[0].split(",")[0].strip() != "wavelength_nm":
        raise RuntimeError(f"{resource}: missing header row 'wavelength_nm,...'")
    table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=np.float64)
    if table.ndim != 2 or table.shape[1] != n_columns + 1 or np.any(np.diff(table[:, 0]) <= 0):
        raise RuntimeError(f"{resource}: expected increasing wavelengths and {n_columns} columns")
    wavelength, values = table[:, 0].copy(), table[:, 1:].copy()
    wavelength.setflags(write=False)
    values.setflags(write=False)
    return wavelength, values


@lru_cache(maxsize=1)
def _basis() -> tuple[np.ndarray, np.ndarray]:
    wavelength, published = _load_table(_BASIS_RESOURCE, 3)
    if (wavelength[0], wavelength[-1]) != BASIS_RANGE_NM:
        raise RuntimeError(f"{_BASIS_RESOURCE}: expected 380-780 nm")
    # The published basis round-trips under D65 with colour-science's 5-nm quadrature; with
    # this project's (1-nm CIE table, the basis interpolated linearly) the round trip is off
    # by up to 1.3e-3. The 3x3 matrix M with rgb -> linear sRGB under D65 = M rgb is undone
    # once: B' = B M^-1 (every value changes by at most 1.2e-3; the three sum to 1 within
    # 2.3e-4; docs/appearance.md).
    cmf_wavelength, cmf = spectra.cie_1931_2deg()
    lam = cmf_wavelength[:, None]
    on_grid = np.stack([np.interp(cmf_wavelength, wavelength, published[:, k]) for k in range(3)])
    xyz = (on_grid * cie_d65_spectrum(lam)[:, 0]) @ cmf  # (3 basis, 3 XYZ)
    m = spectra.xyz_to_linear_srgb(xyz).T  # column k: the sRGB of basis k
    basis = published @ np.linalg.inv(m)
    basis.setflags(write=False)
    return wavelength, basis


def basis_reflectance(wavelength_nm: np.ndarray | float) -> np.ndarray:
    """The three Mallett-Yuksel basis spectra at these wavelengths.

    Linear interpolation of the 5-nm table; outside 380-780 nm the end values (see the
    module docstring).

    Parameters
    ----------
    wavelength_nm : (...) float
        Wavelengths in nm.

    Returns
    -------
    (..., 3) float
        B_r, B_g, B_b, each in [0, 1].
    """
    wavelength, basis = _basis()
    lam = np.asarray(wavelength_nm, dtype=np.float64)
    return np.stack([np.interp(lam, wavelength, basis[:, k]) for k in range(3)], axis=-1)


def _check_rgb(rgb) -> np.ndarray:
    c = np.asarray(rgb, dtype=np.float64)
    if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0.0) or np.any(c > 1.0):
        raise ValueError(f"an RGB albedo must be 3 numbers in [0, 1], got {rgb!r}")
    return c


def rgb_reflectance(wavelength_nm: np.ndarray | float, rgb) -> np.ndarray:
    """Reflectance spectrum rho(lambda) = r B_r + g B_g + b B_b of a linear sRGB albedo.

    Parameters
    ----------
    wavelength_nm : (...) float
        Wavelengths in nm.
    rgb : (3,) float
        Linear sRGB albedo, each channel in [0, 1].

    Returns
    -------
    (...) float
        Reflectance in [0, 1].
    """
    return basis_reflectance(wavelength_nm) @ _check_rgb(rgb)


def rgb_reflected_spectrum(rgb, light_temperature: float) -> spectra.Spectrum:
    """Spectrum of a diffuse/ambient reflection of an RGB albedo: rho_rgb(lambda) B(lambda, T_L).

    The RGB twin of :func:`terrell.physics.spectra.reflected_spectrum` (unit light intensity).
    Linear in ``rgb``: the reflection of (r, g, b) is r, g, b times those of (1, 0, 0),
    (0, 1, 0), (0, 0, 1). An RGB material's own emission (strength E) is E times this spectrum
    at T_L = 6500 K: it glows with the colour its albedo has under the unit 6500 K light.

    Parameters
    ----------
    rgb : (3,) float
        Linear sRGB albedo in [0, 1].
    light_temperature : float
        T_L in K, > 0.

    Returns
    -------
    Spectrum
        Callable wavelength_nm (...) -> radiance in project units (...).
    """
    c = _check_rgb(rgb)
    light = light_source_spectrum(light_temperature)

    def spectrum(wavelength_nm: np.ndarray) -> np.ndarray:
        with np.errstate(under="ignore"):
            return (basis_reflectance(wavelength_nm) @ c) * light(wavelength_nm)

    return spectrum


#: Correlated colour temperature (K) of D65, whose blackbody continues the table's ends.
D65_TAIL_TEMPERATURE = 6504.0


def _d65_table(lam: np.ndarray, wavelength: np.ndarray, power: np.ndarray) -> np.ndarray:
    out = np.interp(lam, wavelength, power)
    for end in (0, -1):  # beyond the table: the blackbody of D65's CCT, matched at the end
        outside = lam < wavelength[0] if end == 0 else lam > wavelength[-1]
        if np.any(outside):
            tail = spectra.planck_radiance(lam[outside], D65_TAIL_TEMPERATURE)
            match = spectra.planck_radiance(wavelength[end], D65_TAIL_TEMPERATURE)
            out[outside] = power[end] * tail / match
    return out


@lru_cache(maxsize=1)
def _d65() -> tuple[np.ndarray, np.ndarray, float]:
    wavelength, power = _load_table(_D65_RESOURCE, 1)
    cmf_wavelength, cmf = spectra.cie_1931_2deg()
    y = float(np.sum(cmf[:, 1] * _d65_table(cmf_wavelength, wavelength, power[:, 0])))
    return wavelength, power[:, 0], 1.0 / y


def cie_d65_spectrum(wavelength_nm: np.ndarray | float) -> np.ndarray:
    """CIE illuminant D65 scaled to luminance Y = 1 (project quadrature), the basis' white.

    Linear interpolation of the 5-nm table (300-780 nm); beyond it the Planck spectrum of
    D65's correlated colour temperature (6504 K), scaled to the table's end value, so that a
    Doppler-shifted D65 light stays finite and physical (its infrared and ultraviolet fall off
    as a 6504 K body's). The reference white of the RGB reflectance: under it an albedo
    (r, g, b) has linear sRGB (r, g, b). A light with ``spectrum = "D65"`` has this spectrum
    times its intensity.

    Parameters
    ----------
    wavelength_nm : (...) float

    Returns
    -------
    (...) float
        Radiance in project units.
    """
    wavelength, power, scale = _d65()
    lam = np.atleast_1d(np.asarray(wavelength_nm, dtype=np.float64))
    out = scale * _d65_table(lam.ravel(), wavelength, power).reshape(lam.shape)
    return out.reshape(np.shape(wavelength_nm))


# --- lights: a blackbody temperature or D65 --------------------------------------------------
#: A light key: a blackbody colour temperature (float, K) or ``"D65"``.
LightKey = float | str
#: Values of a light's ``spectrum``.
LIGHT_SPECTRA = ("blackbody", "D65")


def light_key(light) -> LightKey:
    """The key of a light's spectrum: ``"D65"`` for ``spectrum = "D65"``, else its
    temperature."""
    if getattr(light, "spectrum", "blackbody") == "D65":
        return "D65"
    return float(light.temperature)


def light_source_spectrum(key: LightKey) -> spectra.Spectrum:
    """The spectrum (unit intensity, project units) of a light key."""
    if key == "D65":
        return cie_d65_spectrum
    return spectra.light_spectrum(float(key))


def _light_arg(key: LightKey):
    """What the spectra module's 2-D builders take: a temperature, or the spectrum."""
    return cie_d65_spectrum if key == "D65" else float(key)


def srgb_decode(encoded01: np.ndarray | float) -> np.ndarray:
    """The sRGB transfer function inverted (IEC 61966-2-1): encoded [0, 1] -> linear [0, 1].

    v / 12.92 for v <= 0.04045, else ((v + 0.055) / 1.055)^2.4 (inverse of
    :func:`terrell.image.srgb_encode`).

    Parameters
    ----------
    encoded01 : (...) float

    Returns
    -------
    (...) float
    """
    v = np.asarray(encoded01, dtype=np.float64)
    return np.where(v <= 0.04045, v / 12.92, ((np.maximum(v, 0.04045) + 0.055) / 1.055) ** 2.4)


def xyz_to_lab(xyz: np.ndarray, white_xyz: np.ndarray) -> np.ndarray:
    """CIE 1976 L*a*b* (CIE 015:2018) of XYZ relative to a reference white.

    Parameters
    ----------
    xyz : (..., 3) float
    white_xyz : (3,) float
        The reference white X_n, Y_n, Z_n (> 0).

    Returns
    -------
    (..., 3) float
        L*, a*, b* (L* = 100 for the white).
    """
    t = np.asarray(xyz, dtype=np.float64) / np.asarray(white_xyz, dtype=np.float64)
    delta = 6.0 / 29.0
    f = np.where(t > delta**3, np.cbrt(t), t / (3.0 * delta**2) + 4.0 / 29.0)
    return np.stack(
        [
            116.0 * f[..., 1] - 16.0,
            500.0 * (f[..., 0] - f[..., 1]),
            200.0 * (f[..., 1] - f[..., 2]),
        ],
        axis=-1,
    )


def delta_e_cie76(lab_a: np.ndarray, lab_b: np.ndarray) -> np.ndarray:
    """CIE 1976 colour difference ΔE*ab: the Euclidean distance in L*a*b*.

    Parameters
    ----------
    lab_a, lab_b : (..., 3) float

    Returns
    -------
    (...) float
    """
    return np.linalg.norm(np.asarray(lab_a) - np.asarray(lab_b), axis=-1)


# --- a material's spectra, named by a hashable key (the tables are cached by it) -----------
#: Colour temperature (K) of the white an RGB material's emission is defined against.
RGB_EMISSION_WHITE_K = 6500.0

#: A surface key: ("temperature", T_s) for the paper's blackbody-colour surface, ("rgb", (r, g,
#: b)) for a linear sRGB albedo.
SurfaceKey = tuple


def surface_key(material) -> SurfaceKey:
    """The key of a material's surface colour: ``("rgb", (r, g, b))`` when it has an RGB
    ``color`` (not None), else ``("temperature", T_s)``.

    Parameters
    ----------
    material : object
        With ``temperature`` and optionally ``color`` (``terrell.scene.model.Material``).
    """
    color = getattr(material, "color", None)
    if color is not None:
        return ("rgb", tuple(float(c) for c in _check_rgb(color)))
    return ("temperature", float(material.temperature))


def surface_reflectance_of(key: SurfaceKey) -> spectra.Spectrum:
    """The reflectance spectrum rho(lambda) of a surface key (in [0, 1])."""
    kind, value = key
    if kind == "rgb":
        rgb = np.asarray(value, dtype=np.float64)
        return lambda wavelength_nm: basis_reflectance(wavelength_nm) @ rgb
    if kind == "temperature":
        return lambda wavelength_nm: spectra.surface_reflectance(wavelength_nm, value)
    raise ValueError(f"unknown surface kind {kind!r}")


def reflected_spectrum_of(key: SurfaceKey, light: LightKey) -> spectra.Spectrum:
    """rho(lambda) S_L(lambda) of a surface key under a light key (unit light intensity)."""
    if key[0] == "temperature" and light != "D65":
        return spectra.reflected_spectrum(key[1], float(light))
    if key[0] == "rgb":
        return rgb_reflected_spectrum(key[1], light)
    rho, source = surface_reflectance_of(key), light_source_spectrum(light)
    return lambda wavelength_nm: rho(wavelength_nm) * source(wavelength_nm)


def emission_spectrum_of(key: SurfaceKey) -> spectra.Spectrum:
    """A surface's own emission per unit strength E: B(lambda, T_s) for a blackbody-colour
    surface, rho_rgb(lambda) B(lambda, 6500 K) for an RGB one (it glows in its albedo's
    colour under the unit 6500 K light)."""
    if key[0] == "temperature":
        return spectra.emission_spectrum(key[1])
    return rgb_reflected_spectrum(key[1], RGB_EMISSION_WHITE_K)


def doppler_lut_2d_of_surface(key: SurfaceKey, light: LightKey) -> np.ndarray:
    """The 2-D Doppler table (:func:`terrell.physics.spectra.doppler_lut_2d`) of a surface key
    under a light key, default samples and ranges."""
    if key[0] == "temperature" and light != "D65":
        return spectra.doppler_lut_2d(key[1], float(light))
    return spectra.doppler_lut_2d_of(surface_reflectance_of(key), _light_arg(light))
