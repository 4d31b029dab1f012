"""Garbage thrown at every service's keys, then a valid run through the same processes.

The five services run as OS processes (`services.faults.Drill`, the explorer held back). Each
key a service serves or follows gets `inputs` payloads that must be refused (`shared.fuzz`):
queries to the simulator, planner and advisors, puts on `sim/view` and `explorer/skeleton`
(which the advisors, the planner and the waiting arbiter follow). Then the explorer starts and
the run must complete; afterwards the explorer's own snapshot key gets its share. Each
service's `stats` must count what it dropped, and every process must still be up.
`semaforr bench fuzz` prints the counts.
"""

from __future__ import annotations

import time

import numpy as np
import zenoh

from shared import bus, keys
from shared.fuzz import garbage
from shared.messages import (ActRequest, Action, AdviseRequest, DoorMsg, EdgeMsg, ExitMsg, HistoryRequest, LegsRequest,
                             NodeStats, PlanRequest, Point, Pose, RegionMsg, ResetRequest, SkeletonRequest, SkeletonUpdate,
                             SpatialModelUpdate, TrailMsg, View, decode, xy_bytes)

from .faults import Drill


def templates(run_id: str) -> dict[type, object]:
    """A valid message of every type a key takes, by type."""
    ranges = np.full(660, 3.0, dtype="<f4").tobytes()
    view = View(run_id, 3, 0.3, Pose(5.0, 5.0, 0.2), -2.0, 2.0, 4.0 / 659, 0.1, 25.0, ranges, False,
                Action("forward", 1))
    skeleton = SkeletonUpdate(run_id, 2, 3, 0.3, [RegionMsg(5.0, 5.0, 1.0, 1, 0.2, ranges, 3),
                                                  RegionMsg(8.0, 5.0, 1.0, 1, 0.0, b"", 4)],
                              [EdgeMsg(0, 1, 3.0, 6.0, 5.0, 7.0, 5.0)], False, -2.0, 4.0 / 659, 25.0)
    return {
        ResetRequest: ResetRequest(run_id, "", Pose(5.0, 5.0, 0.0), 1),
        ActRequest: ActRequest(run_id, 0, Action("forward", 0)),
        HistoryRequest: HistoryRequest(run_id, 0, 10),
        PlanRequest: PlanRequest(run_id, Point(5.0, 5.0), Point(8.0, 5.0)),
        SkeletonUpdate: skeleton,
        SkeletonRequest: SkeletonRequest(run_id),
        AdviseRequest: AdviseRequest(run_id, 3, Point(8.0, 5.0), xy_bytes([(6.0, 5.0)]), 0, 1, xy_bytes([(5.0, 5.0)]),
                                     np.zeros((1, 3), "<f8").tobytes()),
        LegsRequest: LegsRequest(run_id, 3, Point(5.0, 5.0), Point(8.0, 5.0), xy_bytes([(5.0, 5.0), (8.0, 5.0)])),
        View: view,
        SpatialModelUpdate: SpatialModelUpdate(run_id, 1, 2, [ExitMsg(6.0, 5.0, 0, 1), ExitMsg(6.0, 5.2, 0, 1)],
                                               [DoorMsg(0, 6.0, 5.1, 0.2, [0, 1])],
                                               [TrailMsg(8.0, 5.0, np.array([[5.0, 5.0], [8.0, 5.0]], "<f8").tobytes())],
                                               0.0, 0.0, 2.0, 2, 2, np.array([1, 0, 2, 1], "<i4").tobytes()),
    }


# The targets, from the key table: every queryable that takes a request (its server counts the
# garbage) and every publisher that services follow (each follower counts it).
TARGETS: dict[str, keys.Key] = {k.path: k for k in keys.TABLE
                                if (k.kind == keys.QUERYABLE and k.request is not None) or k.followers}
TAKERS = {path: list(k.followers) if k.kind == keys.PUBLISHER else [k.owner] for path, k in TARGETS.items()}


def _stats(session, run_id: str, service: str) -> NodeStats | None:
    try:
        return decode(bus.request(session, keys.Keys(run_id).stats(service), b"", 5.0), NodeStats)
    except (bus.RequestTimeout, RuntimeError):
        return None


