"""Drive the simulated rover along a route with sensors, the filter bank and health voting.

This is the runtime library's own driver, usable before (and by) the goal executive: given a world,
a route (a sequence of site names) and fault injections, it drives the rover leg by leg with the
waypoint controller closing the loop on the **selected filter's estimate** (never on the truth),
and records a trace.

Loop
----
The simulation is event driven on exact multiples of each period (no accumulated floating-point
drift): sensors at their ``rate_hz``, the controller every ``control_period``, the health vote every
``health_period``, the trace every ``record_period``. At one instant the order is: every due sensor
measures the true state and its measurement updates the bank (in sensor order; a scan matcher is
first warm-started from the selected filter's prediction, :func:`warm_start`); the health vote
(which reads the bank's statistics), the derived health and the filter selection; the controller
command on the selected filter's pose (also given to the bank for command-aware prediction); the
trace row. Then the rover is integrated to the next instant under the held command. A leg ends when
the controller commands STOP and the rover is at rest, or at its timeout (``LegOutcome.arrived``
false; the drive stops there). There is no safing here: the goal executive owns fault responses.

Injections
----------
``SENSOR_MODE[(SEVERITY)]@t=T``, e.g. ``gps_fail@t=40`` or ``ladar_drift(0.02)@t=10`` (what
``gnc run --inject`` takes): :func:`parse_injection` (defined in :mod:`gnc.runtime.faults`, with
the fault modes, their severities and the ``RT001``-``RT004``, ``RT007``, ``RT008`` codes) turns the
text into an :class:`Injection` or raises :class:`~gnc.diagnostics.GncError`. The driver's own codes:

=======  =====================================================
code     meaning
=======  =====================================================
RT005    unknown site or leg in the route
RT006    the derived-health rule reads a sensor the run does not have
=======  =====================================================
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from gnc.diagnostics import Diagnostic, GncError, did_you_mean
from gnc.output import write_atomic
from gnc.runtime.health import (
    Health,
    HealthChange,
    HealthConfig,
    HealthMonitor,
    RuleTable,
    derived_health,
    paper_system_health,
    healthy_set,
)
from gnc.runtime.kalman import STATE_NAMES, FilterBank, ProcessNoise
from gnc.runtime.rover import STOP, Rover, RoverLimits, RoverTruth, WaypointController
from gnc.runtime.faults import Injection, parse_injection, parse_injections, validate_injections
from gnc.runtime.types import RoverState, Sensor
from gnc.runtime.world import Leg, World

__all__ = [
    "DriveResult",
    "DriverConfig",
    "Injection",
    "LegOutcome",
    "Recorder",
    "Trace",
    "deviation",
    "drive",
    "parse_injection",
    "parse_injections",
    "plot_consistency",
    "plot_health",
    "plot_position",
    "validate_injections",
    "warm_start",
]


# ---------------------------------------------------------------------------- injections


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
class Trace:
    """Columns of a drive's trace (one row per ``record_period``).

    Attributes
    ----------
    columns : dict of str to numpy.ndarray
        ``t``; ``true_x .. true_omega``; for every filter ``k`` (named by its sensors joined with
        ``+``) ``f{k}_x .. f{k}_omega`` and ``f{k}_var_x .. f{k}_var_omega`` (covariance diagonal);
        ``selected`` (filter index, 0 = dead reckoning), ``dead_reckoning``; ``est_x .. est_omega``
        (the selected estimate); ``health_<sensor>`` and ``system_health`` (``Health`` values);
        ``leg`` (index into ``legs``) and ``deviation`` (true deviation from the current leg, m).
    filters : tuple of str
        Name of filter ``k`` at position ``k - 1``.
    sensors : tuple of str
    legs : tuple of str
    """

    columns: dict[str, np.ndarray]
    filters: tuple[str, ...]
    sensors: tuple[str, ...]
    legs: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.columns["t"])

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the trace as CSV (atomically; header row, full float precision)."""
        names = list(self.columns)
        data = [self.columns[name] for name in names]
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(names)
        for row in zip(*(col.tolist() for col in data)):
            writer.writerow([repr(v) if isinstance(v, float) else v for v in row])
        write_atomic(path, buf.getvalue())

    def to_parquet(self, path: str | os.PathLike) -> None:
        """Write the trace as Parquet (needs pyarrow, imported here)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({name: col for name, col in self.columns.items()})
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        write_atomic(path, sink.getvalue().to_pybytes())

    def write(self, path: str | os.PathLike) -> None:
        """Write CSV or Parquet by the file's suffix (``.parquet``/``.pq`` is Parquet)."""
        if str(path).lower().endswith((".parquet", ".pq")):
            self.to_parquet(path)
        else:
            self.to_csv(path)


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
    for inj in injections:
        sensors[names.index(inj.sensor)].inject(inj.mode, inj.t, severity=inj.severity)
    children = np.random.SeedSequence(seed).spawn(len(sensors) + 1)  # the last: the true rover's
    rngs = [np.random.default_rng(child) for child in children[:-1]]

    start = legs[0].start
    state0 = RoverState(t=0.0, x=start.x, y=start.y, theta=legs[0].heading, v=0.0, omega=0.0)
    rover = Rover(state0, config.limits, truth=config.truth, rng=np.random.default_rng(children[-1]))
    x0 = np.array([state0.x, state0.y, state0.theta, 0.0, 0.0])
    bank = FilterBank(
        [(s.name, s.kind) for s in sensors],
        x0,
        np.square(np.asarray(config.initial_sigma, dtype=float)),
        noise=config.noise,
        rate_limits=(config.limits.accel_max, config.limits.alpha_max),
        backend=config.backend,
    )
    monitor = HealthMonitor(bank, config.health, periods={s.name: 1.0 / s.rate_hz for s in sensors})
    levels = monitor.levels
    system = derived_health(rule, levels)
    estimate = bank.select(healthy_set(levels))

    # Event times are exact multiples k * period of each period: [sensors..., control, health, record].
    n_s = len(sensors)
    periods = [1.0 / s.rate_hz for s in sensors] + [config.control_period, config.health_period, config.record_period]
    ks = [0] * len(periods)
    nxt = [0.0] * len(periods)
    i_ctrl, i_health, i_rec = n_s, n_s + 1, n_s + 2
    recorder = Recorder(bank, names, len(legs))
    selected = estimate.index
    warm = [hasattr(s, "set_prior") for s in sensors]

    outcomes: list[LegOutcome] = []
    command = STOP
    for leg_index, leg in enumerate(legs):
        controller = WaypointController.for_leg(leg, tolerance=config.tolerance)
        t_start = rover.state.t
        t_limit = t_start + config.leg_timeout
        max_dev = 0.0
        arrived = False
        leg_geom = (leg.start.x, leg.start.y, leg.end.x - leg.start.x, leg.end.y - leg.start.y)
        while True:
            state = rover.state
            t = state.t
            due_t = t + 1e-9
            for i in range(n_s):
                if nxt[i] <= due_t:
                    ks[i] += 1
                    nxt[i] = ks[i] * periods[i]
                    if warm[i]:
                        warm_start(sensors[i], bank, selected, t)
                    m = sensors[i].measure(state, world, rngs[i])
                    if m is not None:
                        bank.update(m)
            if nxt[i_health] <= due_t:
                ks[i_health] += 1
                nxt[i_health] = ks[i_health] * periods[i_health]
                levels = monitor.evaluate(t)
                system = derived_health(rule, levels)
                selected = bank.select(healthy_set(levels)).index
            if nxt[i_ctrl] <= due_t:
                ks[i_ctrl] += 1
                nxt[i_ctrl] = ks[i_ctrl] * periods[i_ctrl]
                bank.predict(t)
                # The heading may be unwrapped in the bank; the controller wraps its heading error.
                command = controller.command(bank.x[selected, :3])
                bank.set_control(t, command.v, command.omega)
                if command is STOP and rover.at_rest:
                    arrived = True
            dev = deviation(leg_geom, state.x, state.y)
            max_dev = max(max_dev, dev)
            if nxt[i_rec] <= due_t:
                ks[i_rec] += 1
                nxt[i_rec] = ks[i_rec] * periods[i_rec]
                recorder.add(state, selected, levels, system, leg_index, dev)
            if arrived or t >= t_limit:
                break
            rover.step(max(min(nxt) - t, 0.0), command)
        end = rover.state
        outcomes.append(
            LegOutcome(
                leg=leg.name,
                arrived=arrived,
                t_start=t_start,
                t_end=end.t,
                final_error=math.hypot(end.x - leg.end.x, end.y - leg.end.y),
                max_deviation=max_dev,
                left_corridor=max_dev > leg.half_width,
            )
        )
        if not arrived:
            break
    return DriveResult(
        legs=tuple(outcomes),
        changes=tuple(monitor.changes),
        trace=recorder.finish(tuple(leg.name for leg in legs)),
        final_state=rover.state,
        final_health=dict(levels),
        final_system_health=system,
    )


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

    It is called at every event of a drive, where the array version costs ~20 times more.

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


