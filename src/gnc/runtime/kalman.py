r"""The bank of extended Kalman filters: one per combination of sensors (multiple-model estimation).

The paper (Section III.B, after Drolet, Michaud and Côté) estimates the rover's pose with "different
Kalman filters ... for each possible combination of sensors" and takes the estimate from the filter
that matches the sensors currently believed healthy. :class:`FilterBank` runs all of them on the same
measurement stream: filter ``k`` uses exactly the sensors whose bit is set in ``k`` (``k = 1 .. 2**n - 1``;
7 filters for 3 sensors, 31 for 5). Row ``0`` (the empty combination) is the dead-reckoning filter:
it receives no measurement and is re-seeded from the last selected estimate when the healthy set
becomes empty.

All filters share one time axis, so one call predicts or updates the whole bank: the state array
has shape ``(2**n, 5)`` and the covariance array ``(2**n, 5, 5)``. Two implementations of the same
algebra exist: numpy, vectorised across the filters (at this size its cost is numpy's per-call
overhead, ~40 us per measurement), and an optional numba-compiled loop
(:mod:`gnc.runtime._bank_numba`, ~6 us), chosen by ``backend``; tests check that they agree.

State and process model
-----------------------
The state is ``s = [x, y, theta, v, omega]`` (m, m, rad, m/s, rad/s): a unicycle. Over a step ``dt``
speed and turn rate change by ``(dv, dw)`` and the pose is advanced with the mean speed and turn
rate of the step and the mid-step heading (the midpoint rule: second order, exact for a straight
constant-acceleration step):

.. math::

    \bar v = v + dv/2, \quad \bar\omega = \omega + d\omega/2, \quad
    \theta_m = \theta + \bar\omega\,\Delta t/2,

    x' = x + \bar v \cos\theta_m\,\Delta t, \quad y' = y + \bar v \sin\theta_m\,\Delta t, \quad
    \theta' = \theta + \bar\omega\,\Delta t, \quad v' = v + dv, \quad \omega' = \omega + d\omega.

Without a known command ``dv = dw = 0`` (speed and turn rate are random walks). With the commanded
``(v_c, omega_c)`` known (:meth:`FilterBank.set_control`, as flight software knows its own
commands), ``(dv, dw)`` is the step of the *commanded profile* ``u_p``: the command approached at
the actuators' rate limits, ``dv = clip(v_c - u_p, -a dt, a dt)`` (likewise ``dw`` with
``alpha``), the same for every filter. Speed and turn rate thus follow the wheels' commanded
profile while their offset from it (wheel slip, terrain: the ground does not move exactly as the
wheels turn) is a random walk that the measurements estimate, ``d v' / d v = 1``. (An earlier
model pinned ``v'`` to the command once reached, ``d v'/d v = 0``: it forgot every measured
offset at each prediction, and with slip in the truth the filters went inconsistent.) The
Jacobian is

.. math::

    F = \begin{bmatrix}
        1 & 0 & -\bar v \sin\theta_m \Delta t & \cos\theta_m \Delta t
              & -\bar v \sin\theta_m \Delta t^2 / 2 \
        0 & 1 &  \bar v \cos\theta_m \Delta t & \sin\theta_m \Delta t
              &  \bar v \cos\theta_m \Delta t^2 / 2 \
        0 & 0 & 1 & 0 & \Delta t \
        0 & 0 & 0 & 1 & 0 \
        0 & 0 & 0 & 0 & 1
    \end{bmatrix},

and ``P' = F P F^T + Q dt`` where ``Q = diag(q_xy, q_xy, q_theta, q_v, q_omega)`` is a spectral
density (units of the state squared per second): ``q_v`` and ``q_omega`` absorb accelerations the
model does not know, ``q_xy`` and ``q_theta`` wheel slip and model error.

Measurements
------------
Every measurement kind is linear in the state, ``z = H s + w``, ``w ~ N(0, R)``, with ``H`` a row
selector: ``position`` picks ``(x, y)``, ``pose`` ``(x, y, theta)``, ``velocity`` ``(v, omega)``. The
update is the Joseph form, which keeps ``P`` symmetric positive definite in floating point:

.. math::

    \nu = z - H s, \quad S = H P H^T + R, \quad K = P H^T S^{-1}, \quad
    s^+ = s + K \nu, \quad P^+ = (I - K H) P (I - K H)^T + K R K^T,

with the heading component of ``nu`` wrapped to ``(-pi, pi]``. A filter rejects (gates) a
measurement whose normalised innovation squared ``nu^T S^{-1} nu`` exceeds the chi-square quantile
of ``gate_probability`` for ``len(z)`` degrees of freedom.

Consistency statistics for health voting
----------------------------------------
For every measurement of sensor ``j``, the bank evaluates the NIS against *every* filter, also those
that do not use ``j`` (a cross-check: how well does ``j`` agree with what the other sensors say),
and keeps an exponentially weighted mean of ``NIS / len(z)`` per (filter, sensor) with time
constant ``nis_time_constant``. Its expected value is 1 when the sensor and the filter are both
consistent with their noise models; :mod:`gnc.runtime.health` reads these statistics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gnc.runtime.types import MEASUREMENT_KINDS, Measurement, fast_init

__all__ = [
    "KIND_STATE_INDICES",
    "STATE_NAMES",
    "Estimate",
    "FilterBank",
    "ProcessNoise",
    "UpdateResult",
    "wrap_angle",
]

#: State component names, in order.
STATE_NAMES: tuple[str, ...] = ("x", "y", "theta", "v", "omega")

#: Which state components each measurement kind observes (``H`` is the row selector).
KIND_STATE_INDICES: dict[str, tuple[int, ...]] = {
    "position": (0, 1),
    "pose": (0, 1, 2),
    "velocity": (3, 4),
}

_THETA = 2
_TWO_PI = 2.0 * math.pi
_NX = 5
# The number of sensors is bounded because the bank grows as 2**n (4096 filters at 12 sensors).
_MAX_SENSORS = 12


def wrap_angle(a):
    """Wrap an angle (rad), scalar or array, to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


