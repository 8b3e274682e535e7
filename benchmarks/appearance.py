"""Accuracy of the RGB reflectance tables and the cost of RGB materials (docs/appearance.md).

    .venv/bin/python benchmarks/appearance.py            # accuracy (CPU) and frame times
    .venv/bin/python benchmarks/appearance.py --no-gpu   # accuracy only

Accuracy: the Doppler tables of RGB albedos (1-D: objects at rest; 2-D: moving objects)
against the float64 spectral integral of the same spectra, as CIELAB dE*ab relative to the
white albedo shifted the same way, at random ln eta (and ln eta_L) in [-1.5, 1.5]; and the D65
round trip. Frame times: examples/colourful_flyby.toml at 640x360 as it is (RGB colours, two
textures), with every material a blackbody colour instead, and with every colour uniform.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from terrell.physics import reflectance as rf
from terrell.physics import spectra

ALBEDOS = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.9, 0.6, 0.1), (0.2, 0.5, 0.8)]


def _delta_e(got, want, white):
    return rf.delta_e_cie76(rf.xyz_to_lab(got, white), rf.xyz_to_lab(want, white))


def accuracy(n: int = 4000) -> None:
    rng = np.random.default_rng(7)
    worst = 0.0
    for rgb in rng.uniform(0, 1, (200, 3)):
        xyz = spectra.doppler_shifted_xyz(
            lambda lam, c=rgb: rf.rgb_reflectance(lam, c) * rf.cie_d65_spectrum(lam), 1.0
        )
        worst = max(worst, float(np.abs(spectra.xyz_to_linear_srgb(xyz) - rgb).max()))
    print(f"D65 round trip, 200 random albedos: worst |rgb error| {worst:.1e}")
    x, y = rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n)
    ranges = (spectra.DOPPLER_LUT_2D_LOG_ETA_RANGE, spectra.DOPPLER_LUT_2D_LOG_SHIFT_RANGE)
    white_rho = rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0)))
    white_1d = spectra.doppler_shifted_xyz(rf.rgb_reflected_spectrum((1, 1, 1), 6500.0), np.exp(x))
    white_2d = spectra.doppler_shifted_reflectance_xyz(white_rho, 6500.0, np.exp(x), np.exp(y))
    print("albedo           1-D dE median / worst    2-D dE median / p99 / worst")
    for rgb in ALBEDOS:
        spectrum = rf.rgb_reflected_spectrum(rgb, 6500.0)
        lut = spectra.doppler_lut(spectrum)
        got = spectra.lookup_doppler_lut(lut, spectra.DOPPLER_LUT_LOG_ETA_RANGE, x)
        d1 = _delta_e(got, spectra.doppler_shifted_xyz(spectrum, np.exp(x)), white_1d)
        key = ("rgb", rgb)
        lut2 = rf.doppler_lut_2d_of_surface(key, 6500.0)
        got2 = spectra.lookup_doppler_lut_2d(lut2, ranges, x, y)
        rho = rf.surface_reflectance_of(key)
        want2 = spectra.doppler_shifted_reflectance_xyz(rho, 6500.0, np.exp(x), np.exp(y))
        d2 = _delta_e(got2, want2, white_2d)
        print(
            f"{str(rgb):16s} {np.median(d1):8.3f} / {d1.max():.3f}      "
            f"{np.median(d2):8.3f} / {np.percentile(d2, 99):.2f} / {d2.max():.2f}"
        )


def frame_times(frames: int = 5) -> None:
    from terrell.demo import examples_dir
    from terrell.rasterizer import Renderer
    from terrell.scene import Material, load_scene

    scene = load_scene(examples_dir() / "colourful_flyby.toml")

    def with_materials(make):
        objects = [dataclasses.replace(o, material=make(o.material)) for o in scene.objects]
        return scene.replace(objects=objects)

    variants = {
        "RGB + textures (as is)": scene,
        "uniform RGB colours": with_materials(
            lambda m: dataclasses.replace(m, texture=None, color=m.color or (0.7, 0.7, 0.7))
        ),
        "blackbody colours": with_materials(
            lambda m: Material(6500.0, m.ambient, m.diffuse, m.specular, m.shininess)
        ),
    }
    renderer = Renderer()
    for name, s in variants.items():
        renderer.render(s, size=(640, 360))  # tables, programs
        times = []
        for _ in range(frames):
            t0 = time.perf_counter()
            renderer.render(s, size=(640, 360))
            times.append(time.perf_counter() - t0)
        print(f"{name:24s} median {1e3 * np.median(times):7.1f} ms a frame ({frames} frames)")
    renderer.release()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--no-gpu", action="store_true", help="accuracy only")
    args = p.parse_args()
    accuracy()
    if not args.no_gpu:
        frame_times()


if __name__ == "__main__":
    main()
