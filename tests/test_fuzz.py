"""Property-based test of the scene-file contract, with Hypothesis.

Every scene file gets either a :class:`~terrell.errors.SceneError` whose message is one line
naming the file (and the field, where a field is at fault), or a finite image of the
requested size. Generated files: valid scenes with values at and beyond every documented
boundary (docs/scene-format.md), the same with one field replaced by junk, removed or
misspelt, mesh files broken in the ways mesh files break, and byte-level corruptions
(truncation, inserted bytes, invalid UTF-8, the TOML parser's own limits).

The fast profile runs in the normal suite (a fixed set of examples, tiny images); the long
profile (``./run.sh fuzz``, marker ``fuzz_long``) draws thousands of fresh ones.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from terrell.errors import SceneError, SceneWarning
from terrell.physics.motion import contract
from terrell.scene import load_scene
from terrell.scene.meshes import builtin_mesh
from terrell.scene.model import euler_rotation

WIDTH, HEIGHT = 16, 12
SHAPES = ("cube", "sphere", "grid", "train")

# -- values ------------------------------------------------------------------------------------

INF, NAN = math.inf, math.nan
#: Values no real field accepts.
NOT_FINITE = (INF, -INF, NAN)
_junk = st.one_of(
    st.booleans(),
    st.text(max_size=8),
    st.integers(-(2**70), 2**70),
    st.just([]),
    st.lists(st.integers(-3, 3), max_size=4),
    st.just({"a": 1}),
    st.sampled_from([*NOT_FINITE, 5e-324, -1e300, 1e300, 3.5e38, 0.0]),
)


def mostly(valid, invalid):
    """``valid`` alone: a generated scene is valid up to its boundaries; ``invalid`` lists
    what is just beyond them, which :func:`mutated` puts in one field (:data:`BEYOND`)."""
    BEYOND.append(invalid)
    return valid


#: Values just beyond the documented boundaries (filled by :func:`mostly`).
BEYOND: list = []


def near(*edges, low=None, high=None):
    """The documented edges themselves, or a value between ``low`` and ``high``."""
    inside = [st.sampled_from(edges)]
    if low is not None:
        inside.append(st.floats(low, high))
    return st.one_of(*inside)


def bad(*values):
    return st.sampled_from([*values, *NOT_FINITE])


#: A few temperatures only: each new one costs the renderer its Doppler tables (seconds).
temperatures = mostly(near(1e-3, 500.0, 6500.0, 1e6), bad(5e-324, 0.0, -1.0, 1e6 + 1))
scales = mostly(
    near(0.0, 5e-324, 1e-300, 0.5, 1.0, 10.0, 1e12, low=0.0, high=3.0),
    bad(-1e-300, 1.0001e12, 3.5e38),
)
shininesses = mostly(near(0.0, 1.0, 32.0, 1e6, low=0.0, high=100.0), bad(-1.0, 1e7, 1e300))
coordinates = mostly(near(0.0, 1e-300, -1e9, 1e9, 1e3, low=-10.0, high=10.0), bad(1.0001e9, 1e300))
times = mostly(near(0.0, -1e9, 1e9, 5e-324, low=-30.0, high=30.0), bad(2e9, -1e300))
reals = st.one_of(st.floats(-20.0, 20.0), st.floats(allow_nan=True, allow_infinity=True))


@st.composite
def vectors(draw, component=coordinates):
    return [draw(component) for _ in range(3)]


@st.composite
def directions(draw):
    """Any finite non-zero vector (tiny or huge components) is valid; zero or NaN is not."""
    kind = draw(st.integers(0, 9))
    if kind <= 4:
        return draw(vectors(st.floats(-1.0, 1.0))) if kind else [0.0, 0.0, -1.0]
    e = draw(st.sampled_from([-320, -300, -200, -38, 0, 38, 200, 300, 307]))
    return [draw(st.floats(-1.0, 1.0)) * 10.0**e for _ in range(3)]


mostly(st.nothing(), st.sampled_from([[0.0, 0.0, 0.0], [NAN, 1.0, 0.0], [INF, 0.0, 0.0]]))


@st.composite
def velocities(draw):
    """Speeds far from, near, at and just beyond 1 (exactly)."""
    kind = draw(st.integers(0, 9))
    if kind <= 3:
        return draw(vectors(st.floats(-0.5, 0.5)))
    if kind <= 7:  # |v| = 1 - 10^-k along a random direction
        d = np.array(draw(vectors(st.floats(-1.0, 1.0)))) + [1e-3, 0, 0]
        d /= np.linalg.norm(d)
        k = draw(st.sampled_from([1, 3, 6, 9, 12, 15, 16]))
        return (d * (1.0 - 10.0**-k)).tolist()
    return draw(
        st.sampled_from(
            [
                [0.0, 0.0, -0.9999999999999999],  # the float below 1: valid
                [0.7071067811865475, 0.7071067811865475, 0.0],  # |v|^2 = 1 - 1e-16
            ]
        )
    )


mostly(
    st.nothing(),
    st.sampled_from(
        [
            [0.6, 0.8, 0.0],  # exactly 1
            [1.0, 0.0, 0.0],
            [0.7071067811865476, 0.7071067811865476, 0.0],  # |v|^2 = 1 + 4e-17
            [0.5773502691896258, 0.5773502691896258, 0.5773502691896258],  # 1 + 1e-16
            [1e300, 0.0, 0.0],
        ]
    ),
)


# -- scenes ------------------------------------------------------------------------------------


@st.composite
def materials(draw):
    m = {}
    for key, values in (
        ("temperature", temperatures),
        ("ambient", scales),
        ("diffuse", scales),
        ("specular", scales),
        ("shininess", shininesses),
        ("emission", scales),
        ("blink_period", mostly(near(0.0, 1e-300, 0.5, 1e300, low=0.0, high=3.0), bad(-1.0))),
        ("blink_duty", mostly(near(1e-300, 0.5, 1.0, low=0.01, high=1.0), bad(0.0, 1.5))),
    ):
        if draw(st.booleans()):
            m[key] = draw(values)
    return m


@st.composite
def motions(draw):
    kind = draw(st.sampled_from(["orbit", "hyperbolic", "keyframes"]))
    if kind == "orbit":
        m = {
            "type": "orbit",
            "centre": [draw(st.floats(-3, 3)), draw(st.floats(-3, 3)), draw(st.floats(-30, -5))],
            "radius": draw(mostly(near(1e-300, 1e-9, 1e-3, 1e9, low=0.1, high=10.0), bad(0.0))),
            "speed": draw(mostly(near(1e-300, 0.5, 0.99, 1 - 1e-16, low=0.0, high=0.99), bad(1.0))),
        }
        if draw(st.booleans()):
            m["axis"] = draw(directions())
        return m
    if kind == "hyperbolic":
        acc = mostly(near(0.0, 1e-300, 1.0, 1e9, low=-2.0, high=2.0), bad(1.1e9))
        m = {"type": "hyperbolic", "acceleration": [draw(acc), 0.0, 0.0]}
        if draw(st.booleans()):
            m["acceleration"] = draw(vectors(acc))
        if draw(st.booleans()):
            u = draw(velocities())
            m["velocity"] = [u[0], 0.0, 0.0] if draw(st.booleans()) else u
        return m
    t = draw(st.floats(-20, 20))
    p = np.array([draw(st.floats(-3, 3)), draw(st.floats(-3, 3)), draw(st.floats(-20, -5))])
    keys = []
    for _ in range(draw(st.integers(2, 3))):
        keys.append({"time": t, "position": p.tolist()})
        dt = draw(st.sampled_from([1e-6, 0.5, 3.0, 100.0]))
        t, p = t + dt, p + dt * np.array(draw(vectors(st.floats(-0.4, 0.4))))
    if draw(st.booleans()):
        for k in keys:
            k["velocity"] = draw(vectors(st.floats(-0.4, 0.4)))
    return {"type": "keyframes", "keyframes": keys}


@st.composite
def objects(draw, meshes: dict[str, str], shapes=SHAPES):
    o: dict = {}
    if draw(st.integers(0, 5)) == 0 and meshes:
        good = [m for m in meshes if m in ("ok.obj", "huge.obj", "flat.obj")]
        o["mesh"] = draw(st.sampled_from(sorted(meshes) if draw(st.booleans()) else good))
    else:
        o["shape"] = draw(st.sampled_from(shapes))
        if o["shape"] == "train" and draw(st.booleans()):
            o["cars"] = draw(mostly(st.sampled_from([1, 2, 3]), st.sampled_from([0, 51])))
    if draw(st.booleans()):
        o["size"] = draw(mostly(near(1e-300, 1e-6, 0.5, 2.0, 1e6, low=0.1, high=3.0), bad(0.0)))
    mover = draw(st.integers(0, 3))
    if mover == 1:
        o["velocity"] = draw(velocities())
    elif mover == 2:
        o["motion"] = draw(motions())
    if "motion" not in o or o["motion"]["type"] == "hyperbolic":
        o["position"] = draw(
            mostly(
                st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-30, -3)).map(list),
                vectors(),
            )
        )
    if draw(st.booleans()):
        o["rotation"] = draw(vectors(mostly(st.floats(-360, 360), reals)))
    if draw(st.integers(0, 3)) == 0:
        if draw(st.booleans()):
            o["spin"] = {"rate": draw(mostly(st.floats(-0.1, 0.1), reals))}
            if draw(st.booleans()):
                o["spin"]["axis"] = draw(directions())
        else:
            o["spin"] = {
                "keyframes": [
                    {"time": 0.0, "rotation": draw(vectors(st.floats(-90, 90)))},
                    {
                        "time": draw(st.floats(0.1, 5)),
                        "rotation": draw(vectors(st.floats(-90, 90))),
                    },
                ]
            }
    if draw(st.booleans()):
        o["material"] = draw(materials())
    return o


@st.composite
def scenes(draw, meshes: dict[str, str], shapes=SHAPES):
    """A scene as nested dicts: mostly valid, with values at the documented boundaries."""
    image = {"width": WIDTH, "height": HEIGHT, "samples": 1}
    if draw(st.booleans()):
        image["background"] = draw(vectors(scales))
    if draw(st.booleans()):
        image["exposure"] = draw(mostly(near(-100.0, 0.0, 100.0, low=-5.0, high=5.0), bad(1e300)))
    if draw(st.booleans()):
        image["tessellation"] = draw(st.sampled_from(["adaptive", "outline", "off"]))
    if draw(st.integers(0, 4)) == 0:
        image["wireframe"] = True
        if draw(st.booleans()):
            image["wireframe_color"] = draw(vectors(scales))
    if draw(st.integers(0, 5)) == 0:
        image["max_tessellation"] = draw(mostly(st.sampled_from([1, 2, 64]), bad(0, -1, 1.5)))
    if draw(st.integers(0, 5)) == 0:
        image["shading"] = draw(st.sampled_from(["phong", "gouraud"]))
    camera: dict = {}
    if draw(st.booleans()):
        camera["time"] = draw(times)
    if draw(st.booleans()):
        camera["velocity"] = draw(velocities())
    if draw(st.booleans()):
        camera["position"] = draw(mostly(vectors(st.floats(-3, 3)), vectors()))
    if draw(st.booleans()):
        camera["forward"] = draw(directions())
    if draw(st.booleans()):
        camera["up"] = draw(directions())
    if draw(st.booleans()):
        camera["fov_y"] = draw(
            mostly(near(1e-3, 60.0, 179.999, low=1.0, high=170.0), bad(0.0, 1e-40, 180.0))
        )
    if draw(st.booleans()):
        camera["near"] = draw(
            mostly(near(1e-6, 0.01, 1.0, 1e6, low=1e-3, high=1.0), bad(0.0, 1e-40, 1e7))
        )
    lights = []
    for _ in range(draw(st.sampled_from([0, 1, 1, 2, 8]))):
        light = {}
        if draw(st.booleans()):
            light["direction"] = draw(directions())
        if draw(st.booleans()):
            light["temperature"] = draw(temperatures)
        if draw(st.booleans()):
            light["intensity"] = draw(scales)
        if draw(st.integers(0, 3)) == 0:
            light["spectrum"] = draw(st.sampled_from(["blackbody", "D65"]))
        lights.append(light)
    n = draw(st.integers(1, 2))
    scene = {
        "image": image,
        "camera": camera,
        "lights": lights,
        "objects": [draw(objects(meshes, shapes)) for _ in range(n)],
    }
    if draw(st.integers(0, 4)) == 0:
        scene["retarded_time"] = {
            "solver": draw(st.sampled_from(["auto", "newton", "fixed-point", "closed-form"])),
            "max_iterations": draw(st.sampled_from([1, 50, 1000])),
        }
        if draw(st.booleans()):
            scene["retarded_time"]["tolerance"] = draw(
                mostly(near(5e-324, 1e-12, 1e-4, 1.0, 1e300), bad(0.0, -1e-4))
            )
        if draw(st.booleans()):
            scene["retarded_time"]["initial_guess"] = draw(
                st.sampled_from(["current", "previous", "extrapolate"])
            )
    if draw(st.integers(0, 7)) == 0:
        scene["camera"] = draw(camera_keyframes())
    elif draw(st.integers(0, 5)) == 0:
        _camera_on_a_vertex(draw, scene)
    return scene


@st.composite
def camera_keyframes(draw):
    """A camera on keyframes: speeds near c between them, views given or not."""
    t = draw(st.floats(-5, 5))
    p = np.array(draw(vectors(st.floats(-2, 2))))
    keys = []
    for _ in range(draw(st.integers(2, 3))):
        key = {"time": t, "position": p.tolist()}
        if draw(st.booleans()):
            key["velocity"] = draw(velocities())
        if draw(st.booleans()):
            key["forward"], key["up"] = draw(directions()), draw(directions())
        keys.append(key)
        dt = draw(st.sampled_from([1e-9, 0.5, 3.0]))
        step = draw(st.sampled_from([0.3, 0.99, 1.0, 1.5]))  # speed between keyframes
        t, p = t + dt, p + dt * step * np.array([0.0, 0.0, -1.0])
    if any("velocity" in k for k in keys):  # all or none
        for k in keys:
            k.setdefault("velocity", [0.0, 0.0, 0.0])
    if any("forward" in k for k in keys):
        for k in keys:
            k.setdefault("forward", [0.0, 0.0, -1.0])
            k.setdefault("up", [0.0, 1.0, 0.0])
    camera = {"keyframes": keys}
    if draw(st.booleans()):
        camera["time"] = draw(st.sampled_from([keys[0]["time"], keys[-1]["time"], t + 10.0]))
    return camera


def _camera_on_a_vertex(draw, scene: dict) -> None:
    """The camera event on a vertex's event: the camera at t = 0 where eq 12 puts a vertex of
    a built-in object (at rest or uniformly moving) at t = 0, or at the object's origin."""
    obj = scene["objects"][0]
    if "shape" not in obj or "spin" in obj or "motion" in obj:
        return
    pick = draw(st.integers(0, 2**16))
    try:
        with np.errstate(all="ignore"):
            mesh = builtin_mesh(obj["shape"], float(obj.get("size", 1.0)), cars=obj.get("cars"))
            position = np.array(obj.get("position", [0.0, 0.0, 0.0]), dtype=np.float64)
            rotation = euler_rotation(obj.get("rotation", [0.0, 0.0, 0.0]))
            velocity = np.array(obj.get("velocity", [0.0, 0.0, 0.0]), dtype=np.float64)
            vertex = mesh.positions[pick % len(mesh.positions)]
            offset = contract((rotation @ vertex)[None], velocity[None])[0]
            at = position if pick % 4 == 0 else position + offset
    except (ValueError, TypeError, SceneError):  # a field left invalid: the loader's case
        return
    if np.all(np.isfinite(at)):
        scene["camera"] = {k: v for k, v in scene["camera"].items() if k != "time"}
        scene["camera"]["position"] = at.tolist()


