"""GPU rendering (the only part of terrell that imports moderngl)."""

from .renderer import MAX_LIGHTS, ObjectStats, Renderer, RenderResult

__all__ = ["Renderer", "RenderResult", "ObjectStats", "MAX_LIGHTS"]
