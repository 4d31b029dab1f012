"""The rest of the authors' catalogue, each advisor in a situation it was made for: the tier-3
advisors that use the spatial model learned in travel (each in its linear and rotation form),
and the tier-1 rescues BehindYou and Doorway. Views come from the simulator in tiny worlds;
the spatial models are built by hand."""

import math

import numpy as np
import pytest

from services.advisors.panel import situation as situation_of
from services.advisors.registry import advisor_class
from services.arbiter.core import Arbiter
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Action, Pose
from shared.spatial import Conveyors, Door, Exit, SpatialModel, Trail
from tests.helpers.simulation import box_world

CFG = Config()
ROOM = box_world(20.0, 20.0)
# a wall down from the top at x = 12 hides what lies behind it from the room's lower left
WALLED_ROOM = box_world(20.0, 20.0, extra=[[12.0, 8.0, 12.0, 20.0]])
# a wall across at x = 10 with a 1.2 m doorway from y = 4 to y = 5.2
DOOR_WALL = box_world(20.0, 10.0, extra=[[10.0, 0.0, 10.0, 4.0], [10.0, 5.2, 10.0, 10.0]])
_SIMS: dict[int, Simulator] = {}

F = [Action("forward", k) for k in range(6)]  # 0.1, 0.2, 0.4, 0.8, 1.6, 3.2 m
L = [Action("left", k) for k in range(4)]  # 5, 15, 45, 90 degrees
R = [Action("right", k) for k in range(4)]
PAUSE = Action("pause", 0)
VOTERS = ["UnlikelyField", "UnlikelyFieldRotation", "ConveyLinear", "ConveyRotation", "TrailerLinear",
          "TrailerRotation", "LeastAngle", "LeastAngleRotation"]


def situation(world, x, y, theta, target, **kw):
    sim = _SIMS.setdefault(id(world), Simulator(world, CFG))
    return situation_of(sim.reset("t", Pose(x, y, theta)), target, CFG, **kw)


def comments(name, s) -> dict:
    return dict(zip(s.actions, advisor_class(name)().comment(s, s.actions)))


def best(c: dict, kinds) -> Action:
    return max((a for a in c if a.kind in kinds), key=lambda a: c[a])


def grid(cells: dict, cell_m=2.0, n=10) -> Conveyors:
    counts = np.zeros((n, n), dtype=int)
    for (i, j), v in cells.items():
        counts[i, j] = v
    return Conveyors(0.0, 0.0, cell_m, counts)


# -- the situations ---------------------------------------------------------------------------

def crossed_hallway(theta):
    """A 20 m room where earlier trails all crossed one band, y in [8, 10) (a hallway through it);
    the robot stands at (5, 5)."""
    model = SpatialModel(conveyors=grid({(i, 4): 5 for i in range(10)}))
    return situation(ROOM, 5.0, 5.0, theta, (18.0, 18.0), model=model)


def trail_past_a_wall():
    """A trail runs from the room's lower left up behind the wall to the target; its last marker
    is hidden behind the wall."""
    trail = Trail((16.0, 15.0), ((4.0, 5.0), (8.0, 6.0), (11.0, 7.0), (14.0, 12.0)))
    return situation(WALLED_ROOM, 3.0, 5.0, 0.0, (16.0, 15.0), model=SpatialModel(trails=[trail]))


def room_with_three_doors(theta=math.pi / 2, target=(16.0, 12.0)):
    """The robot in a region (a room) with doors north, east and west; the target lies to the
    east-north-east, in another region."""
    regions = np.array([[5.0, 5.0, 3.0], [15.0, 13.0, 3.0]])
    doors = [Door(0, 5.0, 8.0, 1.0, (0,)), Door(0, 8.0, 5.0, 1.0, (1,)), Door(0, 2.0, 5.0, 1.0, (2,))]
    exits = [Exit(5.0, 8.0, 0, 1), Exit(8.0, 5.0, 0, 1), Exit(2.0, 5.0, 0, 1)]
    return situation(ROOM, 5.0, 5.0, theta, target, regions=regions, model=SpatialModel(exits=exits, doors=doors))


def dead_end_ahead():
    """A hallway region at (5, 10); straight ahead, on the line to the target, a region the robot
    has only ever left back toward the hallway: a dead end."""
    regions = np.array([[5.0, 10.0, 1.5], [9.0, 10.0, 2.0], [18.0, 10.0, 2.0]])
    exits = [Exit(6.5, 10.0, 0, 1), Exit(5.0, 11.5, 0, 2), Exit(7.0, 10.0, 1, 0), Exit(9.0, 12.0, 1, 0)]
    return situation(ROOM, 5.0, 10.0, 0.0, (18.0, 10.0), regions=regions, model=SpatialModel(exits=exits))


