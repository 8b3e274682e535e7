"""Where a frame's time goes: the same table-1 row with parts of the renderer switched off.

    .venv/bin/python benchmarks/stage_costs.py [--rows cube:0.99:adaptive,train:0:off]
        [--frames 5] [--size 1280x720]

For each row (a :func:`terrell.bench.table1_scene`) it times, interleaved frame by frame in
one process (least of ``--frames`` frames each, after one warm-up), the relativistic frame
as shipped and these variants:

- ``1 sample``: no MSAA (the benchmark's default is 4 samples);
- ``no corner shading``: ``Renderer.vertex_shading_below_px = 0``;
- ``compute path at rest``: ``Renderer.direct_at_rest = False``;
- ``no view culling``: ``Renderer.view_culling = False`` (triangles of objects at rest that
  show nothing in the view are drawn too);
- ``deferred shading always`` / ``never``: ``Renderer.deferred_shading`` True / False
  instead of ``"auto"`` (objects at rest shaded in a full-screen pass after the draws, or in
  the draws);
- ``deferred pass alone``: the full-screen pass of the ``always`` frames by itself, bracketed
  by ``ctx.finish()`` (not a variant: a part of the one above; "–" where nothing can be
  deferred: camera and object at rest);
- ``subdivided, untessellated``: the tessellator's own share. The object's mesh split
  uniformly, each triangle into n² (n = round(√(primitives / triangles)) of the frame as
  shipped, so about as many triangles as the tessellator makes; n = 1 leaves the mesh
  as it is), drawn with ``tessellation = "off"``: about as many triangles of about the same
  size, without the tessellation stages (meaningful where the tessellation is fairly
  uniform: the cube, the sphere);
- ``constant colour`` and ``no light loop``: ablations — the fragment stage's shading replaced
  by a constant, or objects at rest shaded without their lights (shader text patched for a
  renderer of their own; the script stops if the text it patches has changed);
- ``plain`` and ``plain, apparent``: the two baselines of ``terrell bench`` (the latter also
  with 1 sample).

The numbers quoted in docs/benchmarks.md ("benchmarks/stage_costs.py: where a frame's time
goes") come from this script.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import terrell.rasterizer.context as context  # noqa: E402
import terrell.rasterizer.programs as programs  # noqa: E402
from terrell import bench  # noqa: E402
from terrell.rasterizer import Renderer  # noqa: E402
from terrell.scene.meshes import Mesh  # noqa: E402

#: (file, text, replacement) of each shader ablation.
ABLATIONS = {
    "constant colour": (
        "surface.frag.glsl",
        "vec3 xyz = u_gouraud != 0 ? v_xyz : surface_xyz_seen(v_q, v_normal, v_delay, eta_camera);",
        "vec3 xyz = vec3(0.5);",
    ),
    "no light loop": (
        "shading.glsl",
        "for (int l = 0; l < u_n_lights; ++l) {\n        vec3 L = u_light_to[l];",
        "for (int l = 0; l < 0; ++l) {\n        vec3 L = u_light_to[l];",
    ),
}


def _ablated_renderer(name: str, scene, t: float) -> Renderer:
    """A renderer whose shaders carry one ablation: created and given its first frame of
    ``scene`` (which compiles the programs the row needs) while the patch is active."""
    fname, old, new = ABLATIONS[name]
    original = context.load_shader

    def patched(shader: str) -> str:
        text = original(shader)
        if shader == fname:
            if old not in text:
                raise SystemExit(f"stage_costs.py: {fname} changed; update ABLATIONS[{name!r}]")
            text = text.replace(old, new)
        return text

    context.load_shader, programs.load_shader = patched, patched
    try:
        renderer = Renderer()
        renderer.render(scene, time=t)
        return renderer
    finally:
        context.load_shader, programs.load_shader = original, original


def subdivided(mesh: Mesh, n: int) -> Mesh:
    """``mesh`` with each triangle split uniformly into n² (barycentric lattice of step 1/n;
    the lattice points along shared edges coincide, so the surface stays closed)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    i, j = i[keep], j[keep]
    bary = np.stack([i, j, n - i - j], axis=1) / n  # (p, 3), p = (n + 1)(n + 2) / 2
    index = {(a, b): k for k, (a, b) in enumerate(zip(i.tolist(), j.tolist(), strict=True))}
    local = [
        (index[a, b], index[a + 1, b], index[a, b + 1]) for a in range(n) for b in range(n - a)
    ]
    local += [
        (index[a + 1, b], index[a + 1, b + 1], index[a, b + 1])
        for a in range(n)
        for b in range(n - a - 1)
    ]
    corners = np.asarray(mesh.triangles)
    positions = np.einsum("pk,tkc->tpc", bary, np.asarray(mesh.positions, float)[corners])
    normals = np.einsum("pk,tkc->tpc", bary, np.asarray(mesh.normals, float)[corners])
    triangles = np.asarray(local)[None] + bary.shape[0] * np.arange(len(corners))[:, None, None]
    return Mesh(
        positions.reshape(-1, 3).astype("f4"),
        normals.reshape(-1, 3).astype("f4"),
        triangles.reshape(-1, 3).astype("u4"),
        name=f"{mesh.name}, each triangle in {n * n}",
    )


