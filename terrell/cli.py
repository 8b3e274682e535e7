"""The ``terrell`` command line: render, animate, sweep, demo, info, experiment, compare,
bench and view."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from . import __version__
from .errors import SceneWarning, TerrellError
from .physics.projection import TESSELLATION_MODES
from .progress import Progress

EXIT_USAGE = 2


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must be 1..16384, got {text!r}")
    return w, h


def _exposure(text: str) -> float | str:
    if text.strip().lower() == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected EV stops or 'auto', got {text!r}") from None
    if value != value or abs(value) == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number of EV stops, got {text!r}")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def add_bench_arguments(b: argparse.ArgumentParser) -> None:
    """The options of ``terrell bench`` (also taken by benchmarks/bench_tables.py)."""
    b.add_argument("--size", type=_size, help="image size WIDTHxHEIGHT (default 1280x720)")
    b.add_argument("--quick", action="store_true", help="few frames, small size, 1-car train")
    b.add_argument("--json", action="store_true", help="print one JSON object with the records")
    b.add_argument("--frames", type=int, help="timed frames per row (default 5; quick 2)")
    b.add_argument("--warmup", type=int, help="untimed frames first (default 3; quick 1)")
    b.add_argument(
        "--table",
        choices=("1", "2", "3", "4", "all"),
        default="all",
        help="1, 2: the paper's tables; 3: the retarded-time budget; 4: where a frame of "
        "moving objects spends its time (default all)",
    )
    b.add_argument("--samples", type=int, choices=(1, 2, 4, 8), help="MSAA samples (default 4)")
    b.add_argument(
        "--precision",
        choices=("single", "double"),
        help="retarded_time.precision of every scene (default: each scene's own)",
    )
    b.add_argument(
        "--objects", type=lambda s: s.split(","), help="comma-separated: cube,sphere,grid,train"
    )


EPILOG_MAIN = """\
examples:
  terrell render examples/fig09_sphere_grid.toml -o sphere.png
  terrell demo                      # the paper's figures into demo-output/
  terrell COMMAND --help            # the options and examples of one command

Scene files: docs/scene-format.md; the documentation site: ./run.sh docs.
"""

EPILOG_RENDER = """\
examples:
  terrell render examples/fig09_sphere_grid.toml -o sphere.png
  terrell render examples/fig07_huge_cube.toml -o cube.png --time 40 --size 320x240
  terrell render examples/fig03_triangle_beta099.toml -o tri.png --tessellation outline --wireframe
  terrell render examples/fig14_train_circling.toml -o ring.npy   # linear float32 RGB
  terrell render examples/fig10_train.toml -o train.png --view measured   # contraction only
  terrell render examples/colourful_flyby.toml --effects-panel panel.png  # effect by effect

.png/.jpg are tone mapped and sRGB encoded (--exposure brightens by EV stops); .npy is the
linear (height, width, 3) float32 image. A bad scene file prints one line and exits with 2.
"""

EPILOG_ANIMATE = """\
examples:
  terrell animate examples/fig09_sphere_grid.toml -o sphere.mp4   # its [animation] table
  terrell animate examples/fig07_huge_cube.toml -o cube.gif --size 480x270 --fps 15
  terrell animate examples/fig07_huge_cube.toml -o frames --start 0 --end 80 --speed 20
  terrell animate examples/fig14_train_circling.toml -o ring.mp4 --workers 2   # docs/farm.md

Frame i is at world time t = start + speed * i / fps, the same picture as terrell render
--time t (a folder gets frame_0000.png ...; --linear: .npy). Ctrl-C leaves a shorter file
that plays. Defaults: the scene's [animation] table (docs/animation.md).
"""

EPILOG_DEMO = """\
examples:
  terrell demo                      # into demo-output/
  terrell demo -o figs --size 320x240
  terrell demo --video              # and mp4s of figs. 7, 9, 14 and the moving scene
