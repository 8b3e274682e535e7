"""Shading a moving object in its own rest frame, seen by a moving camera (PAPER.md §4.3).

The CPU reference the GPU shader ports. Frames (c = 1, axes of all three parallel):

* **world** frame: the lights (parallel, blackbody) are at rest here;
* **camera** frame: moves with β_c (world-frame velocity), reached by the pure boost L(β_c);
* **object** frame: the object's rest frame at the vertex's retarded time, velocity β_o,
  reached by L(β_o). Normals are given here.

A vertex seen by the camera event (t̂, f) was at q = h(t_ret) − f relative to the camera
(world frame) when it emitted. The photon travels along u = −q̂, 4-momentum k = E(1, u). In a
frame moving with β its energy is E·D(u, β), D(u, β) = γ(1 − β·u), and its direction is the
aberrated u'. Hence

* η = E_camera / E_object = D(−q̂, β_c) / D(−q̂, β_o) = γ_c(1 + β_c·q̂) / (γ_o(1 + β_o·q̂));
* the view vector (surface → camera) in the object frame is the photon's direction there;
* the light (travel direction d_L) arrives in the object frame from −d_L' with Doppler
  factor η_L = E_object / E_world = γ_o(1 − β_o·d_L);
* its spectral irradiance there is η_L³ I B(η_L λ, T_L) (a plane wave: photon flux ∝ η_L,
  photon energy ∝ η_L); Phong in the object frame gives L_obj(λ); the camera receives
  L'(λ') = η⁵ L_obj(ηλ').

:func:`received_phong_xyz` integrates that spectrally (brute force); :func:`received_phong_xyz_fast`
does the same through the look-up tables the GPU reads. Derivations and measured errors are in
``docs/shading.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Protocol

import numpy as np

from ..tolerances import MAX_SPEED_EXCLUSIVE, SPEED_EPS
from . import reflectance, spectra

__all__ = [
    "DirectionalLightLike",
    "LightLike",
    "MaterialLike",
    "doppler_object_to_camera",
    "object_frame_irradiance",
    "object_frame_vectors",
    "phong_geometry",
    "received_phong_xyz",
    "received_phong_xyz_fast",
    "shade_points",
]


class MaterialLike(Protocol):
    """What the shading needs of a material (``terrell.scene.model.Material`` fits)."""

    temperature: float  # colour temperature T_s of the surface, K (object frame)
    # optional: color, a linear sRGB albedo (reflectance.surface_key) that replaces T_s
    ambient: float  # k_a
    diffuse: float  # k_d
    specular: float  # k_s
    shininess: float  # Phong exponent (<= 0: the lobe is 1 wherever n.l > 0, as the shader)
    emission: float  # E: the surface emits E B(lambda, T_s) in its rest frame


class LightLike(Protocol):
    """What the spectral part needs of a light (``terrell.scene.model.Light`` fits)."""

    temperature: float  # T_L, K (world frame)
    intensity: float  # I


class DirectionalLightLike(LightLike, Protocol):
    """A light with its travel direction (world frame), for :func:`shade_points`."""

    direction: np.ndarray  # (3,) direction the light travels in


# --- kinematics ----------------------------------------------------------------------------
def _velocities(beta: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Velocities ``(..., 3)`` -> (speeds ``(...)``, unit directions ``(..., 3)``).

    Speeds below ``SPEED_EPS`` are set to exactly 0 with direction 0, which makes the photon
    transformation below the identity exactly.
    """
    beta = np.asarray(beta, dtype=np.float64)
    if beta.shape[-1:] != (3,):
        raise ValueError(f"{name} must have shape (3,) or (n, 3)")
    b = np.linalg.norm(beta, axis=-1)
    if not np.all(b < MAX_SPEED_EXCLUSIVE):
        raise ValueError(f"{name}: speed |v| = {np.max(b):.6g} must be < 1 (units of c)")
    moving = b >= SPEED_EPS
    b = np.where(moving, b, 0.0)
    n = np.where(moving[..., None], beta / np.where(moving, b, 1.0)[..., None], 0.0)
    return b, n


