"""The planner as its own process: it follows the explorer's skeleton over Zenoh and plans on it."""

import threading
import time

import pytest

from services.planner.core import SkeletonPlanner
from services.planner.node import reply_for
from shared import bus
from shared.config import Config
from shared.messages import PlanReply, PlanRequest, Point, SkeletonUpdate, decode, encode

pytestmark = pytest.mark.integration


def test_planner_process_plans_on_the_explorers_newest_skeleton(endpoint, start_service, session_to):
    run = "plan-it"
    start_service("simulator", "--world", "t-junction", "--run", run, "--listen", endpoint)
    session = session_to(endpoint)
    finals: list[SkeletonUpdate] = []
    done = threading.Event()

    def on_update(sample):
        msg = decode(sample.payload.to_bytes(), SkeletonUpdate)
        if msg.final:
            finals.append(msg)
            done.set()

    sub = session.declare_subscriber(bus.Keys(run).explorer_skeleton, on_update)
    start_service("planner", "--run", run, "--connect", endpoint)
    assert bus.wait_for_liveliness(session, bus.Keys(run).planner_alive, 30)
    start_service("explorer", "--run", run, "--connect", endpoint, "--minutes", "3")
    assert done.wait(120)
    sub.undeclare()
    final = finals[-1]
    # the node plans on the final version (give the last update a moment to land there)
    request = PlanRequest(run, Point(15.0, 2.0), Point(3.0, 16.4))
    deadline = time.monotonic() + 10
    while True:
        reply = decode(bus.request(session, bus.Keys(run).planner_plan, encode(request), 10.0), PlanReply)
        if reply.skeleton_version == final.version or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    local = SkeletonPlanner(Config().planner)
    local.update(final)
    assert reply.ok and reply == reply_for(local.plan((15.0, 2.0), (3.0, 16.4)))
    assert len(reply.waypoints) >= 5
    bad = decode(bus.request(session, bus.Keys(run).planner_plan, b"\x00garbage", 5.0), PlanReply)
    assert not bad.ok and "malformed" in bad.error
