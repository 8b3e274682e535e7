"""Effect switches on the GPU (docs/appearance.md): shader defines for the colour switches,
and the measured/classical views drawn as the static scenes of :mod:`terrell.scene.views`."""

from __future__ import annotations

import dataclasses

from ..scene.appearance import Effects
from ..scene.framing import frame_camera
from ..scene.views import view_scene

__all__ = ["effect_defines", "render_view"]


def effect_defines(scene) -> tuple[str, ...]:
    """The shader defines of ``scene.effects`` (spectral.glsl: ``effect_ln_xyz``); none for the
    exact default."""
    effects = getattr(scene, "effects", None) or Effects()
    defines = []
    if not effects.doppler:
        defines.append("EFFECT_NO_DOPPLER")
    if not effects.searchlight:
        defines.append("EFFECT_NO_SEARCHLIGHT")
    return tuple(defines)


def render_view(renderer, scene, time: float | None = None, size=None, **options):
    """Render the measured or classical view of ``scene`` at t̂ (``Renderer.render`` calls
    this when ``scene.effects.view`` is not "seen").

    The static scene of :func:`terrell.scene.views.view_scene` is rendered (camera and
    objects at rest: plain perspective, rest-frame colours), its meshes' GPU buffers released
    afterwards (they are rebuilt each frame). The result's ``camera`` is the scene's own at t̂.
    The sky of the measured view is drawn at the directions contracted along the camera's
    velocity (docs/sky.md), that of the classical view at rest.
    """
    static = view_scene(scene, time)
    cam = frame_camera(scene, time, size)
    if scene.effects.view == "measured":  # the sky's directions contracted (rasterizer/sky.py)
        renderer.sky.measured_velocity = cam.velocity
    try:
        result = renderer.render(static, time=0.0, size=size, **options)
    finally:
        renderer.sky.measured_velocity = None
        for obj in static.objects:
            renderer.forget_mesh(obj.mesh)
    return dataclasses.replace(result, camera=cam)