class Recorder:
    """Accumulates the rows of a drive's :class:`Trace` (raw copies; columns are built once, at the end).

    Each :meth:`add` keeps the true state, every filter's state and covariance diagonal and the
    health levels of one instant; :meth:`finish` wraps headings to ``(-pi, pi]``, splits the
    columns and returns the :class:`Trace` (row appends into arrays would dominate a fast run).

    Parameters
    ----------
    bank : FilterBank
        The filter bank whose rows are recorded (read at every :meth:`add`).
    sensors : sequence of str
        Sensor names, in the bank's order (they name the ``health_<sensor>`` columns).
    n_legs : int
        Number of legs of the route (the ``leg`` column indexes them; kept for the caller's checks).
    """

    def __init__(self, bank: FilterBank, sensors: Sequence[str], n_legs: int) -> None:
        self.bank = bank
        self.sensors = tuple(sensors)
        self.rows: list[np.ndarray] = []
        nf = bank.n_rows - 1
        self.filter_names = tuple("+".join(sorted(bank.sensors_of(k), key=sensors.index)) for k in range(1, nf + 1))
        self.names = (
            ["t"]
            + [f"true_{c}" for c in STATE_NAMES]
            + [f"f{k}_{c}" for k in range(1, nf + 1) for c in STATE_NAMES]
            + [f"f{k}_var_{c}" for k in range(1, nf + 1) for c in STATE_NAMES]
            + ["selected", "dead_reckoning"]
            + [f"est_{c}" for c in STATE_NAMES]
            + [f"health_{s}" for s in sensors]
            + ["system_health", "leg", "deviation"]
        )
        self._int_columns = {"selected", "dead_reckoning", "system_health", "leg"} | {
            f"health_{s}" for s in sensors
        }

    def add(self, state: RoverState, selected: int, levels, system: Health, leg: int, dev: float) -> None:
        """Record one row.

        Parameters
        ----------
        state : RoverState
            The true state.
        selected : int
            Index of the selected filter (0: dead reckoning).
        levels : mapping of str to Health
            Every sensor's health.
        system : Health
            The derived (system) health.
        leg : int
            Index of the current leg (-1: none).
        dev : float
            True deviation from the current leg (m).
        """
        bank = self.bank
        # Raw copies only; headings are wrapped and columns split once, in finish().
        head = [state.t, state.x, state.y, state.theta, state.v, state.omega]
        tail = [selected, float(selected == 0)]
        tail += [int(levels[s]) for s in self.sensors] + [int(system), leg, dev]
        self.rows.append((head, bank.x.copy(), bank.P.diagonal(axis1=1, axis2=2).copy(), tail))

    def finish(self, legs: tuple[str, ...]) -> Trace:
        """The :class:`Trace` of the rows so far, for a route of ``legs`` (names)."""
        n = len(self.rows)
        rows = self.bank.n_rows
        head = np.array([r[0] for r in self.rows], dtype=float).reshape(n, 6)
        x = np.array([r[1] for r in self.rows], dtype=float).reshape(n, rows, 5)
        var = np.array([r[2] for r in self.rows], dtype=float).reshape(n, rows, 5)
        tail = np.array([r[3] for r in self.rows], dtype=float).reshape(n, -1)
        x[:, :, 2] = np.pi - np.mod(np.pi - x[:, :, 2], 2.0 * np.pi)
        selected = tail[:, 0].astype(np.int64)
        est = x[np.arange(n), selected]
        data = np.hstack(
            [head, x[:, 1:].reshape(n, -1), var[:, 1:].reshape(n, -1), tail[:, :2], est, tail[:, 2:]]
        )
        columns = {}
        for i, name in enumerate(self.names):
            col = data[:, i]
            columns[name] = col.astype(np.int64) if name in self._int_columns else col.copy()
        return Trace(columns=columns, filters=self.filter_names, sensors=self.sensors, legs=legs)


