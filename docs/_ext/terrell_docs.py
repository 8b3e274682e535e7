"""Sphinx directives for terrell's documentation: scenes rendered by the build, the CLI help.

``terrell-scene``
    Renders a scene file with terrell at build time and shows the picture beside the file::

        ```{terrell-scene} first_scene.toml
        :size: 320x180
        ```

    The path is relative to the page (or, with a leading ``/``, to the repository root).
    Options: ``:size: WxH`` (default the ``terrell_scene_size`` setting), ``:time:``,
    ``:tessellation:``, ``:wireframe:`` (flag), ``:caption:`` and ``:hide-source:``.
    Pictures are cached in ``terrell_scene_cache`` under the hash of the scene file, the mesh
    files it names and the options, so a rebuild renders only what changed. A picture with no
    lit pixel, or with a non-finite one, is a build warning (an error under ``-W``).

``terrell-cli``
    The ``--help`` text of ``terrell`` and of each of its subcommands, from
    :func:`terrell.cli._parser`, one section per subcommand.

``terrell_gallery`` (``builder-inited``)
    Writes one page per ``examples/*.toml`` into ``gallery/`` (a generated folder) and an index
    with a thumbnail of each, all rendered with ``terrell-scene`` at ``terrell_gallery_size``.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
from pathlib import Path

import numpy as np
from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

from terrell.errors import TerrellError

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

logger = logging.getLogger(__name__)

_renderer = None


def _get_renderer():
    global _renderer
    if _renderer is None:
        from terrell.rasterizer import Renderer

        _renderer = Renderer()
    return _renderer


def _release_renderer(app, exc) -> None:
    global _renderer
    if _renderer is not None:
        _renderer.release()
        _renderer = None


def _parse_size(text: str) -> tuple[int, int]:
    w, h = (int(v) for v in text.lower().split("x"))
    return w, h


def _mesh_files(scene_path: Path) -> list[Path]:
    """The mesh files a scene file names (they belong in its cache key)."""
    with scene_path.open("rb") as f:
        data = tomllib.load(f)
    meshes = [o.get("mesh") for o in data.get("objects", []) if isinstance(o, dict)]
    return sorted(scene_path.parent / m for m in meshes if isinstance(m, str))


def scene_key(scene_path: Path, options: dict) -> str:
    """Hash of the scene file, its mesh files and the render options."""
    h = hashlib.sha256(scene_path.read_bytes())
    for mesh in _mesh_files(scene_path):
        if mesh.is_file():
            h.update(mesh.read_bytes())
    h.update(repr(sorted(options.items())).encode())
    return h.hexdigest()[:20]


def render_scene_png(scene_path: Path, out: Path, options: dict) -> str | None:
    """Render ``scene_path`` into the PNG ``out``; returns a problem to warn about, or None."""
    import terrell
    from terrell.scene import load_scene

    scene = load_scene(scene_path)
    renderer = _get_renderer()
    result = renderer.render(
        scene,
        size=options.get("size"),
        time=options.get("time"),
        tessellation=options.get("tessellation"),
        wireframe=True if options.get("wireframe") else None,
    )
    renderer.forget_history()
    image = result.image
    out.parent.mkdir(parents=True, exist_ok=True)
    terrell.write_image(out, result)
    if not np.isfinite(image).all():
        return "the image has non-finite pixels"
    if float(image.max()) <= 0.0:
        return "the image is black: nothing visible is lit"
    return None


class TerrellScene(SphinxDirective):
    """Render a scene file and show the picture beside its source."""

    required_arguments = 1
    option_spec = {
        "size": directives.unchanged,
        "time": float,
        "tessellation": directives.unchanged,
        "wireframe": directives.flag,
        "caption": directives.unchanged,
        "hide-source": directives.flag,
        "alt": directives.unchanged,
        "class": directives.class_option,
    }

    def run(self) -> list[nodes.Node]:
        rel, scene_path = self.env.relfn2path(self.arguments[0], self.env.docname)
        scene_path = Path(scene_path)
        if self.arguments[0].startswith("/"):
            scene_path = Path(self.config.terrell_repo_root) / self.arguments[0].lstrip("/")
        if not scene_path.is_file():
            raise self.error(f"terrell-scene: no scene file {scene_path}")
        self.env.note_dependency(str(scene_path))
        size = self.options.get("size", self.config.terrell_scene_size)
        options = {
            "size": _parse_size(size) if size else None,
            "time": self.options.get("time"),
            "tessellation": self.options.get("tessellation"),
            "wireframe": "wireframe" in self.options,
        }
        cache = Path(self.config.terrell_scene_cache)
        png = cache / f"{scene_path.stem}-{scene_key(scene_path, options)}.png"
        if not png.is_file():
            logger.info(f"terrell-scene: rendering {scene_path.name} at {size}")
            tmp = png.with_suffix(".tmp.png")
            try:
                problem = render_scene_png(scene_path, tmp, options)
                problem = problem and f"{scene_path}: {problem}"
            except TerrellError as exc:  # a bad scene file: its one-line message
                problem = str(exc)
            if problem:
                tmp.unlink(missing_ok=True)
                logger.warning(problem, location=self.get_location())
                return []
            tmp.replace(png)
        srcdir = Path(self.env.srcdir)
        image_uri = "/" + os.path.relpath(png, srcdir)
        image = nodes.image(uri=image_uri, alt=self.options.get("alt", scene_path.name))
        figure = nodes.figure("", image, classes=["terrell-scene", *self.options.get("class", [])])
        caption = self.options.get("caption")
        if caption:
            parsed, _ = self.state.inline_text(caption, self.lineno)
            figure += nodes.caption(caption, "", *parsed)
        result: list[nodes.Node] = [figure]
        if "hide-source" not in self.options:
            text = scene_path.read_text(encoding="utf-8")
            block = nodes.literal_block(text, text, language="toml")
            container = nodes.container(
                "", nodes.caption(scene_path.name, scene_path.name), block, literal_block=True
            )
            container["classes"].append("literal-block-wrapper")
            result.append(container)
        return result


def _help_text(parser: argparse.ArgumentParser) -> str:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "92"
    try:
        return parser.format_help()
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


class TerrellCli(SphinxDirective):
    """The help of ``terrell`` and of every subcommand, one section each."""

    def run(self) -> list[nodes.Node]:
        from terrell.cli import _parser

        parser = _parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        helps = {a.dest: a.help for a in sub._choices_actions}
        out: list[nodes.Node] = [
            nodes.literal_block(text := _help_text(parser), text, language="text")
        ]
        for name, subparser in sub.choices.items():
            section = nodes.section(ids=[f"terrell-{name}"], names=[f"terrell {name}"])
            section += nodes.title(f"terrell {name}", f"terrell {name}")
            if helps.get(name):
                section += nodes.paragraph(text=helps[name][0].upper() + helps[name][1:] + ".")
            text = _help_text(subparser)
            section += nodes.literal_block(text, text, language="text")
            out.append(section)
        return out


_GALLERY_INDEX = """\
# Gallery

