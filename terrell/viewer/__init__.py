"""``terrell view``: fly through a scene in a window (docs/viewer.md).

The window and its events come from moderngl-window (glfw backend, the ``viewer`` extra);
the GL work is the renderer's and :mod:`terrell.rasterizer.display`'s, so this package does
not import moderngl itself. :mod:`.controls`, :mod:`.hud`, :mod:`.resolution` and
:mod:`.recording` need no GL; :mod:`.app` runs the window.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_view_arguments"]


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _frames(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def add_view_arguments(v: argparse.ArgumentParser, size_type) -> None:
    """The options of ``terrell view`` (``size_type`` parses WIDTHxHEIGHT)."""
    v.add_argument(
        "scene", type=Path, nargs="?", help="scene file (default: the --replay file's scene)"
    )
    v.add_argument(
        "--replay",
        type=Path,
        metavar="FLIGHT",
        help="fly a recorded path (or any scene's camera) without input",
    )
    v.add_argument(
        "--record",
        type=Path,
        metavar="OUT.toml",
        help="on exit, write the flight "
        "as a scene file with a keyframed camera (for terrell render/animate)",
    )
    v.add_argument(
        "--size", type=size_type, help="window size WIDTHxHEIGHT (default: the scene's image size)"
    )
    v.add_argument(
        "--fps",
        type=_positive,
        default=30.0,
        help="frame rate to hold while the view changes (default 30)",
    )
    v.add_argument(
        "--no-dynamic-resolution",
        action="store_true",
        help="always render at the window's full size",
    )
    v.add_argument(
        "--acceleration",
        type=_positive,
        default=0.5,
        help="full-throttle proper acceleration, c per unit of proper time (default 0.5)",
    )
    v.add_argument(
        "--throttle",
        type=int,
        default=0,
        choices=range(-4, 5),
        metavar="-4..4",
        help="throttle at the start (default 0)",
    )
    v.add_argument(
        "--time-rate", type=_positive, default=1.0, help="proper time per wall second (default 1)"
    )
    v.add_argument("--paused", action="store_true", help="start with time paused")
    v.add_argument("--no-hud", action="store_true", help="start with the HUD hidden")
    v.add_argument(
        "--screenshot",
        type=Path,
        metavar="PATH.png",
        help="save the last frame (with --exit-after-frames, or on quitting)",
    )
    v.add_argument(
        "--exit-after-frames",
        type=_frames,
        metavar="N",
        help="render N frames and exit; the clock then steps 1/fps of proper time per frame",
    )
    v.add_argument(
        "--state-out",
        type=Path,
        metavar="PATH.json",
        help="on exit, write the camera state and the HUD's numbers as JSON",
    )
