"""Every example scene renders, and matches its stored reference image.

The references (tests/references/*.npz, float16 linear RGB at 80x60) were rendered by
tests/make_references.py and inspected by eye; they catch unintended changes. The comparison
is made on the tone-mapped picture (what a person sees), per channel.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import compare_images

from terrell.demo import examples_dir
from terrell.image import tone_map
from terrell.scene import load_scene

REFERENCE_DIR = Path(__file__).resolve().parent / "references"
SIZE = (80, 60)

#: Display-referred tolerance per channel, and the share of pixels allowed beyond it
#: (silhouette pixels may flip between drivers).
DISPLAY_ATOL = 0.03
MAX_BAD_PIXELS = 0.02


def example_scenes() -> list[Path]:
    return sorted(examples_dir().glob("*.toml"))


def render_example(renderer, path: Path) -> tuple[np.ndarray, float]:
    scene = load_scene(path)
    result = renderer.render(scene, size=SIZE, samples=1)
    # "auto" (the default) lifts fig07's dim parts by 12 stops, below the float16 references'
    # resolution: those scenes are compared at 0 EV
    exposure = scene.image.exposure
    return result.image, 0.0 if exposure == "auto" else exposure


@pytest.mark.parametrize("path", example_scenes(), ids=lambda p: p.stem)
def test_example_matches_reference(gl, path):
    image, exposure = render_example(gl, path)
    assert np.all(np.isfinite(image))
    assert image.max() > 0, "the example renders black"
    ref_file = REFERENCE_DIR / f"{path.stem}.npz"
    assert ref_file.exists(), f"no reference for {path.stem}: run tests/make_references.py"
    want = np.load(ref_file)["image"].astype(np.float32)
    compare_images(
        f"example-{path.stem}",
        tone_map(image, exposure),
        tone_map(want, exposure),
        DISPLAY_ATOL,
        MAX_BAD_PIXELS,
    )
