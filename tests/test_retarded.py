"""Retarded times (PAPER.md §4 eq 14-15, §5), the GPU motion table and the paper's experiment."""

import csv

import numpy as np
import pytest

from terrell.experiments.retarded_time import cube_corners, format_summary, run_experiment
from terrell.physics.motion import (
    CircularOrbit,
    ConstantSpin,
    FixedOrientation,
    HyperbolicMotion,
    UniformVelocity,
    vertex_positions,
)
from terrell.physics.retarded import (
    INITIAL_GUESSES,
    SOLVERS,
    MotionTable,
    initial_guess,
    retarded_time_fixed_point,
    retarded_time_newton,
    retarded_time_uniform,
    retarded_time_window,
    solve_retarded_times,
    tabulate_motion,
)


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


CUBE = cube_corners(2.0)
ORIGIN = np.zeros(3)


def _straight(p, u):
    """Worldline and velocity callables of h(t) = p + u t."""
    p = np.asarray(p, dtype=float)
    u = np.asarray(u, dtype=float)
    return (lambda t: p + t[:, None] * u), (lambda t: np.broadcast_to(u, (t.size, 3)))


def _residual(h, f, t_hat, t):
    return t_hat - t - np.linalg.norm(f - h(t), axis=-1)


def _passing_cube(beta, distance=5.0):
    return UniformVelocity((0.0, 0.0, -distance), (beta, 0.0, 0.0)), FixedOrientation()


# --------------------------------------------------------------------------------------------
# Closed form
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99, 0.999999])
def test_closed_form_lies_on_the_past_light_cone(beta):
    rng = np.random.default_rng(7)
    p = rng.normal(size=(200, 3)) * 10.0
    d = rng.normal(size=(200, 3))
    u = beta * d / np.linalg.norm(d, axis=1, keepdims=True)
    f = np.array([0.5, -1.0, 2.0])
    t_hat = 3.0
    t = retarded_time_uniform(p, u, f, t_hat)
    dist = np.linalg.norm(f - (p + t[:, None] * u), axis=1)
    assert np.all(t <= t_hat)
    # Both sides agree to rounding of the (possibly huge) emission distance.
    np.testing.assert_allclose(t_hat - t, dist, rtol=1e-13)


def test_closed_form_edge_cases():
    # Vertex at the camera now: emitted now. At rest: t = t_hat - distance.
    assert retarded_time_uniform([1.0, 0.0, 0.0], [0.5, 0, 0], [1.5, 0.0, 0.0], 1.0)[0] == 1.0
    assert retarded_time_uniform([0.0, 3.0, 4.0], [0.0, 0, 0], ORIGIN, 2.0)[0] == -3.0
    # Head-on approach along the line of sight: tau = d / (1 - u), d = 1, u = 0.99 -> 100.
    t = retarded_time_uniform([1.0, 0.0, 0.0], [-0.99, 0.0, 0.0], ORIGIN, 0.0)
    assert t[0] == pytest.approx(-100.0, rel=1e-13)
    # Receding: tau = d / (1 + u).
    t = retarded_time_uniform([1.0, 0.0, 0.0], [0.99, 0.0, 0.0], ORIGIN, 0.0)
    assert t[0] == pytest.approx(-1.0 / 1.99, rel=1e-15)


# --------------------------------------------------------------------------------------------
# Iterative solvers against the closed form
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
@pytest.mark.parametrize("solver", ["fixed-point", "newton"])
def test_iterative_solvers_match_closed_form(beta, solver):
    motion, spin = _passing_cube(beta)
    for t_hat in (-10.0, -2.0, 0.0, 3.0, 10.0):
        truth = solve_retarded_times(CUBE, motion, spin, ORIGIN, t_hat, "closed-form")
        # The fixed point stops with an error of about delta * rho / (1 - rho), rho <= beta.
        sol = solve_retarded_times(
            CUBE, motion, spin, ORIGIN, t_hat, solver, delta=1e-9, max_iterations=100_000
        )
        assert sol.converged.all()
        np.testing.assert_allclose(sol.time, truth.time, rtol=0, atol=1e-6)


