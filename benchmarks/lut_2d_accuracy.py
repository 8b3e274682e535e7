"""Accuracy of the 2-D Doppler tables of moving objects against the float64 spectral integral.

    .venv/bin/python benchmarks/lut_2d_accuracy.py                 # 6500 K light
    .venv/bin/python benchmarks/lut_2d_accuracy.py --light D65     # CIE D65 light
    .venv/bin/python benchmarks/lut_2d_accuracy.py --uniform       # step 1/50 everywhere

Sweeps both axes of the table: the centre and quarter point of every ln eta cell (the worst
places for linear interpolation) with random ln eta_L in [-5.5, 5.5], and likewise of every
cell of the light's total shift s = ln(eta eta_L) with random ln eta_L; the table stored as
float32 (as on the GPU). CIE76 ΔE*ab of the looked-up XYZ against the spectral integral,
CIELAB relative to the white albedo shifted the same way, counted where that white's Y
exceeds 1e-30 (project units; below it a float32 pixel is 0 at any usable exposure). Prints a
Markdown table for docs/accuracy.md, and the memory and build time of a layer.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from terrell.physics import reflectance as rf
from terrell.physics import spectra

SURFACES = [
    ("rgb", (1.0, 0.0, 0.0)),
    ("rgb", (0.0, 1.0, 0.0)),
    ("rgb", (0.0, 0.0, 1.0)),
    ("rgb", (1.0, 1.0, 1.0)),
    ("temperature", 5000.0),
]
WHITE_Y_MIN = 1e-30


def _cell_points(grid: np.ndarray) -> np.ndarray:
    return np.concatenate([0.5 * (grid[1:] + grid[:-1]), 0.25 * grid[1:] + 0.75 * grid[:-1]])


def sweep_points(per_cell: int, seed: int, fine=(None, None)) -> tuple[np.ndarray, np.ndarray]:
    """(ln eta, ln eta_L) of the sweep over both axes of a table with bands ``fine``."""
    rng = np.random.default_rng(seed)
    lo_l, hi_l = spectra.DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE
    x = np.repeat(_cell_points(spectra.lut_2d_log_eta_grid(log_eta_fine=fine[0])), per_cell)
    y = rng.uniform(lo_l, hi_l, x.size)
    s = np.repeat(_cell_points(spectra.lut_2d_log_shift_grid(log_shift_fine=fine[1])), per_cell)
    y_s = rng.uniform(lo_l, hi_l, s.size)
    return np.concatenate([x, s - y_s]), np.concatenate([y, y_s])


def light_of(name: str):
    """The light argument of the table builders: a temperature in K, or D65's spectrum."""
    return rf.cie_d65_spectrum if name == "D65" else float(name)


def sweep(fine, light, per_cell: int = 6):
    """Per surface: (median, 99 %, max) ΔE over the sweep, the (ln eta, ln eta_L) of the max,
    and the build time of the table in s."""
    ranges = (spectra.DOPPLER_LUT_2D_LOG_ETA_RANGE, spectra.DOPPLER_LUT_2D_LOG_SHIFT_RANGE)
    x, y = sweep_points(per_cell, 1, fine)
    white_rho = rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0)))
    white = spectra.doppler_shifted_reflectance_xyz(white_rho, light, np.exp(x), np.exp(y))
    seen = white[:, 1] > WHITE_Y_MIN
    x, y, white = x[seen], y[seen], white[seen]
    bands = {"log_eta_fine": fine[0], "log_shift_fine": fine[1]}
    out = {}
    for key in SURFACES:
        rho = rf.surface_reflectance_of(key)
        start = time.perf_counter()
        lut = spectra.doppler_lut_2d_of(rho, light, **bands)
        seconds = time.perf_counter() - start
        got = spectra.lookup_doppler_lut_2d(lut.astype(np.float32), ranges, x, y, **bands)
        want = spectra.doppler_shifted_reflectance_xyz(rho, light, np.exp(x), np.exp(y))
        d = rf.delta_e_cie76(rf.xyz_to_lab(got, white), rf.xyz_to_lab(want, white))
        k = int(np.argmax(d))
        out[key] = (np.median(d), np.quantile(d, 0.99), d[k], (x[k], y[k]), seconds, lut.shape)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--uniform", action="store_true", help="the table without its fine bands")
    p.add_argument("--light", default="6500", help="a temperature in K, or D65 (default 6500)")
    args = p.parse_args()
    fine = (
        (None, None)
        if args.uniform
        else (spectra.DOPPLER_LUT_2D_LOG_ETA_FINE, spectra.DOPPLER_LUT_2D_LOG_SHIFT_FINE)
    )
    result = sweep(fine, light_of(args.light))
    print("| surface | median ΔE | 99 % | max | (ln η, ln η_L) of the max |")
    print("|---|---|---|---|---|")
    for key, (med, q99, worst, at, _, _) in result.items():
        where = f"({at[0]:.2f}, {at[1]:.2f})"
        print(f"| {key[0]} {key[1]} | {med:.3f} | {q99:.2f} | {worst:.2f} | {where} |")
    shape = next(iter(result.values()))[5]
    seconds = [v[4] for v in result.values()]
    mb = shape[0] * shape[1] * 16 / 1e6
    print(
        f"layer: {shape[1]} x {shape[0]} texels, {mb:.1f} MB as float32 RGBA; "
        f"build {min(seconds):.2f}-{max(seconds):.2f} s"
    )


if __name__ == "__main__":
    main()
