"""Unicycle rover kinematics and a leg-following waypoint controller.

Model
-----
The state is ``(x, y, theta, v, omega)`` (m, m, rad, m/s, rad/s). The rover obeys the unicycle
kinematics::

    dx/dt = v cos(theta),    dy/dt = v sin(theta),    dtheta/dt = omega

with the commanded speed and turn rate first clipped to the limits ``|v| <= v_max``,
``|omega| <= omega_max`` and then approached at bounded acceleration ``|dv/dt| <= accel_max``,
``|domega/dt| <= alpha_max``. :meth:`Rover.step` integrates a call's ``dt`` in equal sub-steps of at
most ``step_s`` (default 0.01 s, 100 Hz): in each sub-step ``h`` the rate-limited ``v`` and
``omega`` are held constant and the arc is integrated exactly::

    theta' = theta + omega h
    x' = x + (v / omega) (sin theta' - sin theta),   y' = y - (v / omega) (cos theta' - cos theta)

(the straight-line limit ``x' = x + v h cos theta`` when ``|omega h| < 1e-9``).

API (what a driver needs; nothing else is required)
---------------------------------------------------
``rover = Rover(RoverState(t=0, x=0, y=0, theta=0, v=0, omega=0))``
    The true rover; ``rover.state`` is the current :class:`~gnc.runtime.types.RoverState`.
``rover.step(dt, command) -> RoverState``
    Advance ``dt`` seconds under ``command`` (a :class:`Command`; :data:`STOP` is ``Command(0, 0)``).
``ctrl = WaypointController.for_leg(leg, tolerance=0.1)``
    Drive a :class:`~gnc.runtime.world.Leg`; ``ctrl.command(pose)`` gives the :class:`Command` for
    the (estimated) pose ``[x, y, theta]``; ``ctrl.arrived(pose)`` is true within ``tolerance`` of
    the leg's end; ``command`` returns the :data:`STOP` object itself near the goal (so
    ``cmd is STOP`` tests for it; see the class docstring).
``rover.step(dt, STOP)`` / ``rover.at_rest``
    Safing: command :data:`STOP` until ``rover.at_rest`` (the deceleration takes
    ``v / accel_max`` seconds).
``drive_leg(rover, ctrl)``
    Closes the loop on the *true* pose until the rover rests at the leg's end (tests, demos).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from gnc.runtime.types import RoverState, fast_init

if TYPE_CHECKING:
    import numpy as np

    from gnc.runtime.world import Leg

__all__ = ["IDEAL", "STOP", "Command", "Rover", "RoverLimits", "RoverTruth", "WaypointController", "drive_leg",
           "wrap_angle"]


def wrap_angle(a: float) -> float:
    """Wrap an angle to ``(-pi, pi]`` (rad)."""
    w = math.remainder(a, math.tau)
    return math.pi if w == -math.pi else w


@fast_init
@dataclass(frozen=True, slots=True)
class Command:
    """A velocity command to the rover.

    Attributes
    ----------
    v : float
        Commanded forward speed (m/s).
    omega : float
        Commanded turn rate (rad/s).
    """

    v: float
    omega: float


#: The safing command: come to rest and hold.
STOP = Command(0.0, 0.0)


@dataclass(frozen=True, slots=True)
class RoverLimits:
    """Actuator limits of the rover.

    Attributes
    ----------
    v_max : float
        Largest forward speed (m/s); the paper's mission bounds the speed to ``[0.1, 1]`` m/s.
    omega_max : float
        Largest turn rate (rad/s).
    accel_max : float
        Largest ``|dv/dt|`` (m/s^2).
    alpha_max : float
        Largest ``|domega/dt|`` (rad/s^2).
    """

    v_max: float = 1.0
    omega_max: float = 1.0
    accel_max: float = 1.0
    alpha_max: float = 3.0

    def __post_init__(self) -> None:
        for name in ("v_max", "omega_max", "accel_max", "alpha_max"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")


@dataclass(frozen=True, slots=True)
class RoverTruth:
    """How the true rover differs from the filters' model: wheel slip and terrain disturbances.

    The wheels follow the command through the actuator limits (:class:`RoverLimits`). The ground
    speed and turn rate are the wheels' less slip, plus a disturbance::

        v = (1 - s) v_wheel + d_v,    omega = (1 - s_w) omega_wheel + d_w

    where the slip ratios ``s``, ``s_w`` are first-order Gauss-Markov processes with means
    ``slip``, ``yaw_slip``, standard deviations ``slip_sd``, ``yaw_slip_sd`` and correlation time
    ``slip_tau``, and ``d_v``, ``d_w`` are zero-mean Gauss-Markov disturbances (bumps, soft
    patches) with standard deviations ``v_noise``, ``omega_noise`` and correlation time
    ``noise_tau``, felt only while the wheels turn (a rover at rest with its brakes on stays put).
    Odometry measures the wheels, so slip is an error the filters must carry.

    Defaults are typical of a small wheeled rover on firm ground: longitudinal slip of a few
    per cent (Wong, *Theory of Ground Vehicles*, slip-traction curves on firm soil), more in yaw
    (skid steering); odometry errors of a few per cent of the distance travelled (Borenstein and
    Feng, "Measurement and correction of systematic odometry errors in mobile robots", IEEE Trans.
    Robotics and Automation 12(6), 1996). :data:`IDEAL` is the idealised rover (no slip, no
    disturbance).

    Attributes
    ----------
    slip, slip_sd : float
        Mean and standard deviation of the longitudinal slip ratio.
    yaw_slip, yaw_slip_sd : float
        Mean and standard deviation of the turn-rate slip ratio.
    slip_tau : float
        Slip correlation time (s).
    v_noise : float
        Standard deviation of the ground-speed disturbance (m/s).
    omega_noise : float
        Standard deviation of the turn-rate disturbance (rad/s).
    noise_tau : float
        Disturbance correlation time (s).
    """

    slip: float = 0.02
    slip_sd: float = 0.01
    yaw_slip: float = 0.03
    yaw_slip_sd: float = 0.02
    slip_tau: float = 3.0
    v_noise: float = 0.01
    omega_noise: float = 0.01
    noise_tau: float = 0.5

    def __post_init__(self) -> None:
        for name in ("slip", "yaw_slip"):
            if not -0.5 <= getattr(self, name) < 0.9:
                raise ValueError(f"{name} must be a slip ratio in [-0.5, 0.9), got {getattr(self, name)!r}")
        for name in ("slip_sd", "yaw_slip_sd", "v_noise", "omega_noise"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("slip_tau", "noise_tau"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0 s, got {getattr(self, name)!r}")

    @property
    def ideal(self) -> bool:
        """No slip and no disturbance: the rover is exactly the filters' model."""
        return not (self.slip or self.slip_sd or self.yaw_slip or self.yaw_slip_sd or self.v_noise
                    or self.omega_noise)


