"""A nominal drive (no fault) never degrades a sensor, on any reasonable route.

Routes: 3-5 sites, legs of 0.8-9 m in any direction (axis-aligned and diagonal, with reversals and
sharp turns), corridor half-widths 0.3-1 m; the world is :func:`world_from_route`'s. Regression for
Regression: an out-and-back route lost its end walls and pillars, and a turn in place lost the
LADAR's scan match for good.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.runtime.driver import drive
from gnc.runtime.sensors import Ladar, default_sensors
from gnc.runtime.types import RoverState
from gnc.runtime.world import Site, room_world, world_from_route

_HEADINGS = st.one_of(
    st.sampled_from([0.0, 0.5 * math.pi, math.pi, -0.5 * math.pi]),
    st.floats(-math.pi, math.pi, allow_nan=False),
)


@st.composite
def routes(draw):
    """``(sites, legs, route)`` for :func:`world_from_route` and :func:`drive`."""
    n = draw(st.integers(3, 5))
    points = [(0.0, 0.0)]
    for _ in range(n - 1):
        length = draw(st.floats(0.8, 9.0))
        heading = draw(_HEADINGS)
        x, y = points[-1]
        points.append((round(x + length * math.cos(heading), 2), round(y + length * math.sin(heading), 2)))
    names = [f"s{i}" for i in range(n)]
    widths = [draw(st.floats(0.3, 1.0)) for _ in range(n - 1)]
    legs = [(names[i], names[i + 1], round(widths[i], 2)) for i in range(n - 1)]
    return dict(zip(names, points)), legs, names


def _assert_nominal(sites, legs, route, seed):
    world = world_from_route(sites, legs)
    result = drive(world, route, default_sensors(), seed=seed)
    assert result.changes == (), [str(c) for c in result.changes]
    assert all(level.name == "GOOD" for level in result.final_health.values())
    assert result.completed, [(leg.leg, leg.arrived, leg.max_deviation) for leg in result.legs]


# Random sampling: 12 new routes and seeds per run (bench/nominal_hunt.py flies hundreds offline).
@settings(max_examples=12, deadline=None)
@given(routes(), st.integers(0, 2**16))
def test_a_nominal_drive_never_degrades_a_sensor(case, seed):
    sites, legs, route = case
    _assert_nominal(sites, legs, route, seed)


@pytest.mark.parametrize(
    "sites, legs",
    [
        # out and back with a wider return corridor (examples/timed_survey.gn, camera_pan.gn)
        ({"a": (0.0, 0.0), "b": (10.0, 0.0), "c": (0.5, 0.0)}, [("a", "b", 0.5), ("b", "c", 1.0)]),
        ({"a": (0.0, 0.0), "b": (5.0, 2.0), "c": (0.0, 0.01)}, [("a", "b", 0.5), ("b", "c", 1.0)]),
        # a reversal through the start: a turn in place at s1 (the LADAR used to lose its match)
        (
            {"s0": (0.0, 0.0), "s1": (0.0, 3.44), "s2": (0.0, -1.96), "s3": (1.81, 0.79)},
            [("s0", "s1", 0.6), ("s1", "s2", 0.74), ("s2", "s3", 0.98)],
        ),
    ],
    ids=["long-out-and-back", "diagonal-out-and-back", "reversal"],
)
def test_regression_routes(sites, legs):
    _assert_nominal(sites, legs, list(sites), seed=2)


@pytest.mark.parametrize(
    "sites, legs, seed",
    [
        # a turn in place at s2 (1 rad/s): the odometry's yaw slip, 2.5 standard deviations off, is
        # correlated over seconds; weighed as white noise it made the filters with odometry so sure
        # of the turn rate that they gated out the LADAR, and the vote lowered the odometry at 16.4 s
        ({"s0": (0.0, 0.0), "s1": (-5.5, -0.22), "s2": (-1.24, -3.39), "s3": (-2.17, -3.39), "s4": (6.28, -4.79)},
         [("s0", "s1", 0.38), ("s1", "s2", 0.36), ("s2", "s3", 0.99), ("s3", "s4", 0.35)], 52),
        # a long straight drive: the odometry's speed drift (tau 60 s) grows from zero; averaged down
        # as white noise it made the same filters over-confident in speed (odometry FAIR at 60.6 s)
        ({"s0": (0.0, 0.0), "s1": (0.0, -7.81), "s2": (0.0, -16.65), "s3": (0.0, -19.29), "s4": (-8.61, -19.29)},
         [("s0", "s1", 0.55), ("s1", "s2", 0.9), ("s2", "s3", 0.36), ("s3", "s4", 0.37)], 82),
    ],
    ids=["turn-in-place-yaw-slip", "long-drive-speed-drift"],
)
def test_regression_correlated_odometry_errors(sites, legs, seed):
    _assert_nominal(sites, legs, list(sites), seed=seed)


def test_out_and_back_legs_are_furnished_once_with_end_walls():
    out_and_back = world_from_route({"a": (0.0, 0.0), "b": (10.0, 0.0)}, [("a", "b", 0.5), ("b", "a", 1.0)])
    single = world_from_route({"a": (0.0, 0.0), "b": (10.0, 0.0)}, [("a", "b", 1.0)])
    assert np.array_equal(out_and_back.segments, single.segments)
    assert [leg.half_width for leg in out_and_back.legs] == [0.5, 1.0]  # the legs keep their own corridors
    # end walls close both sites: a beam along the leg from either end hits within the wall clearance
    for x, angle in ((0.0, math.pi), (10.0, 0.0)):
        r = out_and_back.cast_rays(np.array([x, 0.0]), np.array([angle]), 10.0)[0]
        assert r == pytest.approx(2.0)  # half_width 1 + wall_clearance 1


def test_room_world_gives_the_ladar_an_accurate_match():
    world = room_world(Site("start", 2.0, -1.0))
    assert world.legs == () and set(world.sites) == {"start"}
    lad = Ladar()
    rng = np.random.default_rng(0)
    for k in range(5):
        state = RoverState(t=0.2 * k, x=2.0, y=-1.0, theta=0.3, v=0.0, omega=0.0)
        m = lad.measure(state, world, rng)
        assert m is not None and m.valid
        assert np.all(np.abs(m.z - [2.0, -1.0, 0.3]) < 0.02)
    with pytest.raises(ValueError, match="half_size"):
        room_world(Site("start", 0.0, 0.0), half_size=1.0)
