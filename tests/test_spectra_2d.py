"""Tests of the 2-D Doppler table of object-frame reflections (terrell.physics.spectra)."""

from __future__ import annotations

import numpy as np
import pytest

from terrell.physics import spectra as sp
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

RANGES = (DOPPLER_LUT_2D_LOG_ETA_RANGE, DOPPLER_LUT_2D_LOG_SHIFT_RANGE)


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _grid(n, lo_hi):
    lo, hi = lo_hi
    return lo + np.arange(n) * ((hi - lo) / (n - 1))


# --- the brute-force reference ---------------------------------------------------------------
@pytest.mark.parametrize(("t_s", "t_l"), [(1000.0, 6500.0), (5500.0, 6500.0), (20000.0, 3000.0)])
def test_reference_at_unit_light_factor_is_the_1d_reflection(t_s, t_l):
    eta = np.array([0.0709, 0.3, 1.0, 2.5, 14.107])
    got = sp.doppler_shifted_reflection_xyz(t_s, t_l, eta, 1.0)
    want = sp.doppler_shifted_xyz(sp.reflected_spectrum(t_s, t_l), eta)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)


def test_reference_is_a_light_at_shifted_temperature_dimmed_by_eta_light_squared():
    # eta^5 eta_L^3 rho(eta l, T_s) B(eta eta_L l, T_L)
    #     = eta_L^-2 rho(l, eta T_s) B(l, eta eta_L T_L)
    t_s, t_l = 4000.0, 6500.0
    eta = np.array([0.2, 1.0, 3.0, 0.7])
    eta_l = np.array([0.05, 2.0, 0.5, 20.0])
    got = sp.doppler_shifted_reflection_xyz(t_s, t_l, eta, eta_l)
    wl, cmf = sp.cie_1931_2deg()
    for k in range(eta.size):
        with np.errstate(under="ignore"):
            radiance = sp.surface_reflectance(wl, eta[k] * t_s) * sp.blackbody_spectrum(
                wl, eta[k] * eta_l[k] * t_l
            )
        np.testing.assert_allclose(got[k], radiance @ cmf / eta_l[k] ** 2, rtol=1e-12)
    # Brighter light in the object frame (eta_L > 1) gives a brighter reflection.
    y = sp.doppler_shifted_reflection_xyz(t_s, t_l, 1.0, np.array([0.5, 1.0, 2.0]))[:, 1]
    assert y[0] < y[1] < y[2]
    assert sp.doppler_shifted_reflection_xyz(t_s, t_l, 2.0, 3.0).shape == (3,)


# --- building the table ---------------------------------------------------------------------
def test_default_table_size_and_bands():
    n_coarse, n_shift = DOPPLER_LUT_2D_SAMPLES
    grid = sp.lut_2d_log_eta_grid()
    rows = sp.lut_2d_log_shift_grid()
    # At most ~28.7 MB per (surface, light) pair as a float32 RGBA texture.
    assert grid.size * rows.size * 4 * 4 <= 28.7e6
    # The coarse step 1/50 on both axes, each band's step a fraction of it; ln eta = 0 is a
    # column, ln(eta eta_L) = 0 a row.
    step = np.diff(DOPPLER_LUT_2D_LOG_ETA_RANGE)[0] / (n_coarse - 1)
    step_s = np.diff(DOPPLER_LUT_2D_LOG_SHIFT_RANGE)[0] / (n_shift - 1)
    assert step == pytest.approx(0.02, rel=1e-12) and step_s == pytest.approx(0.02, rel=1e-12)
    for g, (lo_r, hi_r), (lo_f, hi_f, r) in [
        (grid, DOPPLER_LUT_2D_LOG_ETA_RANGE, DOPPLER_LUT_2D_LOG_ETA_FINE),
        (rows, DOPPLER_LUT_2D_LOG_SHIFT_RANGE, DOPPLER_LUT_2D_LOG_SHIFT_FINE),
    ]:
        steps = np.diff(g)
        in_band = (g[:-1] >= lo_f - 1e-9) & (g[1:] <= hi_f + 1e-9)
        np.testing.assert_allclose(steps[in_band], step / r, rtol=1e-9)
        np.testing.assert_allclose(steps[~in_band], step, rtol=1e-9)
        assert g[0] == lo_r and g[-1] == hi_r
        assert np.min(np.abs(g)) < 1e-12
    wl, _ = sp.cie_1931_2deg()
    # the ln eta band covers every ln eta at which an RGB basis (380-780 nm) meets the CIE
    # table; the shift band every ln(eta eta_L) at which D65's table (300-780 nm) does
    lo_f, hi_f, _ = DOPPLER_LUT_2D_LOG_ETA_FINE
    assert lo_f <= np.log(380.0 / wl[-1]) and np.log(780.0 / wl[0]) <= hi_f
    lo_f, hi_f, _ = DOPPLER_LUT_2D_LOG_SHIFT_FINE
    assert lo_f <= np.log(300.0 / wl[-1]) and np.log(780.0 / wl[0]) <= hi_f
    # ln eta_L of the light seen by an object at 0.9999c is +-5.3: inside the range the
    # table is held to.
    rapidity = np.arctanh(0.9999)
    lo, hi = DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE
    assert lo < -rapidity and rapidity < hi


