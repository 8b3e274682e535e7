"""The "measured" and "classical" views of a scene as static scenes (docs/appearance.md).

Both views have no light-travel time, so what they show at the frame's instant is a set of
meshes at rest in one frame, seen by a camera at rest there: :func:`view_scene` builds that
scene (every vertex placed by :mod:`terrell.physics.effects`), and the renderer draws it with
its ordinary perspective path (camera and objects at rest: eq 3-7 reduce to it exactly).
"""

from __future__ import annotations

import numpy as np

from ..physics.effects import classical_positions, measured_positions, simultaneous_times
from ..physics.motion import vertex_velocities
from .appearance import Effects
from .framing import frame_camera
from .meshes import Mesh
from .model import Camera, Scene, SceneObject

__all__ = ["camera_frame_velocity", "view_scene"]


def camera_frame_velocity(velocity: np.ndarray, camera_velocity: np.ndarray) -> np.ndarray:
    """Velocities ``(n, 3)`` (world frame) as seen in the frame moving with ``camera_velocity``
    (relativistic velocity addition): u∥ = (v∥ − β)/(1 − β·v), u⊥ = v⊥/(γ(1 − β·v))."""
    v = np.asarray(velocity, dtype=np.float64)
    beta = np.asarray(camera_velocity, dtype=np.float64)
    b = float(np.linalg.norm(beta))
    if b == 0.0:
        return v.copy()
    n = beta / b
    gamma = 1.0 / np.sqrt((1.0 - b) * (1.0 + b))
    v_par = (v @ n)[:, None] * n
    denominator = (1.0 - v @ beta)[:, None]
    return ((v_par - beta) + (v - v_par) / gamma) / denominator


def _contracted_normals(normals: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Normals of a shape contracted by 1/γ along each ``velocity`` (rows): the inverse
    transpose of the contraction, N + (γ − 1)(n·N) n, normalised."""
    speed = np.linalg.norm(velocity, axis=1, keepdims=True)
    n = np.divide(velocity, speed, out=np.zeros_like(velocity), where=speed > 0.0)
    gamma = 1.0 / np.sqrt(np.maximum((1.0 - speed) * (1.0 + speed), 1e-300))
    out = normals + (gamma - 1.0) * np.sum(n * normals, axis=1, keepdims=True) * n
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _static_object(obj: SceneObject, positions: np.ndarray, normals: np.ndarray) -> SceneObject:
    origin = positions.mean(axis=0)  # keeps the float32 mesh offsets small
    m = obj.mesh
    mesh = Mesh(positions - origin, normals, m.triangles, m.name, m.colors, m.uvs, m.texture)
    return SceneObject(
        mesh=mesh, position=origin, material=obj.material, name=obj.name, size=obj.size
    )


def view_scene(scene: Scene, time: float | None = None) -> Scene:
    """The static scene that the ``scene.effects.view`` of ``scene`` shows at t̂.

    ``"measured"``: the camera at the origin of its rest frame, at rest, every vertex at its
    camera-frame position simultaneous with the camera (Lorentz-contracted; normals of the
    contracted shape). ``"classical"``: the camera at f(t̂), every vertex at its Galilean
    position at t̂ (:func:`terrell.physics.effects.classical_positions`). Materials, lights and
    image settings are kept; the camera keeps its orientation and field of view at t̂.

    Parameters
    ----------
    scene : Scene
        With ``effects.view`` "measured" or "classical".
    time : float, optional
        t̂ (default ``scene.camera.time``).

    Returns
    -------
    Scene
        Every object and the camera at rest, ``effects`` the default; render it at its
        camera's time.
    """
    view = scene.effects.view
    if view not in ("measured", "classical"):
        raise ValueError(f"view_scene: expected a measured or classical view, got {view!r}")
    cam = frame_camera(scene, time)
    objects = []
    for obj in scene.objects:
        P = np.asarray(obj.mesh.positions, dtype=np.float64)
        N = np.asarray(obj.mesh.normals, dtype=np.float64)
        if view == "classical":
            positions = classical_positions(P, obj.motion, obj.spin, cam.time) - cam.position
            rotation = np.asarray(obj.spin.rotation(cam.time), dtype=np.float64).reshape(3, 3)
            normals = N @ rotation.T
        else:
            args = (obj.motion, obj.spin, cam.position, cam.velocity, cam.time)
            positions = measured_positions(P, *args)
            t = simultaneous_times(P, *args)
            tau = obj.motion.proper_time(t)
            rotation = np.asarray(obj.spin.rotation(tau), dtype=np.float64).reshape(-1, 3, 3)
            world_normals = (rotation @ N[:, :, None])[:, :, 0]
            velocity = vertex_velocities(P, t, obj.motion, obj.spin)
            relative = camera_frame_velocity(velocity, cam.velocity)
            normals = _contracted_normals(world_normals, relative)
        objects.append(_static_object(obj, positions, normals))
    camera = Camera.uniform(
        position=(0.0, 0.0, 0.0),
        forward=tuple(cam.forward),
        up=tuple(cam.up),
        fov_y=cam.fov_y,
        near=cam.near,
    )
    return scene.replace(camera=camera, objects=objects, effects=Effects(), path=scene.path)
