"""Parameter sweeps: one still for each combination of the values given to scene fields.

``terrell sweep SCENE --set KEY=VALUE [--set KEY=VALUE ...] -o DIR``

- ``KEY`` is a field of the scene file: table names and field names joined by dots, an
  entry of ``objects`` or ``lights`` chosen by ``[N]`` (from 0, in file order) or by the
  object's name ``[NAME]``: ``camera.velocity``, ``image.exposure``,
  ``objects[0].velocity``, ``objects[sphere].material.temperature``. A field the scene does
  not set yet is added (and validated like any other).
- ``VALUE`` is a TOML value (``0.9``, ``[0, 0, -0.9]``, ``"newton"``) in which each brace
  group ``{a,b,c}`` (holding a comma and no ``=``, so a TOML inline table is left alone)
  stands for its alternatives: ``[0,0,-{0.5,0.9,0.99}]`` is three values, and two groups in
  one value give every pair. Quote it for the shell; unquoted, the shell's own brace
  expansion makes several words, which one ``--set`` takes as its values all the same.
- The stills are the product of all ``--set`` options (the first varies slowest), each at
  the camera's time (or ``--time``), written to ``DIR/sweep_000.png`` … with
  ``DIR/sweep.tsv`` listing each file's values.
"""

from __future__ import annotations

import itertools
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SceneError, TerrellError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Assignment", "Sweep", "parse_assignments", "expand_braces", "render_sweep"]

_BRACES = re.compile(r"\{([^{}=]*,[^{}=]*)\}")
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)((?:\[[^\]]+\])*)")


def expand_braces(text: str) -> list[str]:
    """Every text ``{a,b,...}`` groups (a comma inside, no ``=``) give, left group slowest."""
    m = _BRACES.search(text)
    if m is None:
        return [text]
    head, tail = text[: m.start()], text[m.end() :]
    return [
        head + alt.strip() + rest for alt in m.group(1).split(",") for rest in expand_braces(tail)
    ]


@dataclass(frozen=True)
class Assignment:
    """One ``--set``: a scene field and the values it takes.

    Attributes
    ----------
    key : str
        As given, e.g. ``"objects[sphere].size"``.
    path : tuple
        The steps: str for a table field, int for an array index, ``("name", NAME)`` for an
        entry found by its name.
    values : tuple
        The parsed TOML values.
    texts : tuple of str
        The values as written (after brace expansion), for file listings.
    """

    key: str
    path: tuple
    values: tuple
    texts: tuple[str, ...]


def _parse_key(key: str) -> tuple:
    steps: list = []
    for part in key.split("."):
        m = _STEP.fullmatch(part)
        if m is None:
            raise TerrellError(f"--set {key}: cannot read the field name {part!r}")
        steps.append(m.group(1))
        for index in re.findall(r"\[([^\]]+)\]", m.group(2)):
            index = index.strip()
            steps.append(int(index) if index.lstrip("-").isdigit() else ("name", index))
    return tuple(steps)


def _parse_value(key: str, text: str):
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError as exc:
        reason = str(exc).split(" (at ")[0]
        raise TerrellError(f"--set {key}={text}: not a TOML value ({reason})") from None


def parse_assignments(options: list[list[str]] | list[str]) -> list[Assignment]:
    """The ``--set`` options, each a list of ``KEY=VALUE`` words (one word: a str).

    Raises
    ------
    TerrellError
        For a word without ``=``, a value that is not TOML, or two keys in one ``--set``.
    """
    out = []
    for words in options:
        words = [words] if isinstance(words, str) else list(words)
        key = None
        texts: list[str] = []
        for word in words:
            if "=" not in word:
                raise TerrellError(f"--set {word}: expected KEY=VALUE (e.g. camera.time=5)")
            k, _, value = word.partition("=")
            k = k.strip()
            if key is not None and k != key:
                raise TerrellError(
                    f"--set {word}: one --set sets one field ({key}); give {k} its own --set"
                )
            key = k
            texts.extend(expand_braces(value.strip()))
        assert key is not None
        values = tuple(_parse_value(key, t) for t in texts)
        out.append(Assignment(key, _parse_key(key), values, tuple(texts)))
    return out


def _assign(data: dict, a: Assignment, value) -> None:
    node = data
    where = ""
    for n, step in enumerate(a.path):
        last = n == len(a.path) - 1
        if isinstance(step, str):
            if not isinstance(node, dict):
                raise TerrellError(f"--set {a.key}: {where or 'the scene'} is not a table")
            where = f"{where}.{step}" if where else step
            if last:
                node[step] = value
                return
            if step not in node:
                node[step] = [] if isinstance(a.path[n + 1], (int, tuple)) else {}
            node = node[step]
            continue
        if not isinstance(node, list):
            raise TerrellError(f"--set {a.key}: {where} is not an array")
        if isinstance(step, int):
            if not -len(node) <= step < len(node):
                raise TerrellError(f"--set {a.key}: {where} has {len(node)} entries, no [{step}]")
            index = step
        else:
            names = [e.get("name") if isinstance(e, dict) else None for e in node]
            if step[1] not in names:
                known = ", ".join(str(x) for x in names if x) or "none has a name"
                raise TerrellError(
                    f"--set {a.key}: no entry of {where} is named {step[1]!r} ({known})"
                )
            index = names.index(step[1])
        where = f"{where}[{step if isinstance(step, int) else step[1]}]"
        if last:
            node[index] = value
            return
        node = node[index]


