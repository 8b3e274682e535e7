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
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from terrell.errors import SceneError, SceneWarning
from terrell.scene import load_scene

WIDTH, HEIGHT = 16, 12
SHAPES = ("cube", "sphere", "grid", "train")

# -- values ------------------------------------------------------------------------------------

INF = math.inf
#: Reals at and around the documented bounds (and float32's and float64's ends).
BOUNDARY_REALS = (
    0.0,
    -0.0,
    5e-324,
    1e-310,
    1e-300,
    1e-40,
    1e-38,
    1e-12,
    1e-6,
    1e-3,
    0.001,
    0.1,
    0.5,
    0.9,
    1.0,
    1.5,
    2.0,
    10.0,
    90.0,
    179.0,
    179.999,
    180.0,
    1e6,
    1e6 + 1,
    1e9,
    1e12,
    1e15,
    1e38,
    3.5e38,
    1e300,
    1.7976931348623157e308,
    -1.0,
    -1e-300,
    -1e300,
    INF,
    -INF,
    math.nan,
)

reals = st.one_of(
    st.sampled_from(BOUNDARY_REALS),
    st.floats(-20.0, 20.0),
    st.floats(allow_nan=True, allow_infinity=True),
)
positive = st.one_of(st.sampled_from(BOUNDARY_REALS), st.floats(0.0, 5.0))
junk = st.one_of(
    st.booleans(),
    st.text(max_size=8),
    st.integers(-(2**70), 2**70),
    st.just([]),
    st.lists(st.integers(-3, 3), max_size=4),
    st.just({"a": 1}),
    st.sampled_from(BOUNDARY_REALS),
)


@st.composite
def vectors(draw, scale=reals):
    return [draw(scale) for _ in range(3)]


@st.composite
def directions(draw):
    """Directions: ordinary, tiny or huge components, zero, or not a vector at all."""
    kind = draw(st.integers(0, 5))
    if kind == 0:
        return draw(vectors(st.floats(-1.0, 1.0)))
    if kind == 1:  # any finite magnitude: valid when non-zero
        e = draw(st.sampled_from([-320, -300, -200, -38, 0, 38, 200, 300, 307]))
        return [draw(st.floats(-1.0, 1.0)) * 10.0**e for _ in range(3)]
    if kind == 2:
        return [0.0, 0.0, 0.0]
    return draw(vectors())


@st.composite
def velocities(draw):
    """Speeds far from, near, at and just beyond 1 (exactly), and nonsense."""
    kind = draw(st.integers(0, 4))
    if kind == 0:
        return draw(vectors(st.floats(-0.5, 0.5)))
    if kind == 1:  # |v| = 1 - 10^-k along a random direction
        d = np.array(draw(vectors(st.floats(-1.0, 1.0)))) + [1e-3, 0, 0]
        d /= np.linalg.norm(d)
        k = draw(st.sampled_from([1, 3, 6, 9, 12, 15, 16]))
        return (d * (1.0 - 10.0**-k)).tolist()
    if kind == 2:  # exactly 1, and the next floats either side
        return draw(
            st.sampled_from(
                [
                    [0.6, 0.8, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 0.0, -0.9999999999999999],
                    [0.7071067811865476, 0.7071067811865476, 0.0],
                    [0.7071067811865475, 0.7071067811865475, 0.0],
                    [0.5773502691896258, 0.5773502691896258, 0.5773502691896258],
                ]
            )
        )
    return draw(vectors())


# -- scenes ------------------------------------------------------------------------------------


