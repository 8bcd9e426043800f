"""The 2-D world of the simulated rover: obstacles, sites, legs with corridors, and ray casting.

Geometry
--------
Obstacles are straight line segments ``P0 -> P1`` (polygons are closed chains of segments). They are
stored as one ``(N, 4)`` array ``[x0, y0, x1, y1]`` (m) together with precomputed direction vectors
``d = P1 - P0``, lengths and unit normals so that every query is a handful of vectorised numpy
operations (the LADAR casts a fan of beams against all of them at 5 Hz).

A *route* is a set of *legs* between named *sites*. Every leg carries a corridor half-width ``w``
(m): the error bound the mission requires while the rover drives it. The deviation of a point ``p``
from a leg ``A -> B`` is its Euclidean distance to the segment::

    s = clip(((p - A) . (B - A)) / |B - A|^2, 0, 1),      dev(p) = |p - (A + s (B - A))|

and the rover is inside the corridor while ``dev(p) <= w``.

Factories
---------
:func:`paper_world` builds the route of Braman, Murray & Wagner (Section V.A): start ``(0, 0)``,
checkpoint ``c1 = (6, 0)``, then either ``p1 = (6, 4)`` down a tighter corridor or ``p2 = (6, -4)``
down a wider one. :func:`world_from_route` builds any route from sites and legs and furnishes it
with walls and pillars (outside every corridor) so that a range sensor sees structure everywhere.
:func:`room_world` is the world of a mission that drives nowhere: a walled room with pillars
around one site (the rover still localises against it).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

_EDGE = 1e-9  # beams (in units of the increment) by which a wedge is widened at its edges
_RAYCAST: list = []  # [kernel or None], loaded on first use


def _raycast_kernel():
    """The compiled ray fan (:mod:`gnc.runtime._raycast_numba`), or ``None`` without numba.

    Only once numba is imported (by the filter bank's kernels, or the caller): the numpy fan gives
    the same ranges, and a flight that does not use numba otherwise should not pay its loading.
    """
    if not _RAYCAST and "numba" not in sys.modules:
        return None
    if not _RAYCAST:
        try:
            from gnc.runtime._raycast_numba import cast_fan
        except ImportError:
            cast_fan = None
        _RAYCAST.append(cast_fan)
    return _RAYCAST[0]

if TYPE_CHECKING:
    from gnc.runtime.scanmatch import MapModel

__all__ = [
    "Leg",
    "Site",
    "World",
    "paper_world",
    "polygon_segments",
    "room_world",
    "world_from_route",
]


@dataclass(frozen=True, slots=True)
class Site:
    """A named point of the route.

    Attributes
    ----------
    name : str
        The site's name, e.g. ``"c1"``.
    x, y : float
        Position in the world frame (m).
    """

    name: str
    x: float
    y: float

    @property
    def point(self) -> np.ndarray:
        """``[x, y]`` (m), shape ``(2,)``."""
        return np.array([self.x, self.y])


@dataclass(frozen=True, slots=True)
class Leg:
    """A straight leg ``start -> end`` of the route with its corridor.

    Attributes
    ----------
    start, end : Site
        The leg's end points; they must differ.
    half_width : float
        Corridor half-width ``w`` (m): the largest allowed deviation from the leg.
    """

    start: Site
    end: Site
    half_width: float

    def __post_init__(self) -> None:
        if not self.half_width > 0.0:
            raise ValueError(f"half_width must be > 0 m, got {self.half_width!r}")
        if self.start.x == self.end.x and self.start.y == self.end.y:
            raise ValueError(f"leg {self.start.name} -> {self.end.name} has zero length")

    @property
    def name(self) -> str:
        """``"start->end"``, e.g. ``"c1->p1"``."""
        return f"{self.start.name}->{self.end.name}"

    @property
    def length(self) -> float:
        """``|B - A|`` (m)."""
        return math.hypot(self.end.x - self.start.x, self.end.y - self.start.y)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector ``(B - A) / |B - A|``, shape ``(2,)``."""
        return (self.end.point - self.start.point) / self.length

    @property
    def heading(self) -> float:
        """Heading of the leg, ``atan2(By - Ay, Bx - Ax)`` (rad)."""
        return math.atan2(self.end.y - self.start.y, self.end.x - self.start.x)

    def progress(self, p: np.ndarray) -> np.ndarray | float:
        """Along-track fraction ``s = ((p - A) . (B - A)) / |B - A|^2``, unclipped (1).

        Parameters
        ----------
        p : array_like, shape ``(..., 2)``
            Point(s) in the world frame (m).
        """
        p = np.asarray(p, dtype=float)
        ab = self.end.point - self.start.point
        s = ((p - self.start.point) @ ab) / float(ab @ ab)
        return float(s) if np.ndim(s) == 0 else s

    def cross_track(self, p: np.ndarray) -> np.ndarray | float:
        """Signed lateral offset from the leg's line, positive to the left of ``A -> B`` (m).

        ``e = u x (p - A) = ux (py - Ay) - uy (px - Ax)`` with ``u`` the unit direction.
        """
        p = np.asarray(p, dtype=float)
        u = self.direction
        rel = p - self.start.point
        e = u[0] * rel[..., 1] - u[1] * rel[..., 0]
        return float(e) if np.ndim(e) == 0 else e

    def deviation(self, p: np.ndarray) -> np.ndarray | float:
        """Distance from the leg's segment, ``dev(p) = |p - (A + clip(s, 0, 1)(B - A))|`` (m).

        Parameters
        ----------
        p : array_like, shape ``(..., 2)``
            Point(s) in the world frame (m).
        """
        p = np.asarray(p, dtype=float)
        ab = self.end.point - self.start.point
        s = np.clip(((p - self.start.point) @ ab) / float(ab @ ab), 0.0, 1.0)
        foot = self.start.point + np.multiply.outer(s, ab)
        dev = np.linalg.norm(p - foot, axis=-1)
        return float(dev) if np.ndim(dev) == 0 else dev

    def in_corridor(self, p: np.ndarray) -> np.ndarray | bool:
        """``dev(p) <= half_width``."""
        inside = np.asarray(self.deviation(p)) <= self.half_width
        return bool(inside) if inside.ndim == 0 else inside


def polygon_segments(vertices: Sequence[tuple[float, float]], *, closed: bool = True) -> np.ndarray:
    """Segments ``[x0, y0, x1, y1]`` (m) of a polygon or polyline.

    Parameters
    ----------
    vertices : sequence of (x, y)
        At least two vertices (m).
    closed : bool
        Join the last vertex back to the first (a polygon) when true.

    Returns
    -------
    numpy.ndarray, shape ``(K, 4)``
    """
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 2:
        raise ValueError(f"vertices must be a sequence of >= 2 (x, y) pairs, got shape {v.shape}")
    ends = np.roll(v, -1, axis=0) if closed else v[1:]
    starts = v if closed else v[:-1]
    return np.hstack([starts, ends])


@dataclass(frozen=True, slots=True, eq=False)
class World:
    """Obstacles, sites and legs.

    Attributes
    ----------
    segments : numpy.ndarray, shape ``(N, 4)``
        Obstacle segments ``[x0, y0, x1, y1]`` (m); zero-length segments are rejected.
    sites : Mapping[str, Site]
        The route's sites by name.
    legs : tuple[Leg, ...]
        The route's legs (a route may branch: the paper's has ``c1->p1`` and ``c1->p2``).
    p0, d, lengths, normals : numpy.ndarray
        Derived (not init arguments): segment start points ``(N, 2)``, direction vectors
        ``d = P1 - P0`` ``(N, 2)``, lengths ``|d|`` ``(N,)`` and unit normals
        ``n = (-dy, dx) / |d|`` ``(N, 2)``.
    """

    segments: np.ndarray
    sites: Mapping[str, Site] = field(default_factory=dict)
    legs: tuple[Leg, ...] = ()
    p0: np.ndarray = field(init=False, repr=False)
    d: np.ndarray = field(init=False, repr=False)
    lengths: np.ndarray = field(init=False, repr=False)
    normals: np.ndarray = field(init=False, repr=False)
    _cache: dict = field(init=False, repr=False, default_factory=dict)
    _cends: np.ndarray = field(init=False, repr=False)
    _cd: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        seg = np.array(self.segments, dtype=float).reshape(-1, 4)
        d = seg[:, 2:] - seg[:, :2]
        lengths = np.hypot(d[:, 0], d[:, 1])
        if np.any(lengths <= 0.0):
            raise ValueError("segments: zero-length obstacle segment")
        seg.setflags(write=False)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "p0", seg[:, :2])
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "normals", np.column_stack([-d[:, 1], d[:, 0]]) / lengths[:, None])
        # complex forms for cast_fan: [P0; P1] and d
        object.__setattr__(self, "_cends", np.concatenate([seg[:, 0] + 1j * seg[:, 1], seg[:, 2] + 1j * seg[:, 3]]))
        object.__setattr__(self, "_cd", d[:, 0] + 1j * d[:, 1])
        object.__setattr__(self, "sites", dict(self.sites))
        object.__setattr__(self, "legs", tuple(self.legs))

    def map_model(self, resolution: float = 0.02) -> MapModel:
        """The obstacles prepared for scan matching (built once per world and resolution, then cached).

        Parameters
        ----------
        resolution : float
            Lookup-grid cell size (m).
        """
        from gnc.runtime.scanmatch import MapModel

        key = ("map_model", float(resolution))
        model = self._cache.get(key)
        if model is None:
            model = MapModel(self.segments, resolution=resolution)
            self._cache[key] = model
        return model

    def leg(self, start: str, end: str) -> Leg:
        """The leg from site ``start`` to site ``end``.

        Raises
        ------
        KeyError
            When the route has no such leg (the message lists the legs it has).
        """
        for leg in self.legs:
            if leg.start.name == start and leg.end.name == end:
                return leg
        raise KeyError(f"no leg {start}->{end}; legs are {[leg.name for leg in self.legs]}")

    def cast_rays(self, origin: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Ranges from ``origin`` along world-frame ``angles`` to the nearest obstacle (m).

        Each beam ``o + r u`` (``u = (cos a, sin a)``, ``r >= 0``) is intersected with each segment
        ``P0 + s d`` (``0 <= s <= 1``). With ``w = P0 - o`` and ``a x b = ax by - ay bx``::

            den = u x d,    r = (w x d) / den,    s = (w x u) / den

        and the beam's range is the smallest ``r`` over segments with ``den != 0``, ``r >= 0`` and
        ``0 <= s <= 1``; beams that hit nothing within ``max_range`` return ``inf``. Cost is
        ``O(beams x segments)`` in a few vectorised operations.

        Parameters
        ----------
        origin : array_like, shape ``(2,)``
            Sensor position (m).
        angles : array_like, shape ``(B,)``
            Beam directions in the world frame (rad).
        max_range : float
            Largest range the sensor reports (m).

        Returns
        -------
        numpy.ndarray, shape ``(B,)``
            Range per beam (m), ``inf`` for no return.
        """
        angles = np.asarray(angles, dtype=float)
        ux = np.cos(angles)[:, None]
        uy = np.sin(angles)[:, None]
        if len(self.segments) == 0:
            return np.full(angles.shape, np.inf)
        wx = self.p0[:, 0] - origin[0]
        wy = self.p0[:, 1] - origin[1]
        dx = self.d[:, 0]
        dy = self.d[:, 1]
        den = ux * dy - uy * dx
        w_cross_d = wx * dy - wy * dx
        w_cross_u = wx * uy - wy * ux
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / den
            r = w_cross_d * inv
            s = w_cross_u * inv
        hit = (r >= 0.0) & (s >= 0.0) & (s <= 1.0) & (r <= max_range)
        ranges = np.where(hit, r, np.inf).min(axis=1)
        return ranges

    def cast_fan(
        self, origin: np.ndarray, angle_min: float, angle_increment: float, beams: int, max_range: float
    ) -> np.ndarray:
        """Ranges along a regular fan of beams ``a_j = angle_min + j angle_increment`` (world frame).

        The same answer as :meth:`cast_rays` (up to rounding at segment end points), computed
        sparsely: a segment not through ``origin`` subtends a wedge of less than ``pi``, bounded by
        the bearings of its end points, and only the beams inside its wedge can hit it. So each
        segment is paired with the beam indices in its wedge
        (``ceil((lo - angle_min) / inc) .. floor((lo + span - angle_min) / inc)``, wrapped for a
        full circle), the range is ``r = (w x d) / (u x d)`` for the pairs only, and
        ``fmin.at`` reduces them per beam. That is ``O(pairs)`` instead of ``O(beams x segments)``:
        ~25 us instead of ~90 us for 90 beams in the paper's world. With numba installed the same
        algorithm runs compiled (:mod:`gnc.runtime._raycast_numba`, ~6x faster again; the numpy
        path is :meth:`_cast_fan_numpy`, and the two agree exactly, tested).

        Parameters
        ----------
        origin : array_like, shape ``(2,)``
            Sensor position (m).
        angle_min : float
            World-frame bearing of beam 0 (rad).
        angle_increment : float
            Bearing step (rad), ``> 0``.
        beams : int
            Number of beams ``B``.
        max_range : float
            Largest range (m).

        Returns
        -------
        numpy.ndarray, shape ``(B,)``
            Range per beam (m), ``inf`` for no return within ``max_range``.
        """
        if len(self.segments) and _raycast_kernel() is not None:
            return _RAYCAST[0](float(origin[0]), float(origin[1]), float(angle_min), float(angle_increment), int(beams),
                               float(max_range), np.ascontiguousarray(self.segments, dtype=float), _EDGE)
        return self._cast_fan_numpy(origin, angle_min, angle_increment, beams, max_range)

    def warm_up(self) -> None:
        """Load the compiled ray fan now (numba reads it from its cache at the first call), so that
        it does not land inside a timed flight loop."""
        if len(self.segments):
            self.cast_fan((0.0, 0.0), 0.0, 0.5, 4, 1.0)

    def _cast_fan_numpy(
        self, origin: np.ndarray, angle_min: float, angle_increment: float, beams: int, max_range: float
    ) -> np.ndarray:
        """:meth:`cast_fan` in numpy (without numba; the compiled kernel's reference)."""
        ranges = np.full(beams, np.inf)
        if len(self.segments) == 0:
            return ranges
        full = abs(angle_increment * beams - math.tau) < 1e-9
        n_seg = len(self.segments)
        # end points as complex numbers relative to the origin: one arctan2 (np.angle) for both ends
        ends = self._cends - complex(float(origin[0]), float(origin[1]))
        bearings = np.angle(ends)
        a0 = bearings[:n_seg]
        a1 = bearings[n_seg:]
        span = np.remainder(a1 - a0 + math.pi, math.tau) - math.pi
        lo = np.where(span < 0.0, a1, a0)
        span = np.abs(span)
        inv = 1.0 / angle_increment
        seg_ids = np.arange(len(lo))
        if full:
            f = np.remainder(lo - angle_min, math.tau) * inv
        else:
            # bearings relative to the fan's centre, in (-pi, pi]; a wedge that runs past +pi
            # (behind the fan) may come back in on the other side: add it again shifted by -2 pi
            half = 0.5 * angle_increment * (beams - 1)
            rel = np.remainder(lo - (angle_min + half) + math.pi, math.tau) - math.pi
            back = rel + span > math.pi
            if back.any():
                rel = np.concatenate([rel, rel[back] - math.tau])
                span = np.concatenate([span, span[back]])
                seg_ids = np.concatenate([seg_ids, seg_ids[back]])
            f = (rel + half) * inv
        # A beam through an end point lies on the wedge's edge, where rounding can put it either
        # side: widen the wedge by a hair and let the segment test below decide.
        j0 = np.ceil(f - _EDGE).astype(np.intp)
        count = np.floor(f + span * inv + _EDGE).astype(np.intp) - j0 + 1
        np.maximum(count, 0, out=count)
        total = int(count.sum())
        if total == 0:
            return ranges
        seg = np.repeat(seg_ids, count)
        j = np.arange(total) - np.repeat(np.cumsum(count) - count - j0, count)
        if full:
            j %= beams
        else:
            keep = (j >= 0) & (j < beams)
            seg = seg[keep]
            j = j[keep]
        # u = exp(i a_j); with w = P0 - o and a x b = Im(conj(a) b): r = (w x d) / (u x d)
        u = np.exp(1j * (angle_min + angle_increment * j))
        w_cross_d = (ends[:n_seg].conjugate() * self._cd).imag
        w_seg = ends[:n_seg].take(seg)
        with np.errstate(divide="ignore", invalid="ignore"):
            u_cross_d = (u.conjugate() * self._cd.take(seg)).imag
            r = w_cross_d.take(seg) / u_cross_d
            along = (w_seg.conjugate() * u).imag / u_cross_d  # where on the segment: 0..1
        # r < 0 or nan only for a degenerate wedge (a segment collinear with the origin); a beam
        # admitted by the widened wedge must still cross the segment itself
        r[~((r >= 0.0) & (along >= -1e-12) & (along <= 1.0 + 1e-12))] = np.inf
        np.fmin.at(ranges, j, r)
        ranges[ranges > max_range] = np.inf
        return ranges

    def clearance(self, p: np.ndarray) -> np.ndarray | float:
        """Distance from point(s) ``p`` (m, shape ``(..., 2)``) to the nearest obstacle segment (m)."""
        p = np.asarray(p, dtype=float)
        flat = p.reshape(-1, 2)
        rel = flat[:, None, :] - self.p0[None, :, :]
        s = np.clip((rel * self.d[None]).sum(-1) / self.lengths[None] ** 2, 0.0, 1.0)
        gap = rel - s[..., None] * self.d[None]
        dist = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1).reshape(p.shape[:-1])
        return float(dist) if dist.ndim == 0 else dist


def _keepout_distance(points: np.ndarray, legs: Iterable[Leg], margin: float) -> np.ndarray:
    """How far ``points`` are outside every leg's corridor inflated by ``margin`` (m, < 0 inside)."""
    out = np.full(len(points), np.inf)
    for leg in legs:
        out = np.minimum(out, np.asarray(leg.deviation(points)) - (leg.half_width + margin))
    return out


def _clip_polyline(a: np.ndarray, b: np.ndarray, legs: Sequence[Leg], margin: float, step: float) -> list:
    """Pieces of segment ``a -> b`` that stay outside every inflated corridor.

    The segment is cut into pieces of about ``step`` (m); a piece survives when both its ends and its
    midpoint are clear. Sampling is enough here: pieces are short compared with the margins.
    """
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
    t = np.linspace(0.0, 1.0, 2 * n + 1)
    pts = a + np.outer(t, b - a)
    clear = _keepout_distance(pts, legs, margin) > 0.0
    pieces: list[np.ndarray] = []
    run_start: int | None = None
    for k in range(n):
        ok = clear[2 * k] and clear[2 * k + 1] and clear[2 * k + 2]
        if ok and run_start is None:
            run_start = k
        if (not ok or k == n - 1) and run_start is not None:
            end = k + 1 if ok else k
            if end > run_start:
                pieces.append(np.concatenate([pts[2 * run_start], pts[2 * end]]))
            run_start = None
    return pieces


def world_from_route(
    sites: Mapping[str, tuple[float, float]] | Sequence[Site],
    legs: Sequence[tuple[str, str, float]],
    *,
    wall_clearance: float = 1.0,
    pillar_offset: float = 0.45,
    pillar_size: float = 0.2,
    pillar_spacing: tuple[float, ...] = (1.1, 1.6, 1.3),
    extra_segments: np.ndarray | None = None,
) -> World:
    """Build a world for any route: walls along every leg and pillars between leg and wall.

    Along each leg, walls run parallel on both sides at ``half_width + wall_clearance`` from the
    centre line (extended by the same amount past a terminal site, one used by a single leg) and end
    walls close the terminal sites; junction sites stay open; square
    pillars of side ``pillar_size`` stand at ``half_width + pillar_offset`` with irregular spacing
    (cycling through ``pillar_spacing``) so that scan matching is constrained along the leg too (a
    plain corridor leaves the along-track direction unobservable). Every piece of obstacle that would
    come within ``half_width + pillar_offset / 2`` of *any* leg is cut away, so junctions stay open.

    Legs over the same pair of sites (``A -> B`` and ``B -> A``: an out-and-back mission, often with
    a wider corridor home) are one *stretch*, furnished once at the wider half-width, and a site is
    a junction only when several stretches meet there. (Furnishing each leg let the wider one cut
    away the narrower one's pillars, and made both end sites junctions without end walls.) The
    legs of the returned world keep their own half-widths.

    Parameters
    ----------
    sites : mapping name -> (x, y), or sequence of Site
        The route's sites (m).
    legs : sequence of (start, end, half_width)
        Legs by site name, each with its corridor half-width (m).
    wall_clearance : float
        Gap between corridor edge and wall (m).
    pillar_offset : float
        Gap between corridor edge and the near face of a pillar (m).
    pillar_size : float
        Side of a square pillar (m).
    pillar_spacing : tuple of float
        Successive distances between pillars along a leg (m).
    extra_segments : numpy.ndarray, shape ``(K, 4)``, optional
        Additional obstacles (m), used as given.

    Returns
    -------
    World
    """
    if isinstance(sites, Mapping):
        site_map = {name: Site(name, float(x), float(y)) for name, (x, y) in sites.items()}
    else:
        site_map = {s.name: s for s in sites}
    leg_objs = []
    for start, end, half_width in legs:
        for name in (start, end):
            if name not in site_map:
                raise KeyError(f"leg {start}->{end}: unknown site {name!r}; sites are {sorted(site_map)}")
        leg_objs.append(Leg(site_map[start], site_map[end], float(half_width)))
    if not leg_objs:
        raise ValueError("legs: a route needs at least one leg")
    margin = 0.5 * pillar_offset
    # Furnish each stretch of ground once: legs A->B and B->A (an out-and-back mission) are one
    # corridor, as wide as the wider of them. Furnishing both would let the wider one cut away the
    # narrower one's pillars and walls, and would count both end sites as junctions, leaving a
    # featureless tube open at both ends (along-track unobservable for the scan matcher).
    stretches: dict[frozenset[str], Leg] = {}
    for leg in leg_objs:
        key = frozenset((leg.start.name, leg.end.name))
        other = stretches.get(key)
        if other is None or leg.half_width > other.half_width:
            stretches[key] = leg if other is None else Leg(other.start, other.end, leg.half_width)
    # a site shared by several stretches is a junction: walls stop there and no end wall closes it
    uses: dict[str, int] = {}
    for key in stretches:
        for name in key:
            uses[name] = uses.get(name, 0) + 1
    pieces: list[np.ndarray] = []
    for leg in stretches.values():
        a, b, u = leg.start.point, leg.end.point, leg.direction
        nrm = np.array([-u[1], u[0]])
        off = leg.half_width + wall_clearance
        a_terminal, b_terminal = uses[leg.start.name] == 1, uses[leg.end.name] == 1
        a_ext = a - off * u if a_terminal else a
        b_ext = b + off * u if b_terminal else b
        for side in (1.0, -1.0):
            pieces += _clip_polyline(a_ext + side * off * nrm, b_ext + side * off * nrm, leg_objs, margin, 0.1)
        for cap_centre, terminal in ((a_ext, a_terminal), (b_ext, b_terminal)):
            if terminal:
                pieces += _clip_polyline(cap_centre + off * nrm, cap_centre - off * nrm, leg_objs, margin, 0.1)
        # pillars: along both sides, staggered so that the two sides do not mirror each other
        for side, phase in ((1.0, 0.35), (-1.0, 0.9)):
            along, k = phase, 0
            while along <= leg.length:
                centre = a + along * u + side * (leg.half_width + pillar_offset + 0.5 * pillar_size) * nrm
                h = 0.5 * pillar_size
                corners = [centre + h * (sx * u + sy * nrm) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
                sq = polygon_segments([tuple(c) for c in corners])
                if np.all(_keepout_distance(sq[:, :2], leg_objs, margin) > 0.0):
                    pieces += list(sq)
                along += pillar_spacing[k % len(pillar_spacing)]
                k += 1
    segs = np.array(pieces, dtype=float).reshape(-1, 4)
    if extra_segments is not None:
        segs = np.vstack([segs, np.asarray(extra_segments, dtype=float).reshape(-1, 4)])
    return World(segs, site_map, tuple(leg_objs))


def room_world(
    site: Site,
    *,
    half_size: float = 3.0,
    pillar_size: float = 0.2,
    pillars: tuple[tuple[float, float], ...] = ((1.3, 0.6), (-0.9, 1.5), (-1.6, -0.7), (0.4, -1.7), (2.1, -1.2)),
) -> World:
    """A square room of side ``2 half_size`` centred on ``site``, with square pillars, and no leg.

    The world of a mission that never drives (its position goals are only regions or ``on route``,
    or it has none): the LADAR still needs structure to match. The walls alone would leave the
    pose observable but symmetric; the pillars, at irregular offsets from the centre (m), break the
    symmetry and keep every match well conditioned. They stand more than 1 m from the centre,
    clear of a rover that holds its position there.

    Parameters
    ----------
    site : Site
        The room's centre (the rover's initial position).
    half_size : float
        Distance from the centre to each wall (m); must exceed every pillar's reach.
    pillar_size : float
        Side of a square pillar (m).
    pillars : tuple of (float, float)
        Pillar centres relative to ``site`` (m).

    Returns
    -------
    World
        With ``sites = {site.name: site}`` and no legs.
    """
    reach = max((max(abs(dx), abs(dy)) for dx, dy in pillars), default=0.0) + pillar_size
    if not half_size > reach:
        raise ValueError(f"half_size must exceed the pillars' reach {reach:g} m, got {half_size!r}")
    cx, cy, r, h = site.x, site.y, float(half_size), 0.5 * pillar_size
    pieces = [polygon_segments([(cx - r, cy - r), (cx + r, cy - r), (cx + r, cy + r), (cx - r, cy + r)])]
    for dx, dy in pillars:
        px, py = cx + dx, cy + dy
        pieces.append(polygon_segments([(px - h, py - h), (px + h, py - h), (px + h, py + h), (px - h, py + h)]))
    return World(np.vstack(pieces), {site.name: site})


def paper_world(
    *,
    to_c1_half_width: float = 0.5,
    to_p1_half_width: float = 0.3,
    to_p2_half_width: float = 0.6,
) -> World:
    """The route of the paper's Section V.A with obstacles around it.

    Sites ``start = (0, 0)``, ``c1 = (6, 0)``, ``p1 = (6, 4)``, ``p2 = (6, -4)`` (m); legs
    ``start->c1``, ``c1->p1`` (the tighter corridor, for the more desirable point) and ``c1->p2`` (the
    wider one, reachable with degraded sensing). The paper gives no numbers for the error bounds; the
    defaults are 0.5 m, 0.3 m and 0.6 m.

    Returns
    -------
    World
    """
    return world_from_route(
        {"start": (0.0, 0.0), "c1": (6.0, 0.0), "p1": (6.0, 4.0), "p2": (6.0, -4.0)},
        [("start", "c1", to_c1_half_width), ("c1", "p1", to_p1_half_width), ("c1", "p2", to_p2_half_width)],
    )