def _paths(value, prefix=()):
    """Every (path, value) in a nested dict/list structure."""
    yield prefix, value
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*prefix, i))


junk = st.one_of(_junk, st.deferred(lambda: st.one_of(*BEYOND)), st.deferred(lambda: velocities()))


@st.composite
def mutated(draw, scene):
    """``scene`` with one value replaced by junk, one key removed or a key misspelt."""
    paths = [p for p, _ in _paths(scene) if p]
    path = draw(st.sampled_from(paths))
    parent = scene
    for k in path[:-1]:
        parent = parent[k]
    action = draw(st.integers(0, 3))
    if action == 3:  # one light more than the shaders hold
        scene["lights"] = [{} for _ in range(9)]
        return scene
    if action == 0:
        parent[path[-1]] = draw(junk)
    elif action == 1:
        parent.pop(path[-1]) if isinstance(parent, dict) else parent.pop(path[-1])
    elif isinstance(parent, dict):
        parent[str(path[-1]) + "x"] = parent.pop(path[-1])
    return scene


# -- TOML --------------------------------------------------------------------------------------


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + "".join(_toml_char(c) for c in v) + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _toml_char(c: str) -> str:
    if c in '"\\':
        return "\\" + c
    if ord(c) < 0x20 or ord(c) == 0x7F:
        return f"\\u{ord(c):04x}"
    return c


