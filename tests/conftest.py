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