def subdivided_scene(scene, primitives: int):
    """``scene`` untessellated, its object's mesh :func:`subdivided` into about ``primitives``
    triangles."""
    (obj,) = scene.objects
    n = max(1, round(np.sqrt(primitives / len(obj.mesh.triangles))))
    image = dataclasses.replace(scene.image, tessellation="off")
    obj = dataclasses.replace(obj, mesh=subdivided(obj.mesh, n))
    return dataclasses.replace(scene, image=image, objects=[obj])


def measure_row(spec: str, settings: bench.BenchSettings, frames: int) -> dict[str, float]:
    name, beta, mode = spec.split(":")
    scene, t = bench.table1_scene(name, float(beta), settings, mode)
    main = Renderer()
    single = Renderer()  # the 1-sample frames: a render target of their own (no reallocation)
    ablated = {k: _ablated_renderer(k, scene, t) for k in ABLATIONS}
    apparent = bench.apparent_scene(main, scene, t)
    split = subdivided_scene(scene, main.render(scene, time=t).primitives)

    def with_attr(attr, value):
        def run():
            old = getattr(main, attr)
            setattr(main, attr, value)
            try:
                main.render(scene, time=t)
            finally:
                setattr(main, attr, old)

        return run

    pass_times: list[float] = []

    def deferred_always():
        original = main.deferred.run

        def timed(*args, **kwargs):
            main.ctx.finish()
            start = time.perf_counter()
            original(*args, **kwargs)
            main.ctx.finish()
            pass_times.append(1e3 * (time.perf_counter() - start))

        main.deferred.run = timed
        try:
            with_attr("deferred_shading", True)()
        finally:
            del main.deferred.run  # the instance attribute; the method again

    variants = {
        "as shipped": lambda: main.render(scene, time=t),
        "1 sample": lambda: single.render(scene, time=t, samples=1),
        "no corner shading": with_attr("vertex_shading_below_px", 0.0),
        "compute path at rest": with_attr("direct_at_rest", False),
        "deferred shading always": deferred_always,
        "deferred shading never": with_attr("deferred_shading", False),
        "no view culling": with_attr("view_culling", False),
        "subdivided, untessellated": lambda: main.render(split, time=t),
        **{k: (lambda r=r: r.render(scene, time=t)) for k, r in ablated.items()},
        "plain": lambda: main.render_plain(scene, time=t),
        "plain, 1 sample": lambda: single.render_plain(scene, time=t, samples=1),
        "plain, apparent": lambda: main.render_plain(apparent, time=0.0),
        "plain, apparent, 1 sample": lambda: single.render_plain(apparent, time=0.0, samples=1),
    }
    times: dict[str, list[float]] = {k: [] for k in variants}
    for run in variants.values():
        run()  # compile, upload
    for _ in range(frames):
        for key, run in variants.items():
            start = time.perf_counter()
            run()  # every call ends with the synchronous read-back of its image
            times[key].append(1e3 * (time.perf_counter() - start))
    for r in (main, single, *ablated.values()):
        r.release()
    least = {k: min(v) for k, v in times.items()}
    keys = list(least)
    at = keys.index("deferred shading always") + 1
    parts = [*least.items()]
    # no pass where nothing can be deferred (camera and object at rest)
    parts.insert(at, ("deferred pass alone", min(pass_times, default=float("nan"))))
    return dict(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", default="cube:0.99:adaptive,sphere:0.99:adaptive,train:0.99:off")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--size", default="1280x720")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    settings = bench.BenchSettings(size=(w, h))
    rows = args.rows.split(",")
    results = {spec: measure_row(spec, settings, args.frames) for spec in rows}
    keys = list(next(iter(results.values())))
    print(
        f"{w}x{h}, {settings.samples} MSAA samples unless stated; least of {args.frames} frames, ms"
    )
    print()
    print("| variant | " + " | ".join(rows) + " |")
    print("|---|" + "---:|" * len(rows))
    for key in keys:
        cells = (
            "–" if results[r][key] != results[r][key] else f"{results[r][key]:.1f}" for r in rows
        )
        print(f"| {key} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
