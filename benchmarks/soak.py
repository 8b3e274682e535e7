"""Soak test: memory over many frames, each with a new Mesh and new scene objects.

A script that builds its scene anew every frame (a new ``Mesh``, new ``SceneObject``s, one of
them moving) must keep the process flat: the renderer releases the GPU buffers of meshes and
the retarded-time state of objects the program no longer holds. This prints, every
``frames / 10`` frames, the process's resident memory (VmRSS), the meshes and moving-object
states the renderer holds on the GPU, and the bytes of the shared arrays' regions they use.

    .venv/bin/python benchmarks/soak.py --frames 10000 --size 32x24
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from terrell.rasterizer import Renderer
from terrell.scene import Light, Scene, SceneObject
from terrell.scene.model import ImageSettings


def rss_mb() -> float:
    """Resident set size of this process in MB (Linux /proc)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def gpu_held(renderer: Renderer) -> tuple[int, int, int]:
    """(meshes, moving-object states, bytes of the shared arrays' regions in use: the meshes'
    arrays, the objects' work buffers, histories and motion tables) the renderer holds."""

    def in_use(pool) -> int:
        if hasattr(pool, "unit_bytes"):  # a BufferPool: bytes per unit of each buffer
            per_unit = sum(pool.unit_bytes.values())
        else:  # a TexelPool: 4-byte components per element of each array
            per_unit = sum(4 * components for _, components in pool.specs.values())
        return pool.regions.used * per_unit

    arrays, work, moving = renderer.mesh_arrays, renderer.work_arrays, renderer.moving
    pools = (
        arrays.vertices,
        arrays.triangles,
        arrays.edges,
        work.vertices,
        work.edges,
        work.triangles,
        work.commands,
        moving.histories,
        moving.tables,
    )
    return len(renderer._meshes), len(moving._states), sum(in_use(p) for p in pools)


def frame_scene(i: int, sphere: SceneObject, image: ImageSettings) -> Scene:
    """Frame ``i``: a newly scaled sphere mesh at rest and a new moving cube."""
    mesh = sphere.mesh.scaled(1.0 + 1e-4 * (i % 1000))  # a new Mesh object every frame
    still = dataclasses.replace(sphere, mesh=mesh)
    moving = SceneObject.builtin("cube", position=(1.5, 0.0, -6.0), velocity=(-0.5, 0.0, 0.0))
    return Scene(image=image, lights=[Light()], objects=[still, moving])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=1000)
    p.add_argument("--size", default="32x24", help="WIDTHxHEIGHT")
    p.add_argument("--json", action="store_true", help="print the records as JSON")
    args = p.parse_args()
    width, height = (int(v) for v in args.size.lower().split("x"))
    image = ImageSettings(width=width, height=height, samples=1)
    sphere = SceneObject.builtin("sphere", position=(-1.0, 0.0, -6.0))
    renderer = Renderer()
    records = []
    every = max(1, args.frames // 10)
    start = time.perf_counter()
    for i in range(args.frames + 1):
        renderer.render(frame_scene(i, sphere, image), time=0.01 * i)
        if i % every == 0:
            meshes, states, nbytes = gpu_held(renderer)
            records.append(
                {
                    "frame": i,
                    "rss_mb": round(rss_mb(), 1),
                    "gpu_meshes": meshes,
                    "moving_states": states,
                    "mesh_buffer_bytes": nbytes,
                    "seconds": round(time.perf_counter() - start, 1),
                }
            )
            if not args.json:
                r = records[-1]
                print(
                    f"frame {i:6d}: RSS {r['rss_mb']:7.1f} MB, {meshes} GPU meshes "
                    f"({nbytes / 1024:.0f} KiB), {states} moving states, {r['seconds']:.0f} s",
                    flush=True,
                )
    renderer.release()
    if args.json:
        print(json.dumps(records))


if __name__ == "__main__":
    main()
