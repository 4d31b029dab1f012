"""A bus recording made in one process: an exploration's views and skeleton versions, a plan and
a decision, as the samples `semaforr record` would have written (no Zenoh, no files)."""

from __future__ import annotations

from dataclasses import dataclass

from shared.bag import BagSample
from shared.config import Config
from shared.messages import (Action, DecisionRecord, PlanRecord, PlanReply, PlanRequest, Point, View, WorldInfo,
                             encode)

RUN = "t1"


@dataclass
class Recorded:
    samples: list[BagSample]
    views: list[View]
    explorer: object  # the live HLCExplorer, as exploration left it
    world: object
    config: Config


def explored_recording(world_name: str = "corridor", minutes: float = 1.0) -> Recorded:
    from services.explorer.run import run_exploration
    from services.simulator.client import LocalSim
    from services.simulator.core import Simulator
    from worlds import load_world

    cfg = Config()
    cfg.explorer.minutes = minutes
    world = load_world(world_name, cfg.robot.radius_m)
    samples: list[BagSample] = []
    views: list[View] = []

    def put(name: str, msg) -> None:
        t = len(samples)
        samples.append(BagSample(f"semaforr/{RUN}/{name}", encode(msg), "msgpack", t, t, "put", t))

    class Recording(LocalSim):  # every view the simulator sends, on sim/view
        def reset(self, *a, **k):
            views.append(super().reset(*a, **k))
            put("sim/view", views[-1])
            return views[-1]

        def act(self, step, action):
            views.append(super().act(step, action))
            put("sim/view", views[-1])
            return views[-1]

    class Publisher:  # every skeleton version, on explorer/skeleton
        class counters:
            step = 0

        def publish(self, msg):
            put("explorer/skeleton", msg)

    sim = Recording(Simulator(world, cfg), RUN)
    put("sim/world", WorldInfo(world.name, *map(float, world.bounds)))
    core, last, _ = run_exploration(sim, cfg, RUN, publisher=Publisher())
    start, target = Point(last.pose.x, last.pose.y), Point(world.start.x, world.start.y)
    put("planner/plans", PlanRecord(PlanRequest(RUN, start, target),
                                    PlanReply(True, waypoints=[start, Point(start.x + 1.0, start.y), target])))
    put("arbiter/decision", DecisionRecord(RUN, last.step, 0, Action("forward", 2), 3, "Greedy", "votes 4.5"))
    return Recorded(samples, views, core, world, cfg)
