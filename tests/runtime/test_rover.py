"""Rover kinematics against closed forms; the waypoint controller reaches waypoints; stop brings it to rest."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.runtime.rover import STOP, Command, Rover, RoverLimits, WaypointController, drive_leg, wrap_angle
from gnc.runtime.types import RoverState
from gnc.runtime.world import paper_world

REST = RoverState(t=0.0, x=0.0, y=0.0, theta=0.0, v=0.0, omega=0.0)


def test_straight_line_with_acceleration_ramp_matches_the_sum():
    # a = 1 m/s^2, h = 0.01 s: v_k = min(k a h, 0.5) and x = sum_k v_k h (the speed is updated, then held)
    rover = Rover(REST, RoverLimits(accel_max=1.0), step_s=0.01)
    rover.step(2.0, Command(0.5, 0.0))
    expected = sum(min(k * 0.01, 0.5) * 0.01 for k in range(1, 201))
    assert rover.state.x == pytest.approx(expected, abs=1e-12)
    assert rover.state.y == 0.0 and rover.state.v == 0.5 and rover.state.t == pytest.approx(2.0)


def test_constant_turn_is_an_exact_circle():
    v, w = 0.5, 0.5  # radius v / w = 1 m about (0, 1)
    rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, v, w), step_s=0.01)
    for _ in range(10):
        rover.step(math.tau / w / 10, Command(v, w))
        s = rover.state
        assert math.hypot(s.x, s.y - 1.0) == pytest.approx(1.0, abs=1e-12)
    assert (rover.state.x, rover.state.y) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert rover.state.theta == pytest.approx(0.0, abs=1e-9)


def test_commands_are_clipped_to_the_limits():
    rover = Rover(REST, RoverLimits(v_max=1.0, omega_max=0.8, accel_max=10.0, alpha_max=10.0))
    rover.step(3.0, Command(5.0, -4.0))
    assert rover.state.v == 1.0 and rover.state.omega == -0.8


def test_stop_brings_the_rover_to_rest_within_v_over_a():
    rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, 1.0, 0.3), RoverLimits(accel_max=0.5, alpha_max=3.0))
    t = 0.0
    while not rover.at_rest:
        rover.step(0.05, STOP)
        t += 0.05
        assert t < 10.0
    assert t == pytest.approx(1.0 / 0.5, abs=0.06)
    # braking distance v^2 / (2 a) = 1 m, up to the discrete ramp
    assert rover.state.x == pytest.approx(1.0, abs=0.02)
    x_rest = rover.state.x
    rover.step(1.0, STOP)
    assert rover.state.x == x_rest


@pytest.mark.parametrize("branch", ["p1", "p2"])
def test_controller_drives_the_paper_route_inside_its_corridors(branch):
    w = paper_world()
    rover = Rover(REST)
    for a, b in (("start", "c1"), ("c1", branch)):
        leg = w.leg(a, b)
        ctrl = WaypointController.for_leg(leg, tolerance=0.1)
        xs = []
        t_end = rover.state.t + 60.0
        while rover.state.t < t_end:
            cmd = ctrl.command(rover.state)
            rover.step(0.05, cmd)
            xs.append((rover.state.x, rover.state.y))
            if cmd is STOP and rover.at_rest:
                break
        assert rover.at_rest
        assert ctrl.arrived(rover.state)
        assert ctrl.distance_to_goal(rover.state) < 0.05
        # the true path never leaves the leg's corridor (it turns on the spot at c1)
        assert np.max(leg.deviation(np.array(xs))) < 0.5 * leg.half_width
    assert rover.state.t < 40.0


@settings(max_examples=25, deadline=None)
@given(
    dx=st.floats(-0.2, 0.2),
    dy=st.floats(-0.2, 0.2),
    heading=st.floats(-math.pi, math.pi),
    gx=st.floats(-5.0, 5.0),
    gy=st.floats(-5.0, 5.0),
    tol=st.floats(0.05, 0.5),
)
def test_controller_reaches_any_waypoint_from_any_heading(dx, dy, heading, gx, gy, tol):
    if math.hypot(gx, gy) < 0.5:
        gx += 1.0
    rover = Rover(RoverState(0.0, dx, dy, heading, 0.0, 0.0))
    ctrl = WaypointController((0.0, 0.0), (gx, gy), tolerance=tol)
    final = drive_leg(rover, ctrl, dt=0.05, timeout=60.0)
    assert rover.at_rest
    assert ctrl.distance_to_goal(final) <= tol


def test_pose_array_and_validation():
    ctrl = WaypointController((0.0, 0.0), (1.0, 0.0))
    cmd = ctrl.command(np.array([0.0, 0.0, 0.0]))
    assert cmd.v > 0.0 and cmd.omega == pytest.approx(0.0)
    assert ctrl.command(np.array([0.0, 0.0, math.pi])).v == 0.0  # facing away: turn on the spot
    assert ctrl.command(np.array([0.99, 0.0, 0.0])) is STOP
    with pytest.raises(ValueError, match="shape"):
        ctrl.command(np.zeros(2))
    with pytest.raises(ValueError, match="tolerance"):
        WaypointController((0, 0), (1, 0), tolerance=0.0)
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="dt"):
            Rover(REST).step(bad, STOP)
    with pytest.raises(ValueError, match="v_max"):
        RoverLimits(v_max=0.0)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == math.pi