def test_every_solver_converges_at_099c():
    beta = 0.99
    motion, spin = _passing_cube(beta)
    t_hats = np.linspace(-10.0, 10.0, 6)
    for t_hat in t_hats:
        for solver in SOLVERS:
            cap = 100_000 if solver == "fixed-point" else None
            sol = solve_retarded_times(
                CUBE, motion, spin, ORIGIN, t_hat, solver, max_iterations=cap
            )
            assert sol.converged.all(), (solver, t_hat)
            assert np.all(sol.time <= t_hat)
    # With the paper's cap of 1000, the fixed point from guess (1) fails for vertices that come
    # from far away: head-on at distance d it needs about ln(delta / (100 d)) / ln(0.99)
    # iterations (ratio 0.99, and it stops 100 times too early): 917 for d = 1, 1078 for d = 5.
    for d, expect_converged in ((1.0, True), (5.0, False)):
        h, _ = _straight([d, 0.0, 0.0], [-beta, 0.0, 0.0])
        sol = retarded_time_fixed_point(h, ORIGIN, 0.0, 0.0)
        assert bool(sol.converged[0]) is expect_converged
    # Newton converges on the same vertices in two iterations (F is linear there).
    h, dh = _straight([5.0, 0.0, 0.0], [-beta, 0.0, 0.0])
    sol = retarded_time_newton(h, dh, ORIGIN, 0.0, 0.0)
    assert sol.converged[0] and sol.iterations[0] == 2


def test_newton_iterations_from_guess_1_stay_small_at_099c():
    # Random geometries at 0.99c over four decades of distance. F is convex (the distance to a
    # straight worldline is convex), so Newton from t_hat decreases monotonically; F is a
    # hyperbola with asymptotic slopes 1 -/+ |u|cos, the first step lands near the crossing of
    # its asymptotes, then convergence is quadratic: measured at most 8 iterations for
    # delta = 1e-4 (9 appear only beyond distances of ~1e4).
    rng = np.random.default_rng(3)
    for scale in (1.0, 10.0, 100.0, 1000.0):
        p = rng.normal(size=(3000, 3)) * scale
        d = rng.normal(size=(3000, 3))
        u = 0.99 * d / np.linalg.norm(d, axis=1, keepdims=True)
        h = lambda t, p=p, u=u: p + t[:, None] * u  # noqa: E731
        sol = retarded_time_newton(h, lambda t, u=u: u, ORIGIN, 0.0, 0.0)
        assert sol.converged.all()
        assert sol.iterations.max() <= 8
        truth = retarded_time_uniform(p, u, ORIGIN, 0.0)
        assert np.abs(sol.time - truth).max() < 1e-6


def test_newton_from_t_hat_is_monotone_for_uniform_motion():
    h, dh = _straight([-30.0, 2.0, -5.0], [0.99, 0.0, 0.0])
    times = [
        retarded_time_newton(h, dh, ORIGIN, 0.0, 0.0, max_iterations=k).time[0] for k in range(1, 8)
    ]
    truth = retarded_time_uniform([-30.0, 2.0, -5.0], [0.99, 0.0, 0.0], ORIGIN, 0.0)[0]
    assert np.all(np.diff(times) <= 0.0)
    assert np.all(np.asarray(times) >= truth - 1e-12)


def test_newton_safeguards():
    # Far below the root, above t_hat, and on a non-convex (accelerating, spinning) worldline.
    h, dh = _straight([3.0, 1.0, 0.0], [-0.9, 0.0, 0.0])
    truth = retarded_time_uniform([3.0, 1.0, 0.0], [-0.9, 0.0, 0.0], ORIGIN, 0.0)[0]
    for t0 in (-1e6, -50.0, 0.0, 5.0, 1e6):
        sol = retarded_time_newton(h, dh, ORIGIN, 0.0, t0, delta=1e-12)
        assert sol.converged[0] and sol.time[0] == pytest.approx(truth, abs=1e-10)
    motion = HyperbolicMotion((-8.0, 0.0, -2.0), (0.0, 0.0, 0.0), (0.6, 0.0, 0.0))
    spin = ConstantSpin((0, 1, 0), 1.0)
    for t_hat in (0.0, 5.0, 15.0):
        for t0 in (t_hat, t_hat - 40.0):
            sol = solve_retarded_times(
                CUBE, motion, spin, ORIGIN, t_hat, "newton", t0=t0, delta=1e-12
            )
            assert sol.converged.all() and np.all(sol.time <= t_hat)
            h = lambda t: vertex_positions(CUBE, t, motion, spin)  # noqa: E731
            assert np.abs(_residual(h, ORIGIN, t_hat, sol.time)).max() < 1e-10


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
def test_fixed_point_converges_linearly_with_ratio_speed(beta, sign):
    # Radial motion: T(t) = t_hat - |f - h(t)| has slope +beta (approaching) or -beta
    # (receding), so each error is exactly +-beta times the previous one.
    p = np.array([4.0, 0.0, 0.0])
    u = np.array([-sign * beta, 0.0, 0.0])
    h, _ = _straight(p, u)
    truth = retarded_time_uniform(p, u, ORIGIN, 0.0)[0]
    errs = [
        retarded_time_fixed_point(h, ORIGIN, 0.0, 0.0, 0.0, k).time[0] - truth for k in range(1, 9)
    ]
    ratios = np.asarray(errs[1:]) / np.asarray(errs[:-1])
    np.testing.assert_allclose(ratios, sign * beta, rtol=1e-6)
    # Oblique: the ratio tends to T'(t*) = e . u, e the unit vector from the camera to h(t*).
    p = np.array([-6.0, 3.0, 0.0])
    u = np.array([beta, 0.0, 0.0])
    h, _ = _straight(p, u)
    truth = retarded_time_uniform(p, u, ORIGIN, 0.0)[0]
    e = -(p + truth * u) / np.linalg.norm(p + truth * u)
    errs = [
        retarded_time_fixed_point(h, ORIGIN, 0.0, 0.0, 0.0, k).time[0] - truth
        for k in range(20, 23)
    ]
    assert errs[2] / errs[1] == pytest.approx(e @ u, rel=1e-3)
    assert abs(e @ u) <= beta


