"""Load and validate TOML scene files (format: docs/scene-format.md).

Every problem is reported as one :class:`~terrell.errors.SceneError` whose ``str`` is a
single line ``"FILE: FIELD: REASON"``, for example::

    scene.toml: camera.velocity: speed |v| = 1.2 must be < 1 (units of c)
    scene.toml: objects[0].motion.radius: must be > 0, got 0
    scene.toml: line 3, column 7: Invalid value
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..errors import SceneError
from ..physics.motion import (
    CircularOrbit,
    ConstantSpin,
    HyperbolicMotion,
    KeyframedObjectMotion,
    KeyframedSpin,
    UniformVelocity,
    unit_vector,
)
from ..physics.reflectance import LIGHT_SPECTRA
from ..physics.worldlines import KeyframedMotion, KeyframedOrientation, Orientation, UniformMotion
from ..tolerances import HYPERBOLIC_PARALLEL_RTOL
from .appearance import effects_from_table, material_colour
from .meshes import BUILTIN_SHAPES, Mesh, builtin_mesh
from .model import (
    MAX_IMAGE_SIZE,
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
    _wrap,
    check_bool,
    check_choice,
    check_direction,
    check_exposure,
    check_int,
    check_name,
    check_real,
    check_speed,
    check_temperature,
    check_vector,
    check_view,
    describe,
    euler_rotation,
    read_mesh_file,
    sized_mesh,
    validate_scene,
)
from .ranges import MAX_ACCELERATION, MIN_SIZE
from .sky import sky_from_table

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["load_scene", "loads_scene", "scene_from_dict"]

T = TypeVar("T")

#: The fields each table accepts, in the order docs/scene-format.md lists them.
TOP_FIELDS = (
    "image",
    "camera",
    "lights",
    "objects",
    "retarded_time",
    "sky",
    "animation",
    "effects",
)
IMAGE_FIELDS = (
    "width",
    "height",
    "background",
    "tessellation",
    "samples",
    "exposure",
    "wireframe",
    "wireframe_color",
    "max_tessellation",
    "shading",
)
RETARDED_TIME_FIELDS = ("solver", "initial_guess", "tolerance", "max_iterations", "precision")
ANIMATION_FIELDS = ("start", "end", "fps", "speed")
CAMERA_FIELDS = ("time", "position", "velocity", "forward", "up", "fov_y", "near", "keyframes")
KEYFRAME_FIELDS = ("time", "position", "velocity", "forward", "up")
LIGHT_FIELDS = ("direction", "temperature", "intensity", "spectrum")
OBJECT_FIELDS = (
    "name",
    "shape",
    "mesh",
    "size",
    "cars",
    "position",
    "rotation",
    "velocity",
    "motion",
    "spin",
    "material",
)
MATERIAL_FIELDS = (
    "temperature",
    "ambient",
    "diffuse",
    "specular",
    "shininess",
    "emission",
    "blink_period",
    "blink_duty",
    "color",
    "texture",
)
#: Values of ``objects.motion.type``, and the fields each type accepts.
MOTION_TYPES = ("orbit", "hyperbolic", "keyframes")
MOTION_FIELDS = {
    "orbit": ("type", "centre", "radius", "speed", "axis", "phase"),
    "hyperbolic": ("type", "velocity", "acceleration"),
    "keyframes": ("type", "keyframes"),
}
OBJECT_KEYFRAME_FIELDS = ("time", "position", "velocity")
SPIN_FIELDS = ("axis", "rate", "keyframes")
SPIN_KEYFRAME_FIELDS = ("time", "rotation")

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_TOML_AT = re.compile(r"^(?P<msg>.*) \(at line (?P<line>\d+), column (?P<col>\d+)\)$", re.S)
_TOML_END = re.compile(r"^(?P<msg>.*) \(at end of document\)$", re.S)


# --------------------------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------------------------


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file.

    Parameters
    ----------
    path : str or Path
        The scene file. Mesh paths in it are relative to its directory.

    Returns
    -------
    Scene
        With ``scene.path`` set to ``path``.

    Raises
    ------
    SceneError
        For an unreadable file, a TOML syntax error, or any invalid field; ``str`` is one
        line ``"<path>: <field>: <reason>"``.
    """
    path = Path(path)
    label = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SceneError("cannot read scene file: file not found", None, label) from None
    except IsADirectoryError:
        raise SceneError("cannot read scene file: is a directory", None, label) from None
    except PermissionError:
        raise SceneError("cannot read scene file: permission denied", None, label) from None
    except OSError as exc:  # file name too long, I/O error...
        reason = exc.strerror or type(exc).__name__
        raise SceneError(f"cannot read scene file: {reason}", None, label) from None
    except ValueError as exc:  # a NUL byte in the path
        raise SceneError(f"cannot read scene file: {exc}", None, label) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(
            f"cannot read scene file: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
            f"{exc.start})",
            None,
            label,
        ) from None
    return loads_scene(text, path=path)


