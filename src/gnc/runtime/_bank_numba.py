"""Compiled (numba) kernels of the filter bank: the same algebra as the numpy path of
:mod:`gnc.runtime.kalman`, one loop over the filters instead of ~20 numpy calls per measurement.

At 7-31 filters of 5 states the numpy path costs numpy's per-call overhead, not arithmetic; these
kernels do the ~2,000 floating-point operations of a bank step directly. They are imported only
when numba is installed and the bank's ``backend`` selects them; ``tests/runtime/test_kalman.py``
checks that both paths agree to rounding. Equations: see :mod:`gnc.runtime.kalman`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True, nogil=True)
def predict(x, P, dt, dv, dw, qdiag, add_v, add_w):  # pragma: no cover - compiled
    """Propagate every row of ``x`` (N, 5) and ``P`` (N, 5, 5) by ``dt`` in place (midpoint rule);
    speed and turn rate change by ``(dv, dw)`` (the commanded profile's step, the same for every
    row), and the variances of speed and turn rate grow by ``add_v``, ``add_w`` when positive (the
    slip's uncertainty in that step)."""
    n = x.shape[0]
    F = np.zeros((5, 5))
    T = np.empty((5, 5))
    half_dt = 0.5 * dt
    for r in range(n):
        v = x[r, 3]
        w = x[r, 4]
        g_v = 1.0
        g_w = 1.0
        h_v = (g_v + 1.0) * 0.5
        h_w = (g_w + 1.0) * 0.5
        v_mean = v + 0.5 * dv
        w_mean = w + 0.5 * dw
        theta_mid = x[r, 2] + half_dt * w_mean
        cdt = math.cos(theta_mid) * dt
        sdt = math.sin(theta_mid) * dt
        vcdt = v_mean * cdt
        vsdt = v_mean * sdt
        for i in range(5):
            for j in range(5):
                F[i, j] = 1.0 if i == j else 0.0
        F[0, 2] = -vsdt
        F[1, 2] = vcdt
        F[0, 3] = cdt * h_v
        F[1, 3] = sdt * h_v
        w_gain = half_dt * h_w
        F[0, 4] = -vsdt * w_gain
        F[1, 4] = vcdt * w_gain
        F[2, 4] = dt * h_w
        F[3, 3] = g_v
        F[4, 4] = g_w
        x[r, 0] += vcdt
        x[r, 1] += vsdt
        x[r, 2] += w_mean * dt
        x[r, 3] = v + dv
        x[r, 4] = w + dw
        for i in range(5):
            for j in range(5):
                acc = 0.0
                for k in range(5):
                    acc += F[i, k] * P[r, k, j]
                T[i, j] = acc
        for i in range(5):
            for j in range(i, 5):
                acc = 0.0
                for k in range(5):
                    acc += T[i, k] * F[j, k]
                if i == j:
                    acc += qdiag[r, i] * dt
                P[r, i, j] = acc
                P[r, j, i] = acc
        if add_v > 0.0:
            P[r, 3, 3] += add_v
        if add_w > 0.0:
            P[r, 4, 4] += add_w


@numba.njit(cache=True, nogil=True)
def _inverse(S, dim, Si):  # pragma: no cover - compiled
    """``Si = S^-1`` for a symmetric positive definite ``dim x dim`` (2 or 3) block of ``S``."""
    if dim == 2:
        det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
        Si[0, 0] = S[1, 1] / det
        Si[1, 1] = S[0, 0] / det
        Si[0, 1] = -S[1, 0] / det
        Si[1, 0] = -S[0, 1] / det
    else:
        a, b, c = S[0, 0], S[0, 1], S[0, 2]
        d, e, f = S[1, 0], S[1, 1], S[1, 2]
        g, hh, k = S[2, 0], S[2, 1], S[2, 2]
        c00 = e * k - f * hh
        c01 = -(d * k - f * g)
        c02 = d * hh - e * g
        det = a * c00 + b * c01 + c * c02
        Si[0, 0] = c00 / det
        Si[1, 0] = c01 / det
        Si[2, 0] = c02 / det
        Si[0, 1] = -(b * k - c * hh) / det
        Si[1, 1] = (a * k - c * g) / det
        Si[2, 1] = -(a * hh - b * g) / det
        Si[0, 2] = (b * f - c * e) / det
        Si[1, 2] = -(a * f - c * d) / det
        Si[2, 2] = (a * e - b * d) / det


@numba.njit(cache=True, nogil=True)
def update(x, P, z, R, Rg, split, start, dim, is_pose, users, gate, nis, accepted, nis_mean, col, alpha,
           clip, nis_long, alpha_long):  # pragma: no cover - compiled
    """Measurement ``z`` of components ``start .. start + dim`` against every row, in place.

    Writes the NIS of every row (with the advertised ``R``) into ``nis`` and whether it was applied
    into ``accepted``, and folds ``min(NIS, clip) / dim`` into column ``col`` of ``nis_mean`` with
    weight ``alpha`` and of ``nis_long`` with weight ``alpha_long``. Returns the number of rows
    that use the sensor and rejected the measurement (their gate), or ``-1`` (changing nothing)
    when the NIS is not finite (a non-finite measurement). With ``split`` the gain and the gate use
    ``Rg`` (the covariance the filters weigh the measurement with) instead of ``R``.
    """
    n = x.shape[0]
    nus = np.empty((n, 3))
    Sinvs = np.empty((n, 3, 3))
    gate_nis = np.empty(n)
    S = np.empty((3, 3))
    Si = np.empty((3, 3))
    for r in range(n):
        for i in range(dim):
            nus[r, i] = z[i] - x[r, start + i]
        if is_pose:
            h = nus[r, 2]
            nus[r, 2] = h - _TWO_PI * np.rint(h / _TWO_PI)
        for i in range(dim):
            for j in range(dim):
                S[i, j] = P[r, start + i, start + j] + R[i, j]
        _inverse(S, dim, Si)
        q = 0.0
        for i in range(dim):
            acc = 0.0
            for j in range(dim):
                acc += Si[i, j] * nus[r, j]
                Sinvs[r, i, j] = Si[i, j]
            q += nus[r, i] * acc
        nis[r] = q
        gate_nis[r] = q
        if split:
            for i in range(dim):
                for j in range(dim):
                    S[i, j] = P[r, start + i, start + j] + Rg[i, j]
            _inverse(S, dim, Si)
            q = 0.0
            for i in range(dim):
                acc = 0.0
                for j in range(dim):
                    acc += Si[i, j] * nus[r, j]
                    Sinvs[r, i, j] = Si[i, j]
                q += nus[r, i] * acc
            gate_nis[r] = q
    if not math.isfinite(nis[0]):
        return -1
    keep = 1.0 - alpha
    gain = alpha / dim
    keep_long = 1.0 - alpha_long
    gain_long = alpha_long / dim
    for r in range(n):
        q = min(nis[r], clip)
        nis_mean[r, col] = keep * nis_mean[r, col] + gain * q
        nis_long[r, col] = nis_long[r, col] * keep_long + gain_long * q
    K = np.empty((5, 3))
    A = np.empty((5, 5))
    T = np.empty((5, 5))
    KR = np.empty((5, 3))
    rejected = 0
    for r in range(n):
        ok = users[r] and gate_nis[r] <= gate
        accepted[r] = ok
        if not ok:
            if users[r]:
                rejected += 1
            continue
        for i in range(5):
            for j in range(dim):
                acc = 0.0
                for k in range(dim):
                    acc += P[r, i, start + k] * Sinvs[r, k, j]
                K[i, j] = acc
        for i in range(5):
            acc = 0.0
            for j in range(dim):
                acc += K[i, j] * nus[r, j]
            x[r, i] += acc
        for i in range(5):
            for j in range(5):
                A[i, j] = 1.0 if i == j else 0.0
            for j in range(dim):
                A[i, start + j] -= K[i, j]
        for i in range(5):
            for j in range(dim):
                acc = 0.0
                for k in range(dim):
                    acc += K[i, k] * Rg[k, j]
                KR[i, j] = acc
        for i in range(5):
            for j in range(5):
                acc = 0.0
                for k in range(5):
                    acc += A[i, k] * P[r, k, j]
                T[i, j] = acc
        for i in range(5):
            for j in range(i, 5):
                acc = 0.0
                for k in range(5):
                    acc += T[i, k] * A[j, k]
                for k in range(dim):
                    acc += KR[i, k] * K[j, k]
                P[r, i, j] = acc
                P[r, j, i] = acc
    return rejected
