"""Animations: a scene rendered at successive world times and written as a video or images.

Frame i is the picture at world time (PAPER.md §1: t̂ is the camera's time in the world frame)

    t̂_i = start + speed * i / fps,    i = 0 … N−1,

evaluated in that order in float64, so ``terrell render --time t̂_i`` renders the same frame.
``speed`` is world time per second of video. With an ``end`` time, N = ⌈(end − start)·fps /
speed⌉ (the frames with t̂_i < end); with a ``duration`` in seconds of video, N = ⌈duration ·
fps⌉.

The work is split in two so that frames can be produced elsewhere (other processes or
machines) and still be written in order:

- :func:`render_frames` iterates over :class:`Frame` objects (linear RGB) from one
  :class:`~terrell.rasterizer.Renderer`, so the retarded-time history and the paper's initial
  guess (3) carry from frame to frame;
- a :class:`FrameWriter` (:func:`open_writer`: MP4 through PyAV, GIF through Pillow, a folder of
  PNG or ``.npy`` images) takes frames in index order; :class:`InOrder` buffers frames that
  arrive out of order and hands them on in order; :class:`BackgroundWriter` runs a writer on
  its own thread, overlapping tone mapping and encoding with rendering.

:func:`animate` joins the two, with a clean stop on Ctrl-C: the frames written so far make a
valid, shorter file.
"""

from __future__ import annotations

import base64
import math
import os
import signal
import threading
import time as _time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .errors import TerrellError
from .image import AUTO, AutoExposure, display_uint8, write_image

if TYPE_CHECKING:
    from .rasterizer import Renderer
    from .scene import Scene

__all__ = [
    "FrameTimes",
    "frame_times",
    "Frame",
    "FrameStats",
    "render_frames",
    "FrameWriter",
    "ImageSequenceWriter",
    "Mp4Writer",
    "GifWriter",
    "InOrder",
    "BackgroundWriter",
    "open_writer",
    "output_kind",
    "display_pixels",
    "Animation",
    "animate",
    "show_animation",
]

#: Tolerance on N = ⌈x⌉ for a frame count x that is an integer up to rounding.
_COUNT_SLACK = 1e-9
#: Constant-quality setting of the H.264 encoder (x264's CRF; lower is better, 23 its default).
MP4_CRF = 20
#: x264 preset: speed against file size at the same quality.
MP4_PRESET = "fast"


# --------------------------------------------------------------------------------------------
# Frame times
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FrameTimes:
    """The world times t̂_i = start + speed * i / fps, i = 0 … count−1, of an animation.

    Attributes
    ----------
    start : float
        t̂_0.
    fps : float
        Frames per second of video, > 0.
    speed : float
        World time per second of video, > 0.
    count : int
        Number of frames N >= 1.
    """

    start: float
    fps: float
    speed: float
    count: int

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, i: int) -> float:
        if not -self.count <= i < self.count:
            raise IndexError(f"frame {i} out of range (0 to {self.count - 1})")
        i = i % self.count
        return self.start + self.speed * i / self.fps

    def __iter__(self) -> Iterator[float]:
        return (self[i] for i in range(self.count))

    @property
    def end(self) -> float:
        """World time just after the last frame, start + speed * count / fps."""
        return self.start + self.speed * self.count / self.fps

    @property
    def duration(self) -> float:
        """Length of the video in seconds, count / fps."""
        return self.count / self.fps

    def as_array(self) -> np.ndarray:
        """(count,) float64 of the frame times."""
        return np.array(list(self), dtype=np.float64)


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise TerrellError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def frame_times(
    scene: Scene | None = None,
    start: float | None = None,
    end: float | None = None,
    duration: float | None = None,
    fps: float | None = None,
    speed: float | None = None,
) -> FrameTimes:
    """The frame times of an animation, from the arguments, else the scene's ``[animation]``.

    Parameters
    ----------
    scene : Scene, optional
        Supplies the defaults: ``scene.animation`` (start, end, fps, speed) and
        ``scene.camera.time`` as the start.
    start : float, optional
        World time of the first frame.
    end : float, optional
        World time at which the animation ends (exclusive), > start.
    duration : float, optional
        Length in seconds of video, instead of ``end``.
    fps : float, optional
        Frames per second of video (default 30).
    speed : float, optional
        World time per second of video (default 1).

    Raises
    ------
    TerrellError
        When both ``end`` and ``duration`` are given, when neither is known, or for a value
        out of range.
    """
    settings = getattr(scene, "animation", None)
    if start is None:
        start = getattr(settings, "start", None)
    if start is None:
        start = float(scene.camera.time) if scene is not None else 0.0
    start = float(start)
    if not math.isfinite(start):
        raise TerrellError(f"start must be finite, got {start!r}")
    fps = _positive(fps if fps is not None else getattr(settings, "fps", 30.0), "fps")
    speed = _positive(speed if speed is not None else getattr(settings, "speed", 1.0), "speed")
    if end is not None and duration is not None:
        raise TerrellError("give the end time or the duration, not both")
    if duration is not None:
        count = math.ceil(_positive(duration, "duration") * fps - _COUNT_SLACK)
    else:
        if end is None:
            end = getattr(settings, "end", None)
        if end is None:
            raise TerrellError(
                "how long? give an end time (--end) or a duration in seconds (--duration), or "
                "an [animation] table with end in the scene"
            )
        end = float(end)
        if not (math.isfinite(end) and end > start):
            raise TerrellError(f"end time {end:g} must be after the start time {start:g}")
        count = math.ceil((end - start) * fps / speed - _COUNT_SLACK)
    return FrameTimes(start=start, fps=fps, speed=speed, count=max(1, int(count)))


