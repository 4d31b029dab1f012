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


def test_near_finds_what_a_search_over_every_reachable_centre_finds():
    segs = [[0, 0, 8, 0], [8, 0, 8, 6], [8, 6, 0, 6], [0, 6, 0, 0], [4, 0, 4, 2.5], [4, 3.5, 4, 6], [2, 2, 2.6, 2.6]]
    space = body_space(World("box", np.array(segs, float), StartPose(1, 1, 0), (0, 0, 8, 6)), 0.4, 0.05)
    rows, cols = np.nonzero(space.mask)
    centres = np.stack([space.origin[0] + (cols + 0.5) * 0.05, space.origin[1] + (rows + 0.5) * 0.05], 1)
    rng = np.random.default_rng(2)
    for x, y, within in zip(rng.uniform(-1, 9, 300), rng.uniform(-1, 7, 300), rng.uniform(0.0, 1.5, 300)):
        slow = bool((np.hypot(centres[:, 0] - x, centres[:, 1] - y) <= within).any())
        assert space.near(x, y, within) == slow, (x, y, within)
        assert reachable(space, [(x, y)], within) == [slow]
    assert space.at(1.0, 1.0) and not space.at(0.1, 0.1) and not space.at(-3.0, 1.0)


def test_the_body_space_in_tiles_is_the_one_of_the_whole_grid_on_every_built_in_floor():
    from worlds import load_world
    from worlds.reach import body_space_reference

    for name in ("corridor", "small-office", "t-junction"):
        world = load_world(name, 0.4)
        whole = body_space_reference(world, 0.4)
        for tile in (37, 128):  # tiles far smaller than the floor, so walls cross many tile edges
            tiled = body_space(world, 0.4, tile=tile)
            assert tiled.origin == whole.origin and np.array_equal(tiled.mask, whole.mask), (name, tile)
        assert whole.mask.sum() > 1000  # a floor, not an empty mask that would match anything


def test_a_kept_body_space_is_taken_again_and_one_of_another_body_is_not(tmp_path):
    from worlds import load_world
    from worlds.reach import load_or_make, space_key

    world = load_world("corridor", 0.4)
    made = load_or_make(world, 0.4, 0.02, tmp_path)
    (kept,) = tmp_path.glob("body-space-*.npz")
    again = load_or_make(world, 0.4, 0.02, tmp_path)
    assert np.array_equal(again.mask, made.mask) and again.origin == made.origin and again.resolution == 0.02
    assert np.array_equal(made.mask, body_space(world, 0.4).mask)
    assert space_key(world, 0.3, 0.02) != space_key(world, 0.4, 0.02)
    load_or_make(world, 0.3, 0.02, tmp_path)  # a thinner body: computed and kept beside it
    assert len(list(tmp_path.glob("body-space-*.npz"))) == 2
    kept.write_bytes(b"not an npz")  # a damaged file is computed again, not trusted
    assert np.array_equal(load_or_make(world, 0.4, 0.02, tmp_path).mask, made.mask)
