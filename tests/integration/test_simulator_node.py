"""The simulator node as a separate OS process, driven over Zenoh from the test."""

import time

import pytest

from services.simulator.client import SimClient, SimRefused
from services.simulator.core import Simulator
from shared import bus
from shared.config import Config
from shared.messages import Action, NodeStats, Seen, SimReply, View, decode
from tests.helpers.simulation import cluttered_world, random_actions
from worlds import load_world
from worlds.native import save_native

pytestmark = pytest.mark.integration


@pytest.fixture
def world_file(tmp_path):
    path = tmp_path / "cluttered.yaml"
    save_native(cluttered_world(), path)
    return str(path)


def test_views_over_zenoh_equal_the_in_process_core(world_file, endpoint, start_service, session_to):
    start_service("simulator", "--world", world_file, "--run", "itest", "--listen", endpoint)
    session = session_to(endpoint)
    published: list[View] = []
    sub = session.declare_subscriber(bus.Keys("itest").sim_view,
                                     lambda s: published.append(decode(s.payload.to_bytes(), View)))
    client = SimClient(session, "itest")
    client.wait_ready()

    local = Simulator(load_world(world_file), Config())
    remote_views = [client.reset(seed=3)]
    local_views = [local.reset("itest", None, 3)]
    for action in random_actions(40, seed=2):
        remote_views.append(client.act(remote_views[-1].step, action))
        local_views.append(local.act(local_views[-1].step, action))
    assert remote_views == local_views
    assert [v.step for v in remote_views] == list(range(41))
    assert any(v.collided for v in remote_views) or max(v.pose.x for v in remote_views) > 2
    deadline = time.monotonic() + 5.0  # a publication may land just after its reply
    while len(published) < len(remote_views) and time.monotonic() < deadline:
        time.sleep(0.01)
    sub.undeclare()
    assert published == remote_views  # every view was also published, in order


def test_a_malformed_request_is_counted_and_the_node_keeps_serving(world_file, endpoint, start_service,
                                                                    session_to):
    start_service("simulator", "--world", world_file, "--run", "bad", "--listen", endpoint)
    session = session_to(endpoint)
    client = SimClient(session, "bad")
    client.wait_ready()
    view = client.reset()
    keys = bus.Keys("bad")
    for garbage in (b"\xc1\xc1 not msgpack", b"\x93\x01\x02\x03", b""):
        reply = decode(bus.request(session, keys.sim_act, garbage, 5.0), SimReply)
        assert not reply.ok and "malformed request" in reply.error
    stats = decode(bus.request(session, keys.sim_stats, b"", 5.0), NodeStats)
    assert stats.dropped == 3 and stats.refused == 0
    view = client.act(view.step, Action("forward", 3))  # still serving
    assert view.step == 1


def test_an_action_outside_the_action_set_gets_a_clear_refusal(world_file, endpoint, start_service, session_to):
    start_service("simulator", "--world", world_file, "--run", "oos", "--listen", endpoint)
    session = session_to(endpoint)
    client = SimClient(session, "oos")
    client.wait_ready()
    view = client.reset()
    with pytest.raises(SimRefused, match="forward size 9 is outside the action set"):
        client.act(view.step, Action("forward", 9))
    with pytest.raises(SimRefused, match="does not answer the current view"):
        client.act(view.step + 5, Action("pause", 0))
    stats = decode(bus.request(session, bus.Keys("oos").sim_stats, b"", 5.0), NodeStats)
    assert stats.refused == 2 and stats.dropped == 0
    assert client.act(view.step, Action("pause", 0)).step == 1


def test_a_traced_simulator_writes_when_each_act_arrived_was_answered_and_replied(world_file, endpoint, tmp_path,
                                                                                  session_to):
    import json
    import os

    from services.launch import spawn, stop

    prefix = tmp_path / "trace"
    proc = spawn(["simulator", "--world", world_file, "--run", "itest", "--listen", endpoint],
                 env={**os.environ, bus.TRACE_ENV: str(prefix)})
    try:
        client = SimClient(session_to(endpoint), "itest")
        client.wait_ready()
        view = client.reset(seed=3)
        for action in random_actions(12, seed=2):
            view = client.act(view.step, action)
    finally:
        stop(proc)
    (path,) = tmp_path.glob("trace.*.json")
    acts = [r for r in json.loads(path.read_text()) if r[:2] == ["answer", "act"]]
    assert len(acts) == 12
    assert all(arrived <= locked <= answered <= replied for *_, arrived, locked, answered, replied in acts)


def test_a_follower_whose_token_the_simulator_sees_is_sent_view_0(world_file, endpoint, start_service, session_to):
    """The explorer asks `sim/seen` before its first reset instead of sleeping: a service declares
    its subscriptions before its token, on the same link, so once the simulator sees the token
    every view it puts reaches that service."""
    start_service("simulator", "--world", world_file, "--run", "seen", "--listen", endpoint)
    explorer, follower = session_to(endpoint), session_to(endpoint)
    keys = bus.Keys("seen")
    client = SimClient(explorer, "seen")
    client.wait_ready()
    with pytest.raises(bus.RequestTimeout, match="does not see arbiter"):
        client.wait_seen(["arbiter"], 0.2)  # nobody holds the arbiter's token yet
    got: list[View] = []
    sub = follower.declare_subscriber(keys.sim_view, lambda s: got.append(decode(s.payload.to_bytes(), View)))
    token = follower.liveliness().declare_token(keys.alive("arbiter"))
    client.wait_seen(["arbiter"], 10.0)
    view = client.reset(seed=1)
    deadline = time.monotonic() + 5.0  # delivered: only its arrival may trail the reply
    while not got and time.monotonic() < deadline:
        time.sleep(0.005)
    assert [v.step for v in got] == [view.step] == [0]
    token.undeclare()
    sub.undeclare()
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        seen = decode(bus.request(explorer, keys.sim_seen, b"", 5.0), Seen).services
        if "arbiter" not in seen:
            break
        time.sleep(0.01)
    assert "arbiter" not in seen  # a token gone is no longer seen
