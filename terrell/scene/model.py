"""The scene model: plain data classes for the image, camera, lights and objects (c = 1).

These classes are both what :func:`terrell.scene.load_scene` returns and the Python API for
building scenes in code. They do little checking when constructed; call :func:`validate_scene`
(the loader does) to check a whole scene, which raises one :class:`~terrell.errors.SceneError`
naming the offending field, e.g. ``objects[1].material.diffuse``.

Frames (PAPER.md §1): positions, velocities and light directions are in the world frame, the
rest frame of the lights. The camera's ``forward`` and ``up`` are in the camera's own frame.
Object meshes are in the object frame, already scaled by the object's ``size``; the object's
``motion`` (origin trajectory g(t), PAPER.md §4) and ``spin`` (rotation R(τ) about the origin,
τ the object's proper time) place that frame in the world; ``position`` and ``rotation`` are
their values at t = 0 and τ = 0.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneError
from ..physics.motion import (
    AtRest,
    CircularOrbit,
    ConstantSpin,
    FixedOrientation,
    ObjectMotion,
    Spin,
    UniformVelocity,
    inverse_gamma_at,
    spinning_vertex_speed,
    unit_vector,
)
from ..physics.reflectance import LIGHT_SPECTRA
from ..physics.retarded import INITIAL_GUESSES, SOLVERS
from ..physics.vertex_speed import (
    orbit_plane_extent,
    orbiting_vertex_speed,
    smallest_orbit_radius,
    spinning_orbit_vertex_speed,
)
from ..physics.worldlines import (
    KeyframedMotion,
    KeyframedOrientation,
    Orientation,
    UniformMotion,
    Worldline,
)
from ..tolerances import (
    MAX_SPEED_EXCLUSIVE,
    RETARDED_TIME_DELTA,
    RETARDED_TIME_MAX_ITERATIONS,
)
from .appearance import Effects, check_color, validate_effects
from .meshes import BUILTIN_SHAPES, Mesh, builtin_mesh, load_mesh
from .ranges import (
    FOV_Y_RANGE,
    MAX_COORDINATE,
    MAX_EXPOSURE,
    MAX_LIGHTS,
    MAX_RADIANCE_SCALE,
    MAX_SHININESS,
    MIN_SIZE,
    MIN_TEMPERATURE,
    NEAR_RANGE,
    speed_problem,
)

__all__ = [
    "AnimationSettings",
    "ImageSettings",
    "Camera",
    "Light",
    "Material",
    "SceneObject",
    "RetardedTimeSettings",
    "Scene",
    "ObjectMotion",
    "Spin",
    "validate_scene",
    "validate_animation",
    "euler_rotation",
    "TESSELLATION_MODES",
    "SHADING_MODES",
    "RETARDED_TIME_SOLVERS",
    "RETARDED_TIME_GUESSES",
    "RETARDED_TIME_PRECISIONS",
    "MSAA_SAMPLES",
    "MAX_IMAGE_SIZE",
    "MAX_TEMPERATURE",
    "MIN_TEMPERATURE",
    "MAX_LIGHTS",
]

#: Values of ``image.tessellation``: paper eq 10, eq 11, or no tessellation.
TESSELLATION_MODES = ("adaptive", "outline", "off")
#: Values of ``image.shading``: per-pixel Phong (paper §4.3) or relativistic Gouraud (per vertex).
SHADING_MODES = ("phong", "gouraud")
#: Values of ``retarded_time.solver``: ``"auto"`` and the solvers of terrell.physics.retarded.
RETARDED_TIME_SOLVERS = ("auto", *SOLVERS)
#: Values of ``retarded_time.initial_guess`` (paper §4: guesses 1, 2 and 3).
RETARDED_TIME_GUESSES = tuple(INITIAL_GUESSES)
#: Values of ``retarded_time.precision``: the GPU iteration's arithmetic (motion.glsl).
RETARDED_TIME_PRECISIONS = ("single", "double")
#: Allowed MSAA sample counts (``image.samples``).
MSAA_SAMPLES = (1, 2, 4, 8)
#: Largest image width or height, in pixels.
MAX_IMAGE_SIZE = 16384
#: Largest colour temperature (kelvin) of a light or a material.
MAX_TEMPERATURE = 1.0e6
#: Tolerance on unit length (light directions) and orthonormality (object rotations).
UNIT_TOLERANCE = 1e-6
#: Tolerance (relative to the scale of the position) on ``SceneObject.position`` agreeing with
#: ``motion.position(0)``, and (absolute) on ``rotation`` agreeing with ``spin.rotation(0)``.
CONSISTENCY_TOLERANCE = 1e-9


# --------------------------------------------------------------------------------------------
# Data classes
# --------------------------------------------------------------------------------------------


@dataclass
class ImageSettings:
    """Output image and rasterization settings.

    Attributes
    ----------
    width, height : int
        Image size in pixels, 1 to 16384. Pixel row 0 is the top row.
    background : tuple of 3 float
        Linear RGB of pixels no object covers; finite, >= 0.
    tessellation : str
        ``"adaptive"`` (paper eq 10), ``"outline"`` (eq 11, ignores the lateral slide) or
        ``"off"``.
    samples : int
        MSAA samples per pixel: 1, 2, 4 or 8.
    exposure : float or "auto"
        Tone-mapping exposure in EV stops for PNG output (radiance is scaled by 2**exposure);
        ``"auto"`` (the default): the key-value exposure of each frame
        (:func:`terrell.image.auto_exposure`, docs/colour.md).
    wireframe : bool
        Overlay the tessellated triangles as lines.
    wireframe_color : tuple of 3 float
        Linear RGB of the overlay, in output units; finite, >= 0.
    max_tessellation : int or None
        Optional cap (>= 1) on tessellation factors; the renderer also clamps to the hardware
        maximum. ``None``: no user cap.
    shading : str
        ``"phong"`` (light and view vectors transformed into the object frame per pixel, paper
        §4.3) or ``"gouraud"`` (relativistic Gouraud: shaded per vertex, then interpolated;
        cheaper).
    """

    width: int = 640
    height: int = 480
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tessellation: str = "adaptive"
    samples: int = 4
    exposure: float | str = "auto"
    wireframe: bool = False
    wireframe_color: tuple[float, float, float] = (0.0, 1.0, 0.3)
    max_tessellation: int | None = None
    shading: str = "phong"


@dataclass
class AnimationSettings:
    """Defaults of ``terrell animate`` for the scene (its optional ``[animation]`` table).

    Frame i of an animation is at world time t̂_i = start + speed * i / fps, i = 0 … N−1, for
    the frames with t̂_i < end (``terrell.animation.frame_times``).

    Attributes
    ----------
    start : float or None
        World time t̂ of the first frame; None: ``camera.time``.
    end : float or None
        World time at which the animation ends (exclusive), > start; None: the length must
        be given when animating (``end`` or ``duration``).
    fps : float
        Frames per second of video, > 0.
    speed : float
        World time per second of video (units of the scene's time per second), > 0.
    """

    start: float | None = None
    end: float | None = None
    fps: float = 30.0
    speed: float = 1.0


@dataclass
class RetardedTimeSettings:
    """How the emission (retarded) time of each vertex is found (paper eq 14, 15).

    Attributes
    ----------
    solver : str
        ``"auto"`` (the fastest exact method: closed form for uniform motion, Newton
        otherwise), ``"closed-form"`` (uniform motion without spin only), ``"newton"`` or
        ``"fixed-point"`` (paper eq 14).
    initial_guess : str
        Start of the iteration: ``"current"`` (t̂, the paper's guess 1), ``"previous"`` (the
        previous frame's result, guess 2) or ``"extrapolate"`` (linear extrapolation from the
        previous two frames, guess 3).
    tolerance : float
        δ of eq 15: stop when successive times differ by less than this; > 0.
    max_iterations : int
        Iteration cap per vertex, >= 1.
    precision : str
        Arithmetic of the GPU's retarded-time iteration: ``"single"`` (float32, in delays
        and positions relative to a float64 reference per object; docs/retarded-time.md
        gives its measured accuracy) or ``"double"`` (float64 in absolute delays).
    """

    solver: str = "auto"
    initial_guess: str = "extrapolate"
    tolerance: float = RETARDED_TIME_DELTA
    max_iterations: int = RETARDED_TIME_MAX_ITERATIONS
    precision: str = "single"

    def solver_for(self, obj: SceneObject) -> str:
        """The solver to use for ``obj``: ``solver``, with ``"auto"`` resolved.

        ``"auto"`` is ``"closed-form"`` when every vertex worldline of ``obj`` is a straight
        line (uniform motion, a spin that does not turn), else ``"newton"``.
        """
        if self.solver != "auto":
            return self.solver
        return "closed-form" if _has_linear_vertices(obj) else "newton"


def _default_worldline() -> Worldline:
    return UniformMotion((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def _default_orientation() -> Orientation:
    return Orientation((0.0, 0.0, -1.0), (0.0, 1.0, 0.0))


@dataclass(eq=False)
class Camera:
    """The camera: its worldline in the world frame and its view in its own frame.

    Attributes
    ----------
    time : float
        World time t̂ of the frame to render.
    worldline : Worldline
        Camera position f(t) and velocity df/dt (units of c, |v| < 1), world frame. Default:
        at rest at the origin.
    orientation : Orientation or KeyframedOrientation
        View direction F(t) and up vector U(t) in the camera's frame. Default: forward -z,
        up +y.
    fov_y : float
        Vertical field of view in degrees, 0 < fov_y < 180.
    near : float
        Near clipping distance in the camera frame, > 0.
    """

    time: float = 0.0
    worldline: Worldline = field(default_factory=_default_worldline)
    orientation: Orientation | KeyframedOrientation = field(default_factory=_default_orientation)
    fov_y: float = 60.0
    near: float = 0.01

    @classmethod
    def uniform(
        cls,
        position: Sequence[float] = (0.0, 0.0, 0.0),
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        forward: Sequence[float] = (0.0, 0.0, -1.0),
        up: Sequence[float] = (0.0, 1.0, 0.0),
        time: float = 0.0,
        fov_y: float = 60.0,
        near: float = 0.01,
    ) -> Camera:
        """A camera in uniform motion ``f(t) = position + velocity * t``.

        Parameters
        ----------
        position : (3,) float
            Position at world time t = 0.
        velocity : (3,) float
            Constant velocity, units of c, |v| < 1.
        forward, up : (3,) float
            View direction and up vector in the camera's frame (non-zero, not parallel).
        time, fov_y, near : float
            See the class attributes.

        Raises
        ------
        SceneError
            If a vector is malformed, |v| >= 1, or forward/up are zero or parallel.
        """
        worldline = _wrap(lambda: UniformMotion(position, velocity), "camera")
        orientation = _wrap(lambda: Orientation(forward, up), "camera")
        return cls(time=time, worldline=worldline, orientation=orientation, fov_y=fov_y, near=near)

    def position_at(self, t: float | None = None) -> np.ndarray:
        """Camera position ``(3,)`` in the world frame at world time ``t`` (default: ``time``)."""
        return np.asarray(self.worldline.position(self.time if t is None else t), np.float64)

    def velocity_at(self, t: float | None = None) -> np.ndarray:
        """Camera velocity ``(3,)`` (units of c) at world time ``t`` (default: ``time``)."""
        return np.asarray(self.worldline.velocity(self.time if t is None else t), np.float64)

    def forward_at(self, t: float | None = None) -> np.ndarray:
        """Unit view direction ``(3,)`` in the camera's frame at ``t`` (default: ``time``)."""
        return np.asarray(self.orientation.forward(self.time if t is None else t), np.float64)

    def up_at(self, t: float | None = None) -> np.ndarray:
        """Unit up vector ``(3,)`` in the camera's frame at ``t`` (default: ``time``)."""
        return np.asarray(self.orientation.up(self.time if t is None else t), np.float64)


