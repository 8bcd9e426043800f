"""The rover loop: the true rover, its sensors, the filter bank and the health vote, stepped in time.

One loop flies the simulated rover for both the runtime driver (:func:`gnc.runtime.driver.drive`,
a route of legs) and the goal executive (:mod:`gnc.runtime.executive`, a goal network); what
differs between them, the control step, is a hook (a :class:`Flight`).

Loop
----
The simulation is event driven on exact multiples of each period (no accumulated floating-point
drift): sensors at their ``rate_hz``, the control step every ``control_period``, the health vote
every ``health_period``, the trace every ``record_period``. At one instant ``t`` the order is:

1. ``flight.instant(t)``;
2. every due sensor measures the true state and its measurement updates the bank, in sensor
   order (a scan matcher is first warm-started from the selected filter's prediction,
   :func:`warm_start`); ``flight.measured(i, result)`` sees each update's result;
3. the health vote (which reads the bank's statistics) and the filter selection (the filter of
   the GOOD sensors), then ``flight.voted(t, levels)``;
4. at a control step: the bank is predicted to ``t``, ``flight.control(t)`` gives the command
   (on the selected filter's estimate, never on the truth), which the bank is also given for its
   command-aware prediction;
5. ``flight.track(state)`` (every instant: e.g. the true deviation from a leg);
6. at a record step: ``flight.record(t, state)``;
7. ``flight.done(t)`` ends the loop when true; else the rover is integrated to the next instant
   under the held command.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np

from gnc.runtime.faults import Injection, validate_injections
from gnc.runtime.health import Health, HealthConfig, HealthMonitor, healthy_set
from gnc.runtime.kalman import FilterBank, ProcessNoise
from gnc.runtime.rover import STOP, Command, Rover, RoverLimits, RoverTruth
from gnc.runtime.types import RoverState, Sensor
from gnc.runtime.world import World

__all__ = ["Flight", "NoHooks", "RoverLoop", "deviation", "warm_start"]

_EPS = 1e-9


class Flight(Protocol):
    """What a user of the :class:`RoverLoop` decides (the hooks of :meth:`RoverLoop.run`)."""

    def instant(self, t: float) -> None:
        """Start of instant ``t`` (s), before the sensors."""

    def measured(self, sensor: int, result) -> None:
        """Sensor ``sensor`` (index) updated the bank; ``result`` is :meth:`FilterBank.update`'s."""

    def voted(self, t: float, levels: Mapping[str, Health]) -> None:
        """The health vote ran (``loop.levels``, ``loop.selected`` are the new ones)."""

    def control(self, t: float) -> Command:
        """The command at a control step (the bank is predicted to ``t``)."""

    def track(self, state: RoverState) -> None:
        """Every instant, after the control step."""

    def record(self, t: float, state: RoverState) -> None:
        """A trace row is due."""

    def done(self, t: float) -> bool:
        """End the loop now?"""


