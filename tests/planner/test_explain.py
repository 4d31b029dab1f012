"""Route explanation: a plan read out as directions."""

import math

from services.planner.explain import directions


def test_an_l_shaped_route_reads_as_go_turn_left_go():
    route = [(0.0, 0.0), (5.0, 0.0), (10.0, 0.1), (10.0, 6.0), (10.1, 12.0)]
    assert directions(route, heading=0.0) == ["Go 10 m.", "Turn left and go 12 m.", "You have arrived."]


def test_a_walker_facing_the_other_way_is_told_to_turn_around_first():
    said = directions([(0.0, 0.0), (8.0, 0.0)], heading=math.pi)
    assert said[0] == "Turn around." and said[1] == "Go 8 m."


def test_passages_are_named_and_a_short_plan_is_already_there():
    said = directions([(0.0, 0.0), (6.0, 0.0), (6.0, -4.0)], heading=0.0,
                      passage_of=lambda x, y: 2 if y > -0.5 else None)
    assert said[:2] == ["Go 6 m along passage 2.", "Turn right and go 4 m."]
    assert directions([(1.0, 1.0), (1.2, 1.0)]) == ["You are there."]
