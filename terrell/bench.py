"""``terrell bench``: the paper's tables 1 and 2, each row beside a non-relativistic baseline.

Every row renders one scene with :meth:`Renderer.render` and the same scene with
:meth:`Renderer.render_plain` (ordinary model-view-projection, RGB Phong, no tessellation; same
triangles, same framebuffer, same size and MSAA samples), interleaved frame by frame so that a
change of machine load hits both alike.

**Timing.** A frame is timed on the wall clock: ``ctx.finish()``, ``perf_counter``, the API
call, ``ctx.finish()``, ``perf_counter``. The call ends with the synchronous read-back of the
image into NumPy (both pipelines), so the time covers the Python work, the driver, every GPU
stage and the read-back. The median over the measured frames is reported. A GL timer query
(``GL_TIME_ELAPSED``) also brackets each frame; its value is kept (``gpu_ms``) only where the
driver returns a plausible one (Mesa llvmpipe returns 0 or garbage).

**Breakdown** (from the renderer's :class:`~terrell.rasterizer.frame_profile.FrameProfile`).
``python_ms`` is the frame's ``prepare`` stage: the Python-side work before any GPU work is
submitted (per-object uniforms, motion tables and checks, the colour tables' rows). It is
noted in every timed frame (an unsynchronised profile: timestamps only; median). The warm-up
frames after the first are profiled with ``ctx.finish()`` around each stage: ``compute_ms``
is compute shaders (1) and (2) (eq 3–7 projection, the retarded time of moving objects,
tessellation factors), ``readback_ms`` the ``finish`` stage (statistics, resolve and
read-back; least over those frames: the machine may be shared).

Scenes (built here, see :func:`table1_scene` and :func:`table2_scene`; docs/benchmarks.md):

* table 1: a camera moving along +x at β past an object at rest, placed by bisection on its
  line of motion so that the object's centre appears in the view direction (in azimuth) at
  the first frame, as examples/fig07, fig09 and fig10 are timed;
* table 2 ``linear``: the object passing a camera at rest at 0.99c — table 1's β = 0.99 scene
  Lorentz-transformed to the camera's frame (same picture outline, object-frame shading);
* table 2 ``rotating``: the object circling at 0.9c in front of a camera at rest, spinning
  with the orbit so that it keeps its face to the track; the frame starts when its centre is
  seen at the near point of the orbit, straight ahead.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .bench_stages import TABLE4_HEADER
from .physics.light import camera_frame_directions
from .physics.motion import (
    CircularOrbit,
    ConstantSpin,
    UniformVelocity,
    gamma_of,
    max_vertex_speed,
    rotation_matrix,
)
from .rasterizer.frame_profile import FrameProfile, profiling
from .scene import meshes
from .scene.framing import frame_camera
from .scene.model import (
    Camera,
    ImageSettings,
    Light,
    Material,
    RetardedTimeSettings,
    Scene,
    SceneObject,
    euler_rotation,
)

__all__ = [
    "BenchSettings",
    "Case",
    "PAPER_TABLE1",
    "PAPER_TABLE2",
    "RECORD_KEYS",
    "table1_scene",
    "table2_scene",
    "cases",
    "machine_info",
    "measure",
    "run_bench",
    "format_markdown",
    "markdown_from_document",
    "main",
]

TABLE1_OBJECTS = ("cube", "sphere", "grid", "train")
TABLE2_OBJECTS = ("cube", "sphere", "train")
BETAS = (0.0, 0.99)
MODES = ("off", "outline", "adaptive")
MOTIONS = ("linear", "rotating")
SHADINGS = ("phong", "gouraud")
LINEAR_SPEED = 0.99
ORBIT_SPEED = 0.9
#: Table 3 (the retarded-time budget): table 2's scenes (Phong) with each solver and initial
#: guess (docs/retarded-time.md). The closed form needs uniform motion without spin; the
#: fixed point from guess 1 or 2 is left out (up to its 1,000-iteration cap at 0.99c).
TABLE3_OBJECTS = ("sphere", "train")
STRATEGIES = {
    "linear": (
        ("closed-form", "current"),
        ("newton", "current"),
        ("newton", "previous"),
        ("newton", "extrapolate"),
        ("fixed-point", "extrapolate"),
    ),
    "rotating": (
        ("newton", "current"),
        ("newton", "previous"),
        ("newton", "extrapolate"),
        ("fixed-point", "extrapolate"),
    ),
}

#: Paper table 1 (iPad Pro, fps): no tessellation (off), eq 11 (outline), eq 10 (adaptive).
PAPER_TABLE1: dict[tuple[str, float], dict[str, int]] = {
    ("cube", 0.0): {"off": 306, "outline": 280, "adaptive": 270},
    ("cube", 0.99): {"off": 434, "outline": 339, "adaptive": 334},
    ("sphere", 0.0): {"off": 378, "outline": 281, "adaptive": 286},
    ("sphere", 0.99): {"off": 458, "outline": 301, "adaptive": 305},
    ("grid", 0.0): {"off": 348, "outline": 136, "adaptive": 141},
    ("grid", 0.99): {"off": 331, "outline": 126, "adaptive": 136},
    ("train", 0.0): {"off": 248, "outline": 59, "adaptive": 59},
    ("train", 0.99): {"off": 166, "outline": 56, "adaptive": 60},
}
#: Paper table 2 (iPad Pro, fps): Phong and Gouraud interpolation.
PAPER_TABLE2: dict[tuple[str, str], dict[str, int]] = {
    ("cube", "linear"): {"phong": 282, "gouraud": 357},
    ("cube", "rotating"): {"phong": 363, "gouraud": 353},
    ("sphere", "linear"): {"phong": 288, "gouraud": 335},
    ("sphere", "rotating"): {"phong": 296, "gouraud": 335},
    ("train", "linear"): {"phong": 15, "gouraud": 17},
    ("train", "rotating"): {"phong": 34, "gouraud": 37},
}

#: The keys every record has (more may follow).
RECORD_KEYS = (
    "table",
    "scene",
    "triangles",
    "beta",
    "mode",
    "shading",
    "motion",
    "frame_ms",
    "fps",
    "primitives",
    "baseline_ms",
    "ratio",
)

_VIEW_40 = (math.cos(math.radians(40.0)), 0.0, -math.sin(math.radians(40.0)))


@dataclass
class BenchSettings:
    """How the benchmark runs.

    Attributes
    ----------
    size : (int, int)
        (width, height) of every frame.
    frames : int
        Timed frames per row (each followed by a timed baseline frame), >= 1.
    warmup : int
        Untimed frames first (the first compiles driver variants and uploads meshes; later
        ones carry the stage breakdown and build the retarded-time history), >= 0.
    samples : int
        MSAA samples of both pipelines.
    train_cars : int
        Cars of the train (10 in the paper; ``--quick`` uses 1).
    coverage : bool
        Render an identification pass after the timing to report the fraction of pixels the
        object covers.
    solver : str
        ``retarded_time.solver`` of table 2's scenes (``"auto"``: the renderer's default).
    frame_step : float
        World time between frames (c = 1; the frames of ``terrell experiment``: 1/30).
    precision : str or None
        ``retarded_time.precision`` of every row's scene (None: the scene's own).
    """

    size: tuple[int, int] = (1280, 720)
    frames: int = 5
    warmup: int = 3
    samples: int = 4
    train_cars: int = 10
    coverage: bool = True
    solver: str = "auto"
    frame_step: float = 1.0 / 30.0
    precision: str | None = None

    @classmethod
    def quick(cls, size: tuple[int, int] | None = None, frames: int | None = None) -> BenchSettings:
        """Few frames at a small size, a 1-car train, no coverage pass."""
        return cls(
            size=size or (256, 144),
            frames=2 if frames is None else frames,
            warmup=1,
            train_cars=1,
            coverage=False,
        )


@dataclass
class Case:
    """One row: a scene and what it stands for in the paper's tables."""

    table: int
    scene_name: str
    scene: Scene
    start_time: float
    beta: float
    mode: str
    shading: str
    motion: str
    paper_fps: int | None
    notes: dict[str, Any] = field(default_factory=dict)


