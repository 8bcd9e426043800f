"""Compiled (numba) scan matching: the iterations of :func:`gnc.runtime.scanmatch.match_scans`
(Lu & Milios' IDC and the closest-point rule, :func:`idc`) and of
:func:`gnc.runtime.scanmatch.match_to_map` (point-to-line ICP against the map, :func:`point_to_line`),
each in one loop instead of tens of numpy calls per iteration.

The numpy scan-to-scan path spends ~0.3 ms per iteration in call overhead on ~90 points (a KD-tree
query, the polyline projection, two medians, two alignments) and as much again for the final
covariance; these kernels do the same arithmetic in the same order, except for the sums numpy hands
to BLAS (the alignment's dot products, the information matrices ``J^T J``: their summation order
depends on the machine) and the nearest reference point (a search over the reference sorted by
``x`` instead of scipy's KD-tree: the same point but for exact ties). The results therefore agree
with the numpy path to rounding: the same iterations, inliers and convergence
(``tests/runtime/test_scanmatch.py``). They are used only by numba flights (the sensors'
``warm_up(compiled)``), never by a numpy flight. Imported only when numba is installed.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_TAU = 2.0 * math.pi


@numba.njit(cache=True, nogil=True)
def _wrap(a):  # pragma: no cover - compiled
    """``math.remainder(a, tau)`` (CPython's algorithm, exact), with ``-pi`` mapped to ``pi``."""
    absx = abs(a)
    m = np.fmod(absx, _TAU)
    c = _TAU - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * np.fmod(0.5 * (absx - m), _TAU)
    w = math.copysign(1.0, a) * r
    return math.pi if w == -math.pi else w


@numba.njit(cache=True, nogil=True)
def _threshold(d, n, floor, cap):  # pragma: no cover - compiled
    """``min(max(3 median(d[:n]), floor), cap)`` (numpy's median: the mean of the two middle values)."""
    return min(max(3.0 * np.median(d[:n]), floor), cap)


@numba.njit(cache=True, nogil=True)
def _block(a, lo, n):  # pragma: no cover - compiled
    """numpy's pairwise summation of ``a[lo:lo + n]`` for ``n <= 128`` (eight running sums)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    top = n - n % 8
    while i < top:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@numba.njit(cache=True, nogil=True)
def _pairwise(a, n):  # pragma: no cover - compiled
    """numpy's pairwise summation of ``a[:n]`` (the order of ``numpy.add.reduce`` on a contiguous
    array): blocks of at most 128 summed by :func:`_block`, larger ranges split in two halves
    (the first a multiple of 8 long) and the halves' sums added. The recursion is unrolled onto an
    explicit stack: numba's on-disk cache does not reload recursive functions reliably."""
    if n <= 128:
        return _block(a, 0, n)
    s_lo = np.empty(64, dtype=np.int64)
    s_n = np.empty(64, dtype=np.int64)
    s_state = np.zeros(64, dtype=np.int64)  # 0: not split yet, 1: left half pending, 2: right half pending
    s_left = np.empty(64)
    top = 0
    s_lo[0] = 0
    s_n[0] = n
    s_state[0] = 0
    ret = 0.0
    have = False
    while True:
        if have:
            if top < 0:
                return ret
            if s_state[top] == 1:
                s_left[top] = ret
                s_state[top] = 2
                n2 = s_n[top] // 2
                n2 -= n2 % 8
                top += 1
                s_lo[top] = s_lo[top - 1] + n2
                s_n[top] = s_n[top - 1] - n2
                s_state[top] = 0
                have = False
            else:
                ret = s_left[top] + ret
                top -= 1
            continue
        if s_n[top] <= 128:
            ret = _block(a, s_lo[top], s_n[top])
            top -= 1
            have = True
        else:
            n2 = s_n[top] // 2
            n2 -= n2 % 8
            s_state[top] = 1
            top += 1
            s_lo[top] = s_lo[top - 1]
            s_n[top] = n2
            s_state[top] = 0


