"""Did the flight stay inside what the verified model admits?  The speed envelope of each leg.

The lowering gives every driven leg of length ``d`` a progress rate in the pose's
``speed in [lo, hi]`` (docs/lowering.md): in the model the rover arrives between ``d / hi`` and
``d / lo`` seconds after the leg started, and ``tau`` seconds into the leg it has progressed at
least ``min(d, lo * tau)``.  The simulated rover is not that abstraction: it accelerates from rest,
turns on the spot where the route turns, slips, and slows down on its approach.  With the
default ``speed in [1/10, 1]`` and the rover cruising at 0.5 m/s the abstraction covers it with a
wide margin; with a tight interval (``speed in [1/2, 1/2]``) it does not, and a goal's timeout the
model proves unreachable is reached in flight.  This module says so instead of letting a verified
*safe* silently not be about the flight:

* :func:`envelope_warnings` checks a finished flight.  A leg that arrived later than ``d / lo`` (or
  earlier than ``d / hi``), or that stopped driving behind the model's slowest rover (more than
  ``d - lo * tau`` from its target after ``tau`` seconds), is warning ``RT045``.
* :func:`speed_envelope_warnings` checks the mission before it flies: a lower speed bound above the
  speed the rover sustains under its slip and disturbance model is warning ``RT044``.
* :func:`leg_envelope_warnings` checks each leg before it flies: the model's rover progresses from
  the leg's first instant, while the built-in rover first turns on the spot towards the new leg
  (up to half a turn where the route doubles back), accelerates and slows down on its approach.
  The leg is flown once by the rover's nominal kinematics (its actuator limits and the executive's
  waypoint controller, no slip, no noise) from rest, heading along the leg that arrives at its
  start; that time (its turn and its drive each slowed by the rover's mean slip: the typical
  flight) above ``d / lo`` is warning ``RT044`` for that leg: most flights of the leg are slower
  than every rover of the model.

Leg times only matter to a verdict through clocks: a goal's ``duration``, a ``timing`` constraint,
or a degradation clock with a positive least rate (``ds in [1, 1]``).  A network without any of
these reads no leg time, so the model covers a slow or fast leg, and neither check warns (the
paper's mission: ``ds in [0, 1]``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from gnc.diagnostics import Diagnostic
from gnc.ir import goalnet as ir

if TYPE_CHECKING:
    from gnc.runtime.executive import LegReport, Mission

#: Slack of the post-flight check (s, and m at the rover's speed): the executive's control period
#: and the trace's sampling put a flight's arrival up to a control step late.
TIME_SLACK = 0.15

#: Cruise speed of the executive's waypoint controller (m/s), capped by the pose's ``hi``: the
#: flight commands it and :func:`speed_envelope_warnings` judges it, from this one constant.
CRUISE = 0.5


def reads_leg_times(net: ir.GoalNetwork) -> bool:
    """Does any verdict of the model depend on how long a leg takes?  (Clocks; see the module.)"""
    if net.timings or any(g.duration is not None for g in net.goals.values()):
        return True
    return any(isinstance(d, ir.ThresholdDegradation) and d.rate[0] > 0 for d in net.verify.degradations)


def model_speed(pose: ir.StateVar) -> tuple[float, float]:
    """The progress-rate bounds the lowering gives the pose's legs: its ``speed in [lo, hi]``, or
    ``[0, 1]`` when it declares none (as ``gnc.lowering.automata`` does)."""
    lo, hi = pose.speed or (0, 1)
    return float(lo), float(hi)


def _speed_text(lo: float, hi: float) -> str:
    return f"speed in [{lo:g}, {hi:g}]"


def envelope_warnings(mission: Mission, legs: tuple[LegReport, ...] | list[LegReport]) -> list[Diagnostic]:
    """``RT045`` for each driven leg whose timing the verified model does not admit."""
    net = mission.report.network
    if not reads_leg_times(net):
        return []
    lo, hi = model_speed(net.states[mission.pose])
    by_name = {(spec.goal, spec.leg.name): spec for spec in mission.legs.values() if spec.leg is not None}
    out: list[Diagnostic] = []
    for leg in legs:
        spec = by_name.get((leg.goal, leg.leg))
        if spec is None:
            continue
        d = spec.leg.length
        slow = d / lo if lo > 0 else math.inf
        fast = d / hi
        if leg.t_arrived is not None:
            tau = leg.t_arrived - leg.t_start
            if tau > slow + TIME_SLACK:
                out.append(_departure(leg, f"arrived {tau:.2f} s after it started; the verified model's rover "
                                      f"({_speed_text(lo, hi)}, {d:.3g} m) arrives within {slow:.2f} s"))
            elif tau < fast - TIME_SLACK:
                out.append(_departure(leg, f"arrived {tau:.2f} s after it started; the verified model's rover "
                                      f"({_speed_text(lo, hi)}, {d:.3g} m) needs at least {fast:.2f} s"))
        elif not leg.arrived:
            tau = leg.t_end - leg.t_start
            behind = leg.final_error - max(0.0, d - lo * tau)
            if behind > lo * TIME_SLACK + 1e-9:
                out.append(_departure(leg, f"stopped driving {tau:.2f} s after it started, {leg.final_error:.2f} m "
                                      f"from its target; the verified model's slowest rover "
                                      f"({_speed_text(lo, hi)}) is within {max(0.0, d - lo * tau):.2f} m by then"))
    return out


def _departure(leg: LegReport, what: str) -> Diagnostic:
    return Diagnostic("RT045", f"the flight left the verified model's speed envelope: {leg.goal} on leg {leg.leg} "
                      f"{what}", severity="warning",
                      help="the verification does not cover this flight (the network's clocks read leg times); "
                           "widen the pose's speed interval to what the rover sustains (turns on the spot, "
                           "acceleration, slip), or loosen the time bounds")


def _flown_and_timed(pose: ir.StateVar | None, net: ir.GoalNetwork) -> bool:
    """A pose flown by the built-in rover (``controlled by waypoint``) in a network whose clocks
    read leg times: the only case the envelope checks are about."""
    return pose is not None and pose.controller is not None and pose.controller.func == "waypoint" \
        and reads_leg_times(net)


def _sustained(truth, cruise: float) -> float:
    """The ground speed the rover sustains at ``cruise`` with high probability: less its mean slip
    and three deviations of slip and disturbance."""
    return cruise * (1.0 - truth.slip - 3.0 * truth.slip_sd) - 3.0 * truth.v_noise


def speed_envelope_warnings(net: ir.GoalNetwork, truth=None) -> list[Diagnostic]:
    """``RT044`` when the pose's lower speed bound is above what the built-in rover sustains.

    The executive cruises at ``min(0.5, hi)`` m/s; the true rover's ground speed is that less its
    slip (mean ``slip`` and ``slip_sd``) and disturbance (``v_noise``).  The rover sustains
    ``v_cruise * (1 - slip - 3 slip_sd) - 3 v_noise`` with high probability; a ``lo`` above it means
    most flights are slower than every rover of the model.  Only for a pose flown by the built-in
    rover (``controlled by waypoint``) in a network whose clocks read leg times.  ``truth``: the
    flight's :class:`~gnc.runtime.rover.RoverTruth` (default: the binding over the defaults).
    ``gnc check`` and ``gnc run`` both call this."""
    pose = net.pose()
    if not _flown_and_timed(pose, net):
        return []
    from gnc.runtime.bindings import rover_truth
    from gnc.runtime.rover import RoverTruth

    lo, hi = model_speed(pose)
    truth = truth if truth is not None else rover_truth(net, RoverTruth())
    cruise = min(CRUISE, hi)
    sustained = _sustained(truth, cruise)
    if lo <= sustained:
        return []
    return [Diagnostic("RT044", f"the rover cannot hold {pose.name}'s {_speed_text(lo, hi)}: it cruises at "
                       f"{cruise:g} m/s and sustains about {max(sustained, 0.0):.3g} m/s under its slip and "
                       f"disturbance model, below the lower bound {lo:g} the verified model assumes",
                       span=pose.span, severity="warning",
                       help=f"lower the speed interval's lower bound to at most {max(sustained, 0.0):.3g} m/s "
                            "so the verification covers the built-in rover's flights, or loosen the network's "
                            "time bounds")]


def initial_heading(legs, start: tuple[float, float], starts_first) -> float:
    """The flight's initial heading: along the first leg the initial elaboration drives (the rover
    starts lined up, as in ``drive()``).  ``legs``: ``(goal, a, b)`` triples; ``starts_first(goal)``:
    does the goal start at the mission's first time point?"""
    for goal, a, b in legs:
        if a == start and a != b and starts_first(goal):
            return math.atan2(b[1] - a[1], b[0] - a[0])
    return 0.0


