"""Regenerate the stored reference images of the example scenes (tests/references/*.npz).

Run after a deliberate change to the rendering, look at the PNGs it writes next to the .npz
files' names in test-output/references/, and commit the .npz files:

    .venv/bin/python tests/make_references.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_examples import REFERENCE_DIR, SIZE, example_scenes, render_example  # noqa: E402

from terrell.image import write_image  # noqa: E402
from terrell.rasterizer import Renderer  # noqa: E402


def main() -> None:
    renderer = Renderer()
    preview = Path(__file__).resolve().parent.parent / "test-output" / "references"
    preview.mkdir(parents=True, exist_ok=True)
    REFERENCE_DIR.mkdir(exist_ok=True)
    for path in example_scenes():
        image, exposure = render_example(renderer, path)
        np.savez_compressed(REFERENCE_DIR / f"{path.stem}.npz", image=image.astype(np.float16))
        write_image(preview / f"{path.stem}.png", image, exposure_ev=exposure)
        print(f"{path.stem}: {SIZE[0]}x{SIZE[1]}")
    renderer.release()


if __name__ == "__main__":
    main()
