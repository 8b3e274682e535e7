"""Plant known bugs one at a time and see which tests catch them (run on demand only).

Each mutation is a one-line change to the library (a shader, the physics, the loader, the
tone map), a bug that a refactor could plausibly introduce. For each, this script copies the
working tree (tracked and untracked, not ignored files) to a scratch directory, applies the
change there (never in the working tree), runs pytest on the chosen tests in that copy with
this checkout's interpreter, and reports the tests that fail (a first run without a
mutation gives the baseline, whose failures are not counted). A mutation must fail at least
two tests (``MIN_CATCHES``); the script exits with 1 if one does not, or if a mutation no
longer applies (the code it changes moved: update its text here).

    .venv/bin/python tests/mutations.py                       # every mutation, default tests
    .venv/bin/python tests/mutations.py --list
    .venv/bin/python tests/mutations.py eta5 tone-map-swap -- tests/test_spectra.py

It is not part of the normal suite (its name does not start with ``test_``). The results
are in tests/README.md.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MIN_CATCHES = 2

#: The tests run for each mutation unless others are given after ``--``.
DEFAULT_TESTS = (
    "tests/test_examples.py",
    "tests/test_moving_lit.py",
    "tests/test_moving.py",
    "tests/test_image.py",
    "tests/test_spectra.py",
    "tests/test_physics.py",
    "tests/test_scene_loader.py",
    "tests/test_scene_motion.py",
    "tests/test_render.py",
    "tests/test_deferred_moving.py",
    "tests/test_shading.py",
)


@dataclass(frozen=True)
class Mutation:
    name: str
    description: str
    path: str
    old: str
    new: str


MUTATIONS = (
    Mutation(
        "camera-boost-sign",
        "the camera's boost (eq 5) with the opposite velocity, on the GPU",
        "terrell/rasterizer/shaders/relativity.glsl",
        "return boost_null(q, u_beta_dir, u_beta);",
        "return boost_null(q, -u_beta_dir, u_beta);",
    ),
    Mutation(
        "lorentz-boost-sign",
        "the CPU boost L(beta) with the paper's printed sign (+beta gamma)",
        "terrell/physics/lorentz.py",
        "out[..., 0] = g * (t - b * nx)\n    out[..., 1:] = x + ((g - 1.0) * nx - g * b * t)",
        "out[..., 0] = g * (t + b * nx)\n    out[..., 1:] = x + ((g - 1.0) * nx + g * b * t)",
    ),
    Mutation(
        "eq10-factor",
        "eq 10's T = ceil(2 sqrt(E)) without its factor 2",
        "terrell/rasterizer/shaders/tessellation_factors.comp.glsl",
        "return clamp(ceil(2.0 * sqrt(err)), 1.0, u_max_factor);",
        "return clamp(ceil(sqrt(err)), 1.0, u_max_factor);",
    ),
    Mutation(
        "eta5",
        "the Doppler radiance law eta^5 L(lambda eta) with eta^4 (spectra.doppler_shifted_xyz)",
        "terrell/physics/spectra.py",
        "received = eta_1d[:, None] ** 5 * radiance",
        "received = eta_1d[:, None] ** 4 * radiance",
    ),
    Mutation(
        "eq12-contraction",
        "eq 12/13 on the GPU stretching instead of contracting along the motion",
        "terrell/rasterizer/shaders/motion.glsl",
        "dvec3(RP - dot(m.beta, RP) / (1.0 + m.inv_gamma) * m.beta)",
        "dvec3(RP + dot(m.beta, RP) / (1.0 + m.inv_gamma) * m.beta)",
    ),
    Mutation(
        "guess3",
        "the extrapolated initial guess (guess 3) extrapolating backwards",
        "terrell/rasterizer/shaders/project_vertices.comp.glsl",
        "d0 = h.x + (h.x - h.y) * u_extrapolation;",
        "d0 = h.x + (h.y - h.x) * u_extrapolation;",
    ),
    Mutation(
        "speed-check-off",
        "the loader's speed check (scene.model.check_speed) does nothing",
        "terrell/scene/model.py",
        "    if not speed < MAX_SPEED_EXCLUSIVE:\n        raise SceneError(",
        "    if False:\n        raise SceneError(",
    ),
    Mutation(
        "speed-check-1",
        "the loader's speed check accepts a speed of exactly 1",
        "terrell/scene/model.py",
        "    if not speed < MAX_SPEED_EXCLUSIVE:\n        raise SceneError(",
        "    if speed > MAX_SPEED_EXCLUSIVE:\n        raise SceneError(",
    ),
    Mutation(
        "tone-map-curve",
        "the tone map's curve evaluated at half the luminance",
        "terrell/image.py",
        "scale = tone_curve(y_safe, curve) / y_safe",
        "scale = tone_curve(0.5 * y_safe, curve) / y_safe",
    ),
    Mutation(
        "tone-map-swap",
        "the tone map returning blue and red swapped",
        "terrell/image.py",
        "    return np.clip(c, 0.0, 1.0)",
        "    return np.clip(c[..., ::-1], 0.0, 1.0)",
    ),
    Mutation(
        "lut-index",
        "the 1-D Doppler table read with the wrong step (n instead of n - 1 intervals)",
        "terrell/rasterizer/shaders/spectral.glsl",
        "* float(u_lut_samples - 1);",
        "* float(u_lut_samples);",
    ),
    Mutation(
        "brightness-x2",
        "every pixel twice as bright (the XYZ -> linear sRGB matrix the shaders get)",
        "terrell/rasterizer/renderer.py",
        '"u_xyz_to_rgb": _mat3(spectra.XYZ_TO_LINEAR_SRGB)',
        '"u_xyz_to_rgb": _mat3(2.0 * spectra.XYZ_TO_LINEAR_SRGB)',
    ),
    Mutation(
        "forward-brightness-x2",
        "every pixel shaded in the draws (not the deferred pass) twice as bright",
        "terrell/rasterizer/shaders/surface.frag.glsl",
        "    vec3 rgb = u_xyz_to_rgb * xyz;",
        "    vec3 rgb = 2.0 * u_xyz_to_rgb * xyz;",
    ),
    Mutation(
        "moving-ambient",
        "the ambient term of moving objects 1.5 times too strong",
        "terrell/rasterizer/shaders/shading.glsl",
        "float log_eta_light = log(light.w);         // E_object / E_world\n"
        "        float ndl = dot(n, L);\n"
        "        float diffuse = MATERIAL_PHONG.x +",
        "float log_eta_light = log(light.w);         // E_object / E_world\n"
        "        float ndl = dot(n, L);\n"
        "        float diffuse = 1.5 * MATERIAL_PHONG.x +",
    ),
    Mutation(
        "moving-specular-eta",
        "the specular term of moving objects dimmed by eta_L^-1 instead of eta_L^-2",
        "terrell/rasterizer/shaders/shading.glsl",
        "vec3 mirrored = exp(-2.0 * log_eta_light)",
        "vec3 mirrored = exp(-1.0 * log_eta_light)",
    ),
    Mutation(
        "moving-specular-view",
        "the specular term of moving objects with the world-frame view vector (no aberration)",
        "terrell/rasterizer/shaders/shading.glsl",
        "float specular = ndl > 0.0 ? phong_specular(n, L, v) : 0.0;",
        "float specular = ndl > 0.0 ? phong_specular(n, L, to_camera) : 0.0;",
    ),
    Mutation(
        "deferred-velocity-now",
        "an accelerated object's deferred records carry its velocity at t^, not at emission",
        "terrell/rasterizer/shaders/surface.frag.glsl",
        "frag_motion = vec4(m.beta, m.inv_gamma);",
        "frag_motion = vec4(motion_at(0.0).beta, motion_at(0.0).inv_gamma);",
    ),
    Mutation(
        "deferred-spin-now",
        "a spinning object's deferred records carry its normal turned as at t^",
        "terrell/rasterizer/shaders/surface.frag.glsl",
        "normal = spin_at(v_delay, m) * v_normal;",
        "normal = spin_at(0.0, motion_at(0.0)) * v_normal;",
    ),
)


def scratch_copy(dest: Path) -> None:
    """Copy the working tree's tracked and untracked-but-not-ignored files into ``dest``."""
    files = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.split(b"\0")
    for name in filter(None, files):
        src = ROOT / os.fsdecode(name)
        target = dest / os.fsdecode(name)
        target.parent.mkdir(parents=True, exist_ok=True)
        if src.is_symlink():  # e.g. terrell/examples -> ../examples
            os.symlink(os.readlink(src), target)
        elif src.is_file():
            shutil.copy2(src, target)


