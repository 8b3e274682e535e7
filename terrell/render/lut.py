"""The spectral Doppler look-up texture: one row per rest-frame spectrum of the scene.

Row contents are computed by :func:`terrell.physics.spectra.doppler_lut` (ln XYZ sampled
uniformly in ln η) and read in ``spectral.glsl`` exactly as
:func:`terrell.physics.spectra.lookup_doppler_lut` emulates.
"""

from __future__ import annotations

from functools import lru_cache

import moderngl
import numpy as np

from ..physics import spectra
from ..tolerances import DOPPLER_LUT_LOG_ETA_RANGE, DOPPLER_LUT_SAMPLES

__all__ = ["SpectralLUT", "lut_row"]

#: A row key: ("light", T_light) | ("reflected", T_surface, T_light) | ("emission", T_surface)
RowKey = tuple


@lru_cache(maxsize=256)
def lut_row(key: RowKey) -> np.ndarray:
    """ln XYZ table ``(DOPPLER_LUT_SAMPLES, 3) float64`` of the spectrum named by ``key``."""
    kind = key[0]
    if kind == "light":
        spectrum = spectra.light_spectrum(key[1])
    elif kind == "reflected":
        spectrum = spectra.reflected_spectrum(key[1], key[2])
    elif kind == "emission":
        spectrum = spectra.emission_spectrum(key[1])
    else:
        raise ValueError(f"unknown spectrum kind {kind!r}")
    return spectra.doppler_lut(spectrum, DOPPLER_LUT_SAMPLES, DOPPLER_LUT_LOG_ETA_RANGE)


class SpectralLUT:
    """A float texture of Doppler tables, grown on demand."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._rows: dict[RowKey, int] = {}
        self._uploaded = 0
        self.texture: moderngl.Texture | None = None

    def row(self, key: RowKey) -> int:
        """Texture row of a spectrum (computed when first asked for)."""
        if key not in self._rows:
            self._rows[key] = len(self._rows)
        return self._rows[key]

    def sync(self) -> None:
        """Upload the table if rows were added since the last upload."""
        if self.texture is not None and self._uploaded == len(self._rows):
            return
        n = max(1, len(self._rows))
        data = np.zeros((n, DOPPLER_LUT_SAMPLES, 4), dtype="f4")
        for key, r in self._rows.items():
            data[r, :, :3] = lut_row(key)
        if self.texture is not None:
            self.texture.release()
        self.texture = self.ctx.texture((DOPPLER_LUT_SAMPLES, n), 4, data.tobytes(), dtype="f4")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._uploaded = len(self._rows)

    def uniforms(self) -> dict[str, object]:
        return {
            "u_lut_range": tuple(float(v) for v in DOPPLER_LUT_LOG_ETA_RANGE),
            "u_lut_samples": DOPPLER_LUT_SAMPLES,
        }

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
            self.texture = None