@dataclass(eq=False)
class Light:
    """A parallel (directional) light at rest in the world frame.

    Attributes
    ----------
    direction : (3,) float64
        Unit direction in which the light travels (world frame). A finite non-zero vector
        given at construction is normalised.
    temperature : float
        Blackbody colour temperature in kelvin, 0 < T <= 1e6.
    intensity : float
        Brightness multiplier, >= 0.
    spectrum : {"blackbody", "D65"}
        "blackbody" (default): the Planck spectrum at ``temperature``. "D65": CIE illuminant
        D65 at luminance ``intensity`` (``temperature`` unused), the white under which an RGB
        albedo renders as itself (docs/appearance.md).
    """

    direction: np.ndarray = field(default_factory=lambda: np.array([0.0, -1.0, 0.0]))
    temperature: float = 5800.0
    intensity: float = 1.0
    spectrum: str = "blackbody"

    def __post_init__(self) -> None:
        d = _try_array(self.direction, (3,))
        if d is not None:
            unit = unit_vector(d) if np.all(np.isfinite(d)) else None
            self.direction = d if unit is None else unit


@dataclass
class Material:
    """Surface properties of an object (Phong model with blackbody colours).

    Attributes
    ----------
    temperature : float
        Colour temperature of the surface in kelvin (its rest frame), 0 < T <= 1e6.
    ambient, diffuse, specular : float
        Phong reflection coefficients, >= 0.
    shininess : float
        Phong specular exponent, >= 0.
    emission : float
        Emission strength E >= 0: the surface emits ``E * B(lambda, temperature)`` (an RGB
        material: E times its albedo's reflection of the unit 6500 K light).
    color : (3,) float or None
        A linear sRGB albedo in [0, 1] (docs/appearance.md): the surface is RGB, upsampled to
        a reflectance spectrum, and ``temperature`` is not used. None: a blackbody colour.
    texture : str or None
        An sRGB image file whose texels (at the mesh's UVs) multiply ``color`` (white if None).
    mesh_colors : bool
        Whether a mesh's own colours (vertex colours, texture) are used when the material
        gives no ``color`` or ``texture`` (the loader sets False when ``temperature`` is
        given).
    blink_period : float
        0 (default): steady emission. > 0: the emission blinks with this period of the
        object's *proper* time: on for the first ``blink_duty`` fraction of each period,
        off for the rest.
    blink_duty : float
        Fraction of each blink period the emission is on, 0 < duty <= 1.
    """

    temperature: float = 6500.0
    ambient: float = 0.1
    diffuse: float = 0.8
    specular: float = 0.2
    shininess: float = 32.0
    emission: float = 0.0
    blink_period: float = 0.0
    blink_duty: float = 0.5
    color: tuple[float, float, float] | None = None
    texture: str | None = None
    mesh_colors: bool = True

    def emission_at(self, proper_time: float) -> float:
        """Emission strength at the object's proper time ``proper_time``.

        ``emission`` when steady (``blink_period == 0``) or in the on part of a blink period,
        else 0.
        """
        if not self.blink_period > 0.0:
            return self.emission
        phase = float(proper_time) / self.blink_period
        return self.emission if phase - math.floor(phase) < self.blink_duty else 0.0