# --------------------------------------------------------------------------------------------
# Frames
# --------------------------------------------------------------------------------------------


@dataclass
class FrameStats:
    """What one frame cost.

    Attributes
    ----------
    index : int
    time : float
        World time t̂ of the frame.
    render_seconds : float
        Wall time of :meth:`~terrell.rasterizer.Renderer.render` (including the read-back).
    write_seconds : float
        Wall time of tone mapping, encoding and writing.
    triangles, primitives : int
        Triangles submitted and primitives rasterized after tessellation.
    """

    index: int
    time: float
    render_seconds: float = 0.0
    write_seconds: float = 0.0
    triangles: int = 0
    primitives: int = 0


@dataclass
class Frame:
    """One rendered frame of an animation.

    Attributes
    ----------
    index : int
    time : float
    image : (height, width, 3) float32
        Linear scene-referred RGB (see :class:`~terrell.rasterizer.RenderResult`).
    stats : FrameStats
    """

    index: int
    time: float
    image: np.ndarray
    stats: FrameStats


def render_frames(
    scene: Scene,
    times: Sequence[float] | FrameTimes,
    renderer: Renderer | None = None,
    *,
    indices: Iterable[int] | None = None,
    size: tuple[int, int] | None = None,
    tessellation: str | None = None,
    samples: int | None = None,
    wireframe: bool | None = None,
) -> Iterator[Frame]:
    """Render the frames of ``scene`` at ``times`` in order, with one renderer.

    Parameters
    ----------
    scene : Scene
    times : sequence of float or FrameTimes
        World times t̂ of all frames.
    renderer : Renderer, optional
        Used for every frame (its retarded-time history is forgotten first, then kept from
        frame to frame); by default one is made and released when the iterator ends.
    indices : iterable of int, optional
        Only these frames (e.g. one worker's share), in the order given; default all.
    size, tessellation, samples, wireframe
        As for :meth:`terrell.rasterizer.Renderer.render`.

    Yields
    ------
    Frame
    """
    own = renderer is None
    if own:
        from .rasterizer import Renderer

        renderer = Renderer()
    try:
        renderer.forget_history()
        for i in range(len(times)) if indices is None else indices:
            t = times[i]
            t0 = _time.perf_counter()
            result = renderer.render(
                scene,
                time=t,
                size=size,
                tessellation=tessellation,
                wireframe=wireframe,
                samples=samples,
            )
            stats = FrameStats(
                index=i,
                time=t,
                render_seconds=_time.perf_counter() - t0,
                triangles=result.triangles,
                primitives=result.primitives,
            )
            yield Frame(index=i, time=t, image=result.image, stats=stats)
    finally:
        if own:
            renderer.release()


