"""Tests of terrell.image: tone mapping, sRGB encoding and image files."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from terrell import image as im
from terrell.physics import spectra as sp


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _lum(rgb):
    return rgb @ im.LUMINANCE_WEIGHTS


def _wide_random_image(seed=0, shape=(16, 24)):
    rng = np.random.default_rng(seed)
    magnitude = 10.0 ** rng.uniform(-6, 6, size=(*shape, 1))
    colour = rng.uniform(-0.3, 1.0, size=(*shape, 3))
    return magnitude * colour


# --- tone map -----------------------------------------------------------------------------
def test_luminance_weights_are_srgb_y_row():
    np.testing.assert_allclose(im.LUMINANCE_WEIGHTS, [0.2126, 0.7152, 0.0722], atol=1e-4)
    assert im.LUMINANCE_WEIGHTS.sum() == pytest.approx(1.0, abs=1e-12)


def test_tone_map_range_and_finite():
    rgb = _wide_random_image()
    out = im.tone_map(rgb)
    assert out.shape == rgb.shape
    assert np.all(np.isfinite(out))
    assert out.min() >= 0.0 and out.max() <= 1.0
    assert np.all(im.tone_map(np.zeros((2, 3, 3))) == 0.0)


def _log_logistic(y):
    """The default curve written out: Y^0.6 / (Y^0.6 + 0.18^0.6 * 0.82 / 0.18)."""
    return y**0.6 / (y**0.6 + 0.18**0.6 * 0.82 / 0.18)


def test_tone_map_grey_is_reinhard_on_request():
    # Grey of luminance Y maps to Y / (1 + Y) on every channel.
    for y in (1e-4, 0.18, 1.0, 9.0, 1e4):
        out = im.tone_map(np.full((1, 1, 3), y), curve="reinhard")
        np.testing.assert_allclose(out, y / (1.0 + y), rtol=1e-12)


def test_tone_map_grey_is_log_logistic():
    # The default curve on grey, mid grey kept: 0.18 -> 0.18.
    for y in (1e-4, 0.18, 1.0, 9.0, 1e4):
        out = im.tone_map(np.full((1, 1, 3), y))
        np.testing.assert_allclose(out, _log_logistic(y), rtol=1e-12)
    assert im.tone_map(np.full((1, 1, 3), 0.18))[0, 0, 0] == pytest.approx(0.18, rel=1e-12)


def test_tone_curve_spans_six_decades():
    # Three decades below and above mid grey both stay visibly apart from black and white
    # (8-bit sRGB), the property chosen for the 0.9c pictures (docs/colour.md).
    levels = im.to_uint8(im.srgb_encode(im.tone_curve(0.18 * 10.0 ** np.arange(-3.0, 3.5, 1.0))))
    assert levels[0] >= 8 and levels[-1] <= 250
    assert np.all(np.diff(levels.astype(int)) >= 15)
    with pytest.raises(ValueError, match="unknown tone curve"):
        im.tone_curve(np.ones(2), "aces")


@pytest.mark.parametrize(
    "rgb, exposure, want",
    [
        # Y = w.(0.5, 0.2, 0.1) = 0.2565725; c * 1 / (1 + Y): step 3 only.
        ((0.5, 0.2, 0.1), 0.0, (0.3979078102, 0.1591631241, 0.0795815620)),
        # Exposure 1: c = (1, 0.4, 0.2), Y = 0.5131450, c / (1 + Y).
        ((0.5, 0.2, 0.1), 1.0, (0.6608752230, 0.2643500892, 0.1321750446)),
        # Y = 0.5075727; c / (1 + Y) has blue 2.653 > 1: step 4 divides by it, (0.005, 0.075, 1).
        ((0.02, 0.3, 4.0), 0.0, (0.005, 0.075, 1.0)),
        # Blue < 0: step 2 with s = Y / (Y - c_b) = 0.933846 makes it 0 (Y = 0.7058243 kept);
        # red exceeds 1 after step 3, so step 4 leaves (1, g / r, 0) = (1, 3/61, 0).
        ((3.0, 0.1, -0.05), 0.0, (1.0, 3.0 / 61.0, 0.0)),
    ],
)
def test_tone_map_known_values(rgb, exposure, want):
    # The documented formula (terrell.image.tone_map, steps 1-4, the Reinhard curve) on
    # values worked out by hand from the luminance weights (0.21263901, 0.71516868,
    # 0.07219232): every channel pinned.
    out = im.tone_map(np.array(rgb, dtype=float)[None, None, :], exposure, curve="reinhard")
    out = out[0, 0]
    np.testing.assert_allclose(out, want, rtol=1e-9, atol=1e-12)


def test_png_pixels_of_known_colours(tmp_path):
    # End to end with the default curve at exposure 0: Y = w.c, Y_d = _log_logistic(Y),
    # c * Y_d / Y (in gamut, below 1), sRGB encoding 1.055 L^(1/2.4) - 0.055, 8 bits. By hand:
    # (0.5, 0.2, 0.1): Y = 0.2565725, Y_d = 0.2135472 -> (0.41615, 0.16646, 0.08323)
    # -> (173, 113, 81); (0.02, 0.3, 0.05): Y = 0.2224130, Y_d = 0.1995036 -> (36, 142, 60).
    rgb = np.array([[[0.5, 0.2, 0.1], [0.02, 0.3, 0.05], [0.0, 0.0, 0.0]]])
    path = tmp_path / "known.png"
    im.write_image(path, rgb, exposure_ev=0.0)
    with Image.open(path) as img:
        pixels = np.asarray(img)
    np.testing.assert_array_equal(pixels[0], [[173, 113, 81], [36, 142, 60], [0, 0, 0]])


@pytest.mark.parametrize("curve", im.TONE_CURVES)
def test_tone_map_preserves_hue_in_gamut(curve):
    rng = np.random.default_rng(3)
    rgb = rng.uniform(0.0, 1.0, size=(8, 8, 3)) * 10.0 ** rng.uniform(-4, 4, size=(8, 8, 1))
    out = im.tone_map(rgb, curve=curve)
    # Output is a positive multiple of the input: channel ratios are unchanged.
    k = out.max(axis=-1, keepdims=True) / rgb.max(axis=-1, keepdims=True)
    np.testing.assert_allclose(out, k * rgb, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("curve", im.TONE_CURVES)
@pytest.mark.parametrize(
    "colour",
    [(1.0, 1.0, 1.0), (0.3, 0.45, 1.0), (1.0, 0.35, 0.04), (1.0, -0.1, -0.01), (0.1, 1.0, 0.0)],
)
def test_tone_map_monotone_in_luminance(colour, curve):
    scales = np.logspace(-6, 6, 400)
    rgb = scales[:, None, None] * np.array(colour)[None, None, :]
    out_y = _lum(im.tone_map(rgb, curve=curve))[:, 0]
    assert np.all(np.diff(out_y) >= -1e-15)
    # Strictly increasing while no channel has reached 1.
    below = im.tone_map(rgb, curve=curve)[:, 0].max(axis=-1) < 0.999
    assert np.all(np.diff(out_y[below]) > 0.0)


def test_bright_blue_stays_blue():
    # An approaching object 1e4 times brighter than white, with a blue-shifted (~40000 K)
    # colour, keeps its channel ratios: it is blue, not white.
    blue = sp.xyz_to_linear_srgb(sp.blackbody_xyz(6500.0, 6.0))
    blue = blue / sp.luminance(sp.blackbody_xyz(6500.0, 6.0)) * 1e4
    out = im.tone_map(blue[None, None, :])[0, 0]
    np.testing.assert_allclose(out / out.max(), blue / blue.max(), rtol=1e-12)
    assert out[2] == pytest.approx(1.0)
    assert out[0] < 0.5 * out[2]


def test_dark_red_stays_dark_red():
    # A receding object at eta = 0.5 (6500 K -> 3250 K), luminance 1 % of white: linear-ish,
    # red, and visibly non-black after encoding.
    red = sp.xyz_to_linear_srgb(sp.blackbody_xyz(6500.0, 0.5))
    red = red / (red @ im.LUMINANCE_WEIGHTS) * 0.01
    out = im.tone_map(red[None, None, :])[0, 0]
    np.testing.assert_allclose(out, red * _log_logistic(0.01) / 0.01, rtol=1e-12)
    pixel = im.to_uint8(im.srgb_encode(out))
    assert pixel[0] >= 30 and pixel[0] > pixel[1] > pixel[2]


def test_tone_map_desaturates_negative_channels():
    rgb = np.array([[[0.5, -0.05, 0.02], [0.0, 0.3, -0.2]]])
    out = im.tone_map(rgb)
    y_in = _lum(rgb)
    # Luminance kept (then compressed), the most negative channel lands exactly on 0.
    np.testing.assert_allclose(_lum(out), _log_logistic(y_in), rtol=1e-12)
    np.testing.assert_allclose(out.min(axis=-1), 0.0, atol=1e-15)
    # Desaturation moves towards grey: the chromaticity lies between input and grey.
    assert out[0, 0, 0] / _lum(out)[0, 0] < rgb[0, 0, 0] / y_in[0, 0]
    # A pixel with non-positive luminance is black.
    assert np.all(im.tone_map(np.array([[[-1.0, 0.1, 0.1]]])) == 0.0)


def test_tone_map_exposure():
    rgb = _wide_random_image(seed=5, shape=(4, 4))
    np.testing.assert_allclose(im.tone_map(rgb, exposure_ev=2.0), im.tone_map(4.0 * rgb))
    np.testing.assert_allclose(im.tone_map(rgb, exposure_ev=-1.5), im.tone_map(rgb * 2**-1.5))


def test_tone_map_rejects_bad_shape():
    with pytest.raises(ValueError):
        im.tone_map(np.zeros((4, 3)))


# --- sRGB encoding ------------------------------------------------------------------------
def test_srgb_encode_known_values():
    lin = np.array([0.0, 0.0031308, 0.18, 0.5, 1.0])
    enc = im.srgb_encode(lin)
    np.testing.assert_allclose(enc, [0.0, 0.040449936, 0.461356, 0.735357, 1.0], atol=2e-6)
    # Inverse per IEC 61966-2-1 decoding.
    v = np.linspace(0.0, 1.0, 1001)
    decoded = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(im.srgb_encode(decoded), v, atol=1e-7)
    assert np.all(np.diff(im.srgb_encode(v)) > 0)


def test_to_uint8():
    got = im.to_uint8(np.array([-0.5, 0.0, 0.5, 1.0, 2.0, 1.0 / 255.0]))
    assert got.dtype == np.uint8
    np.testing.assert_array_equal(got, [0, 0, 128, 255, 255, 1])


# --- files --------------------------------------------------------------------------------
def test_write_npy_round_trip(tmp_path):
    rgb = _wide_random_image(seed=7, shape=(5, 7))
    path = tmp_path / "frame.npy"
    im.write_image(path, rgb, exposure_ev=3.0)
    back = np.load(path)
    assert back.dtype == np.float32 and back.shape == (5, 7, 3)
    np.testing.assert_array_equal(back, rgb.astype(np.float32))


@pytest.mark.parametrize("name", ["frame.png", "FRAME.PNG"])
def test_write_png(tmp_path, name):
    rgb = _wide_random_image(seed=8, shape=(6, 9))
    path = tmp_path / name
    im.write_image(str(path), rgb, exposure_ev=-1.0)
    with Image.open(path) as img:
        assert img.mode == "RGB" and img.size == (9, 6)
        pixels = np.asarray(img)
    assert pixels.dtype == np.uint8 and pixels.shape == (6, 9, 3)
    np.testing.assert_array_equal(pixels, im.to_uint8(im.srgb_encode(im.tone_map(rgb, -1.0))))


def test_write_jpg(tmp_path):
    rgb = np.full((8, 8, 3), 1.0)
    path = tmp_path / "frame.jpg"
    im.write_image(path, rgb, exposure_ev=0.0)
    with Image.open(path) as img:
        assert img.format == "JPEG" and img.size == (8, 8)
        pixels = np.asarray(img).astype(int)
    # Grey Y = 1 -> 1 / (1 + 0.18^0.6 * 0.82 / 0.18) = 0.3804 linear -> 166 in sRGB (JPEG may
    # be off by a few levels).
    assert np.all(np.abs(pixels - 166) <= 3)


def test_write_bad_extension(tmp_path):
    path = tmp_path / "frame.xyz"
    with pytest.raises(ValueError) as err:
        im.write_image(path, np.zeros((2, 2, 3)))
    assert str(err.value) == f"{path}: unsupported image format '.xyz' (use .png, .jpg or .npy)"
    assert not path.exists()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_write_rejects_non_finite(tmp_path, bad):
    rgb = np.zeros((2, 2, 3))
    rgb[1, 0, 2] = bad
    for name in ("a.png", "a.npy"):
        with pytest.raises(ValueError, match="non-finite"):
            im.write_image(tmp_path / name, rgb)
        assert not (tmp_path / name).exists()


def test_write_rejects_bad_shape(tmp_path):
    with pytest.raises(ValueError):
        im.write_image(tmp_path / "a.png", np.zeros((2, 2)))


# The fast display path (display_uint8, encode_uint8) against the formulas done plainly.


def _reference_tone_map(rgb, ev):
    """tone_map's docstring steps 1-4, in float64 on whole arrays, one step after the other."""
    rgb = np.asarray(rgb, dtype=np.float64)
    with np.errstate(over="ignore", under="ignore"):
        c = rgb * float(np.exp2(np.clip(ev, -1100.0, 1000.0)))
    over = ~np.all(np.isfinite(c), axis=-1)
    c[over] = rgb[over] / np.abs(rgb[over]).max(axis=-1, keepdims=True) * 1e300
    y = c @ im.LUMINANCE_WEIGHTS
    lit = y > 0.0
    y = np.where(lit, y, 1.0)[..., None]
    neg = c < 0.0
    s = np.min(np.where(neg, y / np.where(neg, y - c, 1.0), 1.0), axis=-1, keepdims=True)
    c = y + s * (c - y)
    p = im.CONTRAST
    with np.errstate(under="ignore"):
        lp = np.exp(p * np.log(y))
    c = c * (lp / (lp + im.MID_GREY**p * (1.0 - im.MID_GREY) / im.MID_GREY) / y)
    c = c / np.maximum(np.max(c, axis=-1, keepdims=True), 1.0)
    return np.clip(np.where(lit[..., None], c, 0.0), 0.0, 1.0)


