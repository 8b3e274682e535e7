"""CPU cost of turning one rendered frame into the 8-bit pixels a PNG or video frame gets.

Renders one frame of an example scene (default fig. 9 at the middle of its [animation] block,
640x360), then times, per call (median of --repeats; CPU time of this process, so that other
work on the machine counts less, and wall time):

* the formulas one after the other: ``to_uint8(srgb_encode(tone_map(image, ev)))``;
* ``display_uint8(image, ev)`` (what ``terrell render`` and ``terrell animate`` use), and
  checks that it gives the same pixels;
* ``auto_exposure(image, background)`` (run once per frame by ``terrell animate``).

    .venv/bin/python benchmarks/display_costs.py [--repeats 9] [--size 640x360] [scene]

docs/benchmarks.md quotes its output.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from terrell import image as im
from terrell.animation import frame_times
from terrell.demo import examples_dir
from terrell.rasterizer import Renderer
from terrell.scene import load_scene


def _median_ms(call, repeats: int) -> tuple[float, float]:
    call()
    cpu, wall = [], []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        call()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return 1e3 * float(np.median(cpu)), 1e3 * float(np.median(wall))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--size", default="640x360")
    parser.add_argument("scene", nargs="?", default="fig09_sphere_grid.toml")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    scene = load_scene(examples_dir() / args.scene)
    times = frame_times(scene)
    renderer = Renderer()
    try:
        image = renderer.render(scene, time=times[len(times) // 2], size=size).image
    finally:
        renderer.release()
    background = scene.image.background
    ev = im.auto_exposure(image, background)
    formulas = im.to_uint8(im.srgb_encode(im.tone_map(image, ev)))
    same = np.array_equal(im.display_uint8(image, ev), formulas)
    print(f"{args.scene} at {size[0]}x{size[1]}, EV {ev:+.2f}; same pixels: {same}")
    print(f"{'step':44s} {'CPU ms':>7s} {'wall ms':>8s}")
    rows = [
        (
            "to_uint8(srgb_encode(tone_map(image, ev)))",
            lambda: im.to_uint8(im.srgb_encode(im.tone_map(image, ev))),
        ),
        ("display_uint8(image, ev)", lambda: im.display_uint8(image, ev)),
        ("auto_exposure(image, background)", lambda: im.auto_exposure(image, background)),
    ]
    for name, call in rows:
        cpu, wall = _median_ms(call, args.repeats)
        print(f"{name:44s} {cpu:7.1f} {wall:8.1f}")


if __name__ == "__main__":
    main()
