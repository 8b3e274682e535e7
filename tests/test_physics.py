"""Physics core against the exact facts of PAPER.md §5."""

import numpy as np
import pytest

from terrell.physics.light import (
    aberration_cos,
    camera_frame_directions,
    doppler_factor,
    doppler_factor_from_angle,
    doppler_factor_seen,
    past_null_vector,
    world_direction_seen,
)
from terrell.physics.lorentz import boost, boost_matrix, lorentz_factor, one_minus_beta_squared
from terrell.physics.projection import (
    FrameCamera,
    clip_to_pixels,
    edge_tessellation_factor,
    outside_view,
    outside_view_caps,
    project_points,
    seen_half_space_cap,
    triangle_tessellation_factors,
)
from terrell.physics.worldlines import (
    CallableMotion,
    KeyframedMotion,
    KeyframedOrientation,
    Orientation,
    UniformMotion,
)

METRIC = np.diag([1.0, -1.0, -1.0, -1.0])


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _apparent_angle_deg(theta_deg, beta):
    """Angle from the motion at which a source at theta (world frame) appears, via eq 4-5."""
    th = np.radians(theta_deg)
    q = np.array([[np.cos(th), np.sin(th), 0.0]]) * 7.0
    Q, _ = camera_frame_directions(q, np.array([beta, 0.0, 0.0]))
    return np.degrees(np.arccos(Q[0, 0] / np.linalg.norm(Q[0])))


@pytest.mark.parametrize("beta, expected", [(0.9, 25.84), (0.99, 8.11)])
def test_source_at_90_degrees_appears_where_aberration_puts_it(beta, expected):
    # PAPER.md §5: beta = 0.9 -> 25.84 deg, beta = 0.99 -> 8.11 deg (2 decimals given).
    assert _apparent_angle_deg(90.0, beta) == pytest.approx(expected, abs=0.005)
    assert np.degrees(np.arccos(aberration_cos(0.0, beta))) == pytest.approx(expected, abs=0.005)


@pytest.mark.parametrize("theta", [0.0, 10.0, 45.0, 90.0, 135.0, 170.0, 179.0])
@pytest.mark.parametrize("beta", [0.1, 0.5, 0.9, 0.99, 0.9999])
def test_boosted_null_ray_obeys_aberration_formula(theta, beta):
    got = np.cos(np.radians(_apparent_angle_deg(theta, beta)))
    want = aberration_cos(np.cos(np.radians(theta)), beta)
    assert got == pytest.approx(want, abs=1e-12)


def test_doppler_factor_ahead_and_behind_at_099():
    beta = np.array([0.0, 0.0, -0.99])
    ahead = np.array([[0.0, 0.0, -5.0]])
    behind = np.array([[0.0, 0.0, 5.0]])
    # PAPER.md §5: 14.107 ahead, 0.0709 behind.
    assert doppler_factor(ahead, beta)[0] == pytest.approx(14.107, abs=5e-4)
    assert doppler_factor(behind, beta)[0] == pytest.approx(0.0709, abs=5e-5)
    assert doppler_factor(ahead, beta)[0] * doppler_factor(behind, beta)[0] == pytest.approx(1.0)


@pytest.mark.parametrize("beta", [0.3, 0.9, 0.99, 0.9999])
def test_doppler_forms_agree(beta):
    th = np.linspace(0.0, np.pi, 50)
    q = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=1) * 3.0
    Q, eta = camera_frame_directions(q, np.array([beta, 0.0, 0.0]))
    np.testing.assert_allclose(eta, doppler_factor_from_angle(np.cos(th), beta), rtol=1e-12)
    cos_p = Q[:, 0] / np.linalg.norm(Q, axis=1)
    g = lorentz_factor(np.array([beta, 0, 0]))
    # eta = 1 / (gamma (1 - beta cos theta')) — checked away from the forward cancellation.
    mask = cos_p < 0.9
    np.testing.assert_allclose(eta[mask], 1.0 / (g * (1.0 - beta * cos_p[mask])), rtol=1e-9)


