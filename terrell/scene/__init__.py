"""Scenes: the data model, and the TOML scene-file loader (docs/scene-format.md).

This package knows nothing of the GPU; the renderer consumes the :class:`Scene` it produces.
"""

from ..errors import SceneError
from .appearance import Effects
from .framing import apparent_size, in_view, when_seen
from .loader import load_scene, loads_scene, scene_from_dict
from .model import (
    MAX_IMAGE_SIZE,
    MAX_TEMPERATURE,
    MSAA_SAMPLES,
    RETARDED_TIME_GUESSES,
    RETARDED_TIME_PRECISIONS,
    RETARDED_TIME_SOLVERS,
    SHADING_MODES,
    TESSELLATION_MODES,
    AnimationSettings,
    Camera,
    ImageSettings,
    Light,
    Material,
    ObjectMotion,
    RetardedTimeSettings,
    Scene,
    SceneObject,
    Spin,
    euler_rotation,
    validate_scene,
)
from .sky import Sky, read_sky_map

__all__ = [
    "SceneError",
    "Sky",
    "read_sky_map",
    "load_scene",
    "loads_scene",
    "scene_from_dict",
    "validate_scene",
    "when_seen",
    "in_view",
    "apparent_size",
    "Scene",
    "ImageSettings",
    "AnimationSettings",
    "Camera",
    "Light",
    "Material",
    "Effects",
    "SceneObject",
    "RetardedTimeSettings",
    "ObjectMotion",
    "Spin",
    "euler_rotation",
    "TESSELLATION_MODES",
    "SHADING_MODES",
    "RETARDED_TIME_SOLVERS",
    "RETARDED_TIME_GUESSES",
    "RETARDED_TIME_PRECISIONS",
    "MSAA_SAMPLES",
    "MAX_IMAGE_SIZE",
    "MAX_TEMPERATURE",
]
