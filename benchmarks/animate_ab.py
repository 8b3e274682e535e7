"""``terrell animate`` of one scene at two commits, runs alternated: seconds a frame.

    .venv/bin/python benchmarks/animate_ab.py REV_A REV_B
        [--scene terrell/examples/fig14_train_circling.toml] [--frames 12] [--runs 2]
        [--size 640x360] [--start -10 --fps 30 --speed 14]

Each revision's ``terrell`` package is exported (``git archive``, as ``ab_commits.py`` does)
and its command line run in a process of its own: ``terrell animate`` of ``--frames`` frames
into an MP4, and of 1 frame, alternately for the two revisions, ``--runs`` times. The time of
the 1-frame run (start-up, shader compilation, the Doppler tables, the first frame's motion
tables) is subtracted from the ``--frames`` run's, and the rest divided by ``frames − 1``:
seconds a frame of video, the least over the runs, and its inverse, frames a second.
docs/benchmarks.md quotes its output.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ab_commits import ROOT, export

RUN = (
    "import sys; sys.path.insert(0, sys.argv.pop(1)); from terrell.cli import main; "
    "sys.exit(main())"
)


def _animate(path: Path, args, frames: int, out: Path) -> float:
    duration = frames / args.fps
    command = [sys.executable, "-c", RUN, str(path), "animate", args.scene, "-o", str(out)]
    command += ["--start", str(args.start), "--fps", str(args.fps), "--speed", str(args.speed)]
    command += ["--duration", repr(duration), "--size", args.size]
    start = time.perf_counter()
    subprocess.run(command, check=True, cwd=ROOT, capture_output=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rev_a")
    ap.add_argument("rev_b")
    ap.add_argument("--scene", default="terrell/examples/fig14_train_circling.toml")
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--start", type=float, default=-10.0)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--speed", type=float, default=14.0)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        revs = (args.rev_a, args.rev_b)
        paths = [export(rev, Path(tmp) / f"rev{i}") for i, rev in enumerate(revs)]
        per_frame: list[list[float]] = [[], []]
        for run in range(args.runs):
            for i, path in enumerate(paths):
                many = _animate(path, args, args.frames, Path(tmp) / f"a{i}{run}.mp4")
                one = _animate(path, args, 1, Path(tmp) / f"b{i}{run}.mp4")
                per_frame[i].append((many - one) / (args.frames - 1))
                print(f"run {run + 1}, {revs[i]}: {many:.2f} s ({args.frames}), {one:.2f} s (1)")
    print()
    print(f"{args.scene} at {args.size}, {args.frames} frames, least of {args.runs} runs")
    print()
    print("| revision | s a frame | frames a second |\n|---|---:|---:|")
    best = [min(p) for p in per_frame]
    for rev, s in zip(revs, best, strict=True):
        print(f"| {rev} | {s:.3f} | {1.0 / s:.2f} |")
    print(f"\n{revs[1]} is {best[0] / best[1]:.2f} times as fast as {revs[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
