"""``terrell bench --table 4``: where a frame of moving objects spends its time.

Each row renders a scene of moving objects: its frames are timed as ``terrell bench`` times
every row (wall clock with ``ctx.finish()``, median of the timed frames), then a few more
frames are rendered with a :class:`~terrell.rasterizer.frame_profile.FrameProfile`, which
finishes the GPU after every stage and so gives each stage's share: the CPU preparation (and
the most and mean CPU time per object), compute shader (1) (projection and retarded time),
compute shader (2)'s edge and triangle passes, the draws, the rest (sky, deferred pass,
read-back), and the number of points where the CPU waited for the GPU: before the frame's
draws were all queued, and (in brackets) after, for the statistics.

The rows: the paper's fig. 14 (the ten-car ring, ``examples/fig14_train_circling.toml``), the
camera and the objects all moving (``examples/moving_camera_and_objects.toml``), and table
2's scenes with Phong shading.
"""

from __future__ import annotations

import dataclasses
import statistics
from importlib import resources
from typing import Any

from .rasterizer.frame_profile import FrameProfile, profiling

__all__ = ["TABLE4_HEADER", "table4_cases", "measure_stages", "format_stages_row"]

#: The kinds of FrameProfile.sync that wait for the GPU before the frame's draws are all
#: queued: the deferred choice's first read of a split, llvmpipe's tessellated batches.
IN_FRAME = ("split", "tessellation batches")

#: The example scenes of table 4: (row label, packaged example, frame time t̂).
EXAMPLE_ROWS = (
    ("fig. 14 ring", "fig14_train_circling.toml", 0.0),
    ("camera and objects", "moving_camera_and_objects.toml", 10.0),
)

TABLE4_HEADER = (
    "| scene (objects, triangles) | primitives | frame ms | prepare ms | CPU ms / object "
    "(most) | project ms | edges ms | factors ms | draw ms | rest ms | compute dispatches "
    "| GPU syncs in frame (after the draws) | culled |\n"
    "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
)


def _example_scene(file: str, settings):
    from .scene.loader import load_scene

    path = resources.files("terrell").joinpath("examples", file)
    with resources.as_file(path) as real:
        scene = load_scene(real)
    w, h = settings.size
    image = dataclasses.replace(scene.image, width=w, height=h, samples=settings.samples)
    scene = scene.replace(image=image)
    if settings.train_cars < 10 and file.startswith("fig14"):
        # --quick: the ring's first cars (the full ring costs ten cars' work)
        scene = scene.replace(objects=scene.objects[: max(1, settings.train_cars * 3)])
    return scene


def table4_cases(settings, objects=None) -> list:
    """Table 4's rows (:class:`terrell.bench.Case`, table 4)."""
    from .bench import TABLE2_OBJECTS, Case, table2_scene

    out = []
    for label, file, t0 in EXAMPLE_ROWS:
        if objects is not None and label.split()[0] not in objects and "examples" not in objects:
            continue
        scene = _example_scene(file, settings)
        out.append(Case(4, label, scene, t0, 0.0, "adaptive", "phong", "example", None))
    for name in TABLE2_OBJECTS:
        if objects is not None and name not in objects:
            continue
        for motion in ("linear", "rotating"):
            scene, t0, notes = table2_scene(name, motion, "phong", settings)
            out.append(Case(4, name, scene, t0, 0.0, "adaptive", "phong", motion, None, notes))
    return out


def measure_stages(renderer, case, settings, timed) -> dict[str, Any]:
    """One row of table 4. ``timed(call)`` times one frame (``terrell.bench._timed``'s wall
    ms)."""
    scene, size, step = case.scene, settings.size, settings.frame_step
    renderer.forget_history()
    k = 0

    def frame(t: float):
        return renderer.render(scene, time=t, size=size, wireframe=False)

    with renderer.ctx:
        for _ in range(max(1, settings.warmup)):
            frame(case.start_time + k * step)
            k += 1
        walls = []
        result = None
        for _ in range(settings.frames):
            t = case.start_time + k * step
            result, wall = timed(lambda t=t: frame(t))
            walls.append(wall)
            k += 1
        with profiling(renderer, FrameProfile(renderer.ctx)) as profile:
            for _ in range(2):
                frame(case.start_time + k * step)
                k += 1

    def stage(name: str) -> float:
        return statistics.median(f["stage_ms"].get(name, 0.0) for f in profile.frames)

    per_object = [max(f["object_cpu_ms"].values(), default=0.0) for f in profile.frames]
    mean_object = [
        statistics.mean(f["object_cpu_ms"].values()) if f["object_cpu_ms"] else 0.0
        for f in profile.frames
    ]
    # waits inside the frame (before its draws are all queued), and the reads once they are
    in_frame = [sum(n for k, n in f["syncs"].items() if k in IN_FRAME) for f in profile.frames]
    syncs = [sum(f["syncs"].values()) for f in profile.frames]
    label = case.scene_name if case.motion == "example" else f"{case.scene_name} {case.motion}"
    return {
        "table": 4,
        "scene": label,
        "objects": len(scene.objects),
        "triangles": result.triangles,
        "primitives": result.primitives,
        "beta": case.beta,
        "mode": case.mode,
        "shading": case.shading,
        "motion": case.motion,
        "frame_ms": round(statistics.median(walls), 3),
        "fps": round(1e3 / statistics.median(walls), 2),
        "baseline_ms": None,
        "ratio": None,
        "prepare_ms": round(stage("prepare"), 3),
        "object_cpu_ms_max": round(statistics.median(per_object), 3),
        "object_cpu_ms_mean": round(statistics.median(mean_object), 3),
        "project_ms": round(stage("project"), 3),
        "edges_ms": round(stage("edges"), 3),
        "factors_ms": round(stage("factors"), 3),
        "draw_ms": round(stage("draw"), 3),
        "rest_ms": round(stage("sky") + stage("deferred") + stage("finish"), 3),
        "profiled_ms": round(statistics.median(f["wall_ms"] for f in profile.frames), 3),
        "dispatches": int(statistics.median(f["dispatches"] for f in profile.frames)),
        "syncs": int(statistics.median(syncs)),
        "syncs_in_frame": int(statistics.median(in_frame)),
        "sync_kinds": profile.frames[-1]["syncs"],
        "culled": sum(o.primitives == 0 and not o.visible for o in result.objects),
        "width": size[0],
        "height": size[1],
        "samples": settings.samples,
        "frames": settings.frames,
    }


def format_stages_row(rec: dict[str, Any]) -> str:
    """One Markdown row of table 4."""

    def f(key: str, fmt: str = ".1f") -> str:
        value = rec.get(key)
        return "–" if value is None else format(value, fmt)

    return (
        f"| {rec['scene']} ({rec['objects']}, {rec['triangles']:,}) | {rec['primitives']:,} "
        f"| {f('frame_ms')} | {f('prepare_ms')} | {f('object_cpu_ms_mean', '.2f')} "
        f"({f('object_cpu_ms_max', '.2f')}) | {f('project_ms')} | {f('edges_ms')} "
        f"| {f('factors_ms')} | {f('draw_ms')} | {f('rest_ms')} | {rec['dispatches']} "
        f"| {rec['syncs_in_frame']} ({rec['syncs'] - rec['syncs_in_frame']}) | {rec['culled']} |"
    )
