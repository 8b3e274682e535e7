"""The frame rate ``terrell view`` holds, with and without dynamic resolution, against
``Renderer.render`` at the same size.

    .venv/bin/python benchmarks/viewer_fps.py [--size 640x360] [--frames 40] [--fps 30]

For each scene (figs. 7 and 9, examples/moving_camera_and_objects.toml; the camera moves in
all three, so the view changes every frame) it runs the viewer in a window on an X server
of its own (Xvfb) for ``--frames`` frames, HUD on, and reads its per-frame timings
(``--state-out``): the median wall time of a frame after the first ten (shader compiles),
the render time within it, and the render sizes dynamic resolution chose. Then it times
``Renderer.render`` (read back, headless EGL) of the same scene at the full size, median of
the same number of frames. The viewer's overhead is measured two ways: within its own run,
frame by frame, the loop's time outside the render (display pass, HUD, buffer swap, Python)
against the render (interleaved, so robust to the machine's load); and its full-size frame
against the headless ``Renderer.render`` (separate runs). Last, what limits a scene: the
headless render interleaved at 100 %, 50 % and 25 % of the size and untessellated, least of
``--frames`` / 4 each, and the compute stages' share of a 25 % frame (every compute dispatch
— (1) the projection, (2) the edge and triangle factors and the draw split — bracketed by
``ctx.finish()``, median of three frames). docs/benchmarks.md ("The viewer") quotes this
script.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrell.rasterizer import Renderer  # noqa: E402
from terrell.scene import load_scene  # noqa: E402
from terrell.viewer.xvfb import start_xvfb  # noqa: E402

SCENES = ("fig07_huge_cube.toml", "fig09_sphere_grid.toml", "moving_camera_and_objects.toml")
SKIP = 10  # first frames left out (shader compiles, first allocations)


def view(scene: Path, size: str, frames: int, fps: float, dynamic: bool, display: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        state = Path(tmp) / "state.json"
        cmd = [
            sys.executable,
            "-m",
            "terrell",
            "view",
            str(scene),
            "--size",
            size,
            "--exit-after-frames",
            str(frames),
            "--fps",
            str(fps),
            "--state-out",
            str(state),
        ]
        if not dynamic:
            cmd.append("--no-dynamic-resolution")
        env = {**os.environ, "DISPLAY": display}
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
        return json.loads(state.read_text())


def render_ms(renderer: Renderer, scene_path: Path, size: tuple[int, int], frames: int) -> float:
    scene = load_scene(scene_path)
    t0 = scene.camera.time
    times = []
    for i in range(frames):
        start = time.perf_counter()
        renderer.render(scene, time=t0 + i / 30.0, size=size)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times[SKIP // 2 :]))


def limits(renderer: Renderer, scene_path: Path, size: tuple[int, int], repeat: int) -> dict:
    """Least render time (ms) at fractions of ``size`` and untessellated, interleaved."""
    scene = load_scene(scene_path)
    w, h = size
    variants = {
        "100 %": ((w, h), None),
        "50 %": ((w // 2, h // 2), None),
        "25 %": ((w // 4, h // 4), None),
        "100 %, tessellation off": ((w, h), "off"),
    }
    best = dict.fromkeys(variants, float("inf"))
    primitives = {}
    for _ in range(repeat + 1):  # the first round warms up
        for name, (sz, mode) in variants.items():
            start = time.perf_counter()
            result = renderer.render(scene, size=sz, tessellation=mode)
            best[name] = min(best[name], 1e3 * (time.perf_counter() - start))
            primitives[name] = result.primitives
    return {k: {"ms": best[k], "primitives": primitives[k]} for k in variants}


def compute_stages(renderer: Renderer, scene_path: Path, size: tuple[int, int]) -> dict:
    """Milliseconds of a frame at ``size`` in the compute dispatches, by kind, and in all."""
    import moderngl

    scene = load_scene(scene_path)
    run = moderngl.ComputeShader.run
    spent: list[float] = []

    def timed(self, *args, **kwargs):
        renderer.ctx.finish()
        start = time.perf_counter()
        run(self, *args, **kwargs)
        renderer.ctx.finish()
        spent.append(1e3 * (time.perf_counter() - start))

    totals, frames = [], []
    moderngl.ComputeShader.run = timed
    try:
        for i in range(4):
            spent.clear()
            start = time.perf_counter()
            renderer.render(scene, time=scene.camera.time + i / 30.0, size=size)
            if i:  # the first is a warm-up
                frames.append(1e3 * (time.perf_counter() - start))
                totals.append(sum(spent))
    finally:
        moderngl.ComputeShader.run = run
    return {"frame_ms": float(np.median(frames)), "compute_ms": float(np.median(totals))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", default="640x360")
    p.add_argument("--frames", type=int, default=40)
    p.add_argument("--fps", type=float, default=30.0)
    args = p.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    xvfb, display = start_xvfb()
    renderer = Renderer()
    rows = []
    try:
        for name in SCENES:
            path = ROOT / "examples" / name
            row = {"scene": name, "render_ms": render_ms(renderer, path, size, args.frames)}
            for dynamic in (False, True):
                state = view(path, args.size, args.frames, args.fps, dynamic, display)
                frame = np.array(state["frame_seconds"][SKIP:])
                rendered = np.array(state["render_seconds"][SKIP : SKIP + frame.size])
                sizes = Counter(f"{w}x{h}" for w, h in state["render_sizes"][SKIP:])
                key = "dynamic" if dynamic else "full"
                outside = frame - rendered
                row[key] = {
                    "loop_overhead": float(np.median(outside) / np.median(rendered)),
                    "frame_ms": 1e3 * float(np.median(frame)),
                    "fps": 1.0 / float(np.median(frame)),
                    "render_ms": 1e3 * float(np.median(rendered)),
                    "sizes": dict(sizes.most_common()),
                }
            row["overhead"] = row["full"]["frame_ms"] / row["render_ms"] - 1.0
            row["limits"] = limits(renderer, path, size, max(args.frames // 4, 3))
            row["compute"] = compute_stages(renderer, path, (size[0] // 4, size[1] // 4))
            rows.append(row)
            print(json.dumps(row), flush=True)
    finally:
        renderer.release()
        xvfb.send_signal(signal.SIGTERM)
        xvfb.wait()
    print()
    print(
        f"| scene | Renderer.render {args.size} | view, full size | view, dynamic (target "
        f"{args.fps:g} fps) | sizes chosen | loop outside the render, full / dynamic | "
        "full-size frame vs Renderer.render |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        f, d = r["full"], r["dynamic"]
        sizes = ", ".join(f"{k} ×{v}" for k, v in d["sizes"].items())
        print(
            f"| {r['scene']} | {r['render_ms']:.0f} ms | {f['frame_ms']:.0f} ms "
            f"({f['fps']:.1f} fps) | {d['frame_ms']:.0f} ms ({d['fps']:.1f} fps) | {sizes} "
            f"| {100 * f['loop_overhead']:+.0f} % / {100 * d['loop_overhead']:+.0f} % "
            f"| {100 * r['overhead']:+.0f} % |"
        )
    print()
    names = list(rows[0]["limits"])
    print("| scene | " + " | ".join(names) + " | compute stages at 25 % |")
    print("|---|" + "---|" * (len(names) + 1))
    for r in rows:
        cells = [f"{v['ms']:.0f} ms ({v['primitives']} prim.)" for v in r["limits"].values()]
        c = r["compute"]
        cells.append(f"{c['compute_ms']:.0f} of {c['frame_ms']:.0f} ms")
        print(f"| {r['scene']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
