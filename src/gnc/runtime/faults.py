"""Sensor fault models, and the fault injections of a run (``gnc run --inject``, ``inject`` in ``.gn``).

The paper injects faults "by intercepting the sensor measurement values ... and setting them to
modified values". Every sensor of :mod:`gnc.runtime.sensors` keeps a :class:`FaultSchedule`; a
fault takes effect for measurements at times ``>= t`` and lasts to the end of the run unless its
mode says otherwise. Several faults of one sensor compose (their offsets add, their noise factors
multiply); a ``fail`` in effect overrides everything.

Modes and their severity
------------------------
The severity is a number in the units of the sensor's measurement ``z`` (position sensors: m;
odometry: m/s); ``u`` is the sensor's fault direction, a unit vector in ``z``'s space (position
``(0.6, -0.8)``, pose ``(0.6, -0.8, 0)``, velocity ``(1, 0)``, i.e. the speed).

============  ========  ===============================================================================
mode          default   effect from time ``t0`` on (the advertised ``R`` always stays nominal)
============  ========  ===============================================================================
fail          (none)    output garbage flagged ``valid = False``; permanent (takes no severity)
degrade       1         noise x ``1 + 4 s`` and the sensor's degradation bias x ``s`` (the paper's case)
bias          0.1       ``z + s u``: a constant offset of ``s`` (m or m/s)
drift         0.02      ``z + s (t - t0) u``: an offset growing at ``s`` per second (m/s or m/s^2)
stuck         inf       the output (and its ``R``) freezes at the last one before ``t0``, for ``s`` s
dropout       2         no output at all for ``s`` seconds (``inf``: for good)
intermittent  0.3       each output is invalid garbage with probability ``s`` (``0 < s <= 1``)
noise         5         the noise standard deviation x ``s`` (``s >= 1``), unbiased
============  ========  ===============================================================================

Injection text
--------------
``SENSOR_MODE[(SEVERITY)]@t=T``: ``gps_fail@t=40``, ``ladar_drift(0.02)@t=10``,
``odometry_stuck@t=12``, ``gps_dropout(0.5)@t=3``. :func:`parse_injection` and
:func:`parse_injections` are the public entry points; errors are :class:`~gnc.diagnostics.GncError` with stable codes:

=======  =====================================================
code     meaning
=======  =====================================================
RT001    malformed injection (not ``SENSOR_MODE[(SEVERITY)]@t=T``)
RT002    unknown fault mode
RT003    injection time not a finite number of seconds >= 0
RT004    unknown sensor
RT007    a severity the mode does not accept (out of range, or ``fail(...)``)
RT008    (warning) an injection at or after the end of the run: it never took effect
=======  =====================================================
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from gnc.diagnostics import Diagnostic, GncError, did_you_mean

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "DEFAULT_SEVERITY",
    "FAULT_DIRECTIONS",
    "FAULT_MODES",
    "Degradation",
    "Fault",
    "FaultSchedule",
    "Injection",
    "check_severity",
    "parse_injection",
    "parse_injections",
    "validate_injections",
]

#: Every fault mode, in the order of the table above.
FAULT_MODES: tuple[str, ...] = ("fail", "degrade", "bias", "drift", "stuck", "dropout", "intermittent", "noise")

#: The severity a mode gets when none is written (``None``: the mode takes none).
DEFAULT_SEVERITY: dict[str, float | None] = {
    "fail": None,
    "degrade": 1.0,
    "bias": 0.1,
    "drift": 0.02,
    "stuck": math.inf,
    "dropout": 2.0,
    "intermittent": 0.3,
    "noise": 5.0,
}

#: Unit direction ``u`` of ``bias`` and ``drift`` faults, per measurement kind.
FAULT_DIRECTIONS: dict[str, tuple[float, ...]] = {
    "position": (0.6, -0.8),
    "pose": (0.6, -0.8, 0.0),
    "velocity": (1.0, 0.0),
}


def check_severity(mode: str, severity: float | None) -> str | None:
    """``None`` when ``severity`` suits ``mode`` (``None`` is its default), else why not."""
    if severity is None:
        return None
    if mode == "fail":
        return "fail takes no severity (a failed sensor's output is garbage)"
    if math.isnan(severity):
        return "the severity is not a number"
    if mode in ("degrade", "bias") and not (severity >= 0.0 and math.isfinite(severity)):
        return f"{mode} needs a finite severity >= 0"
    if mode == "drift" and not math.isfinite(severity):
        return "drift needs a finite rate"
    if mode in ("stuck", "dropout") and not severity > 0.0:
        return f"{mode} needs a duration > 0 s (inf: for good)"
    if mode == "intermittent" and not 0.0 < severity <= 1.0:
        return "intermittent needs a probability in (0, 1]"
    if mode == "noise" and not (severity >= 1.0 and math.isfinite(severity)):
        return "noise needs a finite factor >= 1 on the standard deviation"
    return None


@dataclass(frozen=True, slots=True)
class Degradation:
    """How a ``degrade`` fault changes a sensor's output.

    Attributes
    ----------
    noise_scale : float
        Factor on the noise standard deviation (>= 1).
    bias : tuple of float
        Constant offset added to ``z``, in ``z``'s units.
    """

    noise_scale: float = 5.0
    bias: tuple[float, ...] = ()

    def scaled(self, severity: float) -> Degradation:
        """``noise_scale -> 1 + severity (noise_scale - 1)``, ``bias -> severity bias`` (``severity >= 0``)."""
        if not severity >= 0.0:
            raise ValueError(f"severity must be >= 0, got {severity!r}")
        return Degradation(1.0 + severity * (self.noise_scale - 1.0), tuple(severity * b for b in self.bias))


@dataclass(frozen=True, slots=True)
class Fault:
    """One scheduled fault of a sensor.

    Attributes
    ----------
    mode : str
        One of :data:`FAULT_MODES`.
    t : float
        Start (s).
    severity : float
        The resolved severity (:data:`DEFAULT_SEVERITY` when none was given; ``nan`` for ``fail``).
    noise_scale : float
        Factor on the noise standard deviation while in effect.
    offset : tuple of float
        Constant offset on ``z`` (``degrade``, ``bias``).
    rate : tuple of float
        Offset growth per second (``drift``).
    """

    mode: str
    t: float
    severity: float = math.nan
    noise_scale: float = 1.0
    offset: tuple[float, ...] = ()
    rate: tuple[float, ...] = ()

    @property
    def end(self) -> float:
        """When the fault stops (s): ``t + severity`` for ``stuck`` and ``dropout``, else never."""
        if self.mode in ("stuck", "dropout"):
            return self.t + self.severity
        return math.inf

    def active(self, t: float) -> bool:
        return self.t <= t < self.end


@dataclass(slots=True)
class FaultSchedule:
    """The injected faults of one sensor, and what they do to its output.

    A sensor asks :meth:`noise_scale` before drawing its noise, then passes the nominal
    measurement through :meth:`apply`. Nothing here draws a random number unless a fault that
    needs one (``fail``, ``intermittent``) is in effect, so a nominal run's random stream does not
    depend on faults scheduled for later.

    Parameters
    ----------
    kind : str
        The sensor's measurement kind (for the fault direction).
    degradation : Degradation
        The sensor's ``degrade`` fault at severity 1.
    garbage : float
        Half-width of the uniform garbage of a failed output (z's units).
    """

    kind: str = "position"
    degradation: Degradation = field(default_factory=Degradation)
    garbage: float = 100.0
    faults: list[Fault] = field(default_factory=list)
    _last_out: np.ndarray | None = None
    _last_R: tuple | None = None  # (R, R_gain) of the last output: a stuck output repeats them too

    @property
    def events(self) -> list[tuple[float, str, Fault]]:
        """``(t, mode, fault)`` of every scheduled fault, in injection order."""
        return [(f.t, f.mode, f) for f in self.faults]

    def add(self, mode: str, t: float, severity: float | None = None) -> Fault:
        """Schedule ``mode`` from time ``t`` (s) at ``severity`` (``None``: the mode's default)."""
        if mode not in FAULT_MODES:
            raise ValueError(f"mode must be one of {list(FAULT_MODES)}, got {mode!r}")
        if not math.isfinite(t):
            raise ValueError(f"t must be a finite time (s), got {t!r}")
        why = check_severity(mode, severity)
        if why is not None:
            raise ValueError(f"severity {severity!r}: {why}")
        import numpy as np

        s = DEFAULT_SEVERITY[mode] if severity is None else float(severity)
        u = np.array(FAULT_DIRECTIONS[self.kind])
        n = len(u)
        fault: Fault
        if mode == "fail":
            fault = Fault(mode, float(t))
        elif mode == "degrade":
            d = self.degradation.scaled(s)
            fault = Fault(mode, float(t), s, d.noise_scale, tuple(d.bias))
        elif mode == "bias":
            fault = Fault(mode, float(t), s, offset=tuple((s * u).tolist()))
        elif mode == "drift":
            fault = Fault(mode, float(t), s, rate=tuple((s * u).tolist()))
        elif mode == "noise":
            fault = Fault(mode, float(t), s, noise_scale=s)
        else:  # stuck, dropout, intermittent
            fault = Fault(mode, float(t), s)
        if fault.offset and len(fault.offset) != n:
            raise ValueError(f"degradation bias must have length {n}, got {fault.offset!r}")
        self.faults.append(fault)
        return fault

    def active(self, t: float) -> list[Fault]:
        """The faults in effect at ``t`` (a failure in effect: only it)."""
        out = []
        for f in self.faults:
            if f.active(t):
                if f.mode == "fail":
                    return [f]
                out.append(f)
        return out

    def failed(self, t: float) -> bool:
        return bool(self.faults) and any(f.mode == "fail" and f.t <= t for f in self.faults)

    def noise_scale(self, t: float) -> float:
        """Product of the noise factors of the faults in effect (1 nominally)."""
        k = 1.0
        for f in self.faults:
            if f.noise_scale != 1.0 and f.active(t):
                k *= f.noise_scale
        return k

    def apply(self, sensor: str, kind: str, t: float, z: np.ndarray, R: np.ndarray, rng: np.random.Generator,
              wrap: int | None = None, R_gain: np.ndarray | None = None):
        """The measurement the faults make of the nominal ``z`` at time ``t``; ``None``: no output.

        ``wrap``: index of a heading component to wrap to ``(-pi, pi]`` after an offset; ``R_gain``:
        the nominal measurement's :attr:`~gnc.runtime.types.Measurement.R_gain`, passed on.
        """
        from gnc.runtime.types import Measurement

        if not self.faults:
            return Measurement(sensor, kind, t, z, R, True, R_gain)
        import numpy as np  # here, not at the module's top: `gnc check` reads the fault modes without numpy

        if self.failed(t):
            return Measurement(sensor, kind, t, rng.uniform(-self.garbage, self.garbage, len(z)), R, False, R_gain)
        act = [f for f in self.faults if f.active(t)]
        if any(f.mode == "dropout" for f in act):
            return None
        if any(f.mode == "stuck" for f in act):
            out = self._last_out if self._last_out is not None else z  # frozen at the last output
            if self._last_R is not None:
                # the whole message is frozen: its covariance too, not one the sensor computed from
                # the motion it no longer reports (the odometry's slip term, the LADAR's match)
                R, R_gain = self._last_R
        else:
            out = z
            for f in act:
                if f.offset:
                    out = out + np.array(f.offset)
                if f.rate:
                    out = out + np.array(f.rate) * (t - f.t)
            if out is not z and wrap is not None:
                out[wrap] = math.remainder(float(out[wrap]), math.tau)
            self._last_out = out
            self._last_R = (R, R_gain)
        for f in act:
            if f.mode == "intermittent" and rng.random() < f.severity:
                return Measurement(sensor, kind, t, rng.uniform(-self.garbage, self.garbage, len(z)), R, False, R_gain)
        return Measurement(sensor, kind, t, np.array(out, dtype=float), R, True, R_gain)


# ---------------------------------------------------------------------------- injections


@dataclass(frozen=True, slots=True)
class Injection:
    """A fault injection: sensor ``sensor`` enters ``mode`` at time ``t`` (s), at ``severity``.

    ``severity`` ``None`` means the mode's default (:data:`DEFAULT_SEVERITY`).
    """

    sensor: str
    mode: str
    t: float
    severity: float | None = None

    @property
    def level(self) -> float | None:
        """The severity in effect (the default when none was given)."""
        return DEFAULT_SEVERITY[self.mode] if self.severity is None else self.severity

    @property
    def label(self) -> str:
        """``SENSOR_MODE[(SEVERITY)]`` without the time."""
        sev = "" if self.severity is None else f"({self.severity:g})"
        return f"{self.sensor}_{self.mode}{sev}"

    def __str__(self) -> str:
        return f"{self.label}@t={self.t:g}"

    def to_json(self) -> dict:
        level = self.level
        return {"sensor": self.sensor, "mode": self.mode, "t": self.t,
                "severity": None if level is None or math.isinf(level) else level}


_INJECTION = re.compile(r"^(?P<head>[A-Za-z][A-Za-z0-9_]*)(?:\((?P<sev>[^()]*)\))?@t=(?P<t>\S+)$")


def _rt_error(code: str, message: str, help: str | None = None) -> GncError:
    return GncError(Diagnostic(code, message, help=help))


def parse_injection(text: str) -> Injection:
    """Parse ``SENSOR_MODE[(SEVERITY)]@t=T`` (``gps_fail@t=40``, ``ladar_drift(0.02)@t=10``).

    The mode is the part after the last underscore, so sensor names may contain underscores
    (``gps_2_fail@t=3``).

    Raises
    ------
    GncError
        ``RT001`` malformed, ``RT002`` unknown mode, ``RT003`` bad time, ``RT007`` bad severity.
    """
    raw = text
    text = text.strip()
    match = _INJECTION.match(text)
    modes = ", ".join(FAULT_MODES)
    if match is None:
        raise _rt_error(
            "RT001",
            f"malformed fault injection {raw!r}",
            help="write SENSOR_MODE[(SEVERITY)]@t=SECONDS, e.g. gps_fail@t=40 or ladar_drift(0.02)@t=10",
        )
    sensor, sep, mode = match["head"].rpartition("_")
    if not sep or not sensor:
        raise _rt_error(
            "RT001",
            f"malformed fault injection {raw!r}: no fault mode after the sensor name",
            help=f"modes are {modes}, e.g. {match['head']}_fail@t={match['t']}",
        )
    if mode not in FAULT_MODES:
        hint = did_you_mean(mode, FAULT_MODES)
        raise _rt_error("RT002", f"unknown fault mode {mode!r} in {raw!r}", help=hint or f"modes are {modes}")
    severity: float | None = None
    if match["sev"] is not None:
        try:
            severity = float(match["sev"])
        except ValueError:
            raise _rt_error("RT007", f"severity {match['sev']!r} in {raw!r} is not a number") from None
        why = check_severity(mode, severity)
        if why is not None:
            raise _rt_error("RT007", f"severity {match['sev']!r} in {raw!r}: {why}")
    try:
        t = float(match["t"])
    except ValueError:
        t = math.nan
    if not math.isfinite(t) or t < 0.0:
        raise _rt_error(
            "RT003", f"injection time {match['t']!r} in {raw!r} is not a finite number of seconds >= 0"
        )
    return Injection(sensor, mode, t, severity)


def parse_injections(texts: Iterable[str], sensors: Iterable[str] | None = None) -> tuple[Injection, ...]:
    """Parse several injections, collecting every error; check sensor names when ``sensors`` is given."""
    out: list[Injection] = []
    problems: list[Diagnostic] = []
    for text in texts:
        try:
            out.append(parse_injection(text))
        except GncError as err:
            problems.extend(err.diagnostics)
    if sensors is not None:
        try:
            validate_injections(out, sensors)
        except GncError as err:
            problems.extend(err.diagnostics)
    if problems:
        raise GncError(problems)
    return tuple(out)


def validate_injections(injections: Iterable[Injection], sensors: Iterable[str]) -> None:
    """Raise ``RT004`` for every injection naming a sensor not in ``sensors``."""
    names = list(sensors)
    problems = [
        Diagnostic(
            "RT004",
            f"fault injection {str(inj)!r} names unknown sensor {inj.sensor!r}",
            help=did_you_mean(inj.sensor, names) or f"sensors are {', '.join(names)}",
        )
        for inj in injections
        if inj.sensor not in names
    ]
    if problems:
        raise GncError(problems)


# ---------------------------------------------------------------------------- detection


def detection_report(injections: Iterable[Injection], changes: Iterable, t_end: float) -> tuple[list[dict], list[str]]:
    """How the health vote answered each injection: ``(per-fault records, wrongly blamed sensors)``.

    A fault is *detected* when its sensor's estimated health is first lowered at or after the
    injection time; its *latency* is the time from the injection to that change. A sensor lowered
    while no fault of its own had been injected is *wrongly blamed*. ``changes`` are
    :class:`~gnc.runtime.health.HealthChange` records (``t``, ``sensor``, ``old``, ``new``).

    Each record: ``injection`` (its text), ``sensor``, ``mode``, ``severity``, ``t``, ``effective``
    (``t`` before ``t_end``: the fault took effect), ``detected``, ``t_detect``, ``latency`` (s, or
    ``None``), ``level`` (the first lowered level's name) and ``final_level``.
    """
    changes = sorted(changes, key=lambda c: c.t)
    injections = list(injections)
    records = []
    for inj in injections:
        mine = [c for c in changes if c.sensor == inj.sensor and c.t >= inj.t]
        first = mine[0] if mine else None
        rec = inj.to_json()
        rec.update(
            injection=str(inj),
            effective=inj.t < t_end,
            detected=first is not None,
            t_detect=None if first is None else round(first.t, 6),
            latency=None if first is None else round(first.t - inj.t, 6),
            level=None if first is None else first.new.name,
            final_level=None if first is None else mine[-1].new.name,
        )
        records.append(rec)
    wrong = sorted({c.sensor for c in changes
                    if not any(inj.sensor == c.sensor and inj.t <= c.t for inj in injections)})
    return records, wrong


def late_injection_warnings(injections: Iterable[Injection], t_end: float) -> list[Diagnostic]:
    """``RT008`` warnings for injections at or after the end of the run (they never took effect)."""
    return [Diagnostic("RT008", f"fault injection {str(inj)!r} is at or after the end of the run "
                       f"(t = {t_end:.2f} s): it never took effect", severity="warning",
                       help="inject earlier, or raise --max-time if the mission timed out")
            for inj in injections if inj.t >= t_end]
