"""The viewer's heads-up display and help page: text lines, drawn by Pillow (no GL here).

Pillow's built-in font has no Greek letters, so the HUD spells them (beta, gamma, tau).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .controls import BINDINGS, EFFECT_SWITCHES, THROTTLE_STEPS, Pilot

__all__ = ["HudStats", "hud_lines", "help_lines", "draw_text", "format_beta"]

_FONT_SIZE = 12
_PAD = 4
_BACKGROUND = (0, 0, 0, 150)
_INK = (235, 235, 235, 255)


@dataclass
class HudStats:
    """What the last frames measured (for the HUD)."""

    fps: float = 0.0
    render_size: tuple[int, int] = (0, 0)
    full_size: tuple[int, int] = (0, 0)
    primitives: int = 0
    still: bool = False


def format_beta(rapidity: float) -> str:
    """β = tanh φ to the digits that matter: ``0.9950`` or, close to 1, ``1 - 4.12e-09``."""
    if rapidity < 3.8:  # β < 0.999
        return f"{math.tanh(rapidity):.6f}"
    return f"1 - {2.0 / (math.exp(2.0 * rapidity) + 1.0):.3g}"  # 1 − tanh φ, no cancellation


def hud_lines(pilot: Pilot, stats: HudStats, scene=None, renderer=None) -> list[str]:
    """The HUD's lines for the pilot's state and the frame statistics."""
    f = pilot.flight
    mode = (
        "replay" if pilot.replay is not None else f"throttle {pilot.throttle:+d}/{THROTTLE_STEPS}"
    )
    thrust = f"{pilot.thrust:+.3g} c per unit tau" if pilot.replay is None else "recorded path"
    rate = f"x{pilot.time_rate:g}" + ("  PAUSED" if pilot.paused else "")
    w, h = stats.render_size
    fw, fh = stats.full_size
    res = f"{w}x{h}" + ("" if (w, h) == (fw, fh) else f" of {fw}x{fh}")
    if pilot.dynamic_resolution:
        res += "  dynamic" + ("  (still: full)" if stats.still else "")
    lines = [
        f"beta (v/c)  {format_beta(f.rapidity)}   gamma {f.gamma:.6g}",
        f"{mode}   thrust {thrust}",
        f"world time t  {f.time:.4f}   proper time tau  {f.proper_time:.4f}",
        f"time rate {rate}",
        f"fps {stats.fps:.1f}   render {res}",
        f"triangles drawn {stats.primitives}",
        f"tessellation {pilot.tessellation}   wireframe {'on' if pilot.wireframe else 'off'}"
        f"   exposure {pilot.exposure:+.1f} EV",
    ]
    if EFFECT_SWITCHES and scene is not None:
        lines.append(
            "effects: "
            + "  ".join(
                f"{s.name} {'on' if s.get(scene, renderer) else 'off'}" for s in EFFECT_SWITCHES
            )
        )
    lines.append("H: keys")
    return lines


def help_lines() -> list[str]:
    """The key bindings, one per line."""
    lines = ["keys (mouse drag: look around)"]
    for key, _, text in BINDINGS:
        lines.append(f"{key.replace('NUMBER_', '').replace('_', ' ').lower():>13}  {text}")
    for switch in EFFECT_SWITCHES:
        lines.append(f"{switch.key.replace('NUMBER_', ''):>13}  {switch.name} on / off")
    return lines


@cache
def _font() -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=_FONT_SIZE)
    except TypeError:  # Pillow < 10.1: the bitmap font, one size
        return ImageFont.load_default()


def draw_text(lines: list[str]) -> np.ndarray:
    """The lines drawn white on translucent black: ``(h, w, 4) uint8`` RGBA, top row first."""
    font = _font()
    draw = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
    boxes = [draw.textbbox((0, 0), line or " ", font=font) for line in lines]
    step = max(b[3] for b in boxes) + 2
    width = max(b[2] for b in boxes) + 2 * _PAD
    image = Image.new("RGBA", (width, step * len(lines) + 2 * _PAD), _BACKGROUND)
    draw = ImageDraw.Draw(image)
    for i, line in enumerate(lines):
        draw.text((_PAD, _PAD + i * step), line, font=font, fill=_INK)
    return np.asarray(image, dtype=np.uint8)
