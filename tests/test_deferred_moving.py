"""Deferred shading of spinning and accelerated objects against their shading in the draws.

The draws of a deferred object write each sample's normal at emission (its spin at the point's
delay applied) and, for an accelerated object, the velocity of its comoving frame there into a
second attachment; the deferred pass shades them as the fragment stage would
(``moving_surface_xyz``). The two paths differ only in the view vector and η: the pass's are
the pixel's exact ones, the draws' those of the interpolated surface point (the tessellation
error, which the highlights magnify).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compare_images

from terrell.physics.motion import (
    CircularOrbit,
    ConstantSpin,
    HyperbolicMotion,
    KeyframedSpin,
    rotation_matrix,
)
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject

LIGHTS = [
    Light(direction=np.array([-0.3, -1.0, -0.5]) / np.linalg.norm([-0.3, -1.0, -0.5])),
    Light(direction=np.array([0.1, -0.2, -1.0]), temperature=4000.0),  # highlights
]

# The deferred and the forward pictures of a frame agree to this fraction of its brightest
# pixel (the mix below, its objects overlapping: measured 2.1e-4). The differences are the
# view vectors' alone: with the draws given the pixel's exact view vector and eta (an
# experiment, not kept), the two agree to 2e-5. The pass fed a wrong velocity (an accelerated
# object's at t^) or the normal without its spin at the point's delay differs by 0.17 to 2.8
# of the brightest pixel (frames of one object, below).
AGREE = 1e-3


def _orbiter() -> SceneObject:
    # an orbit at 0.7c and a spin about the orbit's axis: accelerated and spinning
    obj = SceneObject.builtin(
        "cube",
        1.4,
        motion=CircularOrbit((0.0, 0.0, -8.0), 3.0, 0.7),
        spin=ConstantSpin((0, 1, 0), 0.2),
    )
    obj.material = Material(temperature=6000.0, specular=0.6, shininess=20.0)
    return obj


def _hyperbolic() -> SceneObject:
    # uniform proper acceleration 0.5 from 0.2c: 0.2c to 0.4c over the delays seen
    motion = HyperbolicMotion((-1.5, 0.9, -5.0), (0.2, 0.0, 0.0), (0.5, 0.0, 0.0))
    obj = SceneObject.builtin("sphere", 0.9, motion=motion)
    obj.material = Material(temperature=7000.0, specular=0.8, shininess=30.0, emission=0.2)
    return obj


def _keyframed() -> SceneObject:
    # a keyframed spin of an object otherwise at rest: the motion table's spin row
    turns = [rotation_matrix((1.0, 0.3, 0.0), a) for a in (0.0, 1.0, 2.5)]
    spin = KeyframedSpin([-10.0, 0.0, 10.0], turns)
    obj = SceneObject.builtin("cube", 1.2, position=(1.5, -1.1, -5.0), spin=spin)
    obj.material = Material(temperature=5000.0, diffuse=0.6, specular=0.5, shininess=10.0)
    return obj


def _uniform_spinning() -> SceneObject:
    # uniform motion and a constant spin: the material's velocity, the record's spun normal
    obj = SceneObject.builtin(
        "cube",
        0.9,
        position=(-1.6, -1.2, -4.5),
        velocity=(0.4, 0, 0),
        spin=ConstantSpin((0, 1, 0), 0.6),
    )
    obj.material = Material(temperature=6500.0, specular=0.7, shininess=15.0)
    return obj


def _frame(objects, samples: int, width: int = 96, height: int = 64, fov_y: float = 30.0) -> Scene:
    image = ImageSettings(width=width, height=height, samples=samples, tessellation="adaptive")
    camera = Camera.uniform(velocity=(0.3, 0.0, -0.5), time=0.3, fov_y=fov_y)
    return Scene(image=image, camera=camera, lights=list(LIGHTS), objects=list(objects))


def _both_ways(gl, monkeypatch, scene, deferred: bool | str = True):
    """(shaded in the draws, shaded with ``deferred_shading = deferred``); the draws shade
    every pixel (no corner shading), as the pass does."""
    monkeypatch.setattr(gl, "vertex_shading_below_px", 0.0)
    monkeypatch.setattr(gl, "deferred_shading", False)
    in_draws = gl.render(scene).image
    assert gl.last_frame_deferred == 0
    monkeypatch.setattr(gl, "deferred_shading", deferred)
    return in_draws, gl.render(scene).image


# (the object, the fraction of the brightest pixel both pictures agree to): measured 1.9e-3,
# 8.9e-5, 2.4e-4, 5.6e-4. The orbiting cube, red-shifted and dim, is the most sensitive to the
# view vector (the Wien tail magnifies the error in eta of the draws' interpolated point).
ALONE = [(_orbiter, 5e-3), (_hyperbolic, 3e-4), (_keyframed, 6e-4), (_uniform_spinning, 1.5e-3)]


@pytest.mark.parametrize(("make", "agree"), ALONE, ids=[f.__name__[1:] for f, _ in ALONE])
def test_a_spinning_or_accelerated_object_is_deferred_exactly(gl, monkeypatch, make, agree):
    scene = _frame([make()], samples=4)
    in_draws, deferred = _both_ways(gl, monkeypatch, scene)
    assert gl.last_frame_deferred == 1
    scale = float(in_draws.max())
    assert scale > 0.05
    assert np.mean(in_draws.max(axis=-1) > 0.01 * scale) > 0.02  # the object covers pixels
    compare_images(f"deferred-{make.__name__[1:]}", deferred, in_draws, agree * scale)
    assert np.all(np.isfinite(deferred))


@pytest.mark.parametrize("samples", [1, 4])
def test_a_mix_of_deferred_kinds_in_one_frame(gl, monkeypatch, samples):
    # At rest, in uniform motion, spinning, accelerated, keyframed: each record shaded with
    # its own kind's velocity (the material's or its sample's) in one pass; a blinking lamp
    # stays in its draws (its clock needs each point's delay). They overlap: pixels whose
    # samples hold records of different kinds.
    rest = SceneObject.builtin("sphere", 0.7, position=(0.2, -0.2, -6.5))
    rest.material = Material(temperature=4500.0, specular=0.4, shininess=8.0)
    mover = SceneObject.builtin("sphere", 0.5, position=(0.0, 1.5, -4.5), velocity=(0.5, 0, 0))
    lamp = SceneObject.builtin("cube", 0.4, position=(0.9, 1.2, -4.5))
    lamp.material = Material(temperature=6500.0, emission=1.0, blink_period=10.0)
    objects = [_orbiter(), _hyperbolic(), _keyframed(), _uniform_spinning(), rest, mover, lamp]
    scene = _frame(objects, samples)
    in_draws, deferred = _both_ways(gl, monkeypatch, scene)
    assert gl.last_frame_deferred == 6  # all but the lamp
    scale = float(in_draws.max())
    compare_images(f"deferred-mix-{samples}", deferred, in_draws, AGREE * scale)


def test_auto_defers_dense_accelerated_objects(gl, monkeypatch):
    # "auto": the dense smooth sphere in hyperbolic motion draws more than
    # DEFERRED_PRIMITIVES_PER_PIXEL primitives per pixel, so the frame is deferred: the
    # coarse orbiting sphere before it and the keyframed cube after it with it. The picture
    # is the forward one.
    from terrell.scene.meshes import uv_sphere
    from terrell.tolerances import DEFERRED_PRIMITIVES_PER_PIXEL

    coarse = SceneObject(mesh=uv_sphere(1.0, 12, 6), motion=CircularOrbit((0, 0, -8.0), 3.0, 0.7))
    dense = SceneObject(mesh=uv_sphere(0.9, 120, 60), motion=_hyperbolic().motion)
    dense.material = _hyperbolic().material
    width, height = 96, 64
    scene = _frame([coarse, dense, _keyframed()], samples=4, width=width, height=height)
    in_draws, auto = _both_ways(gl, monkeypatch, scene, "auto")
    assert gl.last_frame_deferred == 3
    primitives = [o.primitives for o in gl.render(scene).objects]
    assert primitives[0] < DEFERRED_PRIMITIVES_PER_PIXEL * width * height < primitives[1]
    compare_images("deferred-auto", auto, in_draws, AGREE * float(in_draws.max()))


def test_auto_choice_reads_the_split_a_frame_late(gl, monkeypatch):
    # "auto" decides from an object's split counts of its last frame, read once its draws are
    # queued: only its first frame (and one with another image size or tessellation mode)
    # waits for the compute pass to read them. The choice is the same either way here.
    from terrell.rasterizer.frame_profile import FrameProfile, profiling
    from terrell.scene.meshes import uv_sphere

    dense = SceneObject(mesh=uv_sphere(0.9, 120, 60), motion=_hyperbolic().motion)
    dense.material = _hyperbolic().material
    scene = _frame([dense], samples=4, width=96, height=64)
    profile = FrameProfile(gl.ctx)
    with profiling(gl, profile):
        for t, tessellation in ((0.0, None), (0.05, None), (0.1, "off"), (0.15, "off")):
            gl.render(scene, time=t, tessellation=tessellation)
            assert gl.last_frame_deferred == 1
    gl.forget_history()
    reads = [f["syncs"].get("split", 0) for f in profile.frames]
    assert reads == [2, 0, 2, 0]
    assert all(f["syncs"]["split, after the draws"] == 2 for f in profile.frames)
