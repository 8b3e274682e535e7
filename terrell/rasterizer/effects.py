"""Effect switches on the GPU (docs/appearance.md): shader defines for the colour switches,
and the measured/classical views drawn as the static scenes of :mod:`terrell.scene.views`."""

from __future__ import annotations

import dataclasses
import weakref

from ..scene.appearance import Effects
from ..scene.framing import frame_camera
from ..scene.views import ViewMeshes, view_scene

__all__ = ["effect_defines", "render_view", "view_meshes"]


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


#: Per renderer: the static meshes of the measured/classical views kept between frames.
_VIEW_MESHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def view_meshes(renderer) -> ViewMeshes:
    """The :class:`terrell.scene.views.ViewMeshes` that ``renderer``'s views reuse."""
    meshes = _VIEW_MESHES.get(renderer)
    if meshes is None:
        meshes = _VIEW_MESHES[renderer] = ViewMeshes()
    return meshes


def render_view(renderer, scene, time: float | None = None, size=None, **options):
    """Render the measured or classical view of ``scene`` at t̂ (``Renderer.render`` calls
    this when ``scene.effects.view`` is not "seen").

    The static scene of :func:`terrell.scene.views.view_scene` is rendered (camera and
    objects at rest: plain perspective, rest-frame colours). The static meshes of uniformly
    moving objects that do not spin are kept with their GPU buffers while their contraction
    (velocity relative to the camera), orientation and the lights stay the same
    (:class:`~terrell.scene.views.ViewMeshes`: such an object costs one build); the others'
    buffers are released after the frame. The result's ``camera`` is the scene's own at t̂.
    The sky of the measured view is drawn at the directions contracted along the camera's
    velocity (docs/sky.md), that of the classical view at rest.
    """
    meshes = view_meshes(renderer)
    static = view_scene(scene, time, meshes)
    cam = frame_camera(scene, time, size)
    if scene.effects.view == "measured":  # the sky's directions contracted (rasterizer/sky.py)
        renderer.sky.measured_velocity = cam.velocity
    try:
        result = renderer.render(static, time=0.0, size=size, **options)
    finally:
        renderer.sky.measured_velocity = None
        kept = meshes.meshes()
        for obj in static.objects:
            if obj.mesh not in kept:
                renderer.forget_mesh(obj.mesh)
        for mesh in meshes.end_frame():
            renderer.forget_mesh(mesh)
    return dataclasses.replace(result, camera=cam)
