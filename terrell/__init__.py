"""terrell: what the world looks like near the speed of light.

Special-relativistic rendering by GPU rasterization with adaptive tessellation
(Yamashita, *Special Relativistic Computer Graphics for Fast Moving Viewpoint and Objects*).
Units: c = 1; 4-vectors are (t, x, y, z) with metric (+, -, -, -).

The high-level API::

    scene = terrell.load_scene("examples/fig09_sphere_grid.toml")
    image = terrell.render(scene)              # (height, width, 3) float32 linear RGB
    terrell.write_image("out.png", image)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

__version__ = "0.1.0"

if TYPE_CHECKING:
    import numpy as np

    from .render import Renderer
    from .scene import Scene

__all__ = ["__version__", "load_scene", "render", "write_image", "Renderer", "Scene"]

_default_renderer: Renderer | None = None


def load_scene(path) -> Scene:
    """Load and validate a TOML scene file (see docs/scene-format.md).

    Raises
    ------
    terrell.errors.SceneError
        With a one-line message naming the file, the field and the reason.
    """
    from .scene import load_scene as _load

    return _load(path)


def render(scene: Scene, **options) -> np.ndarray:
    """Render one frame of ``scene`` with a shared headless renderer.

    Parameters
    ----------
    scene : Scene
    **options
        ``time``, ``size`` ((width, height)), ``tessellation``, ``wireframe``, ``samples``:
        see :meth:`terrell.render.Renderer.render`.

    Returns
    -------
    (height, width, 3) float32
        Linear scene-referred RGB; the radiance unit is the luminance of a 6500 K blackbody.
    """
    global _default_renderer
    if _default_renderer is None:
        from .render import Renderer as _Renderer

        _default_renderer = _Renderer()
    return _default_renderer.render(scene, **options).image


def write_image(path, image: np.ndarray, exposure_ev: float = 0.0) -> None:
    """Write ``.npy`` (linear float32) or tone-mapped ``.png``/``.jpg`` (see docs/colour.md)."""
    from .image import write_image as _write

    _write(path, image, exposure_ev=exposure_ev)


def __getattr__(name: str):
    if name == "Renderer":
        from .render import Renderer as _Renderer

        return _Renderer
    if name == "Scene":
        from .scene import Scene as _Scene

        return _Scene
    raise AttributeError(f"module 'terrell' has no attribute {name!r}")
