"""The measured image error of every rasterization mode: the table of docs/accuracy.md.

Scenes (small images, one sample per pixel, rasterizer against the ray tracer
:func:`terrell.reference.trace`, :func:`terrell.compare.compare`):

* ``cube`` — the paper's huge cube (examples/fig07_huge_cube.toml);
* ``sphere`` — the sphere of examples/fig09_sphere_grid.toml, alone;
* ``grid`` — the grid of the same file, alone (40,000 thin triangles);
* ``triangle`` — the paper's fig. 3 triangle (examples/fig03_*.toml): a camera passing a
  nearby triangle sideways, looking perpendicular to its motion (the moving-camera scene
  with the strongest curvature per triangle);
* ``moving cube`` — a cube (edge 2) passing a camera at rest at 5 units (uniform motion),
  when the scene model and the renderer have moving objects.

For every scene and β ∈ {0, 0.5, 0.9, 0.99, 0.999} (the camera's speed along the scene's
direction of motion, or the cube's speed) the frame is taken when the scene's target (the
object's centre) appears in the camera's view direction (in azimuth about the up axis), as
the example files do at their own β; then off / outline / adaptive are rendered and compared.

    .venv/bin/python benchmarks/accuracy_table.py [--size 320x240] [--json out.json]
        [--scenes cube,sphere] [--betas 0,0.9] [--precision single|double] [--solver newton]

prints a Markdown table. ``--stress`` adds the cases of docs/accuracy.md that probe where
eq 10 stops working (a tessellation cap, a triangle passing very close, the camera inside a
box). ``--chunked`` adds, for each scene, the adaptive mode drawn in
draws of at most 500 mesh triangles (a diagnostic: see docs/accuracy.md). On Mesa's
llvmpipe run it with ``LP_NUM_THREADS=1``: with several threads the rasterizer's adaptive
output of the grid scenes changes from run to run (docs/accuracy.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).absolute().parent.parent
sys.path.insert(0, str(ROOT))

from terrell.compare import RECORD_KEYS, compare, compare_images, metric_exposure  # noqa: E402
from terrell.physics.light import camera_frame_directions  # noqa: E402
from terrell.reference import trace  # noqa: E402
from terrell.scene import load_scene  # noqa: E402
from terrell.scene.model import Camera, Scene, SceneObject  # noqa: E402

BETAS = (0.0, 0.5, 0.9, 0.99, 0.999)
MODES = ("off", "outline", "adaptive")
SCENES = ("cube", "sphere", "grid", "triangle", "moving cube")
EXAMPLES = ROOT / "examples"


def _azimuth_error(q: np.ndarray, velocity: np.ndarray, forward: np.ndarray, up: np.ndarray):
    """Signed angle about ``up`` from ``forward`` to the camera-frame direction of ``q``."""
    Q, _ = camera_frame_directions(q[None, :], velocity)
    Q = Q[0] - (Q[0] @ up) * up
    f = forward - (forward @ up) * up
    return math.atan2(np.cross(f, Q) @ up, f @ Q)


def aimed_camera(example: Camera, beta: float, target: np.ndarray) -> Camera:
    """The example's camera at speed ``beta`` (same direction), placed to see ``target`` ahead.

    The camera moves on the example's line of motion; its position at t = 0 (the frame's
    time) is found by bisection so that the target appears in the view direction, in
    azimuth about the up axis. At β = 0 the line is the one the example camera moves on.
    """
    v0 = example.velocity_at()
    direction = v0 / np.linalg.norm(v0)
    base = example.position_at()
    base = base - (base @ direction) * direction  # the point of the line nearest the origin
    velocity = beta * direction
    forward, up = example.forward_at(), example.up_at()

    def err(s: float) -> float:
        return _azimuth_error(target - (base + s * direction), velocity, forward, up)

    lo, hi = -1e5, 1e5
    f_lo = err(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        f_mid = err(mid)
        if np.sign(f_mid) == np.sign(f_lo):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    position = base + 0.5 * (lo + hi) * direction
    return Camera.uniform(
        position=tuple(position),
        velocity=tuple(velocity),
        forward=tuple(forward),
        up=tuple(up),
        time=0.0,
        fov_y=example.fov_y,
        near=example.near,
    )


def static_scene(name: str, beta: float) -> Scene:
    """One of the static scenes at camera speed ``beta``."""
    if name == "cube":
        scene = load_scene(EXAMPLES / "fig07_huge_cube.toml")
    elif name in ("sphere", "grid"):
        scene = load_scene(EXAMPLES / "fig09_sphere_grid.toml")
        keep = 0 if name == "sphere" else 1
        target = scene.objects[0].position  # the sphere: the example's frame condition
        scene = scene.replace(objects=[scene.objects[keep]])
        return scene.replace(camera=aimed_camera(scene.camera, beta, target))
    elif name == "triangle":
        scene = load_scene(EXAMPLES / "fig03_triangle_beta099.toml")
        scene = scene.replace(image=dataclasses.replace(scene.image, wireframe=False))
    else:
        raise ValueError(name)
    target = scene.objects[0].position
    return scene.replace(camera=aimed_camera(scene.camera, beta, target))


def moving_object_scene(beta: float) -> Scene | None:
    """A cube passing a camera at rest, or None when objects cannot move yet."""
    if not hasattr(SceneObject, "motion") and "motion" not in getattr(
        SceneObject, "__dataclass_fields__", {}
    ):
        return None
    from terrell.physics.motion import UniformVelocity

    scene = load_scene(EXAMPLES / "fig07_huge_cube.toml")
    d = 5.0
    obj = scene.objects[0]
    # The centre passes x = 0 at t = 0 at distance d; the frame is taken when light from the
    # centre arrives along -z: emitted at t_e = 0 from (0, 0, -d), received at t̂ = d.
    cube = SceneObject.builtin(
        "cube",
        size=2.0,
        euler_deg=(0.0, 20.0, 0.0),
        material=obj.material,
        name="moving cube",
        motion=UniformVelocity((0.0, 0.0, -d), (beta, 0.0, 0.0)),
    )
    camera = Camera.uniform(time=d, fov_y=75.0)
    return scene.replace(objects=[cube], camera=camera)


def _subdivided(obj: SceneObject, levels: int) -> SceneObject:
    """The object with every mesh triangle split into 4**levels (midpoints, object frame)."""
    from terrell.scene.meshes import Mesh

    pos = [tuple(p) for p in obj.mesh.positions]
    nrm = list(obj.mesh.normals)
    tris = [tuple(t) for t in obj.mesh.triangles]
    index = {p: i for i, p in enumerate(pos)}

    def mid(a: int, b: int) -> int:
        m = tuple((np.asarray(pos[a]) + np.asarray(pos[b])) / 2.0)
        if m not in index:
            index[m] = len(pos)
            pos.append(m)
            nrm.append(nrm[a])
        return index[m]

    for _ in range(levels):
        out = []
        for a, b, c in tris:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        tris = out
    mesh = Mesh(
        positions=np.asarray(pos, dtype=np.float64),
        normals=np.asarray(nrm, dtype=np.float64),
        triangles=np.asarray(tris, dtype=np.int64),
        name=f"{obj.mesh.name}/{4**levels}",
    )
    return dataclasses.replace(obj, mesh=mesh)


def stress_scenes():
    """(label, scene, modes) of the cases that probe where eq 10 stops working."""
    for cap in (4, 8, 16):
        scene = static_scene("cube", 0.99)
        scene = scene.replace(image=dataclasses.replace(scene.image, max_tessellation=cap))
        yield f"cube, β = 0.99, max_tessellation = {cap}", scene, ("adaptive",)
    for d, levels in ((1.0, 0), (0.3, 0), (0.3, 1), (0.3, 2)):
        scene = static_scene("triangle", 0.99)
        obj = dataclasses.replace(scene.objects[0], position=np.array([0.0, 0.0, -d]))
        obj = _subdivided(obj, levels)
        scene = scene.replace(objects=[obj])
        scene = scene.replace(camera=aimed_camera(scene.camera, 0.99, obj.position))
        label = f"triangle at {d} units, β = 0.99, mesh split in {4**levels}"
        yield label, scene, MODES
    cube = static_scene("cube", 0.99)
    for beta, fov in ((0.99, 75.0), (0.999, 100.0)):
        camera = Camera.uniform(
            position=tuple(cube.objects[0].position),
            velocity=(beta, 0.0, 0.0),
            forward=(0.0, 0.0, -1.0),
            fov_y=fov,
        )
        yield (
            f"camera inside the cube, β = {beta}, fov {fov:g}°",
            cube.replace(camera=camera),
            MODES,
        )


def chunked_ids(renderer, scene: Scene, size, mode: str, chunk: int = 500):
    """Object IDs of a single-object scene drawn in draws of ``chunk`` triangles (diagnostic)."""
    from terrell.scene.meshes import Mesh

    obj = scene.objects[0]
    mesh = obj.mesh
    covered = np.zeros((size[1], size[0]), dtype=bool)
    for a in range(0, mesh.n_triangles, chunk):
        part = Mesh(
            positions=mesh.positions,
            normals=mesh.normals,
            triangles=mesh.triangles[a : a + chunk],
            name=f"{mesh.name}[{a}:]",
        )
        sub = scene.replace(objects=[dataclasses.replace(obj, mesh=part)])
        res = renderer.render(
            sub, size=size, tessellation=mode, wireframe=False, samples=1, ids=True
        )
        covered |= res.object_ids >= 0
    return np.where(covered, 0, -1).astype(np.int32)


def _row(scene_name: str, beta: float, rec: dict) -> str:
    def f(x, fmt):
        return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)

    return (
        f"| {scene_name} | {beta:g} | {rec['mode']} | {rec['primitives']:,} "
        f"| {f(rec['max_edge_error_px'], '.2f')} | {f(rec['mean_edge_error_px'], '.2f')} "
        f"| {f(rec['mismatched_pixels_pct'], '.3f')} | {f(rec['colour_error_rel'], '.2g')} "
        f"| {f(rec['delta_e'], '.2f')} | {f(rec['edgel_max_px'], '.2f')} |"
    )


def _retarded_settings(scene: Scene, precision: str | None, solver: str | None) -> Scene:
    """``scene`` with ``retarded_time.precision`` and ``solver`` replaced where given."""
    changes = {k: v for k, v in (("precision", precision), ("solver", solver)) if v}
    if not changes:
        return scene
    return scene.replace(retarded_time=dataclasses.replace(scene.retarded_time, **changes))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--betas", default=",".join(f"{b:g}" for b in BETAS))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--chunked", action="store_true")
    ap.add_argument("--stress", action="store_true", help="also run the stress cases")
    ap.add_argument(
        "--precision", choices=("single", "double"), help="retarded_time.precision of the scenes"
    )
    ap.add_argument(
        "--solver",
        choices=("auto", "closed-form", "newton", "fixed-point"),
        help="retarded_time.solver of the scenes (default: each scene's own)",
    )
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    size = (w, h)
    betas = [float(b) for b in args.betas.split(",")]
    scenes = [s.strip() for s in args.scenes.split(",")]

    from terrell.rasterizer import Renderer

    renderer = Renderer()
    info = renderer.info()
    gl_name = info.get("GL_RENDERER", "?")
    max_level = info.get("GL_MAX_TESS_GEN_LEVEL", "?")
    threads = os.environ.get("LP_NUM_THREADS", "default")
    print(
        f"Renderer: {gl_name} (max tessellation level {max_level}, LP_NUM_THREADS={threads}); "
        f"{w}×{h}, 1 sample/pixel\n"
    )
    print(
        "| scene | β | mode | triangles drawn | max edge px | mean edge px | mismatched % "
        "| colour rel | ΔE | edgel max px |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    records = []
    t_start = time.time()
    for name in scenes:
        for beta in betas:
            if name == "moving cube":
                scene = moving_object_scene(beta)
                if scene is None:
                    print(f"| {name} | {beta:g} | (objects cannot move in this version) |")
                    break
            else:
                scene = static_scene(name, beta)
            scene = _retarded_settings(scene, args.precision, args.solver)
            t0 = time.time()
            ref = trace(scene, size=size)
            recs = compare(scene, modes=MODES, size=size, renderer=renderer, reference=ref)
            if args.chunked and len(scene.objects) == 1:
                fine = trace(scene, size=(5 * w, 5 * h), shade=False).object_ids
                ids = chunked_ids(renderer, scene, size, "adaptive")
                res = renderer.render(
                    scene, size=size, tessellation="adaptive", wireframe=False, samples=1
                )
                res.object_ids = ids
                extra = {"mode": "adaptive (chunked)", "triangles": recs[-1]["triangles"]}
                extra["primitives"] = recs[-1]["primitives"]
                exposure = metric_exposure(scene)
                extra.update(compare_images(res, ref, fine, 5, exposure, scene))
                extra["colour_error_rel"] = extra["delta_e"] = float("nan")
                recs.append(extra)
            for rec in recs:
                rec.update(scene=name, beta=beta, seconds=round(time.time() - t0, 2))
                print(_row(name, beta, rec), flush=True)
                keys = ("scene", "beta", *RECORD_KEYS, "edgel_max_px", "edgel_mean_px")
                records.append({k: rec[k] for k in keys})
    if args.stress:
        print("\nStress cases:\n")
        print("| case | mode | triangles drawn | max edge px | mean edge px | mismatched % |")
        print("|---|---|---|---|---|---|")
        for label, scene, modes in stress_scenes():
            for rec in compare(scene, modes=modes, size=size, renderer=renderer):
                print(
                    f"| {label} | {rec['mode']} | {rec['primitives']:,} "
                    f"| {rec['max_edge_error_px']:.2f} | {rec['mean_edge_error_px']:.2f} "
                    f"| {rec['mismatched_pixels_pct']:.3f} |",
                    flush=True,
                )
    print(f"\n{len(records)} comparisons in {time.time() - t_start:.0f} s")
    if args.json is not None:
        clean = [
            {
                k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in r.items()
            }
            for r in records
        ]
        args.json.write_text(json.dumps(clean, indent=1) + "\n")
    renderer.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
