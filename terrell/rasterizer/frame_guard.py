"""A failed frame leaves its Renderer as good as before.

A frame can fail part-way (a scene error found while drawing, a driver limit, an interrupt):
GL state set for one pass (wireframe, depth test, multisampling) may still be set, spectra
registered for upload may not have been uploaded, and moving objects' retarded-time history
may have moved on to a frame whose delays were never written. :func:`restores_on_failure`
puts all of that back before the exception goes on, so that the next frame renders as if the
failed one had never been asked for.
"""

from __future__ import annotations

import functools
import warnings

from ..errors import SceneError, SceneWarning

__all__ = ["restores_on_failure", "recover", "warn_unseen", "ObjectSceneError"]


class ObjectSceneError(SceneError):
    """A scene error found while drawing one object, raised with the object and the field
    under it (e.g. ``"spin"``); :func:`restores_on_failure` re-raises it as a
    :class:`~terrell.errors.SceneError` naming ``objects[i].<field>`` and the scene file."""

    def __init__(self, obj, field: str, reason: str):
        super().__init__(reason, field)
        self.obj = obj

    def in_scene(self, scene) -> SceneError:
        """The error as a SceneError of ``scene``: the object's index and the scene's file."""
        index = _index_of(scene, self.obj)
        where = "objects" if index is None else f"objects[{index}]"
        return SceneError(self.reason, f"{where}.{self.field}", getattr(scene, "path", None))


def _index_of(scene, obj) -> int | None:
    return next((i for i, o in enumerate(getattr(scene, "objects", ())) if o is obj), None)


def recover(renderer) -> None:
    """Undo what a failed frame may have left in ``renderer`` (its context current)."""
    ctx = renderer.ctx
    ctx.wireframe = False
    ctx.depth_func = ">"
    renderer.gl.multisample(True)
    renderer.lut.rollback()
    renderer.lut2d.rollback()
    renderer.moving.forget_history()
    renderer._caps = (None, {})


def restores_on_failure(method):
    """Decorate a frame method of a Renderer: the spectral tables begin a frame (rows the last
    frame did not use may be dropped, lut.py); on any exception, :func:`recover`, re-raise."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        self.lut.begin_frame()
        self.lut2d.begin_frame()
        try:
            return method(self, *args, **kwargs)
        except ObjectSceneError as exc:
            recover(self)
            raise exc.in_scene(args[0] if args else kwargs.get("scene")) from None
        except BaseException:
            recover(self)
            raise

    return wrapper


def warn_unseen(scene, obj, exc: Exception) -> None:
    """Warn (:class:`~terrell.errors.SceneWarning`) that ``obj`` cannot be seen this frame
    and is not drawn: no light it emitted reaches the camera (``exc``, NoRetardedTime)."""
    index = _index_of(scene, obj)
    field = "objects" if index is None else f"objects[{index}]"
    path = getattr(scene, "path", None)
    warnings.warn(
        SceneWarning(f"{exc}; {obj.name!r} is not drawn in this frame", field, path),
        stacklevel=5,
    )
