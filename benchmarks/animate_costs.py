"""Frames of video per second that ``terrell animate`` produces, and the share spent writing.

For each example scene: --frames consecutive frames from the middle of its [animation] block at
640x360, written as H.264 MP4 through terrell.animation.animate with one renderer (after
--warmup frames that compile the shader variants), in a temporary folder, twice:

1. one step after the other in one thread (``overlap_writing=False``): the mean render time
   per frame (Renderer.render with the read-back), the mean write time per frame (tone
   mapping, sRGB, colour conversion, H.264 encoding, closing the file) and the writing's share
   of the wall time;
2. as ``terrell animate`` runs (the writer on its own thread): frames of video per second.

    .venv/bin/python benchmarks/animate_costs.py [--frames 10] [--warmup 2] [--size 640x360]

docs/benchmarks.md quotes its output.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from terrell.animation import animate, frame_times
from terrell.demo import examples_dir
from terrell.rasterizer import Renderer
from terrell.scene import load_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=2)
    parser.add_argument("--size", default="640x360")
    parser.add_argument("--output", default="mp4", choices=("mp4", "gif"))
    parser.add_argument("scenes", nargs="*", help="scene file names (default: every example)")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    names = args.scenes or sorted(p.name for p in examples_dir().glob("*.toml"))
    renderer = Renderer()
    print(f"{args.frames} frames at {size[0]}x{size[1]} to .{args.output}, after {args.warmup}")
    print(
        f"{'scene':34s} {'render ms':>10s} {'write ms':>9s} {'writing':>8s} "
        f"{'frames/s':>9s} {'threaded':>9s}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            scene = load_scene(examples_dir() / name)
            times = frame_times(scene)
            start = times[max(0, len(times) // 2 - args.frames // 2)]
            duration = args.frames / times.fps
            common = dict(start=start, size=size, renderer=renderer)
            if args.warmup:
                animate(
                    scene,
                    Path(tmp) / f"warm.{args.output}",
                    duration=args.warmup / times.fps,
                    **common,
                )
            out = Path(tmp) / f"out.{args.output}"
            result = animate(scene, out, duration=duration, overlap_writing=False, **common)
            n = len(result.frames)
            render_ms = 1e3 * sum(f.render_seconds for f in result.frames) / n
            write_ms = 1e3 * result.write_seconds / n
            threaded = animate(scene, out, duration=duration, **common)
            print(
                f"{name:34s} {render_ms:10.1f} {write_ms:9.1f} {result.encoding_share:8.0%} "
                f"{result.frames_per_second:9.2f} {threaded.frames_per_second:9.2f}",
                flush=True,
            )
            renderer.forget_history()
    renderer.release()


if __name__ == "__main__":
    main()
