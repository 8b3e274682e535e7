"""What the compute stages' specialisation on the motion kinds is worth against fewer batches.

    .venv/bin/python benchmarks/specialisation_costs.py [--rounds 2] [--size 640x360]

The compute stages are compiled per motion, spin and solver kind (rasterizer/programs.py), so
objects of different kinds are separate batches, each a dispatch per stage
(rasterizer/compute_pass.py). The alternative is one program for every kind, the kinds read
from the objects' records: one batch for all moving objects of a mesh-agnostic frame, fewer
dispatches, but every invocation runs every kind's code under SIMD masks on llvmpipe. Each row
is rendered in a process of its own per variant, the variants alternated for ``--rounds``
rounds, five frames each after three warm-up frames with a ``FrameProfile`` (``ctx.finish()``
around each stage); printed: the least ms of the compute stages and the dispatches of a frame.

docs/benchmarks.md ("Moving objects") quotes this script.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

ROWS = (
    ("fig. 14 ring", "example:fig14_train_circling.toml:0"),
    ("camera and objects", "example:moving_camera_and_objects.toml:10"),
    ("table 2 train linear", "t2:train:linear"),
    ("table 2 train rotating", "t2:train:rotating"),
)

WORKER = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from importlib import resources
from terrell import bench
from terrell.rasterizer import Renderer, compute_pass
from terrell.rasterizer.frame_profile import FrameProfile, profiling
from terrell.scene.loader import load_scene

variant, row, size = sys.argv[2], sys.argv[3], tuple(int(v) for v in sys.argv[4].split("x"))
if variant == "one program":
    def programs_for(self, motion, mode, _kept=compute_pass.ComputePass.programs_for):
        if compute_pass.all_at_rest(motion):
            return _kept(self, motion, mode)
        kinds = ("u_motion_kind", "u_spin_kind", "u_solver")  # read from the records instead
        return _kept(self, {k: v for k, v in motion.items() if k not in kinds}, mode)
    compute_pass.ComputePass.programs_for = programs_for
kind, *rest = row.split(":")
if kind == "example":
    with resources.as_file(resources.files("terrell").joinpath("examples", rest[0])) as path:
        scene = load_scene(path)
    t0 = float(rest[1])
else:
    settings = bench.BenchSettings(size=size)
    scene, t0, _ = bench.table2_scene(rest[0], rest[1], "phong", settings)
renderer = Renderer()
for k in range(3):
    renderer.render(scene, time=t0 + 0.05 * k, size=size)
with profiling(renderer, FrameProfile(renderer.ctx)) as profile:
    for k in range(3, 8):
        renderer.render(scene, time=t0 + 0.05 * k, size=size)
frames = profile.frames
out = {s: min(f["stage_ms"].get(s, 0.0) for f in frames) for s in ("project", "edges", "factors")}
out["dispatches"] = frames[-1]["dispatches"]
print(json.dumps(out))
"""

VARIANTS = ("specialised", "one program")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--size", default="640x360")
    args = ap.parse_args(argv)
    best: dict[tuple[str, str], dict[str, float]] = {}
    for rnd in range(args.rounds):
        for label, row in ROWS:
            for variant in VARIANTS if rnd % 2 == 0 else VARIANTS[::-1]:
                cmd = [sys.executable, "-c", WORKER, str(ROOT), variant, row, args.size]
                done = subprocess.run(cmd, capture_output=True, text=True, check=True)
                got = json.loads(done.stdout.strip().splitlines()[-1])
                kept = best.setdefault((label, variant), got)
                for key, value in got.items():
                    kept[key] = min(kept[key], value)
    print(f"{args.size}, least of 5 frames in each of {args.rounds} rounds, ms")
    print()
    print("| row | compute programs | project | edges | factors | dispatches |")
    print("|---|---|---:|---:|---:|---:|")
    for label, _ in ROWS:
        for variant in VARIANTS:
            r = best[(label, variant)]
            print(
                f"| {label} | {variant} | {r['project']:.1f} | {r['edges']:.1f} "
                f"| {r['factors']:.1f} | {r['dispatches']:.0f} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
