"""Sensors: noise statistics, fault modes (fail / degrade) from their injection time, LADAR accuracy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.runtime.rover import STOP, Rover, WaypointController
from gnc.runtime.sensors import DGPS, Degradation, FaultSchedule, Ladar, Odometry, default_sensors
from gnc.runtime.types import MEASUREMENT_KINDS, Measurement, RoverState, Sensor
from gnc.runtime.world import World, paper_world, polygon_segments


def _state(t=0.0, x=1.0, y=-0.5, theta=0.3, v=0.4, omega=0.1):
    return RoverState(t=t, x=x, y=y, theta=theta, v=v, omega=omega)


def test_default_sensors_follow_the_contract():
    sensors = default_sensors()
    assert [(s.name, s.kind, s.rate_hz) for s in sensors] == [
        ("gps", "position", 5.0),
        ("ladar", "pose", 5.0),
        ("odometry", "velocity", 20.0),
    ]
    w = paper_world()
    rng = np.random.default_rng(0)
    st0 = _state(x=0.0, y=0.0, theta=0.0)
    for s in sensors:
        assert isinstance(s, Sensor)
        m = s.measure(st0, w, rng)
        assert isinstance(m, Measurement)
        n = MEASUREMENT_KINDS[m.kind]
        assert m.sensor == s.name and m.t == 0.0 and m.valid
        assert m.z.shape == (n,) and m.R.shape == (n, n)
        assert np.all(np.linalg.eigvalsh(m.R) > 0.0)


def test_default_sensor_rates_and_validation():
    gps, ladar, odo = default_sensors(gps_hz=2.0, ladar_hz=4.0, odometry_hz=10.0, ladar_mode="scan")
    assert (gps.rate_hz, ladar.rate_hz, odo.rate_hz, ladar.mode) == (2.0, 4.0, 10.0, "scan")
    for make in (lambda: DGPS(rate_hz=0.0), lambda: Ladar(rate_hz=-1.0), lambda: Odometry(rate_hz=0.0)):
        with pytest.raises(ValueError, match="rate_hz"):
            make()
    with pytest.raises(ValueError, match="mode"):
        Ladar(mode="both")
    with pytest.raises(ValueError, match="bias of length 3"):
        Ladar(degradation=Degradation(5.0, (0.1, 0.1)))
    with pytest.raises(ValueError, match="severity"):
        DGPS().inject("degrade", 1.0, severity=-1.0)


def test_gps_noise_statistics():
    gps = DGPS(sigma=0.02)
    rng = np.random.default_rng(1)
    st0 = _state()
    z = np.array([gps.measure(st0, None, rng).z for _ in range(4000)])
    np.testing.assert_allclose(z.mean(axis=0), [st0.x, st0.y], atol=0.002)
    np.testing.assert_allclose(z.std(axis=0), 0.02, rtol=0.06)


def test_gps_fail_from_its_time_on_and_permanent():
    gps = DGPS()
    gps.inject("fail", 10.0)
    gps.inject("degrade", 12.0)  # nothing overrides a failure in effect
    rng = np.random.default_rng(2)
    before = gps.measure(_state(t=9.99), None, rng)
    assert before.valid and np.linalg.norm(before.z - [1.0, -0.5]) < 0.2
    for t in (10.0, 11.0, 12.5, 1e4):
        m = gps.measure(_state(t=t), None, rng)
        assert not m.valid
        np.testing.assert_array_equal(m.R, gps.measure(_state(t=0.0), None, rng).R)


def test_gps_degrade_adds_noise_and_bias_but_advertises_nominal_R():
    gps = DGPS(sigma=0.02, degradation=Degradation(5.0, (0.25, -0.15)))
    gps.inject("degrade", 5.0)
    rng = np.random.default_rng(3)
    nominal = np.array([gps.measure(_state(t=1.0), None, rng).z for _ in range(3000)])
    ms = [gps.measure(_state(t=6.0), None, rng) for _ in range(3000)]
    z = np.array([m.z for m in ms])
    assert all(m.valid for m in ms)
    np.testing.assert_allclose(z.mean(axis=0) - [1.0, -0.5], [0.25, -0.15], atol=0.01)
    np.testing.assert_allclose(z.std(axis=0), 0.1, rtol=0.08)
    np.testing.assert_allclose(nominal.std(axis=0), 0.02, rtol=0.08)
    np.testing.assert_array_equal(ms[0].R, np.eye(2) * 0.02**2)


def test_degrade_severity_scales_the_degradation():
    d = Degradation(5.0, (0.2, -0.1)).scaled(0.5)
    assert d.noise_scale == pytest.approx(3.0) and d.bias == pytest.approx((0.1, -0.05))
    gps = DGPS()
    gps.inject("degrade", 0.0, severity=2.0)
    rng = np.random.default_rng(4)
    z = np.array([gps.measure(_state(t=1.0), None, rng).z for _ in range(2000)])
    np.testing.assert_allclose(z.mean(axis=0) - [1.0, -0.5], [0.5, -0.3], atol=0.02)


def test_fault_schedule_rules_and_validation():
    f = FaultSchedule("position", Degradation(5.0, (0.25, -0.15)))
    f.add("degrade", 5.0, 0.25)
    f.add("noise", 3.0, 4.0)
    assert f.noise_scale(4.0) == 4.0
    assert f.noise_scale(6.0) == pytest.approx(4.0 * 2.0)  # faults in effect compose
    assert f.active(1.0) == []
    f.add("fail", 8.0)
    assert [x.mode for x in f.active(7.9)] == ["degrade", "noise"] and [x.mode for x in f.active(8.0)] == ["fail"]
    with pytest.raises(ValueError, match="mode"):
        DGPS().inject("explode", 1.0)
    with pytest.raises(ValueError, match="finite"):
        Odometry().inject("fail", math.nan)
    for mode, bad in (("fail", 1.0), ("intermittent", 1.5), ("noise", 0.5), ("dropout", 0.0), ("bias", -1.0)):
        with pytest.raises(ValueError, match="severity"):
            DGPS().inject(mode, 1.0, severity=bad)


def _series(sensor, times, rng, **state):
    return [sensor.measure(_state(t=t, **state), None, rng) for t in times]


def test_bias_and_drift_offset_along_the_fault_direction():
    gps = DGPS(sigma=0.02)
    gps.inject("bias", 2.0, severity=0.5)
    gps.inject("drift", 4.0, severity=0.1)
    rng = np.random.default_rng(7)
    u = np.array([0.6, -0.8])
    for t, expect in ((1.0, 0.0), (3.0, 0.5), (14.0, 0.5 + 0.1 * 10.0)):
        z = np.array([m.z for m in _series(gps, [t] * 400, rng)])
        np.testing.assert_allclose(z.mean(axis=0) - [1.0, -0.5], expect * u, atol=0.005)
    odo = Odometry()
    odo.inject("bias", 0.0, severity=0.2)
    z = np.array([m.z for m in _series(odo, np.arange(400) * 0.05, rng)])
    assert z[:, 0].mean() == pytest.approx(0.4 + 0.2, abs=0.01) and z[:, 1].mean() == pytest.approx(0.1, abs=0.01)


def test_stuck_freezes_the_last_output_then_lets_go():
    odo = Odometry()
    odo.inject("stuck", 1.0, severity=2.0)
    rng = np.random.default_rng(8)
    ms = _series(odo, np.arange(0, 4.0, 0.05), rng)
    z = np.array([m.z for m in ms])
    t = np.arange(0, 4.0, 0.05)
    held = z[(t >= 1.0 - 1e-9) & (t < 3.0 - 1e-9)]
    assert np.all(held == z[np.searchsorted(t, 1.0 - 1e-9) - 1])  # the value just before t0
    assert all(m.valid for m in ms)
    assert len(np.unique(z[t >= 3.0 - 1e-9][:, 0])) > 10  # back to live readings


def test_dropout_intermittent_and_noise():
    gps = DGPS(sigma=0.02)
    gps.inject("dropout", 1.0, severity=0.5)
    rng = np.random.default_rng(9)
    out = [gps.measure(_state(t=t), None, rng) for t in (0.9, 1.0, 1.3, 1.5)]
    assert out[0] is not None and out[1] is None and out[2] is None and out[3] is not None
    gps = DGPS(sigma=0.02)
    gps.inject("intermittent", 0.0, severity=0.3)
    valid = np.array([m.valid for m in _series(gps, np.arange(3000) * 0.2, rng)])
    assert valid.mean() == pytest.approx(0.7, abs=0.03)
    gps = DGPS(sigma=0.02)
    gps.inject("noise", 0.0, severity=3.0)
    ms = _series(gps, [1.0] * 3000, rng)
    z = np.array([m.z for m in ms])
    np.testing.assert_allclose(z.std(axis=0), 0.06, rtol=0.08)
    np.testing.assert_allclose(z.mean(axis=0), [1.0, -0.5], atol=0.005)
    np.testing.assert_array_equal(ms[0].R, np.eye(2) * 0.02**2)


def test_nominal_random_stream_does_not_depend_on_later_faults():
    a, b = DGPS(), DGPS()
    b.inject("intermittent", 5.0, severity=0.5)
    b.inject("bias", 6.0)
    ra, rb = np.random.default_rng(3), np.random.default_rng(3)
    for t in np.arange(0, 5.0, 0.2):
        np.testing.assert_array_equal(a.measure(_state(t=t), None, ra).z, b.measure(_state(t=t), None, rb).z)


def test_odometry_noise_drift_and_faults():
    odo = Odometry(sigma=(0.02, 0.02), drift=(0.01, 0.005), tau=60.0)
    rng = np.random.default_rng(5)
    z = []
    for k in range(4000):  # 200 s at 20 Hz
        z.append(odo.measure(_state(t=k * 0.05), None, rng).z)
    err = np.array(z) - [0.4, 0.1]
    # white noise plus a drift with stationary sd (0.01, 0.005): total sd below the advertised one
    sd = err.std(axis=0)
    assert np.all(sd < 1.3 * np.sqrt(np.diag(odo.measure(_state(t=200.0), None, rng).R)))
    assert np.all(sd > np.array([0.02, 0.02]) * 0.9)
    # the drift is slow: the 1-s means wander far less than the white noise
    means = err[: 4000 // 20 * 20].reshape(-1, 20, 2).mean(axis=1)
    assert np.all(np.abs(np.diff(means, axis=0)).mean(axis=0) < 0.02)
    odo.inject("degrade", 300.0)
    odo.inject("fail", 400.0)
    deg = np.array([odo.measure(_state(t=300.0 + k * 0.05), None, rng).z for k in range(2000)])
    np.testing.assert_allclose(deg.mean(axis=0) - [0.4, 0.1], [0.1, 0.05], atol=0.03)
    assert np.all(deg.std(axis=0) > 0.08)
    assert not odo.measure(_state(t=400.0), None, rng).valid


def _drive(world, ladar, rng, legs=(("start", "c1"), ("c1", "p1")), t_fault=None):
    rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    out = []
    k = 0
    for a, b in legs:
        ctrl = WaypointController.for_leg(world.leg(a, b), 0.1)
        while True:
            cmd = ctrl.command(rover.state)
            rover.step(0.05, cmd)
            k += 1
            if k % 4 == 0:
                out.append((rover.state, ladar.measure(rover.state, world, rng)))
            if cmd is STOP and rover.at_rest:
                break
    return out


def test_ladar_pose_along_the_paper_route_within_a_centimetre():
    w = paper_world()
    rng = np.random.default_rng(6)
    out = _drive(w, Ladar(), rng)
    assert len(out) > 100 and all(m is not None and m.valid for _, m in out)
    err = np.array([m.z - s.pose for s, m in out])
    err[:, 2] = np.remainder(err[:, 2] + math.pi, math.tau) - math.pi
    # stated tolerance: every pose within 1 cm and 5 mrad; RMS below 4 mm and 2 mrad
    assert np.abs(err[:, :2]).max() < 0.01 and np.abs(err[:, 2]).max() < 0.005
    rms = np.sqrt((err**2).mean(axis=0))
    assert rms[:2].max() < 0.004 and rms[2] < 0.002
    # the advertised covariance is at least the floor and covers the observed error
    sd = np.array([np.sqrt(np.diag(m.R)) for _, m in out])
    assert np.all(sd >= np.array([0.0005, 0.0005, 0.0003]) - 1e-12)
    assert np.all(rms < 1.25 * sd.mean(axis=0))  # calibrated: consistent to within 25%


def test_ladar_degrade_biases_the_pose_and_fail_flags_it():
    w = paper_world()
    lad = Ladar(degradation=Degradation(5.0, (0.2, -0.15, 0.03)))
    lad.inject("degrade", 6.0)
    lad.inject("fail", 14.0)
    rng = np.random.default_rng(7)
    out = _drive(w, lad, rng)
    nominal = [(s, m) for s, m in out if s.t < 6.0]
    degraded = [(s, m) for s, m in out if 6.0 <= s.t < 14.0 and m is not None]
    failed = [(s, m) for s, m in out if s.t >= 14.0]
    assert nominal and degraded and failed
    bias = np.mean([m.z - s.pose for s, m in degraded], axis=0)
    np.testing.assert_allclose(bias, [0.2, -0.15, 0.03], atol=0.01)
    assert all(m.valid for _, m in degraded)
    assert all(m is not None and not m.valid for _, m in failed)
    np.testing.assert_array_equal(degraded[0][1].R.shape, (3, 3))


def test_ladar_ranges_against_a_hand_built_room():
    room = World(polygon_segments([(-2, -1), (3, -1), (3, 1), (-2, 1)]))
    lad = Ladar(beams=4, fov=2 * math.pi, sigma_r=0.01)  # beams at -pi, -pi/2, 0, pi/2
    rng = np.random.default_rng(8)
    scans = np.array([lad.scan(_state(x=0.0, y=0.0, theta=0.0), room, rng).ranges for _ in range(2000)])
    np.testing.assert_allclose(scans.mean(axis=0), [2.0, 1.0, 3.0, 1.0], atol=0.002)
    np.testing.assert_allclose(scans.std(axis=0), 0.01, rtol=0.08)
    # heading rotates the fan: facing +y, beam 2 (straight ahead) reads the north wall
    r = lad.scan(_state(x=0.0, y=0.0, theta=math.pi / 2), room, rng).ranges
    assert r[2] == pytest.approx(1.0, abs=0.05) and r[0] == pytest.approx(1.0, abs=0.05)
    far = Ladar(beams=4, max_range=1.5).scan(_state(x=0.0, y=0.0, theta=0.0), room, rng).ranges
    assert np.isinf(far[[0, 2]]).all()


def test_ladar_scan_to_scan_mode_measures_the_motion_with_calibrated_noise():
    w = paper_world()
    rng = np.random.default_rng(9)
    lad = Ladar(mode="scan")
    assert lad.kind == "velocity"
    out = _drive(w, lad, rng, legs=(("start", "c1"),))
    good = [(s, m) for s, m in out if m is not None]
    assert len(good) >= 0.6 * len(out)
    assert all(m.kind == "velocity" and m.z.shape == (2,) for _, m in good)
    err = np.array([m.z - [s.v, s.omega] for s, m in good])
    # the increment's rates over the scan interval: within a few cm/s and rad/s of the motion
    rms = np.sqrt((err**2).mean(axis=0))
    assert rms[0] < 0.05 and rms[1] < 0.1
    # and its advertised R covers that error (the calibrated noise, consistent to a factor ~2)
    nees = np.mean([e @ np.linalg.solve(m.R, e) / 2 for e, (_, m) in zip(err, good, strict=True)])
    assert 0.3 < nees < 2.0


def test_pose_covariance_propagation_by_hand():
    from gnc.runtime.sensors import _propagate

    a = np.array([0.0, 0.0, math.pi / 2])
    inc = np.array([1.0, 0.0, 0.0])
    cov_inc = np.diag([0.01, 0.04, 0.0])
    # heading +90 degrees: the increment's x variance becomes world y variance, and vice versa
    np.testing.assert_allclose(_propagate(a, inc, np.zeros((3, 3)), cov_inc), np.diag([0.04, 0.01, 0.0]), atol=1e-15)
    # a heading variance at a turns into lateral variance |inc|^2 var(theta) at the end
    cov = _propagate(np.zeros(3), inc, np.diag([0.0, 0.0, 0.01]), np.zeros((3, 3)))
    assert cov[1, 1] == pytest.approx(0.01) and cov[0, 0] == pytest.approx(0.0)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    schedule=st.lists(st.tuples(st.sampled_from(["fail", "degrade"]), st.floats(0.0, 10.0)), max_size=3),
)
def test_same_seed_same_measurements_under_any_injection(seed, schedule):
    w = paper_world()

    def run():
        sensors = default_sensors()
        for s in sensors:
            for mode, t in schedule:
                s.inject(mode, t)
        rng = np.random.default_rng(seed)
        rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        ctrl = WaypointController.for_leg(w.leg("start", "c1"))
        zs = []
        for k in range(60):
            rover.step(0.05, ctrl.command(rover.state))
            for s in sensors:
                if k % round(20 / s.rate_hz) == 0:
                    m = s.measure(rover.state, w, rng)
                    zs.append(None if m is None else (m.sensor, m.valid, m.z.tolist()))
                    if m is not None and m.t >= min((t for mode, t in schedule if mode == "fail"), default=math.inf):
                        assert not m.valid
        return zs

    assert run() == run()


def test_ladar_set_prior_warm_start_and_recovery_from_an_offset():
    w = paper_world()
    rng = np.random.default_rng(10)
    lad = Ladar()
    state = _state(x=2.0, y=0.1, theta=0.2)
    lad.set_prior(state.pose + np.array([0.15, -0.1, 0.05]))
    m = lad.measure(state, w, rng)
    assert m is not None and m.valid
    err = m.z - state.pose
    assert np.abs(err[:2]).max() < 0.01 and abs(err[2]) < 0.005
    with pytest.raises(ValueError, match="shape"):
        lad.set_prior(np.zeros(2))


class _NoisyLadar(Ladar):
    """A fault-free LADAR whose scans carry ``k`` times its range noise: the measurements of a
    ``noise(k)`` fault without the fault object."""

    def __init__(self, k, **kw):
        super().__init__(**kw)
        self._k = k

    def scan(self, state, world, rng, noise_scale=1.0):
        return super().scan(state, world, rng, self._k * noise_scale)


@pytest.mark.parametrize("mode, k", [("map", 5.0), ("scan", 12.0)])
def test_ladar_processing_depends_on_a_fault_only_through_its_scans(mode, k):
    # a sensor knows its nominal noise, not an injected fault's: the same noisy scans must give the
    # same accepted and rejected matches and the same outputs whatever the fault object says
    w = paper_world()
    faulty = Ladar(mode=mode)
    faulty.inject("noise", 0.0, severity=k)
    plain = _NoisyLadar(k, mode=mode)
    legs = (("start", "c1"),)
    a = _drive(w, faulty, np.random.default_rng(11), legs)
    b = _drive(w, plain, np.random.default_rng(11), legs)
    assert len(a) == len(b) > 40
    for (sa, ma), (sb, mb) in zip(a, b):
        assert sa == sb and (ma is None) == (mb is None)
        if ma is not None:
            assert ma.valid and mb.valid
            np.testing.assert_array_equal(ma.z, mb.z)
            np.testing.assert_array_equal(ma.R, mb.R)
    # the nominal acceptance test rejects some of these matches (their residual is the fault's)
    assert any(m is None for _, m in a[1:])


def test_a_stuck_output_freezes_its_covariance_too():
    # the odometry's R follows its reading (the slip term): a frozen reading with an R computed
    # from the motion it no longer reports would tell the filters about that motion
    odo = Odometry()
    odo.inject("stuck", 1.0)
    rng = np.random.default_rng(9)
    ts = np.arange(0, 3.0, 0.05)
    ms = [odo.measure(_state(t=t, v=0.5 * t, omega=0.4 * t), None, rng) for t in ts]
    last = ms[np.searchsorted(ts, 1.0 - 1e-9) - 1]
    held = [m for t, m in zip(ts, ms) if t >= 1.0 - 1e-9]
    assert held and all(np.array_equal(m.z, last.z) for m in held)
    assert all(np.array_equal(m.R, last.R) and np.array_equal(m.R_gain, last.R_gain) for m in held)
    # not trivially: the same sensor's live R grows with the speed and turn rate
    live = Odometry().measure(_state(t=2.9, v=1.45, omega=1.16), None, np.random.default_rng(9))
    assert live.R[1, 1] > 1.5 * last.R[1, 1]
