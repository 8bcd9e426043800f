"""Scan matching recovers known rigid motions within stated tolerances and degrades gracefully with noise."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.runtime.scanmatch import MapModel, Scan, compose, invert, match_scans, match_to_map, rigid_align
from gnc.runtime.world import World, paper_world, polygon_segments

BEAMS = 90
INC = 2.0 * math.pi / BEAMS


def _scan(world: World, pose: np.ndarray, sigma: float, rng: np.random.Generator) -> Scan:
    r = world.cast_fan(pose[:2], pose[2] - math.pi, INC, BEAMS, 10.0)
    return Scan(-math.pi, INC, r + sigma * rng.standard_normal(BEAMS))


def _route_poses(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    out = []
    for k in range(n):
        leg = k % 3
        if leg == 0:
            out.append(np.array([rng.uniform(0, 6), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)]))
        elif leg == 1:
            out.append(np.array([6 + rng.uniform(-0.2, 0.2), rng.uniform(0, 4), rng.uniform(1.0, 2.1)]))
        else:
            out.append(np.array([6 + rng.uniform(-0.3, 0.3), rng.uniform(-4, 0), rng.uniform(-2.1, -1.0)]))
    return out


@settings(max_examples=50, deadline=None)
@given(theta=st.floats(-3.0, 3.0), tx=st.floats(-5, 5), ty=st.floats(-5, 5), seed=st.integers(0, 2**31))
def test_rigid_align_recovers_an_exact_motion(theta, tx, ty, seed):
    p = np.random.default_rng(seed).uniform(-3, 3, (20, 2))
    c, s = math.cos(theta), math.sin(theta)
    q = p @ np.array([[c, -s], [s, c]]).T + [tx, ty]
    th, t = rigid_align(p, q)
    assert math.remainder(th - theta, math.tau) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(t, [tx, ty], atol=1e-9)


def test_compose_and_invert_are_inverse():
    a = np.array([1.0, -2.0, 0.7])
    b = np.array([0.3, 0.4, -2.5])
    np.testing.assert_allclose(compose(a, invert(a)), 0.0, atol=1e-12)
    np.testing.assert_allclose(compose(invert(a), compose(a, b)), b, atol=1e-12)


def test_map_model_closest_agrees_with_brute_force():
    w = paper_world()
    m = w.map_model()
    q = np.random.default_rng(0).uniform([-2, -6], [8, 6], (4000, 2))
    _, normal, dist = m.closest(q)
    exact = w.clearance(q)
    near = exact < m.reach - 2.0 * m.resolution
    # exact except where two segments are nearly equidistant (within about a cell)
    assert np.mean(np.abs(dist[near] - exact[near]) < 1e-9) > 0.97
    assert np.max(dist[near] - exact[near]) < 2.0 * m.resolution
    # beyond ``reach`` every point is reported far away (an outlier for the matchers)
    assert np.all(dist[exact > m.reach + 2.0 * m.resolution] > 1e6)
    np.testing.assert_allclose(np.hypot(normal[:, 0], normal[:, 1]), 1.0)


@pytest.mark.parametrize("method, iters", [("point-to-line", 10), ("point-to-point", 40)])
def test_match_to_map_recovers_pose_noise_free(method, iters):
    w = paper_world()
    m = w.map_model()
    rng = np.random.default_rng(1)
    errs = []
    for true in _route_poses(rng, 45):
        guess = true + np.array([0.05, 0.05, 0.03]) * rng.standard_normal(3)
        res = match_to_map(_scan(w, true, 0.0, rng).points(), m, guess, method=method, max_iterations=iters)
        err = res.pose - true
        err[2] = math.remainder(err[2], math.tau)
        errs.append(err)
    errs = np.abs(np.array(errs))
    # stated tolerance, noise-free: 3 mm and 2 mrad on every pose (point-to-line: ~1e-4)
    assert errs[:, :2].max() < 3e-3
    assert errs[:, 2].max() < 2e-3


def test_match_to_map_noise_degrades_gracefully_and_covariance_is_consistent():
    w = paper_world()
    m = w.map_model()
    rng = np.random.default_rng(2)
    rms_by_sigma = {}
    for sigma in (0.01, 0.03, 0.1):
        errs, nees = [], []
        for true in _route_poses(rng, 60):
            guess = true + np.array([0.05, 0.05, 0.03]) * rng.standard_normal(3)
            res = match_to_map(_scan(w, true, sigma, rng).points(), m, guess, sigma=sigma)
            err = res.pose - true
            err[2] = math.remainder(err[2], math.tau)
            errs.append(err)
            nees.append(float(err @ np.linalg.solve(res.covariance, err)))
        errs = np.array(errs)
        rms_by_sigma[sigma] = np.sqrt(np.mean(errs**2, axis=0))
        # normalised estimation error squared: chi^2 with 3 dof has mean 3; allow modelling slack
        assert 1.0 < np.mean(nees) < 9.0, (sigma, np.mean(nees))
    # position RMS: < 4 mm at 1 cm range noise; grows about linearly with the noise, no divergence
    assert rms_by_sigma[0.01][:2].max() < 4e-3
    assert rms_by_sigma[0.1][:2].max() < 0.04
    assert rms_by_sigma[0.1][2] < 0.02
    ratio = rms_by_sigma[0.1][:2].max() / rms_by_sigma[0.01][:2].max()
    assert 3.0 < ratio < 20.0


def test_covariance_exposes_an_unobservable_direction():
    # two long parallel walls: the position along them is unobservable
    w = World(np.array([[-50.0, 1.0, 50.0, 1.0], [-50.0, -1.0, 50.0, -1.0]]))
    m = MapModel(w.segments, pad=0.5)
    rng = np.random.default_rng(3)
    true = np.array([0.0, 0.1, 0.05])
    res = match_to_map(_scan(w, true, 0.01, rng).points(), m, true + [0.0, 0.02, 0.01])
    sd = np.sqrt(np.diag(res.covariance))
    assert sd[0] > 100.0 * sd[1]
    assert abs(res.pose[1] - true[1]) < 0.01


def test_match_to_map_reports_too_few_points():
    m = paper_world().map_model()
    res = match_to_map(np.array([[1.0, 0.0], [0.0, 1.0]]), m, np.zeros(3))
    assert not res.converged and res.covariance[0, 0] >= 1e6
    with pytest.raises(ValueError, match="method"):
        match_to_map(np.zeros((20, 2)), m, np.zeros(3), method="nope")


def test_match_scans_recovers_a_known_increment():
    w = paper_world()
    rng = np.random.default_rng(4)
    stats = {}
    for sigma in (0.0, 0.01, 0.05):
        errs = []
        for _ in range(60):
            a = np.array([rng.uniform(0.5, 5.0), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)])
            inc = np.array([0.15, 0.02, 0.05]) * rng.standard_normal(3)
            res = match_scans(
                _scan(w, a, sigma, rng), _scan(w, compose(a, inc), sigma, rng), np.zeros(3), sigma=max(sigma, 1e-3)
            )
            err = res.pose - inc
            err[2] = math.remainder(err[2], math.tau)
            errs.append(err)
        stats[sigma] = np.sqrt(np.mean(np.array(errs) ** 2, axis=0))
    # stated tolerance (4-degree beams limit the rules): RMS 1 cm and 0.015 rad from 0-1 cm noise,
    # 3 cm and 0.03 rad at 5 cm noise
    for sigma in (0.0, 0.01):
        assert stats[sigma][:2].max() < 0.01 and stats[sigma][2] < 0.015, stats[sigma]
    assert stats[0.05][:2].max() < 0.03 and stats[0.05][2] < 0.03, stats[0.05]


def test_match_scans_rejects_mismatched_fans():
    s1 = Scan(-math.pi, INC, np.ones(BEAMS))
    s2 = Scan(-math.pi, INC / 2, np.ones(2 * BEAMS))
    with pytest.raises(ValueError, match="same fan"):
        match_scans(s1, s2)


def test_scan_points_and_geometry():
    s = Scan(-math.pi, INC, np.full(BEAMS, 2.0))
    assert s.full_circle
    np.testing.assert_allclose(np.hypot(*s.points().T), 2.0)
    box = World(polygon_segments([(-1, -1), (1, -1), (1, 1), (-1, 1)]))
    assert MapModel(box.segments).closest(np.array([[0.5, 0.0]]))[2][0] == pytest.approx(0.5)


@pytest.mark.parametrize("rule", ["closest", "point-to-line"])
def test_match_scans_other_rules_recover_an_increment(rule):
    w = paper_world()
    rng = np.random.default_rng(5)
    errs = []
    for _ in range(40):
        a = np.array([rng.uniform(0.5, 5.0), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)])
        inc = np.array([0.1, 0.01, 0.03]) * rng.standard_normal(3)
        res = match_scans(_scan(w, a, 0.01, rng), _scan(w, compose(a, inc), 0.01, rng), np.zeros(3), rule=rule)
        err = res.pose - inc
        err[2] = math.remainder(err[2], math.tau)
        errs.append(err)
    rms = np.sqrt(np.mean(np.array(errs) ** 2, axis=0))
    assert rms[:2].max() < 0.015 and rms[2] < 0.02, rms
    with pytest.raises(ValueError, match="rule"):
        match_scans(_scan(w, a, 0.0, rng), _scan(w, a, 0.0, rng), rule="nearest")


def test_paper_world_makes_every_pose_along_the_route_observable():
    # the pillars constrain the along-track direction that bare corridor walls leave free
    w = paper_world()
    m = w.map_model()
    rng = np.random.default_rng(6)
    for leg in w.legs:
        for s in np.linspace(0.0, 1.0, 15):
            p = leg.start.point + s * (leg.end.point - leg.start.point)
            true = np.array([p[0], p[1], leg.heading])
            res = match_to_map(_scan(w, true, 0.01, rng).points(), m, true)
            sd = np.sqrt(np.diag(res.covariance))
            assert sd[:2].max() < 0.005 and sd[2] < 0.003, (leg.name, s, sd)


def _assert_same_match(got, ref) -> None:
    """The compiled matcher's result is the numpy one's: the same iterations, inliers and
    convergence, the pose, covariance and residual to rounding."""
    assert (got.iterations, got.inliers, got.converged) == (ref.iterations, ref.inliers, ref.converged)
    np.testing.assert_allclose(got.pose, ref.pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.covariance, ref.covariance, rtol=1e-9, atol=1e-18)
    assert got.rms == pytest.approx(ref.rms, rel=1e-9) or (math.isinf(got.rms) and math.isinf(ref.rms))


def _fan_scan(world: World, pose: np.ndarray, sigma: float, rng: np.random.Generator, fov: float, beams: int,
              max_range: float) -> Scan:
    """A scan of a fan of ``beams`` over ``fov`` centred on the heading (the Ladar's geometry)."""
    full = abs(fov - 2.0 * math.pi) < 1e-12
    inc = fov / beams if full else fov / (beams - 1)
    lo = -math.pi if full else -0.5 * fov
    r = world.cast_fan(pose[:2], pose[2] + lo, inc, beams, max_range) + sigma * rng.standard_normal(beams)
    r[r <= 0.0] = np.inf
    return Scan(lo, inc, r)


@pytest.mark.parametrize("rule", ["idc", "closest"])
@pytest.mark.parametrize("fov, beams, max_range", [(1.5 * math.pi, 135, 10.0), (2.0 * math.pi, 180, 4.0)])
def test_compiled_scan_matching_agrees_with_numpy_on_other_fans(rule, fov, beams, max_range):
    """The same agreement on a 270-degree fan (no wrap-around of the bearing window) and on a fine,
    short-range full circle (many beams without a return)."""
    pytest.importorskip("numba")
    w = paper_world()
    rng = np.random.default_rng(13)
    for _ in range(25):
        a = np.array([rng.uniform(-1.0, 7.0), rng.uniform(-4.0, 4.0), rng.uniform(-3.0, 3.0)])
        inc = np.array([0.15, 0.05, 0.1]) * rng.standard_normal(3)
        s1 = _fan_scan(w, a, 0.01, rng, fov, beams, max_range)
        s2 = _fan_scan(w, compose(a, inc), 0.01, rng, fov, beams, max_range)
        guess = inc + 0.02 * rng.standard_normal(3)
        ref = match_scans(s1, s2, guess, rule=rule, sigma=0.01)
        got = match_scans(s1, s2, guess, rule=rule, sigma=0.01, compiled=True)
        _assert_same_match(got, ref)


@pytest.mark.parametrize("rule", ["idc", "closest"])
def test_compiled_scan_matching_agrees_with_numpy(rule):
    """The compiled iterations (numba) reach the numpy path's match: the same iterations, inliers and
    convergence, the pose and covariance to rounding (only the alignment's dot products sum in
    another order), on scan pairs all over the paper's world, noisy, also ones that fail."""
    pytest.importorskip("numba")
    from gnc.runtime.scanmatch import _idc_kernel

    assert _idc_kernel() is not None
    w = paper_world()
    rng = np.random.default_rng(11)
    failed = 0
    for _ in range(60):
        a = np.array([rng.uniform(-1.0, 7.0), rng.uniform(-4.0, 4.0), rng.uniform(-3.0, 3.0)])
        inc = np.array([0.15, 0.05, 0.1]) * rng.standard_normal(3)
        sigma = rng.choice([0.0, 0.01, 0.05])
        s1, s2 = _scan(w, a, sigma, rng), _scan(w, compose(a, inc), sigma, rng)
        guess = inc + 0.02 * rng.standard_normal(3)
        ref = match_scans(s1, s2, guess, rule=rule, sigma=0.01)
        got = match_scans(s1, s2, guess, rule=rule, sigma=0.01, compiled=True)
        _assert_same_match(got, ref)
        failed += not ref.converged
    # a few of these pairs (large turns, far from the walls) do not converge: both paths agree there too
    assert 0 < failed < 60
    # too few returns: both give up alike
    few = Scan(-math.pi, INC, np.where(np.arange(BEAMS) < 5, 2.0, np.inf))
    assert match_scans(few, few, compiled=True).inliers == match_scans(few, few).inliers == 0


def test_compiled_map_matching_agrees_with_numpy():
    """The compiled point-to-line iterations (numba) reach the numpy path's match: the same
    iterations, inliers and convergence, the pose and covariance to rounding, from warm starts
    near and far (some fail), at nominal and 5x range noise, all over the paper's world."""
    pytest.importorskip("numba")
    from gnc.runtime.scanmatch import _map_kernel

    assert _map_kernel() is not None
    w = paper_world()
    model = w.map_model()
    rng = np.random.default_rng(12)
    u = np.exp(1j * (-math.pi + INC * np.arange(BEAMS)))
    failed = 0
    for _ in range(150):
        a = np.array([rng.uniform(-1.0, 7.0), rng.uniform(-4.0, 4.0), rng.uniform(-3.0, 3.0)])
        r = w.cast_fan(a[:2], a[2] - math.pi, INC, BEAMS, 10.0) + rng.choice([0.01, 0.05]) * rng.standard_normal(BEAMS)
        hit = np.isfinite(r) & (r > 0.0)
        guess = a + rng.choice([0.02, 0.3, 1.5]) * rng.standard_normal(3)
        kw = dict(sigma=0.01, max_iterations=8, tol_xy=1e-3, tol_theta=1e-3)
        ref = match_to_map(r[hit] * u[hit], model, guess, **kw)
        got = match_to_map(r[hit] * u[hit], model, guess, compiled=True, **kw)
        _assert_same_match(got, ref)
        failed += ref.inliers < max(10, int(hit.sum()) // 2) or not ref.converged
    assert 0 < failed < 150
