"""Auto exposure: the key value, the example scenes at default settings, animations."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from terrell import image as im
from terrell.cli import main
from terrell.demo import examples_dir
from terrell.scene import load_scene, loads_scene

#: The band the median display luminance (linear, 0..1) of the pixels covered by an object
#: must lie in for every example scene at its default settings (wireframe overlay off):
#: sRGB 48..194 of 255, neither black nor clipped.
MEDIAN_DISPLAY_BAND = (0.03, 0.55)
#: At most this share of an example's object pixels may be shown black (sRGB below 8);
#: physically black parts (the far side of a cube receding at 0.99c, Y ~ 1e-21) count here.
MAX_BLACK_SHARE = 0.35


def _grey(y, shape=(4, 6)):
    return np.full((*shape, 3), float(y))


def test_auto_exposure_of_a_uniform_picture_shows_it_bright():
    # One level Y: the key alone would put it at mid grey 0.18; the white rule lifts its
    # brightest percent to AUTO_WHITE = 2: EV = log2(2 / Y).
    for y in (1e-5, 0.3, 40.0):
        assert im.auto_exposure(_grey(y)) == pytest.approx(np.log2(2.0 / y), abs=1e-12)


def test_auto_exposure_is_the_key_value_for_a_wide_range():
    # Half the pixels at 1e-2, half at 1e2: log-average 1, EV = log2(0.18) (the white rule
    # asks for log2(2 / 1e2), darker, and loses).
    rgb = _grey(1e-2, (10, 10))
    rgb[:5] = 1e2
    assert im.log_average_luminance(rgb) == pytest.approx(1.0, rel=1e-12)
    assert im.auto_exposure(rgb) == pytest.approx(np.log2(0.18), abs=1e-12)


def test_auto_exposure_leaves_the_background_out():
    rgb = _grey(0.5, (10, 10))
    rgb[:, :3] = 50.0
    alone = im.log_average_luminance(rgb[:, :6])
    rgb[:, 6:] = (0.01, 0.02, 0.03)  # background, 40 % of the picture
    assert im.log_average_luminance(rgb, background=(0.01, 0.02, 0.03)) == pytest.approx(alone)
    assert im.log_average_luminance(rgb) < 0.5 * alone
    assert im.auto_exposure(rgb, (0.01, 0.02, 0.03)) == pytest.approx(im.auto_exposure(rgb[:, :6]))
    # All background: counted after all rather than failing; black: 0 EV.
    assert np.isfinite(im.auto_exposure(_grey(0.2), background=(0.2, 0.2, 0.2)))
    assert im.auto_exposure(np.zeros((3, 3, 3))) == 0.0


def test_physically_black_pixels_count_at_the_floor():
    # Pixels 1e-21 of the bright ones (the receding side at 0.99c) count as 2^-17 of the 99th
    # percentile, not as 1e-21.
    rgb = _grey(1.0, (10, 10))
    rgb[:5] = 1e-21
    want = np.log2(0.18) - 0.5 * np.log2(im.AUTO_FLOOR)
    assert im.auto_exposure(rgb) == pytest.approx(max(want, 1.0), abs=1e-9)


def test_resolve_exposure_and_tone_map_auto():
    rgb = _grey(0.02) * np.array([1.0, 0.5, 0.25])
    ev = im.auto_exposure(rgb)
    assert im.resolve_exposure("auto", rgb) == ev and im.resolve_exposure(None, rgb) == ev
    assert im.resolve_exposure(-1.5, rgb) == -1.5
    np.testing.assert_array_equal(im.tone_map(rgb, "auto"), im.tone_map(rgb, ev))
    with pytest.raises(ValueError, match="'auto'"):
        im.resolve_exposure("bright", rgb)


def test_png_default_is_auto_and_npy_stays_linear(tmp_path):
    rng = np.random.default_rng(4)
    rgb = rng.uniform(0.0, 1.0, (6, 8, 3)) * 1e-4
    im.write_image(tmp_path / "a.png", rgb)
    im.write_image(tmp_path / "a.npy", rgb)
    pixels = np.asarray(Image.open(tmp_path / "a.png"))
    want = im.to_uint8(im.srgb_encode(im.tone_map(rgb, im.auto_exposure(rgb))))
    np.testing.assert_array_equal(pixels, want)
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), rgb.astype(np.float32))


def test_exposure_setting_in_the_scene_file():
    base = "[camera]\n[[objects]]\nshape = 'cube'\nposition = [0, 0, -4]\n"
    assert loads_scene(base).image.exposure == "auto"
    assert loads_scene("[image]\nexposure = 'auto'\n" + base).image.exposure == "auto"
    assert loads_scene("[image]\nexposure = 2\n" + base).image.exposure == 2.0
    with pytest.raises(Exception, match=r"image\.exposure: must be a number of EV stops or"):
        loads_scene("[image]\nexposure = 'bright'\n" + base)


def test_cli_exposure_auto_and_a_bad_value(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[image]\nwidth = 24\nheight = 16\nsamples = 1\nexposure = 3\n[camera]\n"
        "[[lights]]\ndirection = [0, 0, -1]\n"
        "[[objects]]\nshape = 'sphere'\nposition = [0, 0, -4]\n"
    )
    assert main(["render", str(scene), "-o", str(tmp_path / "a.png"), "--exposure", "auto"]) == 0
    assert main(["render", str(scene), "-o", str(tmp_path / "b.png")]) == 0
    assert main(["render", str(scene), "-o", str(tmp_path / "c.npy")]) == 0
    rgb = np.load(tmp_path / "c.npy")
    auto = np.asarray(Image.open(tmp_path / "a.png"))
    fixed = np.asarray(Image.open(tmp_path / "b.png"))
    want = im.to_uint8(im.srgb_encode(im.tone_map(rgb, im.auto_exposure(rgb, (0, 0, 0)))))
    np.testing.assert_array_equal(auto, want)
    np.testing.assert_array_equal(fixed, im.to_uint8(im.srgb_encode(im.tone_map(rgb, 3.0))))
    with pytest.raises(SystemExit):
        main(["render", str(scene), "-o", str(tmp_path / "d.png"), "--exposure", "bright"])
    assert "expected EV stops or 'auto'" in capsys.readouterr().err


@pytest.mark.parametrize("path", sorted(examples_dir().glob("*.toml")), ids=lambda p: p.stem)
def test_example_pngs_are_neither_black_nor_clipped(gl, path):
    scene = load_scene(path)
    result = gl.render(scene, size=(80, 60), samples=1, ids=True, wireframe=False)
    ev = im.resolve_exposure(scene.image.exposure, result.image, scene.image.background)
    display_y = im.tone_map(result.image, ev) @ im.LUMINANCE_WEIGHTS
    covered = result.object_ids >= 0  # the identification pass: independent of the key's mask
    assert covered.mean() > 0.01
    # Pixels more than AUTO_FLOOR (17 stops) below the brightest percent cannot be shown
    # beside it on a display; they are physically black (fig07's cube receding at 0.99c,
    # Y ~ 1e-21 against Y ~ 1e3 ahead) and are left out.
    scene_y = result.image @ im.LUMINANCE_WEIGHTS
    visible = scene_y >= im.AUTO_FLOOR * np.percentile(scene_y[covered], 99.0)
    covered &= visible
    median = float(np.median(display_y[covered]))
    lo, hi = MEDIAN_DISPLAY_BAND
    assert lo <= median <= hi, f"{path.stem}: median display luminance {median:.3f} (EV {ev:.2f})"
    black = float(np.mean(im.to_uint8(im.srgb_encode(display_y[covered])) < 8))
    assert black <= MAX_BLACK_SHARE, f"{path.stem}: {black:.0%} of the object pixels are black"


def test_animation_exposure_changes_by_a_bounded_step(gl):
    # A sequence of frames of the sphere passed at 0.9c: the per-frame targets jump by
    # several stops, the smoothed exposure by at most max_step a frame.
    scene = load_scene(examples_dir() / "fig13_sphere_passing.toml")
    auto = im.AutoExposure(time_constant=4.0, max_step=0.25)
    evs, targets = [], []
    for t in np.linspace(scene.camera.time - 30.0, scene.camera.time + 30.0, 9):
        image = gl.render(scene, time=float(t), size=(48, 36), samples=1).image
        targets.append(im.auto_exposure(image, scene.image.background))
        evs.append(auto.update(image, scene.image.background))
    gl.forget_history()
    assert evs[0] == targets[0]
    steps = np.abs(np.diff(evs))
    assert np.all(steps <= 0.25 + 1e-12)
    assert np.ptp(targets) > 0.5  # the test has something to smooth


def test_auto_exposure_smoothing_law():
    # Exponential smoothing in EV: a constant target is approached as 1 - exp(-k / tau);
    # a jump of 10 stops is taken at max_step per frame.
    auto = im.AutoExposure(time_constant=3.0, max_step=100.0)
    dark, bright = _grey(1e-3), _grey(1.0)
    start = auto.update(dark)
    target = im.auto_exposure(bright)
    got = [auto.update(bright) for _ in range(5)]
    want = [target + (start - target) * np.exp(-k / 3.0) for k in range(1, 6)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    slow = im.AutoExposure(time_constant=1.0, max_step=0.5)
    slow.update(dark)
    steps = np.diff([slow.ev] + [slow.update(bright) for _ in range(30)])
    assert np.all(np.abs(steps) <= 0.5 + 1e-12) and slow.ev == pytest.approx(target, abs=1e-4)
    fixed = im.AutoExposure(fixed=1.25)
    assert fixed.update(dark) == 1.25 == fixed.update(bright)
    with pytest.raises(ValueError):
        im.AutoExposure(time_constant=0.0)