@pytest.mark.parametrize(
    ("samples", "fine", "shift_fine"),
    [((17, 9), None, None), ((17, 10), (-1.0, 2.0, 3), None), ((17, 9), (-1.0, 2.0, 3), (0, 1, 2))],
)  # without and with refined bands
def test_table_entries_are_the_reference(samples, fine, shift_fine):
    t_s, t_l = 5000.0, 2000.0
    x_range, s_range = (-4.0, 4.0), (-6.0, 2.0)
    lut = sp.doppler_lut_2d(t_s, t_l, samples, x_range, s_range, fine, shift_fine)
    grid = sp.lut_2d_log_eta_grid(samples[0], x_range, fine)
    rows = sp.lut_2d_log_shift_grid(samples[1], s_range, shift_fine)
    assert grid.size == samples[0] + (0 if fine is None else 12)  # 6 cells split into 3
    assert lut.shape == (rows.size, grid.size, 3)
    x, s = np.meshgrid(grid, rows)
    y = s - x  # ln eta_L
    ref = sp.doppler_shifted_reflection_xyz(t_s, t_l, np.exp(x.ravel()), np.exp(y.ravel()))
    ref = ref.reshape(lut.shape)
    ok = ref > 1e-290
    assert ok.mean() > 0.5
    np.testing.assert_allclose(np.exp(lut[ok]), ref[ok], rtol=1e-12)
    floored = ref < 1e-300
    assert floored.any()
    np.testing.assert_allclose(lut[floored], np.log(1e-300))
    # The lookup at a sample point returns it.
    got = sp.lookup_doppler_lut_2d(lut, (x_range, s_range), x, y, fine, shift_fine)
    np.testing.assert_allclose(got[ok], ref[ok], rtol=1e-12)


@pytest.mark.parametrize(("t_s", "t_l"), [(100.0, 1e6), (1e6, 100.0), (1e6, 1e6), (300.0, 300.0)])
def test_scaled_product_is_exact_for_extreme_temperatures(t_s, t_l):
    # The one-product build rescales rows and columns and drops scaled terms below 1e-140;
    # every entry above 1e-250 must still be the reference to rounding.
    x_range, s_range = (-8.0, 10.0), (-5.0, 10.0)
    samples, fine, shift_fine = (37, 31), (-1.0, 1.0, 2), (-1.0, 1.0, 2)  # step 0.5, 0.25
    lut = sp.doppler_lut_2d(t_s, t_l, samples, x_range, s_range, fine, shift_fine)
    x, s = np.meshgrid(
        sp.lut_2d_log_eta_grid(samples[0], x_range, fine),
        sp.lut_2d_log_shift_grid(samples[1], s_range, shift_fine),
    )
    ref = sp.doppler_shifted_reflection_xyz(t_s, t_l, np.exp(x.ravel()), np.exp((s - x).ravel()))
    ref = ref.reshape(lut.shape)
    ok = ref > 1e-250
    assert ok.mean() > 0.3
    np.testing.assert_allclose(np.exp(lut[ok]), ref[ok], rtol=1e-11)
    assert np.all(lut[~ok] <= np.log(1e-250) + 1e-9)


