"""Two commits of terrell timed against each other, frame by frame, on the same rows.

    .venv/bin/python benchmarks/ab_commits.py REV_A REV_B [--rows cube:0.99:adaptive,...]
        [--frames 6] [--size 1280x720] [--ids] [--cpu] [--stages]

Each revision is exported (``git archive``) to a temporary folder and imported by a worker
process of its own; the two workers render alternately, one frame each in turn, which one goes
first changing from round to round, so a slow stretch of the machine falls on both (llvmpipe's
timings wander by ±20 % from minute to minute, and the worker second in a round can be the
slower one). Reported: the least of ``--frames`` frames per row and
revision, after one warm-up frame, in ms (``ctx.finish()`` inside the timing), and whether the
last two images are equal byte for byte (where the compute path's draw order, which comes from
atomics, decides depth ties, as on the grid's crossing strips, "no" can also mean that).

A row is ``name:beta:mode`` (:func:`terrell.bench.table1_scene`),
``t2:name:motion:shading`` (:func:`terrell.bench.table2_scene`) or the path of a scene file;
``--ids`` renders with the identification pass; ``--cpu`` adds the least CPU time per object of
the frames (the frame profile's, where the revision has one); ``--stages`` renders with a
synchronising frame profile (``ctx.finish()`` around each stage, which the frame times then
include) and adds a table of each stage's least time. The "interleaved A/B" numbers in
CHANGELOG.md ("Speed") come from this script.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# The worker: imports the exported revision, then renders one row per line it reads.
WORKER = r"""
import hashlib, json, sys, time
sys.path.insert(0, sys.argv[1])
from terrell import bench
from terrell.rasterizer import Renderer
from terrell.scene.loader import load_scene
w, h = (int(v) for v in sys.argv[2].split("x"))
ids = sys.argv[3] == "1"
settings = bench.BenchSettings(size=(w, h))
renderer = Renderer()
scenes = {}
profile = None
if sys.argv[4] == "1" or sys.argv[5] == "1":  # --cpu, --stages (a revision without: none)
    try:
        from terrell.rasterizer.frame_profile import FrameProfile
        profile = FrameProfile(renderer.ctx, synchronise=sys.argv[5] == "1")
        renderer.profile = profile
    except ImportError:
        pass

def scene_of(row):
    if row not in scenes:
        parts = row.split(":")
        if row.endswith(".toml"):
            scenes[row] = (load_scene(row), None)
        elif parts[0] == "t2":
            scenes[row] = tuple(bench.table2_scene(parts[1], parts[2], parts[3], settings)[:2])
        else:
            scenes[row] = tuple(bench.table1_scene(parts[0], float(parts[1]), settings, parts[2]))
    return scenes[row]

for line in sys.stdin:
    scene, t = scene_of(line.strip())
    renderer.ctx.finish()
    start = time.perf_counter()
    result = renderer.render(scene, time=t, ids=ids)
    renderer.ctx.finish()
    ms = 1e3 * (time.perf_counter() - start)
    digest = hashlib.sha1(result.image.tobytes()).hexdigest()
    cpu, stages = None, {}
    if profile is not None and profile.frames:
        per_object = profile.frames[-1]["object_cpu_ms"].values()
        cpu = sum(per_object) / len(per_object) if per_object else None
        stages = profile.frames[-1]["stage_ms"]
        profile.frames.clear()
    print(json.dumps({"ms": ms, "image": digest, "cpu": cpu, "stages": stages}), flush=True)
"""


def export(rev: str, into: Path) -> Path:
    """The ``terrell`` package of ``rev`` unpacked under ``into`` (returned: its parent)."""
    into.mkdir(parents=True)
    archive = into / "src.tar"
    with open(archive, "wb") as fh:
        subprocess.run(["git", "-C", str(ROOT), "archive", rev, "terrell"], stdout=fh, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rev_a")
    ap.add_argument("rev_b")
    ap.add_argument("--rows", default="cube:0.99:adaptive,sphere:0.99:adaptive")
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--ids", action="store_true", help="render with ids=True")
    ap.add_argument(
        "--cpu", action="store_true", help="also the CPU ms per object (least of the frames)"
    )
    ap.add_argument(
        "--stages", action="store_true", help="also each stage's ms (a synchronising profile)"
    )
    args = ap.parse_args(argv)
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    with tempfile.TemporaryDirectory() as tmp:
        workers = []
        for rev in (args.rev_a, args.rev_b):
            path = export(rev, Path(tmp) / rev.replace("/", "_"))
            workers.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-c",
                        WORKER,
                        str(path),
                        args.size,
                        str(int(args.ids)),
                        str(int(args.cpu)),
                        str(int(args.stages)),
                    ],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    text=True,
                    cwd=ROOT,
                )
            )

        def frame(worker, row: str) -> dict:
            worker.stdin.write(row + "\n")
            worker.stdin.flush()
            line = worker.stdout.readline()
            if not line:
                raise SystemExit(f"ab_commits.py: a worker stopped on row {row!r}")
            return json.loads(line)

        print(f"{args.size}, least of {args.frames} frames after one warm-up, ms")
        print()
        a, b = args.rev_a, args.rev_b
        cpu_head = f" CPU ms / object, {a} | {b} |" if args.cpu else ""
        print(f"| row | {a} | {b} | same image |{cpu_head}")
        print("|---|---:|---:|---|" + ("---:|---:|" if args.cpu else ""))
        stage_rows = []
        try:
            for row in rows:
                times: list[list[float]] = [[], []]
                cpus: list[list[float]] = [[], []]
                stages: list[dict[str, float]] = [{}, {}]
                last = [None, None]
                for k in range(args.frames + 1):
                    for i in (0, 1) if k % 2 == 0 else (1, 0):
                        out = frame(workers[i], row)
                        last[i] = out["image"]
                        if k:
                            times[i].append(out["ms"])
                            if out.get("cpu") is not None:
                                cpus[i].append(out["cpu"])
                            for name, ms in (out.get("stages") or {}).items():
                                stages[i][name] = min(ms, stages[i].get(name, ms))
                stage_rows.append((row, stages))
                same = "yes" if last[0] == last[1] else "no"
                line = f"| {row} | {min(times[0]):.1f} | {min(times[1]):.1f} | {same} |"
                if args.cpu:
                    line += "".join(f" {min(c):.2f} |" if c else " – |" for c in cpus)
                print(line, flush=True)
            if args.stages:
                print()
                print("least ms of each stage (synchronised profile)\n")
                print(f"| row | stage | {a} | {b} |")
                print("|---|---|---:|---:|")
                for row, (sa, sb) in stage_rows:
                    for name in [n for n in sa if n in sb]:
                        print(f"| {row} | {name} | {sa[name]:.1f} | {sb[name]:.1f} |")
        finally:
            for worker in workers:
                worker.stdin.close()
                worker.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
