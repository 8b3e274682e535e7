"""The spectral Doppler look-up tables: one row per rest-frame spectrum of the scene.

Row contents are computed by :func:`terrell.physics.spectra.doppler_lut` (ln XYZ sampled
uniformly in ln η) and read in ``spectral.glsl`` exactly as
:func:`terrell.physics.spectra.lookup_doppler_lut` emulates.

The 1-D tables are a texel array (``rasterizer/texel_arrays.py``: a texture read with
``texelFetch``, a row of ``DOPPLER_LUT_SAMPLES`` = 4096 texels per table): the shaders
interpolate between two samples themselves. The 2-D tables of moving objects are a texture
array (at 28.7 MB a layer, a storage buffer would hold only 4 of them on llvmpipe,
GL_MAX_SHADER_STORAGE_BLOCK_SIZE 128 MB; OpenGL guarantees 16 MB).
"""

from __future__ import annotations

from functools import lru_cache

import moderngl
import numpy as np

from ..errors import RenderError
from ..physics import reflectance, spectra
from ..tolerances import (
    DOPPLER_LUT_2D_LOG_ETA_FINE,
    DOPPLER_LUT_2D_LOG_ETA_RANGE,
    DOPPLER_LUT_2D_LOG_SHIFT_FINE,
    DOPPLER_LUT_2D_LOG_SHIFT_RANGE,
    DOPPLER_LUT_LOG_ETA_RANGE,
    DOPPLER_LUT_SAMPLES,
)
from .texel_arrays import TexelArray

#: The texture unit of the 2-D tables (the 1-D ones: texel_arrays.TEXEL_UNITS["doppler_lut"]).
LUT_2D_UNIT = 2

__all__ = [
    "LUT_ROWS_KEPT",
    "LUT_2D_LAYERS_KEPT",
    "TableSlots",
    "LUT_2D_UNIT",
    "SpectralLUT",
    "emission_key",
    "light_row_key",
    "reflected_key",
    "SpectralLUT2D",
    "lut_row",
    "lut_layer_2d",
    "rest_frame_xyz",
    "spectrum_of",
]

#: A row key: ("light", light) | ("reflected", surface, light) | ("emission", surface), the
#: surface a :func:`terrell.physics.reflectance.surface_key` (a blackbody colour temperature
#: or an RGB albedo), the light a :func:`terrell.physics.reflectance.light_key` (a blackbody
#: temperature or "D65"). A bare number as the surface is a blackbody colour temperature.
RowKey = tuple


def _surface(material) -> reflectance.SurfaceKey:
    """A surface key given as such, or the key of a material."""
    return material if isinstance(material, tuple) else reflectance.surface_key(material)


def _light(light) -> reflectance.LightKey:
    """A light key given as such (a temperature or "D65"), or the key of a light."""
    if isinstance(light, str):
        return light
    if isinstance(light, (int, float, np.floating)):
        return float(light)
    return reflectance.light_key(light)


def reflected_key(material, light) -> RowKey:
    """Row key of a material's (or a surface key's) diffuse reflection under a light (or a
    light key: a blackbody temperature or "D65")."""
    return ("reflected", _surface(material), _light(light))


def light_row_key(light) -> RowKey:
    """Row key of a light's (or a light key's) own spectrum."""
    return ("light", _light(light))


def emission_key(material) -> RowKey:
    """Row key of a material's (or a surface key's) own emission (per unit strength)."""
    return ("emission", _surface(material))


def _surface_of_key(surface) -> reflectance.SurfaceKey:
    """A row key's surface: a surface key, or a bare colour temperature (K)."""
    return surface if isinstance(surface, tuple) else ("temperature", float(surface))


def spectrum_of(key: RowKey) -> spectra.Spectrum:
    """The rest-frame spectrum (project units) named by a row key."""
    kind = key[0]
    if kind == "light":
        return reflectance.light_source_spectrum(key[1])
    if kind == "reflected":
        return reflectance.reflected_spectrum_of(_surface_of_key(key[1]), key[2])
    if kind == "emission":
        return reflectance.emission_spectrum_of(_surface_of_key(key[1]))
    raise ValueError(f"unknown spectrum kind {kind!r}")


@lru_cache(maxsize=512)
def rest_frame_xyz(key: RowKey) -> tuple[float, float, float]:
    """CIE XYZ of a rest-frame spectrum key at η = 1, exactly (no table)."""
    xyz = spectra.doppler_shifted_xyz(spectrum_of(key), 1.0)
    return tuple(float(c) for c in xyz)


@lru_cache(maxsize=256)
def lut_row(key: RowKey) -> np.ndarray:
    """ln XYZ table ``(DOPPLER_LUT_SAMPLES, 3) float64`` of the spectrum named by ``key``."""
    return spectra.doppler_lut(spectrum_of(key), DOPPLER_LUT_SAMPLES, DOPPLER_LUT_LOG_ETA_RANGE)


