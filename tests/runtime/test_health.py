"""Health levels, the derived-health rule table, and the voting health monitor."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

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
from gnc.runtime.types import Measurement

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