# --------------------------------------------------------------------------------------------
# Writers
# --------------------------------------------------------------------------------------------


def display_pixels(linear_rgb: np.ndarray, exposure_ev: float) -> np.ndarray:
    """(h, w, 3) uint8 sRGB of a linear frame: the pixels ``terrell render`` writes to a PNG."""
    return display_uint8(linear_rgb, exposure_ev)


class _VideoExposure:
    """The exposure of successive video frames: fixed EV, or ``"auto"`` adapting smoothly
    (:class:`terrell.image.AutoExposure`: a still's exposure per frame would flicker)."""

    def __init__(self, exposure: float | str, background=None):
        fixed = None if exposure == AUTO else float(exposure)
        self._auto = AutoExposure(fixed=fixed)
        self.background = background
        #: EV stops each frame was shown with, in order.
        self.used: list[float] = []

    def pixels(self, image: np.ndarray) -> np.ndarray:
        ev = self._auto.update(image, self.background)
        self.used.append(ev)
        return display_pixels(image, ev)


class FrameWriter(Protocol):
    """Takes the frames of one animation in index order 0, 1, 2, …"""

    path: Path

    def write(self, image: np.ndarray) -> None:
        """Append the next frame, ``(height, width, 3)`` linear RGB."""

    def close(self) -> None:
        """Finish the file (a valid file of the frames written so far)."""


class ImageSequenceWriter:
    """A folder of ``frame_0000.png`` … (tone mapped, as ``terrell render``) or ``.npy`` (linear).

    Parameters
    ----------
    folder : path
        Created if missing.
    exposure : float or "auto"
        EV stops; ``"auto"``: each frame's own key-value exposure, as ``terrell render``
        gives a still (:func:`terrell.image.auto_exposure`).
    linear : bool
        Write linear float32 ``.npy`` files instead of PNGs.
    digits : int
        Width of the zero-padded frame number (at least 4).
    background : (3,) float, optional
        The scene's background colour, left out of the auto exposure's key.
    """

    def __init__(
        self,
        folder: str | os.PathLike,
        exposure: float | str,
        linear: bool = False,
        digits: int = 4,
        background=None,
    ):
        self.path = Path(folder)
        self.exposure = exposure
        self.background = background
        self.suffix = ".npy" if linear else ".png"
        self.digits = max(4, int(digits))
        self.count = 0
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise TerrellError(
                f"{self.path}: cannot create folder: {exc.strerror or exc}"
            ) from None

    def frame_path(self, index: int) -> Path:
        """The file of frame ``index``: ``folder/frame_0000.png`` (or ``.npy``)."""
        return self.path / f"frame_{index:0{self.digits}d}{self.suffix}"

    def write(self, image: np.ndarray) -> None:
        """Write the next frame, ``(height, width, 3)`` linear RGB, to its own file."""
        path = self.frame_path(self.count)
        try:
            write_image(path, image, exposure_ev=self.exposure, background=self.background)
        except OSError as exc:
            raise TerrellError(f"{path}: cannot write image: {exc.strerror or exc}") from None
        self.count += 1

    def close(self) -> None:
        """Nothing to finish: every frame is a complete file."""


