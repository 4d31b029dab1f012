"""What each advisor of the catalogue costs per decision, on a GCWorld-like situation: a real
view in GCWorld (gradcenter-5) and a spatial model of the size a 40-target task there learns
(411 regions, as the skeleton of a seed-1 run has; two exits and a door per region; 40 trails
of 12 markers; conveyors over the whole floor), with the robot in a dead-end region, a door
ahead, a trail in sight and a waypoint just passed, so every advisor takes its longest path.

    python -m tests.advisors.catalogue_cost [repeats] [world]

(the world: the built-in office-default, 110 m x 70 m like GCWorld, unless a path is given, e.g.
../shared/worlds/gradcenter-5)

prints the median microseconds of one `comment` (tier 3) or `rule` (tier 1) per advisor, each
on a fresh view, and of the ten together on one decision (the rotation forms share the turns'
free runs, the two Trailer forms their marker). Not
a timed assertion: the paper profile's whole decision must stay at or under 2 ms median, and
this says what each advisor adds to it.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import sys
import time

import numpy as np

from services.advisors.panel import situation
from services.advisors.registry import advisor_class
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Pose
from shared.spatial import Conveyors, Door, Exit, SpatialModel, Trail

WORLD = "office-default"
CATALOGUE = ["UnlikelyField", "UnlikelyFieldRotation", "ConveyLinear", "ConveyRotation", "TrailerLinear",
             "TrailerRotation", "LeastAngle", "LeastAngleRotation", "BehindYou", "Doorway"]
FOR_SCALE = ["Greedy", "ElbowRoom", "RegionLeaver", "Enforcer"]  # defaults, to compare with
# every rule and voter of a decision that comes to a vote in a paper-like profile (no FindAWay, no
# Unwedge), all consulted; the arbiter's own work is not counted
PAPER_LIKE = ["Victory", "AvoidObstacles", "NotOpposite", "Enforcer", "GetOut", "Greedy", "ElbowRoom", "BigStep",
              "Explorer", "GoAround", "RegionLeaver", "Enter"]


def gcworld_situation(seed: int = 0, world_spec: str = WORLD):
    from worlds import load_world

    cfg = Config()
    world = load_world(world_spec)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = world.bounds
    p = world.start
    heading = (math.cos(p.theta), math.sin(p.theta))
    # the robot's own region first (a dead end: left only back toward region 1), then the rest
    regions = [[p.x, p.y, 2.0]] + [[rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(0.6, 2.0)]
                                   for _ in range(410)]
    ahead = (p.x + 1.5 * heading[0], p.y + 1.5 * heading[1])
    exits = [Exit(*ahead, 0, 1), Exit(p.x - 1.5 * heading[0], p.y - 1.5 * heading[1], 0, 1)]
    doors = [Door(0, *ahead, 1.0, (0,))]
    for i in range(1, len(regions)):
        cx, cy, r = regions[i]
        for k in range(2):
            a = rng.uniform(0, 2 * math.pi)
            exits.append(Exit(cx + r * math.cos(a), cy + r * math.sin(a), i, int(rng.integers(0, len(regions)))))
        doors.append(Door(i, exits[-1].x, exits[-1].y, 1.0, (len(exits) - 1,)))
    trails = []
    for t in range(40):
        start = (p.x, p.y) if t == 0 else (rng.uniform(x0, x1), rng.uniform(y0, y1))
        steps = np.cumsum(rng.normal(0.0, 3.0, size=(12, 2)), axis=0)
        if t == 0:
            steps = np.outer(np.arange(1, 13), heading) * 2.0
        markers = tuple((float(start[0] + dx), float(start[1] + dy)) for dx, dy in steps)
        trails.append(Trail(markers[-1], markers))
    nx, ny = int((x1 - x0) // 2) + 1, int((y1 - y0) // 2) + 1
    conveyors = Conveyors(x0, y0, 2.0, rng.integers(0, 6, size=(nx, ny)))
    model = SpatialModel(version=1, exits=exits, doors=doors, trails=trails, conveyors=conveyors)
    view = Simulator(world, cfg).reset("cost", Pose(p.x, p.y, p.theta))
    behind = (p.x - 1.0 * heading[0] + 0.2 * heading[1], p.y - 1.0 * heading[1] - 0.2 * heading[0])
    target = trails[0].markers[-1]
    return situation(view, target, cfg, regions=np.array(regions), model=model, waypoints=[behind],
                     recent=[(p.x, p.y)] * 30)


def fresh(s):
    """The same decision in a new view object: what the advisors keep per view (the turns' free
    runs, Trailer's marker) is computed again, as it is at every real decision. The scan's
    points, which `shared.perception` keeps per scan and every decision computes once whichever
    advisors run, are not."""
    return dataclasses.replace(s, view=dataclasses.replace(s.view))


def median_us(names: list[str], s, repeats: int) -> float:
    """Median microseconds of asking each of `names`, in order, about one fresh decision."""
    advisors = [advisor_class(name)() for name in names]
    asks = [(lambda a: (lambda x: a.rule(x)))(a) if a.tier == 1 else (lambda a: (lambda x: a.comment(x, x.actions)))(a)
            for a in advisors]
    for ask in asks:
        ask(s)  # the model's caches are filled once per model version, not per decision
    times = []
    for _ in range(repeats):
        x = fresh(s)
        t = time.perf_counter()
        for ask in asks:
            ask(x)
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e6


def costs(repeats: int = 200, world: str = WORLD) -> dict[str, float]:
    s = gcworld_situation(world_spec=world)
    out = {name: median_us([name], s, repeats) for name in CATALOGUE + FOR_SCALE}
    out["the ten together"] = median_us(CATALOGUE, s, repeats)
    out["paper-like decision without them"] = median_us(PAPER_LIKE, s, repeats)
    out["paper-like decision with them"] = median_us(PAPER_LIKE + CATALOGUE, s, repeats)
    return out


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    repeats = int(argv[0]) if argv else 200
    for name, us in costs(repeats, argv[1] if len(argv) > 1 else WORLD).items():
        print(f"{name:34s} {us:8.1f} us{'  (default, for scale)' if name in FOR_SCALE else ''}")


if __name__ == "__main__":
    main()