# -- tier 3 -----------------------------------------------------------------------------------

def test_convey_prefers_the_hallway_trails_have_crossed():
    facing_north = comments("ConveyLinear", crossed_hallway(math.pi / 2))
    assert best(facing_north, ["forward"]) == F[5]  # 3.2 m ends at y = 8.2, in the band
    assert facing_north[F[5]] > facing_north[F[4]]  # 1.6 m stops short of it
    facing_east = comments("ConveyRotation", crossed_hallway(0.0))
    assert best(facing_east, ["left", "right"]) == L[3]  # heading north runs into the band
    assert facing_east[L[3]] > facing_east[R[3]]


def test_trailer_heads_for_the_farthest_marker_it_can_see():
    s = trail_past_a_wall()
    trailer = advisor_class("TrailerRotation")()
    assert trailer.marker(s) == (11.0, 7.0)  # (14, 12) lies behind the wall
    c = comments("TrailerRotation", s)
    assert best(c, ["left", "right"]) == L[1]  # the marker lies 14 degrees to the left
    linear = comments("TrailerLinear", s)
    assert best(linear, ["forward"]) == F[5]


def test_trailer_ignores_a_trail_that_leads_away_from_the_target():
    s = trail_past_a_wall()
    s.target = (1.0, 1.0)  # behind the robot: following the trail either way is no help
    c = comments("TrailerLinear", s)
    assert len(set(c.values())) == 1


def test_least_angle_leaves_the_room_by_the_exit_nearest_the_target():
    s = room_with_three_doors()
    assert advisor_class("LeastAngle")().way_out(s) == (8.0, 5.0)  # east: 32 degrees off the target's direction
    c = comments("LeastAngleRotation", s)
    assert best(c, ["left", "right"]) == R[3]  # facing north, the east door is 90 degrees to the right
    facing_east = comments("LeastAngle", room_with_three_doors(theta=0.0))
    assert best(facing_east, ["forward"]) == F[5]  # 3 m ahead: 3.2 m overshoots it least


def test_least_angle_has_no_opinion_in_the_region_that_holds_the_target():
    s = room_with_three_doors(target=(6.0, 6.0))
    for name in ("LeastAngle", "LeastAngleRotation"):
        assert len(set(comments(name, s).values())) == 1


def test_unlikely_field_avoids_a_dead_end_room():
    s = dead_end_ahead()
    greedy = comments("Greedy", s)
    linear = comments("UnlikelyField", s)
    assert best(greedy, ["forward"]) == F[5]  # straight for the target, into the dead end
    assert best(linear, ["forward"]) == F[3]  # 0.8 m stops short of it
    rotation = comments("UnlikelyFieldRotation", s)
    assert {best(rotation, ["left"]), best(rotation, ["right"])} == {L[2], R[2]}  # 45 degrees round it
    assert rotation[L[2]] > rotation[L[0]]


def test_unlikely_field_says_nothing_without_a_dead_end():
    s = dead_end_ahead()
    s.model = SpatialModel(exits=s.model.exits[:2])  # the hallway's exits only: no dead end known
    assert len(set(comments("UnlikelyField", s).values())) == 1


@pytest.mark.parametrize("name", VOTERS)
@pytest.mark.parametrize("model", [None, SpatialModel()], ids=["no model", "empty model"])
def test_without_a_model_the_catalogue_has_no_opinion(name, model):
    s = room_with_three_doors()
    s.model = model
    assert len(set(comments(name, s).values())) == 1  # all equal: normalised to 0, no influence


FORMS = [("UnlikelyField", dead_end_ahead), ("UnlikelyFieldRotation", dead_end_ahead),
         ("ConveyLinear", lambda: crossed_hallway(math.pi / 2)), ("ConveyRotation", lambda: crossed_hallway(0.0)),
         ("TrailerLinear", trail_past_a_wall), ("TrailerRotation", trail_past_a_wall),
         ("LeastAngle", lambda: room_with_three_doors(theta=0.0)), ("LeastAngleRotation", room_with_three_doors)]


