"""Filter consistency statistics of a run: pose NEES and per-sensor NIS, with chi-square bounds.

A Kalman filter is *consistent* when its errors are as large as its covariance says (Bar-Shalom,
Li and Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001, Sec. 5.4):

* the normalised estimation error squared of the pose, ``NEES = e^T P^-1 e`` with ``e`` the
  estimate's error ``[x, y, theta]`` against the truth (heading wrapped) and ``P`` its 3x3
  covariance, is chi-square with 3 degrees of freedom;
* the normalised innovation squared of each measurement, ``NIS = nu^T S^-1 nu``, is chi-square with
  ``len(z)`` degrees of freedom.

:class:`Consistency` accumulates both during a run (the NEES of the selected filter at every trace
row, the NIS of every measurement of a sensor the selected filter uses) and summarises them:
the mean (NIS: per degree of freedom), the two-sided 95% interval of that mean for ``K``
independent samples (``chi2(0.025, d K) / K``, ``chi2(0.975, d K) / K``, per degree of freedom for
the NIS), and the fraction of single samples inside (NEES) or above (NIS) their own 95% quantiles.
Successive samples of one run are correlated (the filter's errors persist over its time
constants), so the interval of the mean is a yardstick, not an exact test; a batch of independent
seeded runs gives the exact one (the per-time average over runs: ``tests/runtime``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gnc.runtime import kalman

__all__ = ["Consistency", "chi2_interval", "chi2_quantile"]


def chi2_quantile(p: float, dof: int) -> float:
    """The ``p`` quantile of chi-square with ``dof`` degrees of freedom (Wilson-Hilferty above 100)."""
    if dof <= 100:
        return kalman.chi2_quantile(p, dof)
    # Wilson and Hilferty's cube-root normal approximation: relative error < 1e-4 here.
    z = math.sqrt(2.0) * _erfinv(2.0 * p - 1.0)
    c = 2.0 / (9.0 * dof)
    return dof * (1.0 - c + z * math.sqrt(c)) ** 3


def _erfinv(y: float) -> float:
    """Inverse error function by Newton's method on ``math.erf`` (to machine precision)."""
    x = 0.0
    for _ in range(60):
        err = math.erf(x) - y
        if abs(err) < 1e-15:
            break
        x -= err / (2.0 / math.sqrt(math.pi) * math.exp(-x * x))
    return x


def chi2_interval(dof: int, samples: int, p: float = 0.95) -> tuple[float, float]:
    """Two-sided ``p`` interval of the mean of ``samples`` chi-square(``dof``) values."""
    total = dof * samples
    a = (1.0 - p) / 2.0
    return chi2_quantile(a, total) / samples, chi2_quantile(1.0 - a, total) / samples


class Consistency:
    """Accumulates NEES and NIS samples of one run (see the module docstring).

    Parameters
    ----------
    sensors : sequence of str
        Sensor names.
    dims : sequence of int
        Measurement dimension of each sensor.
    """

    def __init__(self, sensors: Sequence[str], dims: Sequence[int]) -> None:
        self.sensors = tuple(sensors)
        self.dims = tuple(int(d) for d in dims)
        self.nees: list[float] = []
        self.nis: list[list[float]] = [[] for _ in self.sensors]
        self.last_nis = [math.nan] * len(self.sensors)
        self._nees_lo = chi2_quantile(0.025, 3)
        self._nees_hi = chi2_quantile(0.975, 3)

    def add_nis(self, j: int, nis: float) -> None:
        """One NIS sample of sensor ``j`` (against the filter that uses it)."""
        self.nis[j].append(nis)
        self.last_nis[j] = nis / self.dims[j]

    def add_nees(self, true_pose: Sequence[float], x, P) -> float:
        """The pose NEES of estimate ``x`` (state, its first three components used) with covariance
        ``P`` (an array or nested lists; its upper-left 3x3 block used) against ``true_pose``
        ``(x, y, theta)``; recorded and returned."""
        ex = float(x[0]) - true_pose[0]
        ey = float(x[1]) - true_pose[1]
        et = math.remainder(float(x[2]) - true_pose[2], math.tau)
        # 3x3 symmetric solve in plain floats (numpy's per-call overhead would dominate)
        p0, p1, p2 = P[0], P[1], P[2]
        a, b, c = float(p0[0]), float(p0[1]), float(p0[2])
        d, e, f = float(p1[1]), float(p1[2]), float(p2[2])
        A = d * f - e * e
        B = c * e - b * f
        C = b * e - c * d
        det = a * A + b * B + c * C
        if not det > 0.0:
            value = math.inf
        else:
            D = a * f - c * c
            E = b * c - a * e
            F = a * d - b * b
            value = (ex * (A * ex + B * ey + C * et) + ey * (B * ex + D * ey + E * et)
                     + et * (C * ex + E * ey + F * et)) / det
        self.nees.append(value)
        return value

    def summary(self) -> dict:
        """JSON-ready statistics: ``nees`` and ``nis`` (per sensor)."""
        out: dict = {"nees": _summary(self.nees, 3, self._nees_lo, self._nees_hi, per_dof=False)}
        out["nis"] = {}
        for name, dim, samples in zip(self.sensors, self.dims, self.nis):
            out["nis"][name] = _summary(samples, dim, chi2_quantile(0.025, dim), chi2_quantile(0.975, dim),
                                        per_dof=True)
        return out


def _summary(samples: list[float], dof: int, lo: float, hi: float, per_dof: bool) -> dict:
    k = len(samples)
    if k == 0:
        return {"dof": dof, "samples": 0, "mean": None, "bounds95": None, "in_bounds": None,
                "fraction_in_95": None, "fraction_above_95": None}
    arr = np.asarray(samples, dtype=float)
    finite = arr[np.isfinite(arr)]
    mean = float(finite.mean()) if len(finite) == len(arr) else math.inf
    blo, bhi = chi2_interval(dof, k)
    scale = 1.0 / dof if per_dof else 1.0
    if per_dof:
        blo, bhi = blo / dof, bhi / dof
    mean *= scale
    return {
        "dof": dof,
        "samples": k,
        "mean" + ("_per_dof" if per_dof else ""): round(mean, 4),
        "bounds95": [round(blo, 4), round(bhi, 4)],
        "in_bounds": bool(blo <= mean <= bhi),
        "fraction_in_95": round(float(np.mean((arr >= lo) & (arr <= hi))), 4),
        "fraction_above_95": round(float(np.mean(arr > hi)), 4),
    }
