"""The per-frame plan: what each object of a frame needs and which path it takes.

A frame is planned before anything is dispatched (:meth:`Renderer.render`): for each object
its GPU buffers, its uniforms (position relative to the camera, motion, retarded-time
settings), the constants its programs are specialised on, and its path:

- ``unseen``: no light it emitted reaches the camera at this t̂ (a warning; nothing drawn);
- ``culled``: every point it can show lies beyond one edge of the image (object view
  culling, :func:`terrell.physics.projection.spheres_outside_view`); nothing dispatched;
- ``direct``: camera and object at rest, drawn with the ordinary perspective in the vertex
  stage, without the compute stages;
- otherwise the compute stages (:mod:`~terrell.rasterizer.compute_pass`) and the split's
  draws, shaded in the draws or in the deferred pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .gpu_mesh import GPUMesh

__all__ = ["ObjectPlan"]


@dataclass
class ObjectPlan:
    """One object's part of a frame.

    Attributes
    ----------
    index : int
        The object's index in the scene.
    obj : SceneObject
    gpu : GPUMesh
        The buffers of its mesh for this object (objects sharing a mesh get their own).
    uniforms : dict
        Its uniforms (``MovingObjects.uniforms`` and the view caps); empty when unseen.
    motion : dict
        The constants every stage is specialised on (motion, spin and solver kinds, a camera
        at rest).
    direct : bool
        The direct path (camera and object at rest).
    unseen, culled : bool
        Nothing dispatched (see the module docstring).
    moving : bool
        Its retarded times are solved (motion kind != 0): its counters are read.
    counter_slot : int
        Its slot in the frame's retarded-time counters.
    """

    index: int
    obj: object
    gpu: GPUMesh
    uniforms: dict = field(default_factory=dict)
    motion: dict = field(default_factory=dict)
    direct: bool = False
    unseen: bool = False
    culled: bool = False
    moving: bool = False
    counter_slot: int = -1

    @property
    def computes(self) -> bool:
        """It runs the compute stages this frame."""
        return not (self.unseen or self.culled or self.direct)

    @property
    def draws(self) -> bool:
        """It is drawn this frame."""
        return not (self.unseen or self.culled)
