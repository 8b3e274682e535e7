"""The "measured" and "classical" views of a scene as static scenes (docs/appearance.md).

Both views have no light-travel time, so what they show at the frame's instant is a set of
meshes at rest in one frame, seen by a camera at rest there: :func:`view_scene` builds that
scene (every vertex placed by :mod:`terrell.physics.effects`), and the renderer draws it with
its ordinary perspective path (camera and objects at rest: eq 3-7 reduce to it exactly).
"""

from __future__ import annotations

import numpy as np

from ..physics.effects import classical_positions, measured_positions, simultaneous_times
from ..physics.shading import object_frame_vectors
from .appearance import Effects
from .framing import frame_camera
from .meshes import Mesh
from .model import Camera, Scene, SceneObject

__all__ = ["ViewMeshes", "lighting_rotation", "view_scene"]


def _static_object(
    obj: SceneObject, positions: np.ndarray, normals: np.ndarray
) -> tuple[SceneObject, np.ndarray]:
    """The object at rest at ``positions`` (its mesh relative to their mean), and that mean."""
    origin = positions.mean(axis=0)  # keeps the float32 mesh offsets small
    m = obj.mesh
    mesh = Mesh(positions - origin, normals, m.triangles, m.name, m.colors, m.uvs, m.texture)
    return _placed(obj, mesh, origin), origin


def _placed(obj: SceneObject, mesh: Mesh, position: np.ndarray) -> SceneObject:
    return SceneObject(
        mesh=mesh, position=position, material=obj.material, name=obj.name, size=obj.size
    )


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation by the smallest angle taking unit ``a`` to unit ``b`` (3 x 3)."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(a @ b)
    if s < 1e-12:
        if c > 0.0:
            return np.eye(3)
        perp = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])  # half a turn about it
        perp /= np.linalg.norm(perp)
        return 2.0 * np.outer(perp, perp) - np.eye(3)
    k = axis / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def lighting_rotation(lights, velocity: np.ndarray) -> np.ndarray:
    """The rotation Q applied to the rest normals of an object moving with ``velocity`` (world
    frame) in the measured view, so that world-frame lights light it as they do in its rest
    frame (docs/appearance.md): Q takes the intensity-weighted mean to-light vector in the
    object's rest frame (each light's direction aberrated by ``velocity``) to the same mean
    in the world. The identity at rest; exact (N·L unchanged) for one light.
    """
    v = np.asarray(velocity, dtype=np.float64)
    if not lights or float(np.linalg.norm(v)) < 1e-15:
        return np.eye(3)
    directions = np.array([np.asarray(light.direction, np.float64) for light in lights])
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    weights = np.array([float(light.intensity) for light in lights]) + 1e-300
    _, to_light_obj, _ = object_frame_vectors(np.array([[0.0, 0.0, -1.0]]), v, directions)
    a = weights @ to_light_obj[0]
    b = weights @ -directions
    if np.linalg.norm(a) < 1e-12 or np.linalg.norm(b) < 1e-12:
        return np.eye(3)
    return _rotation_between(a / np.linalg.norm(a), b / np.linalg.norm(b))


class ViewMeshes:
    """The static meshes of uniformly moving, non-spinning objects, kept from frame to frame.

    Such an object's shape in the measured view depends only on its velocity relative to the
    camera (the contraction), its orientation and the lights (its shading normals), and in the
    classical view only on its orientation: while those are unchanged, every vertex moves
    with one velocity, and a frame reuses the mesh built first (and its GPU buffers), placed
    by one reference point, the object's origin. :meth:`end_frame` drops the meshes that a
    frame did not use.
    """

    def __init__(self) -> None:
        # key -> (source mesh, static mesh, static mesh position - reference point)
        self._meshes: dict[tuple, tuple[Mesh, Mesh, np.ndarray]] = {}
        self._used: set[tuple] = set()
        self.builds = 0  # meshes built (a cached frame builds none)

    def get(self, key: tuple, source: Mesh):
        entry = self._meshes.get(key)
        if entry is None or entry[0] is not source:
            return None
        self._used.add(key)
        return entry[1], entry[2]

    def put(self, key: tuple, source: Mesh, mesh: Mesh, offset: np.ndarray) -> None:
        self._meshes[key] = (source, mesh, offset)
        self._used.add(key)
        self.builds += 1

    def meshes(self) -> set[Mesh]:
        """The static meshes held."""
        return {entry[1] for entry in self._meshes.values()}

    def end_frame(self) -> list[Mesh]:
        """Forget the meshes the frame did not use; return them (to release their buffers)."""
        dropped = [self._meshes.pop(k)[1] for k in list(self._meshes) if k not in self._used]
        self._used = set()
        return dropped