def run_tests(copy: Path, tests: list[str]) -> tuple[list[str], str]:
    """Run pytest in ``copy``: (ids of the failed tests, the summary line)."""
    env = {**os.environ, "PYTHONPATH": str(copy)}
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--tb=no", "-rfE"] + tests,
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
    )
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, flags=re.M)
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    return failed, lines[-1] if lines else proc.stderr.strip()[-200:]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    tests = list(DEFAULT_TESTS)
    if "--" in argv:
        i = argv.index("--")
        argv, tests = argv[:i], argv[i + 1 :]
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mutations", nargs="*", help="names (default: all; see --list)")
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument(
        "--no-baseline", action="store_true", help="skip the run without a mutation"
    )
    args = parser.parse_args(argv)
    by_name = {m.name: m for m in MUTATIONS}
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:22s} {m.description}")
        return 0
    unknown = [n for n in args.mutations if n not in by_name]
    if unknown:
        parser.error(f"unknown mutation(s) {', '.join(unknown)} (see --list)")
    chosen = [by_name[n] for n in args.mutations] if args.mutations else list(MUTATIONS)
    problems = 0
    with tempfile.TemporaryDirectory(prefix="terrell-mutations-") as tmp:
        copy = Path(tmp)
        scratch_copy(copy)
        check = subprocess.run(
            [sys.executable, "-c", "import terrell; print(terrell.__file__)"],
            cwd=copy,
            env={**os.environ, "PYTHONPATH": str(copy)},
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        if not Path(check).resolve().is_relative_to(copy.resolve()):
            print(f"the scratch copy imports terrell from {check}, not from {copy}")
            return 1
        baseline: set[str] = set()
        if not args.no_baseline:
            failed, summary = run_tests(copy, tests)
            baseline = set(failed)
            print(f"baseline (no mutation): {summary}")
            for test in failed:
                print(f"    {test} (fails without a mutation: not counted below)")
        for m in chosen:
            target = copy / m.path
            original = target.read_text()
            if original.count(m.old) != 1:
                print(
                    f"{m.name}: does not apply ({m.path} holds its text "
                    f"{original.count(m.old)} times)"
                )
                problems += 1
                continue
            target.write_text(original.replace(m.old, m.new))
            start = time.perf_counter()
            try:
                failed, summary = run_tests(copy, tests)
                failed = [t for t in failed if t not in baseline]
            finally:
                target.write_text(original)
            ok = len(failed) >= MIN_CATCHES
            problems += not ok
            print(
                f"{m.name}: {len(failed)} failed ({summary}; {time.perf_counter() - start:.0f} s)"
                + ("" if ok else "  -- CAUGHT BY FEWER THAN 2")
            )
            for test in failed:
                print(f"    {test}")
            sys.stdout.flush()
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
