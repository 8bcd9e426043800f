"""The goal executive: fly a goal network on the built-in rover (``gnc run``).

Input: the prepared network (:class:`gnc.analysis.report.StaticReport`: the network, its time
points, groups and tactic contexts).  :func:`prepare` turns it into a :class:`Mission` — the world
built from the mission's sites and the corridors (``within``) of its achieve-at goals, the runtime
sensors of its ``sensor`` declarations — and :meth:`Mission.fly` flies it.

Semantics (:mod:`gnc.lowering.elaboration`, the one the lowering builds the verified model from)
-----------------------------------------------------------------------------------------------
The executive steps with :class:`gnc.lowering.elaboration.Semantics`: which goals run, which choice
points open, which tactic is viable, where a boundary leads and how conditions evaluate are answered
there, on the levels the health monitor estimates, and nowhere else.  In words: it walks the schedule's groups in temporal order.  A *configuration* is a group with the
tactic choices made so far; the goals *running* in it are the group's goals whose tactic context is
chosen.  At a group boundary (time point of rank ``r``):

1. the running goals that end at ``r`` must hold (their constraints on the *estimated* levels),
   else **Safing**;
2. after the last group: **Success**;
3. every goal with tactics that starts at ``r`` (outermost first, then the goals those choices bring
   in) takes its first *viable* tactic: guard true, its preceding (``before``) goals held, and the
   goals it starts at ``r`` hold; none viable: **Safing**;
4. the goals starting at ``r`` must hold, else **Safing**.

Between boundaries every running goal's constraint is monitored at every control step (levels of
uncontrollable variables from the health monitor, dependent ones through the mission's rule, the
first case whose condition holds); a violated goal with ``on fail safe`` (the default) starts the
fault response: stop, hold, result ``safed``.  ``on fail ignore`` logs the violation and carries on
while the goal runs (as the model's failure edges do); the boundary checks 1 and 4 still apply, as
in the model.  A timed goal (``duration [lb, ub]``) cannot complete
before ``lb`` (the rover holds at its target) and fails at ``ub`` if its group cannot end then (timeout:
Safing; the bound is inclusive); a ``timing`` constraint between two time points is a timer started
when its source is crossed: its lower bound holds the boundary of its target, its upper bound is a
timeout.  Completion of a group: every achieve-at branch goal ending there has arrived —
the waypoint controller, closing the loop on the selected filter's estimate, stopped within the
goal's ``tolerance`` and the rover is at rest; a scalar actuator (a camera angle: a rate-limited
integrator at the top of its ``rate in [lo, hi]``) is within ``tolerance`` of its target — and every
timed goal ending there has run ``lb``.  A region (``where``, a continuous ``during``) is a fault
condition on the estimate, as in the model (where leaving it goes to Safing and is in the derived
unsafe set); ``on route`` is judged on the truth (below).

Preceding goals of a tactic not yet chosen (the paper's ``GetToP1.before``) are watched from their
start: when one fails the log says so and that the parent will re-elaborate with its next tactic;
the failure is latched, so the tactic is not viable at the boundary.  The model checks the condition
at the boundary; since estimated levels never rise and the model's degradations only lower levels,
for monotone rules (the paper's) the two agree.

The run also monitors the **true** rover against the corridor of the leg it drives and reports
whether it ever left it (the mission's success criterion, which the executive cannot see).  A level
change the verified model does not cover (a variable without ``degrades`` in ``verify`` that no
modelled variable reads) is noted in the log: the run has left the model's assumptions.

The rover loop is :class:`gnc.runtime.loop.RoverLoop`'s (the driver's too): due sensors measure and
update the bank; the health vote, levels and filter selection; at a control step, goal monitoring,
completion, boundaries (re-elaboration, safing) and the controller command on the selected estimate;
the trace row.  Then the rover is integrated to the next event under the held command.

Modules: :mod:`~gnc.runtime.executive.mission` (mission preparation: :func:`prepare`, :class:`Mission`),
:mod:`~gnc.runtime.executive.flight` (the flight: the executive's hooks of the rover loop) and
:mod:`~gnc.runtime.executive.results` (the event log, :class:`RunResult`, :func:`result_text`).

Runtime error codes
-------------------
=======  =====================================================================
RT010    unknown or bad binding option (:mod:`gnc.runtime.bindings`; sensors: ``hz`` all; ``sigma`` dgps, ladar (range noise);
         ``beams``, ``range`` ladar; ``tau`` odometry)
RT011    the runtime cannot fly this network (no pose, two poses, a continuous
         condition it cannot read, a level type it cannot estimate)
=======  =====================================================================
"""

from gnc.runtime.executive.flight import ExecutiveConfig
from gnc.runtime.executive.mission import Mission, prepare
from gnc.runtime.executive.results import (
    COMPLETED,
    SAFED,
    TIMEOUT,
    Event,
    LegReport,
    RunResult,
    Visit,
    result_text,
    visited_locations,
)

__all__ = [
    "COMPLETED",
    "SAFED",
    "TIMEOUT",
    "Event",
    "ExecutiveConfig",
    "LegReport",
    "Mission",
    "RunResult",
    "Visit",
    "prepare",
    "result_text",
    "visited_locations",
]
