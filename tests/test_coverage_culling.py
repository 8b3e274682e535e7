"""Compute shader (2) leaves out plain triangles that cover no sample point (sample_pattern.py):
the driver's sample positions as measured, and pictures unchanged by the culling."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import compare_images, fig14_car_on_orbit, with_and_without

from terrell.rasterizer.sample_pattern import coverage_uniforms, measure_sample_positions
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject, meshes
from terrell.tolerances import COVERAGE_MARGIN_SUBPIXELS

SUN = Light(direction=np.array([-0.3, -1.0, -0.5]) / np.linalg.norm([-0.3, -1.0, -0.5]))
LIT = Material(temperature=6000.0, ambient=0.2, diffuse=0.8, specular=0.3, shininess=20.0)


def _scene(objects, camera, samples, width=96, height=64):
    return Scene(
        image=ImageSettings(width=width, height=height, samples=samples),
        camera=camera,
        lights=[SUN],
        objects=list(objects),
    )


@pytest.mark.parametrize("samples", [1, 2, 4])
def test_measured_sample_positions_lie_in_the_pixel(gl, samples):
    # One sample: the pixel centre (the GL rules); more: as many distinct places as the
    # driver allocates (llvmpipe gives 4 for 2), inside the pixel.
    with gl.ctx:
        got = measure_sample_positions(gl.ctx, samples if samples > 1 else 0)
        target = gl._render_target((8, 8), samples)
    if samples == 1:
        assert got.tolist() == [[0.5, 0.5]]
        return
    assert len(got) == target.allocated_samples >= samples
    assert np.all((got > 0.0) & (got < 1.0))
    assert len(np.unique(got, axis=0)) == len(got)


def test_coverage_uniforms():
    positions = np.array([[0.25, 0.75], [0.75, 0.25]])
    u = coverage_uniforms(positions, 8)
    assert u["u_sample_count"] == 2
    assert u["u_coverage_margin"] == pytest.approx(COVERAGE_MARGIN_SUBPIXELS / 256.0)
    assert np.frombuffer(u["u_sample_positions"], "f4").reshape(8, 2)[:2].tolist() == [
        [0.25, 0.75],
        [0.75, 0.25],
    ]
    assert coverage_uniforms(None, 8) == {"u_sample_count": 0}
    assert coverage_uniforms(np.zeros((16, 2)), 8) == {"u_sample_count": 0}


def _car_on_orbit(samples):
    # fig. 14's car seen from afar: most of its triangles are smaller than a pixel, most of
    # those cover no sample
    car, camera = fig14_car_on_orbit(LIT)
    return _scene([car], camera, samples)


def _sphere_seen_moving(samples):
    # a fine sphere at rest seen by a moving camera (the compute path), small in the image
    sphere = dataclasses.replace(
        SceneObject.builtin("sphere", 1.0, position=(0.3, 0.2, -9.0), material=LIT),
        mesh=meshes.uv_sphere(1.0, 192, 96),
    )
    return _scene([sphere], Camera.uniform(velocity=(0.5, 0.0, -0.6), fov_y=40.0), samples)


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("case", ["car on an orbit", "sphere, camera moving"])
def test_coverage_culling_leaves_the_picture_unchanged(gl, monkeypatch, case, samples):
    # A triangle that covers no sample makes no fragment: leaving it out changes no pixel
    # (depth ties between the others may fall the other way: the draw order comes from
    # atomics), for one sample at the pixel centre and for MSAA alike, and draws far fewer.
    # A sample convention turned the wrong way (y down, or the pixel's corner for its centre)
    # culls triangles that do cover samples, and fails here.
    monkeypatch.setattr(gl, "deferred_shading", False)  # chosen by the primitives drawn
    scene = _car_on_orbit(samples) if case.startswith("car") else _sphere_seen_moving(samples)
    culled, full = with_and_without(
        gl, monkeypatch, "coverage_culling", lambda: gl.render(scene, time=1.0)
    )
    assert full.image.max() > 0.05
    name = f"coverage-{case}-{samples}"
    compare_images(name, culled.image, full.image, atol=1e-5, max_bad=0.002)
    assert culled.primitives < 0.8 * full.primitives


def test_coverage_culling_keeps_the_identification_pass_and_wireframes(gl, monkeypatch):
    # The ID pass renders one sample per pixel and culls by that pattern; a wireframe draws the
    # edges of every triangle, culled or not (the test is off for it).
    monkeypatch.setattr(gl, "deferred_shading", False)
    scene = _car_on_orbit(4)

    def both():
        return gl.render(scene, time=1.0, ids=True), gl.render(scene, time=1.0, wireframe=True)

    (culled, wire), (full, full_wire) = with_and_without(gl, monkeypatch, "coverage_culling", both)
    seen = full.object_ids >= 0
    assert seen.sum() > 20
    np.testing.assert_array_equal(culled.object_ids, full.object_ids)
    # the same triangle seen at each pixel centre (a tie of depths could swap two)
    differ = np.mean(culled.triangle_ids[seen] != full.triangle_ids[seen])
    assert differ <= 0.01
    compare_images("coverage-wireframe", wire.image, full_wire.image, atol=1e-5)
