"""The parent's side of a farmed animation: frames written in order as the workers send them.

A video or GIF is encoded in the parent from the display pixels the workers send; it is
written to a hidden ``.NAME.partial.mp4`` beside the output and renamed to ``NAME.mp4`` when
the animation is complete (or stopped by Ctrl-C: a valid, shorter video), and removed after a
failure, so no file at the output path pretends to be complete. A folder of frames gets the
PNG or ``.npy`` bytes the workers encoded, each frame written to a temporary name and renamed,
so every ``frame_NNNN.png`` there is whole.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..animation import ImageSequenceWriter, open_writer
from ..errors import TerrellError

__all__ = ["FarmOutput", "partial_path"]


def partial_path(path: Path) -> Path:
    """Where a video or GIF is written until it is complete: ``.NAME.partial.SUFFIX``."""
    return path.with_name(f".{path.stem}.partial{path.suffix}")


class _EncodedFrames:
    """A folder of frames from their encoded bytes, named as :class:`ImageSequenceWriter`."""

    def __init__(self, folder: Path, linear: bool, digits: int):
        self._names = ImageSequenceWriter(folder, 0.0, linear=linear, digits=digits)
        self.path = self._names.path
        self.count = 0

    def write(self, data: bytes) -> None:
        final = self._names.frame_path(self.count)
        temporary = final.with_name(f".{final.name}.partial")
        try:
            temporary.write_bytes(data)
            os.replace(temporary, final)
        except OSError as exc:
            raise TerrellError(f"{final}: cannot write frame: {exc.strerror or exc}") from None
        self.count += 1

    def close(self) -> None:
        pass


class _PixelFrames:
    """An MP4 or GIF writer fed display pixels."""

    def __init__(self, writer):
        self.writer = writer
        self.path = writer.path

    def write(self, pixels) -> None:
        self.writer.write_pixels(pixels)

    def close(self) -> None:
        self.writer.close()


class FarmOutput:
    """Opens the output of ``kind`` and finishes or discards it.

    Parameters
    ----------
    output : Path
    kind : {"mp4", "gif", "png", "npy"}
    fps : float
    exposure : float or "auto"
    digits : int
        Width of the frame numbers of a folder.
    background : tuple of float, optional
    payload : str
        What the workers send (:func:`terrell.farm.work.payload_for`).
    """

    def __init__(
        self,
        output: Path,
        kind: str,
        fps: float,
        exposure: float | str,
        digits: int,
        background=None,
        payload: str = "pixels",
    ):
        self.path = Path(output)
        self.kind = kind
        self.video = kind in ("mp4", "gif")
        if self.video:
            self.writing = partial_path(self.path)
            video = open_writer(self.writing, fps, exposure, background=background)
            # display pixels from the workers, or linear frames the writer tone maps
            self.writer = _PixelFrames(video) if payload == "pixels" else video
        else:
            self.writing = self.path
            self.writer = _EncodedFrames(self.path, kind == "npy", digits)

    def finish(self) -> None:
        """Close the file and give it its name."""
        self.writer.close()
        if self.video and self.writing.exists():
            os.replace(self.writing, self.path)

    def discard(self) -> None:
        """After a failure: close and remove a partial video (whole frames of a folder
        stay)."""
        try:
            self.writer.close()
        except Exception:  # the file is removed anyway
            pass
        if self.video:
            self.writing.unlink(missing_ok=True)
