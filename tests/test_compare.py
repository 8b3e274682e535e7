"""The rasterizer against the reference ray tracer (terrell.compare), and the measures.

The GL tests use small images (96×72, one sample per pixel). Their tolerances are the
measured values with margin (docs/accuracy.md has the full table at 320×240): the goal is the
paper's "every edge within one pixel" for the tessellated modes; "off" is shown to miss it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from terrell.compare import (
    RECORD_KEYS,
    compare,
    delta_e76,
    distance_to_features,
    edge_errors,
    edgels,
    misplacement,
    refine_misplacement,
    run_compare_cli,
    write_difference_image,
)
from terrell.errors import SceneError
from terrell.scene import load_scene
from terrell.scene.model import Camera

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SIZE = (96, 72)


def _example(name: str):
    return load_scene(EXAMPLES / f"{name}.toml")


def _by_mode(records):
    return {r["mode"]: r for r in records}


# --------------------------------------------------------------------------------------------
# the measures (no GL)
# --------------------------------------------------------------------------------------------


def test_distance_transform_is_exact():
    rng = np.random.default_rng(0)
    mask = rng.random((37, 53)) < 0.02
    rows, cols = np.nonzero(np.ones_like(mask))
    got = distance_to_features(mask, rows, cols)
    fr, fc = np.nonzero(mask)
    want = np.sqrt(((rows[:, None] - fr) ** 2 + (cols[:, None] - fc) ** 2).min(axis=1))
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.all(np.isinf(distance_to_features(np.zeros((3, 3), bool), [1], [1])))


def test_edgels_and_their_hausdorff_distance():
    ids = -np.ones((6, 8), int)
    ids[2:5, 3:6] = 0
    rows, cols, lo, hi = edgels(ids)
    assert len(rows) == 12 and np.all(lo == -1) and np.all(hi == 0)  # 3×3 square: 12 sides
    assert edge_errors(ids, ids) == (0.0, 0.0)
    shifted = np.roll(ids, 1, axis=1)
    mx, mean = edge_errors(shifted, ids)
    assert mx == 1.0 and 0 < mean <= 1.0


def test_misplacement_is_the_distance_to_the_true_region():
    k = 5
    # Truth: object 0 where x < 10.3 px (fine samples at (J + 0.5)/k px).
    fine = np.where((np.arange(20 * k)[None, :] + 0.5) / k < 10.3, 0, -1)
    fine = np.repeat(fine, 4 * k, axis=0)
    ref = fine[k // 2 :: k, k // 2 :: k]
    raster = ref.copy()
    raster[:, 10:12] = 0  # drawn 1.7 px too far: pixel centres 10.5 and 11.5 are wrong
    err = misplacement(raster, ref, fine, k)
    # Nearest fine sample of object 0 is at x = 10.1 px.
    np.testing.assert_allclose(err[0, 10:12], [0.4, 1.4], atol=1e-12)
    assert np.all(err[:, :10] == 0) and np.all(err[:, 12:] == 0)
    with pytest.raises(ValueError):
        misplacement(raster, ref, fine, 4)


def test_refinement_finds_features_thinner_than_the_fine_grid():
    from terrell.reference import trace
    from terrell.scene.meshes import Mesh, cube
    from terrell.scene.model import ImageSettings, Scene, SceneObject

    # A line 0.036 px thin, centred 19.95 px from the top: between the fine rows 19.9, 20.1.
    f_px = 24.0 / math.tan(math.radians(15.0))
    y0 = (24.0 - 19.95) * 5.0 / f_px
    box = cube(1.0)
    line = Mesh(
        positions=box.positions * [2.0, 0.002, 0.002],
        normals=box.normals,
        triangles=box.triangles,
        name="line",
    )
    obj = SceneObject(mesh=line, position=np.array([0.0, y0, -5.0]))
    scene = Scene(ImageSettings(width=64, height=48), Camera.uniform(fov_y=30.0), [], [obj])
    ref = trace(scene, shade=False)
    fine = trace(scene, size=(320, 240), shade=False).object_ids
    raster = ref.object_ids.copy()
    raster[20, 20:45] = 0  # drawn on the row whose centre is at y = 20.5
    coarse = misplacement(raster, ref.object_ids, fine, 5)
    assert np.all(coarse[20, 20:45] > 1.0)  # the fine grid misses the line
    half = 0.001 * f_px / 5.0
    refined = refine_misplacement(scene, ref.camera, raster, coarse)
    np.testing.assert_allclose(refined[20, 20:45], 20.5 - 19.95 - half, atol=0.03)
    assert np.all(refined <= coarse)


def test_delta_e_of_the_displayed_colours():
    a = np.full((2, 2, 3), 0.3)
    assert np.all(delta_e76(a, a) == 0.0)
    black = np.zeros((1, 1, 3))
    white = np.full((1, 1, 3), 1e9)  # tone maps to display white (L* = 100)
    assert delta_e76(black, white)[0, 0] == pytest.approx(100.0, abs=1e-3)


# --------------------------------------------------------------------------------------------
# rasterizer against reference
# --------------------------------------------------------------------------------------------


def _at_rest(name: str, keep: int | None = None, distance: float = 25.0):
    """An example scene seen by a camera at rest looking at its first object's centre."""
    scene = _example(name)
    if keep is not None:
        scene = scene.replace(objects=scene.objects[keep : keep + 1])
    cam = scene.camera
    forward = cam.forward_at()
    target = np.asarray(scene.objects[0].position, dtype=float)
    still = Camera.uniform(
        position=tuple(target - distance * forward),
        forward=tuple(forward),
        up=tuple(cam.up_at()),
        fov_y=cam.fov_y,
    )
    return scene.replace(camera=still)


