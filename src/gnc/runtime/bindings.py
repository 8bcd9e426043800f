"""The runtime's reading of a mission's model bindings: sensor options, the true rover, the filters, injections.

========================================  ==========================================================
``.gn``                                   runtime
========================================  ==========================================================
``sensor g : dgps(hz = 10, sigma = 1/50)``  :class:`~gnc.runtime.sensors.DGPS` options
``sensor l : ladar(mode = scan)``         :class:`~gnc.runtime.sensors.Ladar` (``mode`` ``map`` or ``scan``)
``controlled by waypoint(position, slip = 1/20)``  the true rover (:class:`~gnc.runtime.rover.RoverTruth`,
                                          and its actuator limits; ``truth = ideal``: no slip, no noise)
``estimated by kalman_bank(gps, ..., q_xy = 1/10000)``  the filters' process noise
                                          (:class:`~gnc.runtime.kalman.ProcessNoise`)
``inject ladar_drift(1/50) at 10``        a fault injection (:mod:`gnc.runtime.faults`)
========================================  ==========================================================

Errors are diagnostics with the declaration's span: ``RT010`` an unknown option or a bad value,
and the injection codes of :mod:`gnc.runtime.faults` (``RT002`` mode, ``RT004`` sensor, ``RT007``
severity) for ``inject`` declarations.
"""

from __future__ import annotations

from dataclasses import replace

from gnc.diagnostics import Diagnostic, did_you_mean
from gnc.ir import goalnet as ir
from gnc.runtime.faults import FAULT_MODES, Injection, check_severity

__all__ = [
    "FILTER_OPTIONS",
    "SENSOR_OPTIONS",
    "TRUTH_OPTIONS",
    "binding_problems",
    "build_sensors",
    "mission_injections",
    "process_noise",
    "rover_limits",
    "rover_truth",
]

#: Sensor kind -> option -> (constructor argument, allowed words or None for a number).
SENSOR_OPTIONS: dict[str, dict[str, tuple[str, tuple[str, ...] | None]]] = {
    "dgps": {"hz": ("rate_hz", None), "sigma": ("sigma", None)},
    "ladar": {"hz": ("rate_hz", None), "beams": ("beams", None), "range": ("max_range", None),
              "sigma": ("sigma_r", None), "mode": ("mode", ("map", "scan"))},
    "odometry": {"hz": ("rate_hz", None), "tau": ("tau", None)},
}

#: Options of the pose's ``controlled by`` binding: the true rover's slip and disturbances
#: (:class:`~gnc.runtime.rover.RoverTruth` fields), its actuator limits (``accel``, ``alpha``,
#: ``omega_max``), and ``truth = ideal | slip``.
TRUTH_OPTIONS: tuple[str, ...] = ("slip", "slip_sd", "yaw_slip", "yaw_slip_sd", "slip_tau", "v_noise",
                                  "omega_noise", "noise_tau", "accel", "alpha", "omega_max", "truth")

#: Options of the pose's ``estimated by`` binding: the filters' process-noise densities.
FILTER_OPTIONS: tuple[str, ...] = ("q_xy", "q_theta", "q_v", "q_omega", "q_xy_dr", "q_theta_dr")

_SENSOR_CLASSES: dict = {}


def _classes() -> dict:
    if not _SENSOR_CLASSES:
        from gnc.runtime.sensors import DGPS, Ladar, Odometry

        _SENSOR_CLASSES.update(dgps=DGPS, ladar=Ladar, odometry=Odometry)
    return _SENSOR_CLASSES


def _check_options(what: str, options, allowed: dict[str, tuple[str, ...] | None], span) -> list[Diagnostic]:
    problems = []
    for key, value in options:
        if key not in allowed:
            problems.append(Diagnostic("RT010", f"{what} has no option '{key}'", span,
                                       help=did_you_mean(key, allowed) or f"options are {', '.join(allowed)}"))
            continue
        words = allowed[key]
        if words is None and isinstance(value, str):
            problems.append(Diagnostic("RT010", f"{what}: option '{key}' is a number, not '{value}'", span))
        elif words is not None and value not in words:
            problems.append(Diagnostic("RT010", f"{what}: option '{key}' is one of {', '.join(words)}, not "
                                       f"'{value}'", span, help=did_you_mean(str(value), words)))
    return problems


