"""The explorer's numeric kernels against slow references and hand-worked cases.

Occupancy mapping (III-B) against its beam-by-beam reference; Allen's interval relations
(III-A's similarity test) on each of the 13 relations and on random pairs; the skeleton's
transitions and regions (III-C) on hand-made paths.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from services.explorer.grid import PassageGrid, occupancy_counts, occupancy_counts_reference
from services.explorer.skeleton import Region, _crossings, crossings_reference, grow_regions, transitions
from services.explorer.stretches import ALLEN_RELATIONS, allen_relation
from services.simulator.laser import Laser
from shared.config import Config


# -- occupancy mapping ------------------------------------------------------------------------------

def cluttered_segments(seed: int = 3, n_posts: int = 40) -> np.ndarray:
    """A 40 x 30 m room with seeded polygonal posts: beams of every length, at every angle."""
    rng = np.random.default_rng(seed)
    segs = [[0, 0, 40, 0], [40, 0, 40, 30], [40, 30, 0, 30], [0, 30, 0, 0]]
    for _ in range(n_posts):
        cx, cy, r = rng.uniform(3, 37), rng.uniform(3, 27), rng.uniform(0.2, 1.0)
        k = int(rng.integers(3, 24))
        a = np.linspace(0, 2 * np.pi, k + 1) + rng.uniform(0, 1)
        pts = np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1)
        segs += [[*pts[i], *pts[i + 1]] for i in range(k)]
    return np.array(segs, dtype=float)


@pytest.mark.parametrize("origin, within", [((0.0, 0.0), 4.0), ((-0.37, 0.61), 4.0), ((0.0, 0.0), 2.0)])
def test_occupancy_counts_equals_the_reference_in_a_cluttered_room(origin, within):
    las = Config().laser
    laser = Laser(cluttered_segments(), las.angle_min_rad, las.angle_increment_rad, las.beams, las.range_max_m,
                  las.range_min_m)
    angles = las.angle_min_rad + las.angle_increment_rad * np.arange(las.beams)
    grid = PassageGrid((origin[0], origin[1], 40.0, 30.0), 1.0)
    rng = np.random.default_rng(11)
    for _ in range(12):
        x, y, theta = rng.uniform(1, 39), rng.uniform(1, 29), rng.uniform(-math.pi, math.pi)
        ranges = laser.scan(x, y, theta).astype(np.float32)  # as a view carries them
        fast = occupancy_counts(x, y, theta, ranges, angles, las.range_max_m, grid, within)
        slow = occupancy_counts_reference(x, y, theta, ranges, angles, las.range_max_m, grid, within)
        assert fast == slow


def test_occupancy_counts_of_one_beam_by_hand():
    grid = PassageGrid((0, 0, 10, 10), 1.0)
    # from the middle of cell (0, 0), straight along +x, returning at 2.2 m (x = 2.7): passes
    # (0,0) and (1,0), hits (2,0); a beam with no return (range_max) only passes
    for kernel in (occupancy_counts, occupancy_counts_reference):
        assert kernel(0.5, 0.5, 0.0, np.array([2.2]), np.array([0.0]), 25.0, grid, 4.0) == {
            (0, 0): (0, 1), (1, 0): (0, 1), (2, 0): (1, 0)}
        out = kernel(0.5, 0.5, 0.0, np.array([25.0]), np.array([0.0]), 25.0, grid, 4.0)
        assert out == {(k, 0): (0, 1) for k in range(5)}  # cells entered within 4 m


# -- Allen's interval relations ----------------------------------------------------------------------

INVERSE = {"before": "after", "meets": "met_by", "overlaps": "overlapped_by", "starts": "started_by",
           "during": "contains", "finishes": "finished_by", "equals": "equals"}
INVERSE.update({v: k for k, v in INVERSE.items()})

# Allen (1983), for proper intervals a = [a0, a1], b = [b0, b1]: written out independently of the
# function under test
DEFINITIONS = {
    "before": lambda a0, a1, b0, b1: a1 < b0,
    "meets": lambda a0, a1, b0, b1: a1 == b0,
    "overlaps": lambda a0, a1, b0, b1: a0 < b0 < a1 < b1,
    "starts": lambda a0, a1, b0, b1: a0 == b0 and a1 < b1,
    "during": lambda a0, a1, b0, b1: b0 < a0 and a1 < b1,
    "finishes": lambda a0, a1, b0, b1: a1 == b1 and b0 < a0,
    "equals": lambda a0, a1, b0, b1: a0 == b0 and a1 == b1,
    "finished_by": lambda a0, a1, b0, b1: a1 == b1 and a0 < b0,
    "contains": lambda a0, a1, b0, b1: a0 < b0 and b1 < a1,
    "started_by": lambda a0, a1, b0, b1: a0 == b0 and b1 < a1,
    "overlapped_by": lambda a0, a1, b0, b1: b0 < a0 < b1 < a1,
    "met_by": lambda a0, a1, b0, b1: b1 == a0,
    "after": lambda a0, a1, b0, b1: b1 < a0,
}


@pytest.mark.parametrize("a, b, relation", [
    ((0, 2), (3, 5), "before"),
    ((0, 3), (3, 5), "meets"),
    ((0, 4), (3, 5), "overlaps"),
    ((3, 4), (3, 5), "starts"),
    ((3.5, 4), (3, 5), "during"),
    ((4, 5), (3, 5), "finishes"),
    ((3, 5), (3, 5), "equals"),
    ((1, 5), (3, 5), "finished_by"),
    ((1, 6), (3, 5), "contains"),
    ((3, 6), (3, 5), "started_by"),
    ((4, 6), (3, 5), "overlapped_by"),
    ((5, 6), (3, 5), "met_by"),
    ((6, 7), (3, 5), "after"),
])
def test_each_allen_relation_on_hand_made_intervals(a, b, relation):
    assert allen_relation(a, b) == relation
    assert allen_relation(b, a) == INVERSE[relation]
    assert allen_relation(a[::-1], b[::-1]) == relation  # an interval may be given end first


def test_exactly_one_allen_relation_holds_for_random_intervals():
    assert set(DEFINITIONS) == set(ALLEN_RELATIONS) and len(ALLEN_RELATIONS) == 13
    rng = np.random.default_rng(5)
    seen = set()
    # small integer end points, so that shared end points (meets, starts, ...) come up often
    for _ in range(3000):
        a0, a1 = sorted(rng.choice(8, 2, replace=False))
        b0, b1 = sorted(rng.choice(8, 2, replace=False))
        holding = [name for name, holds in DEFINITIONS.items() if holds(a0, a1, b0, b1)]
        assert len(holding) == 1, (a0, a1, b0, b1, holding)
        rel = allen_relation((a0, a1), (b0, b1))
        assert rel == holding[0]
        assert allen_relation((b0, b1), (a0, a1)) == INVERSE[rel]
        seen.add(rel)
    assert seen == set(ALLEN_RELATIONS)
    # and on real-valued (measured) end points, still one relation and its inverse
    for _ in range(2000):
        a, b = sorted(rng.uniform(-5, 5, 2)), sorted(rng.uniform(-5, 5, 2))
        assert allen_relation(b, a) == INVERSE[allen_relation(a, b)]


# -- the skeleton -----------------------------------------------------------------------------------

def line(*corners, step: float = 0.3) -> np.ndarray:
    """Decision points every `step` metres along a polyline (like the robot's path)."""
    out = []
    for p, q in zip(corners[:-1], corners[1:]):
        n = max(1, int(math.ceil(math.dist(p, q) / step)))
        out += [(p[0] + (q[0] - p[0]) * k / n, p[1] + (q[1] - p[1]) * k / n) for k in range(n)]
    out.append(corners[-1])
    return np.array(out, dtype=float)


def test_region_crossings_found_through_the_kd_tree_equal_every_pair_solved():
    rng = np.random.default_rng(7)
    path = np.cumsum(rng.normal(0.0, 0.6, (2000, 2)), axis=0)  # a random walk: short and long steps
    path[::97] += rng.normal(0.0, 4.0, (len(path[::97]), 2))  # with some long jumps
    path = np.vstack([path, path[-1:], path[-1:]])  # and a zero-length segment at the end
    lo, hi = path.min(axis=0), path.max(axis=0)
    centres = rng.uniform(lo, hi, (300, 2))
    radii = rng.uniform(0.2, 3.0, 300)
    fast, slow = _crossings(path, centres, radii), crossings_reference(path, centres, radii)
    assert len(slow[0]) > 500
    order_f, order_s = np.lexsort(fast[:2][::-1]), np.lexsort(slow[:2][::-1])
    for f, s in zip(fast, slow):
        np.testing.assert_array_equal(f[order_f], s[order_s])


def test_transitions_through_three_circles_in_a_row():
    regions = [Region(0.0, 0.0, 1.0), Region(4.0, 0.0, 1.0), Region(8.0, 0.0, 1.5)]
    edges = transitions(line((-0.5, 0.0), (9.0, 0.0)), regions)
    assert set(edges) == {(0, 1), (1, 2)}  # (0, 2): the robot passed through region 1 between them
    e01, e12 = edges[(0, 1)], edges[(1, 2)]
    assert e01.distance == pytest.approx(2.0) and e12.distance == pytest.approx(1.5)
    assert e01.endpoint_a == pytest.approx((1.0, 0.0)) and e01.endpoint_b == pytest.approx((3.0, 0.0))
    assert e12.endpoint_a == pytest.approx((5.0, 0.0)) and e12.endpoint_b == pytest.approx((6.5, 0.0))
    for e in edges.values():  # endpoints lie on the circumferences of their regions
        for k, pt in ((e.a, e.endpoint_a), (e.b, e.endpoint_b)):
            r = regions[k]
            assert math.hypot(pt[0] - r.x, pt[1] - r.y) == pytest.approx(r.radius)


def test_the_shortest_transition_labels_the_edge():
    regions = [Region(0.0, 0.0, 1.0), Region(6.0, 0.0, 1.0)]
    # first a detour around (3, 4), then straight back: the straight crossing (4 m) is the label
    path = np.vstack([line((0.0, 0.0), (3.0, 4.0), (6.0, 0.0)), line((6.0, 0.0), (0.0, 0.0))[1:]])
    edge = transitions(path, regions)[(0, 1)]
    assert edge.distance == pytest.approx(4.0)
    assert edge.endpoint_a == pytest.approx((1.0, 0.0)) and edge.endpoint_b == pytest.approx((5.0, 0.0))


def test_leaving_a_region_and_coming_back_is_no_edge():
    regions = [Region(0.0, 0.0, 1.0), Region(10.0, 0.0, 1.0)]
    assert transitions(line((0.0, 0.0), (4.0, 0.0), (0.0, 0.0)), regions) == {}
    # out and back, then on to the other region: only the edge between the two
    edges = transitions(line((0.0, 0.0), (0.0, 4.0), (0.0, 0.0), (10.0, 0.0)), regions)
    assert set(edges) == {(0, 1)} and edges[(0, 1)].distance == pytest.approx(8.0)


def test_grow_regions_never_makes_overlapping_regions():
    rng = np.random.default_rng(2)
    regions: list[Region] = []
    for passage in (1, 2, 3):  # later passages grow around the regions already there
        walk = np.cumsum(rng.normal(0.0, 0.8, (60, 2)), axis=0) + rng.uniform(0, 20, 2)
        clearance = rng.uniform(0.2, 4.0, (60, 1))
        before = len(regions)
        regions = grow_regions(regions, np.hstack([walk, clearance]), passage, 0.5, 3.0)
        assert len(regions) > before
        assert all(r.passage == passage and 0.5 <= r.radius <= 3.0 for r in regions[before:])
    for r, s in itertools.combinations(regions, 2):
        assert math.hypot(r.x - s.x, r.y - s.y) >= r.radius + s.radius - 1e-9
    # a decision point already inside a region adds none
    inside = np.array([[regions[0].x, regions[0].y, 5.0]])
    assert grow_regions(regions, inside, 4, 0.5, 3.0) == regions


def test_cell_centres_of_an_empty_grid_are_an_empty_list_of_points():
    grid = PassageGrid((0.0, 0.0, 5.0, 4.0))
    assert grid.centres(grid.passage_cells()).shape == (0, 2)  # the first views of a run label nothing yet
    grid.labels[2, 3], grid.labels[0, 1] = 4, -1
    assert grid.centres(grid.passage_cells()).tolist() == [[2.5, 3.5]]
    assert grid.centres(grid.obstructed_cells()).tolist() == [[0.5, 1.5]]


def test_the_cells_a_skeleton_covers_are_those_of_every_region_against_every_cell():
    from services.explorer.evaluate import model_cells, model_cells_reference
    from services.explorer.skeleton import Skeleton

    rng = np.random.default_rng(11)
    grid = PassageGrid((-3.3, 1.7, 41.0, 29.2), 1.0)
    # regions inside, on the edge, outside the grid, and of every size (one of radius 0)
    regions = [Region(float(x), float(y), float(r)) for x, y, r in
               zip(rng.uniform(-8, 46, 120), rng.uniform(-4, 34, 120), rng.uniform(0.0, 6.0, 120))]
    regions += [Region(10.0, 10.0, 0.0), Region(20.5, 15.5, 0.5), Region(-3.3, 1.7, 2.0)]
    skeleton = Skeleton(regions=regions)
    for centres_only in (False, True):
        want = model_cells_reference(skeleton, grid, centres_only)
        assert want.any() and not want.all()
        assert np.array_equal(model_cells(skeleton, grid, centres_only), want)