class RoverLoop:
    """The simulated rover, its sensors, the filter bank and the health monitor of one flight.

    Parameters
    ----------
    world : World
        Obstacles (the LADAR's map), sites and legs.
    sensors : sequence of Sensor
        Fresh sensors (the injections are applied to them).
    injections : sequence of Injection
        Faults; each sensor's :meth:`~gnc.runtime.types.Sensor.inject` is called up front.
    seed : int
        Seeds one independent generator per sensor and one for the true rover
        (``numpy.random.SeedSequence(seed).spawn``): the same seed gives the same flight.
    state0 : RoverState
        The true initial state; the filters start on it (at rest) with ``initial_sigma``.
    rover_limits : RoverLimits
        The true rover's actuator limits.
    model_limits : RoverLimits
        The filters' actuator model (their command-aware prediction's rate limits).
    truth : RoverTruth
        How the true rover differs from the filters' model.
    noise : ProcessNoise
        The filters' process noise.
    initial_sigma : sequence of float
        Standard deviations of the initial estimate ``(x, y, theta, v, omega)``.
    health : HealthConfig
        The vote's settings.
    control_period, health_period, record_period : float
        Periods (s) of the control step, the vote and the trace.
    backend : {"auto", "numba", "numpy"}
        The filter bank's implementation.

    Attributes
    ----------
    rover : Rover
    bank : FilterBank
    monitor : HealthMonitor
    levels : dict of str to Health
        Every sensor's health, as last voted.
    selected : int
        Index of the selected filter (0: dead reckoning).
    command : Command
        The command held since the last control step.
    """

    def __init__(
        self,
        world: World,
        sensors: Sequence[Sensor],
        injections: Sequence[Injection],
        seed: int,
        *,
        state0: RoverState,
        rover_limits: RoverLimits,
        model_limits: RoverLimits,
        truth: RoverTruth,
        noise: ProcessNoise,
        initial_sigma: Sequence[float],
        health: HealthConfig,
        control_period: float,
        health_period: float,
        record_period: float,
        backend: str = "auto",
    ) -> None:
        self.world = world
        self.sensors = list(sensors)
        self.names = [s.name for s in self.sensors]
        validate_injections(injections, self.names)
        for inj in injections:
            self.sensors[self.names.index(inj.sensor)].inject(inj.mode, inj.t, severity=inj.severity)
        children = np.random.SeedSequence(seed).spawn(len(self.sensors) + 1)  # the last: the true rover's
        self.rngs = [np.random.default_rng(child) for child in children[:-1]]
        self.rover = Rover(state0, rover_limits, truth=truth, rng=np.random.default_rng(children[-1]))
        x0 = np.array([state0.x, state0.y, state0.theta, 0.0, 0.0])
        self.bank = FilterBank(
            [(s.name, s.kind) for s in self.sensors],
            x0,
            np.square(np.asarray(initial_sigma, dtype=float)),
            noise=noise,
            rate_limits=(model_limits.accel_max, model_limits.alpha_max),
            backend=backend,
        )
        self.periods = [1.0 / s.rate_hz for s in self.sensors] + [control_period, health_period, record_period]
        self.monitor = HealthMonitor(self.bank, health, periods={s.name: 1.0 / s.rate_hz for s in self.sensors})
        self.levels = self.monitor.levels
        self.selected = self.bank.select_index(healthy_set(self.levels))
        self.command: Command = STOP
        self.warm_up()

    def warm_up(self) -> None:
        """Load what the first steps would load (compiled kernels, the LADAR's map lookup, a scan
        matcher's KD-tree or compiled kernel): one-time costs that are not flight time. A sensor's
        ``warm_up(compiled)`` is told whether the bank is compiled (numba): a numba flight's sensors
        and true rover use their compiled kernels too, a numpy flight's never load numba."""
        self.bank.warm_up()
        self.world.map_model()
        self.world.warm_up()
        compiled = self.bank.backend == "numba"
        self.rover.warm_up(compiled)
        for s in self.sensors:
            if hasattr(s, "warm_up"):
                s.warm_up(compiled)

    def run(self, flight: Flight) -> None:
        """Step the loop (module docstring) until ``flight.done(t)``."""
        sensors, rngs, world, bank, monitor, rover = self.sensors, self.rngs, self.world, self.bank, self.monitor, \
            self.rover
        n_s = len(sensors)
        periods = self.periods
        ks = [0] * len(periods)
        nxt = [0.0] * len(periods)
        i_ctrl, i_health, i_rec = n_s, n_s + 1, n_s + 2
        warm = [hasattr(s, "set_prior") for s in sensors]
        instant, measured, voted, control = flight.instant, flight.measured, flight.voted, flight.control
        track, record, done = flight.track, flight.record, flight.done
        while True:
            state = rover.state
            t = state.t
            due = t + _EPS
            instant(t)
            for i in range(n_s):
                if nxt[i] <= due:
                    ks[i] += 1
                    nxt[i] = ks[i] * periods[i]
                    if warm[i]:
                        warm_start(sensors[i], bank, self.selected, t)
                    m = sensors[i].measure(state, world, rngs[i])
                    if m is not None:
                        measured(i, bank.update(m))
            if nxt[i_health] <= due:
                ks[i_health] += 1
                nxt[i_health] = ks[i_health] * periods[i_health]
                self.levels = levels = monitor.evaluate(t)
                self.selected = bank.select_index(healthy_set(levels))
                voted(t, levels)
            if nxt[i_ctrl] <= due:
                ks[i_ctrl] += 1
                nxt[i_ctrl] = ks[i_ctrl] * periods[i_ctrl]
                bank.predict(t)
                command = self.command = control(t)
                bank.set_control(t, command.v, command.omega)
            track(state)
            if nxt[i_rec] <= due:
                ks[i_rec] += 1
                nxt[i_rec] = ks[i_rec] * periods[i_rec]
                record(t, state)
            if done(t):
                return
            rover.step(max(min(nxt) - t, 0.0), self.command)


class NoHooks:
    """A :class:`Flight` whose hooks do nothing (a base for flights that need only some)."""

    def instant(self, t: float) -> None:
        pass

    def measured(self, sensor: int, result) -> None:
        pass

    def voted(self, t: float, levels: Mapping[str, Health]) -> None:
        pass

    def track(self, state: RoverState) -> None:
        pass

    def record(self, t: float, state: RoverState) -> None:
        pass


def warm_start(sensor: Sensor, bank: FilterBank, selected: int, t: float) -> None:
    """Warm-start a matching sensor's next output from filter ``selected`` predicted to ``t`` (s).

    A scan matcher converges only from a guess inside its basin (a few cm and degrees here). Its
    own constant-velocity extrapolation is not one when the motion changes (a turn in place from
    rest), and after a failed match it keeps extrapolating a stale rate, so the sensor never
    recovers. The filter's prediction uses the commanded speed and turn rate and every healthy
    sensor (the role of a real rover's odometry prior), so it is. It is only a starting point: the match is
    made against the map and the measurement is the matched pose, not the prior.

    Parameters
    ----------
    sensor : Sensor
        A sensor with ``set_prior(pose)`` (:class:`~gnc.runtime.sensors.Ladar`).
    bank : FilterBank
        The filter bank; it is predicted to ``t`` (what its next update would do anyway).
    selected : int
        Index of the filter whose estimate seeds the match (the selected one).
    t : float
        Time of the coming measurement (s).
    """
    bank.predict(t)
    pose = bank.x[selected, :3].copy()
    pose[2] = math.remainder(float(pose[2]), math.tau)  # the bank may carry an unwrapped heading
    sensor.set_prior(pose)


def deviation(geom: tuple[float, float, float, float], x: float, y: float) -> float:
    """:meth:`Leg.deviation <gnc.runtime.world.Leg.deviation>` of one point, in plain floats.

    With ``geom = (Ax, Ay, Bx - Ax, By - Ay)`` (m)::

        s = clip(((x - Ax) dx + (y - Ay) dy) / (dx^2 + dy^2), 0, 1),
        dev = |(x, y) - (A + s (dx, dy))|

    It is called at every instant of a flight, where the array version costs ~20 times more.

    Parameters
    ----------
    geom : tuple of float
        The leg's start point and direction vector (m); the direction must not be zero.
    x, y : float
        The point (m).

    Returns
    -------
    float
        Distance from the leg's segment (m).
    """
    ax, ay, dx, dy = geom
    s = ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)
    s = 0.0 if s < 0.0 else min(s, 1.0)
    return math.hypot(x - ax - s * dx, y - ay - s * dy)