@st.composite
def materials(draw):
    m = {}
    for key, values in (
        ("temperature", st.one_of(st.sampled_from([1e-3, 500.0, 6500.0, 1e6, 5e-324]), reals)),
        ("ambient", positive),
        ("diffuse", positive),
        ("specular", positive),
        ("shininess", positive),
        ("emission", positive),
        ("blink_period", positive),
        ("blink_duty", st.one_of(st.sampled_from([1e-300, 0.5, 1.0]), reals)),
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
            "centre": draw(vectors(st.one_of(st.floats(-20, 20), reals))),
            "radius": draw(st.one_of(st.sampled_from([1e-300, 1e-9, 0.5, 3.0, 1e9]), positive)),
            "speed": draw(st.one_of(st.sampled_from([0.5, 0.99, 1 - 1e-16, 1.0]), positive)),
        }
        if draw(st.booleans()):
            m["axis"] = draw(directions())
        return m
    if kind == "hyperbolic":
        m = {"type": "hyperbolic", "acceleration": draw(vectors(st.sampled_from(BOUNDARY_REALS)))}
        if draw(st.booleans()):
            m["acceleration"] = draw(st.sampled_from([[1.0, 0.0, 0.0], [0.0, 0.0, 0.5]]))
        if draw(st.booleans()):
            m["velocity"] = draw(velocities())
        return m
    n = draw(st.integers(1, 3))
    times = sorted(draw(st.lists(st.floats(-20, 20), min_size=n, max_size=n)))
    keys = [{"time": t, "position": draw(vectors(st.floats(-10, 10)))} for t in times]
    if draw(st.booleans()):
        for k in keys:
            k["velocity"] = draw(velocities())
    return {"type": "keyframes", "keyframes": keys}


@st.composite
def objects(draw, meshes: dict[str, str]):
    o: dict = {}
    if draw(st.integers(0, 3)) == 0 and meshes:
        o["mesh"] = draw(st.sampled_from(sorted(meshes)))
    else:
        o["shape"] = draw(st.sampled_from(SHAPES))
        if o["shape"] == "train" and draw(st.booleans()):
            o["cars"] = draw(st.sampled_from([1, 2, 0, 51]))
    if draw(st.booleans()):
        o["size"] = draw(st.one_of(st.sampled_from([1e-300, 1e-6, 0.5, 2.0, 1e9, 1e12]), reals))
    mover = draw(st.integers(0, 3))
    if mover == 1:
        o["velocity"] = draw(velocities())
    elif mover == 2:
        o["motion"] = draw(motions())
    if "motion" not in o or o["motion"]["type"] == "hyperbolic":
        o["position"] = draw(
            st.one_of(
                vectors(st.floats(-5, 5)).map(lambda p: [p[0], p[1], -abs(p[2]) - 3]), vectors()
            )
        )
    if draw(st.booleans()):
        o["rotation"] = draw(vectors())
    if draw(st.integers(0, 3)) == 0:
        if draw(st.booleans()):
            o["spin"] = {"rate": draw(st.one_of(st.floats(-2, 2), reals))}
            if draw(st.booleans()):
                o["spin"]["axis"] = draw(directions())
        else:
            o["spin"] = {
                "keyframes": [
                    {"time": 0.0, "rotation": draw(vectors())},
                    {"time": draw(st.floats(0.1, 5)), "rotation": draw(vectors())},
                ]
            }
    if draw(st.booleans()):
        o["material"] = draw(materials())
    return o