Every example scene in `examples/`, rendered by this documentation's build at
{size} (the files render at their own sizes with `terrell render`), each beside its scene
file. Render one yourself:

```sh
.venv/bin/terrell render examples/fig09_sphere_grid.toml -o sphere.png
```

{grid}

```{{toctree}}
:hidden:

{entries}
```
"""

_GALLERY_PAGE = """\
# {name}

**{title}.** {description}

```{{terrell-scene}} /examples/{name}
:size: {size}
:alt: {title}
```

Render it at its own size:

```sh
.venv/bin/terrell render examples/{name} -o {stem}.png
```
"""


def _scene_comment(path: Path) -> tuple[str, str]:
    """The title and description from a scene file's leading comment block."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    text = re.sub(r"\s+", " ", " ".join(lines)).strip()
    parts = re.split(r"\.\s+(?=[A-Z])", text, maxsplit=1)
    title = parts[0].rstrip(".")
    rest = parts[1] if len(parts) > 1 else ""
    if not title or len(title) > 110:
        return path.stem.replace("_", " "), text
    return title, rest


def _write_if_changed(path: Path, text: str) -> None:
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def write_gallery(app) -> None:
    """Generate ``gallery/index.md`` and one page per example scene."""
    root = Path(app.config.terrell_repo_root)
    out = Path(app.srcdir) / "gallery"
    out.mkdir(exist_ok=True)
    size = app.config.terrell_gallery_size
    entries, cells = [], []
    scenes = sorted((root / "examples").glob("*.toml"))
    for scene in scenes:
        title, description = _scene_comment(scene)
        page = _GALLERY_PAGE.format(
            title=title.replace("#", ""),
            description=description,
            name=scene.name,
            stem=scene.stem,
            size=size,
        )
        _write_if_changed(out / f"{scene.stem}.md", page)
        entries.append(scene.stem)
        cells.append(
            f"```{{terrell-scene}} /examples/{scene.name}\n:size: {size}\n:hide-source:\n"
            f":alt: {title}\n:class: terrell-thumb\n:caption: [{scene.name}]({scene.stem}.md)\n```"
        )
    for stale in out.glob("*.md"):
        if stale.stem != "index" and stale.stem not in entries:
            stale.unlink()
    index = _GALLERY_INDEX.format(size=size, grid="\n\n".join(cells), entries="\n".join(entries))
    _write_if_changed(out / "index.md", index)


