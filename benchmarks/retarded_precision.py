"""The GPU's float32 retarded-time path against its float64 path and the NumPy solver.

For each hard case (head-on approach near c with delays of thousands, an orbit with spin,
hyperbolic motion, a keyframed spin, far objects, the example scenes) every vertex's delay
and emission offset from ``Renderer.project`` with ``retarded_time.precision`` = "single"
and "double" are compared with :func:`terrell.physics.retarded.solve_retarded_times`
(Newton, δ = 1e-10, float64). Printed per case and precision: the largest delay error, the
largest one in units of the stated tolerance (RETARDED_SINGLE_* in terrell/tolerances.py:
1 is the tolerance), the largest emission-offset error relative to |r|, the largest error of
the apparent direction (rad), the most iterations and the unconverged vertices.

    .venv/bin/python benchmarks/retarded_precision.py
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import numpy as np

from terrell.physics.motion import (
    CircularOrbit,
    ConstantSpin,
    HyperbolicMotion,
    KeyframedSpin,
    rotation_matrix,
    vertex_positions,
)
from terrell.physics.retarded import solve_retarded_times
from terrell.scene import (
    Camera,
    ImageSettings,
    RetardedTimeSettings,
    Scene,
    SceneObject,
    load_scene,
)
from terrell.scene.framing import frame_camera
from terrell.tolerances import RETARDED_SINGLE_DELAY_ABS, RETARDED_SINGLE_REL

ROOT = Path(__file__).resolve().parent.parent


def _scene(objects, camera=None, solver="auto"):
    return Scene(
        image=ImageSettings(width=64, height=48, samples=1),
        camera=camera or Camera.uniform(time=0.0),
        objects=list(objects),
        retarded_time=RetardedTimeSettings(solver=solver),
    )


def cases() -> dict[str, tuple[Scene, float | None]]:
    """Name -> (scene, t̂ or None for the scene's)."""
    spin = ConstantSpin((0.3, 1.0, 0.0), 0.05)
    roll = ConstantSpin((0.0, 0.0, 1.0), 0.5)  # about the velocity: below c at 0.9999c
    out: dict[str, tuple[Scene, float | None]] = {}
    for beta in (0.99, 0.9999):
        for with_spin in (False, True):
            obj = SceneObject.builtin(
                "sphere",
                1.0,
                position=(0.5, 0.3, -30.0),
                velocity=(0.0, 0.0, beta),
                spin=roll if with_spin else None,
            )
            name = f"head-on {beta}c" + (" + spin (Newton)" if with_spin else " (closed form)")
            out[name] = (_scene([obj]), None)
        obj = SceneObject.builtin("cube", 1.0, position=(0.5, 0.3, -30.0), velocity=(0, 0, beta))
        out[f"head-on {beta}c (Newton, no spin)"] = (_scene([obj], solver="newton"), None)
    # eq 14 contracts by about v per step: 0.99c from guess (1) takes thousands of steps
    obj = SceneObject.builtin("cube", 1.0, position=(0.5, 0.3, -30.0), velocity=(0, 0, 0.99))
    fixed = _scene([obj], solver="fixed-point")
    fixed.retarded_time.max_iterations = 5000
    out["head-on 0.99c (fixed point, eq 14)"] = (fixed, None)
    orbit = SceneObject.builtin(
        "cube",
        1.0,
        motion=CircularOrbit((0.0, 0.0, -8.0), 4.0, 0.9),
        spin=ConstantSpin((0.0, 1.0, 0.0), 0.2),
    )
    out["orbit 0.9c + spin"] = (_scene([orbit]), 2.0)
    hyper = SceneObject.builtin(
        "cube",
        1.0,
        motion=HyperbolicMotion((-3.0, 0.0, -6.0), (0.0, 0.0, 0.0), (0.5, 0.0, 0.0)),
    )
    out["hyperbolic, alpha 0.5, t = 4"] = (_scene([hyper]), 4.0)
    # tabulated and head-on near c (a keyframed roll: the motion goes through the table)
    rolls = [rotation_matrix((0.0, 0.0, 1.0), a) for a in (0.0, 0.3, 0.5)]
    for beta in (0.99, 0.9999):
        tabulated = SceneObject.builtin(
            "cube",
            1.0,
            position=(0.5, 0.3, -30.0),
            velocity=(0.0, 0.0, beta),
            spin=KeyframedSpin((-60.0, 0.0, 60.0), rolls),
        )
        out[f"head-on {beta}c, keyframed roll (table)"] = (_scene([tabulated]), 0.0)
    wide = SceneObject.builtin(
        "cube", 1.0, motion=CircularOrbit((0.0, 0.0, -30.0), 20.0, 0.99), spin=None
    )
    out["orbit 0.99c, radius 20"] = (_scene([wide]), 5.0)
    rotations = [rotation_matrix((0.0, 1.0, 0.0), a) for a in (0.0, 1.0, 2.5, 4.0)]
    keyed = SceneObject.builtin(
        "cube",
        1.0,
        position=(-4.0, 0.0, -6.0),
        velocity=(0.8, 0.0, 0.0),
        spin=KeyframedSpin((0.0, 2.0, 4.0, 6.0), rotations),
    )
    out["keyframed spin at 0.8c"] = (_scene([keyed]), 3.0)
    far = SceneObject.builtin(
        "sphere", 1.0, position=(3.0e4, 0.0, -1.0e5), velocity=(0.0, 0.6, 0.5), spin=spin
    )
    out["far (1e5) at 0.78c + spin"] = (_scene([far]), None)
    for example, t in (
        ("fig14_train_circling.toml", 0.0),
        ("moving_camera_and_objects.toml", 10.0),
    ):
        scene = load_scene(ROOT / "examples" / example)
        scene.image.width, scene.image.height, scene.image.samples = 64, 36, 1
        out[example] = (scene, t)
    return out


def _with_precision(scene: Scene, precision: str) -> Scene:
    s = copy.copy(scene)
    s.retarded_time = copy.copy(scene.retarded_time)
    s.retarded_time.precision = precision
    return s


def measure(renderer, scene: Scene, t: float | None) -> dict[str, dict[str, float]]:
    cam = frame_camera(scene, t)
    got = {p: renderer.project(_with_precision(scene, p), t) for p in ("double", "single")}
    rows: dict[str, dict[str, float]] = {}
    worst: dict[str, dict[str, float]] = {}
    for i, obj in enumerate(scene.objects):
        if obj.motion is None:
            continue
        P = obj.mesh.positions.astype(np.float64)
        ref = solve_retarded_times(P, obj.motion, obj.spin, cam.position, cam.time, delta=1e-10)
        d_ref = cam.time - ref.time
        r_ref = vertex_positions(P, ref.time, obj.motion, obj.spin) - cam.position
        for p, res in got.items():
            g = res[i]
            dd = np.abs(g["delay"].astype(np.float64) - d_ref)
            tol = RETARDED_SINGLE_DELAY_ABS + RETARDED_SINGLE_REL * d_ref
            r = g["emission_offset"].astype(np.float64)
            dr = np.linalg.norm(r - r_ref, axis=1)
            rn = np.linalg.norm(r_ref, axis=1)
            unit = r / np.linalg.norm(r, axis=1, keepdims=True) - r_ref / rn[:, None]
            angle = np.linalg.norm(unit, axis=1)  # chord of the two directions, rad
            row = {
                "delay": float(d_ref.max()),
                "delay_err": float(dd.max()),
                "in_tol": float((dd / tol).max()),
                "pos_rel": float((dr / rn).max()),
                "angle": float(angle.max()),
                "iterations": float(g["iterations"].max()),
                "unconverged": float((~g["converged"]).sum()),
            }
            w = worst.setdefault(p, {})
            for k, v in row.items():
                w[k] = max(w.get(k, 0.0), v)
    rows.update(worst)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="", help="comma-separated substrings of case names")
    args = parser.parse_args()
    from terrell.rasterizer import Renderer

    renderer = Renderer()
    print(
        "| case | largest delay | precision | delay error | / tolerance | offset error / |r| "
        "| direction error, rad | most iterations | unconverged |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    wanted = [c for c in args.cases.split(",") if c]
    for name, (scene, t) in cases().items():
        if wanted and not any(w in name for w in wanted):
            continue
        rows = measure(renderer, scene, t)
        for p in ("double", "single"):
            r = rows[p]
            print(
                f"| {name} | {r['delay']:.4g} | {p} | {r['delay_err']:.2e} | {r['in_tol']:.3g} "
                f"| {r['pos_rel']:.2e} | {r['angle']:.2e} | {int(r['iterations'])} "
                f"| {int(r['unconverged'])} |"
            )
    renderer.release()


if __name__ == "__main__":
    main()