@pytest.mark.parametrize("name, make", FORMS, ids=[n for n, _ in FORMS])
def test_each_form_judges_its_own_actions_and_leaves_the_others_neutral(name, make):
    s = make()
    c = comments(name, s)
    judged = ["left", "right"] if name.endswith("Rotation") else ["forward"]
    mine = [c[a] for a in c if a.kind in judged]
    others = {c[a] for a in c if a.kind not in judged}
    assert max(mine) > min(mine)  # it has an opinion here
    assert others == {min(mine)}  # the rest tie with the judged actions it likes least


# -- tier 1 -----------------------------------------------------------------------------------

def test_behind_you_turns_back_to_a_waypoint_just_passed():
    plan = dict(waypoints=[(9.0, 10.3), (5.0, 14.0)], next_waypoint=0)
    s = situation(ROOM, 10.0, 10.0, 0.0, (5.0, 18.0), **plan)  # the waypoint lies 1 m behind, a little left
    rule = advisor_class("BehindYou")()
    ruling = rule.rule(s)
    assert ruling.mandate == L[3] and "waypoint 0 just passed" in ruling.reason
    # turned 90 degrees, it lies in front (73 degrees left): Enforcer takes it from here
    s = situation(ROOM, 10.0, 10.0, math.pi / 2, (5.0, 18.0), previous=L[3], **plan)
    assert rule.rule(s).mandate is None


def test_behind_you_turns_back_only_once_for_one_waypoint():
    plan = dict(waypoints=[(9.0, 10.3)], next_waypoint=0)
    rule = advisor_class("BehindYou")()
    assert rule.rule(situation(ROOM, 10.0, 10.0, 0.0, (5.0, 18.0), **plan)).mandate == L[3]
    # the turn came up short (it slipped to 29 degrees): the waypoint is still behind, but it has had its turn
    s = situation(ROOM, 10.0, 10.0, 0.5, (5.0, 18.0), previous=L[3], **plan)
    assert rule.rule(s).mandate is None
    assert advisor_class("BehindYou")().rule(s).mandate is not None  # a rule that had not turned yet would


def test_behind_you_leaves_a_waypoint_ahead_or_far_behind_alone():
    rule = advisor_class("BehindYou")()
    ahead = situation(ROOM, 10.0, 10.0, 0.0, (5.0, 18.0), waypoints=[(11.5, 10.0)])
    far = situation(ROOM, 10.0, 10.0, 0.0, (5.0, 18.0), waypoints=[(5.0, 10.0)])
    assert rule.rule(ahead).mandate is None and rule.rule(far).mandate is None


def test_behind_you_never_decides_when_its_turn_is_vetoed():
    s = situation(ROOM, 10.0, 10.0, 0.0, (5.0, 18.0), waypoints=[(9.0, 10.5)], previous=R[1])
    rulings = [(name, advisor_class(name)().rule(s)) for name in ("NotOpposite", "BehindYou")]
    assert rulings[1][1].mandate == L[3] and L[3] in rulings[0][1].vetoes  # undoing the last right turn
    decision = Arbiter(seed=0).resolve(s.actions, rulings, [(1.0, np.arange(len(s.actions), dtype=float))], 3)
    assert decision.tier == 3 and decision.action.kind != "left"


def doorway(y, theta=0.0, **kw):
    """2 m before the doorway in the wall at x = 10, in a room (region 0) whose door is there."""
    model = SpatialModel(exits=[Exit(9.0, 4.6, 0, 1)], doors=[Door(0, 9.0, 4.6, 1.2, (0,))])
    return situation(DOOR_WALL, 8.0, y, theta, (18.0, 5.0), regions=np.array([[6.0, 4.6, 3.0]]), model=model, **kw)


def test_doorway_moves_to_the_roomier_side_before_a_door():
    rule = advisor_class("Doorway")()
    low = rule.rule(doorway(4.3))  # 0.3 m below the doorway's middle: the body would catch the lower jamb
    assert low.mandate == L[0] and "door" in low.reason
    high = rule.rule(doorway(4.9))
    assert high.mandate == R[0]
    # turned, the straight run passes the doorway: it has nothing more to say
    assert rule.rule(doorway(4.3, math.radians(5.0), previous=L[0])).mandate is None


def test_doorway_says_nothing_when_the_way_through_is_clear_or_blocked():
    rule = advisor_class("Doorway")()
    assert rule.rule(doorway(4.6)).mandate is None  # in the middle: it passes as it is
    assert rule.rule(doorway(2.0, math.radians(-25.0))).mandate is None  # no door ahead
    into_the_wall = SpatialModel(doors=[Door(0, 9.0, 2.0, 1.0, ())])  # a "door" the wall blocks on both sides
    s = situation(DOOR_WALL, 8.0, 2.0, 0.0, (18.0, 5.0), regions=np.array([[6.0, 2.0, 3.0]]), model=into_the_wall)
    assert rule.rule(s).mandate is None