def _load_kernels(backend: str):
    """The compiled kernels module for ``backend`` (``"auto"``, ``"numba"``, ``"numpy"``), or ``None``."""
    if backend not in ("auto", "numba", "numpy"):
        raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")
    if backend == "numpy":
        return None
    try:
        from gnc.runtime import _bank_numba
    except ImportError:
        if backend == "numba":
            raise ImportError("backend='numba' needs the numba package (pip install numba)") from None
        return None
    return _bank_numba


def _chi2_cdf(x: float, dof: int) -> float:
    """Chi-square CDF, the regularised lower incomplete gamma ``P(dof / 2, x / 2)`` by its series."""
    if x <= 0.0:
        return 0.0
    a, h = 0.5 * dof, 0.5 * x
    term = total = 1.0 / a
    k = 0
    while term > 1e-17 * total and k < 10_000:
        k += 1
        term *= h / (a + k)
        total += term
    return min(1.0, math.exp(a * math.log(h) - h - math.lgamma(a)) * total)


def chi2_quantile(p: float, dof: int) -> float:
    """The ``p`` quantile of the chi-square distribution with ``dof`` degrees of freedom.

    Bisection on :func:`_chi2_cdf` (to 1e-10 relative); pure Python, because importing scipy for
    one number would cost a third of a second at every start.
    """
    if dof == 2:
        return -2.0 * math.log1p(-p)
    lo, hi = 0.0, max(1.0, float(dof))
    while _chi2_cdf(hi, dof) < p:
        hi *= 2.0
    while hi - lo > 1e-10 * hi:
        mid = 0.5 * (lo + hi)
        if _chi2_cdf(mid, dof) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


_SIGN2 = np.array([[1.0, -1.0], [-1.0, 1.0]])


def _inv2(S: np.ndarray) -> np.ndarray:
    """Inverses of a stack of symmetric 2x2 matrices, ``[[d, -b], [-b, a]] / (a d - b^2)``.

    The closed form costs a third of ``numpy.linalg.inv``'s per-call overhead, and two of the three
    measurement kinds are 2-D. ``S`` is positive definite here (``H P H^T + R`` with ``R > 0``).
    """
    det = S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0]
    return S[:, ::-1, ::-1] * (_SIGN2 / det[:, None, None])


@dataclass(frozen=True, slots=True)
class ProcessNoise:
    """Spectral densities of the process noise (state units squared per second).

    The defaults suit command-aware prediction (:meth:`FilterBank.set_control`), where ``q_v`` and
    ``q_omega`` only cover disturbances; for random-walk speed and turn rate (no commands) they must
    cover the rover's accelerations, e.g. ``q_v = q_omega = 0.5``.

    Attributes
    ----------
    q_xy : float
        Position random walk (m^2/s): slip and model error.
    q_theta : float
        Heading random walk (rad^2/s).
    q_v : float
        Speed random walk, i.e. white acceleration noise (m^2/s^3).
    q_omega : float
        Turn-rate random walk (rad^2/s^3).
    q_xy_dr, q_theta_dr : float
        ``q_xy`` and ``q_theta`` of the filters without a sensor that observes the heading (no
        pose sensor): their heading is dead-reckoned from turn rates whose errors (odometry drift,
        slip) are correlated over seconds, not white as the filter assumes; the larger random walk
        is what keeps those filters consistent (calibrated on nominal runs,
        ``bench/calibrate_consistency.py``).
    """

    q_xy: float = 1e-6
    q_theta: float = 2e-7
    q_v: float = 3e-4
    q_omega: float = 3e-4
    q_xy_dr: float = 5e-6
    q_theta_dr: float = 3e-5

    def diag(self, heading_observed: bool = True) -> np.ndarray:
        """The diagonal of ``Q`` as an array of shape ``(5,)`` (``heading_observed`` False: the
        dead-reckoning values of ``q_xy`` and ``q_theta``)."""
        if heading_observed:
            return np.array([self.q_xy, self.q_xy, self.q_theta, self.q_v, self.q_omega])
        return np.array([self.q_xy_dr, self.q_xy_dr, self.q_theta_dr, self.q_v, self.q_omega])


@dataclass(frozen=True, slots=True)
class Estimate:
    """The bank's answer: the selected filter's state and covariance.

    Attributes
    ----------
    t : float
        Time of validity (s).
    x : numpy.ndarray
        State ``[x, y, theta, v, omega]``, shape ``(5,)`` (a copy).
    P : numpy.ndarray
        Covariance, shape ``(5, 5)`` (a copy).
    index : int
        The selected filter (its sensor bitmask; ``0`` is dead reckoning).
    sensors : frozenset[str]
        The sensors the selected filter uses.
    dead_reckoning : bool
        ``True`` when no sensor is healthy and the estimate is propagated without measurements.
    """

    t: float
    x: np.ndarray
    P: np.ndarray
    index: int
    sensors: frozenset[str]
    dead_reckoning: bool


