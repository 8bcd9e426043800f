"""The Kalman filter bank: one step against a hand computation, structure, gating, and accuracy."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from gnc.runtime.kalman import FilterBank, ProcessNoise, chi2_quantile, wrap_angle
from gnc.runtime.types import Measurement

GPS_LADAR_ODO = [("gps", "position"), ("ladar", "pose"), ("odometry", "velocity")]


def _meas(sensor, kind, t, z, R, valid=True):
    return Measurement(sensor, kind, t, np.asarray(z, float), np.asarray(R, float), valid)


BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    importlib.util.find_spec("numba") is None, reason="numba not installed"))]


@pytest.mark.parametrize("backend", BACKENDS)
def test_predict_and_update_match_a_hand_computed_step(backend):
    # One position sensor: filter 1 is a plain EKF. Heading 0, v = 1 m/s, omega = 0, dt = 0.1 s,
    # no command (random-walk speed and turn rate); the initial turn rate is known exactly.
    noise = ProcessNoise(q_xy=0.01, q_theta=0.02, q_v=0.1, q_omega=0.2, q_xy_dr=0.01, q_theta_dr=0.02)
    P0 = np.diag([0.04, 0.04, 0.01, 0.09, 0.0])
    bank = FilterBank([("gps", "position")], [0.0, 0.0, 0.0, 1.0, 0.0], P0, noise=noise, backend=backend)
    bank.predict(0.1)
    # x' = x + v cos(theta_m) dt = 0.1 with theta_m = theta + omega dt / 2 = 0; y' = 0; theta' = 0.
    np.testing.assert_allclose(bank.x[1], [0.1, 0.0, 0.0, 1.0, 0.0], atol=1e-15)
    # F = I except F[0,3] = cos(0) dt = 0.1, F[1,2] = v cos(0) dt = 0.1, F[1,4] = v cos(0) dt^2/2 =
    # 0.005 and F[2,4] = dt = 0.1 (the omega columns meet P0[4,4] = 0, so they add nothing here).
    # P'[0,0] = 0.04 + 0.1^2 * 0.09 + q_xy dt = 0.04 + 0.0009 + 0.001 = 0.0419
    # P'[0,3] = 0.1 * 0.09 = 0.009;  P'[1,1] = 0.04 + 0.1^2 * 0.01 + 0.001 = 0.0411
    # P'[1,2] = 0.1 * 0.01 = 0.001;  P'[2,2] = 0.01 + q_theta dt = 0.012
    # P'[3,3] = 0.09 + q_v dt = 0.1;  P'[4,4] = 0 + q_omega dt = 0.02
    expected_P = np.array(
        [
            [0.0419, 0.0, 0.0, 0.009, 0.0],
            [0.0, 0.0411, 0.001, 0.0, 0.0],
            [0.0, 0.001, 0.012, 0.0, 0.0],
            [0.009, 0.0, 0.0, 0.1, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.02],
        ]
    )
    np.testing.assert_allclose(bank.P[1], expected_P, atol=1e-15)

    # Update with z = [0.2, -0.1], R = diag(0.0081, 0.0089): S = diag(0.05, 0.05).
    result = bank.update(_meas("gps", "position", 0.1, [0.2, -0.1], np.diag([0.0081, 0.0089])))
    # nu = [0.1, -0.1]; NIS = (0.01 + 0.01) / 0.05 = 0.4.
    assert result.nis[1] == pytest.approx(0.4)
    # K = P H^T S^-1 = columns 0 and 1 of P' divided by 0.05.
    K = expected_P[:, :2] / 0.05
    x_expected = np.array([0.1, 0.0, 0.0, 1.0, 0.0]) + K @ [0.1, -0.1]
    # By hand: x = 0.1 + 0.838 * 0.1 = 0.1838; y = -0.822 * 0.1 = -0.0822;
    # theta = -0.02 * 0.1 = -0.002; v = 1 + 0.18 * 0.1 = 1.018; omega = 0.
    np.testing.assert_allclose(x_expected, [0.1838, -0.0822, -0.002, 1.018, 0.0], atol=1e-12)
    np.testing.assert_allclose(bank.x[1], x_expected, atol=1e-12)
    H = np.zeros((2, 5))
    H[0, 0] = H[1, 1] = 1.0
    A = np.eye(5) - K @ H
    P_joseph = A @ expected_P @ A.T + K @ np.diag([0.0081, 0.0089]) @ K.T
    np.testing.assert_allclose(bank.P[1], P_joseph, atol=1e-14)
    # With the optimal gain the Joseph form equals the textbook (I - K H) P.
    np.testing.assert_allclose(bank.P[1], A @ expected_P, atol=1e-14)
    # Diagonal of the hand result: P[0,0] = 0.0419 (1 - 0.838) = 0.0067878.
    assert bank.P[1][0, 0] == pytest.approx(0.0419 * (1 - 0.838))


@pytest.mark.parametrize("command", [None, (0.8, 0.5), (0.62, 0.13)])
def test_prediction_jacobian_matches_finite_differences(command):
    # Random-walk, rate-limited (command far away) and settling (command within one step) cases.
    x0 = np.array([1.0, -2.0, 0.7, 0.6, 0.1])
    dt = 0.05

    def propagate(x):
        bank = FilterBank([("gps", "position")], x, np.eye(5) * 1e-2, rate_limits=(1.0, 3.0), backend="numpy",
                          slip=(0.0, 0.0))
        bank._profile = x0[3:5].copy()  # the commanded profile is the flight software's, not a state
        if command is not None:
            bank.set_control(0.0, *command)
        bank.predict(dt)
        return bank.x[1].copy(), bank._F[1].copy()

    x1, F = propagate(x0)
    eps = 1e-7
    columns = [(propagate(x0 + eps * e)[0] - propagate(x0 - eps * e)[0]) / (2 * eps) for e in np.eye(5)]
    numeric = np.column_stack(columns)
    np.testing.assert_allclose(F, numeric, atol=1e-6)
    if command is not None:
        # v' = v + clip(v_c - u_p, -a dt, a dt), profile u_p = 0.6: 0.65 when rate limited, 0.62 settling.
        assert x1[3] == pytest.approx(min(command[0], 0.6 + 1.0 * dt))


def test_bank_has_one_filter_per_nonempty_subset_and_each_uses_only_its_sensors():
    for n in (1, 3, 5):
        kinds = ["position", "pose", "velocity", "position", "velocity"][:n]
        bank = FilterBank([(f"s{j}", k) for j, k in enumerate(kinds)], np.zeros(5), np.eye(5))
        assert bank.n_rows - 1 == 2**n - 1
        subsets = {bank.sensors_of(k) for k in range(1, bank.n_rows)}
        assert len(subsets) == 2**n - 1 and frozenset() not in subsets
    bank = FilterBank(GPS_LADAR_ODO, np.zeros(5), np.eye(5) * 0.1)
    before = bank.x.copy(), bank.P.copy()
    res = bank.update(_meas("gps", "position", 0.0, [0.3, 0.1], np.eye(2) * 1e-3))
    for k in range(1, 8):
        uses = "gps" in bank.sensors_of(k)
        assert res.accepted[k] == uses
        assert np.array_equal(bank.x[k], before[0][k]) != uses
        assert np.array_equal(bank.P[k], before[1][k]) != uses


def test_bank_filter_equals_the_same_filter_run_alone():
    # Filter {gps, odometry} of the 3-sensor bank must equal a bank built of those two sensors only.
    rng = np.random.default_rng(3)
    big = FilterBank(GPS_LADAR_ODO, [0, 0, 0.3, 0.5, 0.1], np.eye(5) * 0.05, rate_limits=(1.0, 3.0))
    small = FilterBank(
        [GPS_LADAR_ODO[0], GPS_LADAR_ODO[2]], [0, 0, 0.3, 0.5, 0.1], np.eye(5) * 0.05, rate_limits=(1.0, 3.0)
    )
    for bank in (big, small):
        bank.set_control(0.0, 0.6, 0.2)
    t = 0.0
    for step in range(200):
        t += 0.05
        ms = [_meas("odometry", "velocity", t, [0.6, 0.2] + rng.normal(0, 0.02, 2), np.diag([4e-4, 1e-4]))]
        if step % 4 == 0:
            ms.append(_meas("gps", "position", t, rng.normal(0, 0.03, 2) + [0.6 * t, 0.0], np.eye(2) * 9e-4))
            ms.append(_meas("ladar", "pose", t, rng.normal(0, 0.05, 3), np.eye(3) * 2.5e-3))
        for m in ms:
            big.update(m)
            if m.sensor != "ladar":
                small.update(m)
    np.testing.assert_allclose(big.x[big.mask_of({"gps", "odometry"})], small.x[3], atol=1e-12)
    np.testing.assert_allclose(big.P[big.mask_of({"gps", "odometry"})], small.P[3], atol=1e-12)


def test_heading_innovation_is_wrapped():
    bank = FilterBank([("ladar", "pose")], [0.0, 0.0, math.pi - 0.01, 0.0, 0.0], np.eye(5) * 0.01)
    res = bank.update(_meas("ladar", "pose", 0.0, [0.0, 0.0, -math.pi + 0.01], np.eye(3) * 0.01))
    # The innovation is +0.02 rad, not -2 pi + 0.02: small NIS, heading moves across +pi.
    assert res.nis[1] == pytest.approx(0.02**2 / 0.02)
    est = bank.select({"ladar"})
    assert abs(wrap_angle(est.x[2] - math.pi)) < 0.02
    assert -math.pi < est.x[2] <= math.pi


@pytest.mark.parametrize("backend", BACKENDS)
def test_heading_long_is_the_slow_heading_only_nis_of_a_pose_sensor(backend):
    # heading_long[k, j]: the NIS of pose sensor j's heading alone against filter k's prediction,
    # averaged with long_time_constant; ones for the other kinds. Two LADAR outputs 1 s apart with
    # headings 0.05 and 0.04 rad off the filters' heading 0 (wrapped: 2 pi + 0.05 reads 0.05).
    P0 = np.diag([0.01, 0.01, 0.02, 0.01, 0.01])
    bank = FilterBank(GPS_LADAR_ODO, [0.0, 0.0, 0.0, 0.0, 0.0], P0, backend=backend, long_time_constant=10.0)
    R = np.diag([1e-4, 1e-4, 1e-4])
    bank.update(_meas("ladar", "pose", 0.0, [0.0, 0.0, math.tau + 0.05], R))
    expect = np.full(bank.n_rows, 0.05**2 / (0.02 + 1e-4))  # the first sample is the statistic
    np.testing.assert_allclose(bank.heading_long[:, 1], expect, rtol=1e-12)
    np.testing.assert_array_equal(bank.heading_long[:, [0, 2]], 1.0)
    bank.predict(1.0)
    x, P = bank.x.copy(), bank.P.copy()
    bank.update(_meas("ladar", "pose", 1.0, [0.0, 0.0, 0.04], R))
    a = -math.expm1(-1.0 / 10.0)
    fresh = (0.04 - x[:, 2]) ** 2 / (P[:, 2, 2] + 1e-4)  # against the prediction, before the update
    np.testing.assert_allclose(bank.heading_long[:, 1], (1 - a) * expect + a * fresh, rtol=1e-9)


def test_gate_rejects_outliers_and_invalid_measurements_change_nothing():
    bank = FilterBank([("gps", "position")], np.zeros(5), np.eye(5) * 0.01)
    x_before = bank.x.copy()
    res = bank.update(_meas("gps", "position", 0.0, [5.0, 5.0], np.eye(2) * 1e-3))
    assert res.nis[1] > chi2_quantile(0.9999, 2) and not res.accepted[1]
    np.testing.assert_array_equal(bank.x, x_before)
    assert bank.update(_meas("gps", "position", 0.0, [0.0, 0.0], np.eye(2), valid=False)) is None
    assert bank.update(_meas("gps", "position", 0.0, [np.nan, 0.0], np.eye(2))) is None
    np.testing.assert_array_equal(bank.x, x_before)


def test_empty_healthy_set_dead_reckons_from_the_last_estimate():
    bank = FilterBank(GPS_LADAR_ODO, [1.0, 2.0, 0.0, 0.5, 0.0], np.eye(5) * 0.01)
    full = bank.select({"gps", "ladar", "odometry"})
    assert not full.dead_reckoning and full.index == 7
    bank.x[0] = 99.0  # whatever row 0 held before is overwritten at the transition
    dr = bank.select(set())
    assert dr.dead_reckoning and dr.index == 0 and dr.sensors == frozenset()
    np.testing.assert_allclose(dr.x, full.x)
    bank.predict(2.0)
    later = bank.select(0)
    assert later.x[0] == pytest.approx(1.0 + 0.5 * 2.0)
    assert later.P[0, 0] > dr.P[0, 0]


def test_losing_every_position_sensor_reseeds_the_rate_only_filter_from_the_last_estimate():
    # scan mode: gps (position) and two rate sensors; the filter of the rate sensors has
    # dead-reckoned from the start, the all-sensor filter had the GPS until the vote dropped it
    sensors = [("gps", "position"), ("ladar", "velocity"), ("odometry", "velocity")]
    bank = FilterBank(sensors, [0.0, 0.0, 0.0, 0.5, 0.0], np.eye(5) * 0.01)
    for k in range(1, 30):
        t = 0.1 * k
        bank.update(_meas("gps", "position", t, [0.5 * t + 0.3, 0.2], np.eye(2) * 1e-4))
    full = bank.select({"gps", "ladar", "odometry"})
    rates = bank.mask_of({"ladar", "odometry"})
    assert abs(bank.x[rates, 0] - full.x[0]) > 0.2  # never saw the GPS
    est = bank.select({"ladar", "odometry"})
    np.testing.assert_allclose(est.x, full.x)
    np.testing.assert_allclose(est.P, full.P)
    # a filter that observes position keeps its own state; so does a switch between rate filters
    bank.update(_meas("gps", "position", 3.0, [1.8, 0.2], np.eye(2) * 1e-4))
    gps_only = bank.mask_of({"gps"})
    before = bank.x[gps_only].copy()
    bank.select({"gps"})
    np.testing.assert_array_equal(bank.x[gps_only], before)
    odo = bank.mask_of({"odometry"})
    before = bank.x[odo].copy()
    bank.select({"odometry"})  # {gps} -> {odometry}: not a subset, not re-seeded
    np.testing.assert_array_equal(bank.x[odo], before)


def test_chi2_quantile_matches_known_values():
    # Tabulated chi-square quantiles.
    assert chi2_quantile(0.95, 1) == pytest.approx(3.841459, rel=1e-6)
    assert chi2_quantile(0.99, 3) == pytest.approx(11.344867, rel=1e-6)
    assert chi2_quantile(0.9999, 2) == pytest.approx(18.420681, rel=1e-6)


def test_bad_construction_names_the_argument():
    with pytest.raises(ValueError, match="kind"):
        FilterBank([("gps", "altitude")], np.zeros(5), np.eye(5))
    with pytest.raises(ValueError, match="unique"):
        FilterBank([("gps", "position"), ("gps", "pose")], np.zeros(5), np.eye(5))
    with pytest.raises(ValueError, match="x0"):
        FilterBank([("gps", "position")], np.zeros(4), np.eye(5))
    bank = FilterBank([("gps", "position")], np.zeros(5), np.eye(5))
    with pytest.raises(ValueError, match="kind"):
        bank.update(_meas("gps", "pose", 0.0, [0, 0, 0], np.eye(3)))
    with pytest.raises(KeyError, match="unknown sensor"):
        bank.update(_meas("ladar", "pose", 0.0, [0, 0, 0], np.eye(3)))


# ---------------------------------------------------------------------------- accuracy in closed loop


@pytest.fixture(scope="module")
def nominal_runs():
    from gnc.runtime.driver import drive
    from gnc.runtime.sensors import default_sensors
    from gnc.runtime.world import paper_world

    world = paper_world()
    return [drive(world, ["start", "c1", "p1"], default_sensors(), seed=seed) for seed in (0, 1)]


def _rms_position_error(result, filter_name):
    cols = result.trace.columns
    k = result.trace.filters.index(filter_name) + 1
    err = np.hypot(cols[f"f{k}_x"] - cols["true_x"], cols[f"f{k}_y"] - cols["true_y"])
    return float(np.sqrt(np.mean(err**2)))


# Bounds: with DGPS (sigma 2 cm) and map-matched LADAR the measured RMS over seeds 0-5 is 1.5-1.9 mm
# (all sensors) and 1.3-1.5 mm (LADAR + odometry); 5 mm leaves margin for other seeds while failing
# a filter without LADAR (GPS only: ~11 mm).
RMS_BOUND_ALL = 0.005
RMS_BOUND_LADAR_ODOMETRY = 0.005


def test_nominal_rms_position_error_with_all_sensors(nominal_runs):
    for result in nominal_runs:
        assert result.completed
        assert _rms_position_error(result, "gps+ladar+odometry") < RMS_BOUND_ALL
        # The selected filter in a nominal run is the all-sensor one throughout.
        assert set(result.trace.columns["selected"].tolist()) == {7}


def test_nominal_rms_position_error_with_ladar_and_odometry_only(nominal_runs):
    for result in nominal_runs:
        assert _rms_position_error(result, "ladar+odometry") < RMS_BOUND_LADAR_ODOMETRY
        # Odometry alone dead-reckons: its error is far larger, the bank is not trivially accurate.
        assert _rms_position_error(result, "odometry") > 2 * _rms_position_error(result, "ladar+odometry")


def test_numba_and_numpy_backends_agree():
    pytest.importorskip("numba")
    rng = np.random.default_rng(7)
    sensors = [("gps", "position"), ("ladar", "pose"), ("odometry", "velocity"), ("gps2", "position")]
    banks = [
        FilterBank(sensors, [0, 0, 3.1, 0.4, 0.2], np.eye(5) * 0.02, rate_limits=(1.0, 3.0), backend=b)
        for b in ("numpy", "numba")
    ]
    assert [b.backend for b in banks] == ["numpy", "numba"]
    t = 0.0
    for step in range(400):
        t += 0.05
        ms = [_meas("odometry", "velocity", t, [0.5, 0.3] + rng.normal(0, 0.05, 2), np.diag([4e-4, 4e-4]))]
        if step % 4 == 0:
            big = 3.0 if step % 40 == 0 else 0.0  # an outlier now and then: gated by some filters
            ms.append(_meas("gps", "position", t, rng.normal(0, 0.05, 2) + big, np.eye(2) * 4e-4))
            heading = wrap_angle(3.1 + 0.3 * t + rng.normal(0, 0.02))  # crosses +-pi
            ms.append(_meas("ladar", "pose", t, [*rng.normal(0, 0.05, 2), heading], np.eye(3) * 1e-3))
            ms.append(_meas("gps2", "position", t, rng.normal(0, 0.05, 2), np.eye(2) * 4e-4, valid=step % 8 == 0))
        for bank in banks:
            if step % 10 == 0:
                bank.set_control(t, 0.5 + 0.1 * math.sin(t), 0.3)
            for m in ms:
                results = bank.update(m)
        for name in ("x", "P", "nis_mean"):
            np.testing.assert_allclose(getattr(banks[1], name), getattr(banks[0], name), rtol=1e-9, atol=1e-11)
    assert results is not None


@pytest.mark.parametrize("backend", ["auto", "numpy"])
def test_warm_up_leaves_the_bank_unchanged(backend):
    sensors = [("gps", "position"), ("ladar", "pose"), ("odometry", "velocity")]
    bank = FilterBank(sensors, [1.0, 2.0, 0.3, 0.0, 0.0], np.eye(5) * 1e-2, rate_limits=(1.0, 3.0), backend=backend)
    before = (bank.t, bank.x.copy(), bank.P.copy(), bank.nis_mean.copy(), list(bank.nis_count))
    bank.warm_up()
    assert bank.t == before[0]
    assert np.array_equal(bank.x, before[1]) and np.array_equal(bank.P, before[2])
    assert np.array_equal(bank.nis_mean, before[3], equal_nan=True) and bank.nis_count == before[4]
    bank.update(Measurement("gps", "position", 0.2, np.array([1.0, 2.0]), np.eye(2) * 1e-4, True))
    assert bank.nis_count[0] == 1