def _photon_in_frame(u: np.ndarray, beta: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Boost a photon travelling along unit ``u`` into the frame moving with ``beta``.

    k = E(1, u) in the world frame; L(β) k = E·D·(1, u') with D = γ(1 − β·u) and

        u'∥ = (c − b) / (1 − b c),    u'⊥ = u⊥ / (γ (1 − b c)),    c = u·n̂.

    Free of cancellation as b → 1: for c > 0, 1 − c = |u⊥|² / (1 + c) is formed from the
    perpendicular part, so 1 − bc = (1 − b) + b(1 − c) and c − b = (1 − b) − (1 − c) are sums
    and differences of accurate small numbers; for c <= 0 nothing cancels.

    Parameters
    ----------
    u : (..., 3) float
        Unit travel directions (world frame).
    beta : (..., 3) float
        Frame velocities, broadcast against ``u``.

    Returns
    -------
    u_frame : (..., 3) float
        Unit travel directions in the moving frame.
    energy_ratio : (...) float
        D = E_frame / E_world.
    """
    b, n = _velocities(beta, name)
    c = np.einsum("...i,...i->...", u, n)
    u_perp = u - c[..., None] * n
    s2 = np.einsum("...i,...i->...", u_perp, u_perp)
    inv_gamma = np.sqrt((1.0 - b) * (1.0 + b))
    ahead = c > 0.0
    one_minus_c = np.where(ahead, s2 / (1.0 + np.abs(c)), 1.0 - c)
    den = np.where(ahead, (1.0 - b) + b * one_minus_c, 1.0 - b * c)  # 1 − b c
    num = np.where(ahead, (1.0 - b) - one_minus_c, c - b)  # c − b
    u_frame = (num / den)[..., None] * n + u_perp * (inv_gamma / den)[..., None]
    return u_frame, den / inv_gamma


def _unit_rows(v: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    if v.shape[-1:] != (3,):
        raise ValueError(f"{name} must have shape (..., 3)")
    r = np.linalg.norm(v, axis=-1)
    if not np.all(np.isfinite(r)) or np.any(r <= 0.0):
        raise ValueError(f"{name} must be finite and non-zero")
    return v / r[..., None]


def _points(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 3:
        raise ValueError("q must have shape (n, 3)")
    return _unit_rows(q, "q")


def doppler_object_to_camera(
    q: np.ndarray, beta_camera: np.ndarray, beta_object: np.ndarray
) -> np.ndarray:
    """Doppler factor η = E_camera / E_object of the photons from a moving object.

    The photon leaves the vertex at q (relative to the camera, world frame, retarded) along
    u = −q̂; with k = (1, u), E_frame = (L(β) k)_t = γ(1 − β·u), so

        η = γ_c (1 + β_c·q̂) / (γ_o (1 + β_o·q̂)),

    each factor evaluated without cancellation as the speeds approach 1. Only the relative
    motion of camera and object matters: η is the same in every world frame.

    Parameters
    ----------
    q : (n, 3) float
        Retarded vertex positions relative to the camera (world frame), non-zero.
    beta_camera : (3,) or (n, 3) float
        Camera velocity at t̂ (world frame), |β| < 1.
    beta_object : (3,) or (n, 3) float
        Object velocity at each vertex's retarded time (world frame), |β| < 1.

    Returns
    -------
    (n,) float
        η (> 1: blue shift).
    """
    u = -_points(q)
    _, d_camera = _photon_in_frame(u, beta_camera, "beta_camera")
    _, d_object = _photon_in_frame(u, beta_object, "beta_object")
    return d_camera / d_object


def object_frame_vectors(
    q: np.ndarray, beta_object: np.ndarray, light_direction: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """View and light vectors in the object's rest frame, and the light's Doppler factor.

    The emitted photon k = (1, −q̂) and the incoming light photon k_L = (1, d_L) are boosted
    by L(β_o): the view vector (surface -> camera) is the emitted photon's direction of travel
    in the object frame, the to-light vector is minus the light photon's, and
    η_L = (L(β_o) k_L)_t = γ_o (1 − β_o·d_L). At β_o = 0: −q̂, −d_L and 1.

    Parameters
    ----------
    q : (n, 3) float
        Retarded vertex positions relative to the camera (world frame), non-zero.
    beta_object : (3,) or (n, 3) float
        Object velocity at each vertex's retarded time (world frame), |β| < 1.
    light_direction : (3,) or (L, 3) float
        Direction(s) in which the light travels (world frame), non-zero (normalised here).

    Returns
    -------
    view_obj : (n, 3) float
        Unit vectors towards the camera, object frame.
    light_obj : (n, 3) or (n, L, 3) float
        Unit vectors towards each light, object frame ((n, 3) for a (3,) direction).
    eta_light : (n,) or (n, L) float
        η_L = E_object / E_world of each light.
    """
    q_hat = _points(q)
    beta = np.asarray(beta_object, dtype=np.float64)
    if beta.shape not in ((3,), (q_hat.shape[0], 3)):
        raise ValueError("beta_object must have shape (3,) or (n, 3)")
    view_obj, _ = _photon_in_frame(-q_hat, beta, "beta_object")
    d = _unit_rows(light_direction, "light_direction")
    if d.ndim == 1:
        u_l, eta_light = _photon_in_frame(np.broadcast_to(d, q_hat.shape), beta, "beta_object")
    elif d.ndim == 2:
        beta_nl = beta if beta.ndim == 1 else beta[:, None, :]
        u_l, eta_light = _photon_in_frame(d[None, :, :], beta_nl, "beta_object")
        u_l = np.broadcast_to(u_l, (q_hat.shape[0],) + d.shape).copy()
        eta_light = np.broadcast_to(eta_light, (q_hat.shape[0], d.shape[0])).copy()
    else:
        raise ValueError("light_direction must have shape (3,) or (L, 3)")
    return view_obj, -u_l, eta_light


def object_frame_irradiance(
    wavelength_nm: np.ndarray | float,
    light_temperature: float,
    intensity: float,
    eta_light: np.ndarray | float,
) -> np.ndarray:
    """Spectral irradiance of a parallel blackbody light in the object frame.

    In the world frame it is I B(λ, T_L) (project units). A plane wave seen from a frame
    where its photons have η_L times the energy has η_L times the photon flux, so the energy
    flux scales as η_L² and, per unit wavelength (λ = η_L λ_obj, dλ = η_L dλ_obj),

        E_obj(λ) = η_L³ I B(η_L λ, T_L) = η_L⁻² I B(λ, η_L T_L).

    Parameters
    ----------
    wavelength_nm : (...) float
        Object-frame wavelengths, nm, > 0.
    light_temperature : float or "D65"
        T_L in K, > 0, or ``"D65"`` (a light of spectrum D65: the same law,
        η_L³ I S(η_L λ)).
    intensity : float
        I >= 0.
    eta_light : (...) float
        η_L > 0, broadcast against ``wavelength_nm``.

    Returns
    -------
    (...) float
        Spectral irradiance in project units.
    """
    eta_l = np.asarray(eta_light, dtype=np.float64)
    lam = np.asarray(wavelength_nm, dtype=np.float64)
    source = reflectance.light_source_spectrum(light_temperature)  # a temperature or "D65"
    with np.errstate(under="ignore"):
        return float(intensity) * eta_l**3 * source(eta_l * lam)


# --- Phong in the object frame -------------------------------------------------------------
def _light_axis(
    light_obj: np.ndarray, eta_light: np.ndarray, n: int, n_lights: int
) -> tuple[np.ndarray, np.ndarray]:
    light_obj = np.asarray(light_obj, dtype=np.float64)
    eta_light = np.asarray(eta_light, dtype=np.float64)
    if light_obj.ndim == 2:
        light_obj = light_obj[:, None, :]
    if eta_light.ndim == 1:
        eta_light = eta_light[:, None]
    if light_obj.shape != (n, n_lights, 3) or eta_light.shape != (n, n_lights):
        raise ValueError(
            f"light_obj must be (n, L, 3) (or (n, 3) for L = 1) and eta_light (n, L) (or (n,)),"
            f" with n = {n} points and L = {n_lights} lights"
        )
    if not np.all(np.isfinite(eta_light)) or np.any(eta_light <= 0.0):
        raise ValueError("eta_light must be finite and > 0")
    return light_obj, eta_light


def phong_geometry(
    normal: np.ndarray,
    view_obj: np.ndarray,
    light_obj: np.ndarray,
    material: MaterialLike,
) -> tuple[np.ndarray, np.ndarray]:
    """The Phong geometric factors, exactly as ``surface.frag.glsl`` forms them.

    n, v, l are normalised; n is flipped when n·v < 0 (a surface seen from behind is shaded
    on the side facing the camera). diffuse = k_a + k_d max(n·l, 0); specular =
    k_s max(r·v, 0)^shininess with r = 2(n·l) n − l where n·l > 0, else 0 (shininess <= 0:
    the lobe is 1). All vectors in the same (object) frame.

    Parameters
    ----------
    normal : (n, 3) float
        Surface normals.
    view_obj : (n, 3) float
        Vectors towards the camera.
    light_obj : (n, L, 3) float
        Vectors towards each light.
    material : MaterialLike

    Returns
    -------
    diffuse : (n, L) float
        Factor of the reflected (ρ-weighted) light: k_a + k_d max(n·l, 0).
    specular : (n, L) float
        Factor of the light itself.
    """
    nrm = _unit_rows(normal, "normal")
    v = _unit_rows(view_obj, "view_obj")
    lv = _unit_rows(light_obj, "light_obj")
    nrm = np.where((np.einsum("ij,ij->i", nrm, v) < 0.0)[:, None], -nrm, nrm)
    ndl = np.einsum("ij,ilj->il", nrm, lv)
    diffuse = float(material.ambient) + float(material.diffuse) * np.maximum(ndl, 0.0)
    r = 2.0 * ndl[..., None] * nrm[:, None, :] - lv
    rdv = np.maximum(np.einsum("ilj,ij->il", r, v), 0.0)
    shininess = float(material.shininess)
    with np.errstate(under="ignore"):
        lobe = rdv**shininess if shininess > 0.0 else np.ones_like(rdv)
    specular = np.where(ndl > 0.0, float(material.specular) * lobe, 0.0)
    return diffuse, specular


def _check_shading_inputs(
    eta: np.ndarray,
    normal: np.ndarray,
    view_obj: np.ndarray,
    light_obj: np.ndarray,
    eta_light: np.ndarray,
    lights: Sequence[LightLike],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    eta = np.asarray(eta, dtype=np.float64)
    if eta.ndim != 1:
        raise ValueError("eta must have shape (n,)")
    if not np.all(np.isfinite(eta)) or np.any(eta <= 0.0):
        raise ValueError("eta must be finite and > 0")
    n = eta.shape[0]
    for name, arr in (("normal", normal), ("view_obj", view_obj)):
        if np.shape(arr) != (n, 3):
            raise ValueError(f"{name} must have shape (n, 3) with n = {n}")
    light_obj, eta_light = _light_axis(light_obj, eta_light, n, len(lights))
    return eta, light_obj, eta_light


def received_phong_xyz(
    eta: np.ndarray,
    normal: np.ndarray,
    view_obj: np.ndarray,
    light_obj: np.ndarray,
    eta_light: np.ndarray,
    material: MaterialLike,
    lights: Sequence[LightLike],
) -> np.ndarray:
    """Brute-force spectral reference: XYZ received from a Phong surface shaded in its frame.

    Object-frame radiance (λ in the object frame):

        L_obj(λ) = Σ_l [diffuse_l ρ(λ, T_s) + specular_l] η_L,l³ I_l B(η_L,l λ, T_L,l)
                   + E B(λ, T_s)

    with the factors of :func:`phong_geometry`; the camera receives L'(λ') = η⁵ L_obj(ηλ'),
    integrated against the CIE 1931 CMFs on the 1-nm grid of :mod:`~terrell.physics.spectra`.

    Parameters
    ----------
    eta : (n,) float
        Doppler factors object -> camera (:func:`doppler_object_to_camera`), > 0.
    normal : (n, 3) float
        Surface normals, object frame.
    view_obj : (n, 3) float
        Unit vectors towards the camera, object frame (:func:`object_frame_vectors`).
    light_obj : (n, L, 3) or (n, 3) float
        Unit vectors towards each light, object frame ((n, 3): one light).
    eta_light : (n, L) or (n,) float
        Doppler factors world -> object of each light, > 0.
    material : MaterialLike
        temperature T_s, ambient, diffuse, specular, shininess, emission.
    lights : sequence of LightLike
        L lights (temperature T_L, intensity I), in the order of the light axis.

    Returns
    -------
    (n, 3) float
        XYZ in project units.
    """
    eta, light_obj, eta_light = _check_shading_inputs(
        eta, normal, view_obj, light_obj, eta_light, lights
    )
    diffuse, specular = phong_geometry(normal, view_obj, light_obj, material)
    wavelength, _ = spectra.cie_1931_2deg()
    lam = eta[:, None] * wavelength[None, :]  # (n, k) object-frame wavelengths
    surface = reflectance.surface_key(material)
    with np.errstate(under="ignore"):
        rho = reflectance.surface_reflectance_of(surface)(lam)
        radiance = float(material.emission) * reflectance.emission_spectrum_of(surface)(lam)
        for k, light in enumerate(lights):
            irradiance = object_frame_irradiance(
                lam, reflectance.light_key(light), float(light.intensity), eta_light[:, k, None]
            )
            radiance = radiance + (diffuse[:, k, None] * rho + specular[:, k, None]) * irradiance
        received = eta[:, None] ** 5 * radiance
        # The plain 1-nm sum of spectra.doppler_shifted_xyz (d_lambda = 1 nm).
        return received @ spectra.cie_1931_2deg()[1]


# --- the tables the GPU reads ---------------------------------------------------------------
@lru_cache(maxsize=64)
def _table_1d(kind: str, value) -> np.ndarray:
    """The 1-D table of a light (``value`` T_L) or of a surface's emission (a surface key)."""
    if kind == "light":
        spectrum = reflectance.light_source_spectrum(value)
    else:
        spectrum = reflectance.emission_spectrum_of(value)
    return spectra.doppler_lut(spectrum)


@lru_cache(maxsize=32)
def _table_2d(surface: reflectance.SurfaceKey, light_temperature: float) -> np.ndarray:
    return reflectance.doppler_lut_2d_of_surface(surface, light_temperature)


def received_phong_xyz_fast(
    eta: np.ndarray,
    normal: np.ndarray,
    view_obj: np.ndarray,
    light_obj: np.ndarray,
    eta_light: np.ndarray,
    material: MaterialLike,
    lights: Sequence[LightLike],
) -> np.ndarray:
    """:func:`received_phong_xyz` through the look-up tables: the CPU twin of the shader.

    With x = ln η, y = ln η_L and default tables (``terrell.tolerances``):

    * emission: E · T_emission(T_s)[x] (1-D table, :func:`~terrell.physics.spectra.doppler_lut`);
    * diffuse/ambient of light l: I diffuse_l · T2(T_s, T_L)[x, y]
      (:func:`~terrell.physics.spectra.doppler_lut_2d`, read by
      :func:`~terrell.physics.spectra.lookup_doppler_lut_2d`);
    * specular of light l: I specular_l · η_L⁻² · T_light(T_L)[x + y] (1-D table), because
      η⁵ η_L³ B(η_L η λ') = η_L⁻² (η_L η)⁵ B((η_L η) λ').

    Tables are built on first use and cached per temperature (pair). Error against
    :func:`received_phong_xyz`: that of the 2-D table (``docs/shading.md``), the 1-D tables
    being tighter.

    Parameters
    ----------
    eta : (n,) float
        Doppler factors object -> camera, > 0.
    normal : (n, 3) float
        Surface normals, object frame.
    view_obj : (n, 3) float
        Unit vectors towards the camera, object frame.
    light_obj : (n, L, 3) or (n, 3) float
        Unit vectors towards each light, object frame.
    eta_light : (n, L) or (n,) float
        Doppler factors world -> object of each light, > 0.
    material : MaterialLike
    lights : sequence of LightLike
        L lights, in the order of the light axis.

    Returns
    -------
    (n, 3) float
        XYZ in project units.
    """
    eta, light_obj, eta_light = _check_shading_inputs(
        eta, normal, view_obj, light_obj, eta_light, lights
    )
    diffuse, specular = phong_geometry(normal, view_obj, light_obj, material)
    x = np.log(eta)
    y = np.log(eta_light)
    t_s = reflectance.surface_key(material)
    ranges_2d = (
        spectra.DOPPLER_LUT_2D_LOG_ETA_RANGE,
        spectra.DOPPLER_LUT_2D_LOG_SHIFT_RANGE,
    )
    range_1d = spectra.DOPPLER_LUT_LOG_ETA_RANGE
    xyz = np.zeros((eta.shape[0], 3))
    if float(material.emission) > 0.0:
        xyz += float(material.emission) * spectra.lookup_doppler_lut(
            _table_1d("emission", t_s), range_1d, x
        )
    for k, light in enumerate(lights):
        t_l, intensity = reflectance.light_key(light), float(light.intensity)
        reflected = spectra.lookup_doppler_lut_2d(_table_2d(t_s, t_l), ranges_2d, x, y[:, k])
        direct = spectra.lookup_doppler_lut(_table_1d("light", t_l), range_1d, x + y[:, k])
        with np.errstate(under="ignore"):
            xyz += intensity * (
                diffuse[:, k, None] * reflected
                + (specular[:, k] * np.exp(-2.0 * y[:, k]))[:, None] * direct
            )
    return xyz


def shade_points(
    q: np.ndarray,
    beta_camera: np.ndarray,
    beta_object: np.ndarray,
    normal: np.ndarray,
    material: MaterialLike,
    lights: Sequence[DirectionalLightLike],
    fast: bool = True,
) -> np.ndarray:
    """Everything at once: XYZ received from points of a moving object by a moving camera.

    :func:`doppler_object_to_camera` and :func:`object_frame_vectors`, then
    :func:`received_phong_xyz_fast` (``fast=True``) or :func:`received_phong_xyz`. This is
    what relativistic Gouraud evaluates per vertex (and Phong per fragment).

    Parameters
    ----------
    q : (n, 3) float
        Retarded vertex positions relative to the camera (world frame).
    beta_camera : (3,) or (n, 3) float
        Camera velocity (world frame).
    beta_object : (3,) or (n, 3) float
        Object velocity at each point's retarded time (world frame).
    normal : (n, 3) float
        Normals in the object frame (axes parallel to the world's).
    material : MaterialLike
    lights : sequence of DirectionalLightLike
        With ``direction`` (travel direction, world frame), ``temperature``, ``intensity``.
    fast : bool, optional
        Use the tables (default) or the spectral reference.

    Returns
    -------
    (n, 3) float
        XYZ in project units.
    """
    eta = doppler_object_to_camera(q, beta_camera, beta_object)
    q_arr = np.asarray(q, dtype=np.float64)
    if len(lights) == 0:
        light_obj = np.zeros((q_arr.shape[0], 0, 3))
        eta_light = np.ones((q_arr.shape[0], 0))
        view_obj, _, _ = object_frame_vectors(q_arr, beta_object, np.array([1.0, 0.0, 0.0]))
    else:
        directions = np.array([np.asarray(lt.direction, dtype=np.float64) for lt in lights])
        view_obj, light_obj, eta_light = object_frame_vectors(q_arr, beta_object, directions)
    shade = received_phong_xyz_fast if fast else received_phong_xyz
    return shade(eta, normal, view_obj, light_obj, eta_light, material, lights)
