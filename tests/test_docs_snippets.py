"""Every ```toml block in the documentation is a complete scene that renders something visible.

The blocks are taken from every Markdown page under docs/ (the generated gallery and the build
folder excepted), loaded with mesh paths relative to the page's folder, rendered at 32x18 and
required to be finite with at least one lit pixel. The how-to's frame-time script is run
against the example whose time it documents.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from terrell.scene import load_scene, loads_scene

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SKIP = ("_build", "gallery")
FENCE = re.compile(r"^```toml[^\n]*\n(.*?)^```", re.S | re.M)


def _pages() -> list[Path]:
    return sorted(
        p for p in DOCS.rglob("*.md") if not any(part in SKIP for part in p.relative_to(DOCS).parts)
    )


def _snippets() -> list[tuple[str, Path, str]]:
    out = []
    for page in _pages():
        text = page.read_text(encoding="utf-8")
        for m in FENCE.finditer(text):
            line = text[: m.start()].count("\n") + 1
            out.append((f"{page.relative_to(DOCS)}:{line}", page, m.group(1)))
    return out


SNIPPETS = _snippets()


def test_the_docs_have_toml_snippets():
    pages = {page for _, page, _ in SNIPPETS}
    assert DOCS / "scene-format.md" in pages
    assert len(SNIPPETS) >= 9


@pytest.mark.parametrize("where, page, text", SNIPPETS, ids=[s[0] for s in SNIPPETS])
def test_snippet_renders_something_visible(gl, where, page, text):
    scene = loads_scene(text, path=where, base_dir=page.parent)
    assert scene.lights, f"{where}: a documentation scene must have a light"
    image = gl.render(scene, size=(32, 18)).image
    gl.forget_history()
    assert np.isfinite(image).all(), f"{where}: non-finite pixels"
    assert float(image.max()) > 1e-4, f"{where}: the picture is black (max {image.max():.3g})"


def test_frame_time_script_finds_the_example_time():
    script = DOCS / "howto" / "find_frame_time.py"
    example = ROOT / "examples" / "fig07_huge_cube.toml"
    out = subprocess.run(
        [sys.executable, str(script), str(example), "0", "0", "-16"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert float(out) == pytest.approx(load_scene(example).camera.time, abs=1e-3)
