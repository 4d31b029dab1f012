"""The skeleton's one codec (to and from `SkeletonUpdate`) and `Skeleton.region_at`."""

from __future__ import annotations

import numpy as np

from services.explorer.skeleton import Edge, Region, Skeleton, from_message, to_message
from shared.messages import SkeletonUpdate, decode, encode


def two_rooms_and_a_travel_region() -> Skeleton:
    regions = [Region(1.0, 1.0, 0.8, 1, 4), Region(4.0, 1.0, 1.0, 1, 9), Region(4.0, 4.0, 0.6, 0, 30)]
    edges = {(0, 1): Edge(0, 1, 1.2, (1.8, 1.0), (3.0, 1.0)), (1, 2): Edge(1, 2, 1.4, (4.0, 2.0), (4.0, 3.4))}
    return Skeleton(regions, edges, version=3)


class Laser:
    angle_min, angle_increment, range_max = -2.0, 0.01, 25.0


def test_a_skeleton_survives_the_wire_with_the_views_of_its_regions():
    sk = two_rooms_and_a_travel_region()
    views = {4: (0.5, np.linspace(1.0, 2.0, 7, dtype=np.float32)), 30: (-1.0, np.full(7, 3.0, dtype=np.float32))}
    msg = to_message(sk, "r", views.get, step=31, sim_time_s=12.5, final=True, laser=Laser())
    back, got = from_message(decode(encode(msg), SkeletonUpdate))
    assert back == sk
    assert got[1] is None  # region 1 was sent without a view
    for k, step in ((0, 4), (2, 30)):
        assert got[k][0] == views[step][0] and (got[k][1] == views[step][1]).all()
    assert (msg.step, msg.sim_time_s, msg.final, msg.version) == (31, 12.5, True, 3)
    assert (msg.angle_min, msg.angle_increment, msg.range_max) == (-2.0, 0.01, 25.0)


def test_without_views_or_laser_the_message_carries_circles_and_edges_only():
    msg = to_message(two_rooms_and_a_travel_region(), "r")
    assert all(r.ranges == b"" and r.theta == 0.0 for r in msg.regions)
    assert [r.step for r in msg.regions] == [4, 9, 30]
    assert (msg.angle_min, msg.angle_increment, msg.range_max, msg.step, msg.final) == (0.0, 0.0, 0.0, 0, False)
    assert [(e.a, e.b, e.ax, e.by) for e in msg.edges] == [(0, 1, 1.8, 1.0), (1, 2, 4.0, 3.4)]


def test_region_at_names_the_first_region_holding_the_point_and_can_skip_travel_regions():
    sk = two_rooms_and_a_travel_region()
    assert sk.region_at(1.2, 1.1) is sk.regions[0]
    assert sk.region_at(4.0, 1.0 + 1.0) is sk.regions[1]  # the border belongs to the circle
    assert sk.region_at(4.0, 4.0) is sk.regions[2]
    assert sk.region_at(4.0, 4.0, explored=True) is None  # passage 0: learned during travel
    assert sk.region_at(2.5, 3.0) is None
