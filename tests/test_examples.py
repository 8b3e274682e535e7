"""Every example scene renders, and matches its stored reference image.

The references (tests/references/*.npz, float16 linear RGB at 80x60) were rendered by
tests/make_references.py, checked there against the scene's ray-traced reference and
inspected by eye; they catch unintended changes. The comparison is made on the **linear**
(scene-referred) radiance, per channel, relative with an absolute floor for near-black
pixels: what the tone map does is tested on its own (tests/test_image.py), since a tone-map
bug applied to both sides would be invisible here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import compare_radiance, radiance_difference

from terrell.demo import examples_dir
from terrell.image import tone_map
from terrell.scene import load_scene

REFERENCE_DIR = Path(__file__).resolve().parent / "references"
SIZE = (80, 60)

# Measured by tests/reference_margins.py (the table is in tests/README.md). Today's renders:
# p99 of the per-pixel error at most 0.46 of the tolerance (fig. 3 at 0.66c; 0.03 or less
# for 7 of the 11), pixels beyond it at most 0.15 % (fig. 3 at 0.99c, 7 silhouette pixels;
# 0 % for 9 of the 12): 2x inside MAX_BAD. Planted changes to the reference: 5 % brighter
# or darker puts 0.8-98 % of the pixels beyond the tolerance, 2x or 0.5x 3.2-98 %, R <-> B
# 3.2-98 %, an 8 x 8 block gone black 1.0-1.3 %, every pixel below 0.03 on a Reinhard
# display gone black 1.9-97 % (where 14 pixels or more are not black already): each at
# least 2.7x MAX_BAD, in every example.

#: Relative tolerance per channel and pixel (5 % brightness changes must fail).
RTOL = 0.01
#: Absolute floor per channel, in exposed units (the picture times 2**exposure, whose
#: luminance 1 is the tone map's mid-point): 1e-3 is a quarter of an 8-bit step of a
#: linear display value.
FLOOR = 1e-3
#: Share of pixels allowed beyond the tolerance: silhouette and wireframe pixels whose
#: centre lies within rounding of an edge may flip between drivers (0.3 % = 14 pixels).
MAX_BAD = 0.003


def example_scenes() -> list[Path]:
    return sorted(examples_dir().glob("*.toml"))


def render_example(renderer, path: Path) -> tuple[np.ndarray, float]:
    scene = load_scene(path)
    result = renderer.render(scene, size=SIZE, samples=1)
    # "auto" (the default) lifts fig07's dim parts by 12 stops, below the float16 references'
    # resolution: those scenes are compared at 0 EV
    exposure = scene.image.exposure
    return result.image, 0.0 if exposure == "auto" else exposure


def reference_file(path: Path) -> Path:
    return REFERENCE_DIR / f"{path.stem}.npz"


def load_reference(path: Path) -> np.ndarray:
    """The stored reference of an example scene, (h, w, 3) float64 linear RGB."""
    return np.load(reference_file(path))["image"].astype(np.float64)


def perturbations(ref: np.ndarray, exposure: float) -> dict[str, np.ndarray]:
    """Perturbed copies of a reference image (h, w, 3), each standing in for a regression."""
    out = {
        "x1.05": ref * 1.05,
        "x0.95": ref * 0.95,
        "x2": ref * 2.0,
        "x0.5": ref * 0.5,
        "R<->B": ref[..., ::-1].copy(),
    }
    # The 8 x 8 block holding the most pixels above the floor goes black.
    lit = (ref.max(axis=-1) > FLOOR * 2.0**-exposure).astype(np.int64)
    sums = np.lib.stride_tricks.sliding_window_view(lit, (8, 8)).sum(axis=(-1, -2))
    y0, x0 = np.unravel_index(np.argmax(sums), sums.shape)
    block = ref.copy()
    block[y0 : y0 + 8, x0 : x0 + 8] = 0.0
    out["8x8 black"] = block
    # The old test's blind spot: every pixel below 0.03 on the display goes black.
    dim = tone_map(ref, exposure, curve="reinhard").max(axis=-1) < 0.03
    out["dim black"] = np.where(dim[..., None], 0.0, ref)
    return out


@pytest.mark.parametrize("path", example_scenes(), ids=lambda p: p.stem)
def test_tolerance_catches_planted_changes(path):
    # The rule below fails on every perturbation of the stored reference that changes a
    # pixel by more than the floor (tests/reference_margins.py prints the margins).
    ref = load_reference(path)
    exposure = load_scene(path).image.exposure
    exposure = 0.0 if exposure == "auto" else exposure  # as render_example
    floor = FLOOR * 2.0**-exposure
    for name, changed in perturbations(ref, exposure).items():
        # Changes to fewer pixels than 2 MAX_BAD (14 px at 80 x 60) are not a region.
        if np.mean(np.abs(changed - ref).max(axis=-1) > floor) > 2 * MAX_BAD:
            bad = radiance_difference(changed, ref, RTOL, floor)["bad_fraction"]
            assert bad > 2 * MAX_BAD, f"{path.stem}: '{name}' would pass ({bad:.2%} beyond)"


def test_every_example_has_a_reference_and_every_reference_an_example():
    # An empty list of examples would turn the test below into a skip.
    names = {p.stem for p in example_scenes()}
    assert len(names) >= 11, f"examples not found in {examples_dir()}"
    assert {p.stem for p in REFERENCE_DIR.glob("*.npz")} == names


@pytest.mark.parametrize("path", example_scenes(), ids=lambda p: p.stem)
def test_example_matches_reference(gl, path):
    image, exposure = render_example(gl, path)
    assert np.all(np.isfinite(image))
    assert image.max() > 0, "the example renders black"
    assert reference_file(path).exists(), (
        f"no reference for {path.stem}: run tests/make_references.py {path.stem} --write"
    )
    compare_radiance(
        f"example-{path.stem}",
        image,
        load_reference(path),
        RTOL,
        FLOOR * 2.0**-exposure,
        MAX_BAD,
        exposure,
    )
