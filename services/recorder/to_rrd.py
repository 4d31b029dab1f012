"""A bus recording as a Rerun recording: the robot and its scans from the views, the skeleton
versions, the plans, the arbiter's decisions and every service's liveliness, on the same
`step` / `sim_time` timelines and entity paths the live services log to."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from shared.bag import BagSample
from shared.logging import Recording
from shared.messages import DecisionRecord, MessageError, PlanRecord, SkeletonUpdate, View, WorldInfo, decode

LIVELINESS = "bus/liveliness"


def bag_to_rrd(samples: Iterable[BagSample], out: str, world=None, radius_m: float = 0.4) -> dict:
    """Write `out`; returns how many samples of each sort went in (and how many did not decode)."""
    rec: Recording | None = None
    counts = {"views": 0, "skeletons": 0, "plans": 0, "decisions": 0, "liveliness": 0, "other": 0, "malformed": 0}
    step, sim_time = 0, 0.0
    target = None
    for s in samples:
        if rec is None:
            run_id = s.key.split("/")[1] if s.key.count("/") >= 2 else "replay"
            rec = Recording(run_id, rrd_path=out)
            if world is not None:
                rec.walls(world.segments)
                rec.targets(world.targets)
        name = "/".join(s.key.split("/")[2:])
        try:
            if s.kind == "liveliness":
                rec.set_time(step, sim_time)
                rec.event(f"{name}: {s.payload.decode(errors='replace')}", path=LIVELINESS,
                          level="INFO" if s.payload == b"put" else "WARN")
                counts["liveliness"] += 1
            elif name == "sim/view":
                v = decode(s.payload, View)
                step, sim_time = v.step, v.sim_time_s
                rec.set_time(step, sim_time)
                p = v.pose
                rec.robot(p.x, p.y, p.theta, radius_m)
                rec.scan(p.x, p.y, p.theta, v.ranges_array().astype(np.float64), v.angles(), v.range_max)
                counts["views"] += 1
            elif name == "explorer/skeleton":
                m = decode(s.payload, SkeletonUpdate)
                rec.set_time(m.step, m.sim_time_s)
                centres = np.array([[r.x, r.y, r.radius] for r in m.regions], dtype=np.float64).reshape(-1, 3)
                rec.skeleton(centres, [[(e.ax, e.ay), (e.bx, e.by)] for e in m.edges])
                counts["skeletons"] += 1
            elif name == "planner/plans":
                m = decode(s.payload, PlanRecord)
                target = (m.request.target.x, m.request.target.y)
                rec.set_time(step, sim_time)
                rec.plan(target, [(w.x, w.y) for w in m.reply.waypoints])
                counts["plans"] += 1
            elif name == "arbiter/decision":
                m = decode(s.payload, DecisionRecord)
                rec.set_time(m.step, sim_time)
                rec.decision(m.tier, m.advisor, str(m.action), m.reason)
                counts["decisions"] += 1
            elif name == "sim/world":
                decode(s.payload, WorldInfo)
                counts["other"] += 1
            else:
                counts["other"] += 1
        except MessageError:
            counts["malformed"] += 1
    if rec is None:
        rec = Recording("empty", rrd_path=out)
    rec.close()
    return counts
