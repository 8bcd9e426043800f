"""Health levels, the derived-health rule table, and the voting health monitor."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from gnc.runtime.driver import DriverConfig, drive
from gnc.runtime.faults import Degradation, Injection
from gnc.runtime.health import (
    PAPER_SYSTEM_HEALTH,
    AllOf,
    AnyOf,
    Compare,
    Health,
    HealthConfig,
    HealthMonitor,
    Not,
    RuleTable,
    derived_health,
    healthy_set,
)
from gnc.runtime.kalman import FilterBank
from gnc.runtime.sensors import Ladar, default_sensors
from gnc.runtime.types import Measurement
from gnc.runtime.world import paper_world

G, F, P, X = Health.GOOD, Health.FAIR, Health.POOR, Health.FAILED


def test_levels_are_ordered():
    assert X < P < F < G
    assert sorted([G, X, F, P]) == [X, P, F, G]


def test_paper_rule_over_every_combination():
    for gps, ladar, odo in itertools.product(Health, repeat=3):
        if gps == G and (ladar >= F or odo >= F):
            expected = G
        elif ladar >= F and odo >= F:
            expected = F
        else:
            expected = P
        got = derived_health(PAPER_SYSTEM_HEALTH, {"gps": gps, "ladar": ladar, "odometry": odo})
        assert got == expected, (gps, ladar, odo)
    assert PAPER_SYSTEM_HEALTH.variables() == {"gps", "ladar", "odometry"}


def test_rule_table_first_match_wins_and_conditions_compose():
    rule = RuleTable(
        cases=(
            (G, Not(AnyOf((Compare("a", "<", G), Compare("b", "<=", P))))),
            (F, AllOf(())),
        ),
        default=X,
    )
    assert derived_health(rule, {"a": G, "b": F}) == G
    assert derived_health(rule, {"a": F, "b": G}) == F  # the empty conjunction holds
    assert derived_health(RuleTable(cases=((G, AnyOf(())),), default=P), {}) == P
    with pytest.raises(KeyError, match="'c'"):
        derived_health(RuleTable(cases=((G, Compare("c", "==", G)),), default=P), {"a": G})
    with pytest.raises(ValueError, match="op"):
        Compare("a", "=", G)


def test_healthy_set_takes_the_best_available_tier():
    assert healthy_set({"gps": G, "ladar": F, "odometry": G}) == {"gps", "odometry"}
    assert healthy_set({"gps": X, "ladar": F, "odometry": P}) == {"ladar"}
    assert healthy_set({"gps": X, "ladar": P, "odometry": P}) == {"ladar", "odometry"}
    assert healthy_set({"gps": X, "ladar": X}) == frozenset()


def _position(sensor, t, z, valid=True):
    return Measurement(sensor, "position", t, np.asarray(z, float), np.eye(2) * 1e-3, valid)


def test_invalid_output_for_fail_after_seconds_is_failed_forever():
    bank = FilterBank([("a", "position"), ("b", "position")], np.zeros(5), np.eye(5) * 0.01)
    cfg = HealthConfig(fail_after=1.0)
    mon = HealthMonitor(bank, cfg)
    rng = np.random.default_rng(0)
    t = 0.0
    levels_seen = []
    for step in range(100):
        t = 0.1 * step
        for name in ("a", "b"):
            valid = not (name == "a" and 3.0 <= t < 6.0)
            m = _position(name, t, rng.normal(0, 0.03, 2), valid)
            bank.update(m)
        levels_seen.append(mon.evaluate(t)["a"])
    # Last valid output of "a" at 2.9 s: FAILED at 3.9 s, and it stays FAILED after "a" recovers.
    fail_index = levels_seen.index(X)
    assert 0.1 * fail_index == pytest.approx(3.9)
    assert all(level == X for level in levels_seen[fail_index:])
    assert mon.levels["b"] == G
    (change,) = mon.changes
    assert change.sensor == "a" and change.old == G and change.new == X


def test_config_is_checked():
    with pytest.raises(ValueError):
        HealthConfig(fair_threshold=20.0, poor_threshold=10.0)
    with pytest.raises(ValueError):
        HealthConfig(hold_time=-1.0)


# ---------------------------------------------------------------------------- fault scenarios in closed loop


WORLD = paper_world()
ROUTE = ["start", "c1", "p1"]
CONFIG = DriverConfig()
# Detection latency of a failure: the vote needs fail_after seconds without valid output, counted
# from the last valid sample (up to one GPS period before the injection), and runs every
# health_period: FAILED within fail_after + health_period of the injection.
FAIL_LATENCY = CONFIG.health.fail_after + CONFIG.health_period
# A degradation (noise x5 plus bias) shows in the NIS statistics within a fraction of their 2 s
# time constant, then needs hold_time: measured ~1.0-1.2 s; bound 2.5 s.
DEGRADE_LATENCY = 2.5


def _run(sensor, mode, t, seed):
    return drive(WORLD, ROUTE, default_sensors(), [Injection(sensor, mode, t)], seed=seed, config=CONFIG)


def _first_change(result, sensor):
    return next(c for c in result.changes if c.sensor == sensor)


@pytest.mark.parametrize("t_inject", [5.0, 17.0])
def test_gps_failure_is_voted_failed_within_latency_and_never_comes_back(t_inject):
    for seed in (0, 1):
        result = _run("gps", "fail", t_inject, seed)
        change = _first_change(result, "gps")
        assert change.new == X
        assert t_inject < change.t <= t_inject + FAIL_LATENCY + 1e-9
        cols = result.trace.columns
        after = cols["t"] >= change.t
        assert np.all(cols["health_gps"][after] == X)
        assert np.all(cols["health_ladar"] == G) and np.all(cols["health_odometry"] == G)
        # GPS failed, LADAR and odometry good: the paper's rule gives FAIR.
        assert result.final_system_health == F
        assert np.all(cols["selected"][after] == 6)  # the LADAR + odometry filter


@pytest.mark.parametrize("t_inject", [5.0, 17.0])
def test_gps_degradation_is_voted_fair_or_poor_not_failed(t_inject):
    for seed in (0, 1):
        result = _run("gps", "degrade", t_inject, seed)
        change = _first_change(result, "gps")
        assert t_inject < change.t <= t_inject + DEGRADE_LATENCY
        cols = result.trace.columns
        assert result.final_health["gps"] in (F, P)
        assert not np.any(cols["health_gps"] == X)
        assert np.all(cols["health_ladar"] == G) and np.all(cols["health_odometry"] == G)


@pytest.mark.parametrize("sensor", ["ladar", "odometry"])
@pytest.mark.parametrize("mode", ["fail", "degrade"])
def test_ladar_or_odometry_fault_keeps_the_estimate_in_the_corridor(sensor, mode):
    for t_inject in (5.0, 17.0):
        result = _run(sensor, mode, t_inject, seed=0)
        assert result.completed, result.legs
        cols = result.trace.columns
        half_widths = np.array([WORLD.leg(a, b).half_width for a, b in itertools.pairwise(ROUTE)])
        est_error = np.hypot(cols["est_x"] - cols["true_x"], cols["est_y"] - cols["true_y"])
        assert np.all(est_error < half_widths[cols["leg"]])
        assert np.all(cols["deviation"] < half_widths[cols["leg"]])
        # The fault is noticed, and only that sensor is blamed.
        assert _first_change(result, sensor).new <= (X if mode == "fail" else F)
        assert {c.sensor for c in result.changes} == {sensor}
        assert result.final_state.y == pytest.approx(4.0, abs=0.15)  # reached p1, as in the paper


def test_a_slow_sensor_is_not_failed_for_being_slow():
    # A 0.5 Hz position sensor: 2 s between outputs is its rate, not a failure (fail_periods = 3).
    bank = FilterBank([("slow", "position"), ("b", "position")], np.zeros(5), np.eye(5) * 0.01)
    mon = HealthMonitor(bank, HealthConfig(fail_after=1.0, fail_periods=3.0), periods={"slow": 2.0, "b": 0.1})
    rng = np.random.default_rng(1)
    for step in range(200):
        t = 0.1 * step
        bank.update(_position("b", t, rng.normal(0, 0.03, 2)))
        if step % 20 == 0 and t < 12.0:
            bank.update(_position("slow", t, rng.normal(0, 0.03, 2)))
        levels = mon.evaluate(t)
        if t < 16.0:
            assert levels["slow"] == G, t
    # Last output at 10 s: 3 intervals of 2 s later it is FAILED.
    assert mon.changes[0].sensor == "slow" and mon.changes[0].t == pytest.approx(16.0)


@pytest.mark.parametrize("sensor, mild, small, large", [("gps", 0.25, F, P), ("ladar", 0.1, F, P)])
def test_degradations_land_in_fair_or_poor_by_their_size(sensor, mild, small, large):
    # severity scales the degradation (noise x (1 + 4 s), bias x s): 1 is the full fault; mild is a
    # bias the other sensors can just see (the LADAR's 2 cm bias against the GPS's 2 cm noise).
    for severity, expected in ((mild, small), (1.0, large)):
        for seed in (0, 1):
            sensors = default_sensors()
            next(s for s in sensors if s.name == sensor).inject("degrade", 8.0, severity=severity)
            result = drive(WORLD, ROUTE, sensors, seed=seed, config=CONFIG)
            assert result.final_health[sensor] == expected, (severity, seed)
            assert {c.sensor for c in result.changes} == {sensor}


def test_a_marginal_gps_bias_is_not_blamed_on_the_ladar():
    # A tenth of the GPS degradation is within the vote's tolerance: nobody is lowered, in
    # particular not the LADAR that disagrees with the slightly biased GPS.
    for seed in (0, 1, 2):
        sensors = default_sensors()
        sensors[0].inject("degrade", 8.0, severity=0.1)
        assert drive(WORLD, ROUTE, sensors, seed=seed, config=CONFIG).changes == ()


def test_the_paper_rule_is_compiled_from_the_missions_own_rule():
    """The vote's rule is the mission's ``state ... dependent`` rule, not a hand-written copy."""
    from pathlib import Path

    from gnc.pipeline import analyse_file
    from gnc.runtime.health import compile_rule

    net = analyse_file(Path(__file__).resolve().parents[2] / "examples" / "two_sites.gn").network
    rule = compile_rule(net, "system_health")
    for gps, ladar, odo in itertools.product(Health, repeat=3):
        healths = {"gps": gps, "ladar": ladar, "odometry": odo}
        want = (Health.GOOD if gps == Health.GOOD and (ladar >= Health.FAIR or odo >= Health.FAIR)
                else Health.FAIR if ladar >= Health.FAIR and odo >= Health.FAIR else Health.POOR)
        assert derived_health(rule, healths) == want == derived_health(PAPER_SYSTEM_HEALTH, healths)


def test_compile_rule_inlines_dependent_variables_and_rejects_what_a_vote_cannot_read():
    import pytest as _pytest

    from gnc.pipeline import analyse_text
    from gnc.runtime.health import compile_rule

    text = """use rover