def leg_envelope_warnings(net: ir.GoalNetwork, legs, start: tuple[float, float], heading0: float,
                          truth=None, limits=None, control_period: float = 0.1) -> list[Diagnostic]:
    """``RT044`` for each leg the built-in rover cannot fly within the model's slowest arrival.

    ``legs``: ``(goal, a, b)`` triples, every leg an achieve-at goal on the pose may drive (over all
    tactic choices); ``start``, ``heading0``: the flight's initial point and heading.  A leg starts
    at rest, heading along a leg that ends at its start point (the largest turn over those), or
    ``heading0`` at the mission's start.  See the module docstring; silent when the network reads no
    leg time or the pose is not flown by the built-in rover, and when :func:`speed_envelope_warnings`
    already warns for every leg.
    """
    pose = net.pose()
    if not _flown_and_timed(pose, net):
        return []
    from gnc.runtime.bindings import rover_limits, rover_truth
    from gnc.runtime.rover import STOP, Rover, RoverLimits, RoverState, RoverTruth, WaypointController

    lo, hi = model_speed(pose)
    if lo <= 0:
        return []
    truth = truth if truth is not None else rover_truth(net, RoverTruth())
    limits = limits if limits is not None else rover_limits(net, RoverLimits())
    cruise = min(CRUISE, hi)
    sustained = _sustained(truth, cruise)
    if lo > sustained:
        return []  # speed_envelope_warnings says it for the whole pose
    # the typical flight: the mean slip (the pose-wide check has the margins of its deviations)
    drive_share, turn_share = 1.0 - truth.slip, 1.0 - truth.yaw_slip
    if drive_share <= 0 or turn_share <= 0:
        return []
    legs = [(g, a, b) for g, a, b in legs if a != b]
    arriving: dict[tuple[float, float], list[float]] = {}
    for _g, a, b in legs:
        arriving.setdefault(b, []).append(math.atan2(b[1] - a[1], b[0] - a[0]))
    out: list[Diagnostic] = []
    seen: set = set()
    for goal, a, b in legs:
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        before = arriving.get(a) or ([heading0] if a == start else [heading])
        worst = max(before, key=lambda h: abs(math.remainder(heading - h, math.tau)))
        tol = float(net.goals[goal].constraint.tolerance)
        key = (a, b, tol, worst)
        if key in seen:
            continue
        seen.add(key)
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        slow = d / lo
        ctrl = WaypointController(a, b, tol, v_cruise=cruise, v_min=min(max(lo, 0.05), cruise))
        if _time_bound(ctrl, limits, d) / min(drive_share, turn_share) <= slow:
            continue  # a generous bound fits: no need to fly it
        rover = Rover(RoverState(0.0, a[0], a[1], worst, 0.0, 0.0), flight_limits(limits, hi))
        t = turning = 0.0
        budget = 2.0 * slow + 60.0
        while not ctrl.arrived(rover.state) and t < budget:
            cmd = ctrl.command(rover.state)
            if cmd is STOP:
                break
            if cmd.v == 0.0:
                turning += control_period
            rover.step(control_period, cmd)
            t += control_period
        need = turning / turn_share + (t - turning) / drive_share
        if need > slow + TIME_SLACK:
            turn = abs(math.degrees(math.remainder(heading - worst, math.tau)))
            how = (f"it turns on the spot by {turn:.0f} degrees first and needs about {need:.2f} s for the "
                   f"{d:.3g} m (turning {turning / turn_share:.2f} s, at its mean slip)" if turning > 0 else
                   f"accelerating and slowing down on its approach, it needs about {need:.2f} s for the "
                   f"{d:.3g} m (at its mean slip)")
            out.append(Diagnostic(
                "RT044", f"the rover cannot fly {goal}'s leg ({a[0]:g}, {a[1]:g}) -> ({b[0]:g}, {b[1]:g}) within "
                f"the verified model's time: {how}, "
                f"while the model's slowest rover ({_speed_text(lo, hi)}) arrives within {slow:.2f} s",
                span=net.goals[goal].span, severity="warning",
                help=f"lower {pose.name}'s speed bound to at most {d / need:.3g} m/s for this leg, or loosen the "
                     "network's time bounds: the verification does not cover this leg as the built-in rover "
                     "flies it"))
    return out


def _time_bound(ctrl, limits, d: float) -> float:
    """A generous bound on the controller's time for a leg of ``d`` m from rest (no slip): half a
    turn on the spot and its ramp, the acceleration, the cruise, the approach (the speed falls as
    ``k_speed * rho`` inside ``v_cruise / k_speed``, floored at ``v_min``) and 2 s of corrections."""
    w = min(ctrl.omega_max, limits.omega_max)
    k, v = ctrl.k_speed, ctrl.v_cruise
    tol = ctrl.tolerance
    rho_min = max(ctrl.v_min / k, tol)
    approach = math.log(max(v / k / rho_min, 1.0)) / k + max(rho_min - tol, 0.0) / ctrl.v_min
    return math.pi / w + w / limits.alpha_max + v / limits.accel_max + d / v + approach + 2.0


def flight_limits(limits, hi: float):
    """Actuator limits as a flight sets them, the true rover's and the filters' model alike: the
    top speed is the pose's ``hi``."""
    from dataclasses import replace

    return replace(limits, v_max=max(hi, 1e-3))
