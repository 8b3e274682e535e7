"""Ground truth for the rasterizer: an independent relativistic ray tracer (float64).

:func:`trace` renders a scene frame by tracing, from every pixel centre, the past light ray of
the camera event through the scene with an Embree BVH (exact hits refined in float64) and
shading each hit with exact spectral integrals. It shares only :mod:`terrell.physics` and
:mod:`terrell.scene` with the rasterizer (no projection code, shaders or look-up tables).
See ``docs/accuracy.md`` for what it is used for and what it measured.
"""

from .camera import CameraRays, camera_rays, pixel_directions, world_rays
from .engine import BACKENDS, Hits, MeshIntersector
from .tracer import CHORD_TOLERANCE_PX, RayResult, ReferenceImage, object_kind, trace, trace_rays

__all__ = [
    "BACKENDS",
    "CHORD_TOLERANCE_PX",
    "CameraRays",
    "Hits",
    "MeshIntersector",
    "RayResult",
    "ReferenceImage",
    "camera_rays",
    "object_kind",
    "pixel_directions",
    "trace",
    "trace_rays",
    "world_rays",
]