@pytest.mark.parametrize(
    "scene",
    [
        ("fig03_triangle_beta000", None, 3.0),
        ("fig07_huge_cube", None, 25.0),
        ("fig09_sphere_grid", 0, 20.0),
    ],
    ids=["triangle", "cube", "sphere"],
)
def test_at_rest_every_mode_matches_the_reference(gl, scene):
    scene = _at_rest(*scene)
    for rec in compare(scene, size=SIZE, renderer=gl):
        assert rec["mismatched_pixels_pct"] == 0.0
        assert rec["max_edge_error_px"] == 0.0
        assert rec["colour_error_rel"] < 1e-4  # the LUT (1.6e-4 bound) and float32
        assert rec["delta_e"] < 0.01


def test_records_have_the_documented_keys(gl):
    scene = _example("fig03_triangle_beta066")
    recs = compare(scene, modes=("adaptive",), size=(48, 36), renderer=gl)
    assert len(recs) == 1
    assert set(RECORD_KEYS) <= set(recs[0])
    assert recs[0]["mode"] == "adaptive" and recs[0]["triangles"] == 1


@pytest.mark.parametrize("name", ["fig03_triangle_beta066", "fig03_triangle_beta099"])
def test_triangle_passed_at_speed_is_within_a_pixel_when_tessellated(gl, name):
    recs = _by_mode(compare(_example(name), size=SIZE, renderer=gl))
    # Drawn straight, the curved edges are pixels off (measured 2.8 and 3.0 px)...
    assert recs["off"]["max_edge_error_px"] > 2.0
    for mode in ("outline", "adaptive"):
        # ...tessellated, within the measure's resolution (0.2 px measured).
        assert recs[mode]["max_edge_error_px"] <= 0.5
        assert recs[mode]["mismatched_pixels_pct"] < 0.5
        assert recs[mode]["primitives"] > 1
    assert recs["adaptive"]["colour_error_rel"] < 0.03  # measured 0.003 and 0.017


def test_huge_cube_at_099_is_within_a_pixel_when_tessellated(gl):
    recs = _by_mode(compare(_example("fig07_huge_cube"), size=SIZE, renderer=gl))
    assert recs["off"]["max_edge_error_px"] > 20.0  # measured 63 px
    assert recs["off"]["mismatched_pixels_pct"] > 20.0  # measured 58 %
    for mode in ("outline", "adaptive"):
        assert recs[mode]["max_edge_error_px"] <= 0.5  # measured 0.2 and 0
        assert recs[mode]["mismatched_pixels_pct"] < 0.3
        assert recs[mode]["delta_e"] < 1.0  # measured 0.3


# These two cases found the renderer's large-draw defect (docs/accuracy.md, "Large
# tessellated draws": llvmpipe mixed up patches in draws of more than ~1e5 primitives); the
# renderer now draws tessellated triangles in batches there, and the goal holds.


def test_sphere_at_099(gl):
    scene = _example("fig09_sphere_grid")
    scene = scene.replace(objects=scene.objects[:1])
    recs = _by_mode(compare(scene, size=SIZE, renderer=gl))
    for mode in ("off", "outline", "adaptive"):
        # Small triangles: no tessellation needed, the outline stays round (measured 0.2 px).
        assert recs[mode]["max_edge_error_px"] <= 0.5
        assert recs[mode]["colour_error_rel"] < 0.03  # measured 0.012