@st.composite
def scenes(draw, meshes: dict[str, str]):
    """A scene as nested dicts: mostly valid, with values at the documented boundaries."""
    image = {"width": WIDTH, "height": HEIGHT, "samples": 1}
    if draw(st.booleans()):
        image["background"] = draw(vectors(positive))
    if draw(st.booleans()):
        image["exposure"] = draw(st.one_of(st.sampled_from([-100.0, 100.0, 1e300]), reals))
    if draw(st.booleans()):
        image["tessellation"] = draw(st.sampled_from(["adaptive", "outline", "off"]))
    if draw(st.integers(0, 4)) == 0:
        image["wireframe"] = True
    camera: dict = {}
    if draw(st.booleans()):
        camera["time"] = draw(st.one_of(st.floats(-30, 30), reals))
    if draw(st.booleans()):
        camera["velocity"] = draw(velocities())
    if draw(st.booleans()):
        camera["position"] = draw(st.one_of(vectors(st.floats(-3, 3)), vectors()))
    if draw(st.booleans()):
        camera["forward"] = draw(directions())
    if draw(st.booleans()):
        camera["up"] = draw(directions())
    if draw(st.booleans()):
        camera["fov_y"] = draw(st.one_of(st.sampled_from([1e-40, 1e-3, 60.0, 179.999]), reals))
    if draw(st.booleans()):
        camera["near"] = draw(st.one_of(st.sampled_from([1e-40, 1e-6, 0.01, 1e6]), positive))
    lights = []
    for _ in range(draw(st.sampled_from([0, 1, 2, 8, 9]))):
        light = {}
        if draw(st.booleans()):
            light["direction"] = draw(directions())
        if draw(st.booleans()):
            light["temperature"] = draw(st.one_of(st.sampled_from([1e-3, 6500.0, 5e-324]), reals))
        if draw(st.booleans()):
            light["intensity"] = draw(positive)
        lights.append(light)
    n = draw(st.integers(1, 2))
    scene = {
        "image": image,
        "camera": camera,
        "lights": lights,
        "objects": [draw(objects(meshes)) for _ in range(n)],
    }
    if draw(st.integers(0, 4)) == 0:
        scene["retarded_time"] = {
            "solver": draw(st.sampled_from(["auto", "newton", "fixed-point", "closed-form"])),
            "max_iterations": draw(st.sampled_from([1, 50, 1000])),
        }
    return scene


def _paths(value, prefix=()):
    """Every (path, value) in a nested dict/list structure."""
    yield prefix, value
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*prefix, i))


@st.composite
def mutated(draw, scene):
    """``scene`` with one value replaced by junk, one key removed or a key misspelt."""
    paths = [p for p, _ in _paths(scene) if p]
    path = draw(st.sampled_from(paths))
    parent = scene
    for k in path[:-1]:
        parent = parent[k]
    action = draw(st.integers(0, 2))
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
        return '"' + v.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _key(k) -> str:
    k = str(k)
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else f'"{k}"'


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


def write_meshes(folder: Path) -> dict[str, str]:
    """The mesh files above in ``folder``, and paths that are not readable mesh files."""
    for name, text in MESH_FILES.items():
        (folder / name).write_text(text)
    (folder / "folder.obj").mkdir(exist_ok=True)
    names = {name: name for name in MESH_FILES}
    names["folder.obj"] = "folder.obj"
    names["missing.obj"] = "missing.obj"
    names["long"] = "x" * 300 + ".obj"
    names["nul"] = "a\u0000b.obj"
    return names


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
        result = renderer.render(scene)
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
    if outcome != "rendered":  # a failed frame leaves the renderer as good as before
        again = renderer.render(load_scene(_good_scene(folder))).image
        np.testing.assert_array_equal(again, reference)


@st.composite
def scene_files(draw, meshes: dict[str, str]) -> bytes:
    scene = draw(scenes(meshes))
    kind = draw(st.integers(0, 9))
    if kind <= 3:
        return to_toml(scene).encode()
    if kind <= 7:
        return to_toml(draw(mutated(scene))).encode()
    return draw(corrupted(to_toml(scene)))


@pytest.fixture(scope="module")
def fuzz_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    return folder, write_meshes(folder)


def _property(max_examples: int, derandomize: bool):
    def test(fuzz_folder, renderer):
        folder, names = fuzz_folder
        meshes = dict(names)
        reference = renderer.render(load_scene(_good_scene(folder))).image

        @settings(
            max_examples=max_examples,
            deadline=None,
            derandomize=derandomize,
            database=None if derandomize else settings.default.database,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
        )
        @given(scene_files({v: v for v in meshes.values()}))
        def prop(data):
            _run(data, folder, renderer, reference)

        prop()

    return test


test_scene_files_fast = _property(max_examples=250, derandomize=True)
test_scene_files_fast.__doc__ = "The fast profile: 250 fixed examples (the normal suite)."

test_scene_files_long = pytest.mark.fuzz_long(_property(max_examples=4000, derandomize=False))
test_scene_files_long.__doc__ = "The long profile: 4000 fresh examples (./run.sh fuzz)."