#: Rows of the 1-D tables kept for later frames (64 KiB each); beyond it, the rows the last
#: frame did not use are dropped when the next frame begins.
LUT_ROWS_KEPT = 256
#: Layers of the 2-D tables kept for later frames (28.7 MB each), likewise.
LUT_2D_LAYERS_KEPT = 4


class TableSlots:
    """Slots of a table, one per key: the same slot for a key from frame to frame, slots of
    dropped keys reused.

    A long session that asks for a new spectrum each frame (a temperature animated, scenes
    built in a loop) keeps at most ``kept`` keys plus those of one frame: when a frame begins
    with more than ``kept``, the keys that the previous frame did not ask for are dropped.
    """

    def __init__(self, kept: int):
        self.kept = kept
        self.slots: dict[object, int] = {}
        self.pending: set = set()  # keys added since the last upload
        self._free: list[int] = []
        self._used: set = set()  # keys asked for since the frame began
        self.size = 0  # slots in the uploaded table

    def slot(self, key) -> tuple[int, bool]:
        """The key's slot, and whether it was added now."""
        self._used.add(key)
        if key in self.slots:
            return self.slots[key], False
        slot = self._free.pop() if self._free else len(self.slots) + len(self._free)
        self.slots[key] = slot
        self.pending.add(key)
        return slot, True

    def begin_frame(self) -> None:
        """Drop the keys the last frame did not ask for, if more than ``kept`` are held."""
        if len(self.slots) > self.kept:
            for key in [k for k in self.slots if k not in self._used]:
                self._free.append(self.slots.pop(key))
                self.pending.discard(key)
        self._used = set()

    def rollback(self) -> None:
        """Forget the keys added since the last upload."""
        for key in self.pending:
            self._free.append(self.slots.pop(key))
        self.pending = set()

    def uploaded(self, n: int | None = None) -> None:
        """The table on the GPU now holds every key, in ``n`` slots (default: as many as
        the highest slot needs)."""
        self.pending = set()
        self.size = max(self.slots.values(), default=-1) + 1 if n is None else n


class _SlottedTable:
    """What both tables do with their :class:`TableSlots` (``self._slots``)."""

    _slots: TableSlots

    @property
    def pending(self) -> set:
        """Keys added since the last upload."""
        return set(self._slots.pending)

    def begin_frame(self) -> None:
        """A frame begins: drop what the last one did not use, beyond the table's bound."""
        self._slots.begin_frame()

    def rollback(self) -> None:
        """Forget what was added since the last upload (after a failed frame)."""
        self._slots.rollback()