@dataclass(eq=False)
class SceneObject:
    """A mesh placed in the world: at rest, or moving, accelerating and rotating (PAPER.md §4).

    Attributes
    ----------
    mesh : Mesh
        Geometry in the object frame, already scaled by ``size``.
    position : (3,) float64
        Object origin in the world frame at world time t = 0, ``motion.position(0)``.
    rotation : (3, 3) float64
        Proper rotation matrix taking object-frame vectors to the world frame at proper time
        τ = 0, ``spin.rotation(0)``: for an object at rest ``world = rotation @ local +
        position``.
    material : Material
        Surface properties.
    name : str
        Non-empty label (used in messages and statistics).
    shape : str or None
        The built-in shape the mesh came from, if any.
    mesh_path : str or None
        The resolved path of the mesh file the mesh came from, if any.
    size : float
        The scale (> 0) the mesh was built with: sphere radius, cube edge, or scale factor.
    motion : ObjectMotion
        Origin trajectory g(t) in the world frame (terrell.physics.motion). Default
        ``AtRest(position)``.
    spin : Spin
        Rotation R(τ) about the object origin as a function of the object's proper time τ.
        Default ``FixedOrientation(rotation)``.

    Notes
    -----
    ``position``/``motion`` and ``rotation``/``spin`` are kept consistent on construction
    (also by ``dataclasses.replace``): when ``motion`` is omitted it is ``AtRest(position)``;
    when it is given and is not ``AtRest``, ``position`` is recomputed as
    ``motion.position(0)``; when it is an ``AtRest`` at a different place than a given
    ``position``, ``position`` wins (so replacing ``position`` moves a static object). The
    same rules hold for ``spin`` (``FixedOrientation``) and ``rotation``. Assigning the
    attributes afterwards does not re-synchronise them; :func:`validate_scene` refuses a
    mismatch.
    """

    mesh: Mesh
    position: np.ndarray = None  # type: ignore[assignment]  # None: from motion, else 0
    rotation: np.ndarray = None  # type: ignore[assignment]  # None: from spin, else identity
    material: Material = field(default_factory=Material)
    name: str = ""
    shape: str | None = None
    mesh_path: str | None = None
    size: float = 1.0
    motion: ObjectMotion = None  # type: ignore[assignment]  # None: AtRest(position)
    spin: Spin = None  # type: ignore[assignment]  # None: FixedOrientation(rotation)

    def __post_init__(self) -> None:
        self._sync_motion()
        self._sync_spin()
        if not self.name:
            self.name = str(getattr(self.mesh, "name", "") or self.shape or "object")

    def _sync_motion(self) -> None:
        if self.position is None:
            p0 = _quiet_eval(getattr(self.motion, "position", None), (3,))
            self.position = np.zeros(3) if p0 is None else p0
        else:
            p = _try_array(self.position, (3,))
            if p is not None:
                self.position = p
        p = _try_array(self.position, (3,))
        if self.motion is None or isinstance(self.motion, AtRest):
            here = None if self.motion is None else _quiet_eval(self.motion.position, (3,))
            if p is not None and (here is None or not np.array_equal(here, p)):
                try:
                    self.motion = AtRest(p)
                except ValueError:  # non-finite position: validate_scene names it
                    pass
        else:
            p0 = _quiet_eval(getattr(self.motion, "position", None), (3,))
            if p0 is not None:
                self.position = p0

    def _sync_spin(self) -> None:
        if self.rotation is None:
            r0 = _quiet_eval(getattr(self.spin, "rotation", None), (3, 3))
            self.rotation = np.eye(3) if r0 is None else r0
        else:
            r = _try_array(self.rotation, (3, 3))
            if r is not None:
                self.rotation = r
        r = _try_array(self.rotation, (3, 3))
        if self.spin is None or isinstance(self.spin, FixedOrientation):
            here = None if self.spin is None else _quiet_eval(self.spin.rotation, (3, 3))
            if r is not None and (here is None or not np.array_equal(here, r)):
                try:
                    self.spin = FixedOrientation(r)
                except ValueError:  # not a rotation: validate_scene names it
                    pass
        else:
            r0 = _quiet_eval(getattr(self.spin, "rotation", None), (3, 3))
            if r0 is not None:
                self.rotation = r0

    @property
    def is_static(self) -> bool:
        """True when the object neither moves (``AtRest``) nor rotates (``FixedOrientation``)."""
        return isinstance(self.motion, AtRest) and isinstance(self.spin, FixedOrientation)

    def position_at(self, t: float) -> np.ndarray:
        """Origin position g(t) ``(3,)`` in the world frame at world time ``t``."""
        return np.asarray(self.motion.position(t), np.float64)

    def velocity_at(self, t: float) -> np.ndarray:
        """Origin velocity dg/dt ``(3,)`` (units of c) at world time ``t``."""
        return np.asarray(self.motion.velocity(t), np.float64)

    def proper_time_at(self, t: float) -> float:
        """The object's proper time τ at world time ``t`` (τ = 0 at t = 0)."""
        return float(self.motion.proper_time(t))

    def rotation_at(self, t: float) -> np.ndarray:
        """Rotation R ``(3, 3)`` at world time ``t``: the spin at the proper time τ(t)."""
        return np.asarray(self.spin.rotation(self.proper_time_at(t)), np.float64)

    @classmethod
    def builtin(
        cls,
        shape: str,
        size: float = 1.0,
        position: Sequence[float] | None = None,
        euler_deg: Sequence[float] | None = None,
        material: Material | None = None,
        name: str | None = None,
        *,
        velocity: Sequence[float] | None = None,
        motion: ObjectMotion | None = None,
        spin: Spin | None = None,
    ) -> SceneObject:
        """An object made from a built-in shape.

        Parameters
        ----------
        shape : str
            One of ``"cube"``, ``"sphere"``, ``"grid"``, ``"train"``.
        size : float
            Sphere radius, cube edge, or scale factor for grid and train; > 0.
        position : (3,) float, optional
            Object origin in the world frame at t = 0 (default the world origin). Not with
            ``motion``, which gives the position itself.
        euler_deg : (3,) float, optional
            Rotation angles in degrees about x, then y, then z (see :func:`euler_rotation`);
            default none. Not with ``spin``, which gives the initial orientation itself.
        material : Material, optional
            Default ``Material()``.
        name : str, optional
            Default: the shape name.
        velocity : (3,) float, optional
            Uniform motion ``position + velocity * t`` (|v| < 1), i.e.
            ``UniformVelocity(position, velocity)``.
        motion : ObjectMotion, optional
            Any motion from terrell.physics.motion (not with ``velocity``).
        spin : Spin, optional
            Any spin from terrell.physics.motion (``ConstantSpin``, ``KeyframedSpin``).

        Raises
        ------
        SceneError
            If the shape is unknown, a value is out of range, or conflicting arguments are
            given.
        """
        if shape not in BUILTIN_SHAPES:
            raise SceneError(_unknown("shape", shape, BUILTIN_SHAPES), "shape")
        size = check_real(size, "size", low=0.0, low_open=True)
        placement = _placement(position, euler_deg, velocity, motion, spin)
        mesh = sized_mesh(lambda: builtin_mesh(shape, size), size, "size")
        return cls(
            mesh=mesh,
            material=Material() if material is None else material,
            name=name or shape,
            shape=shape,
            size=size,
            **placement,
        )

    @classmethod
    def from_file(
        cls,
        path: str | Path,
        size: float = 1.0,
        position: Sequence[float] | None = None,
        euler_deg: Sequence[float] | None = None,
        material: Material | None = None,
        name: str | None = None,
        *,
        velocity: Sequence[float] | None = None,
        motion: ObjectMotion | None = None,
        spin: Spin | None = None,
    ) -> SceneObject:
        """An object made from a mesh file (any format ``load_mesh`` reads).

        Parameters
        ----------
        path : str or Path
            Mesh file; relative paths are relative to the current directory.
        size : float
            Scale factor, > 0.
        position, euler_deg, material, name, velocity, motion, spin
            As for :meth:`builtin`; the default name is the file stem.

        Raises
        ------
        SceneError
            If the file cannot be read, has no triangles, a value is out of range, or
            conflicting arguments are given.
        """
        path = Path(path).expanduser()
        size = check_real(size, "size", low=0.0, low_open=True)
        placement = _placement(position, euler_deg, velocity, motion, spin)
        unscaled = read_mesh_file(path, str(path), "mesh")
        mesh = sized_mesh(lambda: unscaled.scaled(size), size, "size")
        return cls(
            mesh=mesh,
            material=Material() if material is None else material,
            name=name or path.stem,
            mesh_path=str(path.resolve()),
            size=size,
            **placement,
        )

    def model_matrix(self) -> np.ndarray:
        """Object-to-world affine matrix ``(4, 4)`` float64: ``[[rotation, position], [0, 1]]``.

        The placement at t = 0 and τ = 0; exact at all times for a static object only.
        """
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m


