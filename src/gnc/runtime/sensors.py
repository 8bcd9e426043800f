"""Simulated DGPS, LADAR and odometry with injectable faults.

Every sensor implements :class:`gnc.runtime.types.Sensor`: ``measure(state, world, rng)`` turns
the true :class:`~gnc.runtime.types.RoverState` into a :class:`~gnc.runtime.types.Measurement`
(time of validity ``state.t``) and ``inject(mode, t)`` schedules a fault. The driver calls
``measure`` every ``1 / rate_hz`` seconds; random numbers come only from the ``rng`` it passes, so a
run is reproducible from its seed.

Sensors (:func:`default_sensors`)
---------------------------------
========== ============ ======= ====================================================================
name       kind         rate    nominal model
========== ============ ======= ====================================================================
gps        position     5 Hz    ``z = p + n``, ``n ~ N(0, sigma^2 I)``, ``sigma = 0.02`` m (DGPS)
ladar      pose         5 Hz    90-beam 360-degree scan, 10 m range, ``sigma_r = 0.01`` m; pose
                                by scan matching against the map (:mod:`gnc.runtime.scanmatch`)
odometry   velocity     20 Hz   ``z = [v, omega] + b(t) + n``; white ``n`` (0.02 m/s, 0.02 rad/s)
                                and a slow Gauss-Markov drift ``b`` (tau 60 s; 0.01 m/s, 0.005 rad/s)
========== ============ ======= ====================================================================

Faults
------
Every sensor has a :class:`~gnc.runtime.faults.FaultSchedule` (``sensor.faults``); ``inject(mode,
t, severity=...)`` schedules one of the fault modes of :mod:`gnc.runtime.faults` (``fail``,
``degrade``, ``bias``, ``drift``, ``stuck``, ``dropout``, ``intermittent``, ``noise``). The sensor
draws its noise with the schedule's noise factor (the LADAR's range noise, so that a noisy scan
also matches worse) and passes the nominal output through the schedule. A fault's parameters
change only the measurements: the sensors' own processing (the LADAR's match test) knows only
the nominal noise, as a real sensor does. The advertised ``R`` stays nominal under every fault:
detecting the mismatch is the health estimators' job.
"""

from __future__ import annotations

import math
import numpy as np

from gnc.runtime.faults import Degradation, FaultSchedule
from gnc.runtime.scanmatch import MapModel, MatchResult, Scan, compose, match_scans, match_to_map
from gnc.runtime.types import Measurement, RoverState
from gnc.runtime.world import World

__all__ = [
    "DGPS",
    "Degradation",
    "FaultSchedule",
    "Ladar",
    "Odometry",
    "default_sensors",
]


