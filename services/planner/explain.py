"""A plan as directions a person can follow (the paper's discussion proposes route explanation).

Pure: the plan's waypoints (and the region each lies in) in, sentences out. Straight stretches
are merged (a bend under `STRAIGHT_DEG` keeps going), turns are named by their size, and each
stretch says how far it runs and, when the skeleton knows it, along which explored passage.
"""

from __future__ import annotations

import math

from shared.geometry import wrap_angle

STRAIGHT_DEG = 20.0
SLIGHT_DEG = 45.0
MIN_LEG_M = 2.0  # shorter steps between waypoints are folded into the next stretch


def _turn(deg: float) -> str:
    side = "left" if deg > 0 else "right"
    a = abs(deg)
    if a < SLIGHT_DEG:
        return f"bear {side}"
    if a < 135.0:
        return f"turn {side}"
    return "turn around"


def directions(waypoints: list[tuple[float, float]], heading: float | None = None,
               passage_of=None) -> list[str]:
    """Sentences from the first waypoint to the last. `heading` (radians) is the way the walker
    faces at the start; `passage_of(x, y)` names the explored passage a point lies on, or None."""
    pts = [waypoints[0]] if waypoints else []
    for p in waypoints[1:]:
        if math.dist(p, pts[-1]) >= MIN_LEG_M:
            pts.append(p)
    if len(pts) < 2:
        return ["You are there."]
    legs = []  # (heading, length, passage)
    for a, b in zip(pts, pts[1:]):
        h = math.atan2(b[1] - a[1], b[0] - a[0])
        name = passage_of((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) if passage_of else None
        if legs and abs(math.degrees(wrap_angle(h - legs[-1][0]))) < STRAIGHT_DEG and legs[-1][2] == name:
            ph, pl, pn = legs[-1]
            legs[-1] = (math.atan2(math.sin(ph) * pl + math.sin(h) * math.dist(a, b),
                                   math.cos(ph) * pl + math.cos(h) * math.dist(a, b)), pl + math.dist(a, b), pn)
        else:
            legs.append((h, math.dist(a, b), name))
    out = []
    for k, (h, length, name) in enumerate(legs):
        where = f" along passage {name}" if name is not None else ""
        if k == 0:
            if heading is not None and abs(math.degrees(wrap_angle(h - heading))) >= STRAIGHT_DEG:
                out.append(f"{_turn(math.degrees(wrap_angle(h - heading))).capitalize()}.")
            out.append(f"Go {length:.0f} m{where}.")
        else:
            out.append(f"{_turn(math.degrees(wrap_angle(h - legs[k - 1][0]))).capitalize()} and go {length:.0f} m{where}.")
    out.append("You have arrived.")
    return out
