"""Frames of video per second that ``terrell animate`` produces, and the share spent writing.

For each example scene: --frames consecutive frames from the middle of its [animation] block at
640x360, written as H.264 MP4 through terrell.animation.animate with one renderer (after
--warmup frames that compile the shader variants), in a temporary folder. Prints one row per
scene: frames per second of wall time, the mean render time per frame (Renderer.render with
the read-back), the mean write time per frame (tone mapping, sRGB, colour conversion and
H.264 encoding) and the writing's share of the wall time.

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
    print(f"{'scene':34s} {'frames/s':>8s} {'render ms':>10s} {'write ms':>9s} {'writing':>8s}")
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
            result = animate(scene, Path(tmp) / f"out.{args.output}", duration=duration, **common)
            n = len(result.frames)
            render_ms = 1e3 * sum(f.render_seconds for f in result.frames) / n
            write_ms = 1e3 * sum(f.write_seconds for f in result.frames) / n
            print(
                f"{name:34s} {result.frames_per_second:8.2f} {render_ms:10.1f} {write_ms:9.1f} "
                f"{result.encoding_share:8.0%}",
                flush=True,
            )
            renderer.forget_history()
    renderer.release()


if __name__ == "__main__":
    main()