def _garbage(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    return rng.uniform(-scale, scale, n)


def _checked(deg: Degradation, n: int) -> Degradation:
    if not deg.noise_scale >= 1.0 or len(deg.bias) != n:
        raise ValueError(f"degradation needs noise_scale >= 1 and a bias of length {n}, got {deg!r}")
    return deg


_ZEROS22 = np.zeros((2, 2))


def _diag2(a: float, b: float) -> np.ndarray:
    """``[[a, 0], [0, b]]`` (a fresh array: a copy and two stores cost less than building it from lists)."""
    out = _ZEROS22.copy()
    out[0, 0] = a
    out[1, 1] = b
    return out


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only: one advertised ``R`` is shared by all of a sensor's measurements."""
    a.setflags(write=False)
    return a


class DGPS:
    """Differential GPS: position with a few centimetres of white noise.

    ``z = [x, y] + n``, ``n ~ N(0, sigma^2 I)``; advertised ``R = sigma^2 I`` (m^2). Degraded:
    ``z = [x, y] + b + k n``.

    Parameters
    ----------
    name : str
        Instance name.
    rate_hz : float
        Output rate (Hz).
    sigma : float
        Noise standard deviation per axis (m).
    degradation : Degradation
        The ``degrade`` fault (default ``k = 5``, ``b = (0.25, -0.15)`` m).
    """

    kind = "position"

    def __init__(
        self,
        name: str = "gps",
        rate_hz: float = 5.0,
        sigma: float = 0.02,
        degradation: Degradation | None = None,
    ) -> None:
        if not rate_hz > 0.0 or not sigma > 0.0:
            raise ValueError(f"rate_hz and sigma must be > 0, got rate_hz={rate_hz!r}, sigma={sigma!r}")
        self.name = name
        self.rate_hz = float(rate_hz)
        self.sigma = float(sigma)
        self.degradation = _checked(degradation if degradation is not None else Degradation(5.0, (0.25, -0.15)), 2)
        self.faults = FaultSchedule(self.kind, self.degradation, 100.0)
        self._R = _frozen(np.eye(2) * self.sigma**2)

    def inject(self, mode: str, t: float, *, severity: float | None = None) -> None:
        """Schedule fault ``mode`` (:data:`~gnc.runtime.faults.FAULT_MODES`) from time ``t`` (s) at
        ``severity`` (``None``: the mode's default; :mod:`gnc.runtime.faults`)."""
        self.faults.add(mode, t, severity)

    def measure(self, state: RoverState, world: World, rng: np.random.Generator) -> Measurement:
        """One position fix at ``state.t``."""
        faults = self.faults
        if faults.failed(state.t):
            return Measurement(self.name, self.kind, state.t, _garbage(rng, 2, 100.0), self._R, False)
        n0, n1 = rng.standard_normal(2).tolist()
        k = self.sigma * faults.noise_scale(state.t) if faults.faults else self.sigma
        z = np.array([state.x + k * n0, state.y + k * n1])
        if not faults.faults:
            return Measurement(self.name, self.kind, state.t, z, self._R, True)
        return faults.apply(self.name, self.kind, state.t, z, self._R, rng)


class Odometry:
    """Wheel-encoder speed and turn rate with white noise and a slow drift.

    ``z = [v, omega] + b(t) + n``, ``n ~ N(0, diag(sigma_v^2, sigma_w^2))``. The drift ``b`` is a
    first-order Gauss-Markov process with correlation time ``tau`` and stationary standard
    deviations ``drift``, sampled exactly between calls ``dt`` apart::

        b <- exp(-dt / tau) b + sqrt(1 - exp(-2 dt / tau)) drift * w,    w ~ N(0, I)

    (``b = 0`` at the first call: the encoders are calibrated at the start). The encoders see the
    wheels (``RoverState.wheel_v``, ``wheel_omega``), not the ground: the output is scaled by
    ``scale`` (the slip calibration, ``1 - `` the mean slip of the terrain it was calibrated on) and
    its advertised covariance carries the rest of the slip and the terrain disturbances::

        z = scale * ([v_wheel, omega_wheel] + b + n)
        R = diag(sigma^2 + drift^2 + terrain^2 + (slip * z)^2)     (per component)

    ``R`` is the error's marginal covariance, what the consistency statistics and the health vote
    compare innovations with. Only ``sigma`` is white, though: the drift, the slip and the terrain
    are correlated over ``tau``, ``slip_tau`` and ``terrain_tau``, so 20 outputs a second are not
    20 independent ones, and a filter that weighed each with ``R`` would average the correlated
    part down and grow over-confident in speed and turn rate (and then reject the LADAR, whose
    0.5 mrad heading exposes a turn-rate error of a few hundredths within a scan). The filters
    weigh the outputs with ``R_gain`` instead (:attr:`~gnc.runtime.types.Measurement.R_gain`): each
    correlated component of variance ``s^2`` and correlation time ``c`` counts as white noise of the
    same variance over the filter's ``memory`` ``T``, i.e. per output (``dt = 1 / rate_hz``)::

        R_gain = sigma^2 + sum over components of  s^2 (2 c / dt) (1 - (c / T) (1 - exp(-T / c)))

    (the variance of the mean of a Gauss-Markov process over ``T`` times the ``T / dt`` outputs
    in it; ``2 c / dt`` for ``c << T``, ``T / dt`` for a near-constant drift ``c >> T``).

    The defaults match the default :class:`~gnc.runtime.rover.RoverTruth`.

    Parameters
    ----------
    name : str
        Instance name.
    rate_hz : float
        Output rate (Hz).
    sigma : tuple of float
        ``(sigma_v (m/s), sigma_w (rad/s))``.
    drift : tuple of float
        Stationary drift standard deviations ``(m/s, rad/s)``.
    tau : float
        Drift correlation time (s).
    degradation : Degradation
        The ``degrade`` fault (default ``k = 5``, ``bias = (0.1 m/s, 0.05 rad/s)``).
    scale : tuple of float
        Slip calibration of ``(v, omega)``.
    slip : tuple of float
        Standard deviation of the slip ratio about its calibrated mean ``(v, omega)``.
    terrain : tuple of float
        Standard deviation of the terrain disturbances ``(m/s, rad/s)``.
    slip_tau, terrain_tau : float
        Correlation times of the slip and of the terrain disturbances (s).
    memory : float
        The time over which the filters average the outputs (s), for ``R_gain``: a few times the
        interval at which the absolute sensors correct speed and turn rate.
    """

    kind = "velocity"

    def __init__(
        self,
        name: str = "odometry",
        rate_hz: float = 20.0,
        sigma: tuple[float, float] = (0.02, 0.02),
        drift: tuple[float, float] = (0.01, 0.005),
        tau: float = 60.0,
        degradation: Degradation | None = None,
        scale: tuple[float, float] = (0.98, 0.97),
        slip: tuple[float, float] = (0.01, 0.02),
        terrain: tuple[float, float] = (0.005, 0.005),
        slip_tau: float = 3.0,
        terrain_tau: float = 0.5,
        memory: float = 2.0,
    ) -> None:
        if not rate_hz > 0.0 or not tau > 0.0 or min(sigma) <= 0.0 or min(drift) < 0.0:
            raise ValueError("rate_hz, tau and sigma must be > 0 and drift >= 0")
        if min(scale) <= 0.0 or min(slip) < 0.0 or min(terrain) < 0.0:
            raise ValueError("scale must be > 0, slip and terrain >= 0")
        if not (slip_tau > 0.0 and terrain_tau > 0.0 and memory > 0.0):
            raise ValueError("slip_tau, terrain_tau and memory must be > 0")
        dt = 1.0 / float(rate_hz)

        def white(c: float) -> float:  # per-output white-noise factor of a correlated component
            return max(1.0, (2.0 * c / dt) * (1.0 - (c / memory) * -math.expm1(-memory / c)))

        self._gain_factors = (white(float(tau)), white(float(slip_tau)), white(float(terrain_tau)))
        fd, _, ft = self._gain_factors
        self._Rg0 = tuple(float(sigma[i] ** 2 + fd * drift[i] ** 2 + ft * terrain[i] ** 2) for i in range(2))
        self.scale = (float(scale[0]), float(scale[1]))
        self._slip2 = (float(slip[0]) ** 2, float(slip[1]) ** 2)
        self._R0 = (float(sigma[0] ** 2 + drift[0] ** 2 + terrain[0] ** 2),
                    float(sigma[1] ** 2 + drift[1] ** 2 + terrain[1] ** 2))
        self.name = name
        self.rate_hz = float(rate_hz)
        self.sigma = np.array(sigma, dtype=float)
        self.drift = np.array(drift, dtype=float)
        self.tau = float(tau)
        self.degradation = _checked(degradation if degradation is not None else Degradation(5.0, (0.1, 0.05)), 2)
        self._s = (float(self.sigma[0]), float(self.sigma[1]))
        self._d = (float(self.drift[0]), float(self.drift[1]))
        self.faults = FaultSchedule(self.kind, self.degradation, 10.0)
        self._R = _frozen(np.diag(self._R0))
        self._bias = (0.0, 0.0)
        self._last_t: float | None = None

    def inject(self, mode: str, t: float, *, severity: float | None = None) -> None:
        """Schedule fault ``mode`` (:data:`~gnc.runtime.faults.FAULT_MODES`) from time ``t`` (s) at
        ``severity`` (``None``: the mode's default; :mod:`gnc.runtime.faults`)."""
        self.faults.add(mode, t, severity)

    def measure(self, state: RoverState, world: World, rng: np.random.Generator) -> Measurement:
        """Speed and turn rate at ``state.t``."""
        # one draw for drift and noise; the drift advances even while failed (the encoders still age)
        w0, w1, n0, n1 = rng.standard_normal(4).tolist()
        if self._last_t is not None:
            dt = max(0.0, state.t - self._last_t)
            phi = math.exp(-dt / self.tau)
            q = math.sqrt(1.0 - phi * phi)
            self._bias = (phi * self._bias[0] + q * self._d[0] * w0, phi * self._bias[1] + q * self._d[1] * w1)
        self._last_t = state.t
        faults = self.faults
        if faults.failed(state.t):
            return Measurement(self.name, self.kind, state.t, _garbage(rng, 2, 10.0), self._R, False)
        k = faults.noise_scale(state.t) if faults.faults else 1.0
        wv = state.v if state.wheel_v is None else state.wheel_v
        ww = state.omega if state.wheel_omega is None else state.wheel_omega
        zv = self.scale[0] * (wv + self._bias[0] + k * self._s[0] * n0)
        zw = self.scale[1] * (ww + self._bias[1] + k * self._s[1] * n1)
        z = np.array([zv, zw])
        sv, sw = self._slip2[0] * zv * zv, self._slip2[1] * zw * zw
        R = _diag2(self._R0[0] + sv, self._R0[1] + sw)
        fs = self._gain_factors[1]
        R_gain = _diag2(self._Rg0[0] + fs * sv, self._Rg0[1] + fs * sw)
        if not faults.faults:
            return Measurement(self.name, self.kind, state.t, z, R, True, R_gain)
        return faults.apply(self.name, self.kind, state.t, z, R, rng, R_gain=R_gain)


class Ladar:
    """A scanning laser range finder whose output is a pose from scan matching.

    Each call casts ``beams`` rays over ``fov`` (centred on the heading) against the world's
    obstacles (:meth:`gnc.runtime.world.World.cast_fan`), adds range noise ``N(0, sigma_r^2)``,
    drops beams without a return within ``max_range``, and matches the scan:

    ``mode="map"`` (default)
        Point-to-line ICP against the map (:func:`gnc.runtime.scanmatch.match_to_map`): an
        absolute pose, no drift.
    ``mode="scan"``
        Lu & Milios IDC against the previous scan (:func:`gnc.runtime.scanmatch.match_scans`), the
        paper's scan matching: a *relative* sensor. Its output is the motion between the two
        scans as a ``velocity`` measurement ``z = [arc / dt, dtheta / dt]`` (the increment's arc
        length and turn over the scan interval ``dt``), so that the filters integrate it like
        odometry instead of taking an accumulated, ever more correlated pose as an absolute fix
        (which made the filters inconsistent and raised false alarms). ``kind`` is then
        ``"velocity"``. It costs ~5 ms a scan in numpy (KD-tree and ~15 iterations), ~0.2 ms
        compiled (a numba flight, :meth:`warm_up`).

    The match is warm-started from the sensor's own prediction: the last matched pose moved by
    the last increment rescaled to the elapsed time (constant velocity), or the pose given to
    :meth:`set_prior` (e.g. the filter's prediction) when the driver supplies one. The very first
    scan starts from the true pose (the rover starts at a surveyed site) unless :meth:`set_prior`
    gave one. A match that fails (fewer than half the returns paired, or an RMS residual above
    ``4 sigma_r + 5 mm`` with ``sigma_r`` the *nominal* range noise, the one the sensor knows: a
    fault's noise level is no input to the sensor's own processing, only to its measurements)
    yields ``None``: nothing to report; the prediction carries on.

    Advertised ``R`` (map mode) is the match's Gauss-Newton covariance computed with the
    *nominal* ``sigma_r`` (so it reflects the geometry, not the fault), scaled per component,
    ``D Sigma D`` with ``D = diag(sqrt(R_scale))``, plus ``diag(R_floor^2)``; ``R_scale`` and
    ``R_floor`` are calibrated on the simulated errors (``bench/calibrate_consistency.py``): the
    Gauss-Newton covariance overstates the position error ~1.3x and the heading error ~2x in
    variance (the matcher's point pairs are better than independent, most of all in rotation,
    where points metres away pin it); a regression of the squared heading errors on it leaves no
    floor (a single factor 0.55 with a 0.3 mrad heading floor left the heading at 0.8 of its
    advertised deviation and the filters' pose NEES at 2.5 of an expected 3). Scan mode advertises the
    match's own uncertainty, from its geometry and its residual (:meth:`_scan_rate_variance`; a
    fixed increment noise was too small in sparse corridors, where the match is 3-7 of its
    standard deviations off along the corridor) plus the interval-mean lag: the output is the mean
    rate over ``[t - dt, t]``, off the rate at ``t`` by about half the change between successive
    outputs, whose excess over the noise is added to ``R``. Faults act on the output (range noise
    ``k sigma_r`` for noise and degradation).

    Parameters
    ----------
    name : str
        Instance name.
    rate_hz : float
        Scan rate (Hz).
    beams : int
        Beams per scan.
    fov : float
        Field of view (rad), ``2 pi`` for a full circle.
    max_range : float
        Largest range (m).
    sigma_r : float
        Range noise standard deviation (m).
    mode : {"map", "scan"}
        Scan-matching reference (above).
    R_floor : tuple of float
        Standard deviations ``(m, m, rad)`` added in quadrature to the advertised ones; they cover what the
        Gauss-Newton covariance omits (correspondence errors near corners, linearisation).
    R_scale : tuple of float
        Factors on the Gauss-Newton variances of ``(x, y, theta)`` (map mode).
    scan_noise : tuple of float
        Scan mode: the factor on the match's point-to-line covariance and the rotation's standard
        deviation per metre of match residual (rad/m), calibrated on nominal random routes
        (:meth:`_scan_rate_variance`).
    scan_residual_max : float
        Scan mode: the largest match residual (m) the advertised ``R`` grants the scene (the
        reference's sampling: 90-95% of nominal matches on random routes stay below 3 cm); the
        filters' gain weighs a match by its whole residual (``R_gain``), the vote's statistics
        by at most this one, so that a noisy or degraded LADAR, whose residual grows with its
        noise, still reads as too far from the others (a degradation's 0.1 m/s bias was within
        one advertised deviation when ``R`` followed the whole residual: 0/50 detected).
    degradation : Degradation
        The ``degrade`` fault (default ``k = 5``, bias ``(0.2 m, -0.15 m, 0.03 rad)``).
    max_iterations : int
        Scan-matching iteration cap.
    """

    kind = "pose"

    def __init__(
        self,
        name: str = "ladar",
        rate_hz: float = 5.0,
        beams: int = 90,
        fov: float = 2.0 * math.pi,
        max_range: float = 10.0,
        sigma_r: float = 0.01,
        mode: str = "map",
        R_floor: tuple[float, float, float] = (0.0005, 0.0005, 0.0001),
        degradation: Degradation | None = None,
        max_iterations: int = 8,
        R_scale: tuple[float, float, float] = (0.55, 0.55, 0.45),
        scan_noise: tuple[float, float] = (1.5, 0.5),
        scan_residual_max: float = 0.03,
    ) -> None:
        if mode not in ("map", "scan"):
            raise ValueError(f"mode must be 'map' or 'scan', got {mode!r}")
        if not rate_hz > 0.0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz!r}")
        if beams < 2 or not 0.0 < fov <= 2.0 * math.pi or not max_range > 0.0 or not sigma_r > 0.0:
            raise ValueError("need beams >= 2, 0 < fov <= 2 pi, max_range > 0 and sigma_r > 0")
        self.name = name
        self.rate_hz = float(rate_hz)
        self.max_range = float(max_range)
        self.sigma_r = float(sigma_r)
        self.mode = mode
        self.kind = "pose" if mode == "map" else "velocity"
        self.max_iterations = int(max_iterations)
        self.R_scale = tuple(float(v) for v in R_scale)
        self._R_d = np.sqrt(np.array(self.R_scale))
        self._R_dd = np.outer(self._R_d, self._R_d)
        self.scan_noise = (float(scan_noise[0]), float(scan_noise[1]))
        self.scan_residual_max = float(scan_residual_max)
        default_bias = (0.2, -0.15, 0.03) if mode == "map" else (0.1, 0.05)
        self.degradation = _checked(degradation if degradation is not None else Degradation(5.0, default_bias),
                                    3 if mode == "map" else 2)
        self.faults = FaultSchedule(self.kind, self.degradation, 100.0)
        full = abs(fov - 2.0 * math.pi) < 1e-12
        self.angle_increment = fov / beams if full else fov / (beams - 1)
        self.angle_min = -math.pi if full else -0.5 * fov
        self.beam_angles = self.angle_min + self.angle_increment * np.arange(beams)
        self._u = np.exp(1j * self.beam_angles)
        self._R_floor2 = np.array(R_floor, dtype=float) ** 2
        self._floor = _frozen(np.diag(self._R_floor2))
        self._model: MapModel | None = None
        self._model_world: World | None = None
        self._pose: np.ndarray | None = None
        self._t: float | None = None
        self._rate = np.zeros(3)
        self._prior: np.ndarray | None = None
        self._last_scan: Scan | None = None
        self._ref_pose: np.ndarray | None = None
        self._scan_R = _frozen(np.diag([0.025**2, 0.055**2]))  # the advertised R of a failed LADAR's garbage
        self._last_rate: tuple[float, float] | None = None
        #: The last match (for diagnostics and benchmarks); ``None`` before the first scan.
        self.last_match: MatchResult | None = None
        #: Scan-to-scan matching compiled (set by :meth:`warm_up`; the same pose to rounding).
        self.compiled = False

    def inject(self, mode: str, t: float, *, severity: float | None = None) -> None:
        """Schedule fault ``mode`` (:data:`~gnc.runtime.faults.FAULT_MODES`) from time ``t`` (s) at
        ``severity`` (``None``: the mode's default; :mod:`gnc.runtime.faults`)."""
        self.faults.add(mode, t, severity)

    def warm_up(self, compiled: bool = False) -> None:
        """Load what the first scan would load, so that it does not land inside a timed flight
        loop: in scan mode scipy's KD-tree, or with ``compiled`` (the flight's filter bank is
        numba's) the compiled scan matcher, which the scans then use
        (:func:`~gnc.runtime.scanmatch.match_scans`, ``compiled``)."""
        self.compiled = bool(compiled)
        if self.mode != "scan":
            if self.compiled:
                from gnc.runtime.scanmatch import _map_kernel

                if _map_kernel() is not None:
                    box = MapModel(np.array([[-1.0, -1.0, 1.0, -1.0], [1.0, -1.0, 1.0, 1.0], [1.0, 1.0, -1.0, 1.0],
                                             [-1.0, 1.0, -1.0, -1.0]]), resolution=0.1)
                    points = np.exp(1j * self.beam_angles) * 0.9
                    match_to_map(points, box, np.zeros(3), max_iterations=1, compiled=True)
            return
        if self.compiled:
            from gnc.runtime.scanmatch import _idc_kernel

            if _idc_kernel() is not None:
                ranges = np.full(len(self.beam_angles), 2.0)
                scan = Scan(self.angle_min, self.angle_increment, ranges)
                match_scans(scan, scan, np.zeros(3), max_iterations=1, compiled=True)
                return
        import scipy.spatial  # noqa: F401

    def set_prior(self, pose: np.ndarray) -> None:
        """Warm-start the next match from ``pose`` ``[x, y, theta]`` (m, m, rad) instead of the
        sensor's own constant-velocity prediction (used once)."""
        p = np.asarray(pose, dtype=float)
        if p.shape != (3,):
            raise ValueError(f"pose must have shape (3,), got {p.shape}")
        self._prior = p.copy()

    def scan(self, state: RoverState, world: World, rng: np.random.Generator, noise_scale: float = 1.0) -> Scan:
        """A noisy range scan from the true ``state`` (m); beams without a return are ``inf``.

        Ray casting uses :meth:`gnc.runtime.world.World.cast_fan`; the noise is
        ``N(0, (noise_scale sigma_r)^2)`` per beam, and a range pushed to ``<= 0`` reads as no return.
        """
        ranges = world.cast_fan(
            (state.x, state.y),
            self.angle_min + state.theta,
            self.angle_increment,
            len(self.beam_angles),
            self.max_range,
        )
        ranges = ranges + rng.standard_normal(len(ranges)) * (self.sigma_r * noise_scale)
        ranges[ranges <= 0.0] = np.inf
        return Scan(self.angle_min, self.angle_increment, ranges)

    def _map_model(self, world: World) -> MapModel:
        if self._model is None or self._model_world is not world:
            self._model = world.map_model()
            self._model_world = world
        return self._model

    def _predict(self, state: RoverState) -> np.ndarray:
        if self._prior is not None:
            guess, self._prior = self._prior, None
            return guess
        if self._pose is None or self._t is None:
            return np.array([state.x, state.y, state.theta])
        return self._pose + self._rate * (state.t - self._t)

    def measure(self, state: RoverState, world: World, rng: np.random.Generator) -> Measurement | None:
        """One scan-matched pose at ``state.t``, or ``None`` when the match fails."""
        faults = self.faults
        if faults.failed(state.t):
            if self.mode == "scan":
                return Measurement(self.name, self.kind, state.t, _garbage(rng, 2, 10.0), self._scan_R, False)
            return Measurement(self.name, self.kind, state.t, _garbage(rng, 3, 100.0), self._floor, False)
        noise_scale = faults.noise_scale(state.t) if faults.faults else 1.0
        scan = self.scan(state, world, rng, noise_scale)
        guess = self._predict(state)
        if self.mode == "scan":
            return self._measure_scan(state, scan, guess, rng)
        hit = np.isfinite(scan.ranges)
        points = scan.ranges[hit] * self._u[hit]  # complex x + i y in the sensor frame
        n_returns = len(points)
        result = match_to_map(
            points,
            self._map_model(world),
            guess,
            sigma=self.sigma_r,
            max_iterations=self.max_iterations,
            # stop after a Gauss-Newton step below 1 mm / 1 mrad (quadratic convergence); a looser
            # tolerance leaves the match near its warm start, so it follows a drifting prior
            tol_xy=1e-3,
            tol_theta=1e-3,
            compiled=self.compiled,
        )
        pose = result.pose
        self.last_match = result
        if not self._accept(result, n_returns):
            return None
        if self._pose is not None and self._t is not None and state.t > self._t:
            step = pose - self._pose
            step[2] = math.remainder(step[2], math.tau)
            self._rate = step / (state.t - self._t)
        self._pose = pose.copy()
        self._t = state.t
        R = self._R_dd * result.covariance + self._floor
        z = pose.copy()
        if not faults.faults:
            return Measurement(self.name, self.kind, state.t, z, R, True)
        return faults.apply(self.name, self.kind, state.t, z, R, rng, wrap=2)

    def _accept(self, result: MatchResult, n_returns: int) -> bool:
        """A match explains the scan: most returns paired and a residual at the nominal noise level
        ``sigma_r`` (a match stuck in a wrong local optimum fails one or the other). Only what the
        real sensor knows enters: its nominal range noise, never an injected fault's (a noisy scan
        fails the test as a real one would)."""
        # scan-to-scan residuals include the reference's sampling (centimetres on oblique walls
        # and at corners), which the advertised R follows (_scan_rate_variance): only a residual
        # far beyond it marks a wrong optimum
        slack = 0.08 if self.mode == "scan" else 0.005
        return bool(
            result.inliers >= max(10, n_returns // 2)
            and result.rms <= 4.0 * self.sigma_r + slack
            and all(math.isfinite(v) for v in result.pose.ravel().tolist())
        )

    def _scan_rate_variance(self, result: MatchResult, inc: np.ndarray, chord: float, dt: float) -> tuple[float, float]:
        """Variances ``(m^2/s^2, rad^2/s^2)`` of the scan-mode rates from the match itself.

        The increment's covariance is the point-to-line one at the match's residual level
        (:func:`~gnc.runtime.scanmatch.match_scans`: it follows the geometry, so the along-corridor
        translation a corridor's bare walls leave free reads as uncertain) times
        ``scan_noise[0]**2``, plus ``(scan_noise[1] rms)^2`` on the rotation: the matching-range
        rule's rotation is limited by the reference's angular sampling, which the point-to-line
        information (hundreds of rad^-2 from ~60 points metres away) does not see. The speed's
        variance is the increment's along its own direction (the arc), both divided by ``dt^2``.
        """
        cov = result.covariance
        u = np.array([inc[0], inc[1]]) / chord if chord > 1e-9 else np.array([1.0, 0.0])
        scale, per_rms = self.scan_noise
        var_arc = scale * scale * float(u @ cov[:2, :2] @ u)
        var_theta = scale * scale * float(cov[2, 2]) + (per_rms * result.rms) ** 2
        return var_arc / (dt * dt), var_theta / (dt * dt)

    def _measure_scan(self, state: RoverState, scan: Scan, guess: np.ndarray,
                      rng: np.random.Generator) -> Measurement | None:
        """Scan mode: the rates of the increment from the reference scan (the last good one)."""
        t = state.t
        if self._last_scan is None or self._ref_pose is None or self._t is None or not t > self._t:
            self._last_scan, self._ref_pose, self._t, self._pose = scan, guess, t, guess
            return None
        dt = t - self._t
        n_returns = int(np.count_nonzero(np.isfinite(scan.ranges)))
        result = match_scans(self._last_scan, scan, _relative(self._ref_pose, guess), sigma=self.sigma_r,
                             compiled=self.compiled)
        self.last_match = result
        if not self._accept(result, n_returns):
            # start afresh from this scan: the next one is matched against it
            self._last_scan, self._ref_pose, self._t, self._pose = scan, guess, t, guess
            self._last_rate = None
            return None
        inc = result.pose
        half = 0.5 * float(inc[2])
        chord = math.hypot(float(inc[0]), float(inc[1]))
        arc = chord * (half / math.sin(half)) if abs(half) > 1e-9 else chord
        v = math.copysign(arc, float(inc[0])) / dt
        w = float(inc[2]) / dt
        # the gain weighs the match by its whole residual (R_gain); the vote reads a residual beyond
        # scan_residual_max as the sensor's, not the scene's (R at that residual level)
        Gv, Gw = self._scan_rate_variance(result, inc, chord, dt)
        cap = self.scan_residual_max
        f = min(1.0, cap * cap / max(result.rms * result.rms, 2.0 * self.sigma_r**2))
        Rv, Rw = Gv * f, Gw * f
        if self._last_rate is not None:
            # lag of an interval mean: about half the change since the last output, less its noise
            lv, lw = 0.5 * (v - self._last_rate[0]), 0.5 * (w - self._last_rate[1])
            Rv += max(0.0, lv * lv - Rv)
            Rw += max(0.0, lw * lw - Rw)
            Gv += max(0.0, lv * lv - Gv)
            Gw += max(0.0, lw * lw - Gw)
        self._last_rate = (v, w)
        pose = compose(self._ref_pose, inc)
        if self._pose is not None:
            step = pose - self._pose
            step[2] = math.remainder(step[2], math.tau)
            self._rate = step / dt
        self._last_scan, self._ref_pose, self._t, self._pose = scan, guess, t, pose
        z = np.array([v, w])
        R = _diag2(Rv, Rw)
        R_gain = None if f == 1.0 else _diag2(Gv, Gw)
        if not self.faults.faults:
            return Measurement(self.name, self.kind, t, z, R, True, R_gain)
        return self.faults.apply(self.name, self.kind, t, z, R, rng, R_gain=R_gain)


def _propagate(a: np.ndarray, inc: np.ndarray, cov_a: np.ndarray, cov_inc: np.ndarray) -> np.ndarray:
    """Covariance of ``a (+) inc`` (first order), ``J_a cov_a J_a^T + J_i cov_inc J_i^T``, with::

        J_a = [[1, 0, -s dx - c dy], [0, 1, c dx - s dy], [0, 0, 1]],   J_i = [[c, -s, 0], [s, c, 0], [0, 0, 1]]

    where ``c, s = cos, sin`` of ``a``'s heading and ``(dx, dy)`` the increment's translation.
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = float(inc[0]), float(inc[1])
    ja = np.array([[1.0, 0.0, -s * dx - c * dy], [0.0, 1.0, c * dx - s * dy], [0.0, 0.0, 1.0]])
    ji = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return ja @ cov_a @ ja.T + ji @ cov_inc @ ji.T


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``b`` in the frame of ``a``: ``(-)a (+) b``."""
    d = _rot(a[2]).T @ (np.asarray(b[:2]) - np.asarray(a[:2]))
    return np.array([d[0], d[1], math.remainder(b[2] - a[2], math.tau)])


def default_sensors(
    *, gps_hz: float = 5.0, ladar_hz: float = 5.0, odometry_hz: float = 20.0, ladar_mode: str = "map"
) -> list[DGPS | Ladar | Odometry]:
    """Fresh instances of the paper's three sensors: ``[DGPS "gps", Ladar "ladar", Odometry "odometry"]``.

    Default rates: gps 5 Hz, ladar 5 Hz, odometry 20 Hz (module docstring for the noise models).

    Parameters
    ----------
    gps_hz, ladar_hz, odometry_hz : float
        Output rates (Hz).
    ladar_mode : {"map", "scan"}
        The LADAR's scan-matching reference.
    """
    return [DGPS(rate_hz=gps_hz), Ladar(rate_hz=ladar_hz, mode=ladar_mode), Odometry(rate_hz=odometry_hz)]