def loads_scene(
    text: str | bytes, path: str | Path | None = None, base_dir: str | Path | None = None
) -> Scene:
    """Parse and validate a scene from TOML text.

    Parameters
    ----------
    text : str or bytes
        TOML source (bytes are decoded as UTF-8).
    path : str or Path, optional
        The file the text came from: names it in messages (default ``"<string>"``) and is
        stored as ``scene.path``.
    base_dir : str or Path, optional
        Directory relative mesh paths are resolved against. Default: the directory of
        ``path``, else the current directory.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For a TOML syntax error (``"line L, column C: <reason>"``) or an invalid field.
    """
    label = "<string>" if path is None else str(path)
    if isinstance(text, (bytes, bytearray)):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise SceneError(
                f"not UTF-8 text (byte 0x{text[exc.start]:02x} at offset {exc.start})",
                None,
                label,
            ) from None
    if not isinstance(text, str):
        raise SceneError(f"scene text must be a string, got {describe(text)}", None, label)
    data = _parse_toml(text, label)
    return _build(data, path, base_dir, label)


def scene_from_dict(
    data: Mapping[str, Any], path: str | Path | None = None, base_dir: str | Path | None = None
) -> Scene:
    """Validate a scene given as nested dicts and lists (the parsed TOML structure).

    Parameters
    ----------
    data : mapping
        Top-level table with ``image``, ``camera``, ``lights`` and ``objects`` entries, as
        ``tomllib`` would return them (tuples are accepted for arrays).
    path : str or Path, optional
        File to name in messages and store as ``scene.path``.
    base_dir : str or Path, optional
        Directory relative mesh paths are resolved against (default: the directory of
        ``path``, else the current directory).

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For the first invalid field.
    """
    return _build(data, path, base_dir, None if path is None else str(path))


# --------------------------------------------------------------------------------------------
# Building
# --------------------------------------------------------------------------------------------


def _build(
    data: Any, path: str | Path | None, base_dir: str | Path | None, label: str | None
) -> Scene:
    if base_dir is not None:
        base = Path(base_dir).expanduser()
    elif path is not None:
        base = Path(path).expanduser().parent
    else:
        base = Path.cwd()
    try:
        scene = _scene(data, base)
        scene.path = None if path is None else Path(path)
        validate_scene(scene)
    except SceneError as err:
        raise (err if label is None else err.with_file(label)) from None
    return scene