# -- scenes -----------------------------------------------------------------------------------


def _unit(v: Sequence[float]) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    return a / np.linalg.norm(a)


def _azimuth(q: np.ndarray, velocity: np.ndarray, forward: np.ndarray, up: np.ndarray) -> float:
    """Camera-frame azimuth (about ``up``) of a world offset ``q``, from ``forward``."""
    Q = camera_frame_directions(q[None, :], velocity)[0][0]
    Q = Q - (Q @ up) * up
    f = forward - (forward @ up) * up
    return math.atan2(float(np.cross(f, Q) @ up), float(f @ Q))


def aim_camera_position(
    target: Sequence[float],
    beta: float,
    forward: Sequence[float],
    up: Sequence[float] = (0.0, 1.0, 0.0),
    line_point: Sequence[float] = (0.0, 0.0, 0.0),
    direction: Sequence[float] = (1.0, 0.0, 0.0),
) -> np.ndarray:
    """Where on the line ``line_point + s·direction`` a camera moving at ``beta·direction``
    sees the static point ``target`` in its view direction (in azimuth about ``up``).

    The azimuth is monotonic in s (the target sweeps from ahead to behind), so bisection on a
    wide bracket finds the root.
    """
    p = np.asarray(target, dtype=np.float64)
    base = np.asarray(line_point, dtype=np.float64)
    n = _unit(direction)
    f, u = _unit(forward), _unit(up)
    velocity = beta * n

    def err(s: float) -> float:
        return _azimuth(p - (base + s * n), velocity, f, u)

    lo, hi = -1e4, 1e4
    e_lo = err(lo)
    for _ in range(120):
        mid = 0.5 * (lo + hi)
        e_mid = err(mid)
        if (e_mid > 0.0) == (e_lo > 0.0):
            lo, e_lo = mid, e_mid
        else:
            hi = mid
    return base + 0.5 * (lo + hi) * n


@dataclass(frozen=True)
class _Layout:
    """An object at rest and the camera that passes it (table 1)."""

    mesh: Callable[[], meshes.Mesh]
    centre: tuple[float, float, float]
    euler_deg: tuple[float, float, float]
    target: tuple[float, float, float]  # what the camera aims at
    camera_line: tuple[float, float, float]  # a point of the camera's line of motion (along x)
    forward: tuple[float, float, float]
    fov_y: float
    light: tuple[float, float, float]
    material: Material