@dataclass(eq=False)
class Scene:
    """A complete scene: image settings, camera, lights and at least one object.

    Attributes
    ----------
    image : ImageSettings
    camera : Camera
    lights : list of Light
        Zero or more parallel lights at rest in the world frame.
    objects : list of SceneObject
        One or more objects.
    path : Path or None
        The scene file the scene was loaded from, if any (used to name it in messages).
    retarded_time : RetardedTimeSettings
        How the vertices' emission times are found.
    sky : terrell.scene.sky.Sky or None
        Stars and/or an environment map behind everything (docs/sky.md).
    animation : AnimationSettings
        Defaults of ``terrell animate`` (frame times, frame rate, speed).
    effects : Effects
        Which relativistic effects the picture shows (default: all, exact).
    """

    image: ImageSettings = field(default_factory=ImageSettings)
    camera: Camera = field(default_factory=Camera)
    lights: list[Light] = field(default_factory=list)
    objects: list[SceneObject] = field(default_factory=list)
    path: Path | None = None
    retarded_time: RetardedTimeSettings = field(default_factory=RetardedTimeSettings)
    sky: Any = None  # terrell.scene.sky.Sky
    animation: AnimationSettings = field(default_factory=AnimationSettings)
    effects: Effects = field(default_factory=Effects)

    def replace(self, **changes: Any) -> Scene:
        """Return a shallow copy with the given fields replaced (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    def validate(self) -> Scene:
        """Check the scene with :func:`validate_scene`; return it for chaining."""
        validate_scene(self)
        return self


# --------------------------------------------------------------------------------------------
# Geometry helpers
# --------------------------------------------------------------------------------------------


def euler_rotation(degrees: Sequence[float] | np.ndarray) -> np.ndarray:
    """Rotation matrix ``(3, 3)`` for Euler angles in degrees about x, then y, then z.

    The rotations are extrinsic (about the fixed world axes): ``R = Rz @ Ry @ Rx``.

    Parameters
    ----------
    degrees : (3,) float
        Angles (a_x, a_y, a_z) in degrees.

    Returns
    -------
    (3, 3) float64
    """
    ax, ay, az = np.radians(np.asarray(degrees, dtype=np.float64))
    cx, sx = math.cos(ax), math.sin(ax)
    cy, sy = math.cos(ay), math.sin(ay)
    cz, sz = math.cos(az), math.sin(az)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def read_mesh_file(path: Path, shown: str, field_name: str) -> Mesh:
    """Load a mesh file, turning every failure into a one-line :class:`SceneError`.

    Parameters
    ----------
    path : Path
        The resolved file path.
    shown : str
        The path as the user wrote it, quoted in messages.
    field_name : str
        The field to name in errors, e.g. ``"objects[2].mesh"``.
    """
    if not path.exists():
        raise SceneError(f"cannot read mesh {shown!r}: file not found", field_name)
    if path.is_dir():
        raise SceneError(f"cannot read mesh {shown!r}: is a directory", field_name)
    try:
        mesh = load_mesh(path)
    except Exception as exc:  # MeshError, OSError, or anything a mesh reader raises
        reason = _exc_reason(exc)
        if reason.startswith("cannot read mesh: "):
            reason = reason[len("cannot read mesh: ") :]
        elif reason.startswith("mesh "):  # "mesh has no triangles" -> "mesh 'x.obj' has ..."
            raise SceneError(f"mesh {shown!r} {reason[5:]}", field_name) from None
        raise SceneError(f"cannot read mesh {shown!r}: {reason}", field_name) from None
    n = _triangle_count(mesh)
    if n == 0:
        raise SceneError(f"mesh {shown!r} has no triangles", field_name)
    return mesh


def sized_mesh(make: Callable[[], Mesh], size: float, field_name: str) -> Mesh:
    """Build a mesh at ``size`` with ``make()``, reporting failures against ``field_name``."""
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            return make()
    except ValueError as exc:
        reason = _exc_reason(exc)
        raise SceneError(f"cannot build the mesh at size {size:g}: {reason}", field_name) from None


def _triangle_count(mesh: Any) -> int:
    tri = getattr(mesh, "triangles", None)
    shape = getattr(tri, "shape", ())
    return int(shape[0]) if len(shape) == 2 else 0


# --------------------------------------------------------------------------------------------
# Value checks shared by the loader and validate_scene
# --------------------------------------------------------------------------------------------


def describe(value: Any) -> str:
    """Short, one-line description of a value for messages (TOML type names)."""
    if isinstance(value, (bool, np.bool_)):
        return f"boolean {'true' if value else 'false'}"
    if isinstance(value, numbers.Integral):
        try:
            return str(int(value))
        except ValueError:  # more digits than int->str allows
            return "a huge integer"
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, str):
        text = value if len(value) <= 40 else value[:37] + "..."
        return f"string {text!r}"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    if isinstance(value, (list, tuple)):
        n = len(value)
        return f"an array of {n} element{'' if n == 1 else 's'}"
    if value is None:
        return "None"
    name = type(value).__name__
    if name in ("datetime", "date", "time"):
        return f"a date-time ({value})"
    return f"a {name}"


def _is_real(value: Any) -> bool:
    if type(value) is float or type(value) is int:  # the common case, without the ABC check
        return True
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _as_float(value: Any) -> float:
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _range_phrase(
    low: float | None, low_open: bool, high: float | None, high_open: bool
) -> str | None:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:.15g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:.15g}")
    return " and ".join(parts) if parts else None


def check_real(
    value: Any,
    field_name: str,
    *,
    low: float | None = None,
    low_open: bool = False,
    high: float | None = None,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Check a finite real number (not a boolean) within optional bounds; return it as float.

    Raises
    ------
    SceneError
        Naming ``field_name``: wrong type, not finite, or out of range.
    """
    if not _is_real(value):
        raise SceneError(f"must be a number, got {describe(value)}", field_name)
    x = _as_float(value)
    if not math.isfinite(x):
        raise SceneError(f"must be finite, got {describe(x)}", field_name)
    ok = True
    if low is not None:
        ok = ok and (x > low if low_open else x >= low)
    if high is not None:
        ok = ok and (x < high if high_open else x <= high)
    if not ok:
        phrase = _range_phrase(low, low_open, high, high_open)
        suffix = f" ({unit})" if unit else ""
        raise SceneError(f"must be {phrase}{suffix}, got {describe(value)}", field_name)
    return x


