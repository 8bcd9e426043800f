"""2-D scan matching in the spirit of Lu & Milios (1997): correspondences + closed-form rigid alignment.

The matchers alternate two steps until the pose stops changing:

1. **Correspondences.** Every scan point ``p_i`` (sensor frame), moved by the current pose guess
   ``(theta, t)`` to ``q_i = R(theta) p_i + t``, is paired with a reference point ``c_i``:

   * *closest-point rule*: ``c_i`` is the closest reference point to ``q_i``: against a map, the
     foot of the perpendicular on the nearest obstacle segment (a precomputed lookup grid names the
     segment, :class:`MapModel`); against a previous scan, the closest point on that scan's
     polyline (a KD-tree names the nearest return, the pieces next to it are projected on);
   * *matching-range-point rule* (scan-to-scan only): ``c_i`` is the reference point whose bearing
     lies within ``+- B`` of the bearing of ``q_i`` and whose range is closest to ``|q_i|``. Lu &
     Milios show this rule estimates the *rotation* well while the closest-point rule estimates the
     *translation* well; their *iterative dual correspondence* (IDC) takes the rotation from the
     first and the translation from the second, as :func:`match_scans` does by default.

   Pairs farther apart than a threshold are rejected as outliers (points on obstacles the reference
   does not contain, or wrong pairings): ``clip(3 rms, floor, cap)`` of the previous iteration's
   inliers for :func:`match_to_map`, ``clip(3 median, floor, cap)`` for :func:`match_scans`.

2. **Alignment.** The rigid motion minimising ``sum_i |R p_i + t - c_i|^2`` is, with centroids
   ``pbar``, ``cbar`` and centred ``p'_i = p_i - pbar``, ``c'_i = c_i - cbar`` (Lu & Milios'
   closed form; the 2-D case of the SVD/Procrustes solution, without its reflection case)::

       theta = atan2( sum_i (p'_x c'_y - p'_y c'_x),  sum_i (p'_x c'_x + p'_y c'_y) )
       t     = cbar - R(theta) pbar

   Against straight walls this point-to-point step converges only linearly (the feet slide with
   the guess), so :func:`match_to_map` defaults to the *point-to-line* step: the Gauss-Newton
   solution of ``sum_i (n_i . (R p_i + t - c_i))^2`` linearised in the rotation, one 3x3 solve,
   which converges in 1-3 iterations from a warm start.

Covariance
----------
Near the optimum the residual of point ``i`` along the reference normal ``n_i`` is
``e_i = n_i . (R p_i + t - c_i)`` with Jacobian ``J_i = [n_ix, n_iy, n_i . (J R p_i)]`` w.r.t.
``(t_x, t_y, theta)`` (``J`` the 90-degree rotation). With range noise ``sigma`` (m) the pose
covariance is the Gauss-Newton one::

    Sigma = sigma^2 (sum_i J_i^T J_i)^-1                       (m^2, m^2 rad, rad^2)

which grows without bound in the directions the geometry leaves unobserved (a featureless corridor).
For scan-to-scan matching both scans are noisy and the reference is sampled (its polyline cuts
corners, a lone return stands for a whole surface), so ``sigma^2`` is the inliers' mean squared
residual, at least twice the range noise's variance; every rule's covariance is the point-to-line
one, with the normals of the reference polyline's pieces (counting both coordinates of each pair,
as a point-to-point alignment would, claimed the along-corridor translation known).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "MapModel",
    "MatchResult",
    "Scan",
    "compose",
    "invert",
    "match_scans",
    "match_to_map",
    "rigid_align",
]


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """SE(2) composition ``a (+) b``: the pose ``b``, given in frame ``a``, in ``a``'s parent frame.

    ``[ax + cos(at) bx - sin(at) by,  ay + sin(at) bx + cos(at) by,  wrap(at + bt)]`` (m, m, rad).
    """
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], _wrap(a[2] + b[2])])


def invert(a: np.ndarray) -> np.ndarray:
    """SE(2) inverse ``(-)a``, so that ``compose(a, invert(a)) == [0, 0, 0]``."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([-c * a[0] - s * a[1], s * a[0] - c * a[1], _wrap(-a[2])])


def _wrap(a: float) -> float:
    w = math.remainder(a, math.tau)
    return math.pi if w == -math.pi else w


def rigid_align(p: np.ndarray, c: np.ndarray) -> tuple[float, np.ndarray]:
    """Closed-form rigid motion ``(theta, t)`` minimising ``sum_i |R(theta) p_i + t - c_i|^2``.

    Parameters
    ----------
    p, c : numpy.ndarray, shape ``(M, 2)``
        Paired points, ``M >= 2`` (m).

    Returns
    -------
    theta : float
        Rotation (rad).
    t : numpy.ndarray, shape ``(2,)``
        Translation (m).
    """
    p = np.asarray(p, dtype=float)
    c = np.asarray(c, dtype=float)
    if p.shape != c.shape or p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"p and c must both have shape (M >= 2, 2); got {p.shape} and {c.shape}")
    pbar = p.mean(axis=0)
    cbar = c.mean(axis=0)
    pc = p - pbar
    cc = c - cbar
    theta = math.atan2(
        float(pc[:, 0] @ cc[:, 1] - pc[:, 1] @ cc[:, 0]), float(pc[:, 0] @ cc[:, 0] + pc[:, 1] @ cc[:, 1])
    )
    co, si = math.cos(theta), math.sin(theta)
    t = cbar - np.array([co * pbar[0] - si * pbar[1], si * pbar[0] + co * pbar[1]])
    return theta, t