"""

EPILOG_INFO = """\
examples:
  terrell info                      # e.g. 'renderer: llvmpipe (LLVM 15.0.6, 256 bits)'
  terrell info --devices            # the EGL devices: GPUs (with their CUDA number), llvmpipe
"""

EPILOG_SWEEP = """\
examples:
  terrell sweep examples/fig09_sphere_grid.toml --set 'camera.velocity=[{0.5,0.9,0.99},0,0]' -o row
  terrell sweep SCENE --set 'objects[sphere].size={3,6}' --set 'image.exposure={0,1}' -o grid

KEY is a scene-file field (tables and fields joined by dots; objects[N] or objects[NAME]);
VALUE a TOML value in which {a,b,...} lists alternatives. The stills are the product of all
--set options: DIR/sweep_000.png ... and DIR/sweep.tsv with their values (docs/farm.md).
"""

EPILOG_EXPERIMENT = """\
examples:
  terrell experiment retarded-time -o experiment-output
  terrell experiment retarded-time --betas 0.9 0.99 --duration 10 --fps 60

It writes the iteration-count plots of the paper's figures 11 and 12 and prints a summary.
"""

EPILOG_COMPARE = """\
examples:
  terrell compare examples/fig07_huge_cube.toml --size 320x240 -o diff.png
  terrell compare examples/fig09_sphere_grid.toml --size 160x120 --modes adaptive --json

Rows: triangles drawn, edge error in pixels, mismatched pixels, colour error, per mode.
The difference image: red only the rasterizer covers a pixel, blue only the ray tracer,
yellow different objects, green the colour error.
"""

EPILOG_BENCH = """\
examples:
  terrell bench --quick             # 256x144, a few frames: about 25 s on llvmpipe
  terrell bench                     # the full tables at 1280x720: minutes
  terrell bench --table 2 --objects cube,sphere --frames 10 --size 640x360
  terrell bench --table 4 --size 640x360    # moving objects: stage by stage
  terrell bench --json > run.json

What each column means: docs/benchmarks.md.
"""

EPILOG_VIEW = """\
examples:
  terrell view examples/fig09_sphere_grid.toml           # W/S throttle, drag to look, H: keys
  terrell view examples/fig07_huge_cube.toml --size 640x360 --record flight.toml
  terrell view --replay flight.toml                      # fly a recorded path again
  terrell view SCENE --exit-after-frames 30 --screenshot shot.png   # (under Xvfb, say)

