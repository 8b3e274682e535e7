"""The fixed cost of one more moving object: N tiny cubes on an orbit with spin.

    .venv/bin/python benchmarks/object_costs.py [--objects 1,10,50] [--size 320x180]

Each cube has 12 triangles, so its compute stages and draws do almost no work: what a frame
spends per object is the per-object overhead of the renderer (the CPU preparing it: motion
table, spin check, uniforms, its record; its draws). The cubes share a mesh, so each compute
stage is one dispatch for all of them. The frames are
rendered with a ``FrameProfile`` (``ctx.finish()`` around each stage) after three warm-up
frames; the medians of five frames are printed, per object where it says so.

docs/benchmarks.md ("Moving objects") quotes this script.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrell.physics.motion import CircularOrbit, ConstantSpin  # noqa: E402
from terrell.rasterizer.frame_profile import FrameProfile, profiling  # noqa: E402
from terrell.rasterizer.renderer import Renderer  # noqa: E402
from terrell.scene import (  # noqa: E402
    Camera,
    ImageSettings,
    Light,
    Material,
    RetardedTimeSettings,
    Scene,
    SceneObject,
)

STAGES = ("prepare", "project", "edges", "factors", "draw", "finish")


def ring_of_cubes(n: int, size: tuple[int, int]) -> Scene:
    """``n`` cubes of side 0.3 spread over one orbit (radius 4 at 0.5c, 12 ahead), spinning."""
    lit = Material(temperature=6000.0, ambient=0.2, diffuse=0.8, specular=0.3, shininess=20.0)
    cubes = [
        SceneObject.builtin(
            "cube",
            0.3,
            material=lit,
            name=f"cube{k}",
            motion=CircularOrbit((0.0, 0.0, -12.0), 4.0, 0.5, phase_deg=360.0 * k / n),
            spin=ConstantSpin((0.0, 1.0, 0.0), 0.2),
        )
        for k in range(n)
    ]
    return Scene(
        image=ImageSettings(width=size[0], height=size[1], samples=4),
        camera=Camera.uniform(fov_y=70.0),
        lights=[Light(direction=np.array([0.0, -1.0, 0.0]))],
        objects=cubes,
        retarded_time=RetardedTimeSettings(solver="newton"),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--objects", default="1,10,50")
    ap.add_argument("--size", default="320x180")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    renderer = Renderer()
    print(
        "| objects | frame ms | CPU ms / object | compute ms / object | draw ms / object "
        "| compute dispatches |"
    )
    print("|---:|---:|---:|---:|---:|---:|")
    for n in (int(v) for v in args.objects.split(",")):
        scene = ring_of_cubes(n, size)
        renderer.forget_history()
        for k in range(3):
            renderer.render(scene, time=k / 30)
        with profiling(renderer, FrameProfile(renderer.ctx)) as profile:
            for k in range(3, 8):
                renderer.render(scene, time=k / 30)
        frames = profile.frames

        def median(name: str, frames=frames) -> float:
            return statistics.median(f["stage_ms"].get(name, 0.0) for f in frames)

        cpu = statistics.median(statistics.mean(f["object_cpu_ms"].values()) for f in frames)
        compute = sum(median(s) for s in ("project", "edges", "factors")) / n
        wall = statistics.median(f["wall_ms"] for f in frames)
        dispatches = statistics.median(f.get("dispatches", 0) for f in frames)
        print(
            f"| {n} | {wall:.1f} | {cpu:.2f} | {compute:.3f} | {median('draw') / n:.3f} "
            f"| {dispatches:.0f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
