"""Render docs/images/starbow.png: the star field of examples/starbow.toml at rest, and at
0.9c looking ahead and behind (run: .venv/bin/python docs/make_starbow.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from terrell.image import auto_exposure, srgb_encode, to_uint8, tone_map
from terrell.rasterizer import Renderer
from terrell.scene import Camera, load_scene

ROOT = Path(__file__).resolve().parent.parent
SIZE = (400, 300)


def main() -> None:
    base = load_scene(ROOT / "examples" / "starbow.toml")
    renderer = Renderer()
    panels = []
    views = [
        ("at rest, looking ahead (-z)", (0.0, 0.0, 0.0), (0.0, 0.0, -1.0)),
        ("0.9c along -z, looking ahead", (0.0, 0.0, -0.9), (0.0, 0.0, -1.0)),
        ("0.9c along -z, looking behind", (0.0, 0.0, -0.9), (0.0, 0.0, 1.0)),
    ]
    rest = None
    for i, (label, velocity, forward) in enumerate(views):
        camera = Camera.uniform(velocity=velocity, forward=forward, fov_y=base.camera.fov_y)
        image = renderer.render(base.replace(camera=camera), size=SIZE).image
        # the first two at one exposure (the picture at rest's), so that brightness compares;
        # the view behind, 40 times dimmer, at its own
        ev = auto_exposure(image, base.image.background)
        rest = ev if rest is None else rest
        if i < 2:
            ev = rest
        else:
            label += f" ({ev - rest:+.1f} EV)"
        rgb = to_uint8(srgb_encode(tone_map(image, ev)))
        picture = Image.fromarray(rgb)
        ImageDraw.Draw(picture).text((6, 6), label, fill=(255, 255, 160))
        panels.append(np.asarray(picture))
    renderer.release()
    out = ROOT / "docs" / "images" / "starbow.png"
    Image.fromarray(np.concatenate(panels, axis=1)).save(out)
    print(out)


if __name__ == "__main__":
    main()