@dataclass(frozen=True, slots=True)
class Scan:
    """A range scan from a regular fan of beams.

    Attributes
    ----------
    angle_min : float
        Bearing of beam 0 in the sensor frame (rad).
    angle_increment : float
        Bearing step between beams (rad), ``> 0``.
    ranges : numpy.ndarray, shape ``(B,)``
        Range per beam (m); ``inf`` (or nan) where the beam returned nothing.
    """

    angle_min: float
    angle_increment: float
    ranges: np.ndarray

    @property
    def angles(self) -> np.ndarray:
        """Bearing of every beam (rad), shape ``(B,)``."""
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))

    @property
    def full_circle(self) -> bool:
        """The fan covers 360 degrees (beam indices wrap around)."""
        return abs(self.angle_increment * len(self.ranges) - math.tau) < 1e-9

    def points(self) -> np.ndarray:
        """The returns as points ``r (cos a, sin a)`` in the sensor frame (m), shape ``(M, 2)``."""
        ok = np.isfinite(self.ranges)
        a = self.angles[ok]
        r = self.ranges[ok]
        return np.column_stack([r * np.cos(a), r * np.sin(a)])


@dataclass(frozen=True, slots=True)
class MatchResult:
    """Outcome of a scan match.

    Attributes
    ----------
    pose : numpy.ndarray, shape ``(3,)``
        ``[x, y, theta]`` (m, m, rad): for :func:`match_to_map` the sensor pose in the world; for
        :func:`match_scans` the pose of the current scan's frame in the reference scan's frame.
    covariance : numpy.ndarray, shape ``(3, 3)``
        Gauss-Newton covariance of ``pose`` (module docstring).
    iterations : int
        Iterations used.
    converged : bool
        The last update was below the tolerances before ``max_iterations``.
    rms : float
        Root-mean-square distance of the inlier pairs at the end (m).
    inliers : int
        Number of pairs used in the last alignment.
    """

    pose: np.ndarray
    covariance: np.ndarray
    iterations: int
    converged: bool
    rms: float
    inliers: int


