"""How far today's renders sit inside the reference tolerance, and how far planted changes
fall outside it (tests/test_examples.py).

For every example scene: render it as the test does, compare with its stored reference
(tests/references/*.npz) by the test's rule (conftest.radiance_difference with the test's
RTOL, FLOOR and MAX_BAD), and do the same for perturbed copies of the reference standing in
for a regression: the whole picture 5 % brighter or darker, 2× or 0.5×, red and blue
swapped, a region gone black (the block of 8 × 8 pixels holding the most pixels above the
floor), and every pixel dimmer than 0.03 on the display gone black (the old display-space
test's blind spot, with its Reinhard curve). A perturbation is "caught" when the test would
fail on it; "n/a" where it changes fewer than 2 MAX_BAD of the pixels by more than the floor
(no region to lose: "dim black" in a picture whose dim pixels are black already).

    .venv/bin/python tests/reference_margins.py            # every example
    .venv/bin/python tests/reference_margins.py fig13_sphere_passing

Columns: ``bad`` is the share of pixels beyond the tolerance (the test allows MAX_BAD),
``p99``/``max`` the 99th percentile and maximum of the per-pixel error in units of the
tolerance (1 = at the tolerance). For each perturbation the bad share is printed; it must
be above MAX_BAD in every row.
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
    RTOL,
    example_scenes,
    load_reference,
    perturbations,
    render_example,
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenes", nargs="*", help="example names (default: all)")
    args = parser.parse_args(argv)
    from terrell.rasterizer import Renderer

    paths = [p for p in example_scenes() if not args.scenes or p.stem in args.scenes]
    renderer = Renderer()
    print(f"RTOL = {RTOL}, FLOOR = {FLOOR} (exposed units), MAX_BAD = {MAX_BAD:.2%}")
    missed = 0
    names = None
    for path in paths:
        image, exposure = render_example(renderer, path)
        ref = load_reference(path)
        floor = FLOOR * 2.0**-exposure
        today = radiance_difference(image, ref, RTOL, floor)
        row = {}
        for name, p in perturbations(ref, exposure).items():
            if np.mean(np.abs(p - ref).max(axis=-1) > floor) <= 2 * MAX_BAD:
                row[name] = None  # it changes fewer pixels than 2 MAX_BAD: not a region
            else:
                row[name] = radiance_difference(p, ref, RTOL, floor)["bad_fraction"]
        if names is None:
            names = list(row)
            print(f"{'scene':26s} {'bad':>6s} {'p99':>6s} {'max':>6s}  " + "  ".join(names))
        caught = all(v is None or v > MAX_BAD for v in row.values())
        missed += not caught
        cells = [
            f"{'n/a':>{len(n)}s}" if row[n] is None else f"{row[n]:{len(n)}.1%}" for n in names
        ]
        print(
            f"{path.stem:26s} {today['bad_fraction']:6.2%} {today['p99_score']:6.3f} "
            f"{today['max_score']:6.2f}  " + "  ".join(cells) + ("" if caught else "  MISSED")
        )
    renderer.release()
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