@numba.njit(cache=True, nogil=True)
def _nearest_side(ref, xs, order, x, y, start, step, best, bi):  # pragma: no cover - compiled
    """Walk the ``x``-sorted reference from ``start`` in direction ``step`` while a closer point is
    still possible; the nearest so far ``(best, bi)`` (squared distance, index; ties: lower index)."""
    nr = xs.shape[0]
    j = start
    while 0 <= j < nr:
        dx = xs[j] - x
        if dx * dx > best:
            break
        k = order[j]
        dy = ref[k, 1] - y
        d2 = dx * dx + dy * dy
        if d2 < best or (d2 == best and k < bi):
            best = d2
            bi = k
        j += step
    return best, bi


@numba.njit(cache=True, nogil=True)
def _closest(qx, qy, ref, xs, order, link, foot, dist, normal, want_normal):  # pragma: no cover - compiled
    """Per query: the nearest reference point (searched outwards in ``x``), then the closest point
    on the linked polyline pieces next to it (:func:`gnc.runtime.scanmatch._closest_on_polyline`),
    with its unit normal when ``want_normal``."""
    nr = ref.shape[0]
    last = nr - 1
    n_link = link.shape[0]
    for m in range(qx.shape[0]):
        x = qx[m]
        y = qy[m]
        pos = np.searchsorted(xs, x)
        best, bi = _nearest_side(ref, xs, order, x, y, pos, 1, math.inf, -1)
        best, bi = _nearest_side(ref, xs, order, x, y, pos - 1, -1, best, bi)
        i = bi
        bx = ref[i, 0]
        by = ref[i, 1]
        gx = x - bx
        gy = y - by
        best_d2 = gx ** 2 + gy ** 2
        if want_normal:
            gl = math.sqrt(best_d2)
            if gl > 0.0:
                nx = gx / gl
                ny = gy / gl
            else:
                nx = 1.0
                ny = 0.0
        for lo_ in (i - 1, i):
            ok = lo_ >= 0 and lo_ < last
            lo_c = min(max(lo_, 0), max(last - 1, 0))
            ok = ok and (link[lo_c] if n_link > 0 else False)
            ax = ref[lo_c, 0]
            ay = ref[lo_c, 1]
            b = min(lo_c + 1, last)
            abx = ref[b, 0] - ax
            aby = ref[b, 1] - ay
            len2 = max(abx ** 2 + aby ** 2, 1e-18)
            s = ((x - ax) * abx + (y - ay) * aby) / len2
            s = min(max(s, 0.0), 1.0)
            fx = ax + s * abx
            fy = ay + s * aby
            hx = x - fx
            hy = y - fy
            d2 = hx ** 2 + hy ** 2
            if ok and d2 < best_d2:
                bx = fx
                by = fy
                best_d2 = d2
                if want_normal:
                    root = math.sqrt(len2)
                    nx = -aby / root
                    ny = abx / root
        foot[m, 0] = bx
        foot[m, 1] = by
        dist[m] = math.sqrt(best_d2)
        if want_normal:
            normal[m, 0] = nx
            normal[m, 1] = ny


@numba.njit(cache=True, nogil=True)
def _store_sym(a, a00, a01, a02, a11, a12, a22):  # pragma: no cover - compiled
    """Write the symmetric 3x3 matrix of upper triangle ``a00 .. a22`` into ``a``."""
    a[0, 0] = a00
    a[0, 1] = a01
    a[0, 2] = a02
    a[1, 0] = a01
    a[1, 1] = a11
    a[1, 2] = a12
    a[2, 0] = a02
    a[2, 1] = a12
    a[2, 2] = a22


