"""Shading of ray hits, in float64 with exact spectral integrals (no look-up tables).

Objects at rest in the world frame (the lights' frame) are shaded here as docs/colour.md
defines it (PAPER.md §3): Phong in the world frame with n (the interpolated vertex normal,
rotated to world axes, flipped to face the camera), v = −d towards the camera's position at
t̂, l = −(light direction); then every term's rest-frame spectrum is Doppler shifted exactly,
L'(λ') = η⁵ L(λ'η), and integrated against the CIE 1931 CMFs by
:func:`terrell.physics.spectra.doppler_shifted_xyz`:

    XYZ = Σ_l I_l [ (k_a + k_d max(n·l, 0)) XYZ_η(ρ(·, T_s) B(·, T_l))
                    + k_s max(r·v, 0)^s [n·l > 0] XYZ_η(B(·, T_l)) ] + E XYZ_η(B(·, T_s)),

r = 2(n·l)n − l, and linear sRGB = XYZ_TO_LINEAR_SRGB · XYZ. Moving objects are shaded in
their own rest frame (PAPER.md §4.3) by :func:`terrell.physics.shading.shade_points` with its
brute-force spectral integral (``fast=False``).
"""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..physics import reflectance, spectra

__all__ = ["phong_world", "shade_static", "shade_moving", "emission_strength"]

#: Pixels per spectral batch (each evaluates 471 wavelengths).
_CHUNK = 8192


def _shifted_xyz(spectrum: spectra.Spectrum, eta: np.ndarray) -> np.ndarray:
    """XYZ ``(n, 3)`` of one rest-frame spectrum seen with Doppler factors ``eta`` ``(n,)``."""
    out = np.zeros((len(eta), 3))
    for a in range(0, len(eta), _CHUNK):
        out[a : a + _CHUNK] = spectra.doppler_shifted_xyz(spectrum, eta[a : a + _CHUNK])
    return out


def phong_world(
    normal: np.ndarray, view: np.ndarray, to_light: np.ndarray, material: Any
) -> tuple[np.ndarray, np.ndarray]:
    """Phong factors of the rasterizer's fragment stage, in one frame.

    Parameters
    ----------
    normal : (n, 3) float
        Normals (any length, non-zero).
    view : (n, 3) float
        Unit vectors towards the camera.
    to_light : (L, 3) float
        Unit vectors towards each light.
    material : Material
        ``ambient``, ``diffuse``, ``specular``, ``shininess``.

    Returns
    -------
    diffuse : (n, L) float
        k_a + k_d max(n·l, 0), the factor of the reflected spectrum ρ·B_light.
    specular : (n, L) float
        k_s max(r·v, 0)^shininess where n·l > 0 (the lobe is 1 for shininess <= 0), the
        factor of the light's own spectrum.
    """
    n = normal / np.linalg.norm(normal, axis=1, keepdims=True)
    n = np.where((np.einsum("ij,ij->i", n, view) < 0.0)[:, None], -n, n)
    ndl = n @ to_light.T  # (n, L)
    diffuse = float(material.ambient) + float(material.diffuse) * np.maximum(ndl, 0.0)
    r = 2.0 * ndl[..., None] * n[:, None, :] - to_light[None, :, :]
    rdv = np.maximum(np.einsum("ilj,ij->il", r, view), 0.0)
    shininess = float(material.shininess)
    with np.errstate(under="ignore"):
        lobe = rdv**shininess if shininess > 0.0 else np.ones_like(rdv)
    specular = np.where(ndl > 0.0, float(material.specular) * lobe, 0.0)
    return diffuse, specular


def emission_strength(material: Any, proper_time: np.ndarray) -> np.ndarray:
    """Emission strength E ``(n,)`` at the emitting object's proper times ``(n,)``.

    Uses ``material.emission_at`` where the material has it (blinking emitters), else the
    constant ``material.emission``.
    """
    tau = np.asarray(proper_time, dtype=np.float64)
    at = getattr(material, "emission_at", None)
    if at is None or not float(getattr(material, "blink_period", 0.0) or 0.0) > 0.0:
        return np.full(tau.shape, float(material.emission))
    return np.array([float(at(float(x))) for x in tau.ravel()]).reshape(tau.shape)