Needs a display (the viewer extra: moderngl-window, glfw). Keys, HUD, record and replay:
docs/viewer.md.
"""


def _subparser(sub, name: str, help: str, epilog: str) -> argparse.ArgumentParser:
    return sub.add_parser(
        name,
        help=help,
        description=help[0].upper() + help[1:] + ".",
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def add_effects_arguments(r: argparse.ArgumentParser) -> None:
    """The effect switches of ``terrell render`` (docs/appearance.md)."""
    g = r.add_argument_group("effects (default: the scene's [effects], all on)")
    g.add_argument("--no-doppler", action="store_true", help="no wavelength shift")
    g.add_argument(
        "--no-searchlight", action="store_true", help="no Doppler brightness change (beaming)"
    )
    g.add_argument(
        "--view",
        choices=("seen", "measured", "classical"),
        help="seen: what the camera sees; measured: positions at the camera's time in its "
        "frame (contraction, no light delay); classical: no relativity",
    )
    g.add_argument(
        "--effects-panel",
        type=Path,
        metavar="OUT.png",
        help="write classical, measured, seen without Doppler and seen side by side",
    )


def apply_effect_arguments(scene, args):
    """The scene with the effect flags of ``args`` applied to its ``effects``."""
    changes = {}
    if args.no_doppler:
        changes["doppler"] = False
    if args.no_searchlight:
        changes["searchlight"] = False
    if args.view is not None:
        changes["view"] = args.view
    if not changes:
        return scene
    return scene.replace(effects=dataclasses.replace(scene.effects, **changes))


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="terrell",
        description="Render what the world looks like near the speed of light.",
        epilog=EPILOG_MAIN,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"terrell {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = _subparser(sub, "render", "render a scene file to an image", EPILOG_RENDER)
    r.add_argument("scene", type=Path, help="scene file (TOML, see docs/scene-format.md)")
    r.add_argument("-o", "--output", type=Path, help="OUT.png, OUT.jpg or OUT.npy")
    r.add_argument("--time", type=_finite, help="world time t̂ of the frame (default camera.time)")
    r.add_argument("--size", type=_size, help="image size WIDTHxHEIGHT")
    r.add_argument(
        "--tessellation",
        choices=TESSELLATION_MODES,
        help="adaptive (eq 10), outline (eq 11) or off (default image.tessellation)",
    )
    r.add_argument("--wireframe", action="store_true", help="overlay the tessellated triangles")
    r.add_argument(
        "--exposure",
        type=_exposure,
        help="PNG exposure in EV stops, or 'auto' (the key-value exposure of the frame; "
        "default image.exposure, which is auto unless the scene sets it)",
    )
    r.add_argument("--samples", type=int, choices=(1, 2, 4, 8), help="MSAA samples")
    r.add_argument(
        "--deferred-shading",
        choices=("auto", "on", "off"),
        default="auto",
        help="shade objects in a pass after the draws, not in them (auto: dense meshes; "
        "never textured, Gouraud-shaded or blinking ones)",
    )

    add_effects_arguments(r)

    add_animate_parser(sub)

    d = _subparser(sub, "demo", "render the paper's figures from the example scenes", EPILOG_DEMO)
    d.add_argument("-o", "--output", type=Path, default=Path("demo-output"), help="folder")
    d.add_argument("--size", type=_size, help="override every image size WIDTHxHEIGHT")
    d.add_argument(
        "--video",
        action="store_true",
        help="also write mp4s of figs. 7, 9, 14 and the "
        "camera-and-objects scene over their [animation] times",
    )
    d.add_argument(
        "--video-size", type=_size, default=(480, 270), help="video size (default 480x270)"
    )
    d.add_argument("--video-fps", type=float, default=12.0, help="video frame rate (default 12)")
    d.add_argument(
        "--video-seconds",
        type=float,
        default=3.0,
        help="length of each video: its scene's [animation] times in this many seconds (default 3)",
    )

    i = _subparser(sub, "info", "print the OpenGL renderer, version and limits", EPILOG_INFO)
    i.add_argument(
        "--devices", action="store_true", help="list the EGL devices (GPUs) workers can use"
    )

    add_sweep_parser(sub)

    e = _subparser(sub, "experiment", "run one of the paper's experiments", EPILOG_EXPERIMENT)
    e.add_argument("name", choices=("retarded-time",), help="retarded-time: paper figs. 11, 12")
    e.add_argument("-o", "--output", type=Path, default=Path("experiment-output"), help="folder")
    e.add_argument("--betas", type=float, nargs="+", default=[0.5, 0.99], help="cube speeds")
    e.add_argument(
        "--duration", type=float, default=20.0, help="camera time around closest approach"
    )
    e.add_argument("--fps", type=float, default=30.0, help="frames per unit time")

    c = _subparser(
        sub, "compare", "measure the rasterizer against the reference ray tracer", EPILOG_COMPARE
    )
    c.add_argument("scene", type=Path, help="scene file (TOML)")
    c.add_argument("--size", type=_size, help="image size WIDTHxHEIGHT (default: the scene's)")
    c.add_argument(
        "--modes",
        nargs="+",
        choices=TESSELLATION_MODES,
        default=list(TESSELLATION_MODES),
        help="tessellation modes to measure (default all)",
    )
    c.add_argument("--json", action="store_true", help="print JSON records")
    c.add_argument("-o", "--output", type=Path, help="difference image (.png)")

    b = _subparser(
        sub, "bench", "time the paper's tables 1 and 2 beside a plain baseline", EPILOG_BENCH
    )
    add_bench_arguments(b)

    from .viewer import add_view_arguments

    v = _subparser(sub, "view", "fly through a scene in a window", EPILOG_VIEW)
    add_view_arguments(v, _size)
    return p


def add_animate_parser(sub) -> None:
    """The ``terrell animate`` subcommand (:mod:`terrell.animation`)."""
    a = _subparser(
        sub,
        "animate",
        "render a scene at successive world times to OUT.mp4, OUT.gif or a folder of PNGs",
        EPILOG_ANIMATE,
    )
    a.add_argument("scene", type=Path, help="scene file (TOML, see docs/scene-format.md)")
    a.add_argument(
        "-o", "--output", type=Path, required=True, help="OUT.mp4, OUT.gif or a folder OUT"
    )
    a.add_argument("--start", type=float, help="world time of the first frame (default: scene)")
    length = a.add_mutually_exclusive_group()
    length.add_argument("--end", type=float, help="world time the animation ends (exclusive)")
    length.add_argument("--duration", type=float, help="length in seconds of video")
    a.add_argument("--fps", type=float, help="frames per second of video (default 30)")
    a.add_argument("--speed", type=float, help="world time per second of video (default 1)")
    a.add_argument("--size", type=_size, help="image size WIDTHxHEIGHT")
    a.add_argument(
        "--exposure",
        type=_exposure,
        help="exposure in EV stops, or 'auto' (default image.exposure; auto adapts smoothly "
        "in a video, per frame in PNGs)",
    )
    a.add_argument("--tessellation", choices=TESSELLATION_MODES)
    a.add_argument("--samples", type=int, choices=(1, 2, 4, 8), help="MSAA samples")
    a.add_argument(
        "--linear", action="store_true", help="write linear float32 OUT/frame_NNNN.npy files"
    )
    add_farm_arguments(a)


def _workers(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'auto', got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {n}")
    return n


def add_farm_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--ray`` (:mod:`terrell.farm`, docs/farm.md)."""
    p.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="render with N worker processes (auto: one per GPU, else one per two cores); "
        "default 1 (this process), auto with --ray",
    )
    p.add_argument(
        "--ray",
        nargs="?",
        const="auto",
        default=None,
        metavar="ADDRESS",
        help="render on Ray actors: the cluster at ADDRESS, else a running one, else a local "
        "one (needs terrell[cluster])",
    )