@dataclass
class Sweep:
    """The stills of a sweep.

    Attributes
    ----------
    scenes : list of Scene
        One per combination, in order.
    combinations : list of tuple of str
        The value texts of each, in the order of ``assignments``.
    assignments : list of Assignment
    """

    scenes: list = field(default_factory=list)
    combinations: list = field(default_factory=list)
    assignments: list = field(default_factory=list)

    @classmethod
    def build(cls, scene_path: str | Path, assignments: list[Assignment]) -> Sweep:
        """Load ``scene_path`` once per combination with the values set.

        Raises
        ------
        SceneError
            For a combination the scene validation rejects (the message names it).
        """
        import copy

        from ..scene.loader import scene_from_dict

        path = Path(scene_path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            from ..scene import load_scene

            load_scene(path)  # raises the loader's own one-line error
            raise
        sweep = cls(assignments=list(assignments))
        axes = [list(zip(a.values, a.texts, strict=True)) for a in assignments]
        for combo in itertools.product(*axes):
            variant = copy.deepcopy(data)
            for a, (value, _) in zip(assignments, combo, strict=True):
                _assign(variant, a, value)
            label = ", ".join(f"{a.key}={t}" for a, (_, t) in zip(assignments, combo, strict=True))
            try:
                scene = scene_from_dict(variant, path=path)
            except SceneError as exc:
                raise TerrellError(f"{label}: {exc}") from None
            sweep.scenes.append(scene)
            sweep.combinations.append(tuple(t for _, t in combo))
        return sweep

    def __len__(self) -> int:
        return len(self.scenes)

    def file_name(self, index: int) -> str:
        return f"sweep_{index:0{max(3, len(str(len(self) - 1)))}d}.png"


def render_sweep(
    sweep: Sweep,
    output: str | Path,
    *,
    time: float | None = None,
    size: tuple[int, int] | None = None,
    exposure: float | None = None,
    tessellation: str | None = None,
    samples: int | None = None,
    workers: int | str = 1,
    cluster: str | None = None,
    address: str | None = None,
    on_still=None,
) -> list[Path]:
    """Render the stills of ``sweep`` into the folder ``output`` (``sweep_000.png`` …, and
    ``sweep.tsv``); on ``workers`` processes or Ray actors as for animations. Each still is
    the picture ``terrell render --time`` gives for its scene.

    Returns
    -------
    list of Path
        The PNG files in sweep order.
    """
    from .work import RenderOptions, Run

    folder = Path(output)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TerrellError(f"{folder}: cannot create folder: {exc.strerror or exc}") from None
    paths = [folder / sweep.file_name(i) for i in range(len(sweep))]
    runs = []
    for i, scene in enumerate(sweep.scenes):
        t = float(scene.camera.time if time is None else time)
        ev = scene.image.exposure if exposure is None else exposure
        background = tuple(float(c) for c in scene.image.background)
        options = RenderOptions(size, tessellation, samples, "png", ev, background)
        runs.append(Run(i, i, 0, 1, (t,), options))

    def deliver(index: int, payload: bytes, stats, frame_size, run_index: int) -> None:
        path = paths[run_index]
        try:
            path.write_bytes(payload)
        except OSError as exc:
            raise TerrellError(f"{path}: cannot write image: {exc.strerror or exc}") from None
        if on_still is not None:
            on_still(run_index, path, stats)

    if cluster is None and workers == 1:
        _render_here(sweep, runs, deliver)
    else:
        from .api import open_pool
        from .schedule import Farm

        pool = open_pool(workers, cluster, address)
        try:
            farm = Farm(
                pool,
                dict(enumerate(sweep.scenes)),
                describe=lambda run, i: f"still {run.scene_id} ({paths[run.scene_id].name})",
            )
            farm.run(runs, lambda run, *frame: deliver(*frame, run.scene_id))
        finally:
            pool.close()
    lines = ["file\t" + "\t".join(a.key for a in sweep.assignments)]
    lines += [
        f"{p.name}\t" + "\t".join(combo) for p, combo in zip(paths, sweep.combinations, strict=True)
    ]
    (folder / "sweep.tsv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return paths


def _render_here(sweep: Sweep, runs, deliver) -> None:
    from ..rasterizer import Renderer
    from .work import RunRenderer

    renderer = Renderer()
    try:
        worker = RunRenderer(renderer, "this process")
        for k, (scene, run) in enumerate(zip(sweep.scenes, runs, strict=True)):
            for index, payload, stats, size in worker.render(scene, run):
                deliver(index, payload, stats, size, k)
    finally:
        renderer.release()
