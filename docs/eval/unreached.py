"""Why an unreachable target is not given up early: where the sensed map still has a way.

    python docs/eval/unreached.py WORLD X Y [--seed S] [--ablation] [--png OUT.png]

Explores (unless `--ablation`), then sends the robot to the one target (X, Y) in the default
profile, as `semaforr run` does, until it is reached, given up or out of actions. Then it prints
who decided the actions, whether the walls seen so far enclose the target, and how much of the
cheapest way still left to it (FindAWay's whole-map search) runs through cells no beam crossed;
`--clearances` tests the enclosure again with the walls grown by other margins; `--png` draws the sensed map (seen grey, walls black), the robot's path (blue) and that way
(red). Evaluation only: the robot never sees the true map, and neither does this script.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np
from PIL import Image, ImageDraw

from services.arbiter import run as wiring
from shared.config import load_config
from worlds import load_world


def draw(sensed, path, way, out: str) -> None:
    img = np.full(sensed.shape + (3,), 255, np.uint8)
    img[sensed.seen] = (200, 200, 200)
    img[sensed.hit] = (0, 0, 0)
    im = Image.fromarray(img[::-1])
    pen = ImageDraw.Draw(im)
    h = sensed.shape[0]

    def px(x, y):
        return (x - sensed.origin[0]) / sensed.cell, h - (y - sensed.origin[1]) / sensed.cell

    for line, colour, width in ((path, (0, 0, 255), 2), (way, (255, 0, 0), 3)):
        if len(line) > 1:
            pen.line([px(*p) for p in line], fill=colour, width=width)
    im.save(out)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("world")
    ap.add_argument("x", type=float)
    ap.add_argument("y", type=float)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ablation", action="store_true")
    ap.add_argument("--png", default="")
    ap.add_argument("--clearances", default="", help="also test the enclosure with the walls grown by each of "
                    "these (m, comma-separated; the map's own is the route's clearance, 0.3)")
    args = ap.parse_args(argv)
    cfg = load_config(None, [], None)
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    target = (args.x, args.y)
    explored = wiring.explore(world, cfg, args.seed, args.ablation)
    sim, panel, nav = wiring.wire_travel(world, cfg, explored, args.seed, "unreached")
    view = explored.view
    nav.begin(target, view)
    deciders: collections.Counter = collections.Counter()
    path = [(view.pose.x, view.pose.y)]
    while (action := nav.decide(view)) is not None:
        deciders[nav.last_decision.advisor] += 1
        view = sim.act(view.step, action)
        path.append((view.pose.x, view.pose.y))
    record = nav.records[-1]
    sensed, here = panel.sensed, (view.pose.x, view.pose.y)
    within = 0.8 * cfg.navigation.reached_within_m
    field = sensed.cost_to_go(here, target, within, whole=True)
    way = field.downhill(here) if field is not None else []
    unseen = sum(not sensed.seen[tuple(int(v) for v in sensed.cell_of(x, y))] for x, y in way)
    print(f"target ({args.x:g}, {args.y:g}): reached {record.reached} after {record.actions} actions "
          f"({record.reason}); ended at ({here[0]:.2f}, {here[1]:.2f})")
    print("decided by: " + ", ".join(f"{k} {v}" for k, v in deciders.most_common()))
    print(f"the seen walls enclose it: {sensed.enclosed(here, target, within)}; the way left: "
          f"{len(way)} cells of {sensed.cell:g} m, {unseen} of them never crossed by a beam")
    for c in [float(v) for v in args.clearances.split(",") if v]:
        own, sensed.clearance = sensed.clearance, c
        print(f"  walls grown by {c:g} m: enclose it: {sensed.enclosed(here, target, within)}")
        sensed.clearance = own
    if args.png:
        draw(sensed, path, way, args.png)
        print(f"picture: {args.png}")


if __name__ == "__main__":
    main()