# ---------------------------------------------------------------------------- plots


def plot_position(result: DriveResult, world: World, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw the route with its corridors, the obstacles, and the true and estimated paths (PNG).

    Like the paper's Figs. 4a and 5: what the rover believed and where it really went.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    cols = result.trace.columns
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    try:
        for seg in world.segments:
            ax.plot([seg[0], seg[2]], [seg[1], seg[3]], color="0.55", lw=1.0)
        for leg in world.legs:
            u = leg.direction
            nrm = np.array([-u[1], u[0]]) * leg.half_width
            a, b = leg.start.point, leg.end.point
            corners = [a + nrm, b + nrm, b - nrm, a - nrm]
            ax.add_patch(Polygon(corners, closed=True, fc="tab:green", alpha=0.15, ec="tab:green", lw=0.8))
            ax.plot([a[0], b[0]], [a[1], b[1]], color="tab:green", lw=0.8, ls="--")
        for site in world.sites.values():
            ax.plot(site.x, site.y, "k^", ms=6)
            ax.annotate(site.name, (site.x, site.y), textcoords="offset points", xytext=(6, 4))
        ax.plot(cols["true_x"], cols["true_y"], color="tab:blue", lw=1.6, label="true")
        ax.plot(cols["est_x"], cols["est_y"], color="tab:red", lw=1.0, alpha=0.8, label="estimate (selected filter)")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(title or "Position: route corridors, true and estimated paths")
        ax.legend(loc="best", fontsize=8)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    write_atomic(path, buf.getvalue())


def plot_health(result: DriveResult, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw sensor healths and the system health over time (PNG), like the paper's Fig. 4b."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trace = result.trace
    cols = trace.columns
    names = [f"health_{s}" for s in trace.sensors] + ["system_health"]
    fig, axes = plt.subplots(len(names), 1, figsize=(7.0, 1.3 * len(names) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    try:
        for ax, name in zip(axes, names):
            ax.step(cols["t"], cols[name], where="post", color="tab:purple" if name == "system_health" else "tab:blue")
            ax.set_ylim(-0.3, 3.3)
            ax.set_yticks([int(h) for h in Health])
            ax.set_yticklabels([h.name for h in Health], fontsize=7)
            ax.set_ylabel(name.removeprefix("health_"), fontsize=8)
            ax.grid(True, axis="y", alpha=0.3)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or "Health variables")
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    write_atomic(path, buf.getvalue())


def plot_consistency(trace: Trace, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw the selected filter's pose NEES and every sensor's NIS per degree of freedom over time,
    with their single-sample 95% chi-square intervals (PNG); needs the executive's ``nees`` and
    ``nis_<sensor>`` trace columns."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gnc.runtime.consistency import chi2_quantile

    cols = trace.columns
    nis_cols = [f"nis_{s}" for s in trace.sensors if f"nis_{s}" in cols]
    fig, axes = plt.subplots(1 + len(nis_cols), 1, figsize=(7.0, 1.6 * (1 + len(nis_cols)) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    try:
        t = cols["t"]
        ax = axes[0]
        ax.semilogy(t, np.maximum(cols["nees"], 1e-4), color="tab:blue", lw=0.8, label="NEES (pose)")
        ax.axhline(3.0, color="k", lw=0.6, ls="--")
        ax.axhspan(chi2_quantile(0.025, 3), chi2_quantile(0.975, 3), color="tab:green", alpha=0.15, label="95%")
        ax.set_ylabel("NEES", fontsize=8)
        ax.legend(loc="upper right", fontsize=7)
        for ax, name in zip(axes[1:], nis_cols):
            values = cols[name]
            ok = np.isfinite(values)
            ax.semilogy(t[ok], np.maximum(values[ok], 1e-4), ".", ms=2, color="tab:orange")
            ax.axhline(1.0, color="k", lw=0.6, ls="--")
            ax.set_ylabel(name.removeprefix("nis_") + "\nNIS/dof", fontsize=8)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or "Filter consistency (selected filter)")
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    write_atomic(path, buf.getvalue())
