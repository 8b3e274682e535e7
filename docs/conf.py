"""Sphinx configuration of terrell's documentation (built by ``./run.sh docs``)."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import terrell  # noqa: E402

project = "terrell"
author = "the terrell developers"
copyright = "the terrell developers, MIT licence"
version = release = terrell.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "terrell_docs",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "README.md", "**/.ipynb_checkpoints"]

myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 4

# Offline build: no intersphinx; names from outside terrell are ignored, everything inside
# terrell must resolve (nitpicky).
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|numpy\.typing|npt|os|pathlib|collections\.abc|typing|argparse)\..*"),
    (r"py:.*", r"(moderngl|trimesh|embreex)(\..*)?"),
    (r"py:class", r"(Path|PathLike|BinaryIO|Callable|Sequence|Iterable|Iterator|Mapping)"),
    (r"py:class", r"(optional|default|array_like|array-like|callable|sequence|iterable)"),
]

autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_default_options = {"members": True}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

html_theme = "furo"
html_title = f"terrell {release}"
html_static_path = ["_static"]
html_css_files = ["terrell.css"]
html_show_sourcelink = False

terrell_scene_size = "320x180"
terrell_gallery_size = "160x90"