class Mp4Writer:
    """H.264 video in an MP4 file through PyAV (the ``video`` extra): yuv420p, so it plays in
    browsers; the index at the front (``movflags=+faststart``) so it starts before it has
    loaded. An odd width or height is padded to even by repeating the last column or row.

    Parameters
    ----------
    path : path
    fps : float
    exposure : float or "auto"
        EV stops, or ``"auto"``: :class:`terrell.image.AutoExposure` over the frames.
    crf : int
        x264 constant-quality factor (0 lossless … 51).
    preset : str
        x264 speed preset.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        fps: float,
        exposure: float | str,
        crf: int = MP4_CRF,
        preset: str = MP4_PRESET,
        background=None,
    ):
        try:
            import av
        except ImportError:
            raise TerrellError(
                "writing MP4 needs PyAV: pip install 'terrell[video]' (or write .gif or a "
                "folder of PNGs)"
            ) from None
        from fractions import Fraction

        self._av = av
        self.path = Path(path)
        self.fps = float(fps)
        self.exposure = _VideoExposure(exposure, background)
        self.count = 0
        self._options = {"crf": str(int(crf)), "preset": preset}
        try:
            self._container = av.open(str(self.path), "w", options={"movflags": "+faststart"})
        except (OSError, av.FFmpegError) as exc:
            raise TerrellError(f"{self.path}: cannot write video: {exc}") from None
        self._rate = Fraction(self.fps).limit_denominator(1001)
        self._stream = None

    def _open_stream(self, width: int, height: int) -> None:
        stream = self._container.add_stream("libx264", rate=self._rate, options=self._options)
        stream.width, stream.height = width, height
        stream.pix_fmt = "yuv420p"
        self._stream = stream

    def write(self, image: np.ndarray) -> None:
        """Tone map and encode the next frame, ``(height, width, 3)`` linear RGB."""
        self.write_pixels(self.exposure.pixels(image))

    def write_pixels(self, pixels: np.ndarray) -> None:
        """Encode the next frame given as (h, w, 3) uint8 display pixels (tone mapped
        elsewhere, e.g. by a farm worker at a fixed exposure)."""
        h, w = pixels.shape[:2]
        if h % 2 or w % 2:
            pixels = np.pad(pixels, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        try:
            if self._stream is None:
                self._open_stream(pixels.shape[1], pixels.shape[0])
            frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(pixels), format="rgb24")
            frame.pts = self.count
            for packet in self._stream.encode(frame):
                self._container.mux(packet)
        except (OSError, self._av.FFmpegError) as exc:
            raise TerrellError(f"{self.path}: cannot write video: {exc}") from None
        self.count += 1

    def close(self) -> None:
        """Flush the encoder's delayed frames and write the index: a playable file."""
        if self._container is None:
            return
        container, self._container = self._container, None
        try:
            if self._stream is not None:
                for packet in self._stream.encode(None):  # flush the encoder's delayed frames
                    container.mux(packet)
            container.close()
        except (OSError, self._av.FFmpegError) as exc:
            raise TerrellError(f"{self.path}: cannot write video: {exc}") from None