def check_int(value: Any, field_name: str, *, low: int = 1, high: int | None = None) -> int:
    """Check an integer (not a boolean, not a float) from ``low`` to ``high`` inclusive."""
    if high is None:
        expected = f"an integer >= {low}"
    else:
        expected = f"an integer from {low} to {high}"
    if not _is_int(value):
        raise SceneError(f"must be {expected}, got {describe(value)}", field_name)
    n = int(value)
    if n < low or (high is not None and n > high):
        raise SceneError(f"must be {expected}, got {describe(value)}", field_name)
    return n


def check_exposure(value: Any, field_name: str) -> float | str:
    """An exposure setting: a finite number of EV stops, or ``"auto"``."""
    if isinstance(value, str):
        if value != "auto":
            raise SceneError(f'must be a number of EV stops or "auto", got {value!r}', field_name)
        return value
    return check_real(value, field_name, low=-MAX_EXPOSURE, high=MAX_EXPOSURE, unit="EV")


def check_bool(value: Any, field_name: str) -> bool:
    """Check a boolean (``true`` or ``false``)."""
    if not isinstance(value, (bool, np.bool_)):
        raise SceneError(f"must be a boolean (true or false), got {describe(value)}", field_name)
    return bool(value)


def check_choice(value: Any, field_name: str, choices: Sequence[str], what: str = "value") -> str:
    """Check a string that is one of ``choices``."""
    if not isinstance(value, str):
        raise SceneError(
            f"must be a string, one of: {', '.join(choices)}; got {describe(value)}", field_name
        )
    if value not in choices:
        raise SceneError(_unknown(what, value, choices), field_name)
    return value


def _unknown(what: str, value: str, choices: Sequence[str]) -> str:
    return f"unknown {what} {value!r} (expected one of: {', '.join(choices)})"


def check_vector(
    value: Any,
    field_name: str,
    *,
    nonnegative: bool = False,
    nonzero: bool = False,
) -> np.ndarray:
    """Check an array of exactly 3 finite numbers; return it as float64 ``(3,)``.

    Parameters
    ----------
    value : sequence or ndarray
        The candidate vector (a TOML array, tuple or NumPy array).
    field_name : str
        Field to name in errors.
    nonnegative : bool
        Require every component >= 0 (colours).
    nonzero : bool
        Refuse the zero vector (directions).
    """
    expected = "must be an array of 3 numbers"
    if isinstance(value, np.ndarray):
        if value.shape != (3,) or value.dtype.kind not in "iuf":
            raise SceneError(f"{expected}, got {describe(value)} ({value.dtype})", field_name)
        arr = value.astype(np.float64)  # every element a real number: nothing to check each
    elif isinstance(value, (list, tuple)):
        if len(value) != 3:
            raise SceneError(f"{expected}, got {describe(value)}", field_name)
        for i, item in enumerate(value):
            if not _is_real(item):
                raise SceneError(f"{expected}, element {i} is {describe(item)}", field_name)
        arr = np.array([_as_float(v) for v in value], dtype=np.float64)
    else:
        raise SceneError(f"{expected}, got {describe(value)}", field_name)
    if not np.all(np.isfinite(arr)):
        raise SceneError(f"must be finite, got {_fmt_vec(arr)}", field_name)
    if nonnegative and np.any(arr < 0):
        raise SceneError(f"components must be >= 0, got {_fmt_vec(arr)}", field_name)
    if nonzero and not np.any(arr != 0):
        raise SceneError("must not be the zero vector", field_name)
    return arr


def _fmt_vec(arr: np.ndarray) -> str:
    return "[" + ", ".join(describe(float(x)) for x in arr) + "]"


def check_speed(velocity: np.ndarray, field_name: str) -> None:
    """Refuse a velocity with |v| >= 1 (units of c), tested exactly (ranges.speed_problem)."""
    problem = speed_problem(velocity)
    if problem is not None:
        raise SceneError(problem, field_name)


def check_view(forward: np.ndarray, up: np.ndarray, up_field: str) -> None:
    """Refuse an ``up`` parallel to ``forward`` (both already checked non-zero)."""
    f, u = unit_vector(forward), unit_vector(up)
    if np.linalg.norm(u - np.dot(u, f) * f) < 1e-9:
        raise SceneError("must not be parallel to forward", up_field)


def check_colour(value: Any, field_name: str) -> np.ndarray:
    """Check a linear RGB colour: 3 components in [0, ranges.MAX_RADIANCE_SCALE]."""
    rgb = check_vector(value, field_name, nonnegative=True)
    if rgb.max() > MAX_RADIANCE_SCALE:
        raise SceneError(
            f"components must be <= {MAX_RADIANCE_SCALE:g}, got {_fmt_vec(rgb)}", field_name
        )
    return rgb


def check_extent(point: np.ndarray, field_name: str, what: str = "") -> np.ndarray:
    """Refuse a point with a component beyond ranges.MAX_COORDINATE; return it."""
    if float(np.abs(point).max()) > MAX_COORDINATE:
        what = f"{what} " if what else ""
        raise SceneError(
            f"{what}components must be within ±{MAX_COORDINATE:g}, got {_fmt_vec(point)}",
            field_name,
        )
    return point


def check_time(value: Any, field_name: str) -> float:
    """Check a world time: finite, |t| <= ranges.MAX_COORDINATE."""
    return check_real(value, field_name, low=-MAX_COORDINATE, high=MAX_COORDINATE)


def check_direction(value: Any, field_name: str) -> np.ndarray:
    """Check a direction: any finite non-zero vector; return its unit vector ``(3,)``."""
    unit = unit_vector(check_vector(value, field_name, nonzero=True))
    assert unit is not None  # finite and non-zero
    return unit


def check_temperature(value: Any, field_name: str) -> float:
    """Check a colour temperature: 1e-3 <= T <= 1e6 kelvin (ranges.MIN_TEMPERATURE)."""
    return check_real(value, field_name, low=MIN_TEMPERATURE, high=MAX_TEMPERATURE, unit="K")


def check_name(value: Any, field_name: str) -> str:
    """Check an object name: a non-empty string of printable characters."""
    if not isinstance(value, str):
        raise SceneError(f"must be a string, got {describe(value)}", field_name)
    if not value:
        raise SceneError("must not be empty", field_name)
    if not value.isprintable():
        raise SceneError(f"must contain printable characters only, got {value!r}", field_name)
    return value


def _exc_reason(exc: BaseException) -> str:
    """One-line reason from an exception (its first non-empty line, or its type)."""
    if isinstance(exc, FileNotFoundError):
        return "file not found"
    if isinstance(exc, PermissionError):
        return "permission denied"
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _wrap(make: Any, field_name: str, strip: str = "") -> Any:
    """Call ``make()``; turn a ValueError (from worldlines, meshes) into a SceneError.

    A leading ``strip`` (e.g. ``"keyframes: "``) is removed from the reason, since the field
    name already says it.
    """
    try:
        return make()
    except SceneError:
        raise
    except ValueError as exc:
        reason = _exc_reason(exc)
        if strip and reason.startswith(strip):
            reason = reason[len(strip) :]
        raise SceneError(reason, field_name) from None


