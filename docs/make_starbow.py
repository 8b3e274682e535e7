"""Render docs/images/starbow.png (the star field of examples/starbow.toml at rest, and at
0.9c looking ahead and behind) and docs/images/sky_map.png (a latitude-longitude grid map at
rest and at 0.9c). Run: .venv/bin/python docs/make_starbow.py"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from terrell.image import auto_exposure, srgb_encode, to_uint8, tone_map
from terrell.rasterizer import Renderer
from terrell.scene import Camera, SceneObject, Sky, load_scene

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
    out = ROOT / "docs" / "images" / "starbow.png"
    Image.fromarray(np.concatenate(panels, axis=1)).save(out)
    print(out)
    out = ROOT / "docs" / "images" / "sky_map.png"
    Image.fromarray(map_panels(renderer, base)).save(out)
    renderer.release()
    print(out)


def grid_map(height: int = 512) -> np.ndarray:
    """An equirectangular test sky: blue above the horizon, brown below, a bright band along
    it and a white line every 15 degrees of latitude and longitude (linear RGB)."""
    v, u = np.mgrid[0:height, 0 : 2 * height]
    lat = 90.0 - (v + 0.5) / height * 180.0
    lon = (u + 0.5) / (2 * height) * 360.0 - 180.0
    rgb = np.where((lat > 0)[..., None], [0.05, 0.08, 0.15], [0.06, 0.04, 0.02])
    rgb[(np.abs(lon % 15.0) < 0.6) | (np.abs(lat % 15.0) < 0.6)] = 0.8
    rgb = rgb + np.exp(-((lat / 6.0) ** 2))[..., None] * np.array([0.6, 0.51, 0.36])
    return rgb.astype(np.float32)


def map_panels(renderer: Renderer, base) -> np.ndarray:
    """The grid sky and a cube at rest, seen at rest and flying along -z at 0.9c, looking
    45 degrees to the right of the motion."""
    scene = base.replace(
        sky=Sky(map_image=grid_map(), stars=True, star_count=3000),
        objects=[SceneObject.builtin("cube", position=(2.0, 0.0, -2.0))],
    )
    panels = []
    for label, beta in (("at rest", 0.0), ("0.9c along -z", -0.9)):
        camera = Camera.uniform(
            velocity=(0.0, 0.0, beta), forward=(0.7071, 0.0, -0.7071), fov_y=90.0
        )
        image = renderer.render(scene.replace(camera=camera), size=(480, 270)).image
        rgb = to_uint8(srgb_encode(tone_map(image, auto_exposure(image))))
        picture = Image.fromarray(rgb)
        ImageDraw.Draw(picture).text(
            (6, 6), label + ", looking 45 deg right of -z", fill=(255, 255, 160)
        )
        panels.append(np.asarray(picture))
    return np.concatenate(panels, axis=1)


if __name__ == "__main__":
    main()
