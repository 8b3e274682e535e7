"""Mallett-Yuksel 2019 against Jakob-Hanika 2019 on measured reflectances, Doppler shifted.

Needs colour-science and SciPy (not dependencies of terrell; only this measurement uses them):

    .venv/bin/pip install colour-science scipy
    .venv/bin/python benchmarks/upsampling_comparison.py

For each of the 24 patches of the ColorChecker (BabelColor average spectra, 380-730 nm at
10 nm, extended by their end values): its linear sRGB under D65 (clipped to [0, 1]) is
upsampled by terrell's Mallett-Yuksel basis and by a Jakob-Hanika fit (colour-science's
optimiser, the sigmoid of a quadratic evaluated at every wavelength). Each of the three
reflectances (measured, MY, JH) reflects the 6500 K light and is seen with Doppler factor eta;
the table gives CIELAB dE*ab of each upsampled colour against the measured one's (white: the
white albedo shifted the same way). At eta = 1 both are exact by construction (up to the fit);
away from 1 the difference is how well the upsampled spectrum stands in for the real one.
"""

from __future__ import annotations

import warnings

import numpy as np

from terrell.physics import reflectance as rf
from terrell.physics import spectra

ETAS = (0.5, 0.7, 0.85, 1.0, 1.2, 1.5, 2.0)


def main() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
        from colour.recovery.jakob2019 import find_coefficients_Jakob2019

        checker = colour.SDS_COLOURCHECKERS["BabelColor Average"]
        d65 = colour.SDS_ILLUMINANTS["D65"]
        cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    shape = colour.SpectralShape(360, 830, 1)
    light = spectra.light_spectrum(6500.0)
    white = [spectra.doppler_shifted_xyz(light, eta) for eta in ETAS]
    rows = []
    for name, sd in checker.items():
        lam0, rho0 = sd.wavelengths, sd.values

        def measured(lam, lam0=lam0, rho0=rho0):
            return np.interp(lam, lam0, rho0)

        xyz = spectra.doppler_shifted_xyz(lambda lam: measured(lam) * rf.cie_d65_spectrum(lam), 1.0)
        rgb = np.clip(spectra.xyz_to_linear_srgb(xyz), 0.0, 1.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            xyz_cs = colour.sd_to_XYZ(sd.copy().align(shape), cmfs.copy().align(shape), d65) / 100
            (c0, c1, c2), _ = find_coefficients_Jakob2019(xyz_cs, cmfs.copy().align(shape), d65)

        def jakob(lam, c=(c0, c1, c2)):
            u = c[0] * lam**2 + c[1] * lam + c[2]
            return 0.5 + u / (2.0 * np.sqrt(1.0 + u * u))

        def mallett(lam, rgb=rgb):
            return rf.rgb_reflectance(lam, rgb)

        errors = []
        for eta, w in zip(ETAS, white, strict=True):
            ref = spectra.doppler_shifted_xyz(lambda lam: measured(lam) * light(lam), eta)
            lab_ref = rf.xyz_to_lab(ref, w)
            for model in (mallett, jakob):
                got = spectra.doppler_shifted_xyz(lambda lam, m=model: m(lam) * light(lam), eta)
                errors.append(float(rf.delta_e_cie76(rf.xyz_to_lab(got, w), lab_ref)))
        rows.append((name, np.array(errors).reshape(len(ETAS), 2)))
    print("eta     MY mean / worst     JH mean / worst   (dE*ab against the measured patch)")
    all_errors = np.stack([r[1] for r in rows])  # (24, etas, 2)
    for k, eta in enumerate(ETAS):
        my, jh = all_errors[:, k, 0], all_errors[:, k, 1]
        print(
            f"{eta:4.2f}  {my.mean():7.2f} / {my.max():5.2f}    {jh.mean():7.2f} / {jh.max():5.2f}"
        )


if __name__ == "__main__":
    main()