def test_doorway_stops_after_a_few_repositionings_for_one_door():
    rule = advisor_class("Doorway")()
    mandates = []
    for _ in range(6):  # the turn is carried out, but (here) the robot never moves: it must not turn forever
        r = rule.rule(doorway(4.3, previous=mandates[-1] if mandates else None))
        if r.mandate is None:
            break
        mandates.append(r.mandate)
    assert len(mandates) == rule.params.moves_per_door


# -- in a run ---------------------------------------------------------------------------------

def test_a_short_run_in_the_small_office_consults_the_whole_catalogue(monkeypatch):
    """Listed in the config, every new advisor is built into the panel and consulted during
    travel. Travel does not learn the model yet (issue 13, item 1), so the panel is handed one
    by hand: a trail through the targets and conveyors along it."""
    from services.advisors.panel import Panel
    from services.arbiter import run as arbiter_run
    from shared.config import TIER1, TIER3, apply_overrides
    from worlds import load_world

    world = load_world("small-office")
    targets = world.targets["task-1"][:5]
    x0, y0, x1, y1 = world.bounds
    conveyors = Conveyors(x0, y0, 2.0, np.zeros((int((x1 - x0) // 2) + 1, int((y1 - y0) // 2) + 1), dtype=int))
    line = [(world.start.x, world.start.y)] + [tuple(t) for t in targets]
    for (ax, ay), (bx, by) in zip(line, line[1:]):
        for u in np.linspace(0.0, 1.0, 50):
            c = conveyors.cell(ax + u * (bx - ax), ay + u * (by - ay))
            if c is not None:
                conveyors.counts[c] += 1
    model = SpatialModel(trails=[Trail(tuple(targets[-1]), tuple((float(x), float(y)) for x, y in line))],
                         conveyors=conveyors)
    replies = []

    class Recording(Panel):
        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            self.model = model

        def advise(self, req, view):
            replies.append(super().advise(req, view))
            return replies[-1]

    monkeypatch.setattr(arbiter_run, "Panel", Recording)
    # without FindAWay, which takes nearly every decision in the small office since it chooses among
    # the actions the rules before it leave standing, so that the vote is reached in five targets
    tier1 = TIER1[:TIER1.index("Enforcer")] + ["BehindYou", "Doorway"] + \
        [name for name in TIER1[TIER1.index("Enforcer"):] if name != "FindAWay"]
    cfg = apply_overrides(Config(), ["explorer.minutes=1", "navigation.actions_per_target=150",
                                     f"advisors.tier1=[{', '.join(tier1)}]",
                                     f"advisors.tier3=[{', '.join(TIER3 + VOTERS)}]"])
    result = arbiter_run.run_task(world, cfg, targets, seed=0)
    assert result["targets_total"] == 5 and len(replies) > 0
    ruled = {r.advisor for reply in replies for r in reply.rulings}
    assert {"BehindYou", "Doorway"} <= ruled
    voted = [reply for reply in replies if reply.comments]
    assert voted and all({c.advisor for c in reply.comments} >= set(VOTERS) for reply in voted)
    opinions = {c.advisor for reply in voted for c in reply.comments
                if len(set(np.frombuffer(c.values, dtype="<f8"))) > 1}
    assert {"ConveyLinear", "ConveyRotation", "TrailerLinear", "TrailerRotation"} & opinions


def test_conveyor_strengths_of_many_points_match_one_at_a_time():
    conveyors = grid({(1, 1): 3, (2, 4): 6, (9, 9): 1})
    xs, ys = np.random.default_rng(0).uniform(-3.0, 23.0, size=(2, 400))  # some fall off the grid
    assert np.array_equal(conveyors.strengths(xs, ys), [conveyors.strength(x, y) for x, y in zip(xs, ys)])


def test_the_catalogue_cost_on_a_gcworld_situation_is_printed(capsys):
    """Not a timed assertion: `python -m tests.advisors.catalogue_cost` prints what each costs."""
    from tests.advisors import catalogue_cost

    catalogue_cost.main(["3"])
    out = capsys.readouterr().out
    assert all(name in out for name in catalogue_cost.CATALOGUE)
