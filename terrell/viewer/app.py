"""The viewer's window and frame loop (moderngl-window, glfw backend).

Each frame: the keys and the mouse change the :class:`~.controls.Pilot`; the wall clock
advances the flight; the scene is rendered at the flight's world time with the flown camera
(``Renderer.render(..., read=False)``) at the size :class:`~.resolution.DynamicResolution`
chooses; :class:`~terrell.rasterizer.display.Display` tone maps the frame's texture into the
window and blends the HUD over it. No image is read back, except once for ``--screenshot``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import time as _time
from pathlib import Path

import numpy as np

from ..errors import TerrellError
from ..physics.flight import FlightState
from ..physics.worldlines import Orientation
from ..scene import load_scene
from ..scene.model import Camera, Scene
from .controls import BINDINGS, EFFECT_SWITCHES, Pilot, ReplayPath
from .hud import HudStats, draw_table, draw_text, help_rows, hud_lines
from .recording import Recorder
from .resolution import DynamicResolution

__all__ = ["run_viewer", "NO_DISPLAY"]

NO_DISPLAY = "no display: set DISPLAY, or use terrell animate"
_HUD_REFRESH = 0.25  # seconds between HUD redraws
_IDLE_SLEEP = 1.0 / 120.0  # the loop's pause when nothing needs rendering
_AUTO_EXPOSURE_PERIOD = 0.5  # seconds between automatic exposure updates


def _open_window(title: str, size: tuple[int, int]):
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise TerrellError(NO_DISPLAY)
    try:
        from moderngl_window.context.glfw import Window
    except ImportError as exc:
        raise TerrellError(
            f"terrell view needs the viewer extra ({exc.name} is missing): "
            "pip install 'terrell[viewer]' (./run.sh installs it)"
        ) from None
    try:
        return Window(title=title, size=size, gl_version=(4, 5), vsync=False, resizable=True)
    except Exception as exc:  # glfw raises plain exceptions when the display cannot be opened
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise TerrellError(
            f"no display: cannot open a window with OpenGL 4.5 on DISPLAY="
            f"{os.environ.get('DISPLAY', '')!r} ({reason}); set DISPLAY, or use terrell animate"
        ) from None


def _is_static(scene: Scene) -> bool:
    """Whether nothing in the scene changes with world time (objects at rest, fixed, steady)."""
    for obj in scene.objects:
        motion = obj.motion
        if not getattr(motion, "is_uniform", False):
            return False
        if np.any(np.asarray(motion.velocity(0.0)) != 0.0):
            return False
        if not getattr(obj.spin, "is_fixed", False) or obj.material.blink_period > 0.0:
            return False
    return True


def _flown_camera(scene: Scene, pilot: Pilot) -> Camera:
    """The scene camera replaced by the flown state (a replay renders the path's own camera,
    exactly as ``terrell render --time`` does)."""
    f = pilot.flight
    if pilot.replay is not None:
        return dataclasses.replace(pilot.replay.camera, time=f.time)
    return Camera(
        time=f.time,
        worldline=f.worldline(),
        orientation=Orientation(f.forward, f.up),
        fov_y=scene.camera.fov_y,
        near=scene.camera.near,
    )


def _load(args) -> tuple[Scene, Path, ReplayPath | None]:
    if args.scene is None and args.replay is None:
        raise TerrellError("view: give a SCENE file, or --replay FLIGHT")
    for out in (args.record, args.screenshot, args.state_out):
        if out is not None and not Path(out).parent.exists():  # before the flight, not after
            raise TerrellError(f"{out}: output folder {Path(out).parent} does not exist")
    source = args.scene if args.scene is not None else args.replay
    scene = load_scene(source)
    replay = None
    if args.replay is not None:
        path_scene = scene if args.scene is None else load_scene(args.replay)
        scene.camera = path_scene.camera
        replay = ReplayPath(path_scene.camera)
    return scene, Path(source), replay


def _exposure_rule():
    """terrell.image.auto_exposure, where terrell.image has one (None otherwise)."""
    from .. import image

    return getattr(image, "auto_exposure", None)


def _pilot(scene: Scene, args, replay: ReplayPath | None) -> Pilot:
    cam = scene.camera
    exposure = scene.image.exposure
    fixed = isinstance(exposure, (int, float)) and not isinstance(exposure, bool)
    can_auto = _exposure_rule() is not None
    t = float(cam.time)
    flight = FlightState.from_camera(
        t, cam.position_at(t), cam.velocity_at(t), cam.forward_at(t), cam.up_at(t)
    )
    return Pilot(
        flight=flight,
        acceleration=args.acceleration,
        throttle=args.throttle if replay is None else 0,
        time_rate=args.time_rate,
        paused=args.paused,
        replay=replay,
        tessellation=scene.image.tessellation,
        wireframe=scene.image.wireframe,
        exposure=float(exposure) if fixed else 0.0,
        scene_exposure=float(exposure) if fixed else 0.0,
        auto_exposure=can_auto and not fixed,
        can_auto_expose=can_auto,
        scene_auto_exposure=not fixed,
        show_hud=not args.no_hud,
        dynamic_resolution=not args.no_dynamic_resolution,
    )


def _key_map(window) -> dict[int, str]:
    keys = window.keys
    mapping = {getattr(keys, key): action for key, action, _ in BINDINGS}
    for switch in EFFECT_SWITCHES:
        mapping[getattr(keys, switch.key)] = f"effect:{switch.key}"
    return mapping


def _state_record(pilot: Pilot, stats: HudStats, frames: int, hud: list[str], log) -> dict:
    f = pilot.flight
    return {
        "frames": frames,
        "time": f.time,
        "proper_time": f.proper_time,
        "position": f.position.tolist(),
        "velocity": f.velocity.tolist(),
        "forward": f.forward.tolist(),
        "up": f.up.tolist(),
        "rapidity": f.rapidity,
        "beta": f.beta,
        "gamma": f.gamma,
        "throttle": pilot.throttle,
        "thrust": pilot.thrust,
        "time_rate": pilot.time_rate,
        "paused": pilot.paused,
        "tessellation": pilot.tessellation,
        "wireframe": pilot.wireframe,
        "exposure": pilot.exposure,
        "fps": stats.fps,
        "render_size": list(stats.render_size),
        "primitives": stats.primitives,
        "hud": hud,
        # per frame: wall seconds of the loop, of the render (0: not rendered), render size
        "frame_seconds": log["frame"],
        "render_seconds": log["render"],
        "render_sizes": log["size"],
    }


def run_viewer(args) -> int:
    """Run ``terrell view`` with the options of :func:`terrell.viewer.add_view_arguments`."""
    from ..rasterizer import Renderer
    from ..rasterizer.display import Display

    scene, source, replay = _load(args)
    size = args.size or (scene.image.width, scene.image.height)
    window = _open_window(f"terrell view - {source.name}", size)
    renderer = display = None
    try:
        renderer = Renderer(ctx=window.ctx)
        display = Display(window.ctx)
        return _loop(window, renderer, display, scene, source, replay, args)
    finally:
        if display is not None:
            display.release()
        if renderer is not None:
            renderer.release()
        window.destroy()


def _loop(window, renderer, display, scene, source, replay, args) -> int:
    pilot = _pilot(scene, args, replay)
    recorder = Recorder(source, scene.camera.fov_y, scene.camera.near) if args.record else None
    keys = _key_map(window)
    static = _is_static(scene)
    dynres = DynamicResolution(window.buffer_size, args.fps)
    stats = HudStats(full_size=tuple(window.buffer_size))

    def on_key(key, action, modifiers) -> None:
        name = keys.get(key)
        if name is None:
            return
        if name.startswith("hold:"):
            if action == window.keys.ACTION_PRESS:
                pilot.held.add(name[5:])
            elif action == window.keys.ACTION_RELEASE:
                pilot.held.discard(name[5:])
        elif action == window.keys.ACTION_PRESS:
            pilot.act(name, scene, renderer)

    def on_drag(x, y, dx, dy) -> None:
        per_pixel = math.radians(scene.camera.fov_y) / max(window.buffer_size[1], 1)
        pilot.look(yaw=dx * per_pixel, pitch=-dy * per_pixel)

    def on_resize(width, height) -> None:
        dynres.full_size = tuple(window.buffer_size)
        stats.full_size = tuple(window.buffer_size)
        pilot.dirty = True

    window.key_event_func = on_key
    window.mouse_drag_event_func = on_drag
    window.resize_func = on_resize

    fixed_step = 1.0 / args.fps if args.exit_after_frames else None
    frames = 0
    texture = None
    hud_image, hud_drawn = None, -math.inf
    render_times: list[float] = []  # wall clock of the renders in the last second
    last = _time.perf_counter()
    warned_non_finite = False
    hud: list[str] = []
    final = False
    log = {"frame": [], "render": [], "size": []}  # for --state-out (benchmarks)
    rule, exposed = _exposure_rule(), -math.inf  # automatic exposure: the rule, last time
    try:
        while not window.is_closing and not pilot.quit:
            now = _time.perf_counter()
            if frames:
                log["frame"].append(now - last)
            wall = fixed_step if fixed_step is not None else now - last
            last = now
            hud_stale = pilot.dirty  # a key changed something the HUD shows
            pilot.tick(wall)
            if recorder is not None and not pilot.paused:
                recorder.add(pilot.flight, wall)
            final = args.exit_after_frames is not None and frames + 1 >= args.exit_after_frames
            changing = pilot.changing(static)
            full = tuple(window.buffer_size)
            need = changing or pilot.dirty or texture is None or stats.render_size != full or final
            if not need:
                log["render"].append(0.0)
                log["size"].append(list(stats.render_size))
            else:
                if final or not pilot.dynamic_resolution:
                    render_size = full
                else:
                    render_size = dynres.choose(changing)
                frame_scene = scene.replace(camera=_flown_camera(scene, pilot))
                start = _time.perf_counter()
                result = renderer.render(
                    frame_scene,
                    size=render_size,
                    tessellation=pilot.tessellation,
                    wireframe=pilot.wireframe,
                    read=False,
                )
                window.ctx.finish()
                seconds = _time.perf_counter() - start
                dynres.record(render_size, seconds)
                log["render"].append(seconds)
                log["size"].append(list(render_size))
                texture = result.texture
                pilot.dirty = False
                stats.render_size, stats.primitives = render_size, result.primitives
                stats.still = not changing
                render_times = [t for t in render_times if now - t < 1.0] + [now]
                span = now - render_times[0]
                stats.fps = (len(render_times) - 1) / span if span > 0 else 0.0
            due = now - exposed > _AUTO_EXPOSURE_PERIOD or not changing  # or a still frame
            if pilot.auto_exposure and need and due:
                small = display.small_image(texture)
                pilot.exposure = float(rule(small, scene.image.background))
                exposed = now
            display.show(texture, window.fbo, pilot.exposure)
            if pilot.show_hud or pilot.show_help:
                if hud_stale or now - hud_drawn > _HUD_REFRESH or hud_image is None:
                    hud = hud_lines(pilot, stats, scene, renderer)
                    if pilot.show_help:
                        hud_image = draw_table(help_rows(), max_height=window.buffer_size[1] - 8)
                    else:
                        hud_image = draw_text(hud)
                    hud_drawn = now
                    display.overlay("hud", hud_image, window.fbo, (4, 4))
                else:
                    display.overlay("hud", None, window.fbo, (4, 4))
            frames += 1
            if final and args.screenshot:
                _save_screenshot(args.screenshot, display.screenshot(window.fbo))
            if frames % 30 == 0 and not warned_non_finite and display.non_finite_texels():
                warned_non_finite = True
                print(
                    "terrell: warning: the renderer produced NaN or infinite pixels (shown black)",
                    file=sys.stderr,
                )
            window.swap_buffers()
            if frames == 1:
                w, h = window.buffer_size
                print(
                    f"terrell view: {source.name} in a {w}x{h} window; H shows the keys", flush=True
                )
            if final:
                break
            if not need:
                _time.sleep(_IDLE_SLEEP)
    except KeyboardInterrupt:  # Ctrl-C in the terminal: end as with Escape
        pass
    hud = hud_lines(pilot, stats, scene, renderer)
    written = []
    if args.screenshot:
        if not final and texture is not None:  # quit by a key: the last view at full size
            if stats.render_size != tuple(window.buffer_size):
                frame_scene = scene.replace(camera=_flown_camera(scene, pilot))
                texture = renderer.render(
                    frame_scene,
                    size=tuple(window.buffer_size),
                    tessellation=pilot.tessellation,
                    wireframe=pilot.wireframe,
                    read=False,
                ).texture
            display.show(texture, window.fbo, pilot.exposure)
            if pilot.show_hud or pilot.show_help:
                display.overlay("hud", None, window.fbo, (4, 4))
            _save_screenshot(args.screenshot, display.screenshot(window.fbo))
        written.append(str(args.screenshot))
    if recorder is not None:
        recorder.image_size = tuple(window.buffer_size)
        recorder.write(args.record)
        written.append(f"{args.record} ({len(recorder.keyframes)} keyframes)")
    if args.state_out:
        record = _state_record(pilot, stats, frames, hud, log)
        try:
            args.state_out.write_text(json.dumps(record, indent=1), encoding="utf-8")
        except OSError as exc:
            raise TerrellError(f"{args.state_out}: cannot write: {exc.strerror}") from None
        written.append(str(args.state_out))
    f = pilot.flight
    print(
        f"terrell view: {frames} frames, world time {f.time:.6g}, proper time "
        f"{f.proper_time:.6g}, beta {f.beta:.9g}"
        + (f"; wrote {', '.join(written)}" if written else "")
    )
    return 0


def _save_screenshot(path: Path | None, pixels: np.ndarray) -> None:
    if path is None:
        return
    from PIL import Image

    try:
        Image.fromarray(pixels).save(path)
    except (OSError, ValueError) as exc:
        raise TerrellError(f"{path}: cannot write the screenshot: {exc}") from None