def shade_static(
    normal_world: np.ndarray,
    world_dirs: np.ndarray,
    eta: np.ndarray,
    emission: np.ndarray,
    material: Any,
    lights: Sequence[Any],
) -> np.ndarray:
    """Linear sRGB ``(n, 3)`` of hits on objects at rest in the world frame.

    Parameters
    ----------
    normal_world : (n, 3) float
        Interpolated vertex normals in world axes.
    world_dirs : (n, 3) float
        Unit world ray directions d (camera → hit), so v = −d.
    eta : (n,) float
        Doppler factors world → camera.
    emission : (n,) float
        Emission strength E at each hit (:func:`emission_strength`).
    material : Material
    lights : sequence of Light

    Returns
    -------
    (n, 3) float
    """
    n = len(eta)
    xyz = np.zeros((n, 3))
    if n == 0:
        return xyz
    surface = reflectance.surface_key(material)
    if lights:
        to_light = np.array([-np.asarray(lt.direction, dtype=np.float64) for lt in lights])
        to_light /= np.linalg.norm(to_light, axis=1, keepdims=True)
        diffuse, specular = phong_world(normal_world, -world_dirs, to_light, material)
        for i, light in enumerate(lights):
            t_l, intensity = reflectance.light_key(light), float(light.intensity)
            if intensity == 0.0:
                continue
            dif = diffuse[:, i]
            if np.any(dif != 0.0):
                xyz += (
                    intensity
                    * dif[:, None]
                    * _shifted_xyz(reflectance.reflected_spectrum_of(surface, t_l), eta)
                )
            spec = specular[:, i]
            lit = spec != 0.0
            if np.any(lit):
                part = _shifted_xyz(reflectance.light_source_spectrum(t_l), eta[lit])
                xyz[lit] += intensity * spec[lit, None] * part
    glow = emission != 0.0
    if np.any(glow):
        part = _shifted_xyz(reflectance.emission_spectrum_of(surface), eta[glow])
        xyz[glow] += emission[glow, None] * part
    return spectra.xyz_to_linear_srgb(xyz)


def shade_moving(
    q: np.ndarray,
    beta_camera: np.ndarray,
    beta_object: np.ndarray,
    normal_object: np.ndarray,
    emission: np.ndarray,
    material: Any,
    lights: Sequence[Any],
) -> np.ndarray | None:
    """Linear sRGB ``(n, 3)`` of hits on moving objects, shaded in their rest frame (§4.3).

    Delegates to :func:`terrell.physics.shading.shade_points` (brute-force spectra), per group
    of equal emission strength. Returns ``None`` when that module is not available (then the
    tracer leaves the colour of moving objects undefined and compares geometry only).

    Parameters
    ----------
    q : (n, 3) float
        Emission points relative to the camera position f(t̂), world frame (λ d).
    beta_camera : (3,) float
    beta_object : (n, 3) float
        Object (origin) velocity at each emission time.
    normal_object : (n, 3) float
        Interpolated normals in the object frame, world axes (R N).
    emission : (n,) float
    material : Material
    lights : sequence of Light
    """
    try:
        from ..physics.shading import shade_points
    except ImportError:
        return None
    xyz = np.zeros((len(q), 3))
    for e in np.unique(emission):
        sel = emission == e
        mat = SimpleNamespace(
            temperature=float(material.temperature),
            color=getattr(material, "color", None),
            ambient=float(material.ambient),
            diffuse=float(material.diffuse),
            specular=float(material.specular),
            shininess=float(material.shininess),
            emission=float(e),
        )
        idx = np.flatnonzero(sel)
        for a in range(0, len(idx), _CHUNK):
            part = idx[a : a + _CHUNK]
            xyz[part] = shade_points(
                q[part],
                beta_camera,
                beta_object[part],
                normal_object[part],
                mat,
                list(lights),
                fast=False,
            )
    return spectra.xyz_to_linear_srgb(xyz)