#: The idealised rover: no slip, no disturbance (the truth is the filters' model).
IDEAL = RoverTruth(0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.5)


def _integrate(n, h, v_cmd, w_cmd, dv_max, dw_max, x, y, th, v, w, noisy, ps, pd, m_s, m_w, q_s, q_w, q_dv, q_dw,
               sl, sw, d_v, d_w, buf, bi):
    """``n`` sub-steps of :meth:`Rover.step` (its docstring; one source for the plain-Python and the
    compiled rover, :mod:`gnc.runtime._rover_numba`): the wheels approach ``(v_cmd, w_cmd)`` by at
    most ``(dv_max, dw_max)`` a sub-step ``h``; with ``noisy`` the slip ratios and disturbances
    ``(sl, sw, d_v, d_w)`` advance as first-order Gauss-Markov processes (factors ``ps``, ``pd``,
    means ``m_s``, ``m_w``, gains ``q_*``) on the normal draws ``buf[bi:]``, four a sub-step (the
    caller provides ``4 n`` of them). Returns ``(x, y, th, v, w, vg, wg, sl, sw, d_v, d_w, bi)``:
    the pose, the wheels', the ground's speed and turn rate of the last sub-step, the processes
    and the next draw's index. Plain floats and math: a sub-step costs ~1 us this way in Python,
    numpy would cost ~20x more."""
    vg = wg = 0.0
    s_th, c_th = math.sin(th), math.cos(th)  # of the current th (an arc's end is the next arc's start)
    for _ in range(n):
        if noisy:  # the slip ratios and disturbances: first-order Gauss-Markov processes
            sl = m_s + ps * (sl - m_s) + q_s * buf[bi]
            sw = m_w + ps * (sw - m_w) + q_w * buf[bi + 1]
            d_v = pd * d_v + q_dv * buf[bi + 2]
            d_w = pd * d_w + q_dw * buf[bi + 3]
            bi += 4
        # v += clip(v_cmd - v, -dv_max, dv_max), and the same for w
        a = v_cmd - v
        v += dv_max if a > dv_max else (-dv_max if a < -dv_max else a)
        a = w_cmd - w
        w += dw_max if a > dw_max else (-dw_max if a < -dw_max else a)
        if v == 0.0 and w == 0.0:  # at rest, brakes on: no slip, no disturbance
            vg = wg = 0.0
            continue
        if noisy:
            vg = (1.0 - sl) * v + d_v
            wg = (1.0 - sw) * w + d_w
        else:
            vg, wg = v, w
        dth = wg * h
        if -1e-9 < dth < 1e-9:
            x += vg * h * c_th
            y += vg * h * s_th
            th += dth
            s_th, c_th = math.sin(th), math.cos(th)
        else:
            th_new = th + dth
            s_new, c_new = math.sin(th_new), math.cos(th_new)
            x += (vg / wg) * (s_new - s_th)
            y -= (vg / wg) * (c_new - c_th)
            th = th_new
            s_th, c_th = s_new, c_new
    return x, y, th, v, w, vg, wg, sl, sw, d_v, d_w, bi


