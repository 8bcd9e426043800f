"""World geometry: legs and corridors, ray casting against hand-computed geometry, route factories."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from gnc.runtime.world import Leg, Site, World, paper_world, polygon_segments, world_from_route


def test_leg_deviation_progress_and_cross_track_by_hand():
    leg = Leg(Site("a", 0.0, 0.0), Site("b", 6.0, 0.0), 0.5)
    pts = np.array([[3.0, 0.4], [-1.0, 0.0], [7.0, 1.0], [2.0, -0.6]])
    np.testing.assert_allclose(leg.deviation(pts), [0.4, 1.0, math.sqrt(2.0), 0.6])
    np.testing.assert_allclose(leg.progress(pts), [0.5, -1.0 / 6.0, 7.0 / 6.0, 1.0 / 3.0])
    np.testing.assert_allclose(leg.cross_track(pts), [0.4, 0.0, 1.0, -0.6])
    assert leg.in_corridor([3.0, 0.4]) is True
    assert leg.in_corridor([2.0, -0.6]) is False
    assert leg.name == "a->b" and leg.length == 6.0 and leg.heading == 0.0


def test_leg_rejects_bad_input():
    with pytest.raises(ValueError, match="half_width"):
        Leg(Site("a", 0, 0), Site("b", 1, 0), 0.0)
    with pytest.raises(ValueError, match="zero length"):
        Leg(Site("a", 1, 1), Site("b", 1, 1), 0.3)


def test_ray_cast_single_wall_by_hand():
    # wall x = 2 for y in [-1, 1]
    w = World(np.array([[2.0, -1.0, 2.0, 1.0]]))
    a_edge = math.atan2(1.0, 2.0)
    angles = np.array([0.0, math.atan2(0.5, 2.0), a_edge - 1e-9, a_edge + 1e-6, math.pi / 4, math.pi, -a_edge + 1e-9])
    r = w.cast_rays(np.array([0.0, 0.0]), angles, 10.0)
    expected = [2.0, math.hypot(2.0, 0.5), math.sqrt(5.0), np.inf, np.inf, np.inf, math.sqrt(5.0)]
    np.testing.assert_allclose(r, expected, rtol=1e-6)
    # out of range
    assert np.isinf(w.cast_rays(np.array([0.0, 0.0]), np.array([0.0]), 1.5))[0]


def test_ray_cast_inside_square_room_by_hand():
    w = World(polygon_segments([(-1, -2), (3, -2), (3, 2), (-1, 2)]))
    origin = np.array([0.0, 0.0])
    angles = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2, math.atan2(2, 3), math.pi / 4])
    r = w.cast_rays(origin, angles, 10.0)
    np.testing.assert_allclose(r, [3.0, 2.0, 1.0, 2.0, math.hypot(3, 2), 2.0 * math.sqrt(2.0)])
    # the nearest obstacle wins: a pillar in front of the east wall
    w2 = World(np.vstack([w.segments, polygon_segments([(1.0, -0.1), (1.2, -0.1), (1.2, 0.1), (1.0, 0.1)])]))
    assert w2.cast_rays(origin, np.array([0.0]), 10.0)[0] == pytest.approx(1.0)
    assert w2.clearance(origin) == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-1.0, 7.5),
    y=st.floats(-5.0, 5.0),
    heading=st.floats(-4.0, 4.0),
    fov_deg=st.sampled_from([360.0, 270.0, 180.0, 30.0]),
    beams=st.integers(5, 120),
)
def test_sparse_fan_equals_dense_cast(x, y, heading, fov_deg, beams):
    w = paper_world()
    assume(w.clearance(np.array([x, y])) > 1e-6)  # a sensor on an obstacle is degenerate
    fov = math.radians(fov_deg)
    if fov_deg == 360.0:
        inc, amin = fov / beams, heading - math.pi
    else:
        inc, amin = fov / (beams - 1), heading - fov / 2
    dense = w.cast_rays(np.array([x, y]), amin + inc * np.arange(beams), 8.0)
    fan = w.cast_fan((x, y), amin, inc, beams, 8.0)
    # a beam grazing a segment end point may round either way; every other beam must agree
    same = np.isclose(fan, dense, rtol=1e-9, atol=1e-9) | (np.isinf(fan) & np.isinf(dense))
    ends = np.concatenate([w.p0, w.p0 + w.d])
    for k in np.flatnonzero(~same):
        a = amin + inc * k
        rel = ends - np.array([x, y])
        ahead = rel @ np.array([math.cos(a), math.sin(a)]) > 0
        off_line = np.abs(rel[:, 0] * math.sin(a) - rel[:, 1] * math.cos(a))
        assert np.any(ahead & (off_line < 1e-9)), f"beam {k} disagrees without grazing an end point"


def test_paper_world_route_and_clear_corridors():
    w = paper_world()
    assert {n: (s.x, s.y) for n, s in w.sites.items()} == {
        "start": (0.0, 0.0),
        "c1": (6.0, 0.0),
        "p1": (6.0, 4.0),
        "p2": (6.0, -4.0),
    }
    assert w.leg("c1", "p1").half_width < w.leg("start", "c1").half_width < w.leg("c1", "p2").half_width
    for leg in w.legs:
        s = np.linspace(0.0, 1.0, 60)
        centre = leg.start.point + np.outer(s, leg.end.point - leg.start.point)
        nrm = np.array([-leg.direction[1], leg.direction[0]])
        for side in (-1.0, 1.0):
            edge = centre + side * leg.half_width * nrm
            assert np.all(w.clearance(edge) > 0.1), leg.name
    with pytest.raises(KeyError, match="no leg p1->c1"):
        w.leg("p1", "c1")


def test_paper_world_gives_returns_everywhere_along_the_route():
    w = paper_world()
    beams = 90
    for leg in w.legs:
        for s in np.linspace(0.0, 1.0, 25):
            p = leg.start.point + s * (leg.end.point - leg.start.point)
            r = w.cast_fan(p, -math.pi, 2 * math.pi / beams, beams, 10.0)
            assert np.count_nonzero(np.isfinite(r)) >= 60, (leg.name, s)


def test_world_from_route_generic_and_errors():
    w = world_from_route(
        {"a": (0, 0), "b": (5, 0), "c": (5, 5), "d": (0, 5)}, [("a", "b", 0.4), ("b", "c", 0.3), ("c", "d", 0.5)]
    )
    assert [leg.name for leg in w.legs] == ["a->b", "b->c", "c->d"]
    assert len(w.segments) > 20
    for leg in w.legs:
        pts = leg.start.point + np.outer(np.linspace(0, 1, 40), leg.end.point - leg.start.point)
        assert np.all(w.clearance(pts) > leg.half_width)
    with pytest.raises(KeyError, match="unknown site 'z'"):
        world_from_route({"a": (0, 0)}, [("a", "z", 0.3)])
    with pytest.raises(ValueError, match="at least one leg"):
        world_from_route({"a": (0, 0)}, [])
    with pytest.raises(ValueError, match="zero-length"):
        World(np.array([[1.0, 1.0, 1.0, 1.0]]))


def test_polygon_segments_closed_and_open():
    sq = polygon_segments([(0, 0), (1, 0), (1, 1)])
    np.testing.assert_array_equal(sq, [[0, 0, 1, 0], [1, 0, 1, 1], [1, 1, 0, 0]])
    np.testing.assert_array_equal(
        polygon_segments([(0, 0), (1, 0), (1, 1)], closed=False), [[0, 0, 1, 0], [1, 0, 1, 1]]
    )
    with pytest.raises(ValueError, match="vertices"):
        polygon_segments([(0, 0)])


def test_map_model_is_cached_per_world():
    w = paper_world()
    assert w.map_model() is w.map_model()


@pytest.mark.parametrize(
    "sites, legs",
    [
        ({"a": (0, 0), "b": (4, 4), "c": (8, 2)}, [("a", "b", 0.4), ("b", "c", 0.3)]),  # oblique legs
        ({"a": (0, 0), "b": (5, 0), "c": (0, 0.01)}, [("a", "b", 0.4), ("b", "c", 0.4)]),  # U-turn
        ({"o": (0, 0), "n": (0, 5), "e": (5, 0), "s": (0, -5)}, [("o", "n", 0.3), ("o", "e", 0.3), ("o", "s", 0.5)]),
    ],
)
def test_generic_routes_have_clear_corridors_and_structure(sites, legs):
    w = world_from_route(sites, legs)
    for leg in w.legs:
        for s in np.linspace(0.0, 1.0, 12):
            p = leg.start.point + s * (leg.end.point - leg.start.point)
            assert w.clearance(p) > leg.half_width + 0.1
            r = w.cast_fan(p, leg.heading - math.pi, 2 * math.pi / 90, 90, 10.0)
            assert np.count_nonzero(np.isfinite(r)) >= 40


def test_compiled_ray_fan_agrees_with_numpy():
    pytest.importorskip("numba")
    w = paper_world()
    rng = np.random.default_rng(3)
    for _ in range(300):
        o = rng.uniform([-1.0, -5.0], [7.0, 5.0])
        th = float(rng.uniform(-math.pi, math.pi))
        for beams, fov in ((90, 2 * math.pi), (31, 2.0)):
            full = fov == 2 * math.pi
            inc = fov / beams if full else fov / (beams - 1)
            amin = (-math.pi if full else -0.5 * fov) + th
            np.testing.assert_allclose(w.cast_fan(o, amin, inc, beams, 10.0),
                                       w._cast_fan_numpy(o, amin, inc, beams, 10.0), rtol=1e-9, atol=1e-12)
