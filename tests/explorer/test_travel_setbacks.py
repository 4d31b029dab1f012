"""III-C's travel when the passage network promises a way the body cannot take (ours): the trip
gives up, the network is charged where it stopped and the next trip goes round; a robot that a
detour took off the network first retraces its own path; a passage blocked at its start hides
nothing.

The worlds are a few wall segments, run in-process on the simulator core.
"""

from __future__ import annotations

import math

from services.explorer.core import HLCExplorer, PassageRecord
from services.explorer.grid import PassageNetwork
from services.explorer.rooms import RoomClassifier
from services.explorer.stretches import Candidate, Stretch
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.messages import Pose
from worlds.model import StartPose

from tests.helpers.explorer import config, drive, explored, outline, world


def hallways_round_a_block():
    """A U of hallways 2.4 m wide: A along y 0..2.4 (x 0..20), up the east side (x 17.6..20) and
    back along B, y 9.6..12. Between A and B a solid block, 7 m deep."""
    walls = outline((0, 0), (20, 0), (20, 12), (0, 12), (0, 9.6), (17.6, 9.6), (17.6, 2.4), (0, 2.4), (0, 0))
    return world("hallways-round-a-block", walls, StartPose(1.0, 1.2, 0.0))


def link_through_the_block(ex: HLCExplorer) -> None:
    """What a view through a gap narrower than the body could have done: cells across the block
    joined in the passage network, A's (2, 1) to B's (2, 10)."""
    cells = [(2, j) for j in range(1, 11)]
    for c in cells:
        ex.network.add_cell(c)
    for a, b in zip(cells, cells[1:]):
        ex.network.connect(a, b)


def test_network_charge_sends_the_cheapest_path_round_until_no_way_round_is_cheaper():
    net = PassageNetwork()
    # a ring of 8 cells: 0,0 -> 1,0 -> 2,0 direct (2 hops), or 6 hops the other way round
    ring = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    for a, b in zip(ring, ring[1:] + ring[:1]):
        net.connect(a, b)
    assert net.path((0, 0), (2, 0)) == [(0, 0), (1, 0), (2, 0)]
    net.charge([((0, 0), (1, 0))], 3.0)  # 4 + 1 = 5 < the 6 round: still the short way
    assert net.path((0, 0), (2, 0)) == [(0, 0), (1, 0), (2, 0)]
    net.charge([((0, 0), (1, 0))], 3.0)  # 8 + 1 = 9 > 6: round the ring
    assert net.path((0, 0), (2, 0)) == [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0)]
    assert net.setbacks == 2


def test_a_way_the_body_cannot_take_is_tried_once_then_gone_round():
    cfg = config(minutes=4.0)
    w = hallways_round_a_block()
    explorer, sim, last = explored(w, cfg)
    assert (2, 10) in explorer.network.graph and (2, 1) in explorer.network.graph  # both hallways explored
    link_through_the_block(explorer)
    goal = (2.5, 10.8)  # in hallway B, across the block
    back = drive(sim, explorer, last, explorer._travel_through_network((2.5, 1.2)))  # stand where the link begins
    assert math.dist((back.pose.x, back.pose.y), (2.5, 1.2)) < 1.0

    explorer.events.clear()
    trip = explorer._travel_through_network(goal)
    first = drive(sim, explorer, back, trip)
    assert "travel gave up: no progress" in explorer.events
    assert any(e.startswith("travel set back") for e in explorer.events)
    assert first.pose.y < 2.4  # still in hallway A: no way through the block
    assert explorer.network.graph.edges[(2, 1), (2, 2)]["cost"] > 1

    explorer.events.clear()
    second = drive(sim, explorer, first, explorer._travel_through_network(goal))
    assert math.dist((second.pose.x, second.pose.y), goal) <= cfg.explorer.near_start_m
    assert max(x for x, _ in explorer.path[-400:]) > 17.6  # it went round by the east side


def test_without_setbacks_the_same_trip_tries_the_block_again():
    cfg = config(minutes=4.0, travel_setback_cells=0.0)
    w = hallways_round_a_block()
    explorer, sim, last = explored(w, cfg)
    link_through_the_block(explorer)
    back = drive(sim, explorer, last, explorer._travel_through_network((2.5, 1.2)))
    first = drive(sim, explorer, back, explorer._travel_through_network((2.5, 10.8)))
    explorer.events.clear()
    second = drive(sim, explorer, first, explorer._travel_through_network((2.5, 10.8)))
    assert "travel gave up: no progress" in explorer.events and second.pose.y < 2.4