@pytest.mark.parametrize("beta", [[0.5, 0.0, 0.0], [0.3, -0.4, 0.5], [0.0, 0.0, -0.9999]])
def test_boost_inverse_and_metric(beta):
    beta = np.array(beta)
    m = boost_matrix(beta)
    np.testing.assert_allclose(m @ boost_matrix(-beta), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(m.T @ METRIC @ m, METRIC, atol=1e-7 * lorentz_factor(beta) ** 2)
    rng = np.random.default_rng(1)
    a = rng.normal(size=(20, 4))
    np.testing.assert_allclose(boost(a, beta), a @ m.T, rtol=1e-12, atol=1e-9)


def test_boost_sign_is_physical():
    # A clock at rest at the world origin runs at x' = -beta*gamma*t in the moving frame.
    beta = np.array([0.6, 0.0, 0.0])
    e = boost(np.array([1.0, 0.0, 0.0, 0.0]), beta)
    assert e[0] == pytest.approx(1.25)
    assert e[1] == pytest.approx(-0.75)


def test_stable_camera_frame_matches_matrix_boost_and_is_null():
    rng = np.random.default_rng(7)
    q = rng.normal(size=(200, 3)) * 10
    for beta in ([0.2, 0.1, 0.0], [0.0, -0.7, 0.6], [0.99, 0, 0]):
        beta = np.array(beta)
        Q, eta = camera_frame_directions(q, beta)
        Q4 = boost(past_null_vector(q), beta)
        np.testing.assert_allclose(Q, Q4[:, 1:], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(eta, Q4[:, 0] / past_null_vector(q)[:, 0], rtol=1e-10)
        np.testing.assert_allclose(np.linalg.norm(Q, axis=1), eta * np.linalg.norm(q, axis=1))


def test_beta_09999_stays_finite_and_accurate_behind():
    # Nearly directly behind the camera: the naive sums cancel; compare with 80-bit floats.
    beta = 0.9999
    eps = np.array([1e-1, 1e-3, 1e-6, 1e-9])
    q = np.stack([-np.ones_like(eps), eps, np.zeros_like(eps)], axis=1)
    Q, eta = camera_frame_directions(q, np.array([beta, 0.0, 0.0]))
    assert np.all(np.isfinite(Q)) and np.all(np.isfinite(eta))
    ld = np.longdouble
    b = ld(beta)
    g = 1 / np.sqrt((1 - b) * (1 + b))
    r = np.sqrt(ld(1) + eps.astype(ld) ** 2)
    q_par_ref = g * (ld(-1) + b * r)
    eta_ref = g * (r - b) / r
    np.testing.assert_allclose(Q[:, 0], q_par_ref.astype(float), rtol=1e-9)
    np.testing.assert_allclose(eta, eta_ref.astype(float), rtol=1e-12)
    assert one_minus_beta_squared(np.array([beta, 0, 0])) == pytest.approx(1.9999e-4, rel=1e-13)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _plane_fit(d):
    """Fit k·d = c to unit vectors d (n, 3); return (k, c, worst residual)."""
    a = np.hstack([d, -np.ones((len(d), 1))])
    _, _, vt = np.linalg.svd(a)
    k, c = vt[-1, :3], vt[-1, 3]
    s = np.linalg.norm(k)
    k, c = k / s, c / s
    return k, c, np.abs(d @ k - c).max()


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99, 0.9999])
def test_penrose_terrell_sphere_outline_is_a_circle(beta):
    centre = np.array([3.0, 4.0, -6.0])
    radius = 2.0
    dist = np.linalg.norm(centre)
    alpha = np.arcsin(radius / dist)
    c_hat = centre / dist
    e1 = _unit(np.cross(c_hat, [0.0, 1.0, 0.0]))
    e2 = np.cross(c_hat, e1)
    phi = np.linspace(0, 2 * np.pi, 90, endpoint=False)[:, None]
    silhouette = np.cos(alpha) * c_hat + np.sin(alpha) * (np.cos(phi) * e1 + np.sin(phi) * e2)
    Q, _ = camera_frame_directions(silhouette * dist, np.array([0.0, 0.0, -beta]) * 1.0)
    _, c, resid = _plane_fit(_unit(Q))
    assert resid < 1e-10
    assert 0 < abs(c) < 1  # a small circle, not a great circle