def test_grid_at_099_untessellated_and_outline(gl):
    scene = _example("fig09_sphere_grid")
    scene = scene.replace(objects=scene.objects[1:])
    recs = _by_mode(compare(scene, modes=("off", "outline"), size=SIZE, renderer=gl))
    # The 0.1-wide lines are thinner than a pixel; both stay within a pixel (measured 0.42
    # and 0.2 px).
    for mode in ("off", "outline"):
        assert recs[mode]["max_edge_error_px"] <= 1.0
    assert recs["outline"]["mismatched_pixels_pct"] < recs["off"]["mismatched_pixels_pct"]


def test_grid_at_099_adaptive(gl):
    scene = _example("fig09_sphere_grid")
    scene = scene.replace(objects=scene.objects[1:])
    recs = _by_mode(compare(scene, modes=("outline", "adaptive"), size=SIZE, renderer=gl))
    assert recs["adaptive"]["max_edge_error_px"] <= 1.0
    assert recs["adaptive"]["mismatched_pixels_pct"] <= recs["outline"]["mismatched_pixels_pct"]


def _moving_sphere_scene():
    return _example("fig13_sphere_passing")


def test_moving_sphere_at_099(gl):
    recs = _by_mode(
        compare(_moving_sphere_scene(), modes=("off", "outline"), size=SIZE, renderer=gl)
    )
    for mode in ("off", "outline"):
        assert recs[mode]["max_edge_error_px"] <= 0.5  # measured 0.2
        assert recs[mode]["colour_error_rel"] < 0.01  # measured 0.0014


def test_moving_sphere_at_099_adaptive(gl):
    recs = _by_mode(compare(_moving_sphere_scene(), modes=("adaptive",), size=SIZE, renderer=gl))
    assert recs["adaptive"]["max_edge_error_px"] <= 0.5
    assert recs["adaptive"]["mismatched_pixels_pct"] < 0.5


# --------------------------------------------------------------------------------------------
# output and command line
# --------------------------------------------------------------------------------------------


def test_difference_image(gl, tmp_path):
    scene = _example("fig03_triangle_beta099")
    recs = compare(scene, modes=("off",), size=(48, 36), renderer=gl, keep=True)
    out = tmp_path / "diff.png"
    write_difference_image(out, recs[0]["raster"], recs[0]["reference"])
    from PIL import Image

    with Image.open(out) as im:
        assert im.size == (48, 36) and im.mode == "RGB"
        px = np.asarray(im)
    assert px.reshape(-1, 3).max(axis=0).min() > 0  # some mismatch colour is drawn


def test_cli_json_and_table(gl, tmp_path, capsys):
    scene = EXAMPLES / "fig03_triangle_beta066.toml"
    diff = tmp_path / "d.png"
    assert run_compare_cli(scene, (48, 36), ("off", "adaptive"), True, diff) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["mode"] for r in records] == ["off", "adaptive"]
    assert all(math.isfinite(r["max_edge_error_px"]) for r in records)
    assert (tmp_path / "d-off.png").exists() and (tmp_path / "d-adaptive.png").exists()
    assert run_compare_cli(scene, (48, 36), ("adaptive",), False, None) == 0
    table = capsys.readouterr().out
    assert "adaptive" in table and "max edge px" in table


def test_cli_bad_scene_raises_scene_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera]\nvelocity = [1.5, 0, 0]\n[[objects]]\nshape = 'cube'\n")
    with pytest.raises(SceneError, match="camera.velocity"):
        run_compare_cli(bad, (16, 12), ("off",), False, None)
    with pytest.raises(SceneError):
        run_compare_cli(tmp_path / "missing.toml", None, ("off",), False, None)


def test_triangle_needing_more_than_64_subdivisions_stays_within_a_pixel(gl):
    # The paper's triangle 0.3 units from a camera passing at 0.99c: eq 10 asks for 70 pieces
    # on one edge. Clamped to 64 with the paper's inner factor (the mean of the edges, 51) the
    # interior crossed the true outline: 6.8 px (docs/accuracy.md). With an edge at the cap the
    # inner factor is the largest edge factor, and it stays within a pixel.
    import dataclasses
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    import accuracy_table

    scene = accuracy_table.static_scene("triangle", 0.99)
    obj = dataclasses.replace(scene.objects[0], position=np.array([0.0, 0.0, -0.3]))
    scene = scene.replace(objects=[obj])
    scene = scene.replace(camera=accuracy_table.aimed_camera(scene.camera, 0.99, obj.position))
    for rec in compare(scene, modes=("adaptive",), size=(320, 240), renderer=gl):
        assert rec["max_edge_error_px"] < 1.0  # measured 0.37