def test_table_at_unit_light_factor_equals_the_1d_reflected_table():
    t_s, t_l = 6500.0, 3000.0
    lut = sp.doppler_lut_2d(t_s, t_l)
    # eta_L = 1 where the row's s equals the column's ln eta (every coarse column)
    grid, rows = sp.lut_2d_log_eta_grid(), sp.lut_2d_log_shift_grid()
    j = np.searchsorted(rows, grid).clip(0, rows.size - 1)
    on = np.abs(rows[j] - grid) < 1e-12
    assert on.sum() > 500  # ln eta in the rows' range [-5, 10]
    xyz = sp.doppler_shifted_xyz(sp.reflected_spectrum(t_s, t_l), np.exp(grid[on]))
    one_d = np.log(np.maximum(xyz, 1e-300))
    # Same quantity, same samples: ln XYZ agree to rounding (values around -700 .. +5).
    np.testing.assert_allclose(lut[j[on], np.flatnonzero(on)], one_d, rtol=0.0, atol=1e-10)
    # And the lookups at eta_L = 1 agree with the default 1-D table within both tables'
    # interpolation errors.
    log_eta = np.random.default_rng(3).uniform(np.log(1e-2), np.log(1e2), 500)
    got = sp.lookup_doppler_lut_2d(lut, RANGES, log_eta, 0.0)
    want = sp.lookup_doppler_lut(
        sp.doppler_lut(sp.reflected_spectrum(t_s, t_l)), DOPPLER_LUT_LOG_ETA_RANGE, log_eta
    )
    visible = want > 1e-12
    np.testing.assert_allclose(got[visible], want[visible], rtol=2e-3)


def _cell_centre_sample(rng, m):
    """m random cell centres (the worst place for bilinear interpolation) and m random edge
    midpoints (ln eta, ln eta_L) inside eta in [1e-2, 1e2], eta_L in [0.05, 20]."""
    gx, gs = sp.lut_2d_log_eta_grid(), sp.lut_2d_log_shift_grid()
    cx = np.concatenate([0.5 * (gx[:-1] + gx[1:]), gx])
    cs = np.concatenate([0.5 * (gs[:-1] + gs[1:]), gs])
    cx = cx[(cx >= np.log(1e-2)) & (cx <= np.log(1e2))]
    x, s = rng.choice(cx, 4 * m), rng.choice(cs, 4 * m)
    keep = np.flatnonzero((s - x >= np.log(0.05)) & (s - x <= np.log(20.0)))[:m]
    assert keep.size == m
    return x[keep], (s - x)[keep]


def test_table_error_bound():
    """Measured worst relative error, eta in [1e-2, 1e2], eta_L in [0.05, 20].

    docs/shading.md: over 20000 random cell centres and edge midpoints for each of 16
    (T_s, T_L) pairs from {1000, 3000, 6500, 20000} K the worst is 2.3e-2 for components
    > 1e-200, 2.1e-3 > 1e-12, 1.4e-3 > 1e-6 and 1.2e-3 > 1e-3 (project units). This samples
    part of that set; the bounds leave about 25 % margin.
    """
    rng = np.random.default_rng(7)
    worst = np.zeros(4)
    thresholds = (1e-200, 1e-12, 1e-6, 1e-3)
    for t_s, t_l in [(1000.0, 20000.0), (6500.0, 6500.0), (20000.0, 1000.0), (3000.0, 6500.0)]:
        lut = sp.doppler_lut_2d(t_s, t_l)
        assert lut.shape == (sp.lut_2d_log_shift_grid().size, sp.lut_2d_log_eta_grid().size, 3)
        assert np.all(np.isfinite(lut))
        x, y = _cell_centre_sample(rng, 3000)
        got = sp.lookup_doppler_lut_2d(lut, RANGES, x, y)
        ref = sp.doppler_shifted_reflection_xyz(t_s, t_l, np.exp(x), np.exp(y))
        rel = np.abs(got - ref) / np.maximum(ref, 1e-300)
        for k, threshold in enumerate(thresholds):
            counted = ref > threshold
            assert counted.any()
            worst[k] = max(worst[k], rel[counted].max())
    assert worst[0] < 2.9e-2
    assert worst[1] < 2.5e-3
    assert worst[2] < 1.8e-3
    assert worst[3] < 1.4e-3
    # The sampled worst is close to the wider sample's: the bounds are tight, not vacuous.
    assert worst[1] > 1.2e-3 and worst[3] > 6e-4
    # A float32 texture adds only ~6e-8 |ln XYZ|.
    lut32 = lut.astype(np.float32).astype(np.float64)
    got32 = sp.lookup_doppler_lut_2d(lut32, RANGES, x, y)
    visible = ref > 1e-6
    assert np.max(np.abs(got32 - got)[visible] / got[visible]) < 2e-6