class Rover:
    """The true (simulated) rover.

    Parameters
    ----------
    state : RoverState
        Initial state.
    limits : RoverLimits
        Actuator limits.
    step_s : float
        Largest integration sub-step (s); a call to :meth:`step` uses ``ceil(dt / step_s)`` equal
        sub-steps.
    truth : RoverTruth, optional
        Slip and disturbances (default :data:`IDEAL`: none).
    rng : numpy.random.Generator, optional
        The truth's random numbers (needed unless ``truth`` is ideal).
    """

    __slots__ = ("_state", "limits", "step_s", "truth", "_rng", "_buf", "_bi", "_wv", "_ww", "_s", "_sw",
                 "_dv", "_dw", "_gm_for", "_gm", "_noisy", "_integrate")

    def __init__(self, state: RoverState, limits: RoverLimits | None = None, step_s: float = 0.01,
                 truth: RoverTruth | None = None, rng: np.random.Generator | None = None) -> None:
        if not step_s > 0.0:
            raise ValueError(f"step_s must be > 0 s, got {step_s!r}")
        self.limits = limits if limits is not None else RoverLimits()
        self.step_s = float(step_s)
        self.truth = truth if truth is not None else IDEAL
        if not self.truth.ideal and rng is None:
            raise ValueError("a rover with slip or disturbances needs an rng")
        self._rng = rng
        self._buf: list[float] | np.ndarray = []  # normal draws for the truth's processes, four a sub-step
        self._bi = 0
        self._noisy = not self.truth.ideal
        self._integrate = _integrate
        self._gm_for = math.nan
        self._gm = (0.0, 0.0, 0.0, 0.0)
        self.reset(state)

    @property
    def state(self) -> RoverState:
        """The current true state."""
        return self._state

    @property
    def at_rest(self) -> bool:
        """The wheels stand still exactly (the rate limiter lands on zero, it does not ring)."""
        return self._wv == 0.0 and self._ww == 0.0

    def warm_up(self, compiled: bool) -> None:
        """Integrate with the compiled sub-step loop (:mod:`gnc.runtime._rover_numba`, loaded now:
        not flight time) when ``compiled``, else in plain Python; both do the same floating-point
        operations (the same states, bit for bit)."""
        import numpy as np  # not at the top: `gnc check` flies the rover's kinematics without numpy

        if compiled:
            from gnc.runtime._rover_numba import integrate

            self._integrate = integrate
            self._buf = np.array(self._buf, dtype=float)  # the kernel reads an array
            integrate(1, 0.01, 0.0, 0.0, 0.01, 0.03, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0.0, 0.0, 0.0, 0.0, 0.0,
                      0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, self._buf, 0)
        else:
            self._integrate = _integrate
            self._buf = self._buf.tolist() if isinstance(self._buf, np.ndarray) else list(self._buf)

    def step(self, dt: float, command: Command) -> RoverState:
        """Advance the rover by ``dt`` seconds under ``command``.

        Parameters
        ----------
        dt : float
            Duration (s), ``>= 0``.
        command : Command
            Held constant over ``dt``; clipped to the limits, then approached at bounded
            acceleration.

        Returns
        -------
        RoverState
            The new state (also ``self.state``).
        """
        if not dt >= 0.0 or math.isinf(dt):
            raise ValueError(f"dt must be a finite duration >= 0 s, got {dt!r}")
        if dt == 0.0:
            return self._state
        lim = self.limits
        v_cmd = min(max(command.v, -lim.v_max), lim.v_max)
        w_cmd = min(max(command.omega, -lim.omega_max), lim.omega_max)
        n = max(1, math.ceil(dt / self.step_s - 1e-9))
        h = dt / n
        dv_max, dw_max = lim.accel_max * h, lim.alpha_max * h
        s = self._state
        x, y, th = s.x, s.y, s.theta
        v, w = self._wv, self._ww
        tr = self.truth
        noisy = self._noisy
        if noisy:
            if h != self._gm_for:
                ps, pd = math.exp(-h / tr.slip_tau), math.exp(-h / tr.noise_tau)
                self._gm = (ps, math.sqrt(1.0 - ps * ps), pd, math.sqrt(1.0 - pd * pd))
                self._gm_for = h
            ps, qs, pd, qd = self._gm
            m_s, m_w = tr.slip, tr.yaw_slip
            q_s, q_w, q_dv, q_dw = qs * tr.slip_sd, qs * tr.yaw_slip_sd, qd * tr.v_noise, qd * tr.omega_noise
        else:
            ps = pd = m_s = m_w = q_s = q_w = q_dv = q_dw = 0.0
        sl, sw, d_v, d_w = self._s, self._sw, self._dv, self._dw
        buf, bi = self._buf, self._bi
        integrate = self._integrate
        while True:
            # the sub-steps the buffer of normal draws covers (four a sub-step), the rest after a refill
            k = min(n, (len(buf) - bi) >> 2) if noisy else n
            if k == 0:
                buf = self._rng.standard_normal(4096)
                buf = self._buf = buf if integrate is not _integrate else buf.tolist()
                bi = 0
                continue
            x, y, th, v, w, vg, wg, sl, sw, d_v, d_w, bi = integrate(
                k, h, v_cmd, w_cmd, dv_max, dw_max, x, y, th, v, w, noisy, ps, pd, m_s, m_w, q_s, q_w, q_dv, q_dw,
                sl, sw, d_v, d_w, buf, bi)
            n -= k
            if n == 0:
                break
        self._wv, self._ww = v, w
        if not noisy:
            self._state = RoverState(s.t + dt, x, y, wrap_angle(th), v, w)
            return self._state
        self._bi = bi
        self._s, self._sw, self._dv, self._dw = sl, sw, d_v, d_w
        self._state = RoverState(s.t + dt, x, y, wrap_angle(th), vg, wg, v, w)
        return self._state

    def reset(self, state: RoverState) -> None:
        """Place the rover at ``state`` (e.g. the start of a run); slip starts at its mean."""
        self._state = state
        self._wv = state.v if state.wheel_v is None else state.wheel_v
        self._ww = state.omega if state.wheel_omega is None else state.wheel_omega
        self._s, self._sw = self.truth.slip, self.truth.yaw_slip
        self._dv = self._dw = 0.0


