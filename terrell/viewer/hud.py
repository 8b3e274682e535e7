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

__all__ = ["HudStats", "hud_lines", "help_rows", "draw_text", "draw_table", "format_beta"]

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
    if pilot.replay is None and f.rapidity >= f.max_rapidity * (1.0 - 1e-12):
        thrust += "  (speed cap: engine cut)"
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
        f"   exposure {pilot.exposure:+.1f} EV" + (" (auto)" if pilot.auto_exposure else ""),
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


_KEY_LABELS = {"MINUS": "-", "EQUAL": "=", "LEFT_BRACKET": "[", "RIGHT_BRACKET": "]"}


def _key_label(key: str) -> str:
    return _KEY_LABELS.get(key, key.replace("NUMBER_", "").replace("_", " ").lower())


def help_rows() -> list[tuple[str, str]]:
    """The key bindings: (key, what it does) rows."""
    rows = [("mouse drag", "look around")]
    rows += [(_key_label(key), text) for key, _, text in BINDINGS]
    rows += [(_key_label(s.key), f"{s.name} on / off") for s in EFFECT_SWITCHES]
    return rows


class _GlyphAtlas:
    """Pillow's default font rasterised once, per printable ASCII character: text is then
    composed from these bitmaps by array copies (drawing each HUD line with FreeType cost
    ~8 ms on llvmpipe's busy CPUs; composing it costs well under a millisecond)."""

    def __init__(self) -> None:
        try:
            font = ImageFont.load_default(size=_FONT_SIZE)
        except TypeError:  # Pillow < 10.1: the bitmap font, one size
            font = ImageFont.load_default()
        ascent, descent = font.getmetrics() if hasattr(font, "getmetrics") else (_FONT_SIZE, 3)
        self.height = ascent + descent
        self.advance: dict[str, int] = {}
        self.glyph: dict[str, np.ndarray] = {}
        for code in range(32, 127):
            ch = chr(code)
            advance = max(1, round(font.getlength(ch)))
            width = advance + self.height // 2  # room for overhangs (italic-like tails)
            canvas = Image.new("L", (width, self.height), 0)
            ImageDraw.Draw(canvas).text((0, 0), ch, font=font, fill=255)
            self.advance[ch] = advance
            self.glyph[ch] = np.asarray(canvas, dtype=np.uint8)

    def width(self, text: str) -> int:
        return sum(self.advance.get(ch, self.advance["?"]) for ch in text)

    def draw(self, alpha: np.ndarray, x: int, y: int, text: str) -> None:
        """Write ``text`` into the coverage image ``alpha`` with its top left at (x, y)."""
        h, w = alpha.shape
        for ch in text:
            ch = ch if ch in self.glyph else "?"
            g = self.glyph[ch]
            gh, gw = min(g.shape[0], h - y), min(g.shape[1], w - x)
            if gh > 0 and gw > 0:
                region = alpha[y : y + gh, x : x + gw]
                np.maximum(region, g[:gh, :gw], out=region)
            x += self.advance[ch]


@cache
def _atlas() -> _GlyphAtlas:
    return _GlyphAtlas()


def draw_text(lines: list[str]) -> np.ndarray:
    """The lines drawn white on translucent black: ``(h, w, 4) uint8`` RGBA, top row first."""
    return draw_table([(line,) for line in lines])


def draw_table(rows: list[tuple[str, ...]], max_height: int | None = None) -> np.ndarray:
    """Rows of text cells in aligned columns, white on translucent black, ``(h, w, 4)
    uint8`` RGBA (top row first); rows that do not fit ``max_height`` pixels continue in a
    further block of columns to the right."""
    atlas = _atlas()
    step = atlas.height + 2
    per_block = len(rows)
    if max_height is not None:
        per_block = max(1, (max_height - 2 * _PAD) // step)
    blocks = [rows[i : i + per_block] for i in range(0, len(rows), per_block)]
    layout = []  # (x of each cell, rows) per block
    x = _PAD
    for block in blocks:
        n = max(len(r) for r in block)
        widths = [max(atlas.width(r[c]) if c < len(r) else 0 for r in block) for c in range(n)]
        xs = [x + sum(widths[:c]) + 2 * _PAD * c for c in range(n)]
        layout.append((xs, block))
        x = xs[-1] + widths[-1] + 4 * _PAD
    height = step * max(len(b) for b in blocks) + 2 * _PAD
    alpha = np.zeros((height, max(x - 3 * _PAD, 1)), dtype=np.uint8)
    for xs, block in layout:
        for i, row in enumerate(block):
            for cx, cell in zip(xs, row, strict=False):
                atlas.draw(alpha, cx, _PAD + i * step, cell)
    cover = alpha[..., None].astype(np.float32) / 255.0
    ink, back = np.array(_INK, np.float32), np.array(_BACKGROUND, np.float32)
    return np.rint(back + cover * (ink - back)).astype(np.uint8)
