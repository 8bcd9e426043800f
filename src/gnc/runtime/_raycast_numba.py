"""Compiled (numba) ray fan of :meth:`gnc.runtime.world.World.cast_fan`: the same wedge-pruned
algorithm as the numpy path, one loop over the segments and the beams of their wedges instead of
~30 numpy calls (whose per-call overhead is the numpy path's cost at 90 beams). Imported only when
numba is installed; ``tests/runtime/test_world.py`` checks both paths agree.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_TAU = 2.0 * math.pi


@numba.njit(cache=True, nogil=True)
def cast_fan(ox, oy, angle_min, inc, beams, max_range, seg, edge):  # pragma: no cover - compiled
    """Ranges of the fan ``a_j = angle_min + j inc`` from ``(ox, oy)`` against segments ``seg``
    (``(n, 4)``: x0, y0, x1, y1); ``inf`` for no return within ``max_range``."""
    ranges = np.full(beams, np.inf)
    full = abs(inc * beams - _TAU) < 1e-9
    inv = 1.0 / inc
    half = 0.5 * inc * (beams - 1)
    for k in range(seg.shape[0]):
        wx = seg[k, 0] - ox
        wy = seg[k, 1] - oy
        ex = seg[k, 2] - ox
        ey = seg[k, 3] - oy
        dx = seg[k, 2] - seg[k, 0]
        dy = seg[k, 3] - seg[k, 1]
        a0 = math.atan2(wy, wx)
        a1 = math.atan2(ey, ex)
        span = (a1 - a0 + math.pi) % _TAU - math.pi
        lo = a1 if span < 0.0 else a0
        span = abs(span)
        w_cross_d = wx * dy - wy * dx
        for rep in range(2):
            if full:
                if rep == 1:
                    break
                f = ((lo - angle_min) % _TAU) * inv
            else:
                rel = (lo - (angle_min + half) + math.pi) % _TAU - math.pi
                if rep == 1:
                    if not rel + span > math.pi:
                        break
                    rel -= _TAU
                f = (rel + half) * inv
            j0 = int(math.ceil(f - edge))
            j1 = int(math.floor(f + span * inv + edge))
            for jj in range(j0, j1 + 1):
                if full:
                    j = jj % beams
                else:
                    if jj < 0 or jj >= beams:
                        continue
                    j = jj
                a = angle_min + inc * j
                ux = math.cos(a)
                uy = math.sin(a)
                u_cross_d = ux * dy - uy * dx
                if u_cross_d == 0.0:
                    continue
                r = w_cross_d / u_cross_d
                along = (wx * uy - wy * ux) / u_cross_d
                if r >= 0.0 and along >= -1e-12 and along <= 1.0 + 1e-12 and r < ranges[j]:
                    ranges[j] = r
    for j in range(beams):
        if ranges[j] > max_range:
            ranges[j] = np.inf
    return ranges
