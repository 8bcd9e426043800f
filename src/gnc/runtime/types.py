"""Value types shared by the physical half (world, rover, sensors) and the estimation half (filters, health).

This module is the interface contract between the two halves of :mod:`gnc.runtime`: the rover
simulation produces :class:`RoverState` values, every sensor turns one into a :class:`Measurement`
(or ``None`` when it has nothing to report), and the filter bank consumes measurements without
knowing which physical model produced them.

Conventions
-----------
* Positions in metres in the world frame (x east, y north), heading ``theta`` in radians
  counter-clockwise from +x, wrapped to ``(-pi, pi]``.
* Time ``t`` in seconds of simulated time since the start of the run.
* ``Measurement.R`` is the covariance the sensor *advertises* (its nominal noise model). Under a
  ``degrade`` fault the actual noise is larger and biased while ``R`` stays nominal: that mismatch
  is what the health estimators must detect.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from gnc.runtime.faults import FAULT_MODES as _FAULT_MODES

if TYPE_CHECKING:
    import numpy as np

    from gnc.runtime.world import World

__all__ = ["FAULT_MODES", "MEASUREMENT_KINDS", "Measurement", "RoverState", "Sensor", "fast_init"]

#: The fault modes a sensor accepts in :meth:`Sensor.inject` (:mod:`gnc.runtime.faults`).
FAULT_MODES: frozenset[str] = frozenset(_FAULT_MODES)

#: Measurement kinds and the length of ``z`` for each.
MEASUREMENT_KINDS: dict[str, int] = {"position": 2, "pose": 3, "velocity": 2}


def fast_init(cls):
    """Give a frozen, slotted dataclass an ``__init__`` that stores each field through its slot's
    descriptor: the same parameters, defaults and values as the generated one, which goes through
    ``object.__setattr__`` per field (the price of ``frozen``: ~2 us for a state of eight fields,
    ~1 us this way). For the values the flight loop makes at every instant (states, measurements,
    the bank's update results); they stay frozen (assignment still raises)."""
    import dataclasses

    params, body, names = [], [], {}
    for f in dataclasses.fields(cls):
        if f.default_factory is not dataclasses.MISSING or not f.init:
            raise TypeError(f"fast_init: {cls.__name__}.{f.name} needs the generated __init__")
        if f.default is dataclasses.MISSING:
            params.append(f.name)
        else:
            params.append(f"{f.name}=_default_{f.name}")
            names[f"_default_{f.name}"] = f.default
        names[f"_set_{f.name}"] = getattr(cls, f.name).__set__  # the slot's member descriptor
        body.append(f"    _set_{f.name}(self, {f.name})")
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"fast_init: {cls.__name__} has a __post_init__")
    exec(f"def __init__(self, {', '.join(params)}):\n" + "\n".join(body), names)  # noqa: S102
    init = names["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__doc__ = cls.__init__.__doc__
    cls.__init__ = init
    return cls


@fast_init
@dataclass(frozen=True, slots=True)
class RoverState:
    """The true state of the rover (unicycle model).

    Attributes
    ----------
    t : float
        Simulated time (s).
    x, y : float
        Position of the rover's reference point in the world frame (m).
    theta : float
        Heading, counter-clockwise from the world +x axis (rad), in ``(-pi, pi]``.
    v : float
        Forward speed along the heading (m/s), over the ground.
    omega : float
        Turn rate ``d theta / dt`` (rad/s), over the ground.
    wheel_v, wheel_omega : float or None
        What the wheels turn at (m/s, rad/s), which odometry measures; they differ from ``v`` and
        ``omega`` by wheel slip and terrain disturbances (:class:`gnc.runtime.rover.RoverTruth`).
        ``None``: the same as ``v`` and ``omega`` (an ideal rover).
    """

    t: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    wheel_v: float | None = None
    wheel_omega: float | None = None

    @property
    def position(self) -> np.ndarray:
        """The position ``[x, y]`` (m), shape ``(2,)``."""
        import numpy as np  # not at the top: `gnc check` reads the rover's figures without numpy

        return np.array([self.x, self.y])

    @property
    def pose(self) -> np.ndarray:
        """The pose ``[x, y, theta]`` (m, m, rad), shape ``(3,)``."""
        import numpy as np

        return np.array([self.x, self.y, self.theta])


@fast_init
@dataclass(frozen=True, slots=True)
class Measurement:
    """One sensor output.

    Attributes
    ----------
    sensor : str
        Sensor instance name, e.g. ``"gps"``, ``"ladar"``, ``"odometry"``.
    kind : str
        ``"position"``: ``z = [x, y]`` (m); ``"pose"``: ``z = [x, y, theta]`` (m, m, rad);
        ``"velocity"``: ``z = [v, omega]`` (m/s, rad/s).
    t : float
        Time of validity (s).
    z : numpy.ndarray
        The measured value, shape ``(MEASUREMENT_KINDS[kind],)``.
    R : numpy.ndarray
        The noise covariance the sensor advertises (nominal, not the fault's), shape ``(n, n)``
        with ``n = len(z)``, in the squared units of ``z``.
    valid : bool
        ``False`` when the sensor flags its output invalid (``fail`` mode); ``z`` is then garbage.
    R_gain : numpy.ndarray or None
        The covariance the filters *weigh* the measurement with, when it differs from ``R``
        (``None``: ``R``). A sensor whose errors are correlated in time advertises here their
        effective white-noise covariance, larger than their marginal one: successive outputs are not
        independent, and a filter that took them as such would average the correlated error down and
        grow over-confident. ``R`` (the marginal covariance) stays what the consistency statistics
        and the health vote compare the innovations with.
    """

    sensor: str
    kind: str
    t: float
    z: np.ndarray
    R: np.ndarray
    valid: bool
    R_gain: np.ndarray | None = None


@runtime_checkable
class Sensor(Protocol):
    """What the driver needs from a sensor.

    Attributes
    ----------
    name : str
        Instance name, unique within a run (the ``Measurement.sensor`` it produces).
    kind : str
        The ``Measurement.kind`` it produces.
    rate_hz : float
        Nominal output rate (Hz); the driver calls :meth:`measure` every ``1 / rate_hz`` s.
    """

    name: str
    kind: str
    rate_hz: float

    def measure(self, state: RoverState, world: World, rng: np.random.Generator) -> Measurement | None:
        """Measure the true ``state`` in ``world``; ``None`` when there is nothing to report."""
        ...

    def inject(self, mode: str, t: float, *, severity: float | None = None) -> None:
        """Inject fault ``mode`` (in :data:`FAULT_MODES`) at ``severity`` (``None``: the mode's default),
        taking effect for measurements at time ``>= t``."""
        ...