@pytest.mark.parametrize("beta", [0.3, 0.9, 0.99])
def test_penrose_terrell_on_axis_angular_radius(beta):
    alpha = np.radians(20.0)
    q = np.array([[np.sin(alpha), 0.0, -np.cos(alpha)]]) * 10.0  # silhouette of a sphere ahead
    Q, _ = camera_frame_directions(q, np.array([0.0, 0.0, -beta]))
    alpha_p = np.arccos(-Q[0, 2] / np.linalg.norm(Q[0]))
    want = 2 * np.arctan(np.sqrt((1 - beta) / (1 + beta)) * np.tan(alpha / 2))
    assert alpha_p == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("beta", [0.5, 0.99, 0.9999])
def test_straight_segment_is_seen_on_a_circle(beta):
    a, b = np.array([-3.0, 1.0, -2.0]), np.array([4.0, -0.5, -5.0])
    s = np.linspace(0, 1, 60)[:, None]
    Q, _ = camera_frame_directions(a + s * (b - a), np.array([0.6, 0.0, -0.6]) * beta / 0.8485)
    _, c, resid = _plane_fit(_unit(Q))
    assert resid < 1e-9
    assert abs(c) > 1e-3  # aberration turned the great circle into a small circle


def _fig3_camera(beta):
    return FrameCamera(
        position=np.zeros(3),
        velocity=np.array([beta, 0.0, 0.0]),
        forward=np.array([0.0, 0.0, -1.0]),
        up=np.array([0.0, 1.0, 0.0]),
        fov_y=60.0,
        width=400,
        height=300,
    )


def test_tessellation_factors_grow_with_beta_and_outline_needs_fewer():
    tri = np.array([[[-1.0, -0.8, -3.0], [1.0, -0.8, -3.0], [0.0, 0.93, -3.0]]])
    adaptive = [triangle_tessellation_factors(tri, _fig3_camera(b))[0] for b in (0, 0.33, 0.66)]
    outline = [
        triangle_tessellation_factors(tri, _fig3_camera(b), "outline")[0] for b in (0, 0.33, 0.66)
    ]
    assert np.all(adaptive[0] == 1)
    totals = [f[:3].sum() for f in adaptive]
    assert totals[0] < totals[1] < totals[2]
    assert all(o[:3].sum() <= a[:3].sum() for o, a in zip(outline, adaptive, strict=True))
    assert outline[2][:3].sum() < adaptive[2][:3].sum()


@pytest.mark.parametrize("b", [0.0, 0.5, 0.99, 0.9999])
def test_doppler_factor_from_the_seen_direction_equals_eq5(b):
    # The fragment stage takes eta from the pixel's camera-frame direction D; eq 5 from the
    # world-frame position q. Both must agree for the same ray, ahead, aside and behind.
    rng = np.random.default_rng(3)
    q = rng.normal(size=(200, 3)) * 5.0
    q[:3] = [[10.0, 0.0, 0.0], [0.0, 3.0, 0.0], [-4.0, 1e-3, 0.0]]
    beta = np.array([b, 0.0, 0.0]) if b else np.zeros(3)
    Q, eta = camera_frame_directions(q, beta)
    D = Q / np.linalg.norm(Q, axis=1, keepdims=True)
    np.testing.assert_allclose(doppler_factor_seen(D, beta), eta, rtol=1e-12)
    if b == 0.99:
        assert doppler_factor_seen(np.array([[1.0, 0.0, 0.0]]), beta)[0] == pytest.approx(
            np.sqrt(1.99 / 0.01), rel=1e-12
        )


@pytest.mark.parametrize("b", [0.0, 0.5, 0.99, 0.9999])
def test_world_direction_seen_inverts_the_aberration(b):
    # The deferred pass finds the world-frame direction of a pixel's light from its
    # camera-frame direction: it must give back q's direction for every ray, and at the
    # angles of PAPER.md §5 (aberration_cos: cos θ' = (cos θ + β)/(1 + β cos θ)).
    rng = np.random.default_rng(4)
    q = rng.normal(size=(200, 3)) * 5.0
    q[:3] = [[10.0, 0.0, 0.0], [0.0, 3.0, 0.0], [-4.0, 1e-3, 0.0]]
    beta = np.array([0.0, b, 0.0]) if b else np.zeros(3)
    Q, _ = camera_frame_directions(q, beta)
    D = Q / np.linalg.norm(Q, axis=1, keepdims=True)
    want = q / np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(world_direction_seen(D, beta), want, atol=1e-10)
    cos_world = np.linspace(-1.0, 1.0, 11)
    sin_seen = np.sqrt(1.0 - aberration_cos(cos_world, b) ** 2)
    seen = np.stack([sin_seen, aberration_cos(cos_world, b), np.zeros(11)], axis=1)
    got = world_direction_seen(seen, np.array([0.0, b, 0.0]))
    np.testing.assert_allclose(got[:, 1], cos_world, atol=1e-9)