@dataclass(frozen=True, slots=True)
class WaypointController:
    """Drive a straight leg ``start -> goal`` and stop within ``tolerance`` of its end.

    The controller follows the leg's line with a look-ahead point (pure pursuit on the line):
    with ``s`` the along-track distance of the rover's projection on the leg and ``L`` the
    look-ahead, the aim point is ``A + min(s + L, |B - A|) u`` and the heading command::

        theta_d = atan2(aim - p),    e = wrap(theta_d - theta),    omega = clip(k_heading e)

    Speed ramps down near the goal so that the rate-limited rover stops without overshoot::

        v = clip(k_speed rho, v_min, v_cruise) * max(0, cos e) ,   0 if |e| > turn_in_place

    where ``rho = |B - p|``; with ``|e|`` above ``turn_in_place`` the rover turns on the spot (it
    does so at a checkpoint where the route turns). The command is :data:`STOP` once
    ``rho <= stop_fraction * tolerance``, or once ``rho <= tolerance`` with the rover past the leg's
    end (``s >= |B - A|``): it aims at the goal, not at the edge of the arrival circle.

    Attributes
    ----------
    start, goal : tuple of float
        Leg end points ``A``, ``B`` (m).
    tolerance : float
        Arrival radius (m).
    v_cruise, v_min : float
        Cruise and approach floor speed (m/s).
    lookahead : float
        Look-ahead ``L`` (m).
    k_heading : float
        Heading gain (1/s).
    k_speed : float
        Approach gain (1/s).
    omega_max : float
        Turn-rate command limit (rad/s).
    turn_in_place : float
        Heading error above which the rover turns on the spot (rad).
    stop_fraction : float
        Stop radius as a fraction of ``tolerance``, in ``(0, 1]``.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    tolerance: float = 0.1
    v_cruise: float = 0.5
    v_min: float = 0.1
    lookahead: float = 0.4
    k_heading: float = 2.0
    k_speed: float = 1.0
    omega_max: float = 1.0
    turn_in_place: float = 0.6
    stop_fraction: float = 0.3

    def __post_init__(self) -> None:
        if not self.tolerance > 0.0:
            raise ValueError(f"tolerance must be > 0 m, got {self.tolerance!r}")
        if not 0.0 < self.v_min <= self.v_cruise:
            raise ValueError(f"need 0 < v_min <= v_cruise, got v_min={self.v_min!r}, v_cruise={self.v_cruise!r}")
        if not 0.0 < self.stop_fraction <= 1.0:
            raise ValueError(f"stop_fraction must be in (0, 1], got {self.stop_fraction!r}")

    @classmethod
    def for_leg(cls, leg: Leg, tolerance: float = 0.1, **gains: float) -> WaypointController:
        """A controller for a :class:`~gnc.runtime.world.Leg` (``gains``: any other attribute)."""
        return cls((leg.start.x, leg.start.y), (leg.end.x, leg.end.y), tolerance, **gains)

    def distance_to_goal(self, pose: np.ndarray | RoverState) -> float:
        """``rho = |B - p|`` (m)."""
        x, y, _ = _xyt(pose)
        return math.hypot(self.goal[0] - x, self.goal[1] - y)

    def arrived(self, pose: np.ndarray | RoverState) -> bool:
        """``rho <= tolerance``."""
        return self.distance_to_goal(pose) <= self.tolerance

    def command(self, pose: np.ndarray | RoverState) -> Command:
        """The command for the rover at ``pose`` (``[x, y, theta]`` or a RoverState)."""
        x, y, th = _xyt(pose)
        gx, gy = self.goal
        rho = math.hypot(gx - x, gy - y)
        if rho <= self.stop_fraction * self.tolerance:
            return STOP
        ax, ay = self.start
        lx, ly = gx - ax, gy - ay
        length = math.hypot(lx, ly)
        if length > 0.0:
            ux, uy = lx / length, ly / length
            s = (x - ax) * ux + (y - ay) * uy
            if rho <= self.tolerance and s >= length:
                return STOP
            along = min(max(s, 0.0) + self.lookahead, length)
            aim_x, aim_y = ax + along * ux, ay + along * uy
            if math.hypot(aim_x - x, aim_y - y) < 1e-6:
                aim_x, aim_y = gx, gy
        else:
            aim_x, aim_y = gx, gy
        err = wrap_angle(math.atan2(aim_y - y, aim_x - x) - th)
        omega = min(max(self.k_heading * err, -self.omega_max), self.omega_max)
        if abs(err) > self.turn_in_place:
            return Command(0.0, omega)
        v = min(max(self.k_speed * rho, self.v_min), self.v_cruise) * max(0.0, math.cos(err))
        return Command(v, omega)


def _xyt(pose: np.ndarray | RoverState) -> tuple[float, float, float]:
    if isinstance(pose, RoverState):
        return pose.x, pose.y, pose.theta
    import numpy as np

    if type(pose) is np.ndarray and pose.shape == (3,) and pose.dtype == np.float64:
        x, y, th = pose.tolist()  # the executive's estimate, every control step
        return x, y, th
    p = np.asarray(pose, dtype=float)
    if p.shape != (3,):
        raise ValueError(f"pose must be [x, y, theta] with shape (3,), got shape {p.shape}")
    return float(p[0]), float(p[1]), float(p[2])


def drive_leg(rover: Rover, controller: WaypointController, dt: float = 0.05, timeout: float = 120.0) -> RoverState:
    """Drive ``rover`` with ``controller`` on its true pose until it arrives and rests, or ``timeout``.

    A convenience for tests and demos (the runtime driver closes the loop on the *estimated* pose).

    Parameters
    ----------
    rover : Rover
    controller : WaypointController
    dt : float
        Control period (s).
    timeout : float
        Simulated-time budget (s) for the leg.

    Returns
    -------
    RoverState
        The state at rest at the leg's end, or when the budget ran out.
    """
    t_end = rover.state.t + timeout
    while rover.state.t < t_end:
        cmd = controller.command(rover.state)
        rover.step(dt, cmd)
        if cmd is STOP and rover.at_rest:
            break
    return rover.state