def _try_array(value: Any, shape: tuple[int, ...]) -> np.ndarray | None:
    """``value`` as a float64 array of ``shape`` when it is cleanly numeric, else None."""
    if isinstance(value, (str, bytes, Mapping)):
        return None
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        return None
    if arr.shape != shape or arr.dtype.kind not in "iuf":
        return None
    return arr.astype(np.float64)


def _quiet_eval(fn: Any, shape: tuple[int, ...]) -> np.ndarray | None:
    """``fn(0.0)`` as a float64 array of ``shape``, or None when that fails in any way."""
    if not callable(fn):
        return None
    try:
        value = fn(0.0)
    except Exception:  # noqa: BLE001 - validate_scene reports it properly
        return None
    return _try_array(value, shape)


def _placement(
    position: Any, euler_deg: Any, velocity: Any, motion: Any, spin: Any
) -> dict[str, Any]:
    """Position, rotation, motion and spin for :meth:`SceneObject.builtin` / ``from_file``."""
    pos: np.ndarray | None = None
    if motion is not None:
        if velocity is not None:
            raise SceneError("cannot be combined with motion (give velocity or motion)", "velocity")
        if position is not None:
            raise SceneError(
                "cannot be combined with motion (the motion gives the position at t = 0)",
                "position",
            )
        check_motion(motion, "motion")
    else:
        pos = check_vector((0.0, 0.0, 0.0) if position is None else position, "position")
        if velocity is not None:
            v = check_vector(velocity, "velocity")
            check_speed(v, "velocity")
            motion = _wrap(lambda: UniformVelocity(pos, v), "velocity")
    rot: np.ndarray | None = None
    if spin is not None:
        if euler_deg is not None:
            raise SceneError(
                "cannot be combined with spin (the spin gives the initial orientation)",
                "euler_deg",
            )
        check_spin(spin, "spin")
    else:
        angles = (0.0, 0.0, 0.0) if euler_deg is None else euler_deg
        rot = euler_rotation(check_vector(angles, "euler_deg"))
    return {"position": pos, "rotation": rot, "motion": motion, "spin": spin}


_MOTION_METHODS = ("position", "velocity", "acceleration", "proper_time")
_MOTION_CLASSES = (
    "AtRest, UniformVelocity, CircularOrbit, HyperbolicMotion, KeyframedObjectMotion, "
    "CallableObjectMotion"
)


def check_motion(
    motion: Any, field_name: str, times: Sequence[float] = (0.0,), speed_field: str | None = None
) -> None:
    """Check an object motion: its methods, and finite values with |v| < 1 at ``times``.

    Parameters
    ----------
    motion : ObjectMotion
        The motion to check (any object with the four methods is accepted).
    field_name : str
        Field to name in errors, e.g. ``"objects[1].motion"``.
    times : sequence of float
        World times to evaluate the motion at (a callable motion can only be sampled).
    speed_field : str, optional
        Field to name for a speed >= 1 (default ``field_name``).
    """
    if not all(callable(getattr(motion, name, None)) for name in _MOTION_METHODS):
        raise SceneError(
            "must be an object motion with position(t), velocity(t), acceleration(t) and "
            f"proper_time(t) methods ({_MOTION_CLASSES}), got {describe(motion)}",
            field_name,
        )
    speed_field = speed_field or field_name
    for t in times:
        p = _eval_vector(motion.position, t, field_name, "the position")
        check_extent(p, field_name, f"the position at t = {t:g}")
        v = _eval_vector(motion.velocity, t, field_name, "the velocity")
        if callable(getattr(motion, "inverse_gamma", None)):  # 1/γ exact where |v| rounds to 1
            inv_gamma = float(inverse_gamma_at(motion, t))
            if not (math.isfinite(inv_gamma) and inv_gamma > 0.0):
                raise SceneError(f"speed reaches 1 at t = {t:g} (1/γ = {inv_gamma:g})", speed_field)
        else:
            check_speed(v, speed_field)
        _eval_vector(motion.acceleration, t, field_name, "the acceleration")
        try:
            tau = motion.proper_time(t)
        except Exception as exc:  # user-supplied motions may raise anything
            reason = f"cannot evaluate the proper time at t = {t:g}: {_exc_reason(exc)}"
            raise SceneError(reason, field_name) from None
        if not _is_real(tau) or not math.isfinite(_as_float(tau)):
            raise SceneError(
                f"the proper time at t = {t:g} must be a finite number, got {describe(tau)}",
                field_name,
            )


def check_spin(spin: Any, field_name: str, proper_times: Sequence[float] = (0.0,)) -> None:
    """Check a spin: ``rotation(tau)`` gives proper rotation matrices at ``proper_times``."""
    if not all(callable(getattr(spin, n, None)) for n in ("rotation", "angular_velocity")):
        raise SceneError(
            "must be a spin with rotation(tau) and angular_velocity(tau) methods "
            f"(FixedOrientation, ConstantSpin, KeyframedSpin), got {describe(spin)}",
            field_name,
        )
    for tau in proper_times:
        try:
            r = spin.rotation(tau)
        except Exception as exc:  # user-supplied spins may raise anything
            reason = f"cannot evaluate the rotation at tau = {tau:g}: {_exc_reason(exc)}"
            raise SceneError(reason, field_name) from None
        check_rotation_matrix(r, field_name, f"the rotation at tau = {tau:g} ")


def check_rotation_matrix(r: Any, field_name: str, what: str = "") -> np.ndarray:
    """Check a proper rotation matrix (finite, orthonormal, det +1); return it as float64."""
    if isinstance(r, (list, tuple)):
        arr = _try_array(r, (3, 3))
        r = r if arr is None else arr
    if not isinstance(r, np.ndarray) or r.shape != (3, 3) or r.dtype.kind not in "iuf":
        raise SceneError(f"{what}must be a (3, 3) rotation matrix, got {describe(r)}", field_name)
    if not np.all(np.isfinite(r)):
        raise SceneError(f"{what}must be finite", field_name)
    r = r.astype(np.float64)
    if np.abs(r.T @ r - np.eye(3)).max() > UNIT_TOLERANCE or np.linalg.det(r) < 0:
        raise SceneError(
            f"{what}must be a proper rotation matrix (orthonormal, det +1)", field_name
        )
    return r


# --------------------------------------------------------------------------------------------
# validate_scene
# --------------------------------------------------------------------------------------------


def validate_scene(scene: Scene) -> None:
    """Check a scene (built in Python or loaded) and raise one error for the first problem.

    Parameters
    ----------
    scene : Scene
        The scene to check. It is not modified.

    Raises
    ------
    SceneError
        With the field path (e.g. ``"objects[1].material.diffuse"``) and the reason; its file
        is ``scene.path`` when set.
    """
    try:
        _validate(scene)
    except SceneError as err:
        path = getattr(scene, "path", None)
        raise (err.with_file(path) if path is not None else err) from None


