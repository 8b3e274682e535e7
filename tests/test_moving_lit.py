"""The colour of a lit moving object on the GPU against a CPU evaluation of the physics.

A cube moves uniformly past a camera (at rest or moving); its front face is flat, at rest
in the cube's frame, and faces the camera. For every pixel that sees the face well inside
its edges, the expected colour is computed here on the CPU, independently of the shaders
(``terrell/rasterizer/shaders/shading.glsl``) and of ``terrell/physics/shading.py``:

* the pixel's world ray (``raycast.world_ray_directions``: the inverse camera boost of the
  pixel's null vector) meets the face's plane, which is fixed in the world when the cube
  moves parallel to it; the hit point is the emission event;
* the photon k = (1, −d) towards the camera and the light's photon (1, d_L) are boosted
  into the cube's frame with ``lorentz.boost``: the view and to-light vectors there
  (aberration) and the energies there (the Doppler factors η = E_camera / E_object and
  η_L = E_object / E_world);
* Phong in the cube's frame (ambient k_a, diffuse k_d max(n·l', 0), specular
  k_s max(r·v', 0)^shininess), times the light's object-frame irradiance
  η_L³ I B(η_L λ, T_L) (docs/shading.md), the surface's reflectance ρ(λ, T_s), then the
  received spectrum η⁵ L_obj(ηλ') integrated against the CIE CMFs on their 1-nm grid;
* linear sRGB through the XYZ → sRGB matrix of ``terrell.physics.spectra``.

Ambient, diffuse and specular are checked one at a time, so that a change to any one term
for moving objects fails its own case. The GPU reads precomputed Doppler tables; their
error is at most 0.45 % above 1e-12 (docs/shading.md), float32 adds ~1e-6: the tolerance is
0.5 % of the pixel's largest channel (measured worst at ``RTOL``).
"""

from __future__ import annotations

import numpy as np
import pytest
from raycast import world_ray_directions

from terrell.physics import spectra
from terrell.physics.lorentz import boost
from terrell.physics.retarded import retarded_time_uniform
from terrell.scene import Camera, ImageSettings, Light, Material, Scene, SceneObject
from terrell.scene.framing import frame_camera

EDGE = 2.0  # cube edge
CENTRE = np.array([0.0, 0.0, -9.0])  # where the cube's centre appears, roughly
T_HAT = 12.0
LIGHT = Light(
    direction=np.array([0.35, -0.25, -1.0]) / np.linalg.norm([0.35, -0.25, -1.0]),
    temperature=5800.0,
    intensity=1.5,
)
MATERIALS = {
    "ambient": Material(temperature=4500.0, ambient=0.6, diffuse=0.0, specular=0.0),
    "diffuse": Material(temperature=4500.0, ambient=0.0, diffuse=0.9, specular=0.0),
    "specular": Material(temperature=4500.0, ambient=0.0, diffuse=0.0, specular=1.0, shininess=2),
}
#: (cube velocity, camera velocity): parallel to the face, so its plane is fixed in the world.
MOTIONS = {
    "cube-0.6": ((0.6, 0.0, 0.0), (0.0, 0.0, 0.0)),
    "cube-0.9-camera-0.5": ((-0.5, 0.75, 0.0), (0.3, 0.0, -0.4)),
}
#: Measured worst (48 x 36, 374 and 76 face pixels): 7.5e-4 for ambient and diffuse (the 2-D
#: table), 2.2e-5 for specular (the 1-D light table); the tables' bound is 4.5e-3.
RTOL = 0.005


def _scene(material, beta_object, beta_camera):
    beta_object = np.asarray(beta_object, dtype=float)
    # Start so that the cube's centre is near CENTRE when the camera sees it (light delay).
    start = CENTRE - beta_object * (T_HAT - np.linalg.norm(CENTRE))
    cube = SceneObject.builtin(
        "cube", EDGE, position=start, velocity=beta_object, material=material
    )
    # Aim the camera at the face centre: its retarded position, seen in the camera frame.
    f = np.zeros(3)  # the camera is at the origin at T_HAT
    face = start + np.array([0.0, 0.0, EDGE / 2])
    t_emit = retarded_time_uniform(face[None], beta_object, f, T_HAT)[0]
    q = face + beta_object * t_emit - f
    seen = boost(np.concatenate([[-np.linalg.norm(q)], q]), np.asarray(beta_camera, float))[1:]
    camera = Camera.uniform(
        position=f - np.asarray(beta_camera) * T_HAT,
        velocity=beta_camera,
        forward=seen,
        time=T_HAT,
        fov_y=16.0,
    )
    return Scene(
        image=ImageSettings(width=48, height=36, samples=1),
        camera=camera,
        lights=[LIGHT],
        objects=[cube],
    )