class SpectralLUT(_SlottedTable):
    """A storage buffer of Doppler tables, grown on demand: ``(rows, DOPPLER_LUT_SAMPLES, 4)
    float32``, ln XYZ in the first three components. Bounded: see :class:`TableSlots` and
    :data:`LUT_ROWS_KEPT`."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._slots = TableSlots(LUT_ROWS_KEPT)
        self.table: TexelArray | None = None

    @property
    def rows(self) -> int:
        """Rows held (the table's size in rows is at most this plus the free ones)."""
        return len(self._slots.slots)

    def row(self, key: RowKey) -> int:
        """Row of a spectrum in the table (computed when first asked for: a key whose
        spectrum cannot be computed raises here and is not added)."""
        if key not in self._slots.slots:
            lut_row(key)
        return self._slots.slot(key)[0]

    def sync(self) -> None:
        """Upload the rows added since the last upload (the whole table if it grew), and bind
        it."""
        slots = self._slots
        n = max(1, max(slots.slots.values(), default=0) + 1)
        if self.table is not None and n <= slots.size:
            for key in slots.pending:  # into the slots of dropped rows
                row = np.zeros((DOPPLER_LUT_SAMPLES, 4), dtype="f4")
                row[:, :3] = lut_row(key)
                self.table.write(row, offset=slots.slots[key] * DOPPLER_LUT_SAMPLES)
            slots.uploaded(n=slots.size)
        elif self.table is None or slots.pending:
            limit = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE") or 16384)  # a table a row
            if n > limit:
                raise RenderError(
                    f"the scene needs {n} Doppler tables (one per distinct light, reflected and "
                    f"emitted spectrum); this OpenGL driver's textures hold at most {limit}: "
                    "use fewer distinct temperatures"
                )
            data = np.zeros((n, DOPPLER_LUT_SAMPLES, 4), dtype="f4")
            for key, r in slots.slots.items():
                data[r, :, :3] = lut_row(key)
            if self.table is not None:
                self.table.release()
            self.table = TexelArray(
                self.ctx, n * DOPPLER_LUT_SAMPLES, 4, data=data, name="Doppler tables"
            )
            slots.uploaded(n=n)
        self.table.use("doppler_lut")

    def uniforms(self) -> dict[str, object]:
        return {
            "u_lut_range": tuple(float(v) for v in DOPPLER_LUT_LOG_ETA_RANGE),
            "u_lut_samples": DOPPLER_LUT_SAMPLES,
        }

    def release(self) -> None:
        if self.table is not None:
            self.table.release()
            self.table = None


@lru_cache(maxsize=32)
def lut_layer_2d(surface: reflectance.SurfaceKey, light: reflectance.LightKey) -> np.ndarray:
    """ln XYZ ``(n_shift, n_eta, 3)`` of a moving surface's reflection.

    See :func:`terrell.physics.spectra.doppler_lut_2d` (and ``doppler_lut_2d_of`` for an RGB
    albedo).
    """
    return reflectance.doppler_lut_2d_of_surface(surface, light)


def _layer_shape() -> tuple[int, int]:
    """(n_shift, n_eta) of a 2-D table layer."""
    return int(spectra.lut_2d_log_shift_grid().size), int(spectra.lut_2d_log_eta_grid().size)


def _band_uniform(band: tuple[float, float, int]) -> tuple[float, float, float]:
    """(lo_f, hi_f, r - 1) of an axis' refined band, as the shader reads it."""
    lo_f, hi_f, refinement = band
    return float(lo_f), float(hi_f), float(refinement - 1)


class SpectralLUT2D(_SlottedTable):
    """A texture array of 2-D Doppler tables, one layer per (surface, light) pair: columns
    ln η (object → camera), rows the light's total shift s = ln(η η_L).

    Only moving objects' reflections need them; without any, a 2×2 placeholder is bound. Each
    axis is refined in a band (``DOPPLER_LUT_2D_LOG_ETA_FINE``, ``DOPPLER_LUT_2D_LOG_SHIFT_FINE``;
    :func:`terrell.physics.spectra.lut_2d_log_eta_grid`, ``lut_2d_log_shift_grid``); the shader
    finds a cell through the warped coordinates of ``lookup_doppler_lut_2d`` (uniforms
    ``u_lut2d_fine``, ``u_lut2d_shift_fine``).
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._slots = TableSlots(LUT_2D_LAYERS_KEPT)
        self.texture: moderngl.TextureArray | None = None

    @property
    def layers(self) -> int:
        """Layers held."""
        return len(self._slots.slots)

    def layer(self, material, light) -> int:
        """Layer of a material's (or a surface key's) reflection under a blackbody light
        (computed when first asked for)."""
        key = (_surface(material), _light(light))
        if key not in self._slots.slots:
            lut_layer_2d(*key)  # raises here for a spectrum that cannot be computed
        return self._slots.slot(key)[0]

    def sync(self) -> None:
        slots = self._slots
        if self.texture is not None and not slots.pending:
            return
        if slots.slots:
            n_light, n_eta = _layer_shape()
            n = max(slots.slots.values()) + 1
            data = np.zeros((n, n_light, n_eta, 4), dtype="f4")
            for key, i in slots.slots.items():
                data[i, :, :, :3] = lut_layer_2d(*key)
            size = (n_eta, n_light, n)
        else:
            data = np.zeros((1, 2, 2, 4), dtype="f4")
            size = (2, 2, 1)
        if self.texture is not None:
            self.texture.release()
        self.texture = self.ctx.texture_array(size, 4, data.tobytes(), dtype="f4")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        slots.uploaded()

    def uniforms(self) -> dict[str, object]:
        lo, hi = (float(v) for v in DOPPLER_LUT_2D_LOG_ETA_RANGE)
        lo_s, hi_s = (float(v) for v in DOPPLER_LUT_2D_LOG_SHIFT_RANGE)
        if not self._slots.slots:  # the 2 x 2 placeholder: uniform
            return {
                "u_lut2d_range": (lo, hi, lo_s, hi_s),
                "u_lut2d_samples": (2, 2),
                "u_lut2d_fine": (lo, lo, 0.0),
                "u_lut2d_shift_fine": (lo_s, lo_s, 0.0),
            }
        n_shift, n_eta = _layer_shape()
        return {
            "u_lut2d_range": (lo, hi, lo_s, hi_s),
            "u_lut2d_samples": (n_eta, n_shift),
            "u_lut2d_fine": _band_uniform(DOPPLER_LUT_2D_LOG_ETA_FINE),
            "u_lut2d_shift_fine": _band_uniform(DOPPLER_LUT_2D_LOG_SHIFT_FINE),
        }

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
            self.texture = None
