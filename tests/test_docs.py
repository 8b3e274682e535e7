"""The documentation builds without a warning, and its gallery shows every example scene.

The build is the one ``./run.sh docs`` runs (Sphinx, warnings as errors), into a temporary
folder; the scene pictures are cached under docs/_build/scenes by the hash of each scene file,
so only new or changed scenes are rendered (the gallery's at 160x90).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx", reason="the docs extra is not installed (./run.sh installs it)")

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs")
    html = out / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
        + ["-d", str(out / "doctrees"), str(DOCS), str(html)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, (
        f"the docs build failed:\n{proc.stdout[-4000:]}{proc.stderr[-8000:]}"
    )
    return html


def test_the_site_has_its_parts(site):
    for page in (
        "index",
        "tutorial/first-scene",
        "howto/frame-time",
        "gallery/index",
        "reference/cli",
        "reference/api/rasterizer",
        "physics/tessellation",
        "scene-format",
        "benchmarks",
        "accuracy",
    ):
        assert (site / f"{page}.html").is_file(), page


def test_every_example_has_a_gallery_page_with_its_picture(site):
    examples = sorted((ROOT / "examples").glob("*.toml"))
    assert examples
    for example in examples:
        page = (site / "gallery" / f"{example.stem}.html").read_text(encoding="utf-8")
        assert 'alt="' in page and ".png" in page, example.name
        # the scene file is shown beside its picture
        first_key = next(line for line in example.read_text().splitlines() if line.startswith("["))
        assert first_key.replace('"', "&quot;") in page or first_key in page, example.name


def test_the_cli_page_shows_every_subcommand_with_examples(site):
    from terrell.cli import _parser

    page = (site / "reference" / "cli.html").read_text(encoding="utf-8")
    sub = next(a for a in _parser()._actions if hasattr(a, "choices") and a.choices)
    for name in sub.choices:
        assert f"terrell {name}" in page, name
    assert page.count("examples:") >= len(sub.choices) + 1


def test_render_plain_is_in_the_api_reference(site):
    page = (site / "reference" / "api" / "rasterizer.html").read_text(encoding="utf-8")
    assert "render_plain" in page
