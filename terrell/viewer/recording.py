"""``terrell view --record``: the flown path written as a complete scene file (no GL here).

The file is the original scene file's tables, unchanged except for ``[camera]``, which
becomes a keyframed camera with one keyframe per rendered frame (world time t̂, position,
velocity, forward, up — the flight's exact state at that frame). Between keyframes the
loader's cubic Hermite curve through the positions and velocities reproduces the flight far
below a pixel (hyperbolic motion: error ~ h⁴α³/384 per frame step h), so ``terrell render
--time t̂`` and ``terrell animate`` show the flight as flown. Mesh paths are rewritten
relative to the new file, and the image size is the window's. When the loader knows an
``[animation]`` table, it is set to the recorded world times and to a speed that plays the
flight in the wall-clock time it took.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any

from ..errors import TerrellError
from ..physics.flight import FlightState

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["Recorder", "dumps_toml"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


class Recorder:
    """Collects the flight's states, one per frame, and writes them as a scene file.

    Parameters
    ----------
    source : Path
        The scene file flown through (its tables are copied).
    fov_y, near : float
        The camera's field of view and near plane (kept).
    """

    def __init__(self, source: Path, fov_y: float, near: float):
        self.source = Path(source)
        self.fov_y, self.near = float(fov_y), float(near)
        self.keyframes: list[dict[str, Any]] = []
        self.wall_seconds = 0.0
        #: (width, height) of the window flown in: the recording's image size, so that it
        #: renders the picture seen (None: keep the scene's)
        self.image_size: tuple[int, int] | None = None

    def add(self, state: FlightState, wall_seconds: float = 0.0) -> None:
        """Record the state of a frame (skipped unless its world time is later than the
        last one's: keyframe times increase strictly)."""
        self.wall_seconds += max(float(wall_seconds), 0.0)
        if self.keyframes and not state.time > self.keyframes[-1]["time"]:
            return
        self.keyframes.append(
            {
                "time": float(state.time),
                "position": [float(c) for c in state.position],
                "velocity": [float(c) for c in state.velocity],
                "forward": [float(c) for c in state.forward],
                "up": [float(c) for c in state.up],
            }
        )

    def scene_dict(self, out: Path) -> dict[str, Any]:
        """The recorded scene as TOML data, with mesh paths relative to ``out``'s folder."""
        if len(self.keyframes) < 2:
            raise TerrellError(
                f"{out}: nothing to record: the flight needs at least two frames with time "
                "running (press SPACE to run time)"
            )
        try:
            data = tomllib.loads(self.source.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise TerrellError(f"{self.source}: cannot read the scene again: {exc}") from None
        base = self.source.resolve().parent
        for obj in data.get("objects", []):
            mesh = obj.get("mesh") if isinstance(obj, dict) else None
            if isinstance(mesh, str):
                path = Path(mesh) if Path(mesh).is_absolute() else base / mesh
                try:
                    obj["mesh"] = os.path.relpath(path, Path(out).resolve().parent)
                except ValueError:  # another drive (Windows)
                    obj["mesh"] = str(path)
        if self.image_size is not None:
            image = data.setdefault("image", {})
            image["width"], image["height"] = (int(v) for v in self.image_size)
        data["camera"] = {
            "time": self.keyframes[0]["time"],
            "fov_y": self.fov_y,
            "near": self.near,
            "keyframes": self.keyframes,
        }
        from ..scene import loader

        if "animation" in getattr(loader, "TOP_FIELDS", ()):
            start, end = self.keyframes[0]["time"], self.keyframes[-1]["time"]
            animation = dict(data.get("animation", {}))
            animation.update(start=start, end=end)
            if self.wall_seconds > 0.0:
                animation["speed"] = (end - start) / self.wall_seconds
            data["animation"] = animation
        return data

    def write(self, out: Path) -> None:
        """Write the scene file and check that it loads (raises TerrellError otherwise)."""
        from ..scene import load_scene

        out = Path(out)
        text = (
            f"# A flight recorded by terrell view from {self.source.name}: "
            f"{len(self.keyframes)} keyframes\n" + dumps_toml(self.scene_dict(out))
        )
        try:
            out.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise TerrellError(f"{out}: cannot write the recording: {exc.strerror}") from None
        load_scene(out)  # the file must be a valid scene (SceneError names the problem)


# --------------------------------------------------------------------------------------------
# A small TOML writer for scene data (strings, numbers, booleans, arrays, tables)
# --------------------------------------------------------------------------------------------


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # shortest text that reads back to the same float
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # JSON's escapes are TOML's
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        items = [_value(v) for v in value]
        if value and isinstance(value[0], dict):  # arrays of inline tables: one per line
            return "[\n" + "".join(f"  {item},\n" for item in items) + "]"
        return "[" + ", ".join(items) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def dumps_toml(data: dict[str, Any]) -> str:
    """TOML text of ``data``: top-level tables as ``[name]`` sections, top-level arrays of
    tables as ``[[name]]``, everything deeper inline."""
    lines = [
        f"{_key(k)} = {_value(v)}"
        for k, v in data.items()
        if not isinstance(v, dict) and not _is_table_array(v)
    ]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{_key(k)}]"] + [f"{_key(a)} = {_value(b)}" for a, b in v.items()]
        elif _is_table_array(v):
            for item in v:
                lines += ["", f"[[{_key(k)}]]"]
                lines += [f"{_key(a)} = {_value(b)}" for a, b in item.items()]
    return "\n".join(lines).lstrip("\n") + "\n"