def _reference_uint8(display_linear):
    lin = np.clip(display_linear, 0.0, 1.0)
    with np.errstate(under="ignore"):
        v = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1.0 / 2.4) - 0.055)
        return np.rint(255.0 * v).astype(np.uint8)


def _edge_case_images():
    rng = np.random.default_rng(7)
    background = np.array([0.02, 0.03, 0.05], dtype=np.float32)
    wide = _wide_random_image(seed=3, shape=(24, 32)).astype(np.float32)
    wide[:4] = background  # the background colour, exactly
    wide[4, :8] = 0.0
    wide[5, :8] = -1.0  # negative luminance: black
    wide[6, :8] = [3e38, 1e38, -2e38]  # overflows once exposed
    wide[7, :8] = [1e-45, 0.0, 1e-45]  # subnormal float32
    return [
        (np.zeros((8, 8, 3)), None),
        (-rng.uniform(0, 1, (8, 8, 3)), None),
        (10.0 ** rng.uniform(20, 38, (8, 8, 3)), None),
        (wide, background),
        (_wide_random_image(seed=4, shape=(20, 20)), None),
        (rng.uniform(0, 1, (20, 20, 3)), None),
    ]


@pytest.mark.parametrize("case", range(6))
@pytest.mark.parametrize("ev", [-30.0, -3.0, 0.0, 2.5, 40.0, 1000.0, im.AUTO])
def test_display_uint8_is_the_reference_formula_bit_for_bit(case, ev):
    rgb, background = _edge_case_images()[case]
    expected_ev = im.resolve_exposure(ev, rgb, background)
    reference = _reference_tone_map(rgb, expected_ev)
    np.testing.assert_array_equal(im.tone_map(rgb, ev, background), reference)
    pixels = im.display_uint8(rgb, ev, background)
    assert pixels.dtype == np.uint8 and pixels.shape == rgb.shape
    np.testing.assert_array_equal(pixels, _reference_uint8(reference))


def test_encode_uint8_is_the_srgb_formula_at_every_step_and_between():
    steps = im._encode_thresholds()
    assert steps.shape == (255,) and np.all(np.diff(steps) > 0.0)
    below = np.nextafter(steps, 0.0)
    assert np.array_equal(_reference_uint8(steps), np.arange(1, 256))
    assert np.array_equal(_reference_uint8(below), np.arange(0, 255))
    rng = np.random.default_rng(11)
    values = np.concatenate(
        [
            steps,
            below,
            np.nextafter(steps, 2.0),
            np.linspace(0.0, 1.0, 2**20 + 1),  # every bucket edge and more
            10.0 ** rng.uniform(-12, 0, 10**5),
            rng.uniform(0, 1, 10**5),
            [0.0, -0.0, 5e-324, 0.0031308, 1.0, np.nextafter(1.0, 0.0), -1.0, 1.5, 1e300],
        ]
    )
    reference = _reference_uint8(values)
    assert np.all(np.diff(_reference_uint8(np.sort(values[values >= 0]))) >= 0)  # monotone
    np.testing.assert_array_equal(im.encode_uint8(values), reference)
    assert im.encode_uint8(np.array([np.nan]))[0] == 0