@numba.njit(cache=True, nogil=True)
def _mean_rows(px, py, c_x, c_y, mask):  # pragma: no cover - compiled
    """Means of the masked rows of two point sets (numpy's ``mean(axis=0)``: sequential sums)."""
    sx = 0.0
    sy = 0.0
    tx = 0.0
    ty = 0.0
    n = 0
    for i in range(px.shape[0]):
        if mask[i]:
            sx += px[i]
            sy += py[i]
            tx += c_x[i]
            ty += c_y[i]
            n += 1
    return sx / n, sy / n, tx / n, ty / n


@numba.njit(cache=True, nogil=True)
def _rotation(px, py, c_x, c_y, mask):  # pragma: no cover - compiled
    """The rotation of :func:`gnc.runtime.scanmatch.rigid_align` of the masked pairs."""
    pbx, pby, cbx, cby = _mean_rows(px, py, c_x, c_y, mask)
    a = 0.0
    b = 0.0
    c = 0.0
    d = 0.0
    for i in range(px.shape[0]):
        if mask[i]:
            ux = px[i] - pbx
            uy = py[i] - pby
            vx = c_x[i] - cbx
            vy = c_y[i] - cby
            a += ux * vy
            b += uy * vx
            c += ux * vx
            d += uy * vy
    return math.atan2(a - b, c + d)


