"""A bus recording as a ROS 2 bag (`semaforr rosbag`, `up --ros2-bag`, `record --ros2-bag`).

The topics are those of `ros2.py`. What the bus does not carry is rebuilt from what it does,
with the run's own cores: the sensed map from every view (the advisors' `SensedMap`), and the
passage grid by following the exploration's views with an HLC explorer under the run's config
(`semaforr explorer --follow` does the same) up to the view of the final skeleton, so the bag's
`/passages` is the grid the live explorer built. Give the run's `--profile` / `--set`: the
follower checks itself against the recorded final skeleton (`followed_skeleton_matches`). Both grids are published every `map_every_s` simulated seconds, when
exploration ends, and (the map) at the end of the run.
"""

from __future__ import annotations

from typing import Iterable

from shared.bag import BagSample, puts
from shared.config import Config
from shared.messages import DecisionRecord, MessageError, PlanRecord, SkeletonUpdate, View, WorldInfo, decode

from . import ros2


def bag_to_ros2(samples: Iterable[BagSample], out: str, config: Config | None = None, map_every_s: float = 10.0,
                map_cell_m: float = 0.1, world=None) -> dict:
    """Write `out`; returns the messages written per topic (and the samples that did not decode)."""
    import copy

    from services.advisors.sensed import SensedMap
    from services.explorer.core import HLCExplorer

    samples = list(samples)
    final = _final_skeleton(samples)
    cfg = copy.deepcopy(config or Config())
    if final is not None:  # the recording says where exploration ended, whatever the time limit was
        cfg.explorer.minutes = max(cfg.explorer.minutes, final.sim_time_s / 60.0 + 1.0)
    bag = ros2.Ros2BagWriter(out)
    sensed = explorer = None
    bounds = None if world is None else world.bounds
    last: View | None = None
    sim_time, next_map = 0.0, 0.0
    malformed = 0

    def grids(t: float, passages: bool) -> None:
        if sensed is not None:
            bag.write("/map", ros2.occupancy_grid(t, ros2.sensed_cells(sensed.hit, sensed.seen), sensed.origin,
                                                  sensed.cell), t)
        if passages and explorer is not None:
            g = explorer.grid
            bag.write("/passages", ros2.occupancy_grid(t, ros2.passage_cells(g.labels), (g.x0, g.y0), g.cell), t)

    try:
        for name, s in puts(samples):
            try:
                if name == "sim/world" and bounds is None:
                    bounds = decode(s.payload, WorldInfo).bounds
                elif name == "sim/view":
                    v = decode(s.payload, View)
                    if last is not None and v.step <= last.step:
                        continue  # a view seen again (a history page, a replay): nothing new
                    if bounds is not None and sensed is None:
                        sensed = SensedMap(bounds, cell_m=map_cell_m)
                        explorer = HLCExplorer(bounds, cfg)
                    sim_time = v.sim_time_s
                    bag.write("/tf", ros2.tf_of(v), sim_time)
                    bag.write("/scan", ros2.scan_of(v, 1.0 / cfg.laser.views_per_s), sim_time)
                    bag.write("/odom", ros2.odometry_of(v, last), sim_time)
                    last = v
                    if sensed is not None:
                        sensed.observe(v)
                        exploring = not explorer.done
                        if exploring:
                            explorer.decide(v)  # follows: the action is what the live explorer chose
                            if final is not None and v.step >= final.step and not explorer.done:
                                explorer.end("the recorded exploration ended here")
                        if sim_time >= next_map or (exploring and explorer.done):
                            grids(sim_time, passages=exploring)
                            next_map = sim_time + map_every_s
                elif name == "explorer/skeleton":
                    m = decode(s.payload, SkeletonUpdate)
                    bag.write("/skeleton", ros2.skeleton_markers(m), max(m.sim_time_s, sim_time))
                elif name == "planner/plans":
                    m = decode(s.payload, PlanRecord)
                    bag.write("/goal", ros2.goal_of(m, sim_time), sim_time)
                    bag.write("/plan", ros2.path_of(m, sim_time), sim_time)
                elif name == "arbiter/decision":
                    bag.write("/decisions", ros2.decision_of(decode(s.payload, DecisionRecord), sim_time), sim_time)
            except MessageError:
                malformed += 1
        grids(sim_time, passages=False)
    finally:
        bag.close()
    out = {**dict(sorted(bag.counts.items())), "malformed": malformed}
    if final is not None and explorer is not None:
        out["followed_skeleton_matches"] = (len(explorer.skeleton.regions), len(explorer.skeleton.edges)) == (
            len(final.regions), len(final.edges))
    return out


def _final_skeleton(samples: list[BagSample]) -> SkeletonUpdate | None:
    for s in reversed(samples):
        if s.kind == "put" and s.key.endswith("/explorer/skeleton"):
            try:
                m = decode(s.payload, SkeletonUpdate)
            except MessageError:
                continue
            if m.final:
                return m
    return None


def recording_to_ros2(path: str, out: str, config: Config | None = None, world=None) -> dict:
    """A recording file (`semaforr record`) as a ROS 2 bag."""
    from shared.bag import read_bag

    return bag_to_ros2(read_bag(path), out, config, world=world)
