"""Spectra, colour matching and the spectral Doppler shift.

Everything the renderer needs to turn "a surface of colour temperature T_s lit by a light of
colour temperature T_L, seen with Doppler factor eta" into CIE XYZ and linear sRGB.

Units and conventions (see ``docs/colour.md``):

* Wavelengths are in nanometres.
* :func:`planck_radiance` is the absolute Planck function B_lambda in W sr^-1 m^-3.
* The project's radiance unit is "the luminance of a 6500 K blackbody": a *project spectrum*
  L(lambda) is B_lambda / :data:`RADIANCE_UNIT`, and XYZ = sum_i cmf(lambda_i) L(lambda_i)
  d_lambda over the CIE 1-nm table (360-830 nm, d_lambda = 1 nm, plain sum), so that
  ``blackbody_xyz(6500.0)[1] == 1``.
* Doppler factor eta = received / emitted photon energy (eta > 1: blue shift). The received
  spectral radiance is L'_lambda(lambda') = eta^5 L_lambda(lambda' eta).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from importlib import resources

import numpy as np

from terrell.tolerances import (
    DOPPLER_LUT_2D_LOG_ETA_FINE,
    DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE,
    DOPPLER_LUT_2D_LOG_ETA_RANGE,
    DOPPLER_LUT_2D_LOG_SHIFT_FINE,
    DOPPLER_LUT_2D_LOG_SHIFT_RANGE,
    DOPPLER_LUT_2D_SAMPLES,
    DOPPLER_LUT_LOG_ETA_RANGE,
    DOPPLER_LUT_SAMPLES,
)

__all__ = [
    "BOLTZMANN",
    "DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE",
    "FIRST_RADIATION_CONSTANT_L",
    "LINEAR_SRGB_TO_XYZ",
    "PLANCK",
    "RADIANCE_UNIT",
    "SECOND_RADIATION_CONSTANT",
    "SPEED_OF_LIGHT",
    "SRGB_WHITE_XY",
    "STEFAN_BOLTZMANN",
    "WIEN_DISPLACEMENT",
    "XYZ_TO_LINEAR_SRGB",
    "Spectrum",
    "blackbody_spectrum",
    "blackbody_xyz",
    "cie_1931_2deg",
    "doppler_lut",
    "doppler_lut_2d",
    "doppler_lut_2d_of",
    "doppler_shifted_reflectance_xyz",
    "doppler_shifted_reflection_xyz",
    "doppler_shifted_xyz",
    "emission_spectrum",
    "light_spectrum",
    "linear_srgb_to_xyz",
    "lut_2d_log_eta_grid",
    "lut_2d_log_shift_grid",
    "lookup_doppler_lut",
    "lookup_doppler_lut_2d",
    "luminance",
    "planck_radiance",
    "reflected_spectrum",
    "surface_reflectance",
    "xyz_to_linear_srgb",
    "xyz_to_xy",
]

#: A spectrum: elementwise callable, wavelength in nm (any shape) -> radiance in project units
#: (same shape), in the rest frame of the emitter.
Spectrum = Callable[[np.ndarray], np.ndarray]

# --- CODATA 2018 (h, c, k exact in the SI; sigma and b follow from them) -------------------
#: Planck constant h, J s.
PLANCK = 6.62607015e-34
#: Speed of light c, m s^-1.
SPEED_OF_LIGHT = 299792458.0
#: Boltzmann constant k, J K^-1.
BOLTZMANN = 1.380649e-23
#: Stefan-Boltzmann constant sigma, W m^-2 K^-4 (CODATA 2018).
STEFAN_BOLTZMANN = 5.670374419e-8
#: Wien wavelength displacement law constant b, m K (CODATA 2018).
WIEN_DISPLACEMENT = 2.897771955e-3
#: First radiation constant for spectral radiance, c_1L = 2 h c^2, W m^2 sr^-1.
FIRST_RADIATION_CONSTANT_L = 2.0 * PLANCK * SPEED_OF_LIGHT**2
#: Second radiation constant c_2 = h c / k, m K.
SECOND_RADIATION_CONSTANT = PLANCK * SPEED_OF_LIGHT / BOLTZMANN

_LN_C1L = float(np.log(FIRST_RADIATION_CONSTANT_L))
_LN_C2 = float(np.log(SECOND_RADIATION_CONSTANT))
# exp(x) for x below this is treated as 0 (keeps clear of subnormals, so no underflow flag).
_LN_TINY = -708.0
# exp(x) for x above this would overflow float64.
_LN_HUGE = float(np.log(np.finfo(np.float64).max))

_CMF_RESOURCE = "data/cie1931_2deg_cmf.csv"
#: Wavelength step of the CIE table and of every XYZ integral here, nm.
_D_LAMBDA_NM = 1.0


# --- colour-matching functions -----------------------------------------------------------
@lru_cache(maxsize=1)
def _load_cmf() -> tuple[np.ndarray, np.ndarray]:
    text = resources.files("terrell.physics").joinpath(_CMF_RESOURCE).read_text("utf-8")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if lines[0].split(",")[0].strip() != "wavelength_nm":
        raise RuntimeError(f"{_CMF_RESOURCE}: missing header row 'wavelength_nm,...'")
    table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=np.float64)
    wavelength = table[:, 0].copy()
    cmf = table[:, 1:4].copy()
    expected = np.arange(360.0, 831.0, _D_LAMBDA_NM)
    if table.shape != (expected.size, 4) or not np.array_equal(wavelength, expected):
        raise RuntimeError(f"{_CMF_RESOURCE}: expected 360-830 nm at 1 nm steps")
    wavelength.setflags(write=False)
    cmf.setflags(write=False)
    return wavelength, cmf


def cie_1931_2deg() -> tuple[np.ndarray, np.ndarray]:
    """The CIE 1931 2-degree standard observer colour-matching functions.

    Loaded once from the packaged table ``data/cie1931_2deg_cmf.csv`` (CIE 015:2018, 1-nm
    table) and cached; the arrays are read-only.

    Returns
    -------
    wavelength_nm : (k,) float
        360, 361, ..., 830 nm (k = 471).
    cmf : (k, 3) float
        x_bar, y_bar, z_bar at those wavelengths.
    """
    return _load_cmf()


@lru_cache(maxsize=1)
def _xyz_weights() -> np.ndarray:
    # (k, 3): cmf * d_lambda, the quadrature weights of every XYZ integral (plain 1-nm sum).
    weights = _load_cmf()[1] * _D_LAMBDA_NM
    weights.setflags(write=False)
    return weights


# --- Planck function ----------------------------------------------------------------------
def _ln_expm1(x: np.ndarray, ln_x: np.ndarray) -> np.ndarray:
    """ln(exp(x) - 1) for x > 0 without overflow or underflow; ``ln_x`` = ln(x)."""
    out = np.empty_like(x)
    small = ln_x < np.log(1e-5)
    large = x > 40.0
    mid = ~(small | large)
    # x < 1e-5: ln(x) + ln(1 + x/2 + x^2/6); the dropped terms are below 1e-16 relative.
    xs = x[small]
    out[small] = ln_x[small] + np.log1p(xs * (0.5 + xs / 6.0))
    # x > 40: exp(-x) < 5e-18 is below float64 resolution of x.
    out[large] = x[large]
    out[mid] = np.log(np.expm1(x[mid]))
    return out


def _ln_planck(wavelength_nm: np.ndarray, temperature: np.ndarray) -> np.ndarray:
    """ln B_lambda (SI) for broadcast, validated, positive float64 arrays."""
    ln_lam = np.log(wavelength_nm) + np.log(1e-9)
    ln_x = _LN_C2 - ln_lam - np.log(temperature)
    # x itself is only needed where it is neither tiny nor huge; clip keeps exp() quiet.
    x = np.exp(np.clip(ln_x, -700.0, 700.0))
    return _LN_C1L - 5.0 * ln_lam - _ln_expm1(x, ln_x)


def _exp_safe(ln_value: np.ndarray) -> np.ndarray:
    """exp() that returns exactly 0 below e^-708 and inf above the float64 range, silently."""
    out = np.zeros_like(ln_value)
    ok = ln_value >= _LN_TINY
    over = ln_value > _LN_HUGE
    ok &= ~over
    out[ok] = np.exp(ln_value[ok])
    out[over] = np.inf
    return out


def _positive(name: str, value: np.ndarray | float) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"{name} must be finite and > 0")
    return arr


def planck_radiance(
    wavelength_nm: np.ndarray | float, temperature: np.ndarray | float
) -> np.ndarray:
    """Absolute spectral radiance of a blackbody, Planck's law per unit wavelength.

    B_lambda(lambda, T) = 2 h c^2 / lambda^5 / (exp(h c / (lambda k T)) - 1), with CODATA 2018
    constants. Evaluated in log space with ``expm1``; the Wien tail where the result would be
    below ~1e-308 is returned as exactly 0, so no floating-point warning is raised for any
    T > 0 and wavelength > 0 (safe under ``np.seterr(all="raise")``).

    Parameters
    ----------
    wavelength_nm : (...) float
        Wavelength in nm, > 0.
    temperature : (...) float
        Temperature in K, > 0; broadcast against ``wavelength_nm``.

    Returns
    -------
    (...) float
        B_lambda in W sr^-1 m^-3 (broadcast shape).

    Raises
    ------
    ValueError
        If a wavelength or temperature is not finite and positive.
    """
    lam, temp = np.broadcast_arrays(
        _positive("wavelength_nm", wavelength_nm), _positive("temperature", temperature)
    )
    return _exp_safe(_ln_planck(lam, temp))


def _radiance_unit() -> float:
    wavelength, _ = _load_cmf()
    y_weights = _xyz_weights()[:, 1]
    return float(np.sum(y_weights * planck_radiance(wavelength, 6500.0)))


#: The project's radiance unit in SI: sum_i y_bar(lambda_i) B_lambda(lambda_i, 6500 K) * 1 nm
#: over the CIE 1-nm table (W sr^-1 m^-3 * nm). Project spectra are B_lambda / RADIANCE_UNIT,
#: so the 6500 K blackbody has Y = 1 exactly.
RADIANCE_UNIT: float = _radiance_unit()


def blackbody_spectrum(
    wavelength_nm: np.ndarray | float, temperature: np.ndarray | float
) -> np.ndarray:
    """Blackbody spectral radiance in project units, B_lambda(lambda, T) / RADIANCE_UNIT.

    Parameters
    ----------
    wavelength_nm : (...) float
        Wavelength in nm, > 0.
    temperature : (...) float
        Temperature in K, > 0; broadcast against ``wavelength_nm``.

    Returns
    -------
    (...) float
        Radiance such that the 6500 K blackbody has luminance Y = 1.
    """
    return planck_radiance(wavelength_nm, temperature) / RADIANCE_UNIT


def surface_reflectance(
    wavelength_nm: np.ndarray | float, surface_temperature: np.ndarray | float
) -> np.ndarray:
    """The paper's colour-temperature surface model: spectral reflectance of a surface.

    rho(lambda) = B_lambda(lambda, T_s) / B_lambda(lambda_peak, T_s), lambda_peak = b / T_s
    with b Wien's displacement constant, so 0 <= rho <= 1 with rho = 1 at the peak. rho
    depends on lambda * T_s only, which is why a Doppler shift by eta turns a surface of
    colour temperature T_s into one of eta * T_s exactly.

    Parameters
    ----------
    wavelength_nm : (...) float
        Wavelength in nm, > 0.
    surface_temperature : (...) float
        Colour temperature T_s of the surface in K, > 0; broadcast against ``wavelength_nm``.

    Returns
    -------
    (...) float
        Reflectance in [0, 1].
    """
    lam, temp = np.broadcast_arrays(
        _positive("wavelength_nm", wavelength_nm),
        _positive("surface_temperature", surface_temperature),
    )
    peak_nm = WIEN_DISPLACEMENT / temp * 1e9
    ln_rho = _ln_planck(lam, temp) - _ln_planck(peak_nm, temp)
    # Mathematically ln_rho <= 0 (b is the peak to 1e-10, so the true maximum exceeds 1 by
    # ~1e-20); clipping only removes rounding noise.
    return _exp_safe(np.minimum(ln_rho, 0.0))


# --- component spectra of the renderer's Phong model ----------------------------------------
def light_spectrum(light_temperature: float, intensity: float = 1.0) -> Spectrum:
    """Spectrum of the light arriving from a light source (specular term's colour).

    A light of colour temperature T_L and intensity I has the spectrum I * B(lambda, T_L) in
    project units (``blackbody_spectrum``): with I = 1 and T_L = 6500 K its luminance is 1.

    Parameters
    ----------
    light_temperature : float
        T_L in K, > 0.
    intensity : float, optional
        I, >= 0 (default 1).

    Returns
    -------
    Spectrum
        Callable wavelength_nm (...) -> radiance (...).
    """
    temp = float(_positive("light_temperature", light_temperature))
    scale = float(intensity)

    def spectrum(wavelength_nm: np.ndarray) -> np.ndarray:
        return scale * blackbody_spectrum(wavelength_nm, temp)

    return spectrum


def reflected_spectrum(surface_temperature: float, light_temperature: float) -> Spectrum:
    """Spectrum of a diffuse/ambient reflection: rho(lambda, T_s) * B(lambda, T_L).

    The renderer multiplies it by the light intensity and the Phong geometry factor
    (k_a, or k_d * max(n.l, 0)). Its Doppler shift is exact: eta^5 rho(lambda eta, T_s)
    B(lambda eta, T_L) = rho(lambda, eta T_s) B(lambda, eta T_L).

    Parameters
    ----------
    surface_temperature : float
        T_s in K, > 0 (the surface's colour, :func:`surface_reflectance`).
    light_temperature : float
        T_L in K, > 0.

    Returns
    -------
    Spectrum
        Callable wavelength_nm (...) -> radiance in project units (...).
    """
    t_s = float(_positive("surface_temperature", surface_temperature))
    t_l = float(_positive("light_temperature", light_temperature))

    def spectrum(wavelength_nm: np.ndarray) -> np.ndarray:
        with np.errstate(under="ignore"):
            return surface_reflectance(wavelength_nm, t_s) * blackbody_spectrum(wavelength_nm, t_l)

    return spectrum


def emission_spectrum(surface_temperature: float) -> Spectrum:
    """Spectrum of a surface's own (thermal-like) emission: B(lambda, T_s) in project units.

    The renderer multiplies it by the material's emission strength E; E = 1 at 6500 K at rest
    gives Y = 1.

    Parameters
    ----------
    surface_temperature : float
        T_s in K, > 0.

    Returns
    -------
    Spectrum
        Callable wavelength_nm (...) -> radiance in project units (...).
    """
    temp = float(_positive("surface_temperature", surface_temperature))

    def spectrum(wavelength_nm: np.ndarray) -> np.ndarray:
        return blackbody_spectrum(wavelength_nm, temp)

    return spectrum


# --- Doppler shift and XYZ ----------------------------------------------------------------
def doppler_shifted_xyz(spectrum: Spectrum, eta: np.ndarray | float) -> np.ndarray:
    """CIE XYZ of a spectrum received with Doppler factor(s) eta.

    The received spectral radiance is L'_lambda(lambda') = eta^5 L_lambda(lambda' eta)
    (equivalently, I_nu / nu^3 is invariant), integrated against the CIE 1931 CMFs as
    a plain 1-nm sum over 360-830 nm, the same quadrature that defines ``RADIANCE_UNIT``. For
    a blackbody this equals the blackbody at eta * T exactly, brightness included.

    Parameters
    ----------
    spectrum : Spectrum
        Elementwise callable wavelength_nm (m, k) -> radiance in project units (m, k), rest
        frame of the emitter. Evaluated with underflow ignored (tails flush to 0).
    eta : float or (m,) float
        Doppler factors (received / emitted photon energy), finite and > 0.

    Returns
    -------
    (3,) or (m, 3) float
        XYZ (project units: Y = 1 for the 6500 K blackbody at eta = 1).
    """
    eta_arr = _positive("eta", eta)
    scalar = eta_arr.ndim == 0
    eta_1d = np.atleast_1d(eta_arr)
    if eta_1d.ndim != 1:
        raise ValueError("eta must be a scalar or a 1-D array")
    wavelength, _ = _load_cmf()
    with np.errstate(under="ignore"):
        radiance = np.asarray(spectrum(wavelength[None, :] * eta_1d[:, None]), dtype=np.float64)
        received = eta_1d[:, None] ** 5 * radiance
        xyz = received @ _xyz_weights()
    return xyz[0] if scalar else xyz


def blackbody_xyz(temperature: float, eta: np.ndarray | float = 1.0) -> np.ndarray:
    """CIE XYZ of a blackbody of temperature T (project units) seen with Doppler factor eta.

    Parameters
    ----------
    temperature : float
        T in K, > 0.
    eta : float or (m,) float, optional
        Doppler factor(s), default 1.

    Returns
    -------
    (3,) or (m, 3) float
        XYZ; equal to ``blackbody_xyz(eta * T)``.
    """
    return doppler_shifted_xyz(emission_spectrum(temperature), eta)


def luminance(xyz: np.ndarray) -> np.ndarray:
    """Luminance Y of XYZ colours.

    Parameters
    ----------
    xyz : (..., 3) float

    Returns
    -------
    (...) float
    """
    return np.asarray(xyz, dtype=np.float64)[..., 1]


# --- XYZ <-> linear sRGB ------------------------------------------------------------------
#: sRGB (IEC 61966-2-1) primaries R, G, B and the D65 white point, CIE 1931 xy.
_SRGB_PRIMARIES_XY = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
#: D65 white point chromaticity used by sRGB.
SRGB_WHITE_XY = (0.3127, 0.3290)


def _xy_to_xyz_unit_y(xy: np.ndarray) -> np.ndarray:
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x / y, np.ones_like(x), (1.0 - x - y) / y], axis=-1)


def _srgb_matrix() -> np.ndarray:
    primaries = _xy_to_xyz_unit_y(_SRGB_PRIMARIES_XY).T  # columns: R, G, B at Y = 1
    white = _xy_to_xyz_unit_y(np.array(SRGB_WHITE_XY))
    scale = np.linalg.solve(primaries, white)
    return primaries * scale[None, :]


#: Linear sRGB -> XYZ (3, 3), derived from the IEC 61966-2-1 primaries and D65 white (white
#: RGB (1, 1, 1) -> Y = 1). Agrees with the standard's printed 4-decimal matrix to 5e-5.
LINEAR_SRGB_TO_XYZ: np.ndarray = _srgb_matrix()
#: XYZ -> linear sRGB (3, 3), the exact inverse of ``LINEAR_SRGB_TO_XYZ``.
XYZ_TO_LINEAR_SRGB: np.ndarray = np.linalg.inv(LINEAR_SRGB_TO_XYZ)
LINEAR_SRGB_TO_XYZ.setflags(write=False)
XYZ_TO_LINEAR_SRGB.setflags(write=False)


def xyz_to_linear_srgb(xyz: np.ndarray) -> np.ndarray:
    """Convert XYZ to linear (scene-referred, unclipped) sRGB.

    Parameters
    ----------
    xyz : (..., 3) float

    Returns
    -------
    (..., 3) float
        Linear sRGB; may be negative (out of gamut) or above 1.
    """
    return np.asarray(xyz, dtype=np.float64) @ XYZ_TO_LINEAR_SRGB.T


def linear_srgb_to_xyz(rgb: np.ndarray) -> np.ndarray:
    """Convert linear sRGB to XYZ.

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    return np.asarray(rgb, dtype=np.float64) @ LINEAR_SRGB_TO_XYZ.T


def xyz_to_xy(xyz: np.ndarray) -> np.ndarray:
    """CIE 1931 chromaticity x = X / (X + Y + Z), y = Y / (X + Y + Z).

    Parameters
    ----------
    xyz : (..., 3) float

    Returns
    -------
    (..., 2) float
        Chromaticity; where X + Y + Z <= 0 (black) the D65 white point is returned.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    total = xyz.sum(axis=-1, keepdims=True)
    ok = total > 0.0
    safe = np.where(ok, total, 1.0)
    return np.where(ok, xyz[..., :2] / safe, np.asarray(SRGB_WHITE_XY))


# --- Doppler look-up table (what the GPU samples) ------------------------------------------
_LUT_FLOOR = 1e-300


def doppler_lut(
    spectrum: Spectrum,
    samples: int = DOPPLER_LUT_SAMPLES,
    log_eta_range: tuple[float, float] = DOPPLER_LUT_LOG_ETA_RANGE,
) -> np.ndarray:
    """Tabulate ln XYZ(eta) of a spectrum for the GPU.

    Sample i (0 <= i < samples) is at ln eta_i = lo + i (hi - lo) / (samples - 1) and holds
    ln(max(XYZ(eta_i), 1e-300)) with XYZ from :func:`doppler_shifted_xyz`. Read it with
    :func:`lookup_doppler_lut` (the GPU does the same). With the defaults (ln eta in
    [-12, 12], 4096 samples) the measured worst relative XYZ error for eta in [1e-2, 1e2],
    over blackbodies of 1000-20000 K and reflected spectra rho(T_s) B(T_L) with T_s, T_L in
    1000-20000 K, is 2.0e-3 counting every component above 1e-200 (the deep Wien tail, where
    ln XYZ is most curved), 1.6e-4 above 1e-12 and 1.2e-4 above 1e-6 (project units, Y = 1
    for 6500 K); see ``docs/colour.md``.

    Parameters
    ----------
    spectrum : Spectrum
        Rest-frame spectrum in project units.
    samples : int, optional
        Number of samples, >= 2.
    log_eta_range : (2,) float, optional
        (lo, hi) of ln eta, lo < hi.

    Returns
    -------
    (samples, 3) float
        ln X, ln Y, ln Z (finite).
    """
    lo, hi = _check_lut_range(log_eta_range)
    if int(samples) != samples or samples < 2:
        raise ValueError("samples must be an integer >= 2")
    eta = np.exp(np.linspace(lo, hi, int(samples)))
    xyz = doppler_shifted_xyz(spectrum, eta)
    return np.log(np.maximum(xyz, _LUT_FLOOR))


def _check_lut_range(log_eta_range: tuple[float, float]) -> tuple[float, float]:
    lo, hi = (float(v) for v in log_eta_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError("log_eta_range must be finite (lo, hi) with lo < hi")
    return lo, hi


def lookup_doppler_lut(
    lut: np.ndarray,
    log_eta_range: tuple[float, float],
    log_eta: np.ndarray | float,
) -> np.ndarray:
    """CPU emulation of the GPU's read of a :func:`doppler_lut` table.

    With n = len(lut) and t = (ln eta - lo) (n - 1) / (hi - lo), i = clip(floor(t), 0, n - 2),
    f = t - i: ln XYZ = (1 - f) lut[i] + f lut[i + 1], then XYZ = exp(ln XYZ). Inside the range
    this is linear interpolation in ln eta; beyond the ends f < 0 or f > 1, i.e. linear
    extrapolation with the end segment's slope. exp() flushes to 0 below e^-708 and is capped
    at the largest float64.

    Parameters
    ----------
    lut : (n, 3) float
        Table from :func:`doppler_lut`.
    log_eta_range : (2,) float
        The (lo, hi) the table was built with (default tables: ``DOPPLER_LUT_LOG_ETA_RANGE``).
    log_eta : (...) float
        ln eta values to look up.

    Returns
    -------
    (..., 3) float
        XYZ.
    """
    lut = np.asarray(lut, dtype=np.float64)
    if lut.ndim != 2 or lut.shape[1] != 3 or lut.shape[0] < 2:
        raise ValueError("lut must have shape (n, 3) with n >= 2")
    lo, hi = _check_lut_range(log_eta_range)
    n = lut.shape[0]
    t = (np.asarray(log_eta, dtype=np.float64) - lo) * ((n - 1) / (hi - lo))
    i = np.clip(np.floor(t), 0, n - 2).astype(np.intp)
    f = (t - i)[..., None]
    ln_xyz = (1.0 - f) * lut[i] + f * lut[i + 1]
    return _exp_safe(np.minimum(ln_xyz, _LN_HUGE))


# --- object-frame shading: the reflection under a Doppler-shifted light (docs/shading.md) --
def doppler_shifted_reflection_xyz(
    surface_temperature: float,
    light_temperature: float,
    eta: np.ndarray | float,
    eta_light: np.ndarray | float,
) -> np.ndarray:
    """Brute-force XYZ of a diffuse reflection shaded in a moving object's rest frame.

    The light (blackbody T_L, unit intensity, at rest in the world frame) reaches the object
    with Doppler factor eta_light = E_object / E_world, so its spectral irradiance there is
    eta_light^3 B(eta_light lambda, T_L); the surface reflects rho(lambda, T_s) of it and the
    camera receives it with eta = E_camera / E_object. This integrates, literally,

        eta^5 eta_light^3 sum_i cmf(lambda_i) rho(eta lambda_i, T_s)
            B(eta eta_light lambda_i, T_L) d_lambda

    (the reference for :func:`doppler_lut_2d`). At eta_light = 1 it equals
    ``doppler_shifted_xyz(reflected_spectrum(T_s, T_L), eta)``.

    Parameters
    ----------
    surface_temperature : float
        T_s in K, > 0.
    light_temperature : float
        T_L in K, > 0.
    eta : float or (m,) float
        Doppler factors object -> camera, finite and > 0.
    eta_light : float or (m,) float
        Doppler factors world -> object of the incoming light, finite and > 0; broadcast
        against ``eta``.

    Returns
    -------
    (3,) or (m, 3) float
        XYZ in project units (scalar inputs give (3,)).
    """
    t_s = float(_positive("surface_temperature", surface_temperature))

    def rho(wavelength_nm: np.ndarray) -> np.ndarray:
        return surface_reflectance(wavelength_nm, t_s)

    return doppler_shifted_reflectance_xyz(rho, light_temperature, eta, eta_light)


def doppler_shifted_reflectance_xyz(
    reflectance: Spectrum,
    light_temperature: float,
    eta: np.ndarray | float,
    eta_light: np.ndarray | float,
) -> np.ndarray:
    """:func:`doppler_shifted_reflection_xyz` of any reflectance spectrum rho(lambda): the
    brute-force reference of :func:`doppler_lut_2d_of`.

    Parameters
    ----------
    reflectance : Spectrum
        Elementwise callable wavelength_nm (m, k) -> reflectance (m, k).
    light_temperature : float or Spectrum
        T_L in K, or the light's spectrum at unit intensity (e.g. D65).
    eta, eta_light
        As :func:`doppler_shifted_reflection_xyz`.

    Returns
    -------
    (3,) or (m, 3) float
        XYZ in project units (scalar inputs give (3,)).
    """
    if callable(light_temperature):
        source = light_temperature
    else:
        source = light_spectrum(float(_positive("light_temperature", light_temperature)))
    eta_arr, eta_l_arr = np.broadcast_arrays(
        _positive("eta", eta), _positive("eta_light", eta_light)
    )
    scalar = eta_arr.ndim == 0
    eta_1d, eta_l_1d = np.atleast_1d(eta_arr), np.atleast_1d(eta_l_arr)
    if eta_1d.ndim != 1:
        raise ValueError("eta and eta_light must be scalars or 1-D arrays")
    wavelength, _ = _load_cmf()
    lam = wavelength[None, :] * eta_1d[:, None]
    with np.errstate(under="ignore"):
        radiance = (
            (eta_1d**5 * eta_l_1d**3)[:, None] * reflectance(lam) * source(lam * eta_l_1d[:, None])
        )
        xyz = radiance @ _xyz_weights()
    return xyz[0] if scalar else xyz


def _lut_grid(samples: int, log_range: tuple[float, float], name: str) -> np.ndarray:
    if int(samples) != samples or samples < 2:
        raise ValueError(f"{name} must be an integer >= 2")
    lo, hi = _check_lut_range(log_range)
    n = int(samples)
    return lo + np.arange(n) * ((hi - lo) / (n - 1))


def doppler_lut_2d(
    surface_temperature: float,
    light_temperature: float,
    samples: tuple[int, int] = DOPPLER_LUT_2D_SAMPLES,
    log_eta_range: tuple[float, float] = DOPPLER_LUT_2D_LOG_ETA_RANGE,
    log_shift_range: tuple[float, float] = DOPPLER_LUT_2D_LOG_SHIFT_RANGE,
    log_eta_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_ETA_FINE,
    log_shift_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_SHIFT_FINE,
) -> np.ndarray:
    """Tabulate ln XYZ(eta, eta_light) of a reflection shaded in the object frame, for the GPU.

    Entry [j, i] is at ln eta_i, column i of :func:`lut_2d_log_eta_grid`, and at the light's
    total shift s_j = ln(eta eta_light), row j of :func:`lut_2d_log_shift_grid` (so ln
    eta_light = s_j - ln eta_i), and holds ln(max(XYZ, 1e-300)) of

        XYZ = eta^5 eta_light^3 sum cmf(lambda') rho(eta lambda', T_s)
              B(eta eta_light lambda', T_L) d_lambda'

    (:func:`doppler_shifted_reflection_xyz`). Read it with :func:`lookup_doppler_lut_2d`. The
    reflectance's structure moves along the columns only, the light's (D65's 5-nm steps) along
    the rows only, so each axis is refined where its own spectrum crosses the visible.

    It is computed from the exact identities rho(eta lambda, T_s) = rho(lambda, eta T_s) and
    eta^5 eta_light^3 B(eta eta_light lambda, T_L) = eta_light^-2 B(lambda, e^s T_L): the sum
    over wavelengths is one matrix product between rho at the temperatures eta_i T_s and B at
    e^(s_j) T_L (0.3-0.5 s for the defaults).

    With the defaults (ln eta in [-8, 10], step 1/50, 1/400 for |ln eta| <= 0.8; s in
    [-5, 10], step 1/50, 1/300 for s in [-1.04, 0.86]: 1461 x 1226, 28.7 MB as float32 RGBA)
    the error of the lookup is stated in ``docs/shading.md`` and ``docs/accuracy.md``, also
    for the extrapolation beyond the ranges.

    Parameters
    ----------
    surface_temperature : float
        T_s in K, > 0.
    light_temperature : float
        T_L in K, > 0.
    samples : (2,) int, optional
        (n_eta, n_shift) of the coarse grids, each >= 2.
    log_eta_range : (2,) float, optional
        (lo, hi) of ln eta, lo < hi.
    log_shift_range : (2,) float, optional
        (lo_s, hi_s) of s = ln(eta eta_light), lo_s < hi_s.
    log_eta_fine, log_shift_fine : (lo_f, hi_f, r) or None, optional
        The band of each axis (on its coarse grid) whose cells are split into r; None: none.

    Returns
    -------
    (n_shift_rows, n_eta_columns, 3) float
        ln X, ln Y, ln Z (finite); rows the s of :func:`lut_2d_log_shift_grid`, columns the
        ln eta of :func:`lut_2d_log_eta_grid`.
    """
    t_s = float(_positive("surface_temperature", surface_temperature))
    log_eta, log_shift = _lut_2d_grids(
        samples, log_eta_range, log_shift_range, log_eta_fine, log_shift_fine
    )
    wavelength, _ = _load_cmf()
    with np.errstate(under="ignore"):
        # (n_eta, k): rho(lambda_k, eta_i T_s) = rho(eta_i lambda_k, T_s).
        rho = surface_reflectance(wavelength[None, :], t_s * np.exp(log_eta)[:, None])
    return _lut_2d_of_rho(rho, light_temperature, log_eta, log_shift)


def doppler_lut_2d_of(
    reflectance: Spectrum,
    light_temperature: float,
    samples: tuple[int, int] = DOPPLER_LUT_2D_SAMPLES,
    log_eta_range: tuple[float, float] = DOPPLER_LUT_2D_LOG_ETA_RANGE,
    log_shift_range: tuple[float, float] = DOPPLER_LUT_2D_LOG_SHIFT_RANGE,
    log_eta_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_ETA_FINE,
    log_shift_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_SHIFT_FINE,
) -> np.ndarray:
    """:func:`doppler_lut_2d` of any reflectance spectrum rho(lambda) (e.g. an RGB albedo's,
    :mod:`terrell.physics.reflectance`): the same table layout, read the same way.

    Parameters
    ----------
    reflectance : Spectrum
        Elementwise callable wavelength_nm (n_eta, k) -> reflectance (n_eta, k), >= 0, defined
        for every positive wavelength.
    light_temperature : float or Spectrum
        T_L in K, or the light's spectrum at unit intensity (defined for every positive
        wavelength, e.g. D65 with its blackbody tails).
    samples, log_eta_range, log_shift_range, log_eta_fine, log_shift_fine
        As :func:`doppler_lut_2d`.

    Returns
    -------
    (n_shift_rows, n_eta_columns, 3) float
        ln X, ln Y, ln Z (finite).
    """
    log_eta, log_shift = _lut_2d_grids(
        samples, log_eta_range, log_shift_range, log_eta_fine, log_shift_fine
    )
    wavelength, _ = _load_cmf()
    with np.errstate(under="ignore"):
        rho = np.asarray(reflectance(wavelength[None, :] * np.exp(log_eta)[:, None]), np.float64)
    return _lut_2d_of_rho(rho, light_temperature, log_eta, log_shift)


def _lut_2d_grids(
    samples: tuple[int, int],
    log_eta_range: tuple[float, float],
    log_shift_range: tuple[float, float],
    log_eta_fine: tuple[float, float, int] | None,
    log_shift_fine: tuple[float, float, int] | None,
) -> tuple[np.ndarray, np.ndarray]:
    if len(samples) != 2:
        raise ValueError("samples must be (n_eta, n_shift)")
    return (
        _banded_grid(samples[0], log_eta_range, log_eta_fine, "log_eta"),
        _banded_grid(samples[1], log_shift_range, log_shift_fine, "log_shift"),
    )


def _fine_band(
    samples: int,
    log_range: tuple[float, float],
    fine: tuple[float, float, int] | None,
    name: str,
) -> tuple[float, float, float, int, int, int]:
    """(lo, hi, coarse step, coarse index of the band's start, coarse cells in it,
    refinement) of the axis ``name`` ("log_eta" or "log_shift") of a 2-D table (None: no
    band; refinement 1 keeps the grid uniform)."""
    coarse = _lut_grid(samples, log_range, "samples[0]" if name == "log_eta" else "samples[1]")
    lo, hi = float(coarse[0]), float(coarse[-1])
    step = (hi - lo) / (coarse.size - 1)
    if fine is None:
        return lo, hi, step, 0, 0, 1
    lo_f, hi_f, refinement = fine
    if int(refinement) != refinement or refinement < 1:
        raise ValueError(f"{name}_fine's refinement must be an integer >= 1")
    start, stop = (lo_f - lo) / step, (hi_f - lo) / step
    if (
        not (0.0 <= start < stop <= coarse.size - 1)
        or max(abs(start - round(start)), abs(stop - round(stop))) > 1e-6
    ):
        raise ValueError(
            f"{name}_fine ({lo_f}, {hi_f}) must lie inside {name}_range on its coarse grid"
        )
    return lo, hi, step, round(start), round(stop) - round(start), int(refinement)


def _banded_grid(
    samples: int,
    log_range: tuple[float, float],
    fine: tuple[float, float, int] | None,
    name: str,
) -> np.ndarray:
    lo, _, step, start, cells, r = _fine_band(samples, log_range, fine, name)
    coarse = lo + np.arange(int(samples)) * step
    if cells == 0:
        return coarse
    inner = coarse[start] + np.arange(1, cells * r) * (step / r)
    return np.concatenate([coarse[: start + 1], inner, coarse[start + cells :]])


def lut_2d_log_eta_grid(
    samples: int = DOPPLER_LUT_2D_SAMPLES[0],
    log_eta_range: tuple[float, float] = DOPPLER_LUT_2D_LOG_ETA_RANGE,
    log_eta_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_ETA_FINE,
) -> np.ndarray:
    """The ln eta samples of a 2-D Doppler table (its columns).

    ``samples`` points spaced uniformly over ``log_eta_range`` (the coarse grid, step h), each
    coarse cell inside the band ``log_eta_fine = (lo_f, hi_f, r)`` (on the coarse grid) split
    into r: step h / r there. The samples are uniform in the warped coordinate
    w(x) = (x - lo) + (r - 1)(clip(x, lo_f, hi_f) - lo_f) (step h in w), which is how
    :func:`lookup_doppler_lut_2d` and the GPU find a cell.

    Returns
    -------
    (samples + (r - 1) m,) float
        Increasing ln eta values; m is the number of coarse cells in the band.
    """
    return _banded_grid(samples, log_eta_range, log_eta_fine, "log_eta")


def lut_2d_log_shift_grid(
    samples: int = DOPPLER_LUT_2D_SAMPLES[1],
    log_shift_range: tuple[float, float] = DOPPLER_LUT_2D_LOG_SHIFT_RANGE,
    log_shift_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_SHIFT_FINE,
) -> np.ndarray:
    """The s = ln(eta eta_light) samples of a 2-D Doppler table (its rows), laid out as
    :func:`lut_2d_log_eta_grid` lays out ln eta.

    Returns
    -------
    (samples + (r - 1) m,) float
        Increasing s values; m is the number of coarse cells in the band.
    """
    return _banded_grid(samples, log_shift_range, log_shift_fine, "log_shift")


def _lut_2d_of_rho(
    rho: np.ndarray, light_temperature: float, log_eta: np.ndarray, log_shift: np.ndarray
) -> np.ndarray:
    """The 2-D table from rho(eta_i lambda_k) ``(n_eta, k)`` (see :func:`doppler_lut_2d`);
    the light a blackbody temperature or a spectrum (unit intensity)."""
    source = light_temperature if callable(light_temperature) else None
    t_l = 1.0 if source else float(_positive("light_temperature", light_temperature))
    wavelength, _ = _load_cmf()
    weights = _xyz_weights()
    factor = np.exp(log_shift)[None, :]
    with np.errstate(under="ignore"):
        if source is None:
            planck = blackbody_spectrum(wavelength[:, None], t_l * factor)
        else:  # e^(5 s) S(lambda e^s): as B(lambda, e^s T) = e^(5 s) B(lambda e^s, T)
            planck = factor**5 * source(wavelength[:, None] * factor)
        # Scale every rho row and B column to a maximum of 1 and drop scaled entries below
        # 1e-140: every product in the sum is then a normal float64 (subnormal products would
        # slow the product several-fold). A dropped term is below ~1e-137 of the scaled sum's
        # largest possible term; it matters only for entries far below the 1e-300 floor.
        rho_s, ln_rho_max = _scale_to_unit_max(rho, axis=1)
        planck_s, ln_planck_max = _scale_to_unit_max(planck, axis=0)
        # (3 n_eta, k) @ (k, n_shift): every channel in one product.
        weighted = (weights.T[:, None, :] * rho_s[None, :, :]).reshape(3 * rho.shape[0], -1)
        xyz = np.moveaxis((weighted @ planck_s).reshape(3, rho.shape[0], -1), 0, -1)
        xyz = np.swapaxes(xyz, 0, 1)  # (n_shift, n_eta, 3)
    # XYZ = eta_light^-2 * scale * (the sum), ln eta_light = s - ln eta; floor at 1e-300
    # before the log, as doppler_lut.
    ln_scale = ln_planck_max[:, None] + ln_rho_max[None, :]
    ln_scale = ln_scale - 2.0 * (log_shift[:, None] - log_eta[None, :])
    out = np.full(xyz.shape, np.log(_LUT_FLOOR))
    positive = xyz > 0.0
    ln_xyz = np.log(np.where(positive, xyz, 1.0)) + ln_scale[..., None]
    np.copyto(out, np.maximum(ln_xyz, out), where=positive)
    return out


def _scale_to_unit_max(values: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Non-negative ``values`` divided by their maximum along ``axis`` (rows or columns that
    are all 0 stay 0), entries below 1e-140 after scaling set to 0; and ln of the maxima."""
    peak = np.max(values, axis=axis, keepdims=True)
    peak = np.where(peak > 0.0, peak, 1.0)
    with np.errstate(under="ignore"):
        scaled = values / peak
    scaled[scaled < 1e-140] = 0.0
    return scaled, np.log(np.squeeze(peak, axis=axis))


def _warped_index(
    v: np.ndarray,
    log_range: tuple[float, float],
    fine: tuple[float, float, int] | None,
    n: int,
    name: str,
) -> tuple[np.ndarray, np.ndarray]:
    """(cell index, fraction) of ``v`` on one banded axis of ``n`` samples: t = w(v)(n - 1) /
    w(hi), w(v) = (v - lo) + (r - 1)(clip(v, lo_f, hi_f) - lo_f), i = clip(floor(t), 0, n - 2),
    f = t - i."""
    lo, hi = log_range
    lo_f, hi_f, r = (lo, lo, 1) if fine is None else fine
    width = (hi - lo) + (r - 1) * (hi_f - lo_f)  # w(hi)
    cells = (hi_f - lo_f) * (n - 1) / width  # coarse cells in the band
    if abs(cells - round(cells)) > 1e-6:
        raise ValueError(f"a table axis of {n} samples was not built with {name}_fine {fine}")
    w = (v - lo) + (r - 1) * (np.clip(v, lo_f, hi_f) - lo_f)
    t = w * ((n - 1) / width)
    i = np.clip(np.floor(t), 0, n - 2).astype(np.intp)
    return i, (t - i)[..., None]


def lookup_doppler_lut_2d(
    lut: np.ndarray,
    ranges: tuple[tuple[float, float], tuple[float, float]],
    log_eta: np.ndarray | float,
    log_eta_light: np.ndarray | float,
    log_eta_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_ETA_FINE,
    log_shift_fine: tuple[float, float, int] | None = DOPPLER_LUT_2D_LOG_SHIFT_FINE,
) -> np.ndarray:
    """CPU emulation of the GPU's read of a :func:`doppler_lut_2d` table.

    With x = ln eta and s = ln eta + ln eta_light, per axis as :func:`lookup_doppler_lut`
    does: t = w(x)(n_eta - 1)/w(hi), with w(x) = (x - lo) + (r - 1)(clip(x, lo_f, hi_f) -
    lo_f) the warped coordinate in which the samples are uniform
    (:func:`lut_2d_log_eta_grid`; w(x) = x - lo without a band), i = clip(floor(t), 0,
    n_eta - 2), f = t - i, and likewise t', j, g for s over the rows
    (:func:`lut_2d_log_shift_grid`). Then ln XYZ = (1 - f)(1 - g) lut[j, i] + f (1 - g)
    lut[j, i + 1] + (1 - f) g lut[j + 1, i] + f g lut[j + 1, i + 1] (bilinear interpolation
    of four texel fetches), XYZ = exp(ln XYZ). Beyond an edge f or g leaves [0, 1]: linear
    extrapolation with the edge cell's slopes. exp() flushes to 0 below e^-708 and is capped
    at the largest float64.

    Parameters
    ----------
    lut : (n_shift_rows, n_eta_columns, 3) float
        Table from :func:`doppler_lut_2d`.
    ranges : ((2,) float, (2,) float)
        (log_eta_range, log_shift_range) the table was built with.
    log_eta : (...) float
        ln eta values.
    log_eta_light : (...) float
        ln eta_light values; broadcast against ``log_eta``.
    log_eta_fine, log_shift_fine : (lo_f, hi_f, r) or None, optional
        The refined bands the table was built with.

    Returns
    -------
    (..., 3) float
        XYZ.
    """
    lut = np.asarray(lut, dtype=np.float64)
    if lut.ndim != 3 or lut.shape[2] != 3 or lut.shape[0] < 2 or lut.shape[1] < 2:
        raise ValueError("lut must have shape (n_shift, n_eta, 3) with both sizes >= 2")
    if len(ranges) != 2:
        raise ValueError("ranges must be (log_eta_range, log_shift_range)")
    log_eta_range, log_shift_range = _check_lut_range(ranges[0]), _check_lut_range(ranges[1])
    n_shift, n_eta = lut.shape[:2]
    x, y = np.broadcast_arrays(
        np.asarray(log_eta, dtype=np.float64), np.asarray(log_eta_light, dtype=np.float64)
    )
    i, f = _warped_index(x, log_eta_range, log_eta_fine, n_eta, "log_eta")
    j, g = _warped_index(x + y, log_shift_range, log_shift_fine, n_shift, "log_shift")
    ln_xyz = (1.0 - g) * ((1.0 - f) * lut[j, i] + f * lut[j, i + 1]) + g * (
        (1.0 - f) * lut[j + 1, i] + f * lut[j + 1, i + 1]
    )
    return _exp_safe(np.minimum(ln_xyz, _LN_HUGE))
