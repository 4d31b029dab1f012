"""How docs/eval/zenoh-profile.md was measured: two small tools, run from the repository's root.

    python docs/eval/zenoh_profile.py spy PROFILE.txt DECISIONS [HZ]
        a py-spy raw profile (`py-spy record --subprocesses --threads --format raw -r HZ -o
        PROFILE.txt -- semaforr bench decide ... --zenoh`) cut into the parts of a decision, per
        process, in ms of sampled time per decision of the Zenoh run (py-spy slows the run down:
        read the shares, not the absolute figures)
    python docs/eval/zenoh_profile.py codec
        each message of a decision encoded and decoded, median ms, on the requests, replies and
        views of a short in-process run on GCWorld (../shared/worlds/gradcenter-5)
    python docs/eval/zenoh_profile.py hops PREFIX
        each hop of the lock-step exchange (request, handler, reply, the arbiter between them),
        from the timestamps every process kept in a run under `SEMAFORR_TRACE=PREFIX`

An evaluation helper, not part of the system: nothing imports it.
"""

from __future__ import annotations

import re
import statistics
import sys
import time
from collections import Counter

PARTS = [  # (process, part, frames that must all be on the stack, frames that must not)
    ("arbiter", "decision: the AdviseRequest built", ("Navigator.decide", "Navigator._request"), ()),
    ("arbiter", "decision: AdviseRequest encoded", ("ArbiterNode._advise", "encode (shared/messages.py)"), ()),
    ("arbiter", "decision: waiting for the advisors (bus.request)", ("ArbiterNode._advise", "request (shared/bus.py)"),
     ()),
    ("arbiter", "decision: AdviseReply decoded", ("ArbiterNode._advise", "decode (shared/messages.py)"), ()),
    ("arbiter", "decision: the vote (Arbiter.resolve)", ("Navigator.decide", "resolve"), ()),
    ("arbiter", "its own sensed map (Navigator._observe)", ("Navigator._observe", "SensedMap.observe"), ()),
    ("arbiter", "act: sim/act round trip (SimClient.act)", ("ArbiterNode._travel", "SimClient.act"), ()),
    ("arbiter", "act: SimReply and its View decoded", ("SimClient.act", "decode (shared/messages.py)"), ()),
    ("arbiter", "DecisionRecord published, Rerun (on_decision)", ("ArbiterNode._travel.<locals>.on_decision",), ()),
    ("arbiter", "learning at each target's end", ("Navigator._end",), ()),
    ("advisors", "AdviseRequest (and spatial models) decoded", ("Node.answer", "decode (shared/messages.py)"), ()),
    ("advisors", "the advisors (Panel.advise)", ("AdvisorsNode._advise", "Panel.advise"), ()),
    ("advisors", "AdviseReply encoded", ("AdvisorsNode._", "encode (shared/messages.py)"), ("_take_view",)),
    ("advisors", "views decoded (every view, exploration too)", ("AdvisorsNode._take_view", "decode (shared"), ()),
    ("advisors", "views into the sensed map (every view)", ("AdvisorsNode._take_view", "Panel.observe"), ()),
    ("advisors", "worker thread on its queue (the hand-off)", ("AdvisorsNode._work", "Queue.get"), ()),
    ("simulator", "laser and motion (every act)", ("SimulatorNode._on_act", "Simulator.act"), ()),
    ("simulator", "view put on sim/view (every act)", ("SimulatorNode._publish",), ("encode", "_log_view")),
    ("simulator", "View and SimReply encoded (every act)", ("Node.answer", "encode (shared/messages.py)"), ()),
    ("simulator", "Rerun (every act)", ("SimulatorNode._log_view",), ()),
]


def spy(path: str, decisions: int, hz: float) -> None:
    rows = []
    for line in open(path, encoding="utf-8"):
        stack, _, n = line.rstrip("\n").rpartition(" ")
        parts = stack.split(";")
        procs = [p for p in parts if p.startswith("process ")]
        m = re.search(r"services\.cli (\S+)", procs[-1]) if procs else None
        frames = ";".join(re.sub(r":\d+\)", ")", p) for p in parts if not p.startswith(("process ", "thread")))
        rows.append((m.group(1) if m else "main", frames, int(n)))
    per = Counter()
    for svc, frames, n in rows:
        per[svc] += n
    print("| process | part | samples | ms per decision |\n|---|---|---|---|")
    for svc, name, must, mustnt in PARTS:
        n = sum(c for s, f, c in rows if s == svc and all(m in f for m in must) and not any(x in f for x in mustnt))
        print(f"| {svc} | {name} | {n} | {1e3 * n / hz / decisions:.3f} |")
    for svc, n in per.most_common():
        print(f"| {svc} | every sample | {n} | {1e3 * n / hz / decisions:.3f} |")