def _validate(scene: Scene) -> None:
    if not isinstance(scene, Scene):
        raise SceneError(f"must be a Scene, got {describe(scene)}", "scene")
    if not isinstance(scene.image, ImageSettings):
        raise SceneError(f"must be an ImageSettings, got {describe(scene.image)}", "image")
    _validate_image(scene.image)
    if not isinstance(scene.camera, Camera):
        raise SceneError(f"must be a Camera, got {describe(scene.camera)}", "camera")
    _validate_camera(scene.camera)
    if not isinstance(scene.lights, (list, tuple)):
        raise SceneError(f"must be a list of Light, got {describe(scene.lights)}", "lights")
    if len(scene.lights) > MAX_LIGHTS:
        raise SceneError(
            f"at most {MAX_LIGHTS} lights are supported, got {len(scene.lights)}", "lights"
        )
    for i, light in enumerate(scene.lights):
        _validate_light(light, f"lights[{i}]")
    if not isinstance(scene.objects, (list, tuple)):
        raise SceneError(f"must be a list of SceneObject, got {describe(scene.objects)}", "objects")
    if not scene.objects:
        raise SceneError("at least one object is required", "objects")
    for i, obj in enumerate(scene.objects):
        _validate_object(obj, f"objects[{i}]", float(scene.camera.time))
    validate_effects(getattr(scene, "effects", Effects()))
    if not isinstance(scene.retarded_time, RetardedTimeSettings):
        raise SceneError(
            f"must be a RetardedTimeSettings, got {describe(scene.retarded_time)}",
            "retarded_time",
        )
    _validate_retarded_time(scene.retarded_time, scene.objects)
    if getattr(scene, "sky", None) is not None:
        from .sky import validate_sky

        validate_sky(scene.sky)
    validate_animation(scene.animation)


def validate_animation(settings: AnimationSettings) -> None:
    """Check an :class:`AnimationSettings` (the ``[animation]`` table).

    Raises
    ------
    SceneError
        Naming the field (``animation.fps``, ...): not a number, out of range, or ``end`` not
        after ``start``.
    """
    if not isinstance(settings, AnimationSettings):
        raise SceneError(f"must be an AnimationSettings, got {describe(settings)}", "animation")
    start = None if settings.start is None else check_real(settings.start, "animation.start")
    end = None if settings.end is None else check_real(settings.end, "animation.end")
    if start is not None and end is not None and not end > start:
        raise SceneError(f"must be > animation.start = {start:g}, got {end:g}", "animation.end")
    check_real(settings.fps, "animation.fps", low=0.0, low_open=True, high=1000.0)
    check_real(settings.speed, "animation.speed", low=0.0, low_open=True)


def _validate_image(im: ImageSettings) -> None:
    check_int(im.width, "image.width", low=1, high=MAX_IMAGE_SIZE)
    check_int(im.height, "image.height", low=1, high=MAX_IMAGE_SIZE)
    check_colour(im.background, "image.background")
    check_choice(im.tessellation, "image.tessellation", TESSELLATION_MODES)
    if not _is_int(im.samples) or int(im.samples) not in MSAA_SAMPLES:
        raise SceneError(
            f"must be one of {', '.join(map(str, MSAA_SAMPLES))}, got {describe(im.samples)}",
            "image.samples",
        )
    check_exposure(im.exposure, "image.exposure")
    check_bool(im.wireframe, "image.wireframe")
    check_colour(im.wireframe_color, "image.wireframe_color")
    if im.max_tessellation is not None:
        check_int(im.max_tessellation, "image.max_tessellation", low=1)
    check_choice(im.shading, "image.shading", SHADING_MODES)


def _validate_retarded_time(rt: RetardedTimeSettings, objects: Sequence[Any]) -> None:
    solver = check_choice(rt.solver, "retarded_time.solver", RETARDED_TIME_SOLVERS, "solver")
    check_choice(
        rt.initial_guess, "retarded_time.initial_guess", RETARDED_TIME_GUESSES, "initial guess"
    )
    check_real(rt.tolerance, "retarded_time.tolerance", low=0.0, low_open=True)
    check_int(rt.max_iterations, "retarded_time.max_iterations", low=1)
    check_choice(rt.precision, "retarded_time.precision", RETARDED_TIME_PRECISIONS, "precision")
    if solver == "closed-form":
        for i, obj in enumerate(objects):
            if not _has_linear_vertices(obj):
                raise SceneError(
                    f"'closed-form' needs every object in uniform motion without spin, but "
                    f"objects[{i}] ({obj.name}) is not; use 'auto', 'newton' or 'fixed-point'",
                    "retarded_time.solver",
                )


def _has_linear_vertices(obj: SceneObject) -> bool:
    """True when every vertex worldline of ``obj`` is a straight line (closed-form solvable)
    given as one: a keyframed spin whose keyframes do not turn is drawn from its table (the
    GPU's closed form takes a fixed orientation or a constant spin of rate 0)."""
    uniform = bool(getattr(obj.motion, "is_uniform", False))
    fixed = isinstance(obj.spin, (FixedOrientation, ConstantSpin)) and obj.spin.is_fixed
    return uniform and fixed


def _validate_motion(obj: Any, where: str, position: np.ndarray, camera_time: float) -> None:
    motion = obj.motion
    field_name = f"{where}.motion"
    speed_field = field_name
    if isinstance(motion, UniformVelocity):
        speed_field = f"{where}.velocity"
    elif isinstance(motion, CircularOrbit):
        speed = getattr(motion, "speed", None)
        if _is_real(speed) and not abs(float(speed)) < MAX_SPEED_EXCLUSIVE:
            raise SceneError(
                f"speed {describe(speed)} must be < 1 (units of c)", f"{where}.motion.speed"
            )
        speed_field = f"{where}.motion.speed"
    times = (0.0,) if camera_time == 0.0 else (0.0, camera_time)
    check_motion(motion, field_name, times, speed_field)
    p0 = np.asarray(motion.position(0.0), np.float64)
    scale = max(1.0, float(np.abs(p0).max()))
    if np.abs(p0 - position).max() > CONSISTENCY_TOLERANCE * scale:
        raise SceneError(
            f"{_fmt_vec(position)} does not match {where}.motion at t = 0, {_fmt_vec(p0)} "
            "(set both, or build a new SceneObject)",
            f"{where}.position",
        )


def _validate_spin(obj: Any, where: str, rotation: np.ndarray, camera_time: float) -> None:
    field_name = f"{where}.spin"
    taus = [0.0]
    if camera_time != 0.0:
        taus.append(float(obj.motion.proper_time(camera_time)))
    check_spin(obj.spin, field_name, taus)
    if isinstance(obj.spin, ConstantSpin) and obj.spin.rate != 0.0:
        for t in sorted({0.0, camera_time}):
            axis = np.asarray(obj.spin.initial).T @ np.asarray(obj.spin.axis)  # object frame
            points = obj.mesh.spin_points(axis)  # where the speed can be largest, kept
            speed = spinning_vertex_speed(points, obj.motion, obj.spin, t)
            if not speed < 1.0:
                raise SceneError(
                    f"moves vertices faster than light (speed {speed:.3g} >= 1 at t = {t:g}); "
                    "slow the spin or the object",
                    field_name,
                )
    r0 = np.asarray(obj.spin.rotation(0.0), np.float64)
    if np.abs(r0 - rotation).max() > CONSISTENCY_TOLERANCE:
        raise SceneError(
            f"does not match {where}.spin at tau = 0 (set both, or build a new SceneObject)",
            f"{where}.rotation",
        )


