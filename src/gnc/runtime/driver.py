"""Drive the simulated rover along a route with sensors, the filter bank and health voting.

This is the runtime library's own driver, usable before (and by) the goal executive: given a world,
a route (a sequence of site names) and fault injections, it drives the rover leg by leg with the
waypoint controller closing the loop on the **selected filter's estimate** (never on the truth),
and records a trace (:mod:`gnc.runtime.trace`).

The loop is :class:`gnc.runtime.loop.RoverLoop`'s, the one the goal executive flies on; the
driver's control step is the waypoint controller of the current leg. A leg ends when the
controller commands STOP and the rover is at rest, or at its timeout (``LegOutcome.arrived``
false; the drive stops there); the next leg starts at that instant. There is no safing here: the
goal executive owns fault responses.

Faults are :class:`~gnc.runtime.faults.Injection` objects (:func:`gnc.runtime.faults.parse_injection`
reads ``gnc run --inject``'s text). The driver's own codes:

=======  =====================================================
code     meaning
=======  =====================================================
RT005    unknown site or leg in the route
RT006    the derived-health rule reads a sensor the run does not have
=======  =====================================================
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from gnc.diagnostics import Diagnostic, GncError, did_you_mean
from gnc.runtime.faults import Injection, validate_injections
from gnc.runtime.health import (
    Health,
    HealthChange,
    HealthConfig,
    RuleTable,
    derived_health,
    paper_system_health,
)
from gnc.runtime.kalman import ProcessNoise
from gnc.runtime.loop import NoHooks, RoverLoop, deviation
from gnc.runtime.rover import STOP, Command, RoverLimits, RoverTruth, WaypointController
from gnc.runtime.trace import Recorder, Trace
from gnc.runtime.types import RoverState, Sensor
from gnc.runtime.world import Leg, World

__all__ = [
    "DriveResult",
    "DriverConfig",
    "LegOutcome",
    "drive",
]


def _rt_error(code: str, message: str, help: str | None = None) -> GncError:
    return GncError(Diagnostic(code, message, help=help))


# ---------------------------------------------------------------------------- configuration and results


@dataclass(frozen=True, slots=True)
class DriverConfig:
    """Rates, tolerances and estimator settings of a drive.

    Attributes
    ----------
    control_period : float
        Controller period (s).
    health_period : float
        Health vote period (s).
    record_period : float
        Trace row period (s).
    tolerance : float
        Arrival radius at the end of each leg (m).
    leg_timeout : float
        Simulated-time budget of one leg (s).
    initial_sigma : tuple of float
        Standard deviations of the initial estimate ``(x, y, theta, v, omega)``.
    noise : ProcessNoise
        Process noise of the filters.
    health : HealthConfig
        Health vote settings.
    rule : RuleTable
        The derived (system) health rule (:func:`~gnc.runtime.health.compile_rule` of a mission's rule);
        ``None``: the paper's, compiled from its mission text. Its variables must be sensors.
    limits : RoverLimits
        The rover's actuator limits (also the filters' command model).
    truth : RoverTruth
        How the true rover differs from the filters' model (slip, disturbances);
        :data:`~gnc.runtime.rover.IDEAL` for none.
    backend : {"auto", "numba", "numpy"}
        The filter bank's implementation (:class:`~gnc.runtime.kalman.FilterBank`).
    """

    control_period: float = 0.1
    health_period: float = 0.2
    record_period: float = 0.1
    tolerance: float = 0.1
    leg_timeout: float = 120.0
    initial_sigma: tuple[float, float, float, float, float] = (0.05, 0.05, 0.02, 0.02, 0.02)
    noise: ProcessNoise = field(default_factory=ProcessNoise)
    health: HealthConfig = field(default_factory=HealthConfig)
    rule: RuleTable | None = None
    limits: RoverLimits = field(default_factory=RoverLimits)
    truth: RoverTruth = field(default_factory=RoverTruth)
    backend: str = "auto"

    def __post_init__(self) -> None:
        for name in ("control_period", "health_period", "record_period", "tolerance", "leg_timeout"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"DriverConfig.{name} must be > 0, got {getattr(self, name)!r}")


@dataclass(frozen=True, slots=True)
class LegOutcome:
    """How one leg went.

    Attributes
    ----------
    leg : str
        ``"start->end"``.
    arrived : bool
        The controller stopped at the leg's end (on its estimate) before the timeout.
    t_start, t_end : float
        Times (s).
    final_error : float
        True distance from the leg's end when the leg ended (m).
    max_deviation : float
        Largest true deviation from the leg (m).
    left_corridor : bool
        ``max_deviation > half_width``.
    """

    leg: str
    arrived: bool
    t_start: float
    t_end: float
    final_error: float
    max_deviation: float
    left_corridor: bool


@dataclass(frozen=True, slots=True, eq=False)
class DriveResult:
    """A finished drive: per-leg outcomes, health changes and the trace."""

    legs: tuple[LegOutcome, ...]
    changes: tuple[HealthChange, ...]
    trace: Trace
    final_state: RoverState
    final_health: dict[str, Health]
    final_system_health: Health

    @property
    def completed(self) -> bool:
        """Every leg arrived and the true rover never left a corridor."""
        return all(leg.arrived and not leg.left_corridor for leg in self.legs)


# ---------------------------------------------------------------------------- the loop


def _route_legs(world: World, route: Sequence[str]) -> list[Leg]:
    if len(route) < 2:
        raise _rt_error("RT005", f"route {list(route)} needs at least two sites")
    legs = []
    for a, b in itertools.pairwise(route):
        for name in (a, b):
            if name not in world.sites:
                raise _rt_error(
                    "RT005",
                    f"route names unknown site {name!r}",
                    help=did_you_mean(name, world.sites) or f"sites are {', '.join(world.sites)}",
                )
        try:
            legs.append(world.leg(a, b))
        except KeyError:
            raise _rt_error(
                "RT005",
                f"the world has no leg {a}->{b}",
                help=f"legs are {', '.join(leg.name for leg in world.legs)}",
            ) from None
    return legs


def drive(
    world: World,
    route: Sequence[str],
    sensors: Sequence[Sensor],
    injections: Iterable[Injection] = (),
    seed: int = 0,
    config: DriverConfig | None = None,
) -> DriveResult:
    """Drive ``route`` (site names, e.g. ``["start", "c1", "p1"]``) closing the loop on the estimate.

    Parameters
    ----------
    world : World
        Obstacles, sites and legs.
    route : sequence of str
        Sites to visit in order; consecutive sites must be a leg of ``world``. The rover starts at
        rest at the first site, heading along the first leg.
    sensors : sequence of Sensor
        The sensors (fresh instances: injections are applied to them).
    injections : iterable of Injection
        Faults to inject; each sensor's :meth:`~gnc.runtime.types.Sensor.inject` is called up front.
    seed : int
        Seeds one independent generator per sensor (``numpy.random.SeedSequence(seed).spawn``), so
        the same seed gives the same trace.
    config : DriverConfig, optional
        Defaults to ``DriverConfig()``.

    Returns
    -------
    DriveResult
    """
    config = config if config is not None else DriverConfig()
    legs = _route_legs(world, route)
    names = [s.name for s in sensors]
    injections = tuple(injections)
    validate_injections(injections, names)
    rule = config.rule if config.rule is not None else paper_system_health()
    missing = sorted(rule.variables() - set(names))
    if missing:
        raise _rt_error(
            "RT006",
            f"the derived-health rule reads {', '.join(map(repr, missing))}, which no sensor provides",
            help=f"sensors are {', '.join(names)}",
        )
    start = legs[0].start
    state0 = RoverState(t=0.0, x=start.x, y=start.y, theta=legs[0].heading, v=0.0, omega=0.0)
    loop = RoverLoop(
        world, sensors, injections, seed, state0=state0, rover_limits=config.limits,
        model_limits=config.limits, truth=config.truth, noise=config.noise, initial_sigma=config.initial_sigma,
        health=config.health, control_period=config.control_period, health_period=config.health_period,
        record_period=config.record_period, backend=config.backend,
    )
    route_flight = _Route(loop, legs, config, rule)
    loop.run(route_flight)
    return DriveResult(
        legs=tuple(route_flight.outcomes),
        changes=tuple(loop.monitor.changes),
        trace=route_flight.recorder.finish(tuple(leg.name for leg in legs)),
        final_state=loop.rover.state,
        final_health=dict(loop.levels),
        final_system_health=route_flight.system,
    )


class _Route(NoHooks):
    """The driver's hooks of the rover loop: the current leg's waypoint controller, its outcome."""

    def __init__(self, loop: RoverLoop, legs: list[Leg], config: DriverConfig, rule: RuleTable) -> None:
        self.loop, self.legs, self.config, self.rule = loop, legs, config, rule
        self.system = derived_health(rule, loop.levels)
        self.recorder = Recorder(loop.bank, loop.names, len(legs))
        self.outcomes: list[LegOutcome] = []
        self.leg_index = -1
        self._next_leg()

    def _next_leg(self) -> None:
        self.leg_index += 1
        leg = self.legs[self.leg_index]
        self.controller = WaypointController.for_leg(leg, tolerance=self.config.tolerance)
        self.t_start = self.loop.rover.state.t
        self.t_limit = self.t_start + self.config.leg_timeout
        self.max_dev = 0.0
        self.arrived = False
        self.geom = (leg.start.x, leg.start.y, leg.end.x - leg.start.x, leg.end.y - leg.start.y)

    def voted(self, t: float, levels) -> None:
        self.system = derived_health(self.rule, levels)

    def control(self, t: float) -> Command:
        loop = self.loop
        # The heading may be unwrapped in the bank; the controller wraps its heading error.
        command = self.controller.command(loop.bank.x[loop.selected, :3])
        if command is STOP and loop.rover.at_rest:
            self.arrived = True
        return command

    def track(self, state: RoverState) -> None:
        self.dev = deviation(self.geom, state.x, state.y)
        self.max_dev = max(self.max_dev, self.dev)

    def record(self, t: float, state: RoverState) -> None:
        self.recorder.add(state, self.loop.selected, self.loop.levels, self.system, self.leg_index, self.dev)

    def done(self, t: float) -> bool:
        if not (self.arrived or t >= self.t_limit):
            return False
        leg, end = self.legs[self.leg_index], self.loop.rover.state
        self.outcomes.append(
            LegOutcome(
                leg=leg.name,
                arrived=self.arrived,
                t_start=self.t_start,
                t_end=end.t,
                final_error=math.hypot(end.x - leg.end.x, end.y - leg.end.y),
                max_deviation=self.max_dev,
                left_corridor=self.max_dev > leg.half_width,
            )
        )
        if not self.arrived or self.leg_index + 1 == len(self.legs):
            return True
        self._next_leg()  # at this instant, under the held STOP; its first control step is the next
        self.track(end)
        return False