def test_a_robot_a_detour_took_off_the_network_retraces_its_own_path_first():
    cfg = config()
    w = hallways_round_a_block()
    sim = LocalSim(Simulator(w, cfg), "situation")
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    view = sim.reset(start=Pose(4.0, 1.2, 0.0))
    explorer._record(view)
    for c in [(4, 1), (5, 1), (6, 1)]:
        explorer.network.add_cell(c)
    explorer.network.connect((4, 1), (5, 1))
    explorer.network.connect((5, 1), (6, 1))
    # then it walked (as a detour would) off the labelled cells, 3 m down the hallway's west end
    explorer.path += [(3.6, 1.2), (3.2, 1.4), (2.8, 1.6), (2.4, 1.8), (2.0, 2.0), (1.6, 2.0), (1.2, 2.0)]
    back = explorer._way_back()
    assert back[0] == (1.6, 2.0)  # newest first (the robot stands at the last point)
    assert explorer.grid.cell_of(*back[-1]) in explorer.network.graph and back[-1] == (4.0, 1.2)
    assert all(math.dist(a, b) >= 0.5 - 1e-9 for a, b in zip(back[:-2], back[1:-1]))
    explorer.path.append((4.5, 1.2))  # back on a network cell: nothing to retrace
    assert explorer._way_back() == []


def pursuing_the_west_end(length_m: float) -> tuple[HLCExplorer, Stretch]:
    """An explorer in hallway A that listed one stretch, A from its west end, and has pursued it
    for `length_m` metres."""
    w = hallways_round_a_block()
    explorer = HLCExplorer(w.bounds, config(), RoomClassifier.default())
    explorer._record(LocalSim(Simulator(w, config()), "situation").reset(start=Pose(4.0, 1.2, 0.0)))
    explorer.considered.clear()  # only the stretch below was listed
    explorer.candidates.clear()
    west_end = Stretch((1.0, 1.2), 0.0, 17.0, 2.0, 17.0)
    explorer.considered.append(west_end)
    explorer.explored.append(west_end)
    explorer.passages[1] = PassageRecord(1, Candidate(west_end, Pose(1.0, 1.2, 0.0), 0), steps=[0],
                                         length_m=length_m)
    explorer.current_passage = 1
    return explorer, west_end


def test_a_passage_blocked_at_its_start_leaves_its_hallway_to_be_listed_from_the_other_end():
    explorer, west_end = pursuing_the_west_end(0.6)
    east_end = Stretch((18.5, 1.2), math.pi, 17.0, 2.0, 17.0)  # the same hallway, seen from its east end
    assert explorer._qualifies(east_end) == "similar to a listed or considered candidate"
    explorer._close_passage("blocked")
    assert west_end not in explorer.explored and west_end not in explorer.considered
    assert explorer._qualifies(east_end) == ""
    again = Stretch((1.5, 1.0), 0.0, 15.0, 2.0, 15.0)  # listed again where it was blocked
    assert explorer._qualifies(again) == "starts where a passage was blocked at once"


def test_a_long_passage_that_ends_blocked_still_counts_as_explored():
    explorer, west_end = pursuing_the_west_end(12.0)
    explorer._close_passage("blocked")
    assert west_end in explorer.explored and west_end in explorer.considered
    assert explorer.blocked_starts == []


def pressed_against_a_jamb(back_off: bool):
    """A room 10 x 6 m with a jamb (x = 5, from the south wall up to y = 3). The body (0.8 m) stands
    just east of the jamb's end, touching it 70 degrees to the left of its heading (west), and is
    to travel west at y = 3.4: any move west or along the jamb brings the disc onto its corner."""
    walls = outline((0, 0), (10, 0), (10, 6), (0, 6), (0, 0)) + [[5.0, 0.0, 5.0, 3.0]]
    w = world("jamb", walls, StartPose(8.0, 4.0, 0.0))
    cfg = config(travel_back_off=back_off)
    sim = LocalSim(Simulator(w, cfg), "situation")
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    touch = math.radians(70.0)
    view = sim.reset(start=Pose(5.0 + 0.4005 * math.cos(touch), 3.0 + 0.4005 * math.sin(touch), math.pi))
    explorer._record(view)
    return explorer, sim, view


def test_a_body_pressed_against_a_jambs_corner_backs_off_and_travels_on_past_it():
    explorer, sim, view = pressed_against_a_jamb(back_off=True)
    end = drive(sim, explorer, view, explorer._goto([(1.0, 3.4)], within=0.5))
    assert math.dist((end.pose.x, end.pose.y), (1.0, 3.4)) <= 0.5
    assert min(y for _, y in explorer.path) > 3.0  # it went over the jamb's end, not through it


def test_without_the_back_off_a_body_pressed_against_a_corner_never_leaves_it():
    explorer, sim, view = pressed_against_a_jamb(back_off=False)
    end = drive(sim, explorer, view, explorer._goto([(1.0, 3.4)], within=0.5))
    assert math.dist((end.pose.x, end.pose.y), (view.pose.x, view.pose.y)) < 0.05
