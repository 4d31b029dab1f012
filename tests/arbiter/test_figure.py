"""A run drawn as a picture (`semaforr run ... --png`): what a person looks at to see where the robot
went and which targets it reached."""

import numpy as np
from PIL import Image

from services.arbiter.figure import EXPLORED, FAILED, REACHED, TRAVELLED
from services.arbiter.run import run_task
from shared.config import Config
from worlds import load_world
from worlds.render import MapCanvas


def _near(img: np.ndarray, canvas: MapCanvas, point, colour, within_px: int = 14) -> int:
    """How many pixels of `colour` lie within `within_px` of the point (metres) in the picture."""
    cx, cy = (int(round(float(v))) for v in canvas.px(*point))
    box = img[max(0, cy - within_px):cy + within_px + 1, max(0, cx - within_px):cx + within_px + 1, :3]
    return int(np.all(box == np.array(colour, dtype=np.uint8), axis=-1).sum())


def test_a_run_drawn_as_a_picture_marks_the_reached_target_green_the_failed_one_red_and_shows_both_paths(tmp_path):
    world = load_world("small-office")
    cfg = Config()
    cfg.explorer.minutes = 1.0
    cfg.navigation.actions_per_target = 12
    near, far = (23.9, 12.0), (3.0, 17.0)  # near where a minute of exploring ends; across the floor
    out = tmp_path / "run.png"
    result = run_task(world, cfg, [near, far], seed=0, png=str(out))
    assert [t["reached"] for t in result["per_target"]] == [True, False]  # 12 actions do not cross the floor
    img = np.asarray(Image.open(out).convert("RGB"))
    canvas = MapCanvas(world, areas=False)  # the picture's own scale and size
    assert img.shape[1::-1] == canvas.size
    assert _near(img, canvas, near, REACHED) > 10 and _near(img, canvas, near, FAILED) == 0
    assert _near(img, canvas, far, FAILED) > 10 and _near(img, canvas, far, REACHED) == 0
    flat = img.reshape(-1, 3)
    for colour in (EXPLORED, TRAVELLED):  # exploration in grey, then the travel in blue
        assert np.all(flat == np.array(colour, dtype=np.uint8), axis=-1).sum() > 50, colour


def test_a_failed_targets_label_says_why_it_failed_in_a_word_or_two():
    from services.arbiter.figure import _why

    assert _why({"reached": True, "actions": 12}) == ""
    assert _why({"reached": False, "actions": 750, "reason": "not reached within 750 actions"}) == " (750 actions)"
    assert _why({"reached": False, "actions": 31,
                 "reason": "no way to the target: the walls the robot has seen enclose it"}) == " (walled off)"