state nav : dependent Health =
    GOOD if gps_health == GOOD
    POOR if ladar_health in {FAILED, POOR}
    FAIR otherwise
state sys : dependent Health =
    FAIR if nav == FAIR or odometry_health != GOOD
    GOOD if nav >= FAIR
    POOR otherwise
state where_h : dependent Health =
    GOOD if position.x <= 3
    POOR otherwise
goal A : achieve position at (1, 0)
"""
    net = analyse_text(text).network
    rule = compile_rule(net, "sys")
    for gps, ladar, odo in itertools.product(Health, repeat=3):
        nav = Health.GOOD if gps == Health.GOOD else Health.POOR if ladar <= Health.POOR else Health.FAIR
        want = Health.FAIR if nav == Health.FAIR or odo != Health.GOOD else Health.GOOD if nav >= Health.FAIR \
            else Health.POOR
        assert derived_health(rule, {"gps": gps, "ladar": ladar, "odometry": odo}) == want
    with _pytest.raises(ValueError, match="Linear"):
        compile_rule(net, "where_h")


def test_a_drifting_gps_is_not_blamed_on_the_ladar():
    # A GPS drifting at 2 cm/s: the filter of GPS and odometry (no heading sensor) bends its heading
    # to follow it and stays consistent, as does the filter of LADAR and odometry. Two leave-one-out
    # sets explain the evidence, so the LADAR is not blamed (isolation_threshold; the GPS is, once
    # the LADAR's heading refutes the other explanation, below); the rule that only asked for the
    # most consistent set by blame_margin lowered the healthy LADAR in seed 7 of
    # examples/two_sites.gn, and the estimate followed the GPS out of the corridor.
    for seed in (0, 7):
        result = drive(WORLD, ROUTE, default_sensors(), [Injection("gps", "drift", 8.0, 0.02)], seed=seed,
                       config=CONFIG)
        assert not any(c.sensor != "gps" for c in result.changes), result.changes
        cols = result.trace.columns
        assert np.all(np.hypot(cols["est_x"] - cols["true_x"], cols["est_y"] - cols["true_y"]) < 0.05)


def test_the_ladars_heading_breaks_the_tie_and_blames_a_drifting_gps():
    # The same GPS drift: excluding the GPS and excluding the LADAR both leave a consistent filter,
    # but the GPS and odometry filter bent its heading to follow the GPS, and the LADAR's heading
    # (which a LADAR position fault leaves alone) contradicts it (heading_long above
    # heading_refute): that explanation is refuted and the GPS is blamed, a few seconds after the
    # c1 turn. Without the heading's testimony (heading_refute = inf) nobody is.
    tie_broken = 0
    for seed in range(4):
        for refute, blamed in ((HealthConfig().heading_refute, {"gps"}), (math.inf, set())):
            result = drive(WORLD, ROUTE, default_sensors(), [Injection("gps", "drift", 8.0, 0.02)], seed=seed,
                           config=DriverConfig(health=HealthConfig(heading_refute=refute)))
            assert {c.sensor for c in result.changes} == blamed, (seed, refute, result.changes)
            tie_broken += any("heading refutes" in c.reason for c in result.changes)
    assert tie_broken == 4


@pytest.mark.parametrize("bias", [(0.0, 0.0, 0.02), (0.06, -0.08, 0.02), (0.06, -0.08, -0.02)])
def test_a_ladar_heading_fault_is_not_blamed_on_the_gps(bias):
    # The tie-break trusts a pose sensor's heading against the filter without it; a LADAR whose
    # heading itself is off (alone or with its position) must not turn that into blame of the
    # GPS: the refutation only removes a rival when excluding the accused leaves a consistent set,
    # which a faulty LADAR inside it prevents. (Measured: 0 wrong blames in 10 seeds per bias.)
    for seed in (0, 1, 2):
        sensors = default_sensors()
        sensors[1] = Ladar(degradation=Degradation(1.0, bias))
        sensors[1].inject("degrade", 8.0)
        result = drive(WORLD, ROUTE, sensors, seed=seed, config=CONFIG)
        assert {c.sensor for c in result.changes} <= {"ladar"}, (bias, seed, result.changes)
        assert "ladar" in {c.sensor for c in result.changes}, (bias, seed)