def test_eq10_counts_only_the_slide_the_rasterizer_does_not_draw():
    # A long floor edge seen at a grazing angle: perspective foreshortening moves the projected
    # midpoint S far from the screen midpoint, but at beta = 0 the straight, perspective-
    # correctly interpolated edge is exact, so eq 10 measured against the drawn midpoint gives
    # 1; the paper's screen midpoint gives more. At 0.9c the edge is curved and both subdivide.
    ends = np.array([[-1.0, -1.0, -2.0], [1.0, -1.0, -30.0]])
    mid = ends.mean(axis=0, keepdims=True)
    tri = np.array([[ends[0], ends[1], [0.0, -1.0, -2.0]]])
    for beta, want_one in ((0.0, True), (0.9, False)):
        cam = _fig3_camera(beta)
        clip, _ = project_points(np.vstack([ends, mid]), cam)
        px = clip_to_pixels(clip, cam.width, cam.height)
        drawn = clip_to_pixels(0.5 * (clip[:1] + clip[1:2]), cam.width, cam.height)
        paper = edge_tessellation_factor(px[:1], px[2:], px[1:2])
        ours = edge_tessellation_factor(px[:1], px[2:], px[1:2], s_drawn=drawn)
        assert paper[0] > 1
        assert (ours[0] == 1) == want_one
        # the triangle routine uses the drawn midpoint: edge 2 joins corners 0 and 1 (at 0.9c
        # aberration shows the triangle beside the view, hence no view culling)
        factors = triangle_tessellation_factors(tri, cam, view_margin_px=None)
        assert factors[0, 2] == ours[0]


def _camera_looking(beta, forward, width=320, height=180, fov_y=60.0):
    f = np.asarray(forward, dtype=np.float64) / np.linalg.norm(forward)
    u = np.cross(np.cross(f, [0.0, 1.0, 0.0]), f)
    return FrameCamera(
        position=np.array([0.3, -0.2, 0.1]),
        velocity=np.array([beta, 0.0, 0.0]),
        forward=f,
        up=u / np.linalg.norm(u),
        fov_y=fov_y,
        width=width,
        height=height,
    )


@pytest.mark.parametrize("beta", [0.0, 0.6, 0.99, 0.9999])
def test_seen_half_space_cap_is_the_aberrated_half_space(beta):
    # Directions d (world frame) with k.d > c are exactly those the camera sees with Q.N > 0.
    cam = _camera_looking(beta, (0.5, -0.3, -1.0))
    rng = np.random.default_rng(1)
    normal = np.array([0.4, 0.8, -0.2])
    k, c = seen_half_space_cap(cam, normal)
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # half of them spread evenly over the camera's sky (near c the world's are not)
    d[::2] = world_direction_seen(d[::2], cam.velocity)
    Q, _ = camera_frame_directions(d * 3.0, cam.velocity)
    Q /= np.linalg.norm(Q, axis=1, keepdims=True)
    margin = np.abs(Q @ normal) / np.linalg.norm(normal) > 1e-6  # off the boundary
    np.testing.assert_array_equal((d @ k > c)[margin], (Q @ normal > 0)[margin])
    assert 0.2 < np.mean(d @ k > c) < 0.8


def test_seen_half_space_cap_in_an_objects_rest_frame():
    # The same half space in the rest frame of an object moving at 0.95c: a direction there
    # (a past null separation boosted by the object's velocity) is in the cap exactly when
    # the camera sees it with Q.N > 0.
    cam = _camera_looking(0.6, (0.5, -0.3, -1.0))
    velocity = np.array([-0.5, 0.8, 0.1]) * 0.95 / np.linalg.norm([-0.5, 0.8, 0.1])
    normal = np.array([-0.3, 0.2, 0.9])
    k, c = seen_half_space_cap(cam, normal, velocity)
    rng = np.random.default_rng(4)
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[::2] = world_direction_seen(d[::2], cam.velocity)
    null = np.concatenate([-np.ones((len(d), 1)), d], axis=1)  # world frame, towards the past
    rest = boost(null, velocity)[:, 1:]
    rest /= np.linalg.norm(rest, axis=1, keepdims=True)
    Q, _ = camera_frame_directions(d, cam.velocity)
    Q /= np.linalg.norm(Q, axis=1, keepdims=True)
    off_boundary = np.abs(Q @ normal) / np.linalg.norm(normal) > 1e-6
    np.testing.assert_array_equal((rest @ k > c)[off_boundary], (Q @ normal > 0)[off_boundary])
    assert 0.2 < np.mean(rest @ k > c) < 0.8