@numba.njit(cache=True, nogil=True)
def idc(px, py, ref, link, ref_r, angle_min, inc, wraps, pose, max_iterations, tol_xy, tol_theta, window,
        reject_floor, reject_cap, need, use_idc, inliers, qx, qy, cos_b, sin_b, info):  # pragma: no cover - compiled
    """The iterations of :func:`gnc.runtime.scanmatch.match_scans` (rules ``"idc"``, ``"closest"``).

    ``pose`` (the initial guess) is updated in place; ``cos_b``, ``sin_b`` are the cosine and sine
    of every beam's bearing ``angle_min + inc j``. Returns ``(it, converged, rms, n_in, rms_in)``;
    when ``n_in >= need`` the final pairing at the pose is written: ``inliers`` (mask), ``qx``,
    ``qy`` (the scan points moved by the pose), ``info`` (the point-to-line ``J^T J`` of the inlier
    pairs, as :func:`gnc.runtime.scanmatch._scan_result` builds it) and ``rms_in`` (their RMS
    distance; ``inf`` without one).
    """
    m = px.shape[0]
    nr = ref.shape[0]
    n_beams = ref_r.shape[0]
    order = np.argsort(ref[:, 0], kind="mergesort")
    xs = np.empty(nr)
    for i in range(nr):
        xs[i] = ref[order[i], 0]
    foot = np.empty((m, 2))
    nrm = np.empty((m, 2))
    d_cp = np.empty(m)
    in_cp = np.empty(m, dtype=np.bool_)
    in_mr = np.empty(m, dtype=np.bool_)
    c_mx = np.empty(m)
    c_my = np.empty(m)
    dr = np.empty(m)
    buf = np.empty(m)
    sq = np.empty(m)
    converged = False
    it = 0
    rms = math.inf
    n_in = 0
    win = window
    for it in range(1, max_iterations + 1):
        co = math.cos(pose[2])
        si = math.sin(pose[2])
        for i in range(m):
            qx[i] = co * px[i] - si * py[i] + pose[0]
            qy[i] = si * px[i] + co * py[i] + pose[1]
        _closest(qx, qy, ref, xs, order, link, foot, d_cp, nrm, False)
        thr = _threshold(d_cp, m, reject_floor, reject_cap)
        n_in = 0
        for i in range(m):
            in_cp[i] = d_cp[i] <= thr
            if in_cp[i]:
                n_in += 1
        k = max(1, math.ceil(win / inc))
        n_fin = 0
        for i in range(m):
            r_q = math.hypot(qx[i], qy[i])
            f = (math.atan2(qy[i], qx[i]) - angle_min) / inc
            if wraps:
                f = f % n_beams
            c0 = int(np.rint(f))
            best = math.inf
            bj = 0
            br = math.inf
            first = True
            for o in range(-k, k + 1):
                j = c0 + o
                if wraps:
                    # j % n_beams without an integer division (c0 is in [0, n_beams], |o| small)
                    if j < 0:
                        j += n_beams
                    elif j >= n_beams:
                        j -= n_beams
                    if j < 0 or j >= n_beams:
                        j = j % n_beams
                    r = ref_r[j]
                elif j < 0 or j >= n_beams:
                    j = min(max(j, 0), n_beams - 1)
                    r = math.inf
                else:
                    r = ref_r[j]
                e = abs(r - r_q)
                if first or e < best:
                    best = e
                    bj = j
                    br = r
                    first = False
            c_mx[i] = br * cos_b[bj]
            c_my[i] = br * sin_b[bj]
            dr[i] = abs(br - r_q)
            if math.isfinite(dr[i]):
                buf[n_fin] = dr[i]
                n_fin += 1
        n_mr = 0
        if n_fin > 0:
            thr_mr = _threshold(buf, n_fin, reject_floor, reject_cap)
            for i in range(m):
                in_mr[i] = math.isfinite(dr[i]) and dr[i] <= thr_mr
                if in_mr[i]:
                    n_mr += 1
        else:
            for i in range(m):
                in_mr[i] = False
        if n_in < need or n_mr < need:
            break
        n_sq = 0
        for i in range(m):
            if in_cp[i]:
                sq[n_sq] = d_cp[i] ** 2
                n_sq += 1
        rms = math.sqrt(_pairwise(sq, n_sq) / n_sq)
        if use_idc:
            theta = _rotation(px, py, c_mx, c_my, in_mr)
        else:
            theta = _rotation(px, py, foot[:, 0], foot[:, 1], in_cp)
        pbx, pby, cbx, cby = _mean_rows(px, py, foot[:, 0], foot[:, 1], in_cp)
        co = math.cos(theta)
        si = math.sin(theta)
        tx = cbx - (co * pbx - si * pby)
        ty = cby - (si * pbx + co * pby)
        sx = tx - pose[0]
        sy = ty - pose[1]
        st = _wrap(theta - pose[2])
        pose[0] = tx
        pose[1] = ty
        pose[2] = theta
        win = max(0.7 * win, 2.0 * inc)
        if math.hypot(sx, sy) < tol_xy and abs(st) < tol_theta:
            converged = True
            break
    pose[2] = _wrap(pose[2])
    if n_in < need:
        return it, converged, rms, n_in, math.inf
    co = math.cos(pose[2])
    si = math.sin(pose[2])
    for i in range(m):
        qx[i] = co * px[i] - si * py[i] + pose[0]
        qy[i] = si * px[i] + co * py[i] + pose[1]
    _closest(qx, qy, ref, xs, order, link, foot, d_cp, nrm, True)
    thr = _threshold(d_cp, m, reject_floor, reject_cap)
    # point-to-line information of the final inlier pairs (gnc.runtime.scanmatch._scan_result):
    # J_i = [n_x, n_y, n_y r_x - n_x r_y] with r the rotated scan point, n the piece's normal
    i00 = i01 = i02 = i11 = i12 = i22 = 0.0
    n_sq = 0
    for i in range(m):
        inliers[i] = d_cp[i] <= thr
        if inliers[i]:
            rx = qx[i] - pose[0]
            ry = qy[i] - pose[1]
            j0 = nrm[i, 0]
            j1 = nrm[i, 1]
            j2 = j1 * rx - j0 * ry
            i00 += j0 * j0
            i01 += j0 * j1
            i02 += j0 * j2
            i11 += j1 * j1
            i12 += j1 * j2
            i22 += j2 * j2
            sq[n_sq] = d_cp[i] ** 2
            n_sq += 1
    _store_sym(info, i00, i01, i02, i11, i12, i22)
    rms_in = math.sqrt(_pairwise(sq, n_sq) / n_sq) if n_sq else math.inf
    return it, converged, rms, n_in, rms_in


