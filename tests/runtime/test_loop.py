"""The rover loop shared by the driver and the executive: event times, hook order, held command."""

from __future__ import annotations

import math

import pytest

from gnc.runtime.driver import DriverConfig, drive
from gnc.runtime.health import HealthConfig
from gnc.runtime.kalman import ProcessNoise
from gnc.runtime.loop import NoHooks, RoverLoop
from gnc.runtime.rover import Command, RoverLimits, RoverTruth
from gnc.runtime.sensors import default_sensors
from gnc.runtime.types import RoverState
from gnc.runtime.world import paper_world

WORLD = paper_world()


class _Log(NoHooks):
    """Logs every hook call; drives straight at 0.3 m/s until ``t_end``."""

    def __init__(self, loop: RoverLoop, t_end: float) -> None:
        self.loop, self.t_end, self.calls = loop, t_end, []

    def instant(self, t):
        self.calls.append(("instant", t))

    def measured(self, sensor, result):
        self.calls.append(("measured", self.loop.names[sensor]))

    def voted(self, t, levels):
        self.calls.append(("voted", t))

    def control(self, t):
        self.calls.append(("control", t))
        return Command(0.3, 0.0)

    def track(self, state):
        self.calls.append(("track", state.t))

    def record(self, t, state):
        self.calls.append(("record", t))

    def done(self, t):
        self.calls.append(("done", t))
        return t >= self.t_end


def _loop(seed=0, **periods):
    cfg = DriverConfig()
    return RoverLoop(
        WORLD, default_sensors(), (), seed, state0=RoverState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        rover_limits=RoverLimits(), model_limits=RoverLimits(), truth=RoverTruth(), noise=ProcessNoise(),
        initial_sigma=cfg.initial_sigma, health=HealthConfig(),
        control_period=periods.get("control", 0.1), health_period=periods.get("health", 0.2),
        record_period=periods.get("record", 0.1),
    )


def _times(calls, kind, value=None):
    return [t for k, t in calls if k == kind] if value is None else \
        [i for i, (k, v) in enumerate(calls) if k == kind and v == value]


def test_events_are_exact_multiples_of_each_period_in_the_stated_order():
    loop = _loop(control=0.1, health=0.25, record=0.5)
    log = _Log(loop, 2.0)
    loop.run(log)
    calls = log.calls
    instants = _times(calls, "instant")
    assert instants[0] == 0.0 and instants == sorted(instants) and len(set(instants)) == len(instants)
    # every instant is an event time of some period (sensors 5, 5, 20 Hz; control, vote, record)
    periods = [0.2, 0.2, 0.05, 0.1, 0.25, 0.5]
    for t in instants:
        assert any(abs(t / p - round(t / p)) < 1e-6 for p in periods), t
    assert _times(calls, "voted") == pytest.approx([0.25 * k for k in range(9)])
    assert _times(calls, "control") == pytest.approx([0.1 * k for k in range(21)])
    assert _times(calls, "record") == pytest.approx([0.5 * k for k in range(5)])
    # sensors: one measurement per period (gps and ladar 5 Hz, odometry 20 Hz) over [0, 2] s
    names = [v for k, v in calls if k == "measured"]
    assert names.count("gps") == 11 and names.count("ladar") == 11 and names.count("odometry") == 41
    # within one instant: instant, measurements (in sensor order), vote, control, track, record, done
    rank = {"instant": 0, "measured": 1, "voted": 2, "control": 3, "track": 4, "record": 5, "done": 6}
    instant = []
    for kind, value in calls + [("instant", math.inf)]:
        if kind == "instant" and instant:
            ranks = [rank[k] for k, _ in instant]
            assert ranks == sorted(ranks), instant
            sensors = [v for k, v in instant if k == "measured"]
            assert sensors == sorted(sensors, key=loop.names.index)
            assert [k for k, _ in instant].count("track") == 1 and instant[-1][0] == "done"
            instant = []
        instant.append((kind, value))


def test_the_command_is_held_between_control_steps_and_the_bank_follows_it():
    loop = _loop()
    loop.run(_Log(loop, 3.0))
    state = loop.rover.state
    assert loop.command == Command(0.3, 0.0)
    assert state.t == pytest.approx(3.0)
    assert 0.5 < state.x < 0.9  # accelerates at 1 m/s^2 to 0.3 m/s, less slip
    assert abs(loop.bank.x[loop.selected, 0] - state.x) < 0.05


def test_the_same_seed_flies_the_same_loop_and_another_seed_does_not():
    runs = []
    for seed in (3, 3, 4):
        loop = _loop(seed)
        loop.run(_Log(loop, 2.0))
        runs.append((loop.rover.state, loop.bank.x.copy()))
    assert runs[0][0] == runs[1][0] and (runs[0][1] == runs[1][1]).all()
    assert runs[0][0] != runs[2][0]


def test_the_driver_flies_the_loop_leg_by_leg():
    result = drive(WORLD, ["start", "c1", "p1"], default_sensors(), seed=1, config=DriverConfig())
    assert [leg.leg for leg in result.legs] == ["start->c1", "c1->p1"]
    first, second = result.legs
    assert first.arrived and second.arrived
    assert second.t_start == first.t_end  # the next leg starts at the instant the previous one ended
    legs = result.trace.columns["leg"]
    t = result.trace.columns["t"]
    assert set(legs[t < first.t_end - 1e-9]) == {0} and set(legs[t > first.t_end + 1e-9]) == {1}