# --- the lookup -------------------------------------------------------------------------------
def test_lookup_is_bilinear_with_linear_extrapolation():
    (lo, hi), (lo_l, hi_l) = (-2.0, 3.0), (-1.0, 1.0)  # ln eta; s = ln eta + ln eta_L
    n, m = 11, 5
    x, y = np.meshgrid(_grid(n, (lo, hi)), _grid(m, (lo_l, hi_l)))  # y: the rows' s
    a, b, c, d = (
        np.array(v) for v in ([0.1, 0.2, -0.3], [0.5, -1, 2], [1.5, 0, -2], [0.3, -0.2, 1])
    )
    # A bilinear function of (ln eta, s) is reproduced exactly, also beyond the edges.
    lut = a + b * x[..., None] + c * y[..., None] + d * (x * y)[..., None]
    qx = np.array([-5.0, -2.0, -1.23, 0.0, 0.77, 3.0, 4.5, 0.1])
    qs = np.array([0.3, -1.0, 0.71, 2.5, -3.0, 1.0, 0.0, -1.4])
    want = np.exp(a + b * qx[:, None] + c * qs[:, None] + d * (qx * qs)[:, None])
    got = sp.lookup_doppler_lut_2d(lut, ((lo, hi), (lo_l, hi_l)), qx, qs - qx, None, None)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    # A cell centre of a rough table is the mean of its four corners (what the GPU's four
    # texel fetches and two mixes give).
    rough = np.random.default_rng(0).normal(size=(m, n, 3))
    cx = lo + 3.5 * (hi - lo) / (n - 1)
    cy = lo_l + 1.5 * (hi_l - lo_l) / (m - 1)
    mean = 0.25 * (rough[1, 3] + rough[1, 4] + rough[2, 3] + rough[2, 4])
    got = sp.lookup_doppler_lut_2d(rough, ((lo, hi), (lo_l, hi_l)), cx, cy - cx, None, None)
    np.testing.assert_allclose(got, np.exp(mean), rtol=1e-12)
    # Broadcasting: one eta_L for many eta.
    ranges = ((lo, hi), (lo_l, hi_l))
    assert sp.lookup_doppler_lut_2d(rough, ranges, qx, 0.2, None, None).shape == (8, 3)


def test_lookup_with_a_refined_band_is_linear_in_each_cell():
    # On a grid refined in a band a function piecewise linear in ln eta with kinks only at
    # the samples is reproduced exactly; beyond the ends, linear extrapolation (coarse slope).
    (lo, hi), fine = (-2.0, 3.0), (-1.0, 1.0, 4)
    grid = sp.lut_2d_log_eta_grid(11, (lo, hi), fine)  # step 0.5, 0.125 in [-1, 1]
    assert grid.size == 11 + 3 * 4
    y = _grid(3, (-1.0, 1.0))
    values = np.sin(3.0 * grid)  # any values at the samples
    lut = np.broadcast_to((values[None, :, None] + y[:, None, None]), (3, grid.size, 3))
    ranges = ((lo, hi), (-1.0, 1.0))
    qx = np.array([-2.0, -1.3, -0.93, -0.1, 0.06, 0.99, 1.2, 3.0])
    # rows linear in s = ln eta + ln eta_L: s itself is added
    want = np.interp(qx, grid, values)[:, None] + qx[:, None] + 0.4
    got = sp.lookup_doppler_lut_2d(lut, ranges, qx, 0.4, fine, None)
    np.testing.assert_allclose(np.log(got), np.repeat(want, 3, axis=1), atol=1e-12)
    beyond = sp.lookup_doppler_lut_2d(lut, ranges, np.array([3.5]), 0.0, fine, None)
    slope = (values[-1] - values[-2]) / 0.5
    np.testing.assert_allclose(np.log(beyond[0, 0]), values[-1] + 0.5 * slope + 3.5, atol=1e-12)
    # a table read with the wrong band is refused, not misread
    with pytest.raises(ValueError, match="log_eta_fine"):
        sp.lookup_doppler_lut_2d(lut, ranges, 0.0, 0.0, (-1.0, 0.5, 4), None)


