"""The example scenes at their default exposure: the table in docs/colour.md.

For each example (80x60, one sample, no wireframe): the exposure it is shown at, the median
display luminance of its object pixels (within 17 stops of the brightest percent, as
tests/test_exposure.py counts them) and the share of its object pixels shown black (sRGB
below 8 of 255), before (Reinhard at the exposure the scene files set before auto exposure)
and now. Run: .venv/bin/python benchmarks/exposure_table.py
"""

from __future__ import annotations

import numpy as np

from terrell import image as im
from terrell.demo import examples_dir
from terrell.rasterizer import Renderer
from terrell.scene import load_scene

#: The exposures the example files set before "auto" became the default (0 where unset).
EARLIER_EXPOSURE = {
    "fig03_triangle_beta099": 2.5,
    "fig10_train": 6.0,
    "fig14_train_circling": 2.0,
    "moving_camera_and_objects": 0.5,
}


def _black_share(display_rgb: np.ndarray, mask: np.ndarray) -> float:
    y = display_rgb @ im.LUMINANCE_WEIGHTS
    return float(np.mean(im.to_uint8(im.srgb_encode(y[mask])) < 8))


def main() -> None:
    renderer = Renderer()
    print("| scene | exposure | EV | median display Y | black before | black now |")
    print("|---|---|---|---|---|---|")
    for path in sorted(examples_dir().glob("*.toml")):
        scene = load_scene(path)
        res = renderer.render(scene, size=(80, 60), samples=1, ids=True, wireframe=False)
        renderer.forget_history()
        ev = im.resolve_exposure(scene.image.exposure, res.image, scene.image.background)
        now = im.tone_map(res.image, ev)
        before = im.tone_map(res.image, EARLIER_EXPOSURE.get(path.stem, 0.0), curve="reinhard")
        covered = res.object_ids >= 0
        scene_y = res.image @ im.LUMINANCE_WEIGHTS
        shown = covered & (scene_y >= im.AUTO_FLOOR * np.percentile(scene_y[covered], 99.0))
        median = float(np.median((now @ im.LUMINANCE_WEIGHTS)[shown]))
        print(
            f"| {path.stem} | {scene.image.exposure} | {ev:+.2f} | {median:.3f} | "
            f"{_black_share(before, covered):.0%} | {_black_share(now, covered):.0%} |"
        )
    renderer.release()


if __name__ == "__main__":
    main()