def _key(k) -> str:
    k = str(k)
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else _toml_value(k)


def to_toml(scene: dict) -> str:
    """TOML text of a nested dict: top-level tables and arrays of tables, inline below."""
    lines = []
    for key, value in scene.items():
        if isinstance(value, dict):
            lines.append(f"[{_key(key)}]")
            lines += [f"{_key(k)} = {_toml_value(v)}" for k, v in value.items()]
        elif isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
            for item in value:
                lines.append(f"[[{_key(key)}]]")
                lines += [f"{_key(k)} = {_toml_value(v)}" for k, v in item.items()]
        else:
            lines.insert(0, f"{_key(key)} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


@st.composite
def corrupted(draw, text: str) -> bytes:
    """Byte-level damage: truncation, inserted bytes, or one of the parser's limits."""
    data = text.encode()
    kind = draw(st.integers(0, 5))
    if kind == 0:
        return data[: draw(st.integers(0, len(data)))]
    if kind == 1:
        at = draw(st.integers(0, len(data)))
        return data[:at] + draw(st.binary(min_size=1, max_size=6)) + data[at:]
    if kind == 2:
        return b"[camera]\nposition = " + b"[" * 2000 + b"]" * 2000 + b"\n"
    if kind == 3:
        return b"[camera]\ntime = " + b"7" * 4400 + b"\n"
    if kind == 4:
        return b"\xff\xfe" + data
    return b""


# -- mesh files --------------------------------------------------------------------------------

MESH_FILES = {
    "ok.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "empty.obj": "",
    "garbage.obj": "this is not a mesh \x01\x02\n",
    "nan.obj": "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "huge.obj": "v 1e30 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "beyond32.obj": "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "flat.obj": "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
    "point.obj": "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n",
    "badindex.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    "cube.stl": "solid x\nendsolid x\n",
}


def write_meshes(folder: Path) -> None:
    """The mesh files above in ``folder``, and a folder where a mesh file is expected."""
    for name, text in MESH_FILES.items():
        (folder / name).write_text(text)
    (folder / "folder.obj").mkdir(exist_ok=True)


# -- the contract ------------------------------------------------------------------------------


def check_contract(path: Path, renderer) -> str:
    """Load and render ``path``; assert the contract. Returns what happened."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outcome = _load_and_render(path, renderer)
    others = [w for w in caught if not issubclass(w.category, SceneWarning)]
    assert not others, f"{path.name}: warnings other than SceneWarning: {others[0].message}"
    for w in caught:
        assert "\n" not in str(w.message)
    return outcome


def _load_and_render(path: Path, renderer) -> str:
    try:
        scene = load_scene(path)
    except SceneError as err:
        _check_error(err, path)
        return "refused by the loader"
    try:
        result = renderer.render(scene, size=(WIDTH, HEIGHT), samples=1)
    except SceneError as err:
        _check_error(err, path)
        return "refused at render time"
    image = result.image
    assert image.shape == (HEIGHT, WIDTH, 3), image.shape
    assert np.all(np.isfinite(image)), f"{path.name}: non-finite pixels"
    return "rendered"


def _check_error(err: SceneError, path: Path) -> None:
    msg = str(err)
    assert "\n" not in msg and msg.strip() == msg, repr(msg)
    assert msg.startswith(f"{path}: "), msg
    assert err.reason, msg
    if err.field is None:  # a file-level problem: reading it or its TOML syntax
        assert any(
            s in err.reason for s in ("scene file", "TOML", "line ", "end of file", "UTF-8")
        ), msg
    else:
        assert f": {err.field}: " in msg, msg


def _good_scene(folder: Path) -> Path:
    path = folder / "good.toml"
    path.write_text(
        to_toml(
            {
                "image": {"width": WIDTH, "height": HEIGHT, "samples": 1},
                "camera": {},
                "lights": [{"direction": [0.0, -1.0, -1.0]}],
                "objects": [{"shape": "cube", "position": [0.0, 0.0, -4.0]}],
            }
        )
    )
    return path


def _run(data, folder: Path, renderer, reference: np.ndarray) -> None:
    path = folder / "fuzz.toml"
    path.write_bytes(data)
    outcome = check_contract(path, renderer)
    event(outcome)
    if outcome != "rendered":  # a failed frame leaves the renderer as good as before
        again = renderer.render(load_scene(_good_scene(folder))).image
        np.testing.assert_array_equal(again, reference)


@st.composite
def scene_files(draw, meshes: dict[str, str], shapes=SHAPES) -> bytes:
    scene = draw(scenes(meshes, shapes))
    kind = draw(st.integers(0, 9))
    if kind <= 3:
        return to_toml(scene).encode()
    if kind <= 7:
        return to_toml(draw(mutated(scene))).encode()
    return draw(corrupted(to_toml(scene)))


#: The mesh paths scene files refer to (written by :func:`write_meshes`).
MESH_PATHS = (*MESH_FILES, "folder.obj", "missing.obj", "x" * 300 + ".obj", "a\u0000b.obj")

FAST = settings(
    max_examples=120,
    derandomize=True,  # the same examples every run: the suite stays reproducible
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
LONG = settings(
    max_examples=4000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@pytest.fixture(scope="module")
def fuzz_env(tmp_path_factory, renderer):
    """(folder with the mesh files, the renderer, the good scene's image)."""
    folder = tmp_path_factory.mktemp("fuzz")
    write_meshes(folder)
    reference = renderer.render(load_scene(_good_scene(folder))).image
    return folder, renderer, reference


@FAST
@given(data=scene_files({p: p for p in MESH_PATHS}, shapes=("cube", "sphere")))
def test_scene_files_fast(fuzz_env, data):
    """The fast profile (the normal suite): 120 fixed examples, 16x12 images, the light
    built-in shapes (the long profile has the grid and the train too)."""
    _run(data, *fuzz_env)


@pytest.mark.fuzz_long
@LONG
@given(data=scene_files({p: p for p in MESH_PATHS}))
def test_scene_files_long(fuzz_env, data):
    """The long profile (./run.sh fuzz): 4000 fresh examples."""
    _run(data, *fuzz_env)
