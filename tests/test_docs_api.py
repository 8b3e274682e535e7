"""Every public name of the documented modules has a docstring (the API reference is built
from them by autodoc, docs/reference/api/)."""

from __future__ import annotations

import importlib
import inspect

import pytest

MODULES = [
    "terrell",
    "terrell.errors",
    "terrell.image",
    "terrell.scene",
    "terrell.scene.meshes",
    "terrell.scene.framing",
    "terrell.physics",
    "terrell.physics.lorentz",
    "terrell.physics.light",
    "terrell.physics.projection",
    "terrell.physics.worldlines",
    "terrell.physics.motion",
    "terrell.physics.retarded",
    "terrell.physics.spectra",
    "terrell.physics.shading",
    "terrell.rasterizer",
    "terrell.reference",
    "terrell.compare",
    "terrell.animation",
    "terrell.notebook",
]


def _public(module) -> list[str]:
    return list(getattr(module, "__all__", [n for n in dir(module) if not n.startswith("_")]))


def _undocumented(name: str) -> list[str]:
    module = importlib.import_module(name)
    missing = [] if inspect.getdoc(module) else [name]
    for attr in _public(module):
        obj = getattr(module, attr)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if not inspect.getdoc(obj):
            missing.append(f"{name}.{attr}")
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                if member.startswith("_"):
                    continue
                func = value.fget if isinstance(value, property) else value
                func = getattr(func, "__func__", func)
                if inspect.isfunction(func) and not func.__doc__:
                    missing.append(f"{name}.{attr}.{member}")
    return missing


@pytest.mark.parametrize("name", MODULES)
def test_every_public_name_has_a_docstring(name):
    assert _undocumented(name) == []
