"""Write the example scenes' textures and floor mesh (run by hand; numpy, Pillow, trimesh).

    .venv/bin/python tools/make_example_textures.py

``terrell/examples/textures/checker.png``: a 2 x 2 checker of 64-pixel squares (tiled by the
floor's UVs); ``terrell/examples/textures/bands.png``: coloured bands for a sphere;
``terrell/examples/meshes/floor.obj``: a 80 x 30 floor, 16 x 6 quads, UVs in units of 2.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

EXAMPLES = Path(__file__).resolve().parent.parent / "terrell" / "examples"


def main() -> None:
    light, dark = (225, 225, 215), (40, 45, 60)
    checker = np.empty((128, 128, 3), dtype=np.uint8)
    checker[:] = light
    checker[:64, 64:] = dark
    checker[64:, :64] = dark
    Image.fromarray(checker).save(EXAMPLES / "textures" / "checker.png")

    colours = [(230, 57, 70), (244, 162, 97), (233, 196, 106), (42, 157, 143), (69, 123, 157)]
    bands = np.zeros((64, 256, 3), dtype=np.uint8)
    for i, c in enumerate(colours):
        bands[:, i * 256 // 5 : (i + 1) * 256 // 5] = c
    Image.fromarray(bands).save(EXAMPLES / "textures" / "bands.png")

    x = np.linspace(-50.0, 30.0, 17)
    z = np.linspace(-25.0, 5.0, 7)
    lines = ["# floor: 80 x 30 at y = 0, UVs in units of 2 (tools/make_example_textures.py)"]
    lines += [f"v {a:g} 0 {b:g}" for b in z for a in x]
    lines += [f"vt {a / 2:g} {-b / 2:g}" for b in z for a in x]
    lines.append("vn 0 1 0")
    n = len(x)
    for j in range(len(z) - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i + 1, j * n + i + 2, (j + 1) * n + i + 2, (j + 1) * n + i + 1
            lines.append(f"f {a}/{a}/1 {d}/{d}/1 {c}/{c}/1 {b}/{b}/1")
    (EXAMPLES / "meshes" / "floor.obj").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
