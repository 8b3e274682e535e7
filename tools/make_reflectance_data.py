"""Write the spectral-upsampling data terrell ships (run by hand; needs colour-science).

    .venv/bin/pip install colour-science
    .venv/bin/python tools/make_reflectance_data.py

writes ``terrell/physics/data/mallett2019_srgb_basis.csv`` (the three basis spectra of
Mallett & Yuksel 2019, 380-780 nm at 5 nm) and ``terrell/physics/data/cie_d65.csv`` (CIE
standard illuminant D65, 300-780 nm at 5 nm, the white the basis is fitted to), both taken
verbatim from colour-science's datasets. colour-science is not a dependency of terrell: the
numbers are data, and this script is how they were extracted.
"""

from __future__ import annotations

import warnings
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "terrell" / "physics" / "data"


def main() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
        from colour.recovery import MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019 as basis

    header = (
        "# Spectral primary decomposition basis for sRGB reflectance: three spectra B_red, "
        "B_green, B_blue with rho(lambda) = r B_red + g B_green + b B_blue for linear sRGB "
        "(r, g, b) in [0, 1]; each in [0, 1], summing to 1. Source: I. Mallett and C. Yuksel, "
        "Spectral Primary Decomposition for Rendering with sRGB Reflectance, Eurographics "
        "Symposium on Rendering 2019, doi:10.2312/sr.20191216; values as distributed by "
        f"colour-science {colour.__version__} (colour.recovery.MSDS_BASIS_FUNCTIONS_sRGB_"
        "MALLETT2019), extracted by tools/make_reflectance_data.py.\n"
        "wavelength_nm,red,green,blue\n"
    )
    rows = [
        f"{w:g},{r:.17g},{g:.17g},{b:.17g}"
        for w, (r, g, b) in zip(basis.wavelengths, basis.values, strict=True)
    ]
    (DATA / "mallett2019_srgb_basis.csv").write_text(header + "\n".join(rows) + "\n", "utf-8")

    d65 = colour.SDS_ILLUMINANTS["D65"]
    header = (
        "# CIE standard illuminant D65, relative spectral power (100 at 560 nm), 300-780 nm "
        "at 5 nm. Source: CIE S 014-2/ISO 11664-2 (CIE standard illuminants for colorimetry); "
        f"values as distributed by colour-science {colour.__version__} "
        "(colour.SDS_ILLUMINANTS['D65']), extracted by tools/make_reflectance_data.py.\n"
        "wavelength_nm,relative_power\n"
    )
    rows = [f"{w:g},{v:.10g}" for w, v in zip(d65.wavelengths, d65.values, strict=True)]
    (DATA / "cie_d65.csv").write_text(header + "\n".join(rows) + "\n", "utf-8")


if __name__ == "__main__":
    main()
