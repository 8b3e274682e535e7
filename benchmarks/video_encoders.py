"""PyAV against imageio-ffmpeg writing the same H.264 MP4, and Pillow's GIF quantisers.

Renders 60 frames of a scene at 640x360 once (default fig. 9's sphere and grid, t̂ = 20 … 79,
the camera passing them), turns them into 8-bit sRGB, then times each writer on those same
pixels (median of --repeats runs):

- PyAV (terrell.animation.Mp4Writer's settings: libx264, yuv420p, CRF 20, preset fast,
  +faststart), frames handed over as arrays in the process;
- imageio-ffmpeg with the same codec settings, frames piped to an ffmpeg subprocess;
- Pillow GIF with fast-octree and with median-cut (its default) quantisation;

and, before them, the tone mapping and sRGB encoding that every 8-bit output needs
(terrell.animation.display_pixels: terrell.image.tone_map, srgb_encode, to_uint8).

    .venv/bin/python benchmarks/video_encoders.py [--frames 60] [--repeats 3] [--scene F --start T]

docs/benchmarks.md quotes its output. The imageio-ffmpeg row needs that package
(``pip install imageio-ffmpeg``; it is not one of terrell's dependencies) and is skipped
without it.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

from terrell.animation import MP4_CRF, MP4_PRESET, display_pixels
from terrell.demo import examples_dir
from terrell.rasterizer import Renderer
from terrell.scene import load_scene

SIZE = (640, 360)
FPS = 30


def linear_frames(scene_file: Path, start: float, count: int) -> list[np.ndarray]:
    scene = load_scene(scene_file)
    renderer = Renderer()
    out = [renderer.render(scene, time=start + i, size=SIZE).image for i in range(count)]
    renderer.release()
    return out


def pyav(path: Path, pixels: list[np.ndarray]) -> None:
    import av

    with av.open(str(path), "w", options={"movflags": "+faststart"}) as container:
        stream = container.add_stream(
            "libx264", rate=Fraction(FPS), options={"crf": str(MP4_CRF), "preset": MP4_PRESET}
        )
        stream.width, stream.height = SIZE
        stream.pix_fmt = "yuv420p"
        for i, p in enumerate(pixels):
            frame = av.VideoFrame.from_ndarray(p, format="rgb24")
            frame.pts = i
            container.mux(stream.encode(frame))
        container.mux(stream.encode(None))


def imageio_ffmpeg(path: Path, pixels: list[np.ndarray]) -> None:
    import imageio_ffmpeg as iio

    writer = iio.write_frames(
        str(path),
        SIZE,
        fps=FPS,
        codec="libx264",
        pix_fmt_out="yuv420p",
        quality=None,
        macro_block_size=1,
        output_params=["-crf", str(MP4_CRF), "-preset", MP4_PRESET, "-movflags", "+faststart"],
    )
    writer.send(None)
    for p in pixels:
        writer.send(p)
    writer.close()


def gif(method_name: str):
    def write(path: Path, pixels: list[np.ndarray]) -> None:
        from PIL import Image

        method = getattr(Image.Quantize, method_name)
        images = [Image.fromarray(p).quantize(colors=256, method=method) for p in pixels]
        images[0].save(path, save_all=True, append_images=images[1:], duration=30, loop=0)

    return write


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scene", type=Path, default=examples_dir() / "fig09_sphere_grid.toml")
    parser.add_argument("--start", type=float, default=20.0, help="t̂ of the first frame")
    args = parser.parse_args()
    linear = linear_frames(args.scene, args.start, args.frames)
    seconds = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        pixels = [display_pixels(image, 0.0) for image in linear]
        seconds.append(time.perf_counter() - t0)
    writers = {
        "PyAV (libx264)": (pyav, ".mp4"),
        "imageio-ffmpeg (libx264)": (imageio_ffmpeg, ".mp4"),
        "Pillow GIF, FASTOCTREE": (gif("FASTOCTREE"), ".gif"),
        "Pillow GIF, MEDIANCUT": (gif("MEDIANCUT"), ".gif"),
    }
    print(
        f"{args.scene.name}: {args.frames} frames of {SIZE[0]}x{SIZE[1]} from t = {args.start:g}, "
        f"median of {args.repeats} runs"
    )
    print(f"{'tone mapping + sRGB (CPU)':28s} {statistics.median(seconds):6.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (write, suffix) in writers.items():
            path = Path(tmp) / f"out{suffix}"
            seconds = []
            try:
                for _ in range(args.repeats):
                    t0 = time.perf_counter()
                    write(path, pixels)
                    seconds.append(time.perf_counter() - t0)
            except ImportError as exc:
                print(f"{name:28s} skipped: {exc}")
                continue
            size = path.stat().st_size / 1024
            print(f"{name:28s} {statistics.median(seconds):6.2f} s  {size:8.0f} KiB")


if __name__ == "__main__":
    main()