# --------------------------------------------------------------------------------------------
# Initial guesses and the convenience solver
# --------------------------------------------------------------------------------------------


def test_initial_guesses():
    prev, before = np.array([-5.0, -7.0]), np.array([-6.0, -9.0])
    np.testing.assert_array_equal(initial_guess("current", 2.0, prev), [2.0, 2.0])
    np.testing.assert_array_equal(initial_guess("current", 2.0, n=3), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(initial_guess("previous", 2.0, prev, before), prev)
    np.testing.assert_array_equal(initial_guess("previous", 2.0), 2.0)
    # Extrapolation in camera time: frames at 1.0 and 0.5, now 2.0 -> two steps ahead.
    got = initial_guess("extrapolate", 2.0, prev, before, 1.0, 0.5)
    np.testing.assert_allclose(got, prev + 2.0 * (prev - before))
    # Equal spacing assumed without frame times; fallback to (2) then (1).
    np.testing.assert_allclose(initial_guess("extrapolate", 2.0, prev, before), 2 * prev - before)
    np.testing.assert_array_equal(initial_guess("extrapolate", 2.0, prev), prev)
    np.testing.assert_array_equal(initial_guess("extrapolate", 2.0, n=2), [2.0, 2.0])
    # Never after t_hat.
    np.testing.assert_array_equal(initial_guess("extrapolate", 0.0, [-0.1], [-0.5]), [0.0])
    with pytest.raises(ValueError):
        initial_guess("best", 0.0)
    assert INITIAL_GUESSES == ("current", "previous", "extrapolate")


def test_closed_form_only_for_straight_worldlines():
    orbit = CircularOrbit((0.0, 0.0, -10.0), 3.0, 0.5)
    with pytest.raises(ValueError):
        solve_retarded_times(CUBE, orbit, FixedOrientation(), ORIGIN, 0.0, "closed-form")
    uniform = UniformVelocity((0.0, 0.0, -10.0), (0.5, 0.0, 0.0))
    with pytest.raises(ValueError):
        solve_retarded_times(
            CUBE, uniform, ConstantSpin((0, 1, 0), 1.0), ORIGIN, 0.0, "closed-form"
        )
    with pytest.raises(ValueError):
        solve_retarded_times(CUBE, uniform, FixedOrientation(), ORIGIN, 0.0, "bisection")
    sol = solve_retarded_times(
        CUBE, uniform, ConstantSpin((0, 1, 0), 0.0), ORIGIN, 0.0, "closed-form"
    )
    assert sol.converged.all() and np.all(sol.iterations == 0)


def test_orbit_with_spin_solutions_lie_on_the_light_cone():
    motion, spin, _ = CASES["orbit 0.9c"]
    h = lambda t: vertex_positions(CUBE, t, motion, spin)  # noqa: E731
    for solver in ("newton", "fixed-point"):
        sol = solve_retarded_times(CUBE, motion, spin, ORIGIN, 3.0, solver, delta=1e-11)
        assert sol.converged.all()
        assert np.abs(_residual(h, ORIGIN, 3.0, sol.time)).max() < 1e-9


# --------------------------------------------------------------------------------------------
# Window and table
# --------------------------------------------------------------------------------------------

RHO = float(np.linalg.norm(CUBE, axis=1).max())
CASES = {
    # Sane inputs for eq 13: every vertex stays below c (0.945c and 0.918c at most). At orbit
    # radius 5 instead of 20 the corners of the turning cube would need 1.08c.
    "orbit 0.9c": (
        CircularOrbit((0.0, 0.0, -30.0), 20.0, 0.9),
        ConstantSpin((0, 1, 0), 0.9 / 20.0 / np.sqrt(1 - 0.81)),  # turns once per orbit
        0.0,
    ),
    "hyperbolic": (
        HyperbolicMotion((-20.0, 0.0, -5.0), (0.0, 0.0, 0.0), (0.1, 0.0, 0.0)),
        ConstantSpin((0, 0, 1), 0.2),
        15.0,
    ),
    "approaching 0.99c": (_passing_cube(0.99)[0], FixedOrientation(), -10.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_window_holds_every_emission_time(name):
    motion, spin, t_hat = CASES[name]
    t_start, t_end = retarded_time_window(motion, spin, RHO, ORIGIN, t_hat, margin=0.0)
    assert t_end == t_hat
    # Points all over the bounding sphere, not only the cube's corners.
    rng = np.random.default_rng(5)
    d = rng.normal(size=(500, 3))
    P = np.vstack([CUBE, RHO * d / np.linalg.norm(d, axis=1, keepdims=True)])
    sol = solve_retarded_times(P, motion, spin, ORIGIN, t_hat, "newton", delta=1e-12)
    assert sol.converged.all()
    assert sol.time.min() >= t_start - 1e-9 and sol.time.max() <= t_hat
    # The bound ignores the contraction, so it is loose by at most rho (1 - 1/gamma)/(1 - v):
    # a few percent of the window here, 150 of 1164 for the 0.99c approach.
    v = np.linalg.norm(motion.velocity(np.linspace(t_start, t_hat, 101)), axis=1).max()
    slack = sol.time.min() - t_start
    assert slack <= RHO * (1.0 - np.sqrt(1.0 - v * v)) / (1.0 - v) + 1e-6
    if name != "approaching 0.99c":
        assert slack < 0.03 * (t_hat - t_start)
    if name == "approaching 0.99c":
        # Padding the origin's retarded time by the light-crossing time 2 rho is not enough.
        origin = solve_retarded_times(
            np.zeros((1, 3)), motion, spin, ORIGIN, t_hat, "newton", delta=1e-12
        ).time[0]
        assert sol.time.min() < origin - 2 * RHO - 15.0


@pytest.mark.parametrize("name", ["orbit 0.9c", "hyperbolic"])
def test_table_interpolation_error(name):
    """Measured errors of a 1024-sample table over the window (stated in docs/retarded-time.md).

    Measured (max over 100,001 times; window 20.6 and 21.0 long, step 0.020 and 0.021):
    orbit 0.9c: position 3.9e-14, velocity 9.2e-8 (linear), proper time 3.6e-15, rotation
    3.0e-12 (nlerp), vertex position 1.9e-7, retarded time 9.6e-8; hyperbolic: 1.4e-12,
    4.5e-7, 9.0e-13, 2.8e-10, 3.6e-7, 2.1e-7. With the Hermite derivative for the velocity:
    velocity 5.6e-12 / 2.1e-10, vertex position 6.9e-12 / 3.5e-10, retarded time 1.7e-12 /
    1.9e-10. The asserted bounds leave a factor of 3 to 5.
    """
    bounds = {
        "orbit 0.9c": dict(
            pos=2e-13,
            vel=3e-7,
            tau=2e-14,
            rot=1e-11,
            h=6e-7,
            ret=3e-7,
            h_hermite=3e-11,
            ret_hermite=1e-11,
        ),
        "hyperbolic": dict(
            pos=5e-12,
            vel=1.5e-6,
            tau=3e-12,
            rot=1e-9,
            h=1.2e-6,
            ret=7e-7,
            h_hermite=1.2e-9,
            ret_hermite=7e-10,
        ),
    }[name]
    motion, spin, t_hat = CASES[name]
    t0, t1 = retarded_time_window(motion, spin, RHO, ORIGIN, t_hat)
    tab = tabulate_motion(motion, spin, t0, t1, 1024)
    assert isinstance(tab, MotionTable) and tab.times.size == 1024
    t = np.linspace(t0, t1, 100_001)
    tau = motion.proper_time(t)
    assert np.abs(tab.position_at(t) - motion.position(t)).max() < bounds["pos"]
    assert np.abs(tab.velocity_at(t) - motion.velocity(t)).max() < bounds["vel"]
    assert np.abs(tab.proper_time_at(t) - tau).max() < bounds["tau"]
    assert np.abs(tab.rotation_at(t) - spin.rotation(tau)).max() < bounds["rot"]
    # Exact at the samples (Hermite through exact values and slopes).
    np.testing.assert_allclose(tab.position_at(tab.times), motion.position(tab.times), atol=1e-13)
    P = np.tile(CUBE, (4000, 1))
    tv = np.linspace(t0, t1, P.shape[0])
    exact = vertex_positions(P, tv, motion, spin)
    assert np.abs(tab.vertex_positions(P, tv) - exact).max() < bounds["h"]
    truth = solve_retarded_times(CUBE, motion, spin, ORIGIN, t_hat, "newton", delta=1e-12).time
    for kind, hkey, rkey in (("linear", "h", "ret"), ("hermite", "h_hermite", "ret_hermite")):
        tab = tabulate_motion(motion, spin, t0, t1, 1024, velocity_interpolation=kind)
        assert np.abs(tab.vertex_positions(P, tv) - exact).max() < bounds[hkey]
        sol = retarded_time_newton(
            lambda t, tab=tab: tab.vertex_positions(CUBE, t),
            lambda t, tab=tab: tab.vertex_velocities(CUBE, t),
            ORIGIN,
            t_hat,
            np.full(8, t_hat),
            delta=1e-12,
        )
        assert sol.converged.all()
        assert np.abs(sol.time - truth).max() < bounds[rkey]


def test_table_extrapolates_uniformly_outside():
    motion, spin, _ = CASES["orbit 0.9c"]
    tab = tabulate_motion(motion, spin, -2.0, 2.0, 64, quaternion_interpolation="slerp")
    v_end = motion.velocity(2.0)
    np.testing.assert_allclose(tab.position_at(3.0), motion.position(2.0) + v_end, atol=1e-14)
    np.testing.assert_allclose(
        tab.velocity_at(np.array([3.0, -9.0])), [v_end, motion.velocity(-2.0)], atol=1e-15
    )
    np.testing.assert_allclose(
        tab.rotation_at(5.0), spin.rotation(motion.proper_time(2.0)), atol=1e-14
    )
    np.testing.assert_array_equal(tab.acceleration_at(5.0), np.zeros(3))
    assert tab.proper_time_at(3.0) == pytest.approx(motion.proper_time(3.0), rel=1e-14)
    # Quaternion signs are aligned for the short path.
    assert np.all(np.einsum("ij,ij->i", tab.quaternion[1:], tab.quaternion[:-1]) >= 0.0)
    with pytest.raises(ValueError):
        tabulate_motion(motion, spin, 1.0, 1.0, 64)


# --------------------------------------------------------------------------------------------
# The experiment of the paper's figures 11 and 12
# --------------------------------------------------------------------------------------------


def test_experiment_reproduces_the_papers_conclusion(tmp_path):
    summary = run_experiment(tmp_path, betas=(0.5, 0.99), duration=20.0, fps=30.0)
    res = summary["results"]
    for beta in (0.5, 0.99):
        for solver in ("fixed-point", "newton"):
            cur = res[beta][f"{solver}/current"]["mean_iterations"]
            prev = res[beta][f"{solver}/previous"]["mean_iterations"]
            ext = res[beta][f"{solver}/extrapolate"]["mean_iterations"]
            # The paper: guess (3) was best.
            assert ext < prev < cur, (beta, solver, cur, prev, ext)
        for guess in INITIAL_GUESSES:
            newton = res[beta][f"newton/{guess}"]
            assert newton["unconverged"] == 0 and newton["max_abs_error"] < 1e-8
    # Measured: fixed point 9.66 / 6.00 / 1.07 at 0.5c and 494.6 / 292.7 / 19.0 at 0.99c.
    assert (
        res[0.99]["fixed-point/extrapolate"]["mean_iterations"]
        < 0.1 * res[0.99]["fixed-point/current"]["mean_iterations"]
    )
    # The converged fixed point is only good to delta * rho / (1 - rho) ~ 1e-2 at 0.99c.
    assert 1e-3 < res[0.99]["fixed-point/current"]["max_abs_error_converged"] < 1.1e-2
    rows = list(csv.DictReader(open(summary["csv"])))
    assert len(rows) == 601 * 2 * 6
    assert {r["guess"] for r in rows} == set(INITIAL_GUESSES)
    from PIL import Image

    with Image.open(summary["plot"]) as img:
        assert img.size[0] > 800 and img.size[1] > 600
    text = format_summary(summary)
    assert "extrapolate" in text and "0.99" in text