@fast_init
@dataclass(frozen=True, slots=True)
class UpdateResult:
    """What one measurement did to the bank.

    Attributes
    ----------
    sensor : int
        Index of the sensor in the bank's sensor order.
    nis : numpy.ndarray
        Normalised innovation squared against every filter (before any update), shape ``(2**n,)``.
    accepted : numpy.ndarray
        Boolean, shape ``(2**n,)``: the filter uses the sensor and the measurement passed its gate.
    """

    sensor: int
    nis: np.ndarray
    accepted: np.ndarray


class FilterBank:
    """One extended Kalman filter per non-empty combination of ``n`` sensors, vectorised.

    Parameters
    ----------
    sensors : sequence of (str, str)
        ``(name, kind)`` of each sensor, in bit order: sensor ``j`` is bit ``1 << j`` of a filter's
        index. Kinds are keys of :data:`KIND_STATE_INDICES`.
    x0 : array_like, shape (5,)
        Initial state ``[x, y, theta, v, omega]`` given to every filter.
    P0 : array_like, shape (5, 5) or (5,)
        Initial covariance (or its diagonal).
    t0 : float
        Time of ``x0`` (s).
    noise : ProcessNoise
        Process-noise spectral densities.
    gate_probability : float
        Innovation gate: a filter rejects a measurement beyond this chi-square quantile.
    nis_time_constant : float
        Time constant (s) of the exponentially weighted NIS statistics.
    nis_clip : float
        Each NIS sample (per degree of freedom) is clipped to this before averaging, so one outlier
        cannot dominate the statistics for longer than a few time constants.
    slip, slip_sd : (float, float)
        The nominal slip ratios of speed and turn rate (commanded changes are scaled by
        ``1 - slip``) and their standard deviations (the default rover's, ``RoverTruth``): a
        commanded change ``D`` made within ``slip_tau`` adds the variance ``(slip_sd D)^2``
        (:meth:`_slip_noise`).
    long_time_constant : float
        Time constant (s) of the slow statistics ``nis_long`` (the health vote's blame).
    slip_tau : float
        Correlation time (s) of the slip ratios: the slip's errors in the commanded changes made
        within it are one error (:meth:`_slip_noise`).
    reinit_after : float
        Seconds of continuous gate rejections of a sensor after which a filter's covariance is
        reset to ``P0`` (:meth:`_watch_gate`).
    rate_limits : (float, float), optional
        ``(accel_max, alpha_max)`` (m/s^2, rad/s^2) of the rover's actuators. With them, and a
        command given by :meth:`set_control`, speed and turn rate follow the command (see there);
        otherwise they are random walks.
    backend : {"auto", "numba", "numpy"}
        ``"numpy"``: vectorised across the filters (~20 numpy calls per measurement, whose call
        overhead dominates at this size); ``"numba"``: the same algebra compiled
        (:mod:`gnc.runtime._bank_numba`), several times faster; ``"auto"``: numba when installed.
        Both agree to rounding (tested).

    Attributes
    ----------
    x : numpy.ndarray, shape (2**n, 5)
        States; row ``k`` is the filter using the sensors of bitmask ``k``.
    P : numpy.ndarray, shape (2**n, 5, 5)
        Covariances.
    nis_mean : numpy.ndarray, shape (2**n, n)
        Exponentially weighted mean NIS per degree of freedom of each sensor against each filter.
    heading_long : numpy.ndarray, shape (2**n, n)
        For a ``pose`` sensor, the NIS of its heading alone against each filter, averaged with
        ``long_time_constant`` (ones for the other kinds): the testimony of a sensor's heading
        about a filter that bends its heading to follow a drifting position (the health vote's
        blame, :class:`~gnc.runtime.health.HealthMonitor`).
    nis_count : list of int, length n
        Number of valid measurements of each sensor seen so far.
    """

    def __init__(
        self,
        sensors: Sequence[tuple[str, str]],
        x0,
        P0,
        t0: float = 0.0,
        noise: ProcessNoise = ProcessNoise(),
        gate_probability: float = 0.9999,
        nis_time_constant: float = 2.0,
        nis_clip: float = 100.0,
        rate_limits: tuple[float, float] | None = None,
        backend: str = "auto",
        slip: tuple[float, float] = (0.02, 0.03),
        slip_sd: tuple[float, float] = (0.01, 0.02),
        reinit_after: float = 1.0,
        long_time_constant: float = 10.0,
        slip_tau: float = 3.0,
    ) -> None:
        sensors = [(str(name), str(kind)) for name, kind in sensors]
        n = len(sensors)
        if not 1 <= n <= _MAX_SENSORS:
            raise ValueError(f"sensors: need 1..{_MAX_SENSORS} sensors, got {n}")
        names = [name for name, _ in sensors]
        if len(set(names)) != n:
            raise ValueError(f"sensors: names must be unique, got {names}")
        for name, kind in sensors:
            if kind not in KIND_STATE_INDICES:
                raise ValueError(
                    f"sensors: sensor {name!r} has kind {kind!r}; known kinds: {sorted(KIND_STATE_INDICES)}"
                )
        if not 0.0 < gate_probability < 1.0:
            raise ValueError(f"gate_probability must be in (0, 1), got {gate_probability}")
        if nis_time_constant <= 0.0:
            raise ValueError(f"nis_time_constant must be positive, got {nis_time_constant}")
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (_NX,):
            raise ValueError(f"x0: expected shape (5,), got {x0.shape}")
        P0 = np.asarray(P0, dtype=float)
        if P0.shape == (_NX,):
            P0 = np.diag(P0)
        if P0.shape != (_NX, _NX):
            raise ValueError(f"P0: expected shape (5, 5) or (5,), got {P0.shape}")

        self.sensor_names: tuple[str, ...] = tuple(names)
        self.sensor_kinds: tuple[str, ...] = tuple(kind for _, kind in sensors)
        self._sensor_index = {name: j for j, name in enumerate(names)}
        self.n_sensors = n
        self.n_rows = 1 << n
        masks = np.arange(self.n_rows)
        #: ``member[k, j]``: filter ``k`` uses sensor ``j``.
        self.member: np.ndarray = ((masks[:, None] >> np.arange(n)) & 1).astype(bool)
        self._subsets = tuple(frozenset(names[j] for j in range(n) if k >> j & 1) for k in range(self.n_rows))
        self._users_bool = [self.member[:, j].copy() for j in range(n)]
        self.noise = noise
        # Q per filter: the dead-reckoning values where no sensor of the filter observes the heading
        sees_heading = [any(self.sensor_kinds[j] == "pose" and k >> j & 1 for j in range(n)) for k in range(self.n_rows)]
        self._qdiag = np.array([noise.diag(h) for h in sees_heading])
        self.nis_time_constant = float(nis_time_constant)
        self.nis_clip = float(nis_clip)
        if rate_limits is not None:
            rate_limits = np.array([float(r) for r in rate_limits])
            if rate_limits.shape != (2,) or not np.all(rate_limits > 0.0):
                raise ValueError(f"rate_limits must be (accel_max, alpha_max) > 0, got {rate_limits}")
        self._rate_limits = None if rate_limits is None else (float(rate_limits[0]), float(rate_limits[1]))
        self._slip_gain = (1.0 - float(slip[0]), 1.0 - float(slip[1]))
        self._slip_sd2 = (float(slip_sd[0]) * float(slip_sd[0]), float(slip_sd[1]) * float(slip_sd[1]))
        if not slip_tau > 0.0:
            raise ValueError(f"slip_tau must be positive, got {slip_tau}")
        self.slip_tau = float(slip_tau)
        self._ramp = (0.0, 0.0)  # the recent commanded change, |dv| and |dw| (slip_tau memory) ...
        self._ramp_t = float(t0)  # ... at this time
        self._u: tuple[float, float] | None = None
        self._profile = (float(x0[3]), float(x0[4]))
        #: the sensors that observe position (a bitmask): a filter without any dead-reckons
        self._absolute_mask = sum(1 << j for j, (_, kind) in enumerate(sensors) if kind in ("position", "pose"))
        self._kernels = _load_kernels(backend)
        #: ``"numba"`` or ``"numpy"``: which implementation runs the filters.
        self.backend = "numpy" if self._kernels is None else "numba"
        self._vw = np.array([3, 4])
        self._zero_vw = np.zeros(2)
        self._one_vw = np.ones((1, 2))
        self._zero2 = np.zeros(2)
        self._qdt_for = math.nan
        self._Qdt = np.zeros((self.n_rows, _NX, _NX))

        # Per-kind constant pieces of the update, so the hot path only indexes.
        self._kind_idx: dict[str, np.ndarray] = {}
        self._gate: dict[str, float] = {}
        self._kind_slice: dict[str, slice] = {}
        self._kind_dim: dict[str, int] = {}
        for kind in set(self.sensor_kinds):
            idx = np.array(KIND_STATE_INDICES[kind])
            if len(idx) != MEASUREMENT_KINDS[kind]:
                raise ValueError(f"kind {kind!r}: state indices disagree with MEASUREMENT_KINDS")
            self._kind_idx[kind] = idx
            self._kind_dim[kind] = len(idx)
            if not np.array_equal(idx, np.arange(idx[0], idx[-1] + 1)):
                raise ValueError(f"kind {kind!r}: observed state components must be contiguous")
            self._kind_slice[kind] = slice(int(idx[0]), int(idx[-1]) + 1)
            self._gate[kind] = chi2_quantile(gate_probability, len(idx))
        #: per sensor, the compiled update's fixed arguments: first observed component, pose or
        #: not, the filters that use it, the gate, the NIS clip of its dimension
        self._update_args = [
            (self._kind_slice[k].start, k == "pose", self._users_bool[j], self._gate[k], self.nis_clip * self._kind_dim[k])
            for j, k in enumerate(self.sensor_kinds)]
        if self._kernels is not None and max(self._kind_dim.values()) > 3:
            # The compiled update has fixed 3x3 work buffers; every kind defined so far fits.
            raise ValueError("backend 'numba' supports measurements of at most 3 components")

        self.t = float(t0)
        self.x = np.tile(x0, (self.n_rows, 1))
        self.x[:, _THETA] = wrap_angle(self.x[:, _THETA])
        self.P = np.tile(P0, (self.n_rows, 1, 1))
        self._P0 = P0.copy()
        #: Seconds of gate rejections of one sensor after which a filter is re-initialised.
        self.reinit_after = float(reinit_after)
        #: ``(t, filter, sensor)`` of every re-initialisation (:meth:`_watch_gate`).
        self.reinits: list[tuple[float, int, str]] = []
        self._reject_since = np.full((self.n_rows, n), math.nan)
        self._any_rejecting = [False] * n
        self.nis_mean = np.ones((self.n_rows, n))
        #: The same statistic as ``nis_mean`` with the slower ``long_time_constant`` (blame).
        self.nis_long = np.ones((self.n_rows, n))
        self.long_time_constant = float(long_time_constant)
        self._long_t = [-math.inf] * n
        self.heading_long = np.ones((self.n_rows, n))
        #: Fraction of each sensor's outputs flagged invalid (time constant ``nis_time_constant``).
        self.invalid_rate = [0.0] * n
        self._inv_t = [-math.inf] * n
        # Plain lists: per-measurement scalar bookkeeping is cheaper outside numpy.
        self.nis_count = [0] * n
        self._last_meas_t = [-math.inf] * n
        self._last_interval = [math.nan] * n
        self._last_R: list[np.ndarray | None] = [None] * n
        self._last_trace_R = [math.nan] * n
        self._selected = self.n_rows - 1
        self._eye = np.eye(_NX)
        self._F = np.tile(self._eye, (self.n_rows, 1, 1))
        self._F_T = self._F.transpose(0, 2, 1)  # a view: follows the in-place writes to _F
        self._Q = np.zeros((self.n_rows, _NX, _NX))
        self._Q[:, np.arange(_NX), np.arange(_NX)] = self._qdiag
        self._eye_stack = np.tile(self._eye, (self.n_rows, 1, 1))

    # ------------------------------------------------------------------ queries

    def sensor_index(self, name: str) -> int:
        """The bit index of sensor ``name``."""
        try:
            return self._sensor_index[name]
        except KeyError:
            raise KeyError(f"unknown sensor {name!r}; the bank has {list(self.sensor_names)}") from None

    def mask_of(self, names) -> int:
        """The filter index (bitmask) of a set of sensor names."""
        mask = 0
        for name in names:
            mask |= 1 << self.sensor_index(name)
        return mask

    def sensors_of(self, index: int) -> frozenset[str]:
        """The sensor names of filter ``index``."""
        return self._subsets[index]

    @property
    def dims(self) -> tuple[int, ...]:
        """Measurement dimension of each sensor, in bit order."""
        return tuple(self._kind_dim[k] for k in self.sensor_kinds)

    def last_trace_R(self, sensor: int) -> float:
        """``tr(R)`` of the last valid measurement of sensor ``sensor`` (``nan`` before the first)."""
        return self._last_trace_R[sensor]

    def last_measurement_time(self, sensor: int) -> float:
        """Time (s) of the last valid measurement of sensor ``sensor`` (``-inf`` before the first)."""
        return float(self._last_meas_t[sensor])

    def last_interval(self, sensor: int) -> float:
        """Time (s) between the last two valid measurements of sensor ``sensor`` (``nan`` before two)."""
        return self._last_interval[sensor]

    @property
    def selected(self) -> int:
        """The index of the filter chosen by the last :meth:`select`."""
        return self._selected

    def warm_up(self) -> None:
        """Load the compiled kernels now, so that the first real predict/update does not pay for it.

        numba reads a kernel from its on-disk cache at the kernel's first call (~0.5 s here), which
        would otherwise land inside the first flight loop and its real-time factor. The kernels run
        once on a scratch copy of the bank (predict with a command, one update per sensor kind);
        this bank is unchanged. A no-op for the numpy backend.
        """
        if self._kernels is None:
            return
        import copy

        scratch = copy.deepcopy(self, {id(self._kernels): self._kernels})
        scratch.set_control(scratch.t, 0.0, 0.0)
        scratch.predict(scratch.t + 0.01)
        for name, kind in zip(self.sensor_names, self.sensor_kinds):
            idx = list(KIND_STATE_INDICES[kind])
            # (a read-only R is copied before the kernel: one variant to load)
            scratch.update(Measurement(name, kind, scratch.t, scratch.x[0, idx].copy(), np.eye(len(idx)), True))

    # ------------------------------------------------------------------ filtering

    def predict(self, t: float) -> None:
        """Propagate every filter to time ``t`` (s); a no-op when ``t`` is not after the bank's time.

        Measurements that arrive slightly out of order (``t`` before the bank's time) are treated as
        current: at the sensor rates of the simulation the error is far below the noise.
        """
        dt = float(t) - self.t
        if dt <= 0.0:
            return
        if self._u is not None:
            # the commanded profile: the command approached at the actuators' rate limits (plain
            # floats: the same arithmetic as on arrays, without numpy's per-call cost)
            (u0, u1), (p0, p1), (r0, r1) = self._u, self._profile, self._rate_limits
            s0, s1 = r0 * dt, r1 * dt
            d0 = min(max(u0 - p0, -s0), s0)
            d1 = min(max(u1 - p1, -s1), s1)
            self._profile = (p0 + d0, p1 + d1)
            g0, g1 = self._slip_gain
            d0 *= g0  # the ground follows the wheels less the nominal slip
            d1 *= g1
            a0, a1 = self._slip_noise(d0, d1, float(t))
        else:
            d0 = d1 = a0 = a1 = 0.0
        if self._kernels is not None:
            self._kernels.predict(self.x, self.P, dt, d0, d1, self._qdiag, a0, a1)
            self.t = float(t)
            return
        dvw = np.array([d0, d1]) if self._u is not None else self._zero_vw
        # Written for few numpy calls: at 7-31 filters the cost is call overhead, not arithmetic.
        x = self.x
        F = self._F
        half = self._one_vw
        vw_mean = x[:, 3:5] + 0.5 * dvw
        theta_mid = x[:, _THETA] + (0.5 * dt) * vw_mean[:, 1]
        cdt = np.cos(theta_mid) * dt
        sdt = np.sin(theta_mid) * dt
        vcdt = vw_mean[:, 0] * cdt
        vsdt = vw_mean[:, 0] * sdt
        np.negative(vsdt, out=F[:, 0, 2])
        F[:, 1, 2] = vcdt
        F[:, 0, 3] = cdt * half[:, 0]
        F[:, 1, 3] = sdt * half[:, 0]
        w_gain = (0.5 * dt) * half[:, 1]
        F[:, 0, 4] = -vsdt * w_gain
        F[:, 1, 4] = vcdt * w_gain
        F[:, 2, 4] = dt * half[:, 1]
        x[:, 0] += vcdt
        x[:, 1] += vsdt
        # Heading is left unwrapped here; innovations and outputs wrap it.
        x[:, _THETA] += vw_mean[:, 1] * dt
        x[:, 3:5] += dvw
        if dt != self._qdt_for:
            self._Qdt = self._Q * dt
            self._qdt_for = dt
        P = F @ self.P @ self._F_T
        P += self._Qdt
        self.P = P
        self.t = float(t)
        # the slip's uncertainty in a commanded change (_slip_noise)
        if a0 > 0.0:
            P[:, 3, 3] += a0
        if a1 > 0.0:
            P[:, 4, 4] += a1

    def _slip_noise(self, d0: float, d1: float, t: float) -> tuple[float, float]:
        """The slip's variance in a commanded change ``(d0, d1)`` of speed and turn rate made up
        to time ``t``: the slip ratio scales the change, so its error is in proportion,
        ``slip_sd d``, and the same ratio scales every step of a ramp, so the errors of the steps
        made within ``slip_tau`` add up, not their variances. With ``c`` the recent change
        (``|d|`` summed, forgotten with time constant ``slip_tau``), a step adds
        ``slip_sd^2 ((c + |d|)^2 - c^2)``: a quick ramp of ``D`` adds ``(slip_sd D)^2`` in all.
        (Adding ``(slip_sd d)^2`` per step, as before, gave a turn in place from rest to 1 rad/s,
        ramped over 30 steps, a thirtieth of that variance: the all-sensor filter, 0.8 mrad sure
        of its heading, gated out a LADAR 9 mrad off and lost it for a second, a false alarm on
        a random route.)"""
        c0, c1 = self._ramp
        if c0 or c1:
            decay = math.exp(-(t - self._ramp_t) / self.slip_tau)
            c0 *= decay
            c1 *= decay
        g0, g1 = c0 + abs(d0), c1 + abs(d1)
        self._ramp = (g0, g1)
        self._ramp_t = t
        sd0, sd1 = self._slip_sd2
        return sd0 * (g0 * g0 - c0 * c0), sd1 * (g1 * g1 - c1 * c1)

    def set_control(self, t: float, v: float, omega: float) -> None:
        """Command-aware prediction: from time ``t`` (s) the rover is commanded speed ``v`` (m/s) and
        turn rate ``omega`` (rad/s).

        The bank first predicts to ``t`` under the previous command. Afterwards, until the next call,
        speed and turn rate change as the commanded profile does (the command approached at the
        ``rate_limits``; module docstring), and ``q_v``, ``q_omega`` cover the ground's offset from
        it. Without ``rate_limits`` (or before the first call) they are random walks.
        """
        self.predict(t)
        if self._rate_limits is not None:
            self._u = (float(v), float(omega))

    def update(self, m: Measurement) -> UpdateResult | None:
        """Predict to ``m.t``, then apply measurement ``m`` to every filter that uses its sensor.

        Returns ``None`` (and changes nothing but the time) for an invalid measurement: a sensor
        that flags its output invalid contributes nothing; the health estimators count it.
        """
        j = self._sensor_index.get(m.sensor)
        if j is None:
            self.sensor_index(m.sensor)  # raises the KeyError naming the sensors
        kind = self.sensor_kinds[j]
        if m.kind != kind:
            raise ValueError(f"measurement of {m.sensor!r} has kind {m.kind!r}, the bank expects {kind!r}")
        self.predict(m.t)
        self._fold_invalid(j, float(m.t), not m.valid)
        if not m.valid:
            return None
        dim = self._kind_dim[kind]
        z = np.asarray(m.z, dtype=float)
        R = np.asarray(m.R, dtype=float)
        if z.shape != (dim,) or R.shape != (dim, dim):
            raise ValueError(
                f"measurement of {m.sensor!r}: z has shape {z.shape}, R {R.shape}; expected ({dim},), ({dim}, {dim})"
            )
        Rg = R if m.R_gain is None else np.asarray(m.R_gain, dtype=float)
        if Rg.shape != (dim, dim):
            raise ValueError(f"measurement of {m.sensor!r}: R_gain has shape {Rg.shape}; expected ({dim}, {dim})")

        if kind == "pose":
            self._fold_heading(j, float(m.t), float(z[2]), float(R[2, 2]))
        if self._kernels is not None:
            n_rows = self.n_rows
            nis = np.empty(n_rows)
            accepted = np.zeros(n_rows, dtype=bool)
            start, is_pose, users, gate, clip = self._update_args[j]
            t_meas = float(m.t)
            last = self._long_t[j]
            split = Rg is not R
            # one compiled variant: a sensor's shared, read-only R is copied (numba would compile a
            # second specialisation of the kernel for read-only arrays, ~3 s from an empty cache)
            Rk = R if R.flags.writeable else R.copy()
            Rgk = Rk if not split else Rg if Rg.flags.writeable else Rg.copy()
            rejected = self._kernels.update(
                self.x, self.P, z, Rk, Rgk, split, start, dim, is_pose, users, gate, nis, accepted,
                self.nis_mean, j, self._nis_weight(j, t_meas), clip, self.nis_long,
                1.0 if last == -math.inf else -math.expm1(-max(t_meas - last, 0.0) / self.long_time_constant),
            )
            if rejected < 0:
                return None
            self._long_t[j] = t_meas
            self._record(j, t_meas, None, dim, R)
            if rejected or self._any_rejecting[j]:
                self._watch_gate(j, t_meas, accepted)
            return UpdateResult(sensor=j, nis=nis, accepted=accepted)

        P = self.P
        sl = self._kind_slice[kind]
        nu = z - self.x[:, sl]
        if kind == "pose":
            # Heading innovation to (-pi, pi] (the state's heading itself may be unwrapped).
            h = nu[:, 2]
            h -= _TWO_PI * np.rint(h * (1.0 / _TWO_PI))
        PHt = P[:, :, sl]  # (N, 5, m), a view: H selects contiguous components
        S = P[:, sl, sl] + R  # (N, m, m)
        Sinv = _inv2(S) if dim == 2 else np.linalg.inv(S)
        Sinv_nu = Sinv @ nu[:, :, None]  # (N, m, 1)
        nis = np.add.reduce(nu * Sinv_nu[:, :, 0], axis=1)
        if not math.isfinite(nis[0]):
            # A "valid" output holding NaN or inf (a sensor bug) makes every NIS non-finite; it is
            # treated as invalid rather than propagated into the states.
            return None

        self._record(j, float(m.t), nis, dim, R)
        self._fold_long(j, float(m.t), nis, dim)

        if Rg is not R:  # the gain and the gate weigh the measurement with R_gain
            S = P[:, sl, sl] + Rg
            Sinv = _inv2(S) if dim == 2 else np.linalg.inv(S)
            gate_nis = np.add.reduce(nu * (Sinv @ nu[:, :, None])[:, :, 0], axis=1)
        else:
            gate_nis = nis
        accepted = self._users_bool[j] & (gate_nis <= self._gate[kind])
        # Every row is updated with its gain zeroed where the measurement is not used: for those
        # rows K = 0 makes the Joseph form the identity, and full-array operations are cheaper
        # than gathering and scattering the few rows that differ.
        K = PHt @ Sinv
        K *= accepted[:, None, None]
        self.x += (K @ nu[:, :, None])[:, :, 0]
        A = self._eye_stack.copy()
        A[:, :, sl] -= K
        self.P = A @ P @ A.transpose(0, 2, 1) + K @ Rg @ K.transpose(0, 2, 1)
        self._watch_gate(j, float(m.t), accepted)
        return UpdateResult(sensor=j, nis=nis, accepted=accepted)

    def _fold_long(self, j: int, t: float, nis: np.ndarray, dim: int) -> None:
        """The slow statistic: ``nis_long[:, j]``, the NIS per degree of freedom of sensor ``j``
        against every filter, averaged with time constant ``long_time_constant``."""
        last = self._long_t[j]
        a = 1.0 if last == -math.inf else -math.expm1(-max(t - last, 0.0) / self.long_time_constant)
        self._long_t[j] = t
        col = self.nis_long[:, j]
        col *= 1.0 - a
        col += (a / dim) * np.minimum(nis, self.nis_clip * dim)

    def _fold_heading(self, j: int, t: float, heading: float, var: float) -> None:
        """``heading_long[:, j]``: the NIS of pose sensor ``j``'s heading alone against every
        filter's prediction (before the update), averaged like ``nis_long``. Computed the same way
        for both backends (numpy, before the update kernel)."""
        last = self._long_t[j]
        a = 1.0 if last == -math.inf else -math.expm1(-max(t - last, 0.0) / self.long_time_constant)
        clip = self.nis_clip
        rem = math.remainder
        out = []
        # plain floats: eight rows cost less than numpy's per-call overhead (~5 us instead of ~40)
        for h0, x, p in zip(self.heading_long[:, j].tolist(), self.x[:, _THETA].tolist(),
                            self.P[:, _THETA, _THETA].tolist()):
            nu = rem(heading - x, _TWO_PI)
            h = nu * nu / (p + var)
            if not h < math.inf:  # nan or inf (a sensor bug): the statistics are left alone
                return
            out.append((1.0 - a) * h0 + a * min(h, clip))
        self.heading_long[:, j] = out

    def _fold_invalid(self, j: int, t: float, invalid: bool) -> None:
        """``invalid_rate[j]``: the fraction of sensor ``j``'s outputs flagged invalid, averaged
        with time constant ``nis_time_constant``."""
        last = self._inv_t[j]
        a = 1.0 if last == -math.inf else -math.expm1(-max(t - last, 0.0) / self.nis_time_constant)
        self._inv_t[j] = t
        self.invalid_rate[j] = (1.0 - a) * self.invalid_rate[j] + (a if invalid else 0.0)

    def _watch_gate(self, j: int, t: float, accepted: np.ndarray) -> None:
        """Re-initialise a filter whose gate has rejected every measurement of sensor ``j`` for
        ``reinit_after`` seconds: its covariance goes back to ``P0`` (its state is kept), so that
        the next measurements are accepted and it re-converges instead of coasting on its other
        sensors, locked out by its own over-confidence. Every re-initialisation is recorded in
        :attr:`reinits` as ``(t, filter, sensor)``."""
        rejected = self._users_bool[j] & ~accepted
        since = self._reject_since[:, j]
        if not rejected.any():
            if self._any_rejecting[j]:
                since[:] = math.nan
                self._any_rejecting[j] = False
            return
        since[~rejected] = math.nan
        fresh = rejected & np.isnan(since)
        since[fresh] = t
        self._any_rejecting[j] = True
        # stale: rejected for reinit_after seconds, or this sensor and another one are both being
        # rejected (the filter disagrees with two independent sensors: it is the odd one out)
        others = np.zeros(self.n_rows, dtype=bool)
        for o in range(self.n_sensors):
            if o != j and self._any_rejecting[o]:
                others |= ~np.isnan(self._reject_since[:, o])
        stale = rejected & ((t - since >= self.reinit_after) | others)
        if stale.any():
            for row in np.flatnonzero(stale).tolist():
                self.P[row] = self._P0
                self.reinits.append((t, row, self.sensor_names[j]))
                self._reject_since[row, :] = math.nan

    def _nis_weight(self, j: int, t_meas: float) -> float:
        """Weight ``1 - exp(-dt / tau)`` of a new NIS sample of sensor ``j`` (1 for the first)."""
        dt_meas = t_meas - self._last_meas_t[j]
        return 1.0 if dt_meas == math.inf else -math.expm1(-max(dt_meas, 0.0) / self.nis_time_constant)

    def _record(self, j: int, t_meas: float, nis: np.ndarray | None, dim: int, R: np.ndarray) -> None:
        """Consistency statistics of sensor ``j`` against every filter (unless the kernel folded
        ``nis`` in already), and its validity clock."""
        dt_meas = t_meas - self._last_meas_t[j]
        if nis is not None:
            alpha = self._nis_weight(j, t_meas)
            col = self.nis_mean[:, j]
            col *= 1.0 - alpha
            col += (alpha / dim) * np.minimum(nis, self.nis_clip * dim)
        self.nis_count[j] += 1
        if dt_meas != math.inf:
            self._last_interval[j] = dt_meas
        self._last_meas_t[j] = t_meas
        if R is not self._last_R[j]:
            self._last_R[j] = R
            tr = 0.0  # np.trace's sum, in its order, without its call
            for v in R.diagonal().tolist():
                tr += v
            self._last_trace_R[j] = tr

    # ------------------------------------------------------------------ selection

    def select_index(self, healthy) -> int:
        """:meth:`select` without building the :class:`Estimate`: the selected filter's index (the
        loop's vote, which needs no more)."""
        index = int(healthy) if isinstance(healthy, (int, np.integer)) else self.mask_of(healthy)
        if not 0 <= index < self.n_rows:
            raise ValueError(f"healthy: bitmask {index} out of range for {self.n_sensors} sensors")
        prev = self._selected
        if index != prev and (index == 0 or (index & self._absolute_mask == 0 and prev & self._absolute_mask
                                             and index & prev == index)):
            self.x[index] = self.x[prev]
            self.P[index] = self.P[prev]
        self._selected = index
        return index

    def select(self, healthy) -> Estimate:
        """The estimate of the filter whose sensor set equals ``healthy`` (names or a bitmask).

        When ``healthy`` is empty, the dead-reckoning row ``0`` is used: on entering that state it is
        re-seeded from the previously selected filter, then propagated without measurements, and the
        estimate is flagged ``dead_reckoning``.

        Likewise a switch to a filter of some of the previous filter's sensors none of which
        observes position (speed and turn-rate sensors only: odometry, a scan-to-scan LADAR)
        re-seeds it from the previous filter: its own position has been dead-reckoned since the
        start, while the previous filter's had the lost absolute sensor until the vote dropped it
        (scan mode, GPS failing at 8 s: the filter of LADAR and odometry took over with 8 s more of
        dead reckoning, 6/50 runs left a corridor, 3/50 after re-seeding).
        """
        index = self.select_index(healthy)
        x = self.x[index].copy()
        x[_THETA] = wrap_angle(x[_THETA])
        return Estimate(
            t=self.t,
            x=x,
            P=self.P[index].copy(),
            index=index,
            sensors=self.sensors_of(index),
            dead_reckoning=index == 0,
        )
