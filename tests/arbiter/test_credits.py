"""Which advisor decided: a mandate credits its rule; a vote credits each voter whose favourite won."""

import numpy as np

from services.arbiter.core import Decision
from services.arbiter.tasks import credits_of
from shared.messages import Action, AdviseReply, CommentMsg

ACTIONS = [Action("forward", 0), Action("forward", 1), Action("left", 0), Action("pause", 0)]


def _reply(**comments) -> AdviseReply:
    return AdviseReply(ok=True, step=3, comments=[CommentMsg(k, np.asarray(v, "<f8").tobytes())
                                                  for k, v in comments.items()])


def test_a_mandate_that_decides_credits_the_rule_that_gave_it():
    d = Decision(Action("forward", 1), 1, "Victory", "target in sight")
    assert credits_of(d, ACTIONS, None) == ["mandate:Victory"]


def test_a_vote_credits_the_voters_whose_favourite_won_among_the_survivors():
    # forward 1 is vetoed, so Greedy's favourite among the survivors is forward 0, which won;
    # ElbowRoom liked the turn best; Flat rated everything alike and favours nothing
    reply = _reply(Greedy=[5, 9, 1, 0], ElbowRoom=[1, 0, 4, 0], Flat=[2, 2, 2, 2])
    d = Decision(Action("forward", 0), 3, "vote", "won", vetoed=(Action("forward", 1),))
    assert credits_of(d, ACTIONS, reply) == ["vote:Greedy"]


def test_a_pause_for_want_of_advice_credits_nobody():
    d = Decision(Action("pause", 0), 0, "fallback", "no advice")
    assert credits_of(d, ACTIONS, None) == []