#: By orbit: the (spin, mesh, camera time) of objects on it that passed the spinning-orbit
#: speed check (weakly: forgotten with the orbit, and an entry never matches a new spin or
#: mesh).
_SPINNING_ORBITS_PASSED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _validate_orbit_radius(obj: Any, where: str, camera_time: float) -> None:
    """An orbit whose turning contraction (eq 13) moves a vertex faster than light: refused
    naming its radius, with the smallest radius where the object does not spin
    (terrell.physics.vertex_speed)."""
    orbit, spin = obj.motion, obj.spin
    if not isinstance(orbit, CircularOrbit):
        return
    field_name = f"{where}.motion.radius"
    what = f"an orbit of radius {orbit.radius:.3g} at speed {orbit.speed!r}"
    if isinstance(spin, FixedOrientation) or (isinstance(spin, ConstantSpin) and spin.rate == 0):
        rotation = np.asarray(spin.rotation(0.0), dtype=np.float64)
        rho = orbit_plane_extent(obj.mesh.positions, orbit, rotation)
        smallest = smallest_orbit_radius(rho, orbit)
        if not orbit.radius > smallest:
            speed = orbiting_vertex_speed(rho, orbit)
            raise SceneError(
                f"{what} moves the object's vertices faster than light (up to {speed:.4g}c: "
                "eq 13 contracts it along its turning velocity); at this speed and size the "
                f"radius must be > {smallest:.4g}",
                field_name,
            )
        return
    passed = _SPINNING_ORBITS_PASSED.setdefault(orbit, [])
    if any(s() is spin and m() is obj.mesh and t == camera_time for s, m, t in passed):
        return  # checked before (scenes are validated every frame; these objects do not change)
    speed = spinning_orbit_vertex_speed(obj.mesh.outer_vertices, orbit, spin, camera_time)
    if speed < 1.0:
        try:
            entry = (weakref.ref(spin), weakref.ref(obj.mesh), camera_time)
        except TypeError:  # not weakly referable: checked every time
            entry = None
        if entry is not None:
            passed[:] = [*passed[-7:], entry]
    if not speed < 1.0:
        raise SceneError(
            f"{what}, with its spin, moves the object's vertices faster than light (up to "
            f"{speed:.4g}c over a turn from t = {camera_time:g}: eq 13 contracts it along its "
            "turning velocity); make the radius larger, or the speed or the spin slower",
            field_name,
        )


def _eval_vector(fn: Any, t: float, field_name: str, what: str) -> np.ndarray:
    try:
        value = fn(t)
    except Exception as exc:  # user-supplied worldlines may raise anything
        reason = _exc_reason(exc)
        if not (isinstance(exc, ValueError) and "speed |v|" in reason):
            reason = f"cannot evaluate {what} at t = {t:g}: {reason}"
        raise SceneError(reason, field_name) from None
    if isinstance(value, (list, tuple, np.ndarray)):
        value = np.asarray(value)
    return check_vector(value, field_name)


def _validate_camera(cam: Camera) -> None:
    t = check_time(cam.time, "camera.time")
    wl = cam.worldline
    if isinstance(wl, UniformMotion):
        check_extent(check_vector(wl.origin, "camera.position"), "camera.position")
        check_speed(check_vector(wl.constant_velocity, "camera.velocity"), "camera.velocity")
    elif isinstance(wl, KeyframedMotion):
        _eval_vector(wl.position, t, "camera.keyframes", "the position")
        v = _eval_vector(wl.velocity, t, "camera.keyframes", "the velocity")
        check_speed(v, "camera.keyframes")
    else:
        if not isinstance(wl, Worldline):
            raise SceneError(
                f"must have position(t) and velocity(t) methods, got {describe(wl)}",
                "camera.worldline",
            )
        _eval_vector(wl.position, t, "camera.worldline", "the position")
        v = _eval_vector(wl.velocity, t, "camera.worldline", "the velocity")
        check_speed(v, "camera.worldline")
    ori = cam.orientation
    if not (callable(getattr(ori, "forward", None)) and callable(getattr(ori, "up", None))):
        raise SceneError(
            f"must have forward(t) and up(t) methods, got {describe(ori)}", "camera.orientation"
        )
    fwd = _eval_vector(ori.forward, t, "camera.forward", "forward")
    up = _eval_vector(ori.up, t, "camera.up", "up")
    if not np.any(fwd != 0):
        raise SceneError("must not be the zero vector", "camera.forward")
    if not np.any(up != 0):
        raise SceneError("must not be the zero vector", "camera.up")
    check_view(fwd, up, "camera.up")
    lo, hi = FOV_Y_RANGE
    check_real(cam.fov_y, "camera.fov_y", low=lo, high=hi, high_open=True, unit="degrees")
    lo, hi = NEAR_RANGE
    check_real(cam.near, "camera.near", low=lo, high=hi)


def _validate_light(light: Any, where: str) -> None:
    if not isinstance(light, Light):
        raise SceneError(f"must be a Light, got {describe(light)}", where)
    d = check_vector(light.direction, f"{where}.direction", nonzero=True)
    n = float(np.linalg.norm(d))
    if abs(n - 1.0) > UNIT_TOLERANCE:
        raise SceneError(
            f"must be a unit vector, got length {n:.6g} (Light() normalises the direction it "
            "is built with)",
            f"{where}.direction",
        )
    check_temperature(light.temperature, f"{where}.temperature")
    check_real(light.intensity, f"{where}.intensity", low=0.0, high=MAX_RADIANCE_SCALE)
    check_choice(light.spectrum, f"{where}.spectrum", LIGHT_SPECTRA, "light spectrum")


def _validate_material(mat: Any, where: str) -> None:
    if not isinstance(mat, Material):
        raise SceneError(f"must be a Material, got {describe(mat)}", where)
    check_temperature(mat.temperature, f"{where}.temperature")
    for name in ("ambient", "diffuse", "specular", "emission"):
        check_real(getattr(mat, name), f"{where}.{name}", low=0.0, high=MAX_RADIANCE_SCALE)
    check_real(mat.shininess, f"{where}.shininess", low=0.0, high=MAX_SHININESS)
    check_real(mat.blink_period, f"{where}.blink_period", low=0.0)
    check_real(mat.blink_duty, f"{where}.blink_duty", low=0.0, low_open=True, high=1.0)
    if mat.color is not None:
        check_color(mat.color, f"{where}.color")
    if mat.texture is not None and not isinstance(mat.texture, str):
        raise SceneError(
            f"must be a file path or None, got {describe(mat.texture)}", f"{where}.texture"
        )


def _validate_mesh(mesh: Any, where: str) -> None:
    # A Mesh checks its arrays when it is built (shapes, finite positions, unit normals,
    # indices in range) and keeps read-only copies, so it cannot become invalid afterwards:
    # only the type needs checking here (this runs for every rendered frame).
    if not isinstance(mesh, Mesh):
        raise SceneError(f"must be a Mesh, got {describe(mesh)}", where)


def _validate_object(obj: Any, where: str, camera_time: float) -> None:
    if not isinstance(obj, SceneObject):
        raise SceneError(f"must be a SceneObject, got {describe(obj)}", where)
    check_name(obj.name, f"{where}.name")
    if obj.shape is not None:
        check_choice(obj.shape, f"{where}.shape", BUILTIN_SHAPES, "shape")
    if obj.mesh_path is not None and not isinstance(obj.mesh_path, str):
        raise SceneError(
            f"must be a string or None, got {describe(obj.mesh_path)}", f"{where}.mesh_path"
        )
    check_real(obj.size, f"{where}.size", low=MIN_SIZE)
    _validate_mesh(obj.mesh, f"{where}.mesh")
    if float(np.abs(obj.mesh.bounds).max()) > MAX_COORDINATE:  # bounds: cached per mesh
        raise SceneError(
            f"the mesh at this size reaches beyond {MAX_COORDINATE:g} from its origin",
            f"{where}.size",
        )
    position = check_extent(check_vector(obj.position, f"{where}.position"), f"{where}.position")
    rotation = check_rotation_matrix(obj.rotation, f"{where}.rotation")
    _validate_motion(obj, where, position, camera_time)
    _validate_spin(obj, where, rotation, camera_time)
    _validate_orbit_radius(obj, where, float(camera_time))
    _validate_material(obj.material, f"{where}.material")
