"""Tests of terrell.physics.spectra: CMFs, Planck, units, Doppler law, sRGB, the LUT."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.physics import spectra as sp
from terrell.tolerances import DOPPLER_LUT_LOG_ETA_RANGE, DOPPLER_LUT_SAMPLES

# Doppler factors of PAPER.md section 5 (beta = 0.99 ahead / behind) and a few others.
ETA_AHEAD = 14.107
ETA_BEHIND = 0.0709


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


# --- CMF table ----------------------------------------------------------------------------
def test_cmf_table_shape_and_grid():
    wl, cmf = sp.cie_1931_2deg()
    assert wl.shape == (471,) and cmf.shape == (471, 3)
    np.testing.assert_array_equal(wl, np.arange(360.0, 831.0))
    assert np.all(cmf >= 0.0)
    # Cached and read-only.
    wl2, cmf2 = sp.cie_1931_2deg()
    assert wl2 is wl and cmf2 is cmf
    assert not cmf.flags.writeable


@pytest.mark.parametrize(
    ("nm", "expected"),
    [
        # CIE 1931 2-degree observer, CIE 015 tables.
        (450, (0.33620, 0.03800, 1.77211)),
        (500, (0.00490, 0.32300, 0.27200)),
        (555, (0.5120501, 1.0, 0.005749999)),
        (600, (1.06220, 0.63100, 0.00080)),
        (700, (0.01135916, 0.004102, 0.0)),
    ],
)
def test_cmf_known_values(nm, expected):
    wl, cmf = sp.cie_1931_2deg()
    np.testing.assert_allclose(cmf[wl == nm][0], expected, rtol=1e-6, atol=1e-12)


def test_y_bar_peaks_at_555():
    wl, cmf = sp.cie_1931_2deg()
    assert wl[np.argmax(cmf[:, 1])] == 555.0
    assert cmf[:, 1].max() == 1.0


# --- Planck function ----------------------------------------------------------------------
def test_planck_matches_direct_formula():
    h, c, k = 6.62607015e-34, 299792458.0, 1.380649e-23
    lam_nm = np.array([300.0, 555.0, 1000.0, 1e4, 1e6])
    for temp in (300.0, 2000.0, 6500.0, 5e4):
        lam = lam_nm * 1e-9
        with np.errstate(under="ignore", over="ignore"):
            direct = 2 * h * c**2 / lam**5 / np.expm1(h * c / (lam * k * temp))
        np.testing.assert_allclose(sp.planck_radiance(lam_nm, temp), direct, rtol=1e-12)


def test_planck_wien_peak():
    for temp in (500.0, 6500.0, 30000.0):
        peak_nm = sp.WIEN_DISPLACEMENT / temp * 1e9
        lam = peak_nm * np.linspace(0.99, 1.01, 20001)
        got = lam[np.argmax(sp.planck_radiance(lam, temp))]
        assert got == pytest.approx(peak_nm, rel=2e-6)


def test_planck_extremes_are_safe():
    # Deep Wien tail -> exactly 0; Rayleigh-Jeans limit -> 2 c k T / lambda^4; no FP errors.
    assert sp.planck_radiance(1e-3, 1.0) == 0.0
    assert sp.planck_radiance(360.0, 1.0) == 0.0
    lam_nm, temp = 1e9, 1e9
    rj = 2 * 299792458.0 * 1.380649e-23 * temp / (lam_nm * 1e-9) ** 4
    assert sp.planck_radiance(lam_nm, temp) == pytest.approx(rj, rel=1e-9)
    grid = sp.planck_radiance(np.logspace(-4, 12, 200)[:, None], np.logspace(-3, 12, 150))
    assert grid.shape == (200, 150)
    assert np.all(np.isfinite(grid)) and np.all(grid >= 0.0)
    with pytest.raises(ValueError):
        sp.planck_radiance(500.0, 0.0)
    with pytest.raises(ValueError):
        sp.planck_radiance(-1.0, 6500.0)


@pytest.mark.parametrize("temp", [3.0, 300.0, 6500.0, 1e5])
def test_planck_radiance_integrates_to_stefan_boltzmann(temp):
    # integral of B(lambda, T) over all lambda = sigma T^4 / pi (the Planck normalisation).
    lam = np.logspace(-4, 12, 40001)  # nm, covers every case above by >> 10 decades
    with np.errstate(under="ignore"):  # the far Wien tail flushes to 0 in the products
        total = np.trapezoid(sp.planck_radiance(lam, temp) * lam * 1e-9, np.log(lam))
    assert total == pytest.approx(sp.STEFAN_BOLTZMANN * temp**4 / np.pi, rel=1e-7)


@pytest.mark.parametrize("temp", [1000.0, 6500.0, 1e5])
@pytest.mark.parametrize("eta", [ETA_BEHIND, 0.5, 1.0, 3.0, ETA_AHEAD])
def test_bolometric_eta4_law(temp, eta):
    # The library's Doppler law (spectra.doppler_shifted_xyz, eta^5 L(lambda eta)) turns a
    # blackbody of T into the blackbody of eta T, brightness included (PAPER.md §5), whose
    # integral over all wavelengths is eta^4 sigma T^4 / pi
    # (test_planck_radiance_integrates_to_stefan_boltzmann). Here: the library's received
    # XYZ against the CIE sum of B(lambda, eta T) formed directly (1-nm steps).
    wl, cmf = sp.cie_1931_2deg()
    got = sp.doppler_shifted_xyz(sp.emission_spectrum(temp), eta)
    with np.errstate(under="ignore"):
        want = (sp.planck_radiance(wl, eta * temp) / sp.RADIANCE_UNIT) @ cmf
    assert want[1] > 1e-300
    np.testing.assert_allclose(got, want, rtol=1e-11)


def test_doppler_law_scales_a_flat_spectrum_by_eta5():
    # A spectrum flat in wavelength is received as eta^5 times itself (L'(l') = eta^5 L(l' eta)).
    eta = np.array([ETA_BEHIND, 0.5, 1.0, 2.0, ETA_AHEAD])
    got = sp.doppler_shifted_xyz(lambda lam: np.ones_like(lam), eta)
    np.testing.assert_allclose(got, eta[:, None] ** 5 * got[2], rtol=1e-13)


# --- units --------------------------------------------------------------------------------
def test_radiance_unit_gives_y_one_at_6500k():
    assert isinstance(sp.RADIANCE_UNIT, float) and sp.RADIANCE_UNIT > 0.0
    xyz = sp.blackbody_xyz(6500.0)
    assert xyz.shape == (3,)
    assert xyz[1] == pytest.approx(1.0, rel=1e-13)
    assert sp.luminance(xyz) == pytest.approx(1.0, rel=1e-13)
    wl, cmf = sp.cie_1931_2deg()
    direct = np.sum(cmf[:, 1] * sp.planck_radiance(wl, 6500.0)) / sp.RADIANCE_UNIT
    assert direct == pytest.approx(1.0, rel=1e-13)


def test_6500k_chromaticity_near_d65():
    xy = sp.xyz_to_xy(sp.blackbody_xyz(6500.0))
    # Planckian locus at 6500 K: (0.3135, 0.3237); D65 itself is (0.3127, 0.3290).
    np.testing.assert_allclose(xy, (0.3135, 0.3237), atol=3e-4)
    assert np.hypot(*(xy - np.array(sp.SRGB_WHITE_XY))) < 0.006


def test_planckian_locus_known_chromaticities():
    # Planckian locus, CIE 1931 xy (c2 = 1.4388e-2 m K); 3 decimals.
    for temp, xy_ref in ((2000.0, (0.5267, 0.4133)), (3000.0, (0.4369, 0.4041))):
        np.testing.assert_allclose(sp.xyz_to_xy(sp.blackbody_xyz(temp)), xy_ref, atol=1e-3)


# --- Doppler law --------------------------------------------------------------------------
@pytest.mark.parametrize("temp", [1000.0, 3000.0, 6500.0, 20000.0])
def test_doppler_blackbody_is_blackbody_at_eta_t(temp):
    etas = np.array([ETA_BEHIND, 0.3, 1.0, 2.5, ETA_AHEAD])
    shifted = sp.blackbody_xyz(temp, etas)
    assert shifted.shape == (5, 3)
    for eta, xyz in zip(etas, shifted, strict=True):
        np.testing.assert_allclose(xyz, sp.blackbody_xyz(eta * temp), rtol=1e-9, atol=0.0)
    # Scalar eta gives the same as the array row.
    np.testing.assert_allclose(sp.blackbody_xyz(temp, ETA_AHEAD), shifted[-1], rtol=1e-13)


def test_doppler_brightness_changes():
    # Blue shift brightens, red shift dims (for the 6500 K body, strongly).
    y = sp.blackbody_xyz(6500.0, [ETA_BEHIND, 1.0, ETA_AHEAD])[:, 1]
    assert y[0] < 1e-15 < 1.0 < y[2]


@pytest.mark.parametrize(("t_s", "t_l"), [(6500.0, 6500.0), (3000.0, 6500.0), (20000.0, 2000.0)])
def test_doppler_reflected_shifts_both_temperatures(t_s, t_l):
    # rho depends on lambda T_s only, so the shifted reflection is rho(eta T_s) B(eta T_L).
    for eta in (ETA_BEHIND, 0.5, 2.0, ETA_AHEAD):
        got = sp.doppler_shifted_xyz(sp.reflected_spectrum(t_s, t_l), eta)
        want = sp.doppler_shifted_xyz(sp.reflected_spectrum(eta * t_s, eta * t_l), 1.0)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=0.0)


def test_doppler_general_spectrum_matches_frequency_form():
    # Independent form of the law: L'_nu(nu') = eta^3 L_nu(nu' / eta) (I_nu / nu^3 invariant),
    # converted to per-wavelength radiance with L_lambda = L_nu c / lambda^2 (c in nm/s).
    c_nm = 299792458.0e9

    def l_nu(nu):  # an arbitrary smooth non-Planck spectrum, a bump near 550 nm
        return 1.0 / (1.0 + ((nu - 5.45e14) / 4e13) ** 2) + 0.1

    def l_lambda(wl):
        return l_nu(c_nm / wl) * c_nm / wl**2

    wl, cmf = sp.cie_1931_2deg()
    for eta in (ETA_BEHIND, 0.8, 1.0, 1.25, ETA_AHEAD):
        received = eta**3 * l_nu(c_nm / wl / eta) * c_nm / wl**2
        np.testing.assert_allclose(
            sp.doppler_shifted_xyz(l_lambda, eta), received @ cmf, rtol=1e-12
        )


def test_doppler_rejects_bad_eta():
    with pytest.raises(ValueError):
        sp.blackbody_xyz(6500.0, 0.0)
    with pytest.raises(ValueError):
        sp.blackbody_xyz(6500.0, np.ones((2, 2)))


# --- component spectra --------------------------------------------------------------------
def test_reflectance_between_zero_and_one_everywhere():
    lam = np.logspace(-3, 11, 700)[:, None]
    temps = np.logspace(-1, 7, 90)
    rho = sp.surface_reflectance(lam, temps)
    assert np.all(rho >= 0.0) and np.all(rho <= 1.0)
    # And dense around the peak, where rho -> 1.
    for temp in (1000.0, 6500.0, 20000.0):
        peak = sp.WIEN_DISPLACEMENT / temp * 1e9
        near = sp.surface_reflectance(peak * np.linspace(0.9, 1.1, 10001), temp)
        assert near.max() <= 1.0
        assert sp.surface_reflectance(peak, temp) == pytest.approx(1.0, abs=1e-14)


def test_reflectance_depends_on_lambda_t_only():
    lam = np.linspace(360.0, 830.0, 50)
    np.testing.assert_allclose(
        sp.surface_reflectance(lam, 6500.0), sp.surface_reflectance(lam * 2.0, 3250.0), rtol=1e-12
    )


def test_component_spectra():
    wl = np.linspace(360.0, 830.0, 30)
    np.testing.assert_allclose(sp.light_spectrum(5000.0)(wl), sp.blackbody_spectrum(wl, 5000.0))
    np.testing.assert_allclose(
        sp.light_spectrum(5000.0, intensity=3.0)(wl), 3.0 * sp.blackbody_spectrum(wl, 5000.0)
    )
    np.testing.assert_allclose(sp.emission_spectrum(4000.0)(wl), sp.blackbody_spectrum(wl, 4000))
    np.testing.assert_allclose(
        sp.reflected_spectrum(3000.0, 6500.0)(wl),
        sp.surface_reflectance(wl, 3000.0) * sp.blackbody_spectrum(wl, 6500.0),
    )
    # A reflection never exceeds the incident light.
    assert np.all(sp.reflected_spectrum(3000.0, 6500.0)(wl) <= sp.light_spectrum(6500.0)(wl))


# --- sRGB ---------------------------------------------------------------------------------
def test_srgb_matrices():
    # IEC 61966-2-1 printed matrices (4 decimals).
    rgb_to_xyz = [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    xyz_to_rgb = [[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]]
    np.testing.assert_allclose(sp.LINEAR_SRGB_TO_XYZ, rgb_to_xyz, atol=1e-4)
    np.testing.assert_allclose(sp.XYZ_TO_LINEAR_SRGB, xyz_to_rgb, atol=1e-3)
    np.testing.assert_allclose(sp.XYZ_TO_LINEAR_SRGB @ sp.LINEAR_SRGB_TO_XYZ, np.eye(3), atol=1e-14)
    white = sp.linear_srgb_to_xyz(np.ones(3))
    assert white[1] == pytest.approx(1.0, rel=1e-14)
    np.testing.assert_allclose(sp.xyz_to_xy(white), sp.SRGB_WHITE_XY, atol=1e-12)


def test_srgb_conversions_vectorised():
    rng = np.random.default_rng(1)
    xyz = rng.uniform(0.0, 2.0, size=(4, 5, 3))
    rgb = sp.xyz_to_linear_srgb(xyz)
    assert rgb.shape == (4, 5, 3)
    np.testing.assert_allclose(sp.linear_srgb_to_xyz(rgb), xyz, rtol=1e-12, atol=1e-14)
    assert sp.xyz_to_xy(xyz).shape == (4, 5, 2)
    np.testing.assert_allclose(sp.xyz_to_xy(np.zeros(3)), sp.SRGB_WHITE_XY)


# --- Doppler LUT --------------------------------------------------------------------------
def _lut_error_spectra():
    bodies = [sp.emission_spectrum(t) for t in (1000.0, 2500.0, 6500.0, 20000.0)]
    reflections = [
        sp.reflected_spectrum(t_s, t_l)
        for t_s, t_l in ((6500.0, 6500.0), (1000.0, 6500.0), (20000.0, 3000.0))
    ]
    return bodies + reflections


def test_lut_error_bound():
    """Measured worst relative error for eta in [1e-2, 1e2] (midpoints between samples).

    Measured: 2.0e-3 over components > 1e-200 and 1.6e-4 over components > 1e-12 (project
    units); the bounds below leave 25 % margin. The error grows in the deep Wien tail
    (XYZ ~ exp(-A/eta), curvature of ln XYZ ~ A/eta).
    """
    lo, hi = DOPPLER_LUT_LOG_ETA_RANGE
    step = (hi - lo) / (DOPPLER_LUT_SAMPLES - 1)
    mids = lo + (np.arange(DOPPLER_LUT_SAMPLES - 1) + 0.5) * step
    mids = mids[(mids >= np.log(1e-2)) & (mids <= np.log(1e2))]
    worst_deep, worst_visible = 0.0, 0.0
    for spectrum in _lut_error_spectra():
        lut = sp.doppler_lut(spectrum)
        assert lut.shape == (DOPPLER_LUT_SAMPLES, 3) and np.all(np.isfinite(lut))
        got = sp.lookup_doppler_lut(lut, DOPPLER_LUT_LOG_ETA_RANGE, mids)
        ref = sp.doppler_shifted_xyz(spectrum, np.exp(mids))
        deep, visible = ref > 1e-200, ref > 1e-12
        rel = np.abs(got - ref) / np.where(deep, ref, 1.0)
        worst_deep = max(worst_deep, rel[deep].max())
        worst_visible = max(worst_visible, rel[visible].max())
    assert worst_deep < 2.5e-3
    assert worst_visible < 2.0e-4


def test_lut_exact_at_samples_and_floor():
    spectrum = sp.emission_spectrum(1000.0)
    lut = sp.doppler_lut(spectrum, samples=65, log_eta_range=(-12.0, 4.0))
    log_eta = np.linspace(-12.0, 4.0, 65)
    xyz = sp.doppler_shifted_xyz(spectrum, np.exp(log_eta))
    ok = xyz > 1e-290
    got = sp.lookup_doppler_lut(lut, (-12.0, 4.0), log_eta)
    np.testing.assert_allclose(got[ok], xyz[ok], rtol=1e-12)
    # eta = e^-12 turns 1000 K into 0.006 K: XYZ underflows to 0, the table holds ln(1e-300).
    np.testing.assert_allclose(lut[0], np.log(1e-300))


def test_lut_lookup_interpolation_and_extrapolation():
    # A table that is linear in ln eta is reproduced exactly, inside and beyond the range.
    lo, hi, n = -2.0, 3.0, 11
    grid = np.linspace(lo, hi, n)
    slopes, offsets = np.array([0.5, -1.0, 2.0]), np.array([0.1, 0.2, -0.3])
    lut = offsets + grid[:, None] * slopes
    q = np.array([-5.0, -2.0, -1.23, 0.0, 0.77, 3.0, 4.5])
    np.testing.assert_allclose(
        sp.lookup_doppler_lut(lut, (lo, hi), q), np.exp(offsets + q[:, None] * slopes), rtol=1e-13
    )
    # Piecewise: halfway between samples 2 and 3 is the mean of their ln values.
    rough = np.random.default_rng(0).normal(size=(n, 3))
    mid = lo + 2.5 * (hi - lo) / (n - 1)
    np.testing.assert_allclose(
        sp.lookup_doppler_lut(rough, (lo, hi), mid), np.exp(0.5 * (rough[2] + rough[3])), rtol=1e-13
    )
    # Beyond the top end: continues with the last segment's slope.
    beyond = hi + 1.7
    slope = (rough[-1] - rough[-2]) / ((hi - lo) / (n - 1))
    np.testing.assert_allclose(
        sp.lookup_doppler_lut(rough, (lo, hi), beyond), np.exp(rough[-1] + 1.7 * slope), rtol=1e-13
    )


def test_lut_lookup_is_quiet_for_extreme_values():
    lut = np.array([[-700.0, 0.0, 700.0], [-800.0, 0.0, 800.0]])
    got = sp.lookup_doppler_lut(lut, (0.0, 1.0), np.array([0.0, 1.0, 50.0]))
    assert got[1, 0] == 0.0 and got[0, 1] == 1.0 and np.isfinite(got).all()