_OPTIONAL = re.compile(r"^%optional (\S+)[ \t]*\n", re.M)
_TOCTREE = re.compile(r"^```\{toctree\}[^\n]*\n(.*?)^```", re.S | re.M)
_PAGES_WITH_TOCTREES = ("index", "tutorial/index", "howto/index", "physics/index")


def _page_exists(srcdir: Path, entry: str) -> bool:
    return (srcdir / (entry.lstrip("/") + ".md")).is_file()


def resolve_optional_entries(srcdir: Path, text: str) -> str:
    """Keep a toctree line ``%optional /name`` as ``/name`` where docs/name.md exists.

    The pages that other parts of terrell bring with them (the animation and viewer guides,
    for instance) join the tutorial and the how-to guides as soon as they are there.
    """
    return _OPTIONAL.sub(
        lambda m: m.group(1) + "\n" if _page_exists(srcdir, m.group(1)) else "", text
    )


def unlisted_pages(srcdir: Path) -> list[str]:
    """Top-level pages that no toctree lists (they go into the index's "More" section)."""
    listed = set()
    for page in srcdir.rglob("*.md"):
        rel = page.relative_to(srcdir)
        if rel.parts[0] in ("_build", "_ext"):
            continue
        parent = rel.parent.as_posix()
        text = resolve_optional_entries(srcdir, page.read_text(encoding="utf-8"))
        for block in _TOCTREE.findall(text):
            for line in block.splitlines():
                line = line.strip()
                if not line or line.startswith(":"):
                    continue
                if line.startswith("/"):
                    listed.add(line.lstrip("/"))
                else:
                    listed.add(line if parent == "." else f"{parent}/{line}")
    out = []
    for page in sorted(srcdir.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        if page.stem != "index" and page.stem not in listed and not text.startswith("---\norphan"):
            out.append(page.stem)
    return out


def fill_toctrees(app, docname: str, source: list[str]) -> None:
    """Resolve ``%optional`` toctree entries; list unlisted top-level pages on the index."""
    srcdir = Path(app.srcdir)
    text = resolve_optional_entries(srcdir, source[0])
    if docname == app.config.root_doc:
        more = unlisted_pages(srcdir)
        if more:
            text += "\n```{toctree}\n:caption: More\n:maxdepth: 1\n\n" + "\n".join(more)
            text += "\n```\n"
    source[0] = text


def reread_toctree_pages(app, env, added, changed, removed) -> list[str]:
    """The pages whose toctrees depend on which other pages exist are read every build."""
    return [d for d in _PAGES_WITH_TOCTREES if d in env.found_docs]


_LITERAL = re.compile(r"(``.*?``|:\w+:`.*?`|`.*?`)")


def escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Read ``|v|`` in docstrings as a norm, not as an rST substitution.

    terrell's docstrings are plain text first (``help()``); none uses a substitution, so every
    ``|`` outside literals and roles is escaped.
    """
    for i, line in enumerate(lines):
        if "|" in line:
            parts = _LITERAL.split(line)
            lines[i] = "".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))


def setup(app):
    here = Path(__file__).resolve().parent
    app.add_config_value("terrell_repo_root", str(here.parent.parent), "env")
    app.add_config_value("terrell_scene_size", "320x180", "env")
    app.add_config_value("terrell_gallery_size", "160x90", "env")
    app.add_config_value("terrell_scene_cache", str(here.parent / "_build" / "scenes"), "env")
    app.add_directive("terrell-scene", TerrellScene)
    app.add_directive("terrell-cli", TerrellCli)
    app.connect("builder-inited", write_gallery)
    app.connect("autodoc-process-docstring", escape_bars)
    app.connect("source-read", fill_toctrees)
    app.connect("env-get-outdated", reread_toctree_pages)
    app.connect("build-finished", _release_renderer)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}
