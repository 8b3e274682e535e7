"""Exceptions with one-line messages that name the file, the field and the reason."""

from __future__ import annotations

from pathlib import Path


class TerrellError(Exception):
    """Base class for every error terrell reports to a user."""


class SceneError(TerrellError, ValueError):
    """A scene (file or API object) is invalid.

    ``str(err)`` is a single line ``"<file>: <field>: <reason>"``; the CLI prints it and
    exits with status 2.

    Parameters
    ----------
    reason : str
        What is wrong, one line (``"must be >= 0, got -0.5"``).
    field : str, optional
        The path of the offending value (``"objects[1].material.diffuse"``).
    file : str or Path, optional
        The scene file.
    """

    def __init__(self, reason: str, field: str | None = None, file: str | Path | None = None):
        self.reason = reason
        self.field = field
        self.file = None if file is None else str(file)
        super().__init__(self._line())

    def _line(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join([*parts, self.reason]).replace("\n", " ")

    def with_file(self, file: str | Path) -> SceneError:
        """Return the same error attributed to ``file`` (when it names none yet)."""
        if self.file is not None:
            return self
        return SceneError(self.reason, self.field, file)


class RenderError(TerrellError, RuntimeError):
    """The GPU pipeline could not be created or run (no OpenGL 4.5, shader error...)."""


class SceneWarning(UserWarning):
    """A frame renders, but not as its author probably meant: nothing lights the objects, no
    object is in view, or an object cannot be seen at this time (no retarded time: it is not
    drawn). ``str(warning)`` is one line (``"<file>: <field>: <reason>"`` where a file and
    field are given); ``terrell render`` prints it as ``terrell: warning: <message>``."""

    def __init__(self, reason: str, field: str | None = None, file: str | Path | None = None):
        self.reason = reason
        self.field = field
        self.file = None if file is None else str(file)
        parts = [p for p in (self.file, self.field) if p]
        super().__init__(": ".join([*parts, reason]).replace("\n", " "))
