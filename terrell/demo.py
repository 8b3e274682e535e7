"""The built-in demo: the paper's figures rendered from the scene files in ``examples/``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

__all__ = ["DemoFrame", "DEMO_FRAMES", "DemoVideo", "DEMO_VIDEOS", "examples_dir"]


@dataclass(frozen=True)
class DemoFrame:
    """One picture of the demo: a scene file and the settings it is rendered with."""

    output: str
    scene: str
    title: str
    tessellation: str | None = None
    wireframe: bool | None = None
    effects_panel: bool = False  # the effects panel (terrell.effects_panel) instead of a frame


def examples_dir() -> Path:
    """The folder holding the example scene files."""
    return Path(__file__).resolve().parent / "examples"


_TRIANGLE = [("000", "0"), ("033", "0.33"), ("066", "0.66"), ("099", "0.99")]

DEMO_FRAMES: tuple[DemoFrame, ...] = (
    *(
        DemoFrame(
            f"fig03_triangle_beta{b}.png",
            f"fig03_triangle_beta{b}.toml",
            f"Fig. 3: triangle crossing the view at beta = {v}, eq 10 tessellation",
            tessellation="adaptive",
            wireframe=True,
        )
        for b, v in _TRIANGLE
    ),
    *(
        DemoFrame(
            f"fig05_triangle_beta{b}.png",
            f"fig03_triangle_beta{b}.toml",
            "Fig. 5: the same, eq 11 tessellation (ignoring the lateral slide)",
            tessellation="outline",
            wireframe=True,
        )
        for b, v in _TRIANGLE
    ),
    DemoFrame("fig07_huge_cube.png", "fig07_huge_cube.toml", "Fig. 7: a huge cube passed at 0.99c"),
    DemoFrame(
        "fig08_huge_cube_wireframe.png",
        "fig07_huge_cube.toml",
        "Fig. 8: the tessellation of fig. 7",
        wireframe=True,
    ),
    DemoFrame(
        "fig09_sphere_grid.png",
        "fig09_sphere_grid.toml",
        "Fig. 9: a big sphere beside a grid pattern, passed at 0.99c",
    ),
    DemoFrame("fig10_train.png", "fig10_train.toml", "Fig. 10: the 10-car train, passed at 0.9c"),
    DemoFrame("fig10_train_at_rest.png", "fig10_train_at_rest.toml", "The same train seen at rest"),
    DemoFrame(
        "fig13_sphere_passing.png",
        "fig13_sphere_passing.toml",
        "Fig. 13: a big sphere passing a camera at rest at 0.99c, beside a floor at rest",
    ),
    DemoFrame(
        "fig14_train_circling.png",
        "fig14_train_circling.toml",
        "Fig. 14: a train circling at 0.9c: approaching cars blue, receding dark red",
    ),
    DemoFrame(
        "moving_camera_and_objects.png",
        "moving_camera_and_objects.toml",
        "Camera and objects moving together, each with its own motion",
    ),
    DemoFrame(
        "starbow.png",
        "starbow.toml",
        "A star field from a ship at 0.9c: stars crowd ahead and turn blue (docs/sky.md)",
    ),
    DemoFrame(
        "colourful_flyby.png",
        "colourful_flyby.toml",
        "RGB boxes, a checkered floor and a textured sphere passed at 0.9c",
    ),
    DemoFrame(
        "colourful_flyby_effects.png",
        "colourful_flyby.toml",
        "The same, effect by effect: classical, measured, seen without Doppler, seen",
        effects_panel=True,
    ),
)


@dataclass(frozen=True)
class DemoVideo:
    """One video of ``terrell demo --video``: a scene file animated over its ``[animation]``."""

    output: str
    scene: str
    title: str


DEMO_VIDEOS: tuple[DemoVideo, ...] = (
    DemoVideo(
        "fig07_huge_cube.mp4", "fig07_huge_cube.toml", "Fig. 7: the huge cube passed at 0.99c"
    ),
    DemoVideo(
        "fig09_sphere_grid.mp4",
        "fig09_sphere_grid.toml",
        "Fig. 9: the sphere and the grid passed at 0.99c",
    ),
    DemoVideo(
        "fig14_train_circling.mp4",
        "fig14_train_circling.toml",
        "Fig. 14: the train circling at 0.9c",
    ),
    DemoVideo(
        "moving_camera_and_objects.mp4",
        "moving_camera_and_objects.toml",
        "Camera and objects moving together",
    ),
)