def test_lookup_with_a_refined_shift_band_is_linear_in_each_cell():
    # Rows refined in a band of s = ln(eta eta_L): a function piecewise linear in s with
    # kinks only at the row samples is reproduced exactly at any (ln eta, ln eta_L) giving s.
    (lo, hi), fine = (-2.0, 3.0), (-1.0, 1.0, 4)
    rows = sp.lut_2d_log_shift_grid(11, (lo, hi), fine)  # step 0.5, 0.125 in [-1, 1]
    assert rows.size == 11 + 3 * 4
    values = np.cos(5.0 * rows)
    lut = np.broadcast_to(values[:, None, None], (rows.size, 3, 3))
    qs = np.array([-2.0, -1.3, -0.93, -0.1, 0.06, 0.99, 1.2, 3.0])
    x = np.array([0.5, -0.7, 0.0, 1.0, -1.0, 0.25, 0.9, -0.5])  # ln eta inside (-1, 1)
    got = sp.lookup_doppler_lut_2d(lut, ((-1.0, 1.0), (lo, hi)), x, qs - x, None, fine)
    np.testing.assert_allclose(np.log(got[:, 0]), np.interp(qs, rows, values), atol=1e-12)
    with pytest.raises(ValueError, match="log_shift_fine"):
        sp.lookup_doppler_lut_2d(lut, ((-1.0, 1.0), (lo, hi)), 0.0, 0.0, None, (-1.0, 0.5, 4))


def test_lookup_is_quiet_for_extreme_values():
    bands = (-1, 1, 4), (-1.5, 1.5, 2)
    lut = sp.doppler_lut_2d(1000.0, 20000.0, (33, 23), (-8.0, 8.0), (-5.5, 5.5), *bands)
    far = np.array([-1e3, -50.0, 0.0, 50.0, 1e3])
    ranges = ((-8.0, 8.0), (-5.5, 5.5))
    got = sp.lookup_doppler_lut_2d(lut, ranges, far[:, None], far[None, :], *bands)
    assert got.shape == (5, 5, 3)
    assert not np.any(np.isnan(got)) and np.all(got >= 0.0)


def test_validation():
    with pytest.raises(ValueError, match="surface_temperature"):
        sp.doppler_lut_2d(-1.0, 6500.0)
    with pytest.raises(ValueError, match="samples"):
        sp.doppler_lut_2d(6500.0, 6500.0, samples=(1, 10))
    with pytest.raises(ValueError, match="samples"):
        sp.doppler_lut_2d(6500.0, 6500.0, samples=(10,))
    with pytest.raises(ValueError, match="log_eta_range"):
        sp.doppler_lut_2d(6500.0, 6500.0, (5, 5), (1.0, -1.0), (-1.0, 1.0), None, None)
    with pytest.raises(ValueError, match="log_eta_fine"):  # not on the coarse grid
        sp.doppler_lut_2d(6500.0, 6500.0, (5, 5), (-1.0, 1.0), (-1.0, 1.0), (-0.3, 0.5, 2), None)
    with pytest.raises(ValueError, match="log_eta_fine"):  # outside the range
        sp.lut_2d_log_eta_grid(5, (-1.0, 1.0), (0.0, 1.5, 2))
    with pytest.raises(ValueError, match="refinement"):
        sp.lut_2d_log_eta_grid(5, (-1.0, 1.0), (0.0, 0.5, 0))
    with pytest.raises(ValueError, match="log_shift_fine"):  # outside the range
        sp.lut_2d_log_shift_grid(5, (-1.0, 1.0), (0.0, 1.5, 2))
    with pytest.raises(ValueError, match="lut must"):
        sp.lookup_doppler_lut_2d(np.zeros((4, 3)), RANGES, 0.0, 0.0)
    with pytest.raises(ValueError, match="eta_light"):
        sp.doppler_shifted_reflection_xyz(6500.0, 6500.0, 1.0, 0.0)
    assert DOPPLER_LUT_SAMPLES > 1  # the 1-D defaults used alongside are untouched
