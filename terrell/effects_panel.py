"""The effects panel: one picture of a scene with its relativistic effects added one by one.

``terrell render SCENE --effects-panel OUT.png`` writes four labelled panels side by side, all
at the same instant t̂ (docs/appearance.md): classical (no relativity), measured (Lorentz
contraction, no light-travel time), seen without Doppler (adds light-travel time and
aberration: the Terrell rotation) and seen (adds the Doppler shift and the searchlight).
"""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

from .scene.appearance import Effects

__all__ = ["PANELS", "effects_panel", "write_effects_panel"]

#: (label, effects) of each panel, left to right.
PANELS: tuple[tuple[str, Effects], ...] = (
    ("classical: no relativity", Effects(view="classical")),
    ("measured: contraction", Effects(view="measured")),
    ("seen, no Doppler", Effects(doppler=False, searchlight=False)),
    ("seen", Effects()),
)
_LABEL_HEIGHT = 22
_GAP = 4


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType sizes
        return ImageFont.load_default()


def effects_panel(renderer, scene, time: float | None = None, size=None, **options):
    """Render the four panels of :data:`PANELS` and put them side by side, labelled.

    Parameters
    ----------
    renderer : terrell.rasterizer.Renderer
    scene : Scene
        Its own ``effects`` are replaced by each panel's.
    time : float, optional
        t̂ of every panel (default ``scene.camera.time``).
    size : (int, int), optional
        (width, height) of one panel (default the scene's image size).
    **options
        Further :meth:`terrell.rasterizer.Renderer.render` keywords (tessellation, samples, ...).

    Returns
    -------
    PIL.Image.Image
        RGB, 8-bit sRGB: each panel tone mapped as a PNG of the frame is, a label strip above
        it. The panels without the searchlight (classical, measured, seen without Doppler)
        show rest brightness and are exposed at 0 EV; "seen" at the scene's exposure, which
        its label states when it is not 0.
    """
    from PIL import Image, ImageDraw

    pictures = []
    exposure = scene.image.exposure
    for label, effects in PANELS:
        panel = dataclasses.replace(scene, effects=effects)
        rest_brightness = not effects.searchlight or effects.view != "seen"
        if rest_brightness and isinstance(exposure, (int, float)) and exposure != 0:
            # without the searchlight every surface has its rest brightness: the rest-frame
            # exposure (0 EV) shows it; the scene's exposure is for the exact picture
            panel = panel.replace(image=dataclasses.replace(scene.image, exposure=0.0))
        elif isinstance(exposure, (int, float)) and exposure != 0:
            label = f"{label} ({exposure:+g} EV)"
        result = renderer.render(panel, time=time, size=size, **options)
        pictures.append((label, Image.open(io.BytesIO(result._repr_png_())).convert("RGB")))
    w, h = pictures[0][1].size
    sheet = Image.new("RGB", (len(pictures) * (w + _GAP) - _GAP, h + _LABEL_HEIGHT), (24, 24, 24))
    draw = ImageDraw.Draw(sheet)
    font = _font(14)
    for i, (label, picture) in enumerate(pictures):
        x = i * (w + _GAP)
        sheet.paste(picture, (x, _LABEL_HEIGHT))
        draw.text((x + 6, 3), label, fill=(235, 235, 235), font=font)
    return sheet


def write_effects_panel(path: str | Path, renderer, scene, **kwargs) -> Path:
    """:func:`effects_panel` written to ``path`` (PNG or JPEG by its extension)."""
    path = Path(path)
    effects_panel(renderer, scene, **kwargs).save(path)
    return path
