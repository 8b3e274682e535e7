"""Accuracy of the 2-D Doppler tables of moving objects against the float64 spectral integral.

    .venv/bin/python benchmarks/lut_2d_accuracy.py            # the shipped table
    .venv/bin/python benchmarks/lut_2d_accuracy.py --uniform  # step 1/50 everywhere

Sweeps ln eta over the whole table (every cell's centre and quarter point, the worst places for
linear interpolation) with random ln eta_L in the table's range, 6500 K light, the table
stored as float32 (as on the GPU). CIE76 ΔE*ab of the looked-up XYZ against the spectral
integral, CIELAB relative to the white albedo shifted the same way, counted where that white's
Y exceeds 1e-30 (project units; below it a float32 pixel is 0 at any usable exposure). Prints
a Markdown table for docs/accuracy.md.
"""

from __future__ import annotations

import argparse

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


def sweep(fine, per_cell: int = 6, light: float = 6500.0):
    """Per surface: (median, 99 %, max) ΔE over the sweep, and the ln eta of the max."""
    ranges = (spectra.DOPPLER_LUT_2D_LOG_ETA_RANGE, spectra.DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE)
    grid = spectra.lut_2d_log_eta_grid(log_eta_fine=fine)
    cells = np.concatenate([0.5 * (grid[1:] + grid[:-1]), 0.25 * grid[1:] + 0.75 * grid[:-1]])
    rng = np.random.default_rng(1)
    x = np.repeat(cells, per_cell)
    y = rng.uniform(*spectra.DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE, x.size)
    white_rho = rf.surface_reflectance_of(("rgb", (1.0, 1.0, 1.0)))
    white = spectra.doppler_shifted_reflectance_xyz(white_rho, light, np.exp(x), np.exp(y))
    seen = white[:, 1] > WHITE_Y_MIN
    out = {}
    for key in SURFACES:
        rho = rf.surface_reflectance_of(key)
        lut = spectra.doppler_lut_2d_of(rho, light, log_eta_fine=fine).astype(np.float32)
        got = spectra.lookup_doppler_lut_2d(lut, ranges, x[seen], y[seen], log_eta_fine=fine)
        want = spectra.doppler_shifted_reflectance_xyz(rho, light, np.exp(x[seen]), np.exp(y[seen]))
        lab_white = white[seen]
        d = rf.delta_e_cie76(rf.xyz_to_lab(got, lab_white), rf.xyz_to_lab(want, lab_white))
        k = int(np.argmax(d))
        out[key] = (np.median(d), np.quantile(d, 0.99), d[k], x[seen][k])
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--uniform", action="store_true", help="the table without its fine band")
    args = p.parse_args()
    fine = None if args.uniform else spectra.DOPPLER_LUT_2D_LOG_ETA_FINE
    print("| surface | median ΔE | 99 % | max | ln η of the max |")
    print("|---|---|---|---|---|")
    for key, (med, q99, worst, at) in sweep(fine).items():
        print(f"| {key[0]} {key[1]} | {med:.3f} | {q99:.2f} | {worst:.2f} | {at:.2f} |")


if __name__ == "__main__":
    main()
