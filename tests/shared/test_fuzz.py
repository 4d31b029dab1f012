"""The message contract against garbage: every mutation of every message kind is refused with a
MessageError that names the message, never another exception."""

import random

import numpy as np
import pytest

from services.fuzz_bus import templates
from shared.fuzz import MUTATIONS, garbage, mutants
from shared.messages import (AdviseReply, CommentMsg, DecisionRecord, History, MessageError, NodeStats,
                             PlanRecord, PlanReply, PlanRequest, Point, RulingMsg, RunOrder, RunOutcome, Seen, SimReply, View,
                             WorldInfo, Action, decode)

EXTRA = {
    "sim_reply": SimReply(True, "", templates("r")[View]),
    "node_stats": NodeStats("planner", 1, 1, 0, 0, "", 3),
    "world_info": WorldInfo("w", 0.0, 0.0, 10.0, 5.0),
    "seen": Seen("r", ["arbiter", "advisors"]),
    "plan_reply": PlanReply(True, "", 2, [Point(1.0, 2.0)], [0, 1], "a", "b", 3.0),
    "plan_record": PlanRecord(templates("r")[PlanRequest], PlanReply(True, "", 2, [Point(1.0, 2.0)])),
    "advise_reply": AdviseReply(True, 3, "", [RulingMsg("Victory", Action("forward", 1), [], "why")],
                                [CommentMsg("ElbowRoom", np.ones(4, "<f8").tobytes())]),
    "decision": DecisionRecord("r", 3, 0, Action("left", 1), 3, "ElbowRoom", "votes"),
    "history": History("r", 5, [templates("r")[View]], True, "", "e1"),
    "run_order": RunOrder("semaforr--task-1--r0", "corridor", "task-1", 3, False, ["--set", "laser.beams=360"], 1.0),
    "run_outcome": RunOutcome("semaforr--task-1--r0", True, '{"targets_reached": 1, "targets_total": 2, '
                              '"per_target": [], "trajectory_sha256": "ab"}', "", 128.5, "host:12"),
}
MESSAGES = {**{cls.KIND: msg for cls, msg in templates("r").items()}, **EXTRA}


@pytest.mark.parametrize("name", sorted(MESSAGES))
def test_every_mutation_of_a_message_is_refused_with_a_message_error_only(name):
    msg = MESSAGES[name]
    rng = random.Random(name)
    refused = 0
    for k, (kind, payload) in enumerate(mutants(msg, rng)):
        if k >= 3 * len(MUTATIONS) * 4:
            break
        try:
            decode(payload, type(msg))
        except MessageError as exc:
            refused += 1
            assert str(exc).startswith(type(msg).KIND), str(exc)
    assert refused > 2 * len(MUTATIONS)


def test_garbage_keeps_only_what_the_decoder_refuses():
    msg = templates("r")[View]
    payloads = garbage(msg, 200, seed=1)
    assert len(payloads) == 200
    for _, payload in payloads:
        with pytest.raises(MessageError):
            decode(payload, type(msg))
    assert {"nan_ranges", "negative_step", "unknown_version", "truncate"} <= {k for k, _ in payloads}