def _parse_toml(text: str, label: str) -> dict[str, Any]:
    """``tomllib.loads``, its own limits included, every failure a SceneError of ``label``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(_toml_reason(exc), None, label) from None
    except RecursionError:
        raise SceneError(
            "invalid TOML: arrays or inline tables nested too deeply for the parser", None, label
        ) from None
    except ValueError as exc:  # an integer literal beyond int()'s digit limit
        reason = " ".join(str(exc).split()) or "unreadable value"
        if "digits" in reason:
            limit = getattr(sys, "get_int_max_str_digits", lambda: 4300)()
            reason = f"an integer literal has more than {limit} digits"
        raise SceneError(f"invalid TOML: {reason}", None, label) from None


def _toml_reason(exc: Exception) -> str:
    msg = getattr(exc, "msg", None)
    line = getattr(exc, "lineno", None)
    col = getattr(exc, "colno", None)
    if isinstance(msg, str) and isinstance(line, int) and isinstance(col, int):
        return f"line {line}, column {col}: {msg}"
    text = str(exc)
    m = _TOML_AT.match(text)
    if m:
        return f"line {m['line']}, column {m['col']}: {m['msg']}"
    m = _TOML_END.match(text)
    if m:
        return f"end of file: {m['msg']}"
    return f"invalid TOML: {text}"


def _key(parent: str | None, key: Any) -> str:
    """Field path ``parent.key``, quoting keys that are not bare TOML keys."""
    k = str(key)
    if not _BARE_KEY.fullmatch(k):
        k = '"' + k.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    return k if not parent else f"{parent}.{k}"


def _table(value: Any, where: str | None, fields: Sequence[str]) -> Mapping[str, Any]:
    """Check ``value`` is a table whose keys are all in ``fields``."""
    if not isinstance(value, Mapping):
        raise SceneError(f"must be a table, got {describe(value)}", where or "scene")
    for key in value:
        if key not in fields:
            raise SceneError(
                f"unknown field (expected one of: {', '.join(fields)})", _key(where, key)
            )
    return value


def _array_of_tables(value: Any, where: str, sections: bool = True) -> list[Any]:
    if not isinstance(value, (list, tuple)):
        hint = f" ([[{where}]] sections)" if sections else ""
        raise SceneError(f"must be an array of tables{hint}, got {describe(value)}", where)
    return list(value)


def _get(
    table: Mapping[str, Any], key: str, where: str, default: T, check: Callable[[Any, str], T]
) -> T:
    """``check(table[key], "where.key")`` when the key is present, else ``default``."""
    if key not in table:
        return default
    return check(table[key], f"{where}.{key}")


def _real(**bounds: Any) -> Callable[[Any, str], float]:
    return lambda v, f: check_real(v, f, **bounds)


def _vec(**opts: Any) -> Callable[[Any, str], np.ndarray]:
    return lambda v, f: check_vector(v, f, **opts)


def _scene(data: Any, base: Path) -> Scene:
    top = _table(data, None, TOP_FIELDS)
    image = _image(top.get("image", {}))
    retarded_time = _retarded_time(top.get("retarded_time", {}))
    if "camera" not in top:
        raise SceneError("missing required table", "camera")
    camera = _camera(top["camera"])
    lights = [
        _light(item, f"lights[{i}]")
        for i, item in enumerate(_array_of_tables(top.get("lights", []), "lights"))
    ]
    items = _array_of_tables(top.get("objects", []), "objects")
    if not items:
        raise SceneError("at least one object is required", "objects")
    objects = [_object(item, f"objects[{i}]", i, base) for i, item in enumerate(items)]
    sky = sky_from_table(top["sky"], base) if "sky" in top else None
    return Scene(
        image=image,
        camera=camera,
        lights=lights,
        objects=objects,
        retarded_time=retarded_time,
        sky=sky,
        animation=_animation(top.get("animation", {})),
        effects=effects_from_table(top.get("effects", {})),
    )


def _samples(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value not in MSAA_SAMPLES:
        raise SceneError(
            f"must be one of {', '.join(map(str, MSAA_SAMPLES))}, got {describe(value)}", where
        )
    return int(value)


def _mode(value: Any, where: str) -> str:
    return check_choice(value, where, TESSELLATION_MODES)


def _color(value: Any, where: str) -> tuple[float, float, float]:
    r, g, b = check_vector(value, where, nonnegative=True).tolist()
    return (r, g, b)


def _image(value: Any) -> ImageSettings:
    w = "image"
    t = _table(value, w, IMAGE_FIELDS)
    d = ImageSettings()

    def size(v: Any, f: str) -> int:
        return check_int(v, f, low=1, high=MAX_IMAGE_SIZE)

    return ImageSettings(
        width=_get(t, "width", w, d.width, size),
        height=_get(t, "height", w, d.height, size),
        background=_get(t, "background", w, d.background, _color),
        tessellation=_get(t, "tessellation", w, d.tessellation, _mode),
        samples=_get(t, "samples", w, d.samples, _samples),
        exposure=_get(t, "exposure", w, d.exposure, check_exposure),
        wireframe=_get(t, "wireframe", w, d.wireframe, check_bool),
        wireframe_color=_get(t, "wireframe_color", w, d.wireframe_color, _color),
        max_tessellation=_get(
            t, "max_tessellation", w, d.max_tessellation, lambda v, f: check_int(v, f, low=1)
        ),
        shading=_get(t, "shading", w, d.shading, lambda v, f: check_choice(v, f, SHADING_MODES)),
    )


def _retarded_time(value: Any) -> RetardedTimeSettings:
    w = "retarded_time"
    t = _table(value, w, RETARDED_TIME_FIELDS)
    d = RetardedTimeSettings()

    def solver(v: Any, f: str) -> str:
        return check_choice(v, f, RETARDED_TIME_SOLVERS, "solver")

    def guess(v: Any, f: str) -> str:
        return check_choice(v, f, RETARDED_TIME_GUESSES, "initial guess")

    return RetardedTimeSettings(
        solver=_get(t, "solver", w, d.solver, solver),
        initial_guess=_get(t, "initial_guess", w, d.initial_guess, guess),
        tolerance=_get(t, "tolerance", w, d.tolerance, _real(low=0.0, low_open=True)),
        max_iterations=_get(
            t, "max_iterations", w, d.max_iterations, lambda v, f: check_int(v, f, low=1)
        ),
        precision=_get(
            t,
            "precision",
            w,
            d.precision,
            lambda v, f: check_choice(v, f, RETARDED_TIME_PRECISIONS, "precision"),
        ),
    )


def _animation(value: Any) -> AnimationSettings:
    """``[animation]``: the defaults of ``terrell animate`` (end > start: validate_scene)."""
    w = "animation"
    t = _table(value, w, ANIMATION_FIELDS)
    d = AnimationSettings()
    return AnimationSettings(
        start=_get(t, "start", w, d.start, _real()),
        end=_get(t, "end", w, d.end, _real()),
        fps=_get(t, "fps", w, d.fps, _real(low=0.0, low_open=True, high=1000.0)),
        speed=_get(t, "speed", w, d.speed, _real(low=0.0, low_open=True)),
    )


def _camera(value: Any) -> Camera:
    w = "camera"
    t = _table(value, w, CAMERA_FIELDS)
    d = Camera()
    time = _get(t, "time", w, d.time, _real())
    fov_y = _get(t, "fov_y", w, d.fov_y, _real(low=0.0, low_open=True, high=180.0, high_open=True))
    near = _get(t, "near", w, d.near, _real(low=0.0, low_open=True))

    orientation: Orientation | KeyframedOrientation | None = None
    if "keyframes" in t:
        for key in ("position", "velocity"):
            if key in t:
                raise SceneError(
                    "cannot be combined with camera.keyframes (give position/velocity or "
                    "keyframes)",
                    f"{w}.{key}",
                )
        worldline, orientation = _keyframes(t["keyframes"], f"{w}.keyframes")
        if orientation is not None:
            for key in ("forward", "up"):
                if key in t:
                    raise SceneError(
                        "cannot be combined with keyframes that carry forward and up", f"{w}.{key}"
                    )
    else:
        position = _get(t, "position", w, np.zeros(3), _vec())
        velocity = _get(t, "velocity", w, np.zeros(3), _vec())
        check_speed(velocity, f"{w}.velocity")
        worldline = _wrap(lambda: UniformMotion(position, velocity), f"{w}.velocity")

    if orientation is None:
        forward = _get(t, "forward", w, np.array([0.0, 0.0, -1.0]), check_direction)
        up = _get(t, "up", w, np.array([0.0, 1.0, 0.0]), check_direction)
        check_view(forward, up, f"{w}.up")
        orientation = _wrap(lambda: Orientation(forward, up), f"{w}.up")
    return Camera(time=time, worldline=worldline, orientation=orientation, fov_y=fov_y, near=near)


def _timed(
    value: Any, where: str, fields: Sequence[str], required: Sequence[str]
) -> Iterator[tuple[str, Mapping[str, Any], float]]:
    """Check a keyframe list: >= 2 inline tables with ``fields``, strictly increasing times.

    Yields ``(field path, table, time)`` one keyframe at a time, so that errors come in file
    order.
    """
    items = _array_of_tables(value, where, sections=False)
    if len(items) < 2:
        raise SceneError(f"at least 2 keyframes are needed, got {len(items)}", where)
    last: float | None = None
    for i, item in enumerate(items):
        k = f"{where}[{i}]"
        t = _table(item, k, fields)
        for key in required:
            if key not in t:
                raise SceneError("missing required field", f"{k}.{key}")
        time = check_real(t["time"], f"{k}.time")
        if last is not None and not time > last:
            raise SceneError(
                f"keyframe times must be strictly increasing, got {time:g} after {last:g}",
                f"{k}.time",
            )
        last = time
        yield k, t, time


def _optional_velocity(t: Mapping[str, Any], k: str) -> np.ndarray | None:
    if "velocity" not in t:
        return None
    v = check_vector(t["velocity"], f"{k}.velocity")
    check_speed(v, f"{k}.velocity")
    return v


def _keyframes(value: Any, where: str) -> tuple[KeyframedMotion, KeyframedOrientation | None]:
    times: list[float] = []
    positions: list[np.ndarray] = []
    velocities: list[np.ndarray | None] = []
    views: list[tuple[np.ndarray, np.ndarray] | None] = []
    for k, t, time in _timed(value, where, KEYFRAME_FIELDS, ("time", "position")):
        times.append(time)
        positions.append(check_vector(t["position"], f"{k}.position"))
        velocities.append(_optional_velocity(t, k))
        if ("forward" in t) != ("up" in t):
            missing = "up" if "forward" in t else "forward"
            raise SceneError("missing (forward and up must be given together)", f"{k}.{missing}")
        if "forward" in t:
            fw = check_direction(t["forward"], f"{k}.forward")
            up = check_direction(t["up"], f"{k}.up")
            check_view(fw, up, f"{k}.up")
            views.append((fw, up))
        else:
            views.append(None)

    _all_or_none(velocities, where, "velocity")
    _all_or_none(views, where, "forward")
    given_v = [v for v in velocities if v is not None]
    motion = _wrap(lambda: KeyframedMotion(times, positions, given_v or None), where, "keyframes: ")
    orientation = None
    if views[0] is not None:
        fws = [v[0] for v in views if v is not None]
        ups = [v[1] for v in views if v is not None]
        orientation = _wrap(lambda: KeyframedOrientation(times, fws, ups), where, "keyframes: ")
    return motion, orientation


def _all_or_none(values: Sequence[Any], where: str, key: str) -> None:
    given = [v is not None for v in values]
    if any(given) and not all(given):
        i = given.index(False)
        what = "forward and up" if key == "forward" else key
        raise SceneError(
            f"missing (give {what} in every keyframe or in none)", f"{where}[{i}].{key}"
        )


def _light(value: Any, where: str) -> Light:
    t = _table(value, where, LIGHT_FIELDS)
    d = Light()
    return Light(
        direction=_get(t, "direction", where, d.direction, check_direction),
        temperature=_get(t, "temperature", where, d.temperature, check_temperature),
        intensity=_get(t, "intensity", where, d.intensity, _real(low=0.0)),
        spectrum=_get(
            t, "spectrum", where, d.spectrum, lambda v, f: check_choice(v, f, LIGHT_SPECTRA)
        ),
    )


def _material(value: Any, where: str, base: Path) -> Material:
    t = _table(value, where, MATERIAL_FIELDS)
    d = Material()
    rgb = material_colour(t, where, base)  # color / texture (terrell.scene.appearance)
    nonneg = _real(low=0.0)
    return Material(
        temperature=_get(t, "temperature", where, d.temperature, check_temperature),
        ambient=_get(t, "ambient", where, d.ambient, nonneg),
        diffuse=_get(t, "diffuse", where, d.diffuse, nonneg),
        specular=_get(t, "specular", where, d.specular, nonneg),
        shininess=_get(t, "shininess", where, d.shininess, nonneg),
        emission=_get(t, "emission", where, d.emission, nonneg),
        blink_period=_get(t, "blink_period", where, d.blink_period, nonneg),
        blink_duty=_get(
            t, "blink_duty", where, d.blink_duty, _real(low=0.0, low_open=True, high=1.0)
        ),
        **rgb,
    )


def _mesh_string(value: Any, where: str) -> str:
    if not isinstance(value, str):
        raise SceneError(f"must be a string (a mesh file path), got {describe(value)}", where)
    if not value.strip():
        raise SceneError("must not be empty", where)
    return value


def _object(value: Any, where: str, index: int, base: Path) -> SceneObject:
    t = _table(value, where, OBJECT_FIELDS)
    if "shape" in t and "mesh" in t:
        raise SceneError("give exactly one of shape and mesh, not both", where)
    if "shape" not in t and "mesh" not in t:
        raise SceneError("missing shape or mesh (give exactly one)", where)
    shape: str | None = None
    raw_mesh: str | None = None
    if "shape" in t:
        shape = check_choice(t["shape"], f"{where}.shape", BUILTIN_SHAPES, "shape")
    else:
        raw_mesh = _mesh_string(t["mesh"], f"{where}.mesh")
    name = _get(t, "name", where, None, check_name)
    size = _get(t, "size", where, 1.0, _real(low=MIN_SIZE))
    cars = _get(t, "cars", where, None, lambda v, f: check_int(v, f, low=1, high=50))
    if cars is not None and shape != "train":
        raise SceneError('only a train has cars (shape = "train")', f"{where}.cars")
    position = _get(t, "position", where, np.zeros(3), _vec())
    angles = _get(t, "rotation", where, np.zeros(3), _vec())
    rotation = euler_rotation(angles)
    motion = _object_motion(t, where, position)
    spin = None if "spin" not in t else _spin(t["spin"], f"{where}.spin", rotation)
    material = _material(t.get("material", {}), f"{where}.material", base)

    mesh_path: str | None = None
    if shape is not None:
        mesh = sized_mesh(lambda: builtin_mesh(shape, size, cars=cars), size, f"{where}.size")
        stem = shape
    else:
        assert raw_mesh is not None
        file, unscaled = _mesh_file(raw_mesh, base, f"{where}.mesh")
        mesh = sized_mesh(lambda: unscaled.scaled(size), size, f"{where}.size")
        mesh_path = str(file)
        stem = file.stem or "mesh"
    return SceneObject(
        mesh=mesh,
        position=position if motion is None else None,
        rotation=rotation if spin is None else None,
        material=material,
        name=name if name is not None else f"{stem}_{index}",
        shape=shape,
        mesh_path=mesh_path,
        size=size,
        motion=motion,
        spin=spin,
    )


def _mesh_file(raw: str, base: Path, where: str) -> tuple[Path, Mesh]:
    """The resolved path and the mesh of ``objects[i].mesh``; any failure a SceneError."""
    try:
        file = Path(raw).expanduser()
        if not file.is_absolute():
            file = base / file
        mesh = read_mesh_file(file, raw, where)
        return file.resolve(), mesh
    except SceneError:
        raise
    except (OSError, ValueError, RuntimeError) as exc:  # too long, NUL byte, ~user unknown
        reason = getattr(exc, "strerror", None) or " ".join(str(exc).split()) or "bad path"
        shown = raw if len(raw) <= 60 else raw[:57] + "..."
        raise SceneError(f"cannot read mesh {shown!r}: {reason}", where) from None


def _object_motion(t: Mapping[str, Any], where: str, position: np.ndarray) -> ObjectMotion | None:
    """The motion of an ``[[objects]]`` entry: from ``velocity`` or ``motion``; None: at rest."""
    if "velocity" in t and "motion" in t:
        raise SceneError(
            f"cannot be combined with {where}.motion (give velocity or motion)", f"{where}.velocity"
        )
    if "velocity" in t:
        velocity = check_vector(t["velocity"], f"{where}.velocity")
        check_speed(velocity, f"{where}.velocity")
        return _wrap(lambda: UniformVelocity(position, velocity), f"{where}.velocity")
    if "motion" not in t:
        return None
    w = f"{where}.motion"
    m = t["motion"]
    if not isinstance(m, Mapping):
        raise SceneError(f"must be a table, got {describe(m)}", w)
    if "type" not in m:
        raise SceneError(f"missing required field (one of: {', '.join(MOTION_TYPES)})", f"{w}.type")
    kind = check_choice(m["type"], f"{w}.type", MOTION_TYPES, "motion type")
    m = _table(m, w, MOTION_FIELDS[kind])
    if kind in ("orbit", "keyframes") and "position" in t:
        what = "an orbit" if kind == "orbit" else "keyframed motion"
        raise SceneError(
            f"cannot be combined with {what} ({w} gives the position)", f"{where}.position"
        )
    if kind == "orbit":
        return _orbit(m, w)
    if kind == "hyperbolic":
        return _hyperbolic(m, w, position)
    return _object_keyframes(m, w)


def _required(t: Mapping[str, Any], key: str, where: str, check: Callable[[Any, str], T]) -> T:
    if key not in t:
        raise SceneError("missing required field", f"{where}.{key}")
    return check(t[key], f"{where}.{key}")


def _speed(value: Any, where: str) -> float:
    speed = check_real(value, where, low=0.0, low_open=True)
    if not speed < 1.0:
        raise SceneError(f"speed {describe(value)} must be < 1 (units of c)", where)
    return speed


def _orbit(m: Mapping[str, Any], w: str) -> CircularOrbit:
    centre = _required(m, "centre", w, _vec())
    radius = _required(m, "radius", w, _real(low=0.0, low_open=True))
    speed = _required(m, "speed", w, _speed)
    axis = _get(m, "axis", w, np.array([0.0, 1.0, 0.0]), check_direction)
    phase = _get(m, "phase", w, 0.0, _real())
    return _wrap(lambda: CircularOrbit(centre, radius, speed, axis=axis, phase_deg=phase), w)


def _hyperbolic(m: Mapping[str, Any], w: str, position: np.ndarray) -> HyperbolicMotion:
    velocity = _get(m, "velocity", w, np.zeros(3), _vec())
    check_speed(velocity, f"{w}.velocity")
    acceleration = _required(m, "acceleration", w, _vec())
    if float(np.abs(acceleration).max()) > MAX_ACCELERATION:
        raise SceneError(
            f"components must be within ±{MAX_ACCELERATION:g} (units of c per unit time)",
            f"{w}.acceleration",
        )
    v_dir, a_dir = unit_vector(velocity), unit_vector(acceleration)
    if v_dir is not None and a_dir is not None:
        if np.linalg.norm(np.cross(v_dir, a_dir)) > HYPERBOLIC_PARALLEL_RTOL:
            raise SceneError(
                "must be parallel to the acceleration, or zero (hyperbolic motion is along a "
                "straight line)",
                f"{w}.velocity",
            )
    return _wrap(lambda: HyperbolicMotion(position, velocity, acceleration), w)


def _object_keyframes(m: Mapping[str, Any], w: str) -> KeyframedObjectMotion:
    where = f"{w}.keyframes"
    if "keyframes" not in m:
        raise SceneError("missing required field", where)
    times: list[float] = []
    positions: list[np.ndarray] = []
    velocities: list[np.ndarray | None] = []
    for k, t, time in _timed(m["keyframes"], where, OBJECT_KEYFRAME_FIELDS, ("time", "position")):
        times.append(time)
        positions.append(check_vector(t["position"], f"{k}.position"))
        velocities.append(_optional_velocity(t, k))
    _all_or_none(velocities, where, "velocity")
    given_v = [v for v in velocities if v is not None]
    return _wrap(
        lambda: KeyframedObjectMotion(times, positions, given_v or None), where, "keyframes: "
    )


def _spin(value: Any, w: str, rotation: np.ndarray) -> Spin:
    """``[objects.spin]``: a ConstantSpin or KeyframedSpin starting from ``rotation``."""
    t = _table(value, w, SPIN_FIELDS)
    if "keyframes" in t:
        for key in ("axis", "rate"):
            if key in t:
                raise SceneError(
                    f"cannot be combined with {w}.keyframes (give axis and rate, or keyframes)",
                    f"{w}.{key}",
                )
        where = f"{w}.keyframes"
        times: list[float] = []
        rotations: list[np.ndarray] = []
        for k, kf, time in _timed(
            t["keyframes"], where, SPIN_KEYFRAME_FIELDS, SPIN_KEYFRAME_FIELDS
        ):
            times.append(time)
            rotations.append(
                euler_rotation(check_vector(kf["rotation"], f"{k}.rotation")) @ rotation
            )
        return _wrap(lambda: KeyframedSpin(times, rotations), where, "keyframes: ")
    if "rate" not in t:
        raise SceneError("missing required field (give axis and rate, or keyframes)", f"{w}.rate")
    axis = _get(t, "axis", w, np.array([0.0, 1.0, 0.0]), check_direction)
    rate = check_real(t["rate"], f"{w}.rate")
    return _wrap(lambda: ConstantSpin(axis, rate, initial=rotation), w)
