"""The arbiter's tiers, normalisation and seeded tie-breaking, with stand-in advisors."""

import numpy as np

from services.advisors.base import Rule, Ruling, Situation, Voter
from services.advisors.panel import situation as situation_of
from services.arbiter.core import Arbiter, normalise
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Action, Pose
from tests.helpers.simulation import box_world


class Mandate(Rule):
    def __init__(self, config, action, vetoes=()):
        super().__init__()
        self.action, self.vetoes = action, frozenset(vetoes)

    def rule(self, s):
        return Ruling(self.action, self.vetoes, "because")


class Vote(Voter):
    def __init__(self, config, scores):
        super().__init__()
        self.scores = scores

    def comment(self, s, actions):
        return np.array([self.scores.get(a, 0.0) for a in actions])


def situation() -> Situation:
    cfg = Config()
    view = Simulator(box_world(), cfg).reset("t", Pose(5.0, 1.5, 0.0))
    return situation_of(view, (20.0, 1.5), cfg)


def test_the_first_surviving_mandate_decides():
    s, cfg = situation(), Config()
    fwd, left = Action("forward", 2), Action("left", 1)
    vetoer = Mandate(cfg, None, vetoes=[fwd])
    d = Arbiter().decide(s, [vetoer, Mandate(cfg, fwd), Mandate(cfg, left)], [])
    assert d.tier == 1 and d.action == left  # forward was vetoed first, so the next mandate wins


def test_votes_are_normalised_per_advisor_and_weighted():
    assert np.allclose(normalise(np.array([2.0, 4.0, 3.0])), [0.0, 10.0, 5.0])
    assert np.allclose(normalise(np.array([7.0, 7.0])), [0.0, 0.0])
    s, cfg = situation(), Config()
    a, b = Action("forward", 0), Action("forward", 1)
    big = Vote(cfg, {a: 1000.0, b: 0.0})  # scale does not matter after normalising ...
    small = Vote(cfg, {a: 0.0, b: 0.001})
    d = Arbiter().decide(s, [], [(big, 1.0), (small, 3.0)])  # ... weights do
    assert d.tier == 3 and d.action == b


def test_ties_break_the_same_way_for_the_same_seed():
    s, cfg = situation(), Config()
    flat = Vote(cfg, {})
    picks = [Arbiter(seed=5).decide(s, [], [(flat, 1.0)]).action for _ in range(3)]
    assert picks[0] == picks[1] == picks[2]
    others = {Arbiter(seed=k).decide(s, [], [(flat, 1.0)]).action for k in range(12)}
    assert len(others) > 1  # the seed really does choose


def test_no_surviving_action_pauses_then_escapes():
    s, cfg = situation(), Config()
    everything = Mandate(cfg, None, vetoes=s.actions)
    arb = Arbiter()
    first = arb.decide(s, [everything], [])
    second = arb.decide(s, [everything], [])
    assert first.tier == 0 and first.action == Action("pause", 0)
    assert second.tier == 0 and second.action.kind == "left"


def test_a_robot_left_only_the_pause_escapes_instead_of_pausing_forever():
    s, cfg = situation(), Config()
    all_moves = Mandate(cfg, None, vetoes=[a for a in s.actions if a.kind != "pause"])
    arb = Arbiter()
    decisions = [arb.decide(s, [all_moves], []) for _ in range(3)]
    assert decisions[0].action == Action("pause", 0)
    assert all(d.tier == 0 and d.action.kind == "left" for d in decisions[1:])
