"""Shared fixtures: one headless GL context for the session, GL errors checked per test."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "test-output"


@pytest.fixture(scope="session")
def renderer():
    """A Renderer on a session-wide standalone (EGL) context."""
    from terrell.rasterizer import Renderer

    r = Renderer()
    yield r
    r.release()


@pytest.fixture
def gl(renderer):
    """The session renderer, with the GL error state checked before and after the test."""
    before = renderer.ctx.error
    assert before == "GL_NO_ERROR", f"GL error left by an earlier test: {before}"
    yield renderer
    after = renderer.ctx.error
    assert after == "GL_NO_ERROR", f"GL error during the test: {after}"


def compare_images(name: str, got: np.ndarray, want: np.ndarray, atol: float, max_bad=0.0):
    """Assert two linear-RGB images agree; on failure write got/want/diff PNGs to test-output/.

    Parameters
    ----------
    name : str
        Used for the output file names.
    got, want : (h, w, 3) float
    atol : float
        Per-pixel absolute tolerance on every channel.
    max_bad : float
        Fraction of pixels allowed beyond ``atol`` (anti-aliased edges).
    """
    from terrell.image import write_image

    assert got.shape == want.shape, f"{name}: shape {got.shape} != {want.shape}"
    diff = np.abs(got.astype(np.float64) - want.astype(np.float64)).max(axis=-1)
    bad = float(np.mean(diff > atol))
    if bad > max_bad:
        OUTPUT.mkdir(exist_ok=True)
        write_image(OUTPUT / f"{name}-got.png", got)
        write_image(OUTPUT / f"{name}-want.png", want)
        scale = max(float(diff.max()), 1e-12)
        write_image(OUTPUT / f"{name}-diff.png", np.repeat((diff / scale)[..., None], 3, -1))
        pytest.fail(
            f"{name}: {bad:.2%} of pixels differ by more than {atol} (allowed {max_bad:.2%}); "
            f"max difference {diff.max():.3g}; images in {OUTPUT}"
        )


def radiance_difference(
    got: np.ndarray, want: np.ndarray, rtol: float, floor: float
) -> dict[str, float | np.ndarray]:
    """Per-pixel agreement of two linear-radiance images, relative with an absolute floor.

    A channel agrees when ``|got - want| <= rtol * |want| + floor``; a pixel is *bad* when any
    of its channels does not. ``floor`` (same units as the images) covers near-black pixels,
    whose relative error is meaningless.

    Parameters
    ----------
    got, want : (h, w, 3) float
        Linear (scene-referred) RGB.
    rtol : float
        Relative tolerance per channel.
    floor : float
        Absolute tolerance per channel.

    Returns
    -------
    dict
        ``bad_fraction`` (share of bad pixels), ``score`` ((h, w): the largest per-channel
        ``|got - want| / (rtol |want| + floor)``, bad where > 1), ``p99_score``, ``max_score``,
        ``max_rel`` and ``p99_rel`` (relative difference ``|got - want| / |want|`` over
        channels with ``|want| > floor / rtol``, 0 when none).
    """
    g = np.asarray(got, dtype=np.float64)
    w = np.asarray(want, dtype=np.float64)
    if g.shape != w.shape:
        raise ValueError(f"shape {g.shape} != {w.shape}")
    err = np.abs(g - w)
    score = (err / (rtol * np.abs(w) + floor)).max(axis=-1)
    bright = np.abs(w) > floor / rtol
    rel = err[bright] / np.abs(w[bright]) if bright.any() else np.zeros(1)
    return {
        "bad_fraction": float(np.mean(score > 1.0)),
        "score": score,
        "p99_score": float(np.quantile(score, 0.99)),
        "max_score": float(score.max()),
        "max_rel": float(rel.max()),
        "p99_rel": float(np.quantile(rel, 0.99)),
    }


def compare_radiance(
    name: str,
    got: np.ndarray,
    want: np.ndarray,
    rtol: float,
    floor: float,
    max_bad: float = 0.0,
    exposure_ev: float = 0.0,
) -> None:
    """Assert two linear-radiance images agree (:func:`radiance_difference`); on failure write
    got/want/diff PNGs to test-output/.

    Parameters
    ----------
    name : str
        Used for the output file names.
    got, want : (h, w, 3) float
        Linear (scene-referred) RGB.
    rtol, floor : float
        Per-channel tolerance ``rtol * |want| + floor``.
    max_bad : float
        Fraction of pixels allowed beyond it (silhouette pixels that flip between drivers).
    exposure_ev : float
        Exposure of the got/want PNGs.
    """
    from terrell.image import write_image

    assert got.shape == want.shape, f"{name}: shape {got.shape} != {want.shape}"
    d = radiance_difference(got, want, rtol, floor)
    if d["bad_fraction"] > max_bad:
        OUTPUT.mkdir(exist_ok=True)
        write_image(OUTPUT / f"{name}-got.png", got, exposure_ev)
        write_image(OUTPUT / f"{name}-want.png", want, exposure_ev)
        score = np.minimum(d["score"] / 4.0, 1.0)  # white: 4 times the tolerance or more
        write_image(OUTPUT / f"{name}-diff.png", np.repeat(score[..., None], 3, -1))
        pytest.fail(
            f"{name}: {d['bad_fraction']:.2%} of pixels differ by more than {rtol:g} relative "
            f"+ {floor:.3g} (allowed {max_bad:.2%}); max {d['max_score']:.3g} times the "
            f"tolerance, max relative difference {d['max_rel']:.3g}; images in {OUTPUT}"
        )


def fig14_car_on_orbit(material):
    """Fig. 14's car (meshes.train(0.3, cars=1), 13k triangles) on a 0.9c orbit of radius 20,
    spinning with it, and a camera above looking down at it from afar: most of its triangles
    are smaller than a pixel. Returns (object, camera)."""
    import dataclasses

    from terrell.physics.motion import CircularOrbit, ConstantSpin
    from terrell.scene import Camera, SceneObject, meshes

    car = dataclasses.replace(
        SceneObject.builtin("cube", spin=ConstantSpin((0.0, 1.0, 0.0), 0.1032371)),
        mesh=meshes.train(0.3, cars=1),
        material=material,
        motion=CircularOrbit((0.0, 0.0, -32.0), 20.0, 0.9, phase_deg=-72.8),
    )
    camera = Camera.uniform(position=(0.0, 6.0, 0.0), forward=(0.0, -0.2, -0.98), fov_y=50.0)
    return car, camera


def with_and_without(gl, monkeypatch, switch: str, render):
    """``render()`` with the renderer's culling ``switch`` (e.g. "back_face_culling") on, then
    off, each from a fresh retarded-time history: (with, without)."""
    on = render()
    gl.forget_history()
    monkeypatch.setattr(gl, switch, False)
    off = render()
    gl.forget_history()
    return on, off