@pytest.mark.parametrize("beta", [0.0, 0.9, 0.99])
def test_outside_view_culls_only_triangles_that_show_nothing_in_the_view(beta):
    # Random small triangles around the camera: every point of a culled triangle (dense
    # barycentric samples, projected by eq 3-7) lies behind the camera or beyond the image
    # widened by the margin; and most triangles that show nothing are found.
    cam = _camera_looking(beta, (0.6, -0.4, -0.7))
    margin = 4.0
    rng = np.random.default_rng(2)
    m = 3000
    centres = rng.normal(size=(m, 3)) * 6.0
    sizes = rng.uniform(0.2, 4.0, size=(m, 1, 1))  # long edges too, whose arcs bulge
    corners = centres[:, None, :] + rng.normal(size=(m, 3, 3)) * sizes
    rel = corners - cam.position
    dirs = rel / np.linalg.norm(rel, axis=2, keepdims=True)
    culled = outside_view(dirs, outside_view_caps(cam, margin))
    weights = rng.dirichlet([1.0, 1.0, 1.0], size=200)
    weights = np.vstack([weights, np.eye(3), [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]]])
    points = np.einsum("bk,tkx->tbx", weights, corners).reshape(-1, 3)
    clip, _ = project_points(points, cam)
    front = clip[:, 3] > 0.0
    px = np.full((len(points), 2), np.inf)
    px[front] = clip_to_pixels(clip[front], cam.width, cam.height)
    in_view = (
        (np.abs(px[:, 0] - cam.width / 2) < cam.width / 2 + margin)
        & (np.abs(px[:, 1] - cam.height / 2) < cam.height / 2 + margin)
    ).reshape(m, -1)
    assert not in_view[culled].any()
    shows_nothing = ~in_view.any(axis=1)
    assert culled.sum() > 0.8 * shows_nothing.sum() > 0
    assert 0.05 < culled.mean() < 0.95


def test_uniform_and_keyframed_motion():
    u = UniformMotion([1.0, 2.0, 3.0], [0.5, 0.0, 0.0])
    np.testing.assert_allclose(u.position(2.0), [2.0, 2.0, 3.0])
    k = KeyframedMotion([0.0, 1.0, 3.0], [[0, 0, 0], [0.5, 0, 0], [0.5, 0.5, 0]])
    # C1: velocity continuous across keyframes, position hits keyframes.
    np.testing.assert_allclose(k.position(1.0), [0.5, 0, 0])
    np.testing.assert_allclose(k.velocity(1.0 - 1e-9), k.velocity(1.0 + 1e-9), atol=1e-7)
    h = 1e-6
    np.testing.assert_allclose(
        (k.position(2.0 + h) - k.position(2.0 - h)) / (2 * h), k.velocity(2.0), atol=1e-6
    )
    with pytest.raises(ValueError, match="speed"):
        KeyframedMotion([0.0, 1.0], [[0, 0, 0], [2.0, 0, 0]])
    c = CallableMotion(lambda t: [np.sin(t) * 0.5, 0.0, 0.0])
    assert c.velocity(0.0)[0] == pytest.approx(0.5, rel=1e-8)


def test_orientation_validation_and_keyframes():
    with pytest.raises(ValueError, match="zero"):
        Orientation([0, 0, 0], [0, 1, 0])
    with pytest.raises(ValueError, match="parallel"):
        Orientation([0, 1, 0], [0, 2, 0])
    o = KeyframedOrientation([0.0, 1.0], [[0, 0, -1], [1, 0, 0]], [[0, 1, 0], [0, 1, 0]])
    np.testing.assert_allclose(o.forward(0.0), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(o.forward(1.0), [1, 0, 0], atol=1e-12)
    half = o.forward(0.5)
    np.testing.assert_allclose(half, _unit(np.array([1.0, 0.0, -1.0])), atol=1e-12)
