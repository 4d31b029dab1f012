"""HLC (III) in the situations the paper names: rooms, jogs, junctions, widening, doorways, travel.

Each test builds the world it needs (a few wall segments) or uses a small built-in world, runs
the simulator core in-process, and looks at what the explorer listed, pursued or labelled.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.explorer.core import HLCExplorer
from services.explorer.features import view_features
from services.explorer.grid import OBSTRUCTED, PassageGrid, occupancy_counts, unobstructed
from services.explorer.rooms import RoomClassifier
from services.explorer.run import explore
from services.explorer.stretches import Candidate, Stretch, find_stretches, similar
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Pose, View
from worlds import load_world
from worlds.model import StartPose, World

from tests.helpers.explorer import config, drive, explored, outline, world


# -- tiny worlds ------------------------------------------------------------------------------------

def hallway(length: float = 40.0, width: float = 2.4, y0: float = 0.0) -> list[list[float]]:
    return outline((0, y0), (length, y0), (length, y0 + width), (0, y0 + width), (0, y0))


def jogged_hallway(length: float = 40.0, width: float = 2.4, jog: float = 0.5) -> World:
    """Both walls step sideways (+y) by `jog` halfway along."""
    h = length / 2
    walls = outline((0, 0), (h, 0), (h, jog), (length, jog), (length, width + jog), (h, width + jog),
                    (h, width), (0, width), (0, 0))
    return world("jogged-hallway", walls, StartPose(1.5, width / 2, 0.0))


def hallway_into_room(hall: float = 8.0, width: float = 2.4, room: float = 20.0) -> World:
    """A hallway along +x that opens into a room x 0..room (a dead end: no other way out)."""
    y0, y1 = room / 2 - width / 2, room / 2 + width / 2
    far = hall + room
    walls = outline((0, y0), (hall, y0), (hall, 0), (far, 0), (far, room), (hall, room), (hall, y1), (0, y1),
                    (0, y0))
    return world("hallway-into-room", walls, StartPose(1.0, room / 2, 0.0))


def view_at(w: World, x: float, y: float, theta: float, cfg: Config) -> View:
    return Simulator(w, cfg).reset("situation", Pose(x, y, theta))


def cells_x(explorer: HLCExplorer, passage: int) -> np.ndarray:
    """Centre x of every passage grid cell labelled with `passage`."""
    g = explorer.grid
    cells = g.passage_cells()
    return g.x0 + (cells[cells[:, 2] == passage, 0] + 0.5) * g.cell


# -- III-A: candidates ------------------------------------------------------------------------------

def test_dead_end_room_is_not_a_candidate():
    # III-A, fourth condition: a candidate may not be classified as a room. A robot that has
    # entered a 20 x 20 m dead-end room sees long clear stretches across it, but the shipped
    # room classifier calls those views rooms, so none is listed.
    cfg = config()
    w = hallway_into_room(hall=8.0, room=20.0)
    rooms = RoomClassifier.default()
    explorer = HLCExplorer(w.bounds, cfg, rooms)
    inside = [(18.0, 10.0, 0.0), (18.0, 10.0, 1.5), (15.0, 5.0, 0.8), (22.0, 14.0, -1.5), (25.0, 4.0, 3.0)]
    for x, y, theta in inside:
        view = view_at(w, x, y, theta, cfg)
        assert find_stretches(view, cfg.robot.radius_m, cfg.explorer), "the room offers a stretch"
        assert rooms.is_room(view_features(view, cfg.explorer))
        explorer._record(view)
    assert explorer.candidates == [] and explorer.considered == []

    # the same explorer, standing in a plain hallway, does list the stretch along it
    explorer._record(view_at(world("hall", hallway(), StartPose(2, 1.2)), 2.0, 1.2, 0.0, cfg))
    assert len(explorer.candidates) == 1


def test_dead_end_room_seen_down_a_short_hallway_is_wider_than_long():
    # seen from a short hallway, the stretch runs out into the room: across its middle half
    # nothing is near, so it is wider than it is long and fails III-A's first condition
    cfg = config()
    w = hallway_into_room(hall=6.0, room=20.0)
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    view = view_at(w, 1.0, 10.0, 0.0, cfg)
    stretches = find_stretches(view, cfg.robot.radius_m, cfg.explorer)
    assert stretches and all(s.width >= s.length for s in stretches)
    assert all(explorer._qualifies(s) == "not longer than wide" for s in stretches)
    explorer._record(view)
    assert explorer.candidates == []


def test_a_side_passage_narrower_than_freight_is_a_stretch_for_a_small_body_but_not_for_the_papers_hlc():
    # a 2.4 m hallway along +x with a 0.6 m gap in its upper wall, and a 15 m passage beyond it:
    # a 0.2 m body (the authors' Menge scenes) sees a stretch up it; HLC set for Freight's 0.8 m
    # body (explorer.stretch_body_width_m = 0.8, the paper profile) does not, and still sees the hallway
    walls = [[0, 0, 40, 0], [0, 2.4, 10, 2.4], [10.6, 2.4, 40, 2.4], [0, 0, 0, 2.4], [40, 0, 40, 2.4],
             [10, 2.4, 10, 17.4], [10.6, 2.4, 10.6, 17.4], [10, 17.4, 10.6, 17.4]]
    w = world("side-gap", walls, StartPose(10.3, 1.2, math.pi / 2))

    def up_and_along(width: float) -> tuple[bool, bool]:
        cfg = config()
        cfg.robot.body_width_m = 0.2
        cfg.explorer.stretch_body_width_m = width
        found = [s for k in (math.pi / 2, 0.0, math.pi)
                 for s in find_stretches(view_at(w, 10.3, 1.2, k, cfg), cfg.robot.radius_m, cfg.explorer)]
        up = any(abs(s.direction - math.pi / 2) < 0.2 and s.length >= cfg.explorer.stretch_min_m for s in found)
        along = any(min(abs(s.direction), abs(abs(s.direction) - math.pi)) < 0.2 for s in found)
        return up, along

    assert up_and_along(0.0) == (True, True)  # the body's own width: the gap passes
    assert up_and_along(0.8) == (False, True)


def test_similar_stretches_are_merged():
    cfg = config()
    r = cfg.robot.radius_m
    # one hallway at y 0..2.4; a parallel one 3 m over (y 3..5.4); a perpendicular one across x = 10
    here = world("two-halls", hallway() + hallway(y0=3.0), StartPose(5, 1.2))
    across = world("across", outline((10, -15), (12.4, -15), (12.4, 25), (10, 25), (10, -15)), StartPose(11.2, 0))

    def longest(w, x, y, theta):
        return find_stretches(view_at(w, x, y, theta, cfg), r, cfg.explorer)[0]

    a = longest(here, 5.0, 1.2, 0.0)
    b = longest(here, 8.0, 1.2, 0.0)  # the same hallway, 3 m further on
    parallel = longest(here, 5.0, 4.2, 0.0)
    perpendicular = longest(across, 11.2, 0.0, math.pi / 2)
    assert math.dist(a.start, b.start) == pytest.approx(3.0)

    within, overlap = cfg.explorer.similar_within_m, cfg.explorer.similar_overlap
    assert similar(a, b, within, overlap) and similar(b, a, within, overlap)
    assert not similar(a, parallel, within, overlap) and not similar(parallel, a, within, overlap)
    assert not similar(a, perpendicular, within, overlap) and not similar(perpendicular, a, within, overlap)

    explorer = HLCExplorer(here.bounds, cfg, RoomClassifier.default())
    explorer._offer(Candidate(a, Pose(5.0, 1.2, 0.0), 0))
    explorer._offer(Candidate(b, Pose(8.0, 1.2, 0.0), 1))
    assert [c.stretch for c in explorer.candidates] == [a]
    explorer._offer(Candidate(parallel, Pose(5.0, 4.2, 0.0), 2))
    assert len(explorer.candidates) == 2  # a different hallway is a new candidate


def test_t_junction_yields_a_second_candidate():
    explorer, _, _ = explored(load_world("t-junction"), config())
    passages = list(explorer.passages.values())
    assert len(passages) >= 2
    first, later = passages[0], passages[1:]
    assert first.candidate.step == 0  # found while looking around at the start
    # the later ones were glimpsed at the junction (the stem meets the top hallway at y 15.2..17.6)
    for p in later:
        assert p.candidate.step > 0
        assert 13.8 <= p.candidate.pose.x <= 16.2 and 15.21 <= p.candidate.pose.y <= 17.61
    # between them the passages reach both arms of the top hallway
    top = np.concatenate([cells_x(explorer, p.number) for p in later])
    assert top.min() < 5.0 and top.max() > 25.0


# -- III-B: from candidate to passage ------------------------------------------------------------------

@pytest.mark.parametrize("jog", [0.5, 0.8])
def test_jog_in_hallway_does_not_end_passage(jog):
    # a 40 x 2.4 m hallway whose walls step sideways halfway: one passage, on both sides of the jog
    explorer, _, _ = explored(jogged_hallway(jog=jog), config())
    assert list(explorer.passages) == [1]
    assert explorer.passages[1].ended_by == "end"
    xs = cells_x(explorer, 1)
    assert xs.min() < 5.0 and xs.max() > 35.0
    before, after = (xs < 20.0).sum(), (xs > 20.0).sum()
    assert before >= 10 and after >= 10


def test_widening_rule_ends_a_passage_at_a_large_room():
    # III-B, third condition: length + max distance ahead < 1.5 x the average max width. An 8 m
    # hallway opens into a 20 x 20 m room: the passage ends inside the room, short of its far wall.
    hall, room = 8.0, 20.0
    explorer, _, _ = explored(hallway_into_room(hall=hall, room=room), config())
    record = explorer.passages[1]
    assert record.ended_by == "widening"
    last = next(d for d in reversed(explorer.points) if d.passage == 1)
    assert hall + 1.0 < last.x < hall + room - 2.0


# -- III-B: occupancy mapping ----------------------------------------------------------------------------

def test_occupancy_mapping_marks_a_doorway_open_and_a_wall_obstructed():
    # a hallway (y 0..2.4) whose upper wall has a doorway x 9.8..11.2 into a room (y 2.4..8.4);
    # the robot stands in the hallway facing the doorway
    walls = (outline((0, 2.4), (0, 0), (40, 0), (40, 2.4), (11.2, 2.4))
             + outline((9.8, 2.4), (0, 2.4))
             + outline((5, 2.4), (5, 8.4), (15, 8.4), (15, 2.4)))
    w = world("doorway", walls, StartPose(10.5, 1.2, math.pi / 2))
    cfg = config()
    view = view_at(w, 10.5, 1.2, math.pi / 2, cfg)
    grid = PassageGrid(w.bounds, cfg.explorer.cell_m)
    counts = occupancy_counts(10.5, 1.2, math.pi / 2, view.ranges_array(), view.angles(), view.range_max, grid,
                              cfg.explorer.obstructed_within_m)
    doorway, wall = grid.cell_of(10.5, 2.5), grid.cell_of(7.5, 2.5)
    assert doorway == (10, 2) and wall == (7, 2)
    assert unobstructed(counts[doorway], cfg.explorer.unobstructed_ratio)
    assert not unobstructed(counts[wall], cfg.explorer.unobstructed_ratio)
    assert counts[wall][0] > 0 and counts[doorway][0] == 0

    # the explorer labels the wall cell obstructed (within 4 m) and leaves the doorway open
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    explorer._record(view)
    assert explorer.grid.label(wall) == OBSTRUCTED
    assert explorer.grid.label(doorway) != OBSTRUCTED


# -- III-C: travel through the passage network -----------------------------------------------------

def test_bfs_travel_reaches_a_candidates_start():
    explorer, sim, last = explored(load_world("small-office"), config())
    assert len(explorer.passages) >= 3
    p = last.pose
    # the start of the passage farthest from where exploration ended: rooms away by now
    goal = max((r.candidate.stretch.start for r in explorer.passages.values()),
               key=lambda s: math.dist((p.x, p.y), s))
    assert math.dist((p.x, p.y), goal) > 8.0
    a = explorer._nearest_vertex(explorer.grid.cell_of(p.x, p.y))
    b = explorer._nearest_vertex(explorer.grid.cell_of(*goal))
    cells = explorer.network.path(a, b)
    assert cells is not None and len(cells) > 10
    # consecutive cells on a BFS path are network edges
    assert all(explorer.network.graph.has_edge(u, v) for u, v in zip(cells[:-1], cells[1:]))

    end = drive(sim, explorer, last, explorer._travel_through_network(goal))
    assert math.dist((end.pose.x, end.pose.y), goal) <= explorer.x.start_within_m == 0.5
    assert "travel budget spent" not in explorer.events


# -- determinism ------------------------------------------------------------------------------------

def test_same_world_and_seed_give_the_same_skeleton_and_passage_grid():
    cfg = config(minutes=2.0)
    cfg.sim.motion_noise = 0.05  # seeded noise, so the seed matters
    cfg.sim.turn_noise_rad = 0.01
    cfg.laser.range_noise_m = 0.01
    w = load_world("t-junction")
    one, _, _ = explored(w, cfg, seed=7)
    two, _, _ = explored(w, cfg, seed=7)
    assert len(one.passages) >= 2
    assert one.skeleton.regions == two.skeleton.regions and one.skeleton.edges == two.skeleton.edges
    assert np.array_equal(one.grid.labels, two.grid.labels)
    assert one.path == two.path
    other, _, _ = explored(w, cfg, seed=8)
    assert other.path != one.path  # the noise is on: it is the seed that makes the runs agree


# -- III-C: the end of exploration ------------------------------------------------------------------

def test_an_explorer_in_a_floor_with_one_hallway_stops_before_the_time_limit():
    # both ways along the one hallway are explored; the list is then empty, the last attempt
    # (to the labelled cell farthest away, and a look around there) finds nothing new, and
    # exploration ends long before its 20 minutes
    from services.explorer.run import result_json

    cfg = config(minutes=20.0)
    w = world("one-hallway", hallway(length=30.0), StartPose(15.0, 1.2, 0.0))
    explorer, _, last = explored(w, cfg)
    assert explorer.ended_by == "no candidates remain"
    assert len(explorer.passages) >= 2
    assert [a["candidates_found"] for a in explorer.last_attempts][-1] == 0
    out = result_json(w, explorer, last, 0.0)
    assert out["exploration_time_s"] < 0.25 * cfg.explorer.minutes * 60
    assert out["ended_by"] == "no candidates remain" and out["candidates_left"] == 0
    assert out["last_attempts"] == explorer.last_attempts


def test_a_candidate_whose_start_cannot_be_reached_is_set_aside_not_pursued_from_elsewhere():
    # a second hallway beside the first, behind a wall: a candidate listed there (as if glimpsed
    # through a gap since closed) is travelled toward, not reached, and set aside; pursuing it
    # from where the robot stopped would label the wrong hallway with its passage
    cfg = config(minutes=10.0)
    w = world("two-hallways", hallway(length=30.0) + hallway(length=30.0, y0=3.0), StartPose(15.0, 1.2, 0.0))
    elsewhere = Candidate(find_stretches(view_at(w, 5.0, 4.2, 0.0, cfg), cfg.robot.radius_m, cfg.explorer)[0],
                          Pose(5.0, 4.2, 0.0), 0)
    sim = LocalSim(Simulator(w, cfg), "situation")
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())

    def listed(ex, view, action, updates):
        if ex.passages and elsewhere not in ex.candidates and elsewhere.stretch not in ex.considered:
            ex.candidates.append(elsewhere)
            ex.considered.append(elsewhere.stretch)

    last = explore(sim, explorer, after=listed)
    assert any(e.startswith("candidate set aside") for e in explorer.events)
    assert all(r.candidate is not elsewhere for r in explorer.passages.values())
    assert not (explorer.grid.labels[:, 4:] > 0).any()  # nothing labelled in the other hallway (y >= 4 m)
    assert last.sim_time_s < cfg.explorer.minutes * 60


# -- open floors ------------------------------------------------------------------------------------

def pillared_hall(width: float = 30.0, height: float = 20.0, spacing: float = 6.0) -> World:
    """One open hall with a square pillar (0.6 m) every `spacing` metres: no hallway anywhere."""
    walls = outline((0, 0), (width, 0), (width, height), (0, height), (0, 0))
    for x in np.arange(spacing, width - 1.0, spacing):
        for y in np.arange(spacing, height - 1.0, spacing):
            walls += outline((x - 0.3, y - 0.3), (x + 0.3, y - 0.3), (x + 0.3, y + 0.3), (x - 0.3, y + 0.3),
                             (x - 0.3, y - 0.3))
    return world("pillared-hall", walls, StartPose(width / 2 - 3.0, height / 2 - 3.0, 0.0))


def test_open_hall_with_pillars_is_explored_though_every_view_looks_like_a_room():
    # every view in an open hall is a room by III-A's classifier, so the room rule alone lists
    # nothing: one look around and exploration is over, with an empty skeleton. On an open floor
    # (most views rooms) the stretches it set aside are listed once the list is empty, and the
    # widening rule, which marks a room off a hallway, does not end passages there
    w = pillared_hall()
    shut, _, _ = explored(w, config(minutes=3.0, open_floor_room_share=1.0))
    assert shut.ended_by == "no candidates remain" and not shut.passages and not shut.skeleton.regions
    assert shut.room_views == len(shut.points)

    explorer, _, last = explored(w, config(minutes=3.0))
    assert any(e.startswith("open floor") for e in explorer.events)
    assert len(explorer.passages) >= 3 and len(explorer.skeleton.regions) >= 20
    assert all(r.ended_by != "widening" for r in explorer.passages.values())
    # the passages reach across the hall, not only around the start
    xs = explorer.grid.x0 + (explorer.grid.passage_cells()[:, 0] + 0.5) * explorer.grid.cell
    assert xs.max() - xs.min() > 20.0


def test_hallway_views_are_not_an_open_floor():
    explorer, _, _ = explored(world("hall", hallway(), StartPose(2, 1.2)), config(minutes=2.0))
    assert not explorer._open_floor() and not explorer.set_aside_in_rooms


def test_on_an_open_floor_a_stretch_mostly_along_explored_passages_is_not_worth_another_crossing():
    # across open space many stretches end in the same corners: one whose start, midpoint and
    # end are still unlabelled (so III-A's test passes it) may run along passages for most of its
    # length; crossing the floor again for it is what kept the ring round an atrium unexplored
    cfg = config()
    explorer = HLCExplorer((0.0, 0.0, 30.0, 20.0), cfg, RoomClassifier.default())
    for i in [*range(2, 12), *range(15, 25)]:
        explorer.grid.labels[i, 9:12] = 1
    along = Stretch((1.5, 10.5), 0.0, 25.0, 3.0, 25.0)
    assert [explorer.grid.label_at(*pt) for pt in along.points()] == [0, 0, 0]
    fresh = Stretch((1.5, 4.5), 0.0, 25.0, 3.0, 25.0)
    assert explorer.novelty(along) < 0.3 and explorer.novelty(fresh) == 1.0
    pose = Pose(1.5, 10.5, 0.0)
    assert not explorer._still_worth_it(Candidate(along, pose, 0, open_space=True))
    assert explorer._still_worth_it(Candidate(fresh, pose, 0, open_space=True))
    # a floor of hallways keeps the paper's rule: only start, midpoint and end count
    assert explorer._still_worth_it(Candidate(along, pose, 0))
    cfg.explorer.open_floor_novelty = 0.0
    assert explorer._still_worth_it(Candidate(along, pose, 0, open_space=True))


# -- the edge of what the laser has seen (ours: explorer.frontier_attempts) ----------------------------

def room_beside_a_hall_through_a_gap() -> World:
    """A 10 m x 8 m room (x 0.5..10.5, y 0.5..8.5) whose east wall (x 10.5) has a 1.6 m gap at y
    1.5..3.1 into a 1.8 m hall running north-south (x 10.5..12.3, y -11.5..20.5). (No wall on a
    passage grid cell's border: there a 1 m cell would be obstructed on both sides of it.)"""
    walls = outline((10.5, 3.1), (10.5, 8.5), (0.5, 8.5), (0.5, 0.5), (10.5, 0.5), (10.5, 1.5))
    walls += outline((10.5, 0.5), (10.5, -11.5), (12.3, -11.5), (12.3, 20.5), (10.5, 20.5), (10.5, 8.5))
    return world("room-beside-a-hall", walls, StartPose(6.5, 4.5, 0.0))


def test_a_hall_glimpsed_through_a_gap_in_its_wall_is_where_a_frontier_trip_goes():
    # the robot looks round in the room: through the gap its beams cross the hall and end on the
    # hall's far wall, so no stretch along the hall starts where it stands; the cells just past the
    # gap are free and border cells no beam has entered (the hall north and south of the gap)
    w = room_beside_a_hall_through_a_gap()
    cfg = config(minutes=5.0, frontier_attempts=3)
    sim = LocalSim(Simulator(w, cfg), "situation")
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    view = sim.reset(seed=0)
    explorer._record(view)
    view = drive(sim, explorer, view, explorer._look_around(until_candidate=False))
    assert not any(abs(math.cos(s.direction)) < 0.5 and s.start[0] > 10.0 for s in explorer._stretches)
    goal, via = explorer._frontier()
    assert 10.5 < goal[0] < 12.3 and -0.5 < goal[1] < 5.1, goal
    assert via == (6.5, 4.5)  # the one place the robot has looked from: the way from there is clear
    # once the robot has stood there and looked round, the next trip goes somewhere else
    view = drive(sim, explorer, view, explorer._goto([goal], within=0.3))
    drive(sim, explorer, view, explorer._look_around(until_candidate=False))
    assert any(abs(math.sin(s.direction)) > 0.9 for s in explorer._stretches)  # the hall, north or south
    after = explorer._frontier()
    assert after is None or math.dist(after[0], goal) >= 1.0


def test_with_frontier_trips_an_explorer_whose_list_ran_dry_finds_the_hall_beside_its_room():
    # the robot starts in the room, where its first look round sees no stretch: the paper's HLC
    # ends there ("HLC can only learn passages if it can find at least one stretch"; the search
    # for a first one is its future work); a frontier trip takes it through the gap to look again
    w = room_beside_a_hall_through_a_gap()
    reach = []
    for trips in (0, 3):
        explorer, _, last = explored(w, config(minutes=10.0, frontier_attempts=trips))
        assert explorer.ended_by == "no candidates remain"
        hall = [r.y for r in explorer.skeleton.regions if r.x > 10.5]
        reach.append((min(hall, default=None), max(hall, default=None)))
        kinds = [a["kind"] for a in explorer.last_attempts]
        assert ("frontier" in kinds) == (trips > 0)
    assert reach[0] == (None, None)  # the paper's end: the hall is never entered
    assert reach[1][0] < -5.0 and reach[1][1] > 13.0  # a trip stood in the hall, looked round, and went both ways


def test_the_beam_masks_of_the_frontier_trips_are_those_of_walking_each_beam_one_sample_at_a_time():
    # the vectorised fold against a slow reference: every beam's samples 0.2 m apart to its end
    # less 5 cm (a no-return beam to range_max), and the cell of each returned beam's end
    from services.explorer.core import FRONTIER_CELL_M
    from shared.geometry import cell_index

    w = load_world("small-office")
    cfg = config(minutes=1.0)
    explorer, _, last = explored(w, cfg)
    explorer._mark_beams()
    g = explorer.beams
    crossed = np.zeros_like(explorer.beam_crossed)
    ended = np.zeros_like(explorer.beam_ended)
    angles, rmax = last.angles(), last.range_max
    step = 0.8 * FRONTIER_CELL_M
    for d in explorer.points[::7]:
        for r, a in zip(d.ranges.astype(float), angles):
            c, s = math.cos(d.theta + a), math.sin(d.theta + a)
            end = r - 0.05 if r < rmax else rmax
            k = 0
            while k * step < end:
                i, j = cell_index(g.x0, d.x + k * step * c, g.cell), cell_index(g.y0, d.y + k * step * s, g.cell)
                if 0 <= i < g.nx and 0 <= j < g.ny:
                    crossed[i, j] = True
                k += 1
            if r < rmax:
                i, j = cell_index(g.x0, d.x + r * c, g.cell), cell_index(g.y0, d.y + r * s, g.cell)
                if 0 <= i < g.nx and 0 <= j < g.ny:
                    ended[i, j] = True
    # every seventh decision point's beams: their cells are all in the fold of all of them
    assert crossed.sum() > 500 and ended.sum() > 100
    assert not (crossed & ~explorer.beam_crossed).any() and not (ended & ~explorer.beam_ended).any()
    fresh = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    fresh.points, fresh._view = explorer.points[::7], last
    fresh._mark_beams()
    assert (fresh.beam_crossed == crossed).all() and (fresh.beam_ended == ended).all()