def _photon(direction, beta):
    """(energy, unit direction) in the frame moving with ``beta`` of a photon of energy 1
    travelling along ``direction`` (n, 3) in the world."""
    k = np.concatenate([np.ones((len(direction), 1)), direction], axis=1)
    kb = boost(k, np.asarray(beta, dtype=float))
    return kb[:, 0], kb[:, 1:] / kb[:, :1]


def expected_face_colours(scene):
    """(h, w, 3) linear sRGB expected on the cube's front face, and the (h, w) mask of the
    pixels that see the face at least 0.15 edge lengths (3 pixels or more) inside its edges."""
    cam = frame_camera(scene)
    cube = scene.objects[0]
    beta_o = np.asarray(cube.motion.velocity(0.0), dtype=float)
    beta_c = np.asarray(cam.velocity, dtype=float)
    d = world_ray_directions(cam).reshape(-1, 3)
    f = np.asarray(cam.position, dtype=float)
    start = np.asarray(cube.motion.position(0.0), dtype=float)
    plane_z = start[2] + EDGE / 2  # the front face, normal +z; beta has no z component
    lam = (plane_z - f[2]) / d[:, 2]
    t_emit = cam.time - lam
    local = f + lam[:, None] * d - (start + beta_o * t_emit[:, None])
    # Object-frame coordinates: the component along beta is contracted by 1/gamma (eq 12).
    b = np.linalg.norm(beta_o)
    n_hat = beta_o / b
    gamma = 1.0 / np.sqrt((1 - b) * (1 + b))
    local = local + (gamma - 1.0) * (local @ n_hat)[:, None] * n_hat
    inside = (lam > 0) & np.all(np.abs(local[:, :2]) < 0.35 * EDGE, axis=1)

    # Doppler factor and view vector: the photon towards the camera, -d in the world.
    e_obj, view_obj = _photon(-d, beta_o)
    e_cam, _ = _photon(-d, beta_c)
    eta = e_cam / e_obj
    # The light's photon in the object frame: to-light vector and eta_L.
    eta_l, travel = _photon(np.tile(LIGHT.direction, (len(d), 1)), beta_o)
    to_light = -travel

    m = scene.objects[0].material
    normal = np.array([0.0, 0.0, 1.0])
    ndl = to_light @ normal
    diffuse = m.ambient + m.diffuse * np.maximum(ndl, 0.0)
    mirror = 2.0 * ndl[:, None] * normal - to_light
    lobe = np.maximum(np.einsum("ij,ij->i", mirror, view_obj), 0.0) ** m.shininess
    specular = np.where(ndl > 0, m.specular * lobe, 0.0)

    wl, cmf = spectra.cie_1931_2deg()
    lam_obj = eta[:, None] * wl[None, :]  # object-frame wavelength of what arrives at wl
    with np.errstate(under="ignore"):
        irradiance = (
            LIGHT.intensity
            * eta_l[:, None] ** 3
            * spectra.planck_radiance(eta_l[:, None] * lam_obj, LIGHT.temperature)
            / spectra.RADIANCE_UNIT
        )
        rho = spectra.surface_reflectance(lam_obj, m.temperature)
        radiance = (diffuse[:, None] * rho + specular[:, None]) * irradiance
        xyz = (eta[:, None] ** 5 * radiance) @ cmf  # 1-nm steps
    rgb = spectra.xyz_to_linear_srgb(xyz)
    return rgb.reshape(cam.height, cam.width, 3), inside.reshape(cam.height, cam.width)


@pytest.mark.parametrize("motion", list(MOTIONS), ids=list(MOTIONS))
@pytest.mark.parametrize("term", list(MATERIALS), ids=list(MATERIALS))
def test_lit_moving_face_matches_the_cpu_physics(gl, term, motion):
    scene = _scene(MATERIALS[term], *MOTIONS[motion])
    got = gl.render(scene).image.astype(np.float64)
    want, inside = expected_face_colours(scene)
    assert inside.sum() >= 20, "the face's interior must cover some pixels"
    scale = want[inside].max(axis=-1)
    assert scale.min() > 0.0
    err = np.abs(got[inside] - want[inside]).max(axis=-1) / scale
    assert err.max() < RTOL, f"{term}, {motion}: worst {err.max():.4f} of the brightest channel"