def _throw(session, run_id: str, paths, inputs: int, seed: int, sent: dict, kinds: dict) -> None:
    msgs = templates(run_id)
    for k, name in enumerate(paths):
        key = keys.Keys(run_id).of(name)
        payloads = garbage(msgs[TARGETS[name].request], inputs, seed + k)
        pub = session.declare_publisher(key, encoding=bus.MSGPACK, congestion_control=zenoh.CongestionControl.BLOCK) \
            if TARGETS[name].kind == keys.PUBLISHER else None
        for kind, payload in payloads:
            if pub is not None:
                pub.put(payload)
            else:
                for _ in session.get(key, payload=payload, encoding=bus.MSGPACK, timeout=5.0):
                    pass  # the reply says why it was refused; the count is what matters
            kinds[kind] = kinds.get(kind, 0) + 1
        if pub is not None:
            pub.undeclare()
        for who in TAKERS[name]:
            sent[who] = sent.get(who, 0) + len(payloads)
        sent[f"key {name}"] = len(payloads)


def fuzz_system(inputs: int = 200, seed: int = 0, world: str = "small-office", targets: str = "task-1",
                minutes: float = 1.0, progress=print) -> dict:
    sent: dict[str, int] = {}
    kinds: dict[str, int] = {}
    run_id = "fuzz"
    d = Drill(world, targets, minutes, run_id=run_id, record=True)
    d.commands["explorer"].remove("--exit")  # it keeps serving its snapshot: garbage goes there last
    try:
        d.start(hold=("explorer",))
        before = {s: _stats(d.session, run_id, s) for s in ("simulator", "planner", "advisors", "arbiter")}
        progress("garbage at the simulator, planner, advisors and the waiting arbiter ...")
        t0 = time.perf_counter()
        _throw(d.session, run_id, [k for k in TAKERS if k != "explorer/snapshot"], inputs, seed, sent, kinds)
        alive_before_run = {s: d.procs[s].poll() is None for s in d.procs}
        progress("a valid run through the same processes ...")
        d.start_service("explorer")
        done = d.wait_done()
        progress("garbage at the explorer's snapshot ...")
        _throw(d.session, run_id, ["explorer/snapshot"], inputs, seed + 100, sent, kinds)
        wall = time.perf_counter() - t0
        after = {s: _stats(d.session, run_id, s) for s in ("simulator", "planner", "advisors", "explorer")}
        alive = {s: d.procs[s].poll() is None for s in d.procs if s != "arbiter"}
    finally:
        d.close()
    result = done["result"] or {}
    bus_counts = result.get("bus", {})
    arbiter_after = NodeStats("arbiter", 0, 0, bus_counts.get("dropped", 0), bus_counts.get("refused", 0)) \
        if bus_counts else None
    rows = {}
    for service in ("simulator", "planner", "advisors", "arbiter", "explorer"):
        b = before.get(service)
        a = after.get(service) if service != "arbiter" else arbiter_after
        counted = None
        if a is not None:
            counted = (a.dropped + a.refused) - ((b.dropped + b.refused) if b is not None else 0)
        rows[service] = {"inputs": sent.get(service, 0), "counted_as_dropped": counted,
                         "alive": alive_before_run.get(service, True) and alive.get(service, done["returncode"] == 0)}
    return {"inputs_per_key": inputs, "seed": seed, "services": rows,
            "per_key": {k[4:]: v for k, v in sent.items() if k.startswith("key ")}, "mutations": kinds,
            "valid_run": {"arbiter_exit": done["returncode"], "targets_total": result.get("targets_total"),
                          "targets_reached": result.get("targets_reached")},
            "wall_s": round(wall, 1), "recording": str(d.out / "run.mcap")}


def table(out: dict) -> str:
    lines = ["| service | garbage inputs taken | counted as dropped | still up after |", "|---|---|---|---|"]
    for name, r in out["services"].items():
        counted = "-" if r["counted_as_dropped"] is None else str(r["counted_as_dropped"])
        lines.append(f"| {name} | {r['inputs']} | {counted} | {'yes' if r['alive'] else 'NO'} |")
    v = out["valid_run"]
    lines += ["", f"valid run afterwards: arbiter exit {v['arbiter_exit']}, {v['targets_reached']} of "
                  f"{v['targets_total']} targets; {out['wall_s']} s",
              "mutations: " + ", ".join(f"{k} {n}" for k, n in sorted(out["mutations"].items()))]
    return "\n".join(lines)
