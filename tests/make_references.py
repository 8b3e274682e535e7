"""Regenerate the stored reference images of the example scenes (tests/references/*.npz).

Dry run by default: each named scene (default: all) is rendered as tests/test_examples.py
renders it, compared with its old reference (the test's tolerance; statistics printed), and
checked against its ray-traced reference (:func:`terrell.compare.compare`: the rasterizer
without the wireframe overlay against :func:`terrell.reference.trace` at the same size).
Only with ``--write`` are the pictures that pass that check written, as float16 linear RGB;
a picture that fails it is never written. PNG previews go to test-output/references/:
look at them before committing the .npz files.

    .venv/bin/python tests/make_references.py                      # dry run, every scene
    .venv/bin/python tests/make_references.py fig13_sphere_passing --write

The independent check (``check``) asks, at the tests' 80 × 60:

* every edge within ``MAX_EDGE_PX`` of the traced one (``max_edge_error_px``), and at most
  ``MAX_MISMATCHED_PCT`` of the pixels showing another object than the trace (fig. 9's grid
  lines, thinner than a pixel at 80 × 60, flip on 2.8 % of the pixels with every edge within
  0.2 px);
* the mean relative colour error over the pixels both show the same object below
  ``MAX_COLOUR_REL`` (``colour_error_rel``, linear sRGB);
* the checked render is the picture written, pixel for pixel, except where the scene draws
  its wireframe overlay (the trace has none).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import radiance_difference  # noqa: E402
from test_examples import (  # noqa: E402
    FLOOR,
    MAX_BAD,
    REFERENCE_DIR,
    RTOL,
    SIZE,
    example_scenes,
    load_reference,
    reference_file,
    render_example,
)

from terrell.compare import compare  # noqa: E402
from terrell.image import write_image  # noqa: E402
from terrell.scene import load_scene  # noqa: E402

#: Bounds of the independent check, at the tests' size (measured values in tests/README.md).
MAX_EDGE_PX = 1.5
MAX_MISMATCHED_PCT = 5.0
MAX_COLOUR_REL = 0.02


def check(renderer, path: Path, image: np.ndarray) -> tuple[bool, str]:
    """The ray-traced check of one example's new picture: (passed, one-line summary)."""
    scene = load_scene(path)
    mode = scene.image.tessellation
    rec = compare(scene, modes=(mode,), size=SIZE, renderer=renderer, keep=True)[0]
    checked = np.asarray(rec["raster"].image, dtype=np.float64)
    same = np.all(checked == image, axis=-1)
    overlay = bool(scene.image.wireframe)
    problems = []
    if rec["max_edge_error_px"] > MAX_EDGE_PX:
        problems.append(f"edge error {rec['max_edge_error_px']:.2f} px > {MAX_EDGE_PX}")
    if rec["mismatched_pixels_pct"] > MAX_MISMATCHED_PCT:
        problems.append(f"{rec['mismatched_pixels_pct']:.2f} % other objects")
    if not rec["colour_error_rel"] <= MAX_COLOUR_REL:
        problems.append(f"colour error {rec['colour_error_rel']:.4f} > {MAX_COLOUR_REL}")
    if not overlay and not same.all():
        problems.append(f"the checked render differs from the picture in {np.sum(~same)} px")
    summary = (
        f"trace ({mode}): edge {rec['max_edge_error_px']:.2f} px, "
        f"{rec['mismatched_pixels_pct']:.2f} % other objects, colour "
        f"{rec['colour_error_rel']:.4f} rel"
        + (f", wireframe overlay on {np.mean(~same):.1%} of pixels" if overlay else "")
    )
    return not problems, summary + ("" if not problems else " -- FAILS: " + "; ".join(problems))


def diff_summary(image: np.ndarray, path: Path, exposure: float) -> tuple[bool, str]:
    """The new picture against the old reference: (within the test's tolerance, statistics)."""
    if not reference_file(path).exists():
        return False, "no old reference"
    old = load_reference(path)
    if old.shape != image.shape:
        return False, f"old reference has shape {old.shape}, the new picture {image.shape}"
    d = radiance_difference(image, old, RTOL, FLOOR * 2.0**-exposure)
    ok = d["bad_fraction"] <= MAX_BAD
    stored = image.astype(np.float16).astype(np.float64)
    changed = float(np.mean(np.any(stored != old, axis=-1)))
    return ok, (
        f"old reference: {changed:.1%} px changed, max rel {d['max_rel']:.3g}, "
        f"p99 rel {d['p99_rel']:.3g}, "
        f"{d['bad_fraction']:.2%} px beyond the test's tolerance "
        + ("(passes)" if ok else f"(allowed {MAX_BAD:.2%}: the test would fail)")
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="*", help="example names, e.g. fig13_sphere_passing")
    parser.add_argument("--write", action="store_true", help="write the checked references")
    args = parser.parse_args(argv)
    known = {p.stem: p for p in example_scenes()}
    unknown = [s for s in args.scenes if s not in known]
    if unknown:
        parser.error(f"no example named {', '.join(unknown)} (known: {', '.join(known)})")
    paths = [known[s] for s in args.scenes] if args.scenes else list(known.values())

    from terrell.rasterizer import Renderer

    renderer = Renderer()
    preview = Path(__file__).resolve().parent.parent / "test-output" / "references"
    preview.mkdir(parents=True, exist_ok=True)
    failed = 0
    try:
        for path in paths:
            image, exposure = render_example(renderer, path)
            unchanged, diff = diff_summary(image, path, exposure)
            passed, traced = check(renderer, path, image)
            write_image(preview / f"{path.stem}.png", image, exposure_ev=exposure)
            if not passed:
                action = "NOT written (fails its ray-traced check)"
                failed += 1
            elif args.write:
                REFERENCE_DIR.mkdir(exist_ok=True)
                np.savez_compressed(reference_file(path), image=image.astype(np.float16))
                action = "written"
            else:
                action = "dry run (--write to store)"
            print(f"{path.stem}: {diff}\n    {traced}\n    -> {action}")
    finally:
        renderer.release()
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
