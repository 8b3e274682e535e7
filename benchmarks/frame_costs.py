"""The fixed costs of a frame, whatever it draws: clear, MSAA resolve and read-back.

    .venv/bin/python benchmarks/frame_costs.py [--size 1280x720] [--samples 4] [--repeat 15]

Times, least of ``--repeat`` calls each (``ctx.finish()`` inside the timing), the pieces every
frame of both pipelines pays on the renderer's own render target (``terrell.rasterizer``'s
``RenderTarget``): the clear of the multisampled float colour and depth buffers, the resolve into
the one-sample image, the read-back of RGB into NumPy and the row flip, the finite check, the
whole read as ``Renderer`` does it (resolve, read-back into a buffer kept between frames,
flip, finite check), and for comparison that read as it was before: reading into a new
buffer each frame, and before commit e103334 also RGBA read back, alpha dropped and rows
flipped by one strided NumPy copy. Then a plain frame that draws nothing (table 1's cube
seen by the plain pipeline at 0.99c, where it is behind the camera), and last the scene check
both pipelines make every frame (``validate_scene``) for that scene and for
``examples/moving_camera_and_objects.toml`` (least of ten times ``--repeat`` calls).

docs/benchmarks.md ("benchmarks/frame_costs.py: the fixed costs of a frame") quotes this script.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrell import bench  # noqa: E402
from terrell.rasterizer import Renderer  # noqa: E402
from terrell.scene import load_scene  # noqa: E402
from terrell.scene.model import validate_scene  # noqa: E402


def least_ms(call, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(1e3 * (time.perf_counter() - start))
    return min(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    settings = bench.BenchSettings(size=(w, h), samples=args.samples)
    scene, t = bench.table1_scene("cube", 0.99, settings, "off")
    renderer = Renderer()
    renderer.render_plain(scene, time=t)  # allocates the render target
    ctx = renderer.ctx
    with ctx:
        target = renderer._render_target((w, h), args.samples)  # the one it used
        image = target.read()
        source = target.fbo if target.resolved is None else target.resolved  # no MSAA: as is

        def clear():
            renderer._begin_frame(scene, target)
            ctx.finish()

        def resolve():
            ctx.copy_framebuffer(target.resolved, target.fbo)
            ctx.finish()

        def read_rgb():  # RenderTarget.read without the resolve
            return target.read(shaded=target.resolved is not None)

        def read_new_buffer():  # Renderer._read from e103334 until dcb653d
            if target.resolved is not None:
                ctx.copy_framebuffer(target.resolved, target.fbo)
            data = np.frombuffer(source.read(components=3, dtype="f4"), "f4")
            return np.all(np.isfinite(data.reshape(h, w, 3)[::-1].copy()))

        def read_before():  # Renderer._read before e103334
            if target.resolved is not None:
                ctx.copy_framebuffer(target.resolved, target.fbo)
            data = np.frombuffer(source.read(components=4, dtype="f4"), "f4")
            old = data.reshape(h, w, 4)[::-1, :, :3].copy()
            return np.all(np.isfinite(old))

        rows = {
            "clear (colour and depth, all samples)": clear,
            "resolve": resolve,
            "read-back of RGB and row flip": read_rgb,
            "finite check": lambda: np.all(np.isfinite(image)),
            "the whole read (Renderer._read)": lambda: renderer._read(target),
            "the whole read into a new buffer each frame (e103334 until dcb653d)": read_new_buffer,
            "the whole read before e103334 (RGBA, alpha dropped by a strided copy)": read_before,
        }
        if target.resolved is None:  # no MSAA: nothing to resolve
            del rows["resolve"]
        results = {k: least_ms(call, args.repeat) for k, call in rows.items()}
    results["plain frame that draws nothing"] = least_ms(
        lambda: renderer.render_plain(scene, time=t), args.repeat
    )
    # the scene check both pipelines make every frame (scenes are mutable: nothing cached)
    moving = load_scene(ROOT / "examples" / "moving_camera_and_objects.toml")
    for label, checked in (("table 1's cube", scene), ("moving_camera_and_objects.toml", moving)):
        results[f"scene check (validate_scene), {label}"] = least_ms(
            lambda checked=checked: validate_scene(checked), 10 * args.repeat
        )
    renderer.release()
    print(f"{w}x{h}, {args.samples} MSAA samples; least of {args.repeat}, ms")
    print()
    print("| piece | ms |")
    print("|---|---:|")
    for key, ms in results.items():
        print(f"| {key} | {ms:.2f} |" if ms < 1.0 else f"| {key} | {ms:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