def binding_problems(net: ir.GoalNetwork) -> list[Diagnostic]:
    """Every ``RT0xx`` diagnostic of the mission's sensor, rover and filter options and injections."""
    problems: list[Diagnostic] = []
    for decl in net.sensors.values():
        allowed = {k: words for k, (_, words) in SENSOR_OPTIONS[decl.kind].items()}
        problems += _check_options(f"sensor '{decl.name}' ({decl.kind})", decl.options, allowed, decl.span)
    pose = net.pose()
    if pose is not None:
        if pose.controller is not None:
            allowed = {k: (("ideal", "slip") if k == "truth" else None) for k in TRUTH_OPTIONS}
            problems += _check_options(f"'controlled by {pose.controller.func}'", pose.controller.options, allowed,
                                       pose.controller.span or pose.span)
            if not problems:
                try:
                    rover_truth(net)
                    rover_limits(net)
                except ValueError as err:
                    problems.append(Diagnostic("RT010", f"'controlled by {pose.controller.func}': {err}",
                                               pose.controller.span or pose.span))
        if pose.estimator is not None:
            allowed = {k: None for k in FILTER_OPTIONS}
            problems += _check_options(f"'estimated by {pose.estimator.func}'", pose.estimator.options, allowed,
                                       pose.estimator.span or pose.span)
            for key, value in pose.estimator.options:
                if key in FILTER_OPTIONS and not isinstance(value, str) and not value > 0:
                    problems.append(Diagnostic("RT010", f"'estimated by {pose.estimator.func}': {key} must be > 0",
                                               pose.estimator.span or pose.span))
    for inj in net.injections:
        problems += _injection_problems(net, inj)
    return problems


def _injection_problems(net: ir.GoalNetwork, inj: ir.Inject) -> list[Diagnostic]:
    sensor, sep, mode = inj.name.rpartition("_")
    if not sep or not sensor:
        return [Diagnostic("RT001", f"'inject {inj.name}' names no fault mode (write SENSOR_MODE)", inj.span,
                           help=f"modes are {', '.join(FAULT_MODES)}, e.g. inject {inj.name}_fail at {inj.t}")]
    out = []
    if mode not in FAULT_MODES:
        out.append(Diagnostic("RT002", f"unknown fault mode '{mode}' in 'inject {inj.name}'", inj.span,
                              help=did_you_mean(mode, FAULT_MODES) or f"modes are {', '.join(FAULT_MODES)}"))
    if sensor not in net.sensors:
        out.append(Diagnostic("RT004", f"'inject {inj.name}' names unknown sensor '{sensor}'", inj.span,
                              help=did_you_mean(sensor, net.sensors) or f"sensors are {', '.join(net.sensors)}"))
    if mode in FAULT_MODES and inj.severity is not None:
        why = check_severity(mode, float(inj.severity))
        if why is not None:
            out.append(Diagnostic("RT007", f"'inject {inj.name}({inj.severity})': {why}", inj.span))
    if inj.t < 0:
        out.append(Diagnostic("RT003", f"'inject {inj.name}' at {inj.t}: the time must be >= 0 s", inj.span))
    return out


def mission_injections(net: ir.GoalNetwork) -> tuple[Injection, ...]:
    """The mission's own ``inject`` declarations (checked by :func:`binding_problems`)."""
    out = []
    for inj in net.injections:
        sensor, _, mode = inj.name.rpartition("_")
        out.append(Injection(sensor, mode, float(inj.t), None if inj.severity is None else float(inj.severity)))
    return tuple(out)


def build_sensors(net: ir.GoalNetwork) -> list:
    """Fresh runtime sensors of the mission's ``sensor`` declarations."""
    classes = _classes()
    out = []
    for decl in net.sensors.values():
        names = SENSOR_OPTIONS[decl.kind]
        kwargs: dict = {}
        for key, value in decl.options:
            arg, words = names[key]
            kwargs[arg] = value if words is not None else (int(value) if key == "beams" else float(value))
        out.append(classes[decl.kind](name=decl.name, **kwargs))
    return out


def rover_truth(net: ir.GoalNetwork, default=None):
    """The true rover of the pose's ``controlled by`` options (``default``: the
    :class:`~gnc.runtime.rover.RoverTruth` defaults), or ``None`` when the binding gives none."""
    from gnc.runtime.rover import IDEAL, RoverTruth

    pose = net.pose()
    opts = dict(pose.controller.options) if pose is not None and pose.controller is not None else {}
    fields = {k: float(v) for k, v in opts.items() if k in RoverTruth.__dataclass_fields__}
    if not fields and "truth" not in opts:
        return default
    base = IDEAL if opts.get("truth") == "ideal" else (default if default is not None else RoverTruth())
    return replace(base, **fields)


def rover_limits(net: ir.GoalNetwork, limits=None):
    """``limits`` (a :class:`~gnc.runtime.rover.RoverLimits`) with the binding's ``accel``,
    ``alpha`` and ``omega_max``."""
    from gnc.runtime.rover import RoverLimits

    limits = limits if limits is not None else RoverLimits()
    pose = net.pose()
    opts = dict(pose.controller.options) if pose is not None and pose.controller is not None else {}
    names = {"accel": "accel_max", "alpha": "alpha_max", "omega_max": "omega_max"}
    changes = {names[k]: float(v) for k, v in opts.items() if k in names}
    return replace(limits, **changes) if changes else limits


def process_noise(net: ir.GoalNetwork, noise):
    """``noise`` (a :class:`~gnc.runtime.kalman.ProcessNoise`) with the ``estimated by`` options."""
    pose = net.pose()
    opts = dict(pose.estimator.options) if pose is not None and pose.estimator is not None else {}
    changes = {k: float(v) for k, v in opts.items() if k in FILTER_OPTIONS}
    return replace(noise, **changes) if changes else noise
