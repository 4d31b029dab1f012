"""A run as a picture (`semaforr run ... --png FILE`, `semaforr arbiter ... --png FILE`): the walls,
the skeleton as the run left it (regions and edges, as the paper's Figure 4 draws them), the
exploration's path in grey, the travel in blue, and each target numbered in the task's order:
green where it was reached, red where it failed, with why ("3 (750 actions)", "3 (walled off)"). Pure drawing from what the Navigator holds; the
same picture in either wiring, since both hand it the same Navigator state.
"""

from __future__ import annotations


from services.explorer.figures import EDGE, REGION, skeleton_on
from worlds.model import World
from worlds.render import MapCanvas

EXPLORED = (160, 160, 160)
TRAVELLED = (30, 110, 200)
REACHED = (20, 150, 60)
FAILED = (215, 35, 35)
START = (110, 50, 170)  # not red: red is a failed target here


def _why(target: dict) -> str:
    """After a failed target's number: why it failed, in a word or two (the JSON has the whole reason)."""
    if target.get("reached"):
        return ""
    reason = target.get("reason", "")
    if "enclose" in reason:
        return " (walled off)"
    return f" ({target.get('actions', '?')} actions)" if reason.startswith("not reached") else ""


def run_png(world: World, nav, explored_positions: int, result: dict, out) -> tuple[int, int]:
    """Draw the run to `out` (PNG; a path or a binary file); returns its (width, height) in pixels. `explored_positions`:
    how many of `nav.path`'s first positions are the exploration's (0 for SemaFORR-A)."""
    canvas = MapCanvas(world, areas=False)
    canvas.walls()
    skeleton_on(canvas, nav.skeleton, width=1)
    path = list(nav.path)
    k = max(0, min(int(explored_positions), len(path)))
    if k:
        canvas.polyline(path[:k], EXPLORED, width=1, name="- exploration")
    if len(path) > k:
        canvas.polyline(path[max(0, k - 1):], TRAVELLED, width=2, name="- travel")
    arm = min(9.0, max(4.0, 0.3 * canvas.s))
    for i, t in enumerate(result.get("per_target", [])):
        colour = REACHED if t.get("reached") else FAILED
        cx, cy = (float(v) for v in canvas.px(*t["target"]))
        if t.get("reached"):
            canvas.draw.ellipse([cx - arm, cy - arm, cx + arm, cy + arm], outline=colour, width=3)
        else:
            canvas.draw.line([cx - arm, cy - arm, cx + arm, cy + arm], fill=colour, width=3)
            canvas.draw.line([cx - arm, cy + arm, cx + arm, cy - arm], fill=colour, width=3)
        canvas.draw.text((cx + arm + 2, cy - arm - 2), f"{i + 1}{_why(t)}", fill=colour, font=canvas.small)
    canvas.legend += [("o reached", REACHED), ("x failed", FAILED), ("o- start", START), ("regions", REGION),
                      ("edges", EDGE)]
    canvas.robot(world.start.x, world.start.y, world.start.theta, colour=START)
    who = "SemaFORR-A" if result.get("ablation") else "SemaFORR"
    caption = (f"{world.name}: {who}, {result.get('targets_reached', 0)} of {result.get('targets_total', 0)} "
               f"reached, travel {result.get('travel_time_s', 0.0):.0f} s")
    return canvas.save(out, caption)