@numba.njit(cache=True, nogil=True)
def _solve3(a, b):  # pragma: no cover - compiled
    """:func:`gnc.runtime.scanmatch._solve3`: ``-(a + lambda I)^-1 b`` by the adjugate."""
    a00, a01, a02 = a[0, 0], a[0, 1], a[0, 2]
    a11, a12, a22 = a[1, 1], a[1, 2], a[2, 2]
    ridge = 1e-9 * (a00 + a11 + a22) + 1e-300
    a00 += ridge
    a11 += ridge
    a22 += ridge
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    if abs(det) < 1e-300:
        return 0.0, 0.0, 0.0
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    b0, b1, b2 = b[0], b[1], b[2]
    inv = -1.0 / det
    return (
        inv * (c00 * b0 + c01 * b1 + c02 * b2),
        inv * (c01 * b0 + c11 * b1 + c12 * b2),
        inv * (c02 * b0 + c12 * b1 + c22 * b2),
    )


@numba.njit(cache=True, nogil=True)
def point_to_line(px, py, nearest, cnx, cny, offsets, ox, oy, inv_res, width, pose, max_iterations, tol_xy,
                  tol_theta, reject_floor, reject_cap, need, info):  # pragma: no cover - compiled
    """The iterations of :func:`gnc.runtime.scanmatch.match_to_map` (``method="point-to-line"``).

    The map model's lookup grid ``nearest`` (flat), per segment the conjugated normal
    ``(cnx, cny)`` and line offset, the grid origin ``(ox, oy)`` scaled by ``1 / resolution`` and
    its ``width`` (cells). ``pose`` (the warm start) is updated in place; ``info`` receives the last
    step's information matrix. Returns ``(it, converged, rms, n_in)``.
    """
    m = px.shape[0]
    cells = nearest.shape[0]
    x = pose[0]
    y = pose[1]
    th = pose[2]
    thr = reject_cap
    rms = math.inf
    n_in = 0
    converged = False
    it = 0
    grad = np.empty(3)
    for it in range(1, max_iterations + 1):
        co = math.cos(th)
        si = math.sin(th)
        i00 = i01 = i02 = i11 = i12 = i22 = 0.0
        g0 = g1 = g2 = 0.0
        ee = 0.0
        n_in = 0
        for i in range(m):
            # complex arithmetic as numpy does it: rp = p (co + i si), q = rp + (x + i y)
            rpx = px[i] * co - py[i] * si
            rpy = px[i] * si + py[i] * co
            qx = rpx + x
            qy = rpy + y
            gx = qx * inv_res - ox
            gy = qy * inv_res - oy
            cell = int(gy) * width + int(gx)
            cell = min(max(cell, 0), cells - 1)
            k = nearest[cell]
            ncx = cnx[k]
            ncy = cny[k]
            e = (ncx * qx - ncy * qy) - offsets[k]
            if abs(e) <= thr:
                n_in += 1
                j0 = ncx
                j1 = -ncy
                j2 = -(ncx * rpy + ncy * rpx)
                i00 += j0 * j0
                i01 += j0 * j1
                i02 += j0 * j2
                i11 += j1 * j1
                i12 += j1 * j2
                i22 += j2 * j2
                g0 += j0 * e
                g1 += j1 * e
                g2 += j2 * e
                ee += e * e
        if n_in < need:
            break
        _store_sym(info, i00, i01, i02, i11, i12, i22)
        grad[0] = g0
        grad[1] = g1
        grad[2] = g2
        rms = math.sqrt(ee / n_in)
        dx, dy, dth = _solve3(info, grad)
        x += dx
        y += dy
        th += dth
        thr = min(max(3.0 * rms, reject_floor), reject_cap)
        if math.hypot(dx, dy) < tol_xy and abs(dth) < tol_theta:
            converged = True
            break
    pose[0] = x
    pose[1] = y
    pose[2] = _wrap(th)
    return it, converged, rms, n_in