@dataclass(frozen=True, slots=True, eq=False)
class MapModel:
    """Obstacle segments prepared for fast closest-point queries.

    The map's bounding box (padded by ``pad``) is rasterised at ``resolution``; every cell within
    ``reach`` of an obstacle stores the index of the segment nearest to its centre (computed once,
    exactly), every other cell a sentinel far away (so a point there is an outlier). A query looks
    up the cell of each point and uses that segment::

        s = clip(((q - P0) . d) / |d|^2, 0, 1),   c = P0 + s d,   n = (-dy, dx) / |d|,   e = n . q - n . P0

    (``c`` the foot of the perpendicular, ``e`` the signed distance to the segment's line). The
    answer is exact except within about a cell of a point equidistant from two segments (a scan
    point within ~``resolution`` of a corner: keep the cells small against the smallest obstacle);
    a query costs O(M) arithmetic for ``M`` points, independent of the number of segments (~10 us
    for 90 points, where a KD-tree lookup costs ~40 us). Building costs O(cells within ``reach``
    of the segments), ~8-20 ms for the paper's world at 2 cm: build once per world
    (:meth:`gnc.runtime.world.World.map_model` caches it).

    Attributes
    ----------
    segments : numpy.ndarray, shape ``(N, 4)``
        ``[x0, y0, x1, y1]`` (m).
    resolution : float
        Cell size (m).
    pad : float
        Margin around the segments' bounding box (m).
    reach : float
        Distance from the obstacles within which cells know their nearest segment (m); keep it
        above the matchers' ``reject_cap``.
    """

    segments: np.ndarray
    resolution: float = 0.02
    pad: float = 1.0
    reach: float = 0.6
    _p0: np.ndarray = field(init=False, repr=False)
    _d: np.ndarray = field(init=False, repr=False)
    _len2: np.ndarray = field(init=False, repr=False)
    _normals: np.ndarray = field(init=False, repr=False)
    _origin: tuple[float, float] = field(init=False, repr=False)
    _shape: tuple[int, int] = field(init=False, repr=False)
    _nearest: np.ndarray = field(init=False, repr=False)
    _cnormals: np.ndarray = field(init=False, repr=False)
    _cnx: np.ndarray = field(init=False, repr=False)
    _cny: np.ndarray = field(init=False, repr=False)
    _line_offsets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=float).reshape(-1, 4)
        if len(seg) == 0:
            raise ValueError("segments: a map model needs at least one segment")
        if not self.resolution > 0.0 or not self.reach > 0.0:
            raise ValueError(f"resolution and reach must be > 0 m, got {self.resolution!r}, {self.reach!r}")
        p0 = seg[:, :2]
        d = seg[:, 2:] - p0
        len2 = d[:, 0] ** 2 + d[:, 1] ** 2
        if np.any(len2 <= 0.0):
            raise ValueError("segments: zero-length segment")
        res = self.resolution
        lo = np.minimum(seg[:, :2], seg[:, 2:]).min(axis=0) - self.pad
        hi = np.maximum(seg[:, :2], seg[:, 2:]).max(axis=0) + self.pad
        nx, ny = (np.ceil((hi - lo) / res).astype(int) + 1).tolist()
        cx = lo[0] + res * (np.arange(nx) + 0.5)
        cy = lo[1] + res * (np.arange(ny) + 0.5)
        n_seg = len(seg)
        best = np.full((ny, nx), self.reach**2)
        # cells beyond ``reach`` of every segment point at a sentinel line far away, so that a
        # point there is always an outlier (an infinite line through a far segment could pass close)
        nearest = np.full((ny, nx), n_seg, dtype=np.int32)
        # each segment only updates the cells within ``reach`` of its bounding box: the work is
        # O(cells near obstacles), not O(cells x segments)
        for k in range(n_seg):
            x_lo, y_lo = np.minimum(seg[k, :2], seg[k, 2:]) - self.reach
            x_hi, y_hi = np.maximum(seg[k, :2], seg[k, 2:]) + self.reach
            i0, i1 = max(0, int((x_lo - lo[0]) / res)), min(nx, int((x_hi - lo[0]) / res) + 1)
            j0, j1 = max(0, int((y_lo - lo[1]) / res)), min(ny, int((y_hi - lo[1]) / res) + 1)
            rx = cx[None, i0:i1] - p0[k, 0]
            ry = cy[j0:j1, None] - p0[k, 1]
            sk = np.clip((rx * d[k, 0] + ry * d[k, 1]) / len2[k], 0.0, 1.0)
            gx = rx - sk * d[k, 0]
            gy = ry - sk * d[k, 1]
            dist2 = gx * gx + gy * gy
            block = best[j0:j1, i0:i1]
            closer = dist2 < block
            block[closer] = dist2[closer]
            nearest[j0:j1, i0:i1][closer] = k
        normals = np.column_stack([-d[:, 1], d[:, 0]]) / np.sqrt(len2)[:, None]
        offsets = (normals * p0).sum(axis=1)
        # the sentinel, index n_seg: a segment and a line 1e9 m away
        p0 = np.vstack([p0, [1e9, 1e9]])
        d = np.vstack([d, [1.0, 0.0]])
        len2 = np.append(len2, 1.0)
        normals = np.vstack([normals, [1.0, 0.0]])
        offsets = np.append(offsets, -1e9)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "_p0", p0)
        object.__setattr__(self, "_d", d)
        object.__setattr__(self, "_len2", len2)
        object.__setattr__(self, "_normals", normals)
        object.__setattr__(self, "_origin", (float(lo[0]), float(lo[1])))
        object.__setattr__(self, "_shape", (int(ny), int(nx)))
        object.__setattr__(self, "_nearest", nearest.ravel())
        # conj(n) as a complex number: conj(n) q = (n . q) + i (n x q) for q = qx + i qy
        object.__setattr__(self, "_cnormals", normals[:, 0] - 1j * normals[:, 1])
        object.__setattr__(self, "_cnx", np.ascontiguousarray(self._cnormals.real))
        object.__setattr__(self, "_cny", np.ascontiguousarray(self._cnormals.imag))
        object.__setattr__(self, "_line_offsets", offsets)

    def segment_of(self, q: np.ndarray) -> np.ndarray:
        """Index of the segment used for each point of ``q`` (m, shape ``(M, 2)``), shape ``(M,)``."""
        return self._segment_of(q[:, 0], q[:, 1])

    def _segment_of(self, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
        nx = self._shape[1]
        inv = 1.0 / self.resolution
        ix = (qx * inv - self._origin[0] * inv).astype(np.intp)
        iy = (qy * inv - self._origin[1] * inv).astype(np.intp)
        iy *= nx
        iy += ix
        # no per-axis clamping (np.clip costs ~5 us): the flat index is clipped by take(mode="clip"),
        # and a point off the grid gets some far segment, a large residual and rejection as an
        # outlier. Scan points lie on obstacles, so this only happens for a wildly wrong guess.
        return np.take(self._nearest, iy, mode="clip")

    def closest(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest map points to ``q``.

        Parameters
        ----------
        q : numpy.ndarray, shape ``(M, 2)``
            Query points in the world frame (m).

        Returns
        -------
        foot : numpy.ndarray, shape ``(M, 2)``
            Closest point on the cell's segment (m).
        normal : numpy.ndarray, shape ``(M, 2)``
            That segment's unit normal.
        dist : numpy.ndarray, shape ``(M,)``
            ``|q - foot|`` (m).
        """
        k = self.segment_of(q)
        p0 = self._p0[k]
        d = self._d[k]
        rel = q - p0
        s = np.clip((rel[:, 0] * d[:, 0] + rel[:, 1] * d[:, 1]) / self._len2[k], 0.0, 1.0)
        foot = p0 + s[:, None] * d
        gap = q - foot
        return foot, self._normals[k], np.hypot(gap[:, 0], gap[:, 1])

    def _line_terms_complex(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(conj(n), e)`` for complex points ``q = qx + i qy`` (the fast path of point-to-line ICP)."""
        nx = self._shape[1]
        inv = 1.0 / self.resolution
        g = q * inv - complex(self._origin[0] * inv, self._origin[1] * inv)
        ix = g.real.astype(np.intp)
        iy = g.imag.astype(np.intp)
        iy *= nx
        iy += ix
        k = self._nearest.take(iy, mode="clip")
        nc = self._cnormals.take(k)
        return nc, (nc * q).real - self._line_offsets.take(k)

def _threshold(dist: np.ndarray, floor: float, cap: float) -> float:
    return min(max(3.0 * float(np.median(dist)), floor), cap)


def _covariance(jac: np.ndarray, sigma2: float) -> np.ndarray:
    info = jac.T @ jac
    # an unobservable direction (e.g. along a bare corridor) gives a singular information matrix;
    # a tiny ridge keeps the inverse finite and reports the direction as very uncertain
    info = info + np.eye(3) * 1e-9 * max(1.0, float(np.trace(info)))
    return sigma2 * np.linalg.inv(info)


_METHODS = ("point-to-line", "point-to-point")
_SCAN_RULES = ("idc", "closest", "point-to-line")


def match_to_map(
    points: np.ndarray,
    model: MapModel,
    initial_pose: np.ndarray,
    *,
    method: str = "point-to-line",
    sigma: float = 0.01,
    max_iterations: int = 10,
    tol_xy: float = 1e-4,
    tol_theta: float = 1e-4,
    reject_floor: float = 0.05,
    reject_cap: float = 0.5,
    min_inliers: int = 10,
    compiled: bool = False,
) -> MatchResult:
    """Pose of a scan in a known map by closest-point ICP.

    Correspondences follow the closest-point rule against the map's segments (module docstring).
    The alignment of each iteration is closed-form, in one of two ways:

    ``"point-to-point"``
        Lu & Milios' closed form (:func:`rigid_align`) of the scan points onto their feet of the
        perpendicular. Exact for the pairs, but it converges only linearly where the scan slides
        along a wall (the feet move with the guess): ~15 iterations for cm-level accuracy here.
    ``"point-to-line"`` (default)
        Minimises the distances along the segments' normals, ``sum_i (n_i . (R p_i + t) - o_i)^2``
        with ``o_i = n_i . P0_i``, linearised in the rotation increment: one 3x3 normal-equation
        solve ``(J^T J) delta = -J^T e`` per iteration with ``J_i = [n_ix, n_iy, n_i . (J R p_i)]``
        (the Gauss-Newton step, exact for straight walls). It converges in 2-4 iterations from a
        warm start, which is what makes 5 Hz matching cheap.

    Pairs farther than ``clip(3 rms, reject_floor, reject_cap)`` (the previous iteration's inlier
    RMS; ``reject_cap`` at the first iteration) are dropped as outliers.

    Parameters
    ----------
    points : numpy.ndarray, shape ``(M, 2)``, or complex of shape ``(M,)``
        Scan returns in the sensor frame (m); as complex numbers ``x + i y`` they skip a conversion.
    model : MapModel
        The map.
    initial_pose : array_like, shape ``(3,)``
        Warm start ``[x, y, theta]`` (m, m, rad), e.g. the predicted pose; ICP converges to the
        nearest local optimum, so the guess must be within a fraction of the feature spacing
        (here tens of centimetres and ~0.1 rad).
    method : {"point-to-line", "point-to-point"}
        The alignment step (above).
    sigma : float
        Range noise used for the covariance (m).
    max_iterations : int
        Iteration cap.
    tol_xy, tol_theta : float
        Convergence when an update moves less than ``tol_xy`` (m) and turns less than ``tol_theta``
        (rad).
    reject_floor, reject_cap : float
        Bounds of the outlier threshold (m).
    min_inliers : int
        Fewer inlier pairs than this ends the match as not converged.
    compiled : bool
        Run the point-to-line iterations compiled (:mod:`gnc.runtime._scanmatch_numba`, ~5x
        faster; the same pose to rounding) when numba is installed; the numpy path otherwise.

    Returns
    -------
    MatchResult
        ``pose`` is the sensor pose in the world frame.
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    if isinstance(points, np.ndarray) and points.dtype == np.complex128 and points.ndim == 1:
        pc = points
        pts = np.column_stack([pc.real, pc.imag]) if method == "point-to-point" else None
    else:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points must have shape (M, 2) (or be complex, shape (M,)), got {pts.shape}")
        pc = pts[:, 0] + 1j * pts[:, 1]
    px = pc.real
    py = pc.imag
    kernel = _map_kernel() if compiled and method == "point-to-line" else None
    if kernel is not None:
        return _match_to_map_compiled(kernel, px, py, model, initial_pose, sigma, max_iterations, tol_xy, tol_theta,
                                      reject_floor, reject_cap, max(min_inliers, 3))
    jac_t = np.empty((3, len(pc)))
    jw = np.empty((3, len(pc)))
    x, y, th = (float(v) for v in initial_pose)
    need = max(min_inliers, 3)
    converged = False
    it = 0
    rms = math.inf
    thr = reject_cap
    n_in = 0
    jac = None
    info: list = []
    for it in range(1, max_iterations + 1):
        co, si = math.cos(th), math.sin(th)
        if method == "point-to-line":
            # complex arithmetic: a rotation is one multiply, a point-to-line residual one more
            rp = pc * complex(co, si)
            nc, e = model._line_terms_complex(rp + complex(x, y))
            w = np.abs(e) <= thr
            n_in = int(np.count_nonzero(w))
            if n_in < need:
                break
            jac_t[0] = nc.real
            np.negative(nc.imag, out=jac_t[1])
            np.negative((nc * rp).imag, out=jac_t[2])
            np.multiply(jac_t, w, out=jw)
            info = (jw @ jac_t.T).tolist()
            grad = (jw @ e).tolist()
            rms = math.sqrt(float((e * e) @ w) / n_in)
            dx, dy, dth = _solve3(info, grad)
            x += dx
            y += dy
            th += dth
            jac = None
        else:
            rpx = co * px - si * py
            rpy = si * px + co * py
            foot, n, dist = model.closest(np.column_stack([rpx + x, rpy + y]))
            inl = dist <= thr
            n_in = int(np.count_nonzero(inl))
            if n_in < need:
                break
            rms = math.sqrt(float(dist[inl] @ dist[inl]) / n_in)
            theta, t = rigid_align(pts[inl], foot[inl])
            dx, dy, dth = float(t[0]) - x, float(t[1]) - y, _wrap(theta - th)
            x, y, th = float(t[0]), float(t[1]), theta
            nn = n[inl]
            jac = np.column_stack([nn[:, 0], nn[:, 1], nn[:, 1] * rpx[inl] - nn[:, 0] * rpy[inl]])
        thr = min(max(3.0 * rms, reject_floor), reject_cap)
        if math.hypot(dx, dy) < tol_xy and abs(dth) < tol_theta:
            converged = True
            break
    pose = np.array([x, y, _wrap(th)])
    if n_in < need:
        return MatchResult(pose, np.eye(3) * 1e6, it, False, rms, n_in)
    if jac is None:
        # information of the last point-to-line step: one step from the optimum, close enough
        cov = _covariance_from_info(info, sigma**2)
    else:
        cov = _covariance(jac, sigma**2)
    return MatchResult(pose, cov, it, converged, rms, n_in)


_KERNELS: dict[str, object] = {}  # the compiled kernels once looked up (None without numba)


def _compiled(name: str):
    """Kernel ``name`` of :mod:`gnc.runtime._scanmatch_numba`, or ``None`` without numba."""
    if name not in _KERNELS:
        try:
            from gnc.runtime import _scanmatch_numba
        except ImportError:
            _KERNELS[name] = None
        else:
            _KERNELS[name] = getattr(_scanmatch_numba, name)
    return _KERNELS[name]


def _map_kernel():
    """The compiled iterations of :func:`match_to_map`, or ``None``."""
    return _compiled("point_to_line")


def _match_to_map_compiled(kernel, px: np.ndarray, py: np.ndarray, model: MapModel, initial_pose, sigma: float,
                           max_iterations: int, tol_xy: float, tol_theta: float, reject_floor: float,
                           reject_cap: float, need: int) -> MatchResult:
    """:func:`match_to_map` (point-to-line) with the iterations compiled."""
    pose = np.array([float(v) for v in initial_pose])
    info = np.zeros((3, 3))
    inv = 1.0 / model.resolution
    it, converged, rms, n_in = kernel(
        np.ascontiguousarray(px), np.ascontiguousarray(py), model._nearest, model._cnx, model._cny,
        model._line_offsets, model._origin[0] * inv, model._origin[1] * inv, inv, model._shape[1], pose,
        int(max_iterations), float(tol_xy), float(tol_theta), float(reject_floor), float(reject_cap), int(need), info,
    )
    if n_in < need:
        return MatchResult(pose, np.eye(3) * 1e6, it, False, rms, n_in)
    return MatchResult(pose, _covariance_from_info(info.tolist(), sigma**2), it, converged, rms, n_in)


def _covariance_from_info(info: list, sigma2: float) -> np.ndarray:
    """``sigma2 info^-1`` for a symmetric 3x3 ``info`` (nested lists) by the adjugate."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = info
    ridge = 1e-9 * max(1.0, a00 + a11 + a22)
    a00 += ridge
    a11 += ridge
    a22 += ridge
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    f = sigma2 / (a00 * c00 + a01 * c01 + a02 * c02)
    return np.array([[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]]) * f


def _solve3(a: list, b: list) -> tuple[float, float, float]:
    """``-(a + lambda I)^-1 b`` for a symmetric 3x3 ``a`` by the adjugate (plain floats: ~2 us, numpy ~7 us).

    The ridge ``lambda = 1e-9 trace(a)`` leaves a well-posed step unchanged and zeroes the step along
    a direction the geometry does not observe (a singular ``a``) instead of letting it blow up.
    """
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = a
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
    b0, b1, b2 = b
    inv = -1.0 / det
    return (
        inv * (c00 * b0 + c01 * b1 + c02 * b2),
        inv * (c01 * b0 + c11 * b1 + c12 * b2),
        inv * (c02 * b0 + c12 * b1 + c22 * b2),
    )


def match_scans(
    reference: Scan,
    current: Scan,
    initial: np.ndarray | None = None,
    *,
    sigma: float = 0.01,
    max_iterations: int = 30,
    tol_xy: float = 1e-4,
    tol_theta: float = 1e-4,
    window: float = 0.15,
    reject_floor: float = 0.05,
    reject_cap: float = 0.5,
    min_inliers: int = 10,
    link_max: float = 0.2,
    link_slope: float = 2.0,
    rule: str = "idc",
    compiled: bool = False,
) -> MatchResult:
    """Pose of ``current``'s frame in ``reference``'s frame.

    The reference scan is a polyline (returns of adjacent beams at similar range joined). With
    ``rule="idc"`` (Lu & Milios' iterative dual correspondence, the default) each iteration pairs
    every current point (moved by the guess into the reference frame) twice: with its closest point
    on the reference polyline, and with the reference point of most similar range among those whose
    bearing is within ``+- window`` of its own (the matching-range-point rule); the closed-form
    alignment of the first pairing gives the translation, of the second the rotation.
    ``rule="closest"`` uses the closest-point pairs for both. ``rule="point-to-line"`` minimises
    the distances along the polyline pieces' normals by Gauss-Newton (as :func:`match_to_map`).

    Accuracy is limited by the reference's sampling, not by the solver: with 90 beams (4 degrees)
    a 20 cm pillar at a few metres gets one or two returns, which pair with *different* points of
    the pillar in the other scan. On the paper's world, noise-free, increments of ~0.15 m come out
    within ~5 mm and ~10 mrad RMS under every rule (IDC slightly best); matching against the map
    (:func:`match_to_map`) does not have this problem and is ~5x more accurate and ~50x cheaper.

    Parameters
    ----------
    reference, current : Scan
        Consecutive scans from the same fan geometry (m, rad).
    initial : array_like, shape ``(3,)``, optional
        Guess of the increment ``[dx, dy, dtheta]`` (m, m, rad), e.g. from odometry; zeros if not
        given.
    sigma : float
        Range noise of one scan (m), for the covariance.
    max_iterations : int
        Iteration cap.
    tol_xy, tol_theta : float
        Convergence tolerances on the update (m, rad).
    window : float
        Bearing window ``B`` of the matching-range-point rule (rad); it shrinks geometrically to
        two beam spacings as the iterations proceed.
    reject_floor, reject_cap : float
        Outlier threshold ``min(max(3 median, floor), cap)`` (m).
    min_inliers : int
        Fewer inlier pairs than this ends the match as not converged.
    link_max, link_slope : float
        Returns of adjacent beams whose ranges differ by at most ``link_max + link_slope r dphi``
        (m; ``r`` the nearer range, ``dphi`` the beam spacing) are joined into the reference
        polyline the closest-point rule projects onto: one surface seen at up to
        ``atan(link_slope)`` (63 degrees) from its normal.
    rule : {"idc", "closest", "point-to-line"}
        The correspondence and alignment rule (above).
    compiled : bool
        Run the iterations of rules ``"idc"`` and ``"closest"`` compiled
        (:mod:`gnc.runtime._scanmatch_numba`, ~30x faster; the same pose to rounding) when numba is
        installed; the numpy path otherwise.

    Returns
    -------
    MatchResult
        ``pose`` is the increment: ``compose(pose_reference, result.pose) = pose_current``.
    """
    if rule not in _SCAN_RULES:
        raise ValueError(f"rule must be one of {_SCAN_RULES}, got {rule!r}")
    if abs(reference.angle_increment - current.angle_increment) > 1e-12 or len(reference.ranges) != len(current.ranges):
        raise ValueError("reference and current must come from the same fan (angle_increment, beam count)")
    ref_ok = np.isfinite(reference.ranges)
    ref_pts = reference.points()
    pts = current.points()
    if len(ref_pts) < max(min_inliers, 2) or len(pts) < max(min_inliers, 2):
        return MatchResult(np.zeros(3), np.eye(3) * 1e6, 0, False, math.inf, 0)
    # consecutive returns of adjacent beams at similar range lie on one surface: link them
    beam = np.flatnonzero(ref_ok)
    adjacent = np.diff(beam) == 1
    rr_ok = reference.ranges[beam]
    # (a wall seen at incidence a has adjacent ranges r dphi tan(a) apart: a fixed limit left every
    # oblique wall a row of lone points, centimetres of sampling error per pair)
    gap = link_max + link_slope * reference.angle_increment * np.minimum(rr_ok[:-1], rr_ok[1:])
    link = adjacent & (np.abs(np.diff(rr_ok)) <= gap)
    pose = np.zeros(3) if initial is None else np.array(initial, dtype=float).reshape(3)
    kernel = _idc_kernel() if compiled and rule != "point-to-line" else None
    if kernel is not None:
        return _match_scans_compiled(kernel, reference, ref_ok, ref_pts, pts, link, pose, sigma, max_iterations,
                                     tol_xy, tol_theta, window, reject_floor, reject_cap, max(min_inliers, 2),
                                     rule == "idc")
    from scipy.spatial import cKDTree

    tree = cKDTree(ref_pts)
    if rule == "point-to-line":
        return _match_polyline(
            pts,
            ref_pts,
            link,
            tree,
            pose,
            2.0 * sigma**2,
            max_iterations,
            tol_xy,
            tol_theta,
            reject_floor,
            reject_cap,
            max(min_inliers, 3),
        )
    ref_r = np.where(ref_ok, reference.ranges, np.inf)
    n_beams = len(ref_r)
    inc = reference.angle_increment
    wraps = reference.full_circle
    converged = False
    it = 0
    rms = math.inf
    n_in = 0
    win = float(window)
    for it in range(1, max_iterations + 1):
        co, si = math.cos(pose[2]), math.sin(pose[2])
        q = np.column_stack([co * pts[:, 0] - si * pts[:, 1] + pose[0], si * pts[:, 0] + co * pts[:, 1] + pose[1]])
        # closest-point rule, on the reference scan as a polyline (Lu & Milios interpolate between
        # reference points: with beams degrees apart, the nearest *sample* is centimetres off)
        _, i_cp = tree.query(q)
        c_cp, d_cp, _ = _closest_on_polyline(q, ref_pts, link, i_cp)
        in_cp = d_cp <= _threshold(d_cp, reject_floor, reject_cap)
        # matching-range-point rule: candidates are the beams within +- win of the point's bearing
        r_q = np.hypot(q[:, 0], q[:, 1])
        f = (np.arctan2(q[:, 1], q[:, 0]) - reference.angle_min) / inc
        if wraps:
            f = np.mod(f, n_beams)
        k = max(1, math.ceil(win / inc))
        cand = np.rint(f).astype(int)[:, None] + np.arange(-k, k + 1)[None, :]
        if wraps:
            cand %= n_beams
            usable = np.ones(cand.shape, dtype=bool)
        else:
            usable = (cand >= 0) & (cand < n_beams)
            cand = np.clip(cand, 0, n_beams - 1)
        rr = np.where(usable, ref_r[cand], np.inf)
        best = np.argmin(np.abs(rr - r_q[:, None]), axis=1)
        j = cand[np.arange(len(q)), best]
        r_mr = rr[np.arange(len(q)), best]
        a_mr = reference.angle_min + inc * j
        dr = np.abs(r_mr - r_q)
        finite = np.isfinite(dr)
        r_fin = np.where(finite, r_mr, 0.0)  # no candidate: inf * cos(a) could be nan
        c_mr = np.column_stack([r_fin * np.cos(a_mr), r_fin * np.sin(a_mr)])
        in_mr = finite & (dr <= _threshold(dr[finite], reject_floor, reject_cap) if finite.any() else finite)
        n_in = int(in_cp.sum())
        if n_in < max(min_inliers, 2) or int(in_mr.sum()) < max(min_inliers, 2):
            break
        rms = float(np.sqrt(np.mean(d_cp[in_cp] ** 2)))
        if rule == "idc":
            theta_mr, _ = rigid_align(pts[in_mr], c_mr[in_mr])
        else:
            theta_mr, _ = rigid_align(pts[in_cp], c_cp[in_cp])
        # translation from the closest-point pairs, solved for the IDC rotation: the optimal t for
        # a fixed rotation is t = cbar - R(theta) pbar (Lu & Milios take the closest-point
        # solution's t, whose own rotation differs slightly; re-solving keeps the pair consistent)
        pbar = pts[in_cp].mean(axis=0)
        cbar = c_cp[in_cp].mean(axis=0)
        co, si = math.cos(theta_mr), math.sin(theta_mr)
        t = cbar - np.array([co * pbar[0] - si * pbar[1], si * pbar[0] + co * pbar[1]])
        new = np.array([t[0], t[1], theta_mr])
        step = new - pose
        step[2] = _wrap(step[2])
        pose = new
        win = max(0.7 * win, 2.0 * inc)
        if math.hypot(step[0], step[1]) < tol_xy and abs(step[2]) < tol_theta:
            converged = True
            break
    pose[2] = _wrap(pose[2])
    if n_in < max(min_inliers, 2):
        return MatchResult(pose, np.eye(3) * 1e6, it, False, rms, n_in)
    return _scan_result(pts, ref_pts, link, tree, pose, sigma, it, converged, rms, reject_floor, reject_cap)


def _scan_result(pts: np.ndarray, ref_pts: np.ndarray, link: np.ndarray, tree, pose: np.ndarray, sigma: float,
                 it: int, converged: bool, rms: float, reject_floor: float, reject_cap: float) -> MatchResult:
    """The :class:`MatchResult` of a scan-to-scan alignment ending at ``pose``, with its covariance.

    Point-to-line information: a pair constrains the motion only along its surface's normal (the
    reference polyline's piece, or the direction to a lone return), so a corridor's bare walls leave
    the along-corridor translation unobserved (counting both coordinates of each pair, as the
    point-to-point alignment does, claimed it known). The variance per pair is the inliers' mean
    squared residual at ``pose`` (noise of both scans and the reference's sampling), at least the
    two scans' noise ``2 sigma^2``. ``tree`` is a KD-tree of ``ref_pts`` (built here if ``None``).
    """
    if tree is None:
        from scipy.spatial import cKDTree

        tree = cKDTree(ref_pts)
    co, si = math.cos(pose[2]), math.sin(pose[2])
    q = np.column_stack([co * pts[:, 0] - si * pts[:, 1] + pose[0], si * pts[:, 0] + co * pts[:, 1] + pose[1]])
    _, i_cp = tree.query(q)
    _, d_cp, nrm = _closest_on_polyline(q, ref_pts, link, i_cp)
    inl = d_cp <= _threshold(d_cp, reject_floor, reject_cap)
    rp = q[inl] - pose[:2]
    n = nrm[inl]
    m = int(inl.sum())
    jac = np.column_stack([n[:, 0], n[:, 1], n[:, 1] * rp[:, 0] - n[:, 0] * rp[:, 1]])
    rms_in = float(np.sqrt(np.mean(d_cp[inl] ** 2))) if m else math.inf
    return MatchResult(pose, _covariance(jac, max(2.0 * sigma**2, rms_in**2)), it, converged, rms, m)


def _idc_kernel():
    """The compiled iterations of :func:`match_scans`, or ``None``."""
    return _compiled("idc")


_BEARINGS: dict[tuple[float, float, int], tuple[np.ndarray, np.ndarray]] = {}


def _bearings(angle_min: float, inc: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of the bearings ``angle_min + inc j`` of a fan (numpy's, as the numpy path
    computes them), cached per fan."""
    key = (angle_min, inc, n)
    out = _BEARINGS.get(key)
    if out is None:
        if len(_BEARINGS) > 64:
            _BEARINGS.clear()
        a = angle_min + inc * np.arange(n)
        out = _BEARINGS[key] = (np.cos(a), np.sin(a))
    return out


def _match_scans_compiled(kernel, reference: Scan, ref_ok: np.ndarray, ref_pts: np.ndarray, pts: np.ndarray,
                          link: np.ndarray, pose: np.ndarray, sigma: float, max_iterations: int, tol_xy: float,
                          tol_theta: float, window: float, reject_floor: float, reject_cap: float, need: int,
                          use_idc: bool) -> MatchResult:
    """:func:`match_scans` (rules ``"idc"``, ``"closest"``) with the iterations compiled."""
    ref_r = np.where(ref_ok, reference.ranges, np.inf)
    m = len(pts)
    inliers = np.zeros(m, dtype=bool)
    qx = np.empty(m)
    qy = np.empty(m)
    px = np.ascontiguousarray(pts[:, 0])
    py = np.ascontiguousarray(pts[:, 1])
    info = np.zeros((3, 3))
    it, converged, rms, n_in, rms_in = kernel(
        px, py, np.ascontiguousarray(ref_pts), link, ref_r, float(reference.angle_min),
        float(reference.angle_increment), reference.full_circle, pose, int(max_iterations), float(tol_xy),
        float(tol_theta), float(window), float(reject_floor), float(reject_cap), int(need), use_idc, inliers, qx, qy,
        *_bearings(float(reference.angle_min), float(reference.angle_increment), len(reference.ranges)), info,
    )
    if n_in < need:
        return MatchResult(pose, np.eye(3) * 1e6, it, False, rms, n_in)
    # the covariance is _scan_result's, the point-to-line one at the final pose: its J^T J and the
    # inliers' RMS come from the kernel (the same pairs; the sums in the kernel's order), the
    # inverse by the adjugate
    return MatchResult(pose, _covariance_from_info(info.tolist(), max(2.0 * sigma**2, rms_in**2)), it, converged,
                       rms, int(np.count_nonzero(inliers)))


def _match_polyline(
    pts: np.ndarray,
    ref_pts: np.ndarray,
    link: np.ndarray,
    tree: object,
    pose: np.ndarray,
    sigma2: float,
    max_iterations: int,
    tol_xy: float,
    tol_theta: float,
    reject_floor: float,
    reject_cap: float,
    need: int,
) -> MatchResult:
    """Point-to-line Gauss-Newton alignment of ``pts`` onto the reference polyline (see match_scans)."""
    x, y, th = (float(v) for v in pose)
    px = pts[:, 0]
    py = pts[:, 1]
    thr = reject_cap
    rms = math.inf
    n_in = 0
    info: list = []
    converged = False
    it = 0
    for it in range(1, max_iterations + 1):
        co, si = math.cos(th), math.sin(th)
        rpx = co * px - si * py
        rpy = si * px + co * py
        q = np.column_stack([rpx + x, rpy + y])
        _, i = tree.query(q)  # type: ignore[attr-defined]
        foot, dist, nrm = _closest_on_polyline(q, ref_pts, link, i)
        w = dist <= thr
        n_in = int(np.count_nonzero(w))
        if n_in < need:
            break
        e = (q[:, 0] - foot[:, 0]) * nrm[:, 0] + (q[:, 1] - foot[:, 1]) * nrm[:, 1]
        jac_t = np.stack([nrm[:, 0], nrm[:, 1], nrm[:, 1] * rpx - nrm[:, 0] * rpy])
        jw = jac_t * w
        info = (jw @ jac_t.T).tolist()
        rms = math.sqrt(float((e * e) @ w) / n_in)
        dx, dy, dth = _solve3(info, (jw @ e).tolist())
        x += dx
        y += dy
        th += dth
        thr = min(max(3.0 * rms, reject_floor), reject_cap)
        if math.hypot(dx, dy) < tol_xy and abs(dth) < tol_theta:
            converged = True
            break
    out = np.array([x, y, _wrap(th)])
    if n_in < need:
        return MatchResult(out, np.eye(3) * 1e6, it, False, rms, n_in)
    return MatchResult(out, _covariance_from_info(info, sigma2), it, converged, rms, n_in)


def _closest_on_polyline(
    q: np.ndarray, ref: np.ndarray, link: np.ndarray, i: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points to ``q`` on the reference polyline pieces next to reference point ``i``.

    ``link[j]`` says that ``ref[j]`` and ``ref[j + 1]`` are joined. For each query the candidates
    are the point ``ref[i]`` and the feet on the linked pieces ``(i - 1, i)`` and ``(i, i + 1)``.

    Returns
    -------
    foot : numpy.ndarray, shape ``(M, 2)``
        Closest candidate (m).
    dist : numpy.ndarray, shape ``(M,)``
        ``|q - foot|`` (m).
    normal : numpy.ndarray, shape ``(M, 2)``
        Unit normal of the chosen piece, or the direction ``foot -> q`` for a lone point.
    """
    last = len(ref) - 1
    best = ref[i]
    gap = q - best
    best_d2 = gap[:, 0] ** 2 + gap[:, 1] ** 2
    gl = np.sqrt(best_d2)
    safe = np.where(gl > 0.0, gl, 1.0)
    normal = np.where((gl > 0.0)[:, None], gap / safe[:, None], np.array([1.0, 0.0]))
    for lo in (i - 1, i):
        ok = (lo >= 0) & (lo < last)
        lo_c = np.clip(lo, 0, max(last - 1, 0))
        ok &= link[lo_c] if len(link) else False
        a = ref[lo_c]
        b = ref[np.minimum(lo_c + 1, last)]
        ab = b - a
        len2 = np.maximum(ab[:, 0] ** 2 + ab[:, 1] ** 2, 1e-18)
        s = np.clip(((q - a) * ab).sum(axis=1) / len2, 0.0, 1.0)
        foot = a + s[:, None] * ab
        g = q - foot
        d2 = g[:, 0] ** 2 + g[:, 1] ** 2
        better = ok & (d2 < best_d2)
        best = np.where(better[:, None], foot, best)
        best_d2 = np.where(better, d2, best_d2)
        piece_n = np.column_stack([-ab[:, 1], ab[:, 0]]) / np.sqrt(len2)[:, None]
        normal = np.where(better[:, None], piece_n, normal)
    return best, np.sqrt(best_d2), normal
