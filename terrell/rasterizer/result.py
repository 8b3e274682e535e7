"""What a frame returns: the image, its camera and per-object statistics."""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from ..physics.projection import FrameCamera
from .moving import RetardedStats

__all__ = ["ObjectStats", "RenderResult"]


@dataclass
class ObjectStats:
    """What the GPU did for one object in one frame.

    Attributes
    ----------
    name : str
        The object's name (``SceneObject.name``).
    triangles : int
        Triangles of its mesh.
    primitives : int
        Triangles rasterized after tessellation and view culling (GL_PRIMITIVES_GENERATED).
    retarded : RetardedStats or None
        For a moving object, the retarded-time work: solver, initial guess, vertices, mean
        and largest iterations per vertex, vertices that did not converge (not drawn).
    """

    name: str
    triangles: int
    primitives: int  # triangles rasterized after tessellation (GL_PRIMITIVES_GENERATED)
    retarded: RetardedStats | None = None  # moving objects: the retarded-time work
    visible: bool = True  # some sample of it passed the depth test (an occlusion query)


@dataclass
class RenderResult:
    """A rendered frame.

    Attributes
    ----------
    image : (height, width, 3) float32
        Linear scene-referred RGB (radiance unit: the 6500 K blackbody's luminance).
    camera : FrameCamera
        The frame's camera: position, velocity, orientation, image size and time t̂.
    tessellation : str
        The mode the frame was drawn with: ``"adaptive"``, ``"outline"`` or ``"off"``.
    objects : list of ObjectStats
        One per scene object, in scene order.
    object_ids, triangle_ids : (height, width) int32 or None
        With ``render(..., ids=True)``: the object index and the mesh triangle seen at each
        pixel centre, -1 for none. None otherwise.
    exposure : float or "auto"
        The scene's ``image.exposure`` (EV stops), used when the frame is written as an 8-bit
        image (:func:`terrell.write_image`) or shown inline (``_repr_png_``).
    background : tuple of 3 float
        The scene's ``image.background`` (left out of the auto exposure's key).
    texture : moderngl.Texture or None
        ``render(..., read=False)``: the image left on the GPU (``image`` is None), a
        (width, height) RGBA float32 texture, bottom row first, valid until the renderer's
        next frame.
    """

    image: np.ndarray | None
    camera: FrameCamera
    tessellation: str
    objects: list[ObjectStats] = field(default_factory=list)
    object_ids: np.ndarray | None = None
    triangle_ids: np.ndarray | None = None
    exposure: float | str = "auto"
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)
    texture: moderngl.Texture | None = None

    def __repr__(self) -> str:
        w, h = self.camera.width, self.camera.height
        return (
            f"RenderResult({w}x{h}, t={self.camera.time:g}, tessellation={self.tessellation!r}, "
            f"objects={len(self.objects)}, triangles={self.triangles}, "
            f"primitives={self.primitives})"
        )

    def _repr_png_(self) -> bytes:
        """The tone-mapped sRGB PNG of the frame (Jupyter shows it inline)."""
        import io

        from ..image import write_image

        buffer = io.BytesIO()
        write_image(buffer, self.image, self.exposure, format="png", background=self.background)
        return buffer.getvalue()

    @property
    def primitives(self) -> int:
        """Triangles rasterized after tessellation, summed over the objects."""
        return sum(o.primitives for o in self.objects)

    @property
    def triangles(self) -> int:
        """Mesh triangles, summed over the objects."""
        return sum(o.triangles for o in self.objects)
