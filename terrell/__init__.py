"""terrell: what the world looks like near the speed of light.

Special-relativistic rendering by GPU rasterization with adaptive tessellation
(Yamashita, *Special Relativistic Computer Graphics for Fast Moving Viewpoint and Objects*).
Units: c = 1; 4-vectors are (t, x, y, z) with metric (+, -, -, -).

The high-level API::

    scene = terrell.load_scene("examples/fig09_sphere_grid.toml")
    image = terrell.render(scene)              # (height, width, 3) float32 linear RGB
    terrell.write_image("out.png", image)
    terrell.animate(scene, "out.mp4", start=0, end=80, speed=20)  # t̂_i = 0 + 20 i / 30
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, BinaryIO

__version__ = "0.1.0"

if TYPE_CHECKING:
    import numpy as np

    from .rasterizer import Renderer, RenderResult
    from .scene import Scene

__all__ = [
    "__version__",
    "load_scene",
    "render",
    "write_image",
    "animate",
    "show_animation",
    "Renderer",
    "Scene",
]

_default_renderer: Renderer | None = None


def load_scene(path) -> Scene:
    """Load and validate a TOML scene file (see docs/scene-format.md).

    Parameters
    ----------
    path : str or os.PathLike
        The scene file. Mesh paths in it are relative to its folder.

    Returns
    -------
    Scene
        Plain data (:class:`terrell.scene.Scene`); change it freely, the renderer checks it
        again.

    Raises
    ------
    terrell.errors.SceneError
        With a one-line message naming the file, the field and the reason.
    """
    from .scene import load_scene as _load

    return _load(path)


def render(scene: Scene, **options) -> np.ndarray:
    """Render one frame of ``scene`` with a shared headless renderer.

    Works any number of times in a process; the renderer is made on the first call and kept
    (its retarded-time history makes consecutive frames of one scene cheaper).

    Parameters
    ----------
    scene : Scene
    **options
        ``time``, ``size`` ((width, height)), ``tessellation``, ``wireframe``, ``samples``:
        see :meth:`terrell.rasterizer.Renderer.render`.

    Returns
    -------
    (height, width, 3) float32
        Linear scene-referred RGB; the radiance unit is the luminance of a 6500 K blackbody.
        For the frame's statistics as well, use :meth:`terrell.rasterizer.Renderer.render`,
        which returns a :class:`~terrell.rasterizer.RenderResult`.

    Warns
    -----
    terrell.errors.SceneWarning
        The scene has no light and no emitting object, or no object (and no sky) is in view:
        the picture is black for a reason the warning names.
    """
    global _default_renderer
    if _default_renderer is None:
        from .rasterizer import Renderer as _Renderer

        _default_renderer = _Renderer()
    return _default_renderer.render(scene, **options).image


def write_image(
    path: str | os.PathLike[str] | BinaryIO,
    image: np.ndarray | RenderResult,
    exposure_ev: float | str | None = None,
    format: str | None = None,
) -> None:
    """Write ``.npy`` (linear float32) or tone-mapped ``.png``/``.jpg`` (see docs/colour.md).

    Parameters
    ----------
    path : str, PathLike or binary file object
        The format comes from the extension, or from ``format`` (needed for a file object
        without a ``name``).
    image : (h, w, 3) float array or RenderResult
        Linear RGB, or a rendered frame.
    exposure_ev : float or "auto", optional
        Exposure in EV stops for 8-bit formats. Default: the frame's scene ``image.exposure``
        for a :class:`~terrell.rasterizer.RenderResult` (so the API writes the same PNG as
        ``terrell render``), ``"auto"`` for an array (the key-value exposure of
        :func:`terrell.image.auto_exposure`).
    format : {"png", "jpeg", "npy"}, optional
    """
    from .image import write_image as _write

    background = None
    if hasattr(image, "image") and hasattr(image, "camera"):  # a RenderResult
        if exposure_ev is None:
            exposure_ev = image.exposure
        background = getattr(image, "background", None)
        image = image.image
    exposure_ev = "auto" if exposure_ev is None else exposure_ev
    _write(path, image, exposure_ev=exposure_ev, format=format, background=background)


def animate(scene, output, *, workers=1, cluster=None, address=None, **options):
    """Render an animation to ``OUT.mp4``, ``OUT.gif`` or a folder of PNGs.

    Frame i is at world time t̂_i = start + speed * i / fps. See
    :func:`terrell.animation.animate` for the options (``start``, ``end`` or ``duration``,
    ``fps``, ``speed``, ``size``, ``exposure``, ``tessellation``, ``samples``, ``linear``,
    ``renderer``); defaults come from the scene's ``[animation]`` table.

    ``workers`` (a number, or ``"auto"``: one per GPU, else one per two cores) renders the
    frames in that many worker processes, ``cluster="ray"`` on Ray actors (``address``: the
    cluster; by default a running one, else a local one): the same frames, bit for bit
    (``terrell.farm.render_animation``, docs/farm.md). A script doing this must start
    them under ``if __name__ == "__main__":`` (the workers are spawned).

    Returns
    -------
    terrell.animation.Animation
        The output path and per-frame statistics; shows as a video in a notebook.
    """
    if workers != 1 or cluster is not None:
        from .farm import render_animation

        return render_animation(
            scene, output, workers=workers, cluster=cluster, address=address, **options
        )
    from .animation import animate as _animate

    return _animate(scene, output, **options)


def show_animation(animation):
    """Display an animation (what :func:`animate` returned, or an .mp4/.gif path) inline in a
    notebook as an HTML5 video (or image), its bytes embedded."""
    from .animation import show_animation as _show

    return _show(animation)


def __getattr__(name: str):
    if name == "Renderer":
        from .rasterizer import Renderer as _Renderer

        return _Renderer
    if name == "Scene":
        from .scene import Scene as _Scene

        return _Scene
    raise AttributeError(f"module 'terrell' has no attribute {name!r}")