def _key_vector(v: np.ndarray) -> tuple[float, ...]:
    return tuple(float(x) for x in np.asarray(v, dtype=np.float64).ravel())


def view_scene(scene: Scene, time: float | None = None, meshes: ViewMeshes | None = None) -> Scene:
    """The static scene that the ``scene.effects.view`` of ``scene`` shows at t̂.

    ``"measured"``: the camera at the origin of its rest frame, at rest, every vertex at its
    camera-frame position simultaneous with the camera (Lorentz-contracted); each surface is
    shaded as it is lit in its own rest frame: its rest-frame normals (not those of the
    contracted shape), turned by :func:`lighting_rotation` for an object moving in the world.
    ``"classical"``: the camera at f(t̂), every vertex at its Galilean position at t̂
    (:func:`terrell.physics.effects.classical_positions`). Materials, lights and image
    settings are kept; the camera keeps its orientation and field of view at t̂.

    Parameters
    ----------
    scene : Scene
        With ``effects.view`` "measured" or "classical".
    time : float, optional
        t̂ (default ``scene.camera.time``).
    meshes : ViewMeshes, optional
        Meshes of earlier frames to reuse (and keep) for uniformly moving objects that do not
        spin; None: every mesh built anew.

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
    lights_key = tuple(
        (_key_vector(light.direction), float(light.intensity)) for light in scene.lights
    )
    objects = []
    for obj in scene.objects:
        rigid = bool(
            getattr(obj.motion, "is_uniform", False) and getattr(obj.spin, "is_fixed", False)
        )
        key = None
        if rigid and meshes is not None:
            rotation = obj.spin.rotation(0.0)
            key = (view, id(obj.mesh), _key_vector(obj.motion.velocity(0.0)), _key_vector(rotation))
            if view == "measured":
                key += (_key_vector(cam.velocity), lights_key)
            cached = meshes.get(key, obj.mesh)
            if cached is not None:
                mesh, offset = cached
                reference = _view_positions(view, np.zeros((1, 3)), obj, cam)[0]
                objects.append(_placed(obj, mesh, reference + offset))
                continue
        P = np.asarray(obj.mesh.positions, dtype=np.float64)
        positions = _view_positions(view, P, obj, cam)
        static, origin = _static_object(obj, positions, _view_normals(view, obj, cam, scene))
        if key is not None:
            reference = _view_positions(view, np.zeros((1, 3)), obj, cam)[0]
            meshes.put(key, obj.mesh, static.mesh, origin - reference)
        objects.append(static)
    camera = Camera.uniform(
        position=(0.0, 0.0, 0.0),
        forward=tuple(cam.forward),
        up=tuple(cam.up),
        fov_y=cam.fov_y,
        near=cam.near,
    )
    return scene.replace(camera=camera, objects=objects, effects=Effects(), path=scene.path)


def _view_positions(view: str, P: np.ndarray, obj: SceneObject, cam) -> np.ndarray:
    """Positions relative to the camera of object-frame points ``P`` in the view."""
    if view == "classical":
        return classical_positions(P, obj.motion, obj.spin, cam.time) - cam.position
    return measured_positions(P, obj.motion, obj.spin, cam.position, cam.velocity, cam.time)


def _view_normals(view: str, obj: SceneObject, cam, scene: Scene) -> np.ndarray:
    """The static mesh's vertex normals: the rest normals turned by the object's orientation
    (at t̂ in the classical view; at each vertex's simultaneous time in the measured view,
    then by :func:`lighting_rotation` of the object's velocity there)."""
    P = np.asarray(obj.mesh.positions, dtype=np.float64)
    N = np.asarray(obj.mesh.normals, dtype=np.float64)
    if view == "classical":
        rotation = np.asarray(obj.spin.rotation(cam.time), dtype=np.float64).reshape(3, 3)
        return N @ rotation.T
    t = simultaneous_times(P, obj.motion, obj.spin, cam.position, cam.velocity, cam.time)
    rotation = np.asarray(obj.spin.rotation(obj.motion.proper_time(t)), np.float64)
    world_normals = (rotation.reshape(-1, 3, 3) @ N[:, :, None])[:, :, 0]
    t_origin = simultaneous_times(
        np.zeros((1, 3)), obj.motion, obj.spin, cam.position, cam.velocity, cam.time
    )
    velocity = np.asarray(obj.motion.velocity(float(t_origin[0])), dtype=np.float64)
    return world_normals @ lighting_rotation(scene.lights, velocity).T