def add_sweep_parser(sub) -> None:
    """The ``terrell sweep`` subcommand (:mod:`terrell.farm.sweep`)."""
    w = _subparser(
        sub, "sweep", "render stills for every combination of values of scene fields", EPILOG_SWEEP
    )
    w.add_argument("scene", type=Path, help="scene file (TOML, see docs/scene-format.md)")
    w.add_argument(
        "--set",
        dest="assignments",
        action="append",
        nargs="+",
        required=True,
        metavar="KEY=VALUE",
        help="a scene field and its values, e.g. 'camera.velocity=[0,0,-{0.5,0.9,0.99}]' "
        "(TOML value; {a,b,...} lists alternatives); repeat for a product",
    )
    w.add_argument("-o", "--output", type=Path, required=True, help="folder for the stills")
    w.add_argument("--time", type=float, help="world time t̂ of every still (default camera.time)")
    w.add_argument("--size", type=_size, help="image size WIDTHxHEIGHT")
    w.add_argument(
        "--exposure",
        type=_exposure,
        help="exposure in EV stops, or 'auto' (each still's own; default image.exposure)",
    )
    w.add_argument("--tessellation", choices=TESSELLATION_MODES)
    w.add_argument("--samples", type=int, choices=(1, 2, 4, 8), help="MSAA samples")
    add_farm_arguments(w)


