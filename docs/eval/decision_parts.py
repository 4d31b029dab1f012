"""How docs/eval/decision-speed.md was measured: CPU time of a decision's parts, run from the
repository's root.

    python docs/eval/decision_parts.py parts WORLD TARGETS [--noise realistic]
        the in-process run of `semaforr bench decide WORLD --targets TARGETS`, each decision and
        each of its parts (building the request, the situation, predicting the actions, every
        tier-1 rule and tier-3 comment) timed with time.process_time: medians over the
        decisions (CPU time, which another session's load inflates less than wall time; the
        timers themselves add a few microseconds a part)
    python docs/eval/decision_parts.py observe WORLD [--against REV] [--views N]
        SensedMap.observe at this checkout and at git revision REV (default main), on the first
        N views of an exploration (exact and --noise realistic): whether the two maps are equal
        to the bit, and CPU ms per view of each, three times alternately

An evaluation helper, not part of the system: nothing imports it.
"""

from __future__ import annotations

import argparse
import collections
import functools
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from services import console  # noqa: E402
from shared.config import noise_overrides  # noqa: E402
from worlds import load_world, task_targets  # noqa: E402


def config(noise):
    return console.config_of(argparse.Namespace(profile=None, set=noise_overrides(noise), config=None))


def parts(args) -> None:
    import services.advisors.panel as panel
    from services.arbiter import tasks
    from services.arbiter.run import explore, run_task

    cfg = config(args.noise)
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    targets = task_targets(world, args.targets, cfg.navigation)  # as `semaforr run` reads them
    clock = time.process_time
    current: dict[str, float] = collections.defaultdict(float)
    rows: list[dict] = []

    def timed(owner, name, label):
        f = getattr(owner, name)

        @functools.wraps(f)
        def g(*a, **k):
            t = clock()
            try:
                return f(*a, **k)
            finally:
                current[label] += clock() - t
        setattr(owner, name, g)

    timed(tasks.Navigator, "_request", "request")
    timed(panel, "situation_for", "situation")
    timed(panel, "predict", "predict")
    made = panel.Panel.__init__

    def init(self, *a, **k):
        made(self, *a, **k)
        for adv in self.tier1:
            timed(adv, "rule", "tier 1: " + adv.name)
        for adv, _ in self.tier3:
            timed(adv, "comment", "tier 3: " + adv.name)
    panel.Panel.__init__ = init
    decide = tasks.Navigator.decide

    def counted(self, view):
        current.clear()
        action = decide(self, view)
        if len(self.decision_s) > len(rows):
            rows.append({**current, "decision": self.decision_s[-1]})
        return action
    tasks.Navigator.decide = counted
    tasks.time = types.SimpleNamespace(perf_counter=clock)  # the decision's own timer in CPU time
    explored = explore(world, cfg, 0)
    result = run_task(world, cfg, targets, seed=0, explored=explored)
    print("trajectory_sha256", result["trajectory_sha256"], "targets reached", result["targets_reached"])
    for key in sorted({k for r in rows for k in r}):
        v = np.array([r.get(key, 0.0) for r in rows]) * 1e3
        print(f"{key:28s} median {np.median(v):.3f} ms  mean {v.mean():.3f} ms  (in {(v > 0).sum()} decisions)")


def observe(args) -> None:
    from services.advisors.panel import sensed_map
    from services.explorer.core import HLCExplorer
    from services.simulator.client import LocalSim
    from services.simulator.core import Simulator

    source = subprocess.run(["git", "show", f"{args.against}:services/advisors/sensed.py"], capture_output=True,
                            text=True, check=True).stdout
    old = types.ModuleType("sensed_then")
    exec(compile(source, f"{args.against}:services/advisors/sensed.py", "exec"), old.__dict__)
    for noise in (None, "realistic"):
        cfg = config(noise)
        world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
        sim = LocalSim(Simulator(world, cfg), "x")
        view = sim.reset(seed=0)
        core = HLCExplorer(world.bounds, cfg)
        views = [view]
        while len(views) < args.views and (action := core.decide(view)) is not None:
            view = sim.act(view.step, action)
            views.append(view)
        a = cfg.advisors

        def fresh(cls):
            return cls(world.bounds, a.sensed_cell_m, clearance_m=a.sensed_clearance_m,
                       occupied_ratio=a.sensed_occupied_ratio)
        now, then = sensed_map(cfg, world.bounds), fresh(old.SensedMap)
        for v in views:
            now.observe(v)
            then.observe(v)
        same = all(np.array_equal(getattr(now, k), getattr(then, k)) for k in ("hits", "passes", "hit", "seen"))
        print(f"noise {noise or 'none'}: {len(views)} views, maps equal to the bit: {same}")
        for _ in range(3):
            for cls, name in ((old.SensedMap, args.against), (type(now), "this checkout")):
                m = fresh(cls)
                t = time.process_time()
                for v in views:
                    m.observe(v)
                print(f"  {name}: {(time.process_time() - t) / len(views) * 1e3:.3f} ms CPU per view")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    a = sub.add_parser("parts")
    a.add_argument("world")
    a.add_argument("targets")
    a.add_argument("--noise", default=None)
    b = sub.add_parser("observe")
    b.add_argument("world")
    b.add_argument("--against", default="main")
    b.add_argument("--views", type=int, default=400)
    args = p.parse_args()
    (parts if args.what == "parts" else observe)(args)


if __name__ == "__main__":
    main()