def _layout(name: str, cars: int) -> _Layout:
    if name == "cube":  # examples/fig07_huge_cube.toml
        return _Layout(
            mesh=lambda: meshes.cube(20.0),
            centre=(0.0, 0.0, -16.0),
            euler_deg=(0.0, 20.0, 0.0),
            target=(0.0, 0.0, -16.0),
            camera_line=(0.0, 0.0, 0.0),
            forward=_VIEW_40,
            fov_y=75.0,
            light=(-0.4, -1.0, 0.3),
            material=Material(6500.0, ambient=0.15, diffuse=0.8, specular=0.2, shininess=16.0),
        )
    if name == "sphere":  # the sphere of examples/fig09_sphere_grid.toml, alone
        return _Layout(
            mesh=lambda: meshes.uv_sphere(6.0),
            centre=(0.0, 2.0, -20.0),
            euler_deg=(0.0, 0.0, 0.0),
            target=(0.0, 2.0, -20.0),
            camera_line=(0.0, 0.0, 0.0),
            forward=_VIEW_40,
            fov_y=30.0,
            light=(-0.3, -1.0, -0.4),
            material=Material(6500.0, ambient=0.1, diffuse=0.8, specular=0.3, shininess=32.0),
        )
    if name == "grid":  # the grid of examples/fig09_sphere_grid.toml, alone, looked down on
        return _Layout(
            mesh=lambda: meshes.grid(1.0),
            centre=(0.0, -4.0, 0.0),
            euler_deg=(0.0, 0.0, 0.0),
            target=(0.0, -4.0, -20.0),
            camera_line=(0.0, 0.0, 0.0),
            forward=tuple(_unit((_VIEW_40[0], -0.5, _VIEW_40[2]))),
            fov_y=75.0,
            light=(-0.3, -1.0, -0.4),
            material=Material(
                6500.0, ambient=0.2, diffuse=0.8, specular=0.0, shininess=32.0, emission=0.2
            ),
        )
    if name == "train":  # examples/fig10_train.toml
        return _Layout(
            mesh=lambda: meshes.train(0.5, cars=cars),
            centre=(0.0, 0.0, -10.0),
            euler_deg=(0.0, 0.0, 0.0),
            target=(0.0, 1.0, -10.0),
            camera_line=(0.0, 1.0, 0.0),
            forward=(0.0, 0.0, -1.0),
            fov_y=30.0,
            light=(-0.3, -1.0, -0.6),
            material=Material(5500.0, ambient=0.15, diffuse=0.8, specular=0.3, shininess=24.0),
        )
    raise ValueError(f"unknown benchmark object {name!r}")


def _image(settings: BenchSettings, tessellation: str, shading: str = "phong") -> ImageSettings:
    w, h = settings.size
    return ImageSettings(
        width=w, height=h, tessellation=tessellation, samples=settings.samples, shading=shading
    )


def table1_scene(name: str, beta: float, settings: BenchSettings, mode: str = "adaptive"):
    """Table 1: a camera moving along +x at ``beta`` past the object at rest.

    Returns
    -------
    (Scene, float)
        The scene and the world time of its first frame (0: the camera is placed so that the
        object's centre appears in the view direction at t̂ = 0).
    """
    lay = _layout(name, settings.train_cars)
    f0 = aim_camera_position(lay.target, beta, lay.forward, line_point=lay.camera_line)
    camera = Camera.uniform(
        position=tuple(f0), velocity=(beta, 0.0, 0.0), forward=lay.forward, fov_y=lay.fov_y
    )
    obj = SceneObject(
        mesh=lay.mesh(),
        position=np.array(lay.centre),
        rotation=euler_rotation(lay.euler_deg),
        material=lay.material,
        name=name,
        shape=name,
    )
    scene = Scene(
        image=_image(settings, mode),
        camera=camera,
        lights=[Light(np.array(lay.light))],
        objects=[obj],
    )
    return scene.validate(), 0.0


@dataclass(frozen=True)
class _Orbit:
    """An object circling in front of a camera at rest (table 2, rotating)."""

    mesh: Callable[[], meshes.Mesh]
    radius: float  # of the orbit
    distance: float  # from the camera to the near point of the orbit
    initial_deg: float  # initial rotation about the orbit axis
    camera_y: float
    fov_y: float


def _orbit(name: str, cars: int) -> _Orbit:
    # Every vertex must stay slower than light: a rigid turn about the orbit centre moves a
    # point at distance r from the axis at about 0.9 r / R (the renderer's own check leaves
    # out the Lorentz contraction of eq 13, so it is stricter for long objects). Fastest
    # vertex by eq 13 / by the renderer's check: cube 0.987 / 0.987, sphere 0.972 / 0.972,
    # train 0.920 / 0.979 (the train's ends are 50 from its centre, hence R = 120).
    if name == "cube":
        return _Orbit(lambda: meshes.cube(3.0), 20.0, 8.0, 20.0, 0.0, 30.0)
    if name == "sphere":
        return _Orbit(lambda: meshes.uv_sphere(1.6), 20.0, 8.0, 0.0, 0.0, 30.0)
    if name == "train":  # one object of `cars` cars, as the paper did
        return _Orbit(lambda: meshes.train(0.5, cars=cars), 120.0, 10.0, 0.0, 1.0, 30.0)
    raise ValueError(f"unknown benchmark object {name!r}")


