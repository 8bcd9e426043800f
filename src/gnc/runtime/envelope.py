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
    if pose is None or pose.controller is None or pose.controller.func != "waypoint" or not reads_leg_times(net):
        return []
    from gnc.runtime.bindings import rover_truth
    from gnc.runtime.rover import RoverTruth

    lo, hi = model_speed(pose)
    truth = truth if truth is not None else rover_truth(net, RoverTruth())
    cruise = min(CRUISE, hi)
    sustained = cruise * (1.0 - truth.slip - 3.0 * truth.slip_sd) - 3.0 * truth.v_noise
    if lo <= sustained:
        return []
    return [Diagnostic("RT044", f"the rover cannot hold {pose.name}'s {_speed_text(lo, hi)}: it cruises at "
                       f"{cruise:g} m/s and sustains about {max(sustained, 0.0):.3g} m/s under its slip and "
                       f"disturbance model, below the lower bound {lo:g} the verified model assumes",
                       span=pose.span, severity="warning",
                       help=f"lower the speed interval's lower bound to at most {max(sustained, 0.0):.3g} m/s "
                            "so the verification covers the built-in rover's flights, or loosen the network's "
                            "time bounds")]