class GifWriter:
    """An animated GIF through Pillow: each frame quantised to its own 256-colour palette by
    fast octree (Pillow's median-cut default is about 50 times slower), looping forever.

    GIF frame delays are whole hundredths of a second: 1/fps is rounded to them (30 fps plays
    at 1/0.03 = 33.3 fps). Frames are kept in memory (256 colours: one byte per pixel) and
    written on :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike, fps: float, exposure: float | str, background=None):
        self.path = Path(path)
        self.fps = float(fps)
        self.exposure = _VideoExposure(exposure, background)
        self.count = 0
        self._frames: list = []

    def write(self, image: np.ndarray) -> None:
        """Tone map and quantise the next frame, ``(height, width, 3)`` linear RGB."""
        self.write_pixels(self.exposure.pixels(image))

    def write_pixels(self, pixels: np.ndarray) -> None:
        """Quantise the next frame given as (h, w, 3) uint8 display pixels."""
        from PIL import Image

        frame = Image.fromarray(pixels).quantize(colors=256, method=Image.Quantize.FASTOCTREE)
        self._frames.append(frame)
        self.count += 1

    def close(self) -> None:
        """Write the GIF of the frames so far (none: no file)."""
        if not self._frames:
            return
        delay_ms = max(20, 10 * round(100.0 / self.fps))  # browsers slow < 20 ms delays down
        first, *rest = self._frames
        try:
            first.save(
                self.path,
                format="GIF",
                save_all=True,
                append_images=rest,
                duration=delay_ms,
                loop=0,
                disposal=1,
            )
        except OSError as exc:
            raise TerrellError(f"{self.path}: cannot write GIF: {exc.strerror or exc}") from None
        finally:
            self._frames = []


class InOrder:
    """Hands frames that arrive in any order to a :class:`FrameWriter` in index order.

    ``put(index, image)`` writes every frame that is now next in line and keeps the others.

    Parameters
    ----------
    writer : FrameWriter
    first : int
        Index of the first frame expected.
    """

    def __init__(self, writer: FrameWriter, first: int = 0):
        self.writer = writer
        self.next = int(first)
        self._waiting: dict[int, np.ndarray] = {}

    @property
    def pending(self) -> int:
        """Frames received and not yet written (a gap before them)."""
        return len(self._waiting)

    def put(self, index: int, image: np.ndarray) -> list[int]:
        """Take frame ``index``; return the indices written by this call, in order."""
        if index < self.next or index in self._waiting:
            raise ValueError(f"frame {index} was already given")
        self._waiting[int(index)] = image
        written = []
        while self.next in self._waiting:
            self.writer.write(self._waiting.pop(self.next))
            written.append(self.next)
            self.next += 1
        return written


class BackgroundWriter:
    """Runs a :class:`FrameWriter` on its own thread, so that tone mapping and encoding frame
    i overlap with rendering frame i + 1 (NumPy and the H.264 encoder release the GIL).

    ``write(image, stats)`` queues a frame (blocking while ``depth`` frames wait) and the
    thread writes them in order, filling ``stats.write_seconds``; :meth:`close` writes what
    is queued, closes the writer and raises an error the thread met.

    Parameters
    ----------
    writer : FrameWriter
    depth : int
        Frames that may wait in the queue (each a full float32 image).
    """

    _END = object()

    def __init__(self, writer: FrameWriter, depth: int = 2):
        import queue

        self.writer = writer
        self.path = writer.path
        self._queue: queue.Queue = queue.Queue(maxsize=max(1, int(depth)))
        self._error: BaseException | None = None
        self.busy_seconds = 0.0
        self._thread = threading.Thread(target=self._run, name="terrell-writer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is self._END:
                return
            if self._error is not None:
                continue  # drain after a failure
            image, stats = item
            t0 = _time.perf_counter()
            try:
                self.writer.write(image)
            except BaseException as exc:  # re-raised in the caller's thread
                self._error = exc
            spent = _time.perf_counter() - t0
            self.busy_seconds += spent
            if stats is not None:
                stats.write_seconds = spent

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def write(self, image: np.ndarray, stats: FrameStats | None = None) -> None:
        """Queue the next frame (blocks while the queue is full); raises an error the
        thread met with an earlier frame."""
        self._raise()
        self._queue.put((image, stats))

    def close(self) -> None:
        """Write the queued frames, close the writer, raise an error the thread met."""
        if self._thread.is_alive():
            self._queue.put(self._END)
            self._thread.join()
        t0 = _time.perf_counter()
        try:
            self._raise()
        finally:
            try:
                self.writer.close()
            finally:
                self.busy_seconds += _time.perf_counter() - t0


class _SameThreadWriter:
    """:class:`BackgroundWriter`'s interface, writing in the caller's thread."""

    def __init__(self, writer: FrameWriter):
        self.writer = writer
        self.path = writer.path
        self.busy_seconds = 0.0

    def write(self, image: np.ndarray, stats: FrameStats | None = None) -> None:
        t0 = _time.perf_counter()
        self.writer.write(image)
        spent = _time.perf_counter() - t0
        self.busy_seconds += spent
        if stats is not None:
            stats.write_seconds = spent

    def close(self) -> None:
        t0 = _time.perf_counter()
        try:
            self.writer.close()
        finally:
            self.busy_seconds += _time.perf_counter() - t0


#: Output kinds by the suffix of the output path; a path without a suffix is a folder.
_KINDS = {".mp4": "mp4", ".gif": "gif"}


def output_kind(output: str | os.PathLike, linear: bool = False) -> str:
    """``"mp4"``, ``"gif"``, ``"png"`` (a folder of PNGs) or ``"npy"`` (of linear frames).

    Raises
    ------
    TerrellError
        For another suffix, or ``linear`` with a video or GIF.
    """
    path = Path(output)
    suffix = path.suffix.lower()
    if suffix in _KINDS:
        if linear:
            raise TerrellError(
                f"{path}: linear frames are written as .npy files in a folder: give a folder "
                "name without a suffix"
            )
        return _KINDS[suffix]
    if suffix and not path.is_dir():
        raise TerrellError(
            f"{path}: unsupported animation output '{path.suffix}' (use OUT.mp4, OUT.gif or a "
            "folder name for numbered PNGs)"
        )
    return "npy" if linear else "png"


def open_writer(
    output: str | os.PathLike,
    fps: float,
    exposure: float | str,
    linear: bool = False,
    digits: int = 4,
    background=None,
) -> FrameWriter:
    """The writer for ``output`` (see :func:`output_kind`); ``exposure``: EV stops or
    ``"auto"`` (per frame for images, adapting smoothly for MP4 and GIF)."""
    kind = output_kind(output, linear)
    path = Path(output)
    if kind in ("mp4", "gif") and not path.parent.exists():
        raise TerrellError(f"{path}: output folder {path.parent} does not exist")
    if kind == "mp4":
        return Mp4Writer(path, fps, exposure, background=background)
    if kind == "gif":
        return GifWriter(path, fps, exposure, background=background)
    return ImageSequenceWriter(
        path, exposure, linear=kind == "npy", digits=digits, background=background
    )


# --------------------------------------------------------------------------------------------
# animate
# --------------------------------------------------------------------------------------------


@dataclass
class Animation:
    """What :func:`animate` wrote.

    Attributes
    ----------
    path : Path
        The MP4 or GIF file, or the folder of frames.
    kind : str
        ``"mp4"``, ``"gif"``, ``"png"`` or ``"npy"``.
    times : FrameTimes
        The planned frames.
    frames : list of FrameStats
        The frames written, in order (fewer than planned when ``interrupted``).
    size : (int, int)
        (width, height) of the frames.
    interrupted : bool
        Stopped early by Ctrl-C (the file holds the frames written).
    wall_seconds : float
        Total wall time.
    write_seconds : float
        Time spent tone mapping, encoding and writing, including closing the file (on the
        writer thread, overlapping the rendering, unless ``overlap_writing`` was False).
    """

    path: Path
    kind: str
    times: FrameTimes
    frames: list[FrameStats] = field(default_factory=list)
    size: tuple[int, int] = (0, 0)
    interrupted: bool = False
    wall_seconds: float = 0.0
    write_seconds: float = 0.0

    @property
    def frames_per_second(self) -> float:
        """Frames of video produced per second of wall time."""
        return len(self.frames) / self.wall_seconds if self.wall_seconds > 0 else 0.0

    @property
    def encoding_share(self) -> float:
        """``write_seconds`` as a fraction of the wall time (with the writer thread this is
        its busy time, which overlaps the rendering, not what writing adds)."""
        return self.write_seconds / self.wall_seconds if self.wall_seconds > 0 else 0.0

    def __repr__(self) -> str:
        w, h = self.size
        stop = ", interrupted" if self.interrupted else ""
        return (
            f"Animation({str(self.path)!r}, {len(self.frames)} frames, {w}x{h}, "
            f"{self.times.fps:g} fps{stop})"
        )

    def _repr_html_(self) -> str:
        return animation_html(self.path)


def _frames_label(n: int) -> int:
    return max(4, len(str(max(0, n - 1))))


class _StopOnInterrupt:
    """While active (in the main thread), the first Ctrl-C sets ``requested`` so the frame
    loop stops after the frame in hand; a second one interrupts at once."""

    def __init__(self):
        self.requested = False
        self._previous = None

    def __enter__(self) -> _StopOnInterrupt:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def animate(
    scene: Scene | str | os.PathLike,
    output: str | os.PathLike,
    *,
    start: float | None = None,
    end: float | None = None,
    duration: float | None = None,
    fps: float | None = None,
    speed: float | None = None,
    size: tuple[int, int] | None = None,
    exposure: float | None = None,
    tessellation: str | None = None,
    samples: int | None = None,
    linear: bool = False,
    renderer: Renderer | None = None,
    on_frame: Callable[[FrameStats, int], None] | None = None,
    overlap_writing: bool = True,
) -> Animation:
    """Render an animation of ``scene`` and write it to ``output``.

    Parameters
    ----------
    scene : Scene or path
        A scene, or a scene file to load.
    output : path
        ``OUT.mp4`` (H.264, needs the ``video`` extra), ``OUT.gif``, or a folder for
        ``frame_0000.png`` … (``.npy`` with ``linear``).
    start, end, duration, fps, speed
        The frame times (:func:`frame_times`); defaults from the scene's ``[animation]``.
    size : (int, int), optional
        (width, height); default the scene's image size.
    exposure : float or "auto", optional
        EV stops for the 8-bit outputs; default the scene's ``image.exposure``. ``"auto"``:
        each PNG frame's own exposure (the same picture as ``terrell render --time``); in an
        MP4 or GIF, :class:`terrell.image.AutoExposure`, which follows it smoothly.
    tessellation, samples
        As for :meth:`~terrell.rasterizer.Renderer.render`.
    linear : bool
        Write linear ``.npy`` frames (``output`` a folder).
    renderer : Renderer, optional
        One renderer for every frame (default: a new one, released at the end).
    on_frame : callable, optional
        ``on_frame(stats, total)`` after each frame is rendered and handed to the writer
        (progress display).
    overlap_writing : bool
        Tone map and encode on a writer thread while the next frame renders
        (:class:`BackgroundWriter`); False: in this thread, one after the other.

    Returns
    -------
    Animation
        The output path and per-frame statistics. On Ctrl-C the frames so far are written as a
        valid, shorter file and ``interrupted`` is True.
    """
    if not hasattr(scene, "camera"):
        from .scene import load_scene

        scene = load_scene(scene)
    times = frame_times(scene, start, end, duration, fps, speed)
    ev = scene.image.exposure if exposure is None else exposure
    if ev != AUTO:
        ev = float(ev)
    kind = output_kind(output, linear)
    digits = _frames_label(len(times))
    inner = open_writer(output, times.fps, ev, linear, digits, scene.image.background)
    writer = BackgroundWriter(inner) if overlap_writing else _SameThreadWriter(inner)
    result = Animation(path=Path(output), kind=kind, times=times)
    t_begin = _time.perf_counter()
    frames = render_frames(
        scene, times, renderer, size=size, tessellation=tessellation, samples=samples
    )
    try:
        with _StopOnInterrupt() as stop:
            for frame in frames:
                writer.write(frame.image, frame.stats)
                result.frames.append(frame.stats)
                result.size = (frame.image.shape[1], frame.image.shape[0])
                if on_frame is not None:
                    on_frame(frame.stats, len(times))
                if stop.requested:
                    result.interrupted = True
                    break
    finally:
        frames.close()  # releases a renderer made here
        try:
            writer.close()
        finally:
            result.write_seconds = writer.busy_seconds
            result.wall_seconds = _time.perf_counter() - t_begin
    return result


# --------------------------------------------------------------------------------------------
# Notebooks
# --------------------------------------------------------------------------------------------

_MIME = {".mp4": "video/mp4", ".gif": "image/gif"}


def animation_html(path: str | os.PathLike) -> str:
    """HTML that shows an MP4 (an HTML5 ``<video>``) or GIF (an ``<img>``) with the file's
    bytes inline (base64), so a notebook keeps it without the file. A folder of frames shows
    its first PNG."""
    p = Path(path)
    if p.is_dir():
        pngs = sorted(p.glob("frame_*.png"))
        if not pngs:
            return f"<p>{p}: no PNG frames</p>"
        p = pngs[0]
    mime = _MIME.get(p.suffix.lower(), "image/png")
    data = base64.b64encode(p.read_bytes()).decode("ascii")
    if mime == "video/mp4":
        return (
            f'<video controls autoplay loop muted playsinline src="data:{mime};base64,{data}">'
            "</video>"
        )
    return f'<img src="data:{mime};base64,{data}"/>'


class _Html:
    def __init__(self, html: str):
        self.html = html

    def _repr_html_(self) -> str:
        return self.html


def show_animation(animation: Animation | str | os.PathLike):
    """An object that a notebook displays as the embedded video (or GIF) of ``animation``.

    Parameters
    ----------
    animation : Animation or path
        What :func:`animate` returned, or an ``.mp4``/``.gif`` file.
    """
    path = animation.path if isinstance(animation, Animation) else Path(animation)
    return _Html(animation_html(path))