def _cmd_sweep(args) -> int:
    from .farm.sweep import Sweep, parse_assignments, render_sweep

    assignments = parse_assignments(args.assignments)
    sweep = Sweep.build(args.scene, assignments)
    with Progress(len(sweep), "sweep") as progress:

        def on_still(index, path, stats) -> None:
            progress.step(path.name)
            progress.advance()

        paths = render_sweep(
            sweep,
            args.output,
            time=args.time,
            size=args.size,
            exposure=args.exposure,
            tessellation=args.tessellation,
            samples=args.samples,
            on_still=on_still,
            **_farm_options(args),
        )
    for path, combo in zip(paths, sweep.combinations, strict=True):
        values = ", ".join(f"{a.key}={t}" for a, t in zip(sweep.assignments, combo, strict=True))
        print(f"{path}  {values}")
    print(f"wrote {len(paths)} stills and {args.output / 'sweep.tsv'}")
    return 0


def _error(msg: str) -> int:
    print(f"terrell: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def _check_output(path: Path) -> None:
    if path.suffix.lower() not in (".png", ".jpg", ".jpeg", ".npy"):
        raise TerrellError(
            f"{path}: unsupported image format '{path.suffix}' (use .png, .jpg or .npy)"
        )
    if not path.parent.exists():
        raise TerrellError(f"{path}: output folder {path.parent} does not exist")


def _write(path: Path, image, exposure: float | str, background=None) -> None:
    from .image import write_image

    try:
        write_image(path, image, exposure_ev=exposure, background=background)
    except OSError as exc:
        raise TerrellError(f"{path}: cannot write image: {exc.strerror or exc}") from None


def _cmd_render(args) -> int:
    from .rasterizer import Renderer
    from .scene import load_scene

    if args.output is None and args.effects_panel is None:
        raise TerrellError("render: give -o OUT (the frame) and/or --effects-panel OUT.png")
    for path in (args.output, args.effects_panel):
        if path is not None:
            _check_output(path)
    if args.effects_panel is not None and args.effects_panel.suffix.lower() == ".npy":
        raise TerrellError(f"{args.effects_panel}: the effects panel is a picture (.png, .jpg)")
    with Progress(4, "render") as progress:
        progress.step("loading scene")
        scene = apply_effect_arguments(load_scene(args.scene), args)
        progress.advance()
        progress.step("starting OpenGL")
        renderer = Renderer()
        renderer.deferred_shading = {"auto": "auto", "on": True, "off": False}[
            args.deferred_shading
        ]
        progress.advance()
        progress.step("rendering")
        options = {
            "time": args.time,
            "size": args.size,
            "tessellation": args.tessellation,
            "wireframe": True if args.wireframe else None,
            "samples": args.samples,
        }
        result = renderer.render(scene, **options)  # its warnings: after it (run_command)
        progress.advance()
        progress.step("writing")
        if args.output is not None:
            exposure = scene.image.exposure if args.exposure is None else args.exposure
            _write(args.output, result.image, exposure, scene.image.background)
        if args.effects_panel is not None:
            _write_panel(args.effects_panel, renderer, scene, options, args.exposure)
        progress.advance()
    renderer.release()
    if args.effects_panel is not None:
        print(
            f"{args.effects_panel}: effects panel (classical, measured, seen without Doppler, seen)"
        )
    if args.output is None:
        return 0
    print(
        f"{args.output}: {result.camera.width}x{result.camera.height}, t = {result.camera.time:g}, "
        f"tessellation {result.tessellation}: {result.triangles} triangles -> "
        f"{result.primitives} drawn"
    )
    _report_retarded(result)
    return 0


def _write_panel(path: Path, renderer, scene, options: dict, exposure) -> None:
    from .effects_panel import write_effects_panel

    if exposure is not None:
        scene = scene.replace(image=dataclasses.replace(scene.image, exposure=exposure))
    try:
        write_effects_panel(path, renderer, scene, **options)
    except OSError as exc:
        raise TerrellError(f"{path}: cannot write image: {exc.strerror or exc}") from None


def _report_retarded(result) -> None:
    """One line per moving object: its retarded-time work; a warning where it failed."""
    for obj in result.objects:
        r = obj.retarded
        if r is None:
            continue
        print(
            f"  {obj.name}: retarded time by {r.solver} from guess '{r.initial_guess}': "
            f"{r.mean_iterations:.2f} iterations per vertex (max {r.max_iterations})"
        )
        if r.unconverged:
            hint = "raise retarded_time.max_iterations"
            if r.solver != "newton":
                hint += " or use Newton"
            print(
                f"terrell: warning: {obj.name}: {r.unconverged} of {r.vertices} vertices did not "
                f"converge and are not drawn ({hint})",
                file=sys.stderr,
            )


def _farm_options(args) -> dict:
    """The keyword arguments of :func:`terrell.farm.render_animation` from the options."""
    workers = args.workers if args.workers is not None else ("auto" if args.ray else 1)
    if args.ray is None:
        return {"workers": workers}
    return {"workers": workers, "cluster": "ray", "address": args.ray}


def _cmd_animate(args) -> int:
    from .animation import frame_times, output_kind
    from .scene import load_scene

    output_kind(args.output, args.linear)  # a bad output fails before the scene loads
    scene = load_scene(args.scene)
    total = len(frame_times(scene, args.start, args.end, args.duration, args.fps, args.speed))
    with Progress(total, "animate") as progress:
        begin = time.monotonic()

        def on_frame(stats, total: int) -> None:
            done = stats.index + 1
            rate = done / max(time.monotonic() - begin, 1e-9)
            progress.step(f"{rate:.2f} frames/s, {(total - done) / rate:.0f} s left")
            progress.advance()

        result = _animate_frames(scene, args, on_frame)  # warnings: after it (run_command)
    t = result.times
    w, h = result.size
    last = t[len(result.frames) - 1] if result.frames else t.start
    print(
        f"{result.path}: {len(result.frames)} frames {w}x{h} at {t.fps:g} fps, "
        f"t = {t.start:g} .. {last:g} ({t.speed:g} world time per second of video); "
        f"{result.frames_per_second:.2f} frames/s, {result.encoding_share:.0%} writing"
    )
    if result.interrupted:
        print(
            f"terrell: interrupted: {result.path} holds the first {len(result.frames)} of "
            f"{len(t)} frames",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    return 0


def _animate_frames(scene, args, on_frame):
    from .animation import animate
    from .farm import render_animation

    farmed = args.ray is not None or args.workers not in (None, 1)
    return (render_animation if farmed else animate)(
        scene,
        args.output,
        start=args.start,
        end=args.end,
        duration=args.duration,
        fps=args.fps,
        speed=args.speed,
        size=args.size,
        exposure=args.exposure,
        tessellation=args.tessellation,
        samples=args.samples,
        linear=args.linear,
        on_frame=on_frame,
        **(_farm_options(args) if farmed else {}),
    )


def _cmd_demo(args) -> int:
    from .demo import DEMO_FRAMES, examples_dir
    from .rasterizer import Renderer
    from .scene import load_scene

    out = args.output
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TerrellError(f"{out}: cannot create output folder: {exc.strerror or exc}") from None
    renderer = Renderer()
    written = []
    with Progress(len(DEMO_FRAMES), "demo") as progress:
        for frame in DEMO_FRAMES:
            progress.step(frame.output)
            scene = load_scene(examples_dir() / frame.scene)
            result = renderer.render(
                scene, size=args.size, tessellation=frame.tessellation, wireframe=frame.wireframe
            )
            path = out / frame.output
            if frame.effects_panel:
                _write_panel(path, renderer, scene, {"size": args.size}, None)
            else:
                _write(path, result.image, scene.image.exposure, scene.image.background)
            written.append((path, frame, result))
            renderer.forget_history()
            progress.advance()
    videos = _demo_videos(args, renderer) if args.video else []
    renderer.release()
    for path, frame, result in written:
        print(f"{path}  {frame.title}  ({result.triangles} triangles -> {result.primitives} drawn)")
    for video, result in videos:
        print(f"{result.path}  {video.title}  ({len(result.frames)} frames)")
    also = f" and {len(videos)} videos" if videos else ""
    print(f"wrote {len(written)} images{also} to {out.resolve()}")
    return 0


def _demo_videos(args, renderer) -> list:
    """``terrell demo --video``: the demo's videos, one renderer for all."""
    from .animation import animate, frame_times
    from .demo import DEMO_VIDEOS, examples_dir
    from .scene import load_scene

    scenes = [load_scene(examples_dir() / v.scene) for v in DEMO_VIDEOS]
    if not (args.video_fps > 0 and args.video_seconds > 0):
        raise TerrellError("--video-fps and --video-seconds must be > 0")
    # Each scene's whole [animation] range in video_seconds.
    speeds = [(s.animation.end - s.animation.start) / args.video_seconds for s in scenes]
    pairs = list(zip(scenes, speeds, strict=True))
    total = sum(len(frame_times(s, fps=args.video_fps, speed=k)) for s, k in pairs)
    done = []
    with Progress(total, "demo videos") as progress:
        for video, (scene, speed) in zip(DEMO_VIDEOS, pairs, strict=True):
            progress.step(video.output)
            result = animate(
                scene,
                args.output / video.output,
                fps=args.video_fps,
                speed=speed,
                size=args.video_size,
                renderer=renderer,
                on_frame=lambda stats, total: progress.advance(),
            )
            done.append((video, result))
            if result.interrupted:
                raise KeyboardInterrupt
    return done


def _cmd_info(args) -> int:
    import numpy as np

    if args.devices:
        from .farm.devices import egl_devices, format_devices

        print("\n".join(format_devices(egl_devices())))
        return 0

    from .rasterizer import Renderer

    print(f"terrell {__version__} (Python {platform.python_version()}, NumPy {np.__version__})")
    renderer = Renderer()  # without EGL or OpenGL 4.5: one line saying what to install
    info = renderer.info()
    renderer.release()
    for key, value in info.items():
        print(f"{key}: {value}")
    return 0


def _cmd_experiment(args) -> int:
    from .experiments.retarded_time import format_summary, run_experiment

    if any(not 0.0 < b < 1.0 for b in args.betas):
        raise TerrellError(f"--betas: every speed must be in (0, 1), got {args.betas}")
    if not (args.duration > 0 and args.fps > 0):
        raise TerrellError("--duration and --fps must be > 0")
    try:
        args.output.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TerrellError(f"{args.output}: cannot create output folder: {exc.strerror}") from None
    with Progress(1, "experiment") as progress:
        progress.step("iterating")
        summary = run_experiment(args.output, tuple(args.betas), args.duration, args.fps)
        progress.advance()
    print(format_summary(summary))
    return 0


def _cmd_compare(args) -> int:
    from .compare import run_compare_cli

    return run_compare_cli(args.scene, args.size, tuple(args.modes), args.json, args.output)


def _cmd_view(args) -> int:
    from .viewer.app import run_viewer

    return run_viewer(args)


def _cmd_bench(args) -> int:
    return run_bench(args)


def run_bench(args: argparse.Namespace, save_json: Path | None = None) -> int:
    """Check the options of :func:`add_bench_arguments` and run the benchmark
    (:func:`terrell.bench.main`); ``save_json``: also write the JSON document there."""
    from .bench import TABLE1_OBJECTS
    from .bench import main as bench_main

    if args.frames is not None and args.frames < 1:
        raise TerrellError(f"--frames must be >= 1, got {args.frames}")
    if args.warmup is not None and args.warmup < 0:
        raise TerrellError(f"--warmup must be >= 0, got {args.warmup}")
    unknown = [o for o in args.objects or () if o not in TABLE1_OBJECTS]
    if unknown:
        raise TerrellError(f"--objects: unknown {', '.join(unknown)} (cube, sphere, grid, train)")
    return bench_main(
        size=args.size,
        quick=args.quick,
        as_json=args.json,
        frames=args.frames,
        table=args.table,
        warmup=args.warmup,
        samples=args.samples,
        objects=args.objects,
        save_json=save_json,
        precision=getattr(args, "precision", None),
    )


EXIT_INTERNAL = 1
EXIT_INTERRUPTED = 130


def run_command(command: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run one CLI command so that whatever goes wrong ends in one line on stderr.

    Every front end's command goes through here (``render``, ``compare``, ``animate``,
    ``view``...). A :class:`~terrell.errors.TerrellError` (a scene error: file, field,
    reason; a missing OpenGL driver; a file that cannot be written) prints
    ``terrell: error: <message>`` and gives exit status 2; so do running out of memory and
    an operating-system error. Any other exception is a bug in terrell: one line
    ``terrell: internal error: ...`` and status 1 (``TERRELL_DEBUG=1`` shows the
    traceback). Warnings raised while the command runs are held back: after a failure only
    the error line is printed; after success each warning is printed as one
    ``terrell: warning: <message>`` line.

    Parameters
    ----------
    command : callable
        ``command(args) -> exit status``.
    args : argparse.Namespace

    Returns
    -------
    int
        The exit status.
    """
    debug = os.environ.get("TERRELL_DEBUG", "") not in ("", "0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            status = command(args)
        except TerrellError as exc:
            return _error(str(exc))
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
        except MemoryError:
            return _error("out of memory (try a smaller --size or fewer objects)")
        except BrokenPipeError:
            raise  # not an error of the command: main() ends quietly
        except OSError as exc:
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            return _error(f"{where}{exc.strerror or exc}")
        except Exception as exc:  # a bug: still one line, unless debugging
            if debug:
                raise
            reason = " ".join(str(exc).split())[:300] or "(no message)"
            print(
                f"terrell: internal error: {type(exc).__name__}: {reason} "
                "(TERRELL_DEBUG=1 shows the traceback)",
                file=sys.stderr,
            )
            return EXIT_INTERNAL
    _print_warnings(caught)
    return status


def _print_warnings(caught: Sequence[warnings.WarningMessage]) -> None:
    """One line per distinct warning; a library's deprecation notices are for its developers."""
    package = str(Path(__file__).resolve().parent)
    seen: set[str] = set()
    for w in caught:
        if issubclass(w.category, DeprecationWarning | PendingDeprecationWarning) and not str(
            Path(w.filename).resolve()
        ).startswith(package):
            continue
        text = " ".join(str(w.message).split())
        if not isinstance(w.message, SceneWarning):
            text = f"{w.category.__name__}: {text}"
        if text not in seen:
            seen.add(text)
            print(f"terrell: warning: {text}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 bad input or environment)."""
    args = _parser().parse_args(argv)
    commands = {
        "render": _cmd_render,
        "animate": _cmd_animate,
        "demo": _cmd_demo,
        "info": _cmd_info,
        "experiment": _cmd_experiment,
        "compare": _cmd_compare,
        "bench": _cmd_bench,
        "view": _cmd_view,
        "sweep": _cmd_sweep,
    }
    try:
        status = run_command(commands[args.command], args)
        sys.stdout.flush()
    except BrokenPipeError:  # the reader of our output went away (`terrell ... | head -1`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    return status


if __name__ == "__main__":
    sys.exit(main())
