"""The runtime driver: injection parsing, trace and plot files, and properties of any fault schedule."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.diagnostics import GncError
from gnc.runtime.driver import drive
from gnc.runtime.faults import Injection, parse_injection, parse_injections
from gnc.runtime.plots import plot_health, plot_position
from gnc.runtime.health import Health
from gnc.runtime.sensors import default_sensors
from gnc.runtime.world import paper_world

WORLD = paper_world()
SENSORS = ("gps", "ladar", "odometry")


def _codes(err: GncError) -> list[str]:
    return [d.code for d in err.diagnostics]


@pytest.mark.parametrize(
    "text, expected",
    [
        ("gps_fail@t=40", Injection("gps", "fail", 40.0)),
        ("ladar_degrade@t=12.5", Injection("ladar", "degrade", 12.5)),
        (" odometry_fail@t=0 ", Injection("odometry", "fail", 0.0)),
        ("gps_2_degrade@t=1e1", Injection("gps_2", "degrade", 10.0)),
        ("ladar_drift(0.02)@t=10", Injection("ladar", "drift", 10.0, 0.02)),
        ("odometry_stuck@t=12", Injection("odometry", "stuck", 12.0)),
        ("gps_dropout(inf)@t=3", Injection("gps", "dropout", 3.0, float("inf"))),
        ("gps_intermittent(0.5)@t=3", Injection("gps", "intermittent", 3.0, 0.5)),
        ("gps_noise(4)@t=3", Injection("gps", "noise", 3.0, 4.0)),
        ("gps_bias(0.25)@t=3", Injection("gps", "bias", 3.0, 0.25)),
        ("gps_degrade(0.5)@t=3", Injection("gps", "degrade", 3.0, 0.5)),
    ],
)
def test_parse_injection(text, expected):
    assert parse_injection(text) == expected
    assert parse_injection(str(expected)) == expected


@pytest.mark.parametrize(
    "text, code",
    [
        ("gps_fail", "RT001"),
        ("gps@t=3", "RT001"),
        ("_fail@t=3", "RT001"),
        ("gps_fail@40", "RT001"),
        ("gps_fial@t=3", "RT002"),
        ("gps_break@t=3", "RT002"),
        ("gps_fail@t=soon", "RT003"),
        ("gps_fail@t=-1", "RT003"),
        ("gps_fail@t=inf", "RT003"),
        ("gps_fail@t=nan", "RT003"),
        ("gps_fail(2)@t=3", "RT007"),
        ("gps_noise(0.5)@t=3", "RT007"),
        ("gps_intermittent(2)@t=3", "RT007"),
        ("gps_bias(much)@t=3", "RT007"),
        ("gps_dropout(0)@t=3", "RT007"),
        ("gps_bias(0.1@t=3", "RT001"),
    ],
)
def test_bad_injections_have_stable_codes(text, code):
    with pytest.raises(GncError) as info:
        parse_injection(text)
    assert _codes(info.value) == [code]


def test_misspelt_mode_and_sensor_get_hints_and_all_errors_are_collected():
    with pytest.raises(GncError) as info:
        parse_injections(["gps_fial@t=3", "ladr_fail@t=4", "odometry_fail@t=x"], sensors=SENSORS)
    diags = info.value.diagnostics
    assert [d.code for d in diags] == ["RT002", "RT003", "RT004"]
    assert "did you mean 'fail'" in diags[0].help
    assert "did you mean 'ladar'" in diags[2].help
    assert parse_injections(["gps_fail@t=3"], sensors=SENSORS) == (Injection("gps", "fail", 3.0),)


def test_bad_route_is_a_diagnostic():
    with pytest.raises(GncError) as info:
        drive(WORLD, ["start", "c2"], default_sensors())
    assert _codes(info.value) == ["RT005"]
    with pytest.raises(GncError) as info:
        drive(WORLD, ["start", "p1"], default_sensors())
    assert _codes(info.value) == ["RT005"]
    with pytest.raises(GncError) as info:
        drive(WORLD, ["start", "c1"], default_sensors(), [Injection("compass", "fail", 1.0)])
    assert _codes(info.value) == ["RT004"]


def test_trace_and_plots_are_written(tmp_path):
    result = drive(WORLD, ["start", "c1", "p2"], default_sensors(), [Injection("gps", "fail", 8.0)], seed=2)
    assert result.completed
    csv_path, pq_path = tmp_path / "trace.csv", tmp_path / "trace.parquet"
    result.trace.write(csv_path)
    result.trace.write(pq_path)
    with open(csv_path, newline="") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert len(rows) == len(result.trace) + 1 > 100
    for name in ("t", "true_x", "f7_x", "f7_var_x", "selected", "health_gps", "system_health", "deviation"):
        assert name in header
    assert len(header) == 1 + 5 + 7 * 10 + 2 + 5 + 3 + 3
    t_col = header.index("t")
    assert [float(r[t_col]) for r in rows[1:4]] == pytest.approx([0.0, 0.1, 0.2])
    import pyarrow.parquet as pq

    table = pq.read_table(pq_path)
    assert table.num_rows == len(result.trace)
    np.testing.assert_array_equal(table.column("true_x").to_numpy(), result.trace.columns["true_x"])

    pos, health = tmp_path / "position.png", tmp_path / "health.png"
    plot_position(result, WORLD, pos)
    plot_health(result, health)
    for path in (pos, health):
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


injection_lists = st.lists(
    st.builds(
        Injection,
        st.sampled_from(SENSORS),
        st.sampled_from(["fail", "degrade"]),
        st.floats(min_value=0.0, max_value=14.0, allow_nan=False),
    ),
    max_size=4,
)


@settings(max_examples=12, deadline=None)
@given(injections=injection_lists, seed=st.integers(min_value=0, max_value=2**16))
def test_any_injection_schedule_runs_and_healths_only_decrease(injections, seed):
    # The first leg only (about 13 s), so that a dozen examples stay within a few seconds.
    result = drive(WORLD, ["start", "c1"], default_sensors(), injections, seed=seed)
    cols = result.trace.columns
    for name in [f"health_{s}" for s in SENSORS] + ["system_health"]:
        assert np.all(np.diff(cols[name]) <= 0), name
    for change in result.changes:
        assert change.new < change.old
    assert all(Health.FAILED <= v <= Health.GOOD for v in cols["system_health"])
    failed = {inj.sensor for inj in injections if inj.mode == "fail" and inj.t < result.final_state.t - 1.5}
    for sensor in failed:
        assert result.final_health[sensor] == Health.FAILED
    assert np.all(np.isfinite(cols["est_x"])) and np.all(np.isfinite(cols["est_y"]))


@settings(max_examples=3, deadline=None)
@given(injections=injection_lists, seed=st.integers(min_value=0, max_value=2**16))
def test_same_seed_gives_the_same_trace(injections, seed):
    a = drive(WORLD, ["start", "c1"], default_sensors(), injections, seed=seed)
    b = drive(WORLD, ["start", "c1"], default_sensors(), injections, seed=seed)
    assert a.trace.columns.keys() == b.trace.columns.keys()
    for name, col in a.trace.columns.items():
        np.testing.assert_array_equal(col, b.trace.columns[name], err_msg=name)
    assert a.changes == b.changes


def test_different_seeds_give_different_traces():
    a = drive(WORLD, ["start", "c1"], default_sensors(), seed=1)
    b = drive(WORLD, ["start", "c1"], default_sensors(), seed=2)
    assert not np.array_equal(a.trace.columns["f7_x"], b.trace.columns["f7_x"])


def test_rule_reading_a_missing_sensor_is_a_diagnostic():
    sensors = [s for s in default_sensors() if s.name != "odometry"]
    with pytest.raises(GncError) as info:
        drive(WORLD, ["start", "c1"], sensors)
    assert _codes(info.value) == ["RT006"]


def test_five_sensors_thirty_one_filters_fly_the_route_and_isolate_a_failure():
    from gnc.runtime.sensors import DGPS, Ladar, Odometry

    sensors = [DGPS("gps"), Ladar("ladar"), Odometry("odometry"), DGPS("gps2"), Odometry("odometry2")]
    result = drive(WORLD, ["start", "c1", "p1"], sensors, [Injection("gps", "fail", 6.0)], seed=4)
    assert result.completed
    assert len(result.trace.filters) == 31
    assert [(c.sensor, c.new) for c in result.changes] == [("gps", Health.FAILED)]
    # Afterwards the estimate comes from the filter of the four remaining sensors.
    after = result.trace.columns["t"] > result.changes[0].t
    expected = result.trace.filters.index("ladar+odometry+gps2+odometry2") + 1
    assert set(result.trace.columns["selected"][after].tolist()) == {expected}