def codec() -> None:
    from services.advisors import panel as P
    from services.arbiter.run import run_task
    from shared.config import Config
    from shared.messages import (ActRequest, Action, AdviseReply, AdviseRequest, SimReply, View, decode, encode)
    from worlds import load_world, read_targets

    where = "../shared/worlds/gradcenter-5"
    cfg = Config()
    cfg.explorer.minutes = 3.0
    world = load_world(where, cfg.robot.radius_m, cfg.sim.start)
    got = []
    advise = P.Panel.advise

    def keep(self, req, view):
        reply = advise(self, req, view)
        got.append((req, view, reply))
        return reply

    P.Panel.advise = keep
    run_task(world, cfg, read_targets(world, f"{where}/target40test-3.conf")[:8])
    P.Panel.advise = advise

    def median_ms(fn, items) -> float:
        times = []
        for x in items:
            t0 = time.perf_counter()
            fn(x)
            times.append(time.perf_counter() - t0)
        return 1e3 * statistics.median(times)

    reqs, views, replies = ([g[k] for g in got] for k in range(3))
    print(f"{len(got)} decisions; median {statistics.median(len(r.waypoint_list()) for r in reqs):.0f} waypoints, "
          f"{statistics.median(len(r.recent_list()) for r in reqs):.0f} recent positions, {views[0].beams} beams")
    print("| message | bytes | encode ms | decode ms |\n|---|---|---|---|")
    for cls, items in ((View, views), (SimReply, [SimReply(ok=True, view=v) for v in views]), (AdviseRequest, reqs),
                       (AdviseReply, replies), (ActRequest, [ActRequest("run", v.step, Action("forward", 1))
                                                             for v in views])):
        payloads = [encode(x) for x in items]
        print(f"| {cls.__name__} | {statistics.median(map(len, payloads)):.0f} | {median_ms(encode, items):.3f} | "
              f"{median_ms(lambda b: decode(b, cls), payloads):.3f} |")


def hops(prefix: str) -> None:
    """Each hop of the lock-step exchange, from the timestamps every process of one run kept
    (`SEMAFORR_TRACE=PREFIX semaforr run ... --transport zenoh`): median, mean and total."""
    import glob
    import json

    import numpy as np

    by = {}
    for path in glob.glob(f"{prefix}.*.json"):
        rows = json.load(open(path, encoding="utf-8"))
        names = {(r[0], r[1]) for r in rows if isinstance(r[1], str)}
        who = ("arbiter" if ("request", "advisors/advise") in names else "simulator" if ("answer", "act") in names
               else "advisors" if ("answer", "advise") in names else "explorer" if ("request", "sim/act") in names
               else path)
        by[who] = rows

    def pick(who, kind, name):
        return np.array([r[2:] for r in by.get(who, []) if r[0] == kind and r[1] == name], dtype=np.float64) / 1e6

    def line(label, ms):
        if len(ms):
            print(f"| {label} | {np.median(ms):.3f} | {ms.mean():.3f} | {ms.sum() / 1e3:.1f} |")

    sim = pick("simulator", "answer", "act")
    explore, task = pick("explorer", "request", "sim/act"), pick("arbiter", "request", "sim/act")
    print("| hop | median ms | mean ms | total s |\n|---|---|---|---|")
    for phase, req, ans in (("exploration", explore, sim[:len(explore)]), ("task", task, sim[len(explore):])):
        if not len(req) or len(ans) != len(req):
            continue
        line(f"{phase}: sim/act round trip", req[:, 1] - req[:, 0])
        line(f"{phase}: request to the simulator's handler", ans[:, 0] - req[:, 0])
        line(f"{phase}: the simulator's handler (motion, laser, sim/view put)", ans[:, 2] - ans[:, 1])
        line(f"{phase}: reply sent to reply taken", req[:, 1] - ans[:, 3])
        if phase == "exploration":
            line("exploration: the explorer, act reply to the next act request (HLC decides)", req[1:, 0] - req[:-1, 1])
    adv, ans = pick("arbiter", "request", "advisors/advise"), pick("advisors", "answer", "advise")
    if len(adv) and len(ans) == len(adv):
        line("task: advisors/advise round trip", adv[:, 1] - adv[:, 0])
        line("task: request to the advisors' handler", ans[:, 0] - adv[:, 0])
        line("task: waiting for the advisors' lock (a view being observed)", ans[:, 1] - ans[:, 0])
        line("task: the advisors' handler (the panel)", ans[:, 2] - ans[:, 1])
        line("task: reply sent to reply taken", adv[:, 1] - ans[:, 3])
        line("task: the arbiter, act reply to advise request", adv[1:, 0] - task[:-1, 1])
        line("task: the arbiter, advice to act request", task[:, 0] - adv[:, 1])
    views = np.array([r[2:] for r in by.get("advisors", []) if r[0] == "view"], dtype=np.float64) / 1e6
    if len(views):
        line("every view: the advisors observe it (decode, sensed map)", views[:, 1] - views[:, 0])


if __name__ == "__main__":
    if sys.argv[1:2] == ["spy"]:
        spy(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]) if len(sys.argv) > 4 else 250.0)
    elif sys.argv[1:2] == ["codec"]:
        codec()
    elif sys.argv[1:2] == ["hops"]:
        hops(sys.argv[2])
    else:
        sys.exit(__doc__)
