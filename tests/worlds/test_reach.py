import numpy as np

from worlds.model import StartPose, World
from worlds.reach import body_space, reachable


def test_a_doorway_narrower_than_the_body_keeps_the_far_room_out_of_reach():
    # two rooms joined by a doorway in the wall x = 10; the body is 0.8 m wide
    def rooms(door):
        lo, hi = 5.0 - door / 2, 5.0 + door / 2
        segs = [[0, 0, 20, 0], [20, 0, 20, 10], [20, 10, 0, 10], [0, 10, 0, 0], [10, 0, 10, lo], [10, hi, 10, 10]]
        return World("rooms", np.array(segs, float), StartPose(5, 5, 0), (0, 0, 20, 10))

    far = [(15.0, 5.0)]
    assert reachable(body_space(rooms(0.85), 0.4), far) == [True]   # 2.5 cm to spare each side
    assert reachable(body_space(rooms(0.78), 0.4), far) == [False]  # 1 cm too narrow
    assert reachable(body_space(rooms(0.85), 0.4), [(-5.0, 5.0)]) == [False]  # outside the walls