def _vertex_sample(positions: np.ndarray, limit: int = 4096) -> np.ndarray:
    """At most ``limit`` vertices plus the extreme ones along each axis."""
    pts = np.asarray(positions, dtype=np.float64)
    step = max(1, len(pts) // limit)
    extremes = np.concatenate([pts.argmin(axis=0), pts.argmax(axis=0)])
    return np.vstack([pts[::step], pts[extremes]])


def table2_scene(
    name: str,
    motion: str,
    shading: str,
    settings: BenchSettings,
    solver: str | None = None,
    initial_guess: str = "extrapolate",
):
    """Table 2: the object moving past (``"linear"``) or circling (``"rotating"``) in front of
    a camera at rest; adaptive tessellation. ``solver`` (default ``settings.solver``) and
    ``initial_guess`` set the scene's retarded-time strategy (table 3).

    Returns
    -------
    (Scene, float, dict)
        The scene, the world time of its first frame and notes (``max_vertex_speed``: the
        largest vertex speed of eq 13 over the frames).
    """
    image = _image(settings, "adaptive", shading)
    retarded = RetardedTimeSettings(solver=solver or settings.solver, initial_guess=initial_guess)
    if motion == "linear":
        # Table 1's β = 0.99 scene seen from the camera's rest frame: the camera event
        # (0, f0) becomes the origin, the object's centre at the camera's t' = 0 is at
        # ((p - f0)_x / γ, (p - f0)_y, (p - f0)_z) and moves at -β along x.
        lay = _layout(name, settings.train_cars)
        beta = LINEAR_SPEED
        f0 = aim_camera_position(lay.target, beta, lay.forward, line_point=lay.camera_line)
        rel = np.asarray(lay.centre) - f0
        g = float(gamma_of(np.array([beta, 0.0, 0.0])))
        start = (rel[0] / g, rel[1], rel[2])
        obj = SceneObject(
            mesh=lay.mesh(),
            motion=UniformVelocity(start, (-beta, 0.0, 0.0)),
            rotation=euler_rotation(lay.euler_deg),
            material=lay.material,
            name=name,
            shape=name,
        )
        camera = Camera.uniform(forward=lay.forward, fov_y=lay.fov_y)
        light = lay.light
        t0 = 0.0
    elif motion == "rotating":
        orb = _orbit(name, settings.train_cars)
        lay = _layout(name, settings.train_cars)
        beta = ORBIT_SPEED
        centre = (0.0, 0.0, -(orb.distance + orb.radius))
        # Phase -90°: at t = 0 the centre is at the near point (0, 0, -distance), moving +x.
        orbit = CircularOrbit(centre, orb.radius, beta, axis=(0.0, 1.0, 0.0), phase_deg=-90.0)
        g = float(gamma_of(np.array([beta, 0.0, 0.0])))
        spin = ConstantSpin(
            (0.0, 1.0, 0.0),
            g * beta / orb.radius,  # per unit proper time: the orbit's angular speed
            initial=rotation_matrix((0.0, 1.0, 0.0), math.radians(orb.initial_deg)),
        )
        obj = SceneObject(
            mesh=orb.mesh(), motion=orbit, spin=spin, material=lay.material, name=name, shape=name
        )
        camera = Camera.uniform(
            position=(0.0, orb.camera_y, 0.0), forward=(0.0, 0.0, -1.0), fov_y=orb.fov_y
        )
        light = lay.light
        t0 = orb.distance  # light from the centre at the near point (t = 0) arrives now
    else:
        raise ValueError(f"unknown motion {motion!r} (expected one of: {', '.join(MOTIONS)})")
    scene = Scene(
        image=image,
        camera=camera,
        lights=[Light(np.array(light))],
        objects=[obj],
        retarded_time=retarded,
    ).validate()
    span = settings.frame_step * (settings.warmup + settings.frames)
    speed = max_vertex_speed(
        _vertex_sample(obj.mesh.positions), obj.motion, obj.spin, -t0 - 50.0, t0 + span, 5
    )
    return scene, t0, {"object_speed": beta, "max_vertex_speed": speed}


def cases(
    tables: Sequence[int] = (1, 2),
    settings: BenchSettings | None = None,
    objects: Sequence[str] | None = None,
) -> list[Case]:
    """The rows of the tables, in the paper's order."""
    settings = settings or BenchSettings()
    out: list[Case] = []
    if 1 in tables:
        for name in TABLE1_OBJECTS:
            if objects is not None and name not in objects:
                continue
            for beta in BETAS:
                for mode in MODES:
                    scene, t0 = table1_scene(name, beta, settings, mode)
                    paper = PAPER_TABLE1[(name, beta)][mode]
                    out.append(Case(1, name, scene, t0, beta, mode, "phong", "camera", paper))
    if 2 in tables:
        for name in TABLE2_OBJECTS:
            if objects is not None and name not in objects:
                continue
            for motion in MOTIONS:
                for shading in SHADINGS:
                    scene, t0, notes = table2_scene(name, motion, shading, settings)
                    paper = PAPER_TABLE2[(name, motion)][shading]
                    beta = LINEAR_SPEED if motion == "linear" else ORBIT_SPEED
                    out.append(
                        Case(2, name, scene, t0, beta, "adaptive", shading, motion, paper, notes)
                    )
    if 3 in tables:
        for name in TABLE3_OBJECTS:
            if objects is not None and name not in objects:
                continue
            for motion in MOTIONS:
                for solver, guess in STRATEGIES[motion]:
                    scene, t0, notes = table2_scene(name, motion, "phong", settings, solver, guess)
                    beta = LINEAR_SPEED if motion == "linear" else ORBIT_SPEED
                    out.append(
                        Case(3, name, scene, t0, beta, "adaptive", "phong", motion, None, notes)
                    )
    if 4 in tables:
        from .bench_stages import table4_cases

        out.extend(table4_cases(settings, objects))
    if settings.precision is not None:
        for case in out:
            rt = dataclasses.replace(case.scene.retarded_time, precision=settings.precision)
            case.scene = case.scene.replace(retarded_time=rt)
    return out


# -- measurement ------------------------------------------------------------------------------


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def machine_info(renderer) -> dict[str, Any]:
    """GL renderer and version, CPU, core count, load average, Python and platform."""
    info = renderer.info()
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {
        "gl_vendor": info.get("GL_VENDOR"),
        "gl_renderer": info.get("GL_RENDERER"),
        "gl_version": info.get("GL_VERSION"),
        "cpu": _cpu_name(),
        "cpu_count": os.cpu_count(),
        "load_average": load,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def apparent_scene(renderer, scene: Scene, t: float) -> Scene:
    """The scene as the plain baseline draws it "where it appears": each object's mesh with
    its vertices at their apparent camera-frame positions at world time ``t`` (eq 3-5, with
    the retarded time of moving objects: :meth:`Renderer.project`), seen by a camera at rest
    at the origin with the same orientation and field of view. The plain pipeline then draws
    the same triangles over about the pixels the relativistic frame covers without
    tessellation (straight edges between the apparent corners). Normals are the object's
    turned by its rest orientation: the baseline's cost, not its colours, is what counts.
    """
    cam = frame_camera(scene, t)
    projected = renderer.project(scene, time=t, tessellation="off")
    objects = []
    for obj, proj in zip(scene.objects, projected, strict=True):
        q = proj["emission_offset"].astype(np.float64)  # h(t) - f(t^), world frame
        apparent, _ = camera_frame_directions(q, np.asarray(cam.velocity, dtype=np.float64))
        rotation = np.asarray(getattr(obj, "rotation", np.eye(3)), dtype=np.float64)
        mesh = meshes.Mesh(
            positions=apparent,
            normals=np.asarray(obj.mesh.normals, dtype=np.float64) @ rotation.T,
            triangles=obj.mesh.triangles,
            name=f"{obj.mesh.name} (apparent)",
        )
        objects.append(SceneObject(mesh=mesh, material=obj.material, name=obj.name))
    camera = Camera.uniform(forward=tuple(cam.forward), up=tuple(cam.up), fov_y=cam.fov_y)
    return scene.replace(camera=camera, objects=objects)


def _timed(ctx, query, call: Callable[[], Any], renderer=None):
    """(result, wall ms, GL timer ms or None, Python-side ms or None) of one frame, timed with
    the reusable timer ``query`` (moderngl cannot delete one). With ``renderer``, its
    ``prepare`` stage is timed too (an unsynchronised :class:`FrameProfile`)."""
    ctx.finish()
    profile = FrameProfile(ctx, synchronise=False)
    t0 = time.perf_counter()
    with query:
        if renderer is None:
            result = call()
        else:
            with profiling(renderer, profile):
                result = call()
    ctx.finish()
    wall = 1e3 * (time.perf_counter() - t0)
    try:
        gpu = query.elapsed / 1e6
    except Exception:  # a driver without timer queries
        gpu = None
    if gpu is not None and not (0.0 < gpu <= 1.05 * wall):
        gpu = None  # llvmpipe answers 0 or 2**32 - 1
    python = profile.frames[-1]["stage_ms"].get("prepare") if profile.frames else None
    return result, wall, gpu, python


def _stage_breakdown(renderer, call: Callable[[], Any]) -> dict[str, float | None]:
    """``compute_ms`` (compute shaders (1) and (2)) and ``readback_ms`` (the ``finish``
    stage: statistics, resolve and read-back) of one frame profiled with ``ctx.finish()``
    around each stage."""
    with profiling(renderer, FrameProfile(renderer.ctx)) as profile:
        call()
    if not profile.frames:
        return {"compute_ms": None, "readback_ms": None}
    ms = profile.frames[-1]["stage_ms"]
    compute = sum(ms.get(name, 0.0) for name in ("project", "edges", "factors"))
    return {"compute_ms": compute, "readback_ms": ms.get("finish")}


def _median(values: Sequence[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(statistics.median(vals)) if vals else None


def _least(values: Sequence[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(min(vals)) if vals else None


def _r(x: float | None, digits: int = 3) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def _coverage_size(size: tuple[int, int], width: int = 320) -> tuple[int, int]:
    """The size of the identification pass: at most ``width`` wide, same aspect."""
    w, h = size
    if w <= width:
        return w, h
    return width, max(1, round(h * width / w))


def measure(renderer, case: Case, settings: BenchSettings) -> dict[str, Any]:
    """Time one row; returns its record (:data:`RECORD_KEYS` and more)."""
    scene, ctx, size = case.scene, renderer.ctx, settings.size
    step = settings.frame_step
    mode = case.mode
    renderer.forget_history()

    def rel(t: float):
        return renderer.render(scene, time=t, size=size, tessellation=mode, wireframe=False)

    def plain(t: float):
        return renderer.render_plain(scene, time=t, size=size)

    apparent = apparent_scene(renderer, scene, case.start_time)

    def plain_apparent():
        return renderer.render_plain(apparent, time=0.0, size=size)

    stages: list[dict[str, float | None]] = []
    walls, gpus, pys, base_walls, base_gpus, app_walls = [], [], [], [], [], []
    result = base = app = None
    k = 0
    with ctx:
        timer = ctx.query(time=True)
        for i in range(settings.warmup):
            t = case.start_time + k * step
            if i == 0:  # driver variants, mesh uploads, both pipelines
                rel(t)
                plain(t)
                plain_apparent()
            else:
                stages.append(_stage_breakdown(renderer, lambda t=t: rel(t)))
            k += 1
        for _ in range(settings.frames):
            t = case.start_time + k * step
            result, wall, gpu, py = _timed(ctx, timer, lambda t=t: rel(t), renderer)
            walls.append(wall)
            gpus.append(gpu)
            pys.append(py)
            base, wall, gpu, _ = _timed(ctx, timer, lambda t=t: plain(t))
            base_walls.append(wall)
            base_gpus.append(gpu)
            app, wall, _, _ = _timed(ctx, timer, plain_apparent)
            app_walls.append(wall)
            k += 1
        last = case.start_time + (k - 1) * step
        if not stages:  # no warm-up frame to spare: one instrumented frame after the timing
            stages.append(_stage_breakdown(renderer, lambda: rel(last)))
        coverage = None
        if settings.coverage:
            ids = renderer.render(
                scene,
                time=last,
                size=_coverage_size(size),
                tessellation=mode,
                wireframe=False,
                samples=1,
                ids=True,
            ).object_ids
            coverage = float(np.mean(ids >= 0))
    base_coverage = float(np.mean(base.image.max(axis=-1) > 0.0))
    app_coverage = float(np.mean(app.image.max(axis=-1) > 0.0))
    apparent_ms = _median(app_walls)

    frame_ms = _median(walls)
    baseline_ms = _median(base_walls)
    stats = result.objects[0] if result.objects else None
    retarded = stats.retarded if stats is not None else None
    record: dict[str, Any] = {
        "table": case.table,
        "scene": case.scene_name,
        "triangles": result.triangles,
        "beta": case.beta,
        "mode": mode,
        "shading": case.shading,
        "motion": case.motion,
        "frame_ms": _r(frame_ms),
        "fps": _r(1e3 / frame_ms, 2),
        "primitives": result.primitives,
        "baseline_ms": _r(baseline_ms),
        "ratio": _r(frame_ms / baseline_ms, 4),
        "baseline_fps": _r(1e3 / baseline_ms, 2),
        "baseline_primitives": base.primitives,
        "apparent_baseline_ms": _r(apparent_ms),
        "ratio_apparent": _r(frame_ms / apparent_ms, 4),
        "apparent_baseline_coverage": _r(app_coverage, 4),
        "paper_fps": case.paper_fps,
        "frame_ms_min": _r(min(walls)),
        "frame_ms_max": _r(max(walls)),
        "baseline_ms_min": _r(min(base_walls)),
        "baseline_ms_max": _r(max(base_walls)),
        "gpu_ms": _r(_median(gpus)),
        "baseline_gpu_ms": _r(_median(base_gpus)),
        "python_ms": _r(_median(pys)),
        "compute_ms": _r(_least([b["compute_ms"] for b in stages])),
        "readback_ms": _r(_least([b["readback_ms"] for b in stages])),
        "camera_beta": float(np.linalg.norm(scene.camera.velocity_at(case.start_time))),
        "solver": retarded.solver if retarded else None,
        "initial_guess": retarded.initial_guess if retarded else None,
        "mean_iterations": _r(retarded.mean_iterations) if retarded else None,
        "max_iterations": retarded.max_iterations if retarded else None,
        "unconverged": retarded.unconverged if retarded else None,
        "coverage": _r(coverage, 4),
        "baseline_coverage": _r(base_coverage, 4),
        "width": size[0],
        "height": size[1],
        "samples": settings.samples,
        "frames": settings.frames,
        "warmup": settings.warmup,
        "cars": settings.train_cars if case.scene_name == "train" else None,
    }
    for key, value in case.notes.items():
        record[key] = _r(value, 4) if isinstance(value, float) else value
    return record


def _add_rest_ratio(rec: dict[str, Any], earlier: Sequence[dict[str, Any]]) -> None:
    """Table 1, β > 0: also the ratio to the baseline of the β = 0 row (same object, mode).

    The plain pipeline ignores the camera's velocity, so at β = 0.99 it looks from the
    camera's position without aberration and may see little of the object; the β = 0 scene's
    baseline shows a comparable amount of it.
    """
    rec["ratio_rest_baseline"] = None
    if rec["table"] != 1 or rec["beta"] == 0.0:
        return
    for other in earlier:
        same = (other["table"], other["scene"], other["mode"]) == (1, rec["scene"], rec["mode"])
        if same and other["beta"] == 0.0 and other["baseline_ms"]:
            rec["ratio_rest_baseline"] = _r(rec["frame_ms"] / other["baseline_ms"], 4)


def run_bench(
    tables: Sequence[int] = (1, 2),
    settings: BenchSettings | None = None,
    objects: Sequence[str] | None = None,
    renderer=None,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    on_start: Callable[[int, Case], None] | None = None,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Run the rows; returns (machine info, records).

    Parameters
    ----------
    tables : sequence of {1, 2, 3}
    settings : BenchSettings, optional
    objects : sequence of str, optional
        Only these objects (default all).
    renderer : Renderer, optional
        Default: a new one (released at the end).
    on_record, on_start : callable, optional
        Called with each finished record / before each row (index, case).
    """
    from .rasterizer import Renderer

    settings = settings or BenchSettings()
    own = renderer is None
    renderer = renderer or Renderer()
    try:
        machine = machine_info(renderer)
        records = []
        for index, case in enumerate(cases(tables, settings, objects)):
            if on_start is not None:
                on_start(index, case)
            if case.table == 4:
                from .bench_stages import measure_stages

                with renderer.ctx:
                    timer = renderer.ctx.query(time=True)

                def timed(call, timer=timer):
                    return _timed(renderer.ctx, timer, call)[:2]

                rec = measure_stages(renderer, case, settings, timed)
            else:
                rec = measure(renderer, case, settings)
            _add_rest_ratio(rec, records)
            records.append(rec)
            if on_record is not None:
                on_record(rec)
        try:
            machine["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
        except OSError:
            pass
    finally:
        if own:
            renderer.release()
    return machine, records


# -- output -----------------------------------------------------------------------------------


def _f(x: Any, fmt: str) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return format(x, fmt)


def _object_label(rec: dict[str, Any]) -> str:
    name = rec["scene"]
    if name == "train" and rec.get("cars") not in (None, 10):
        name = f"train, {rec['cars']} car{'s' if rec['cars'] != 1 else ''}"
    return f"{name} ({rec['triangles']:,})"


_MODE_LABEL = {"off": "off", "outline": "outline (eq 11)", "adaptive": "adaptive (eq 10)"}

TABLE1_HEADER = (
    "| object (triangles) | β | tessellation | primitives | frame ms | fps | baseline ms "
    "| ratio | ratio vs β=0 baseline | ratio vs apparent (cover %) | compute ms | Python ms "
    "| cover % | paper fps |\n"
    "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
)
TABLE2_HEADER = (
    "| object (triangles) | motion | shading | primitives | frame ms | fps | baseline ms "
    "| ratio | ratio vs apparent (cover %) | iter./vertex | compute ms | Python ms | cover % "
    "| paper fps |\n"
    "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
)

TABLE3_HEADER = (
    "| object (triangles) | motion | solver | initial guess | frame ms | compute ms "
    "| iter./vertex | max iter. | unconverged | primitives |\n"
    "|---|---|---|---|---:|---:|---:|---:|---:|---:|"
)

_TABLES = {
    1: ("Table 1: moving camera, objects at rest", TABLE1_HEADER),
    2: ("Table 2: camera at rest, moving objects (adaptive tessellation)", TABLE2_HEADER),
    3: ("Table 3: the retarded-time budget (table 2's scenes, Phong)", TABLE3_HEADER),
    4: (
        "Table 4: where a frame of moving objects spends its time (stages profiled)",
        TABLE4_HEADER,
    ),
}


def format_row(rec: dict[str, Any]) -> str:
    """One Markdown table row of a record."""
    if rec["table"] == 4:
        from .bench_stages import format_stages_row

        return format_stages_row(rec)
    cover = None if rec.get("coverage") is None else 100.0 * rec["coverage"]
    common = (
        f"| {rec['primitives']:,} | {_f(rec['frame_ms'], '.1f')} | {_f(rec['fps'], '.1f')} "
        f"| {_f(rec['baseline_ms'], '.1f')} | {_f(rec['ratio'], '.2f')} "
    )
    tail = (
        f"| {_f(rec.get('compute_ms'), '.1f')} | {_f(rec.get('python_ms'), '.2f')} "
        f"| {_f(cover, '.0f')} | {_f(rec.get('paper_fps'), 'd')} |"
    )
    app_cover = rec.get("apparent_baseline_coverage")
    apparent = (
        f"| {_f(rec.get('ratio_apparent'), '.2f')} "
        f"({_f(None if app_cover is None else 100.0 * app_cover, '.0f')}) "
    )
    if rec["table"] == 1:
        head = f"| {_object_label(rec)} | {rec['beta']:.2f} | {_MODE_LABEL[rec['mode']]} "
        rest = f"| {_f(rec.get('ratio_rest_baseline'), '.2f')} "
        return head + common + rest + apparent + tail
    it = rec.get("mean_iterations")
    motion = f"{rec['motion']} {rec['beta']:g}c"
    if rec["table"] == 3:
        return (
            f"| {_object_label(rec)} | {motion} | {rec.get('solver')} "
            f"| {rec.get('initial_guess')} | {_f(rec['frame_ms'], '.1f')} "
            f"| {_f(rec.get('compute_ms'), '.1f')} | {_f(it, '.2f')} "
            f"| {_f(rec.get('max_iterations'), 'd')} | {_f(rec.get('unconverged'), 'd')} "
            f"| {rec['primitives']:,} |"
        )
    head = f"| {_object_label(rec)} | {motion} | {rec['shading']} "
    return head + common + apparent + f"| {_f(it, '.2f')} " + tail


def format_machine(machine: dict[str, Any], settings: BenchSettings) -> str:
    w, h = settings.size
    load = machine.get("load_average")
    lines = [
        f"GL renderer: {machine['gl_renderer']} ({machine['gl_vendor']})",
        f"GL version: {machine['gl_version']}",
        f"CPU: {machine['cpu']}, {machine['cpu_count']} logical cores"
        + (f"; load average {' '.join(map(str, load))}" if load else ""),
        f"Python {machine['python']} on {machine['platform']}",
        f"{w}x{h}, {settings.samples} MSAA samples; {settings.warmup} warm-up + "
        f"{settings.frames} timed frames per row (median; wall clock with ctx.finish(), "
        "each frame followed by a baseline frame)",
    ]
    if settings.train_cars != 10:
        lines.append(f"train: {settings.train_cars} car(s) instead of the paper's 10")
    if settings.precision is not None:
        lines.append(f"retarded_time.precision = {settings.precision!r} in every scene")
    return "\n".join(lines)


def python_side_summary(records: Sequence[dict[str, Any]]) -> str:
    """One line per table: the Python-side time of a frame, cube against train."""
    lines = []
    for table in (1, 2):
        parts = []
        for name in ("cube", "train"):
            recs = [r for r in records if r["table"] == table and r["scene"] == name]
            ms = _median([r.get("python_ms") for r in recs])
            if recs and ms is not None:
                parts.append(f"{name} ({recs[0]['triangles']:,} triangles) {ms:.2f} ms")
        if len(parts) == 2:
            lines.append(f"Python-side time per frame, table {table} (median): " + ", ".join(parts))
    return "\n".join(lines)


def format_markdown(
    machine: dict[str, Any], records: Sequence[dict[str, Any]], settings: BenchSettings
) -> str:
    """The whole report: machine lines, the two tables, the Python-side summary."""
    out = [format_machine(machine, settings), ""]
    for table, (title, header) in _TABLES.items():
        rows = [r for r in records if r["table"] == table]
        if rows:
            out += [f"### {title}", "", header, *map(format_row, rows), ""]
    summary = python_side_summary(records)
    if summary:
        out.append(summary)
    return "\n".join(out).rstrip() + "\n"


def markdown_from_document(doc: dict[str, Any]) -> str:
    """The Markdown report of a saved ``--json`` document."""
    known = {f.name for f in dataclasses.fields(BenchSettings)}
    raw = {k: v for k, v in doc.get("settings", {}).items() if k in known}
    if "size" in raw:
        raw["size"] = tuple(raw["size"])
    text = format_markdown(doc["machine"], doc["records"], BenchSettings(**raw))
    if "seconds" in doc:
        text += f"\n{len(doc['records'])} rows in {doc['seconds']:.0f} s\n"
    return text


def _json_clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_clean(v) for v in value]
    return value


def main(
    size: tuple[int, int] | None = None,
    quick: bool = False,
    as_json: bool = False,
    frames: int | None = None,
    table: str = "all",
    warmup: int | None = None,
    samples: int | None = None,
    objects: Sequence[str] | None = None,
    stream=None,
    save_json: str | os.PathLike | None = None,
    precision: str | None = None,
) -> int:
    """``terrell bench``: print the tables (Markdown) or, with ``as_json``, one JSON object
    ``{"machine": ..., "settings": ..., "seconds": ..., "records": [...]}``; returns 0.

    ``save_json``: also write that JSON object to this file.
    """
    from .progress import Progress

    stream = stream or sys.stdout
    if quick:
        settings = BenchSettings.quick(size, frames)
    else:
        settings = BenchSettings(size=size or (1280, 720))
        if frames is not None:
            settings.frames = frames
    if warmup is not None:
        settings.warmup = warmup
    if samples is not None:
        settings.samples = samples
    settings.precision = precision
    if settings.frames < 1 or settings.warmup < 0:
        raise ValueError("--frames must be >= 1 and --warmup >= 0")
    tables = (1, 2, 3, 4) if table == "all" else (int(table),)
    n_rows = len(cases(tables, settings, objects))

    from .rasterizer import Renderer

    renderer = Renderer()
    machine = machine_info(renderer)
    started = time.monotonic()
    if not as_json:
        stream.write(format_machine(machine, settings) + "\n\n")
        stream.flush()
    current = {"table": None}

    with Progress(n_rows, "bench") as progress:

        def on_start(index: int, case: Case) -> None:
            label = case.mode if case.table == 1 else f"{case.motion} {case.shading}"
            if case.table == 3:
                rt = case.scene.retarded_time
                label = f"{case.motion} {rt.solver} {rt.initial_guess}"
            progress.step(f"table {case.table} {case.scene_name} {case.beta:g} {label}")
            if as_json or current["table"] == case.table:
                return
            if current["table"] is not None:
                stream.write("\n")
            current["table"] = case.table
            title, header = _TABLES[case.table]
            stream.write(f"### {title}\n\n{header}\n")
            stream.flush()

        def on_record(rec: dict[str, Any]) -> None:
            progress.advance()
            if not as_json:
                stream.write(format_row(rec) + "\n")
                stream.flush()

        machine, records = run_bench(
            tables, settings, objects, renderer=renderer, on_record=on_record, on_start=on_start
        )
    renderer.release()
    elapsed = round(time.monotonic() - started, 1)  # as saved, so a re-print reads the same
    doc = {
        "machine": machine,
        "settings": {**dataclasses.asdict(settings), "tables": list(tables)},
        "seconds": elapsed,
        "records": records,
    }
    text = json.dumps(_json_clean(doc), indent=1) + "\n"
    if save_json is not None:
        with open(save_json, "w", encoding="utf-8") as fh:
            fh.write(text)
    if as_json:
        stream.write(text)
    else:
        summary = python_side_summary(records)
        stream.write("\n" + (summary + "\n" if summary else ""))
        stream.write(f"{len(records)} rows in {elapsed:.0f} s\n")
    return 0
