"""Frame times of the measured view with its static meshes kept and rebuilt every frame.

    .venv/bin/python benchmarks/measured_view.py [SCENE] [--size 160x120] [--frames 4]

The scene (default the train of fig10_train.toml, 477,640 triangles at rest in the world) is
rendered with ``view = "measured"`` at successive instants 0.1 apart, once as the renderer
does it (a uniformly moving object's mesh built once, ``terrell.scene.views.ViewMeshes``) and
once with the kept meshes discarded before every frame. Prints milliseconds per frame; the
first frame includes building the shaders and tables.
"""

from __future__ import annotations

import argparse
import time

from terrell.rasterizer import effects as rasterizer_effects
from terrell.rasterizer.renderer import Renderer
from terrell.scene.appearance import Effects
from terrell.scene.loader import load_scene
from terrell.scene.views import ViewMeshes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene", nargs="?", default="terrell/examples/fig10_train.toml")
    p.add_argument("--size", default="160x120")
    p.add_argument("--frames", type=int, default=4)
    args = p.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    scene = load_scene(args.scene).replace(effects=Effects(view="measured"))
    renderer = Renderer()
    t0 = scene.camera.time
    for label in ("kept", "rebuilt"):
        times = []
        for k in range(args.frames):
            if label == "rebuilt":
                rasterizer_effects._VIEW_MESHES[renderer] = ViewMeshes()
            start = time.perf_counter()
            renderer.render(scene, time=t0 + 0.1 * k, size=size)
            times.append(1000.0 * (time.perf_counter() - start))
        print(f"{label}: " + ", ".join(f"{t:.0f}" for t in times) + " ms")
    renderer.release()


if __name__ == "__main__":
    main()
