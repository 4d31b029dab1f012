"""The arbiter's tiers, normalisation and seeded tie-breaking, with stand-in advisors.

Each decision goes the way a run's does: the panel gathers the stand-ins' rulings and comments
(`Panel.advise`), and the navigator hands them to the arbiter (`Navigator.decide`, which calls
`Arbiter.resolve`).
"""

import numpy as np

from services.advisors.base import Rule, Ruling, Voter
from services.advisors.panel import Panel
from services.arbiter.core import Decision, normalise, normalised
from services.arbiter.tasks import Navigator
from services.simulator.core import Simulator
from shared.config import AdvisorEntry, Config
from shared.messages import Action, Pose, View
from tests.helpers.simulation import box_world

TARGET = (20.0, 1.5)


class Mandate(Rule):
    def __init__(self, config, action, vetoes=(), name="mandate", binding=False):
        super().__init__()
        self.action, self.vetoes, self.name, self.binding = action, frozenset(vetoes), name, binding
        self.consulted = 0

    def rule(self, s):
        self.consulted += 1
        return Ruling(self.action, self.vetoes, "because", self.binding)


class Vote(Voter):
    def __init__(self, config, scores, name="vote"):
        super().__init__()
        self.scores, self.name = scores, name

    def comment(self, s, actions):
        return np.array([self.scores.get(a, 0.0) for a in actions])


def navigator(tier1=(), tier3=(), seed: int = 0) -> tuple[Navigator, View]:
    """A navigator at (5, 1.5) in a box, heading for TARGET, advised by the stand-ins only."""
    cfg = Config()
    world = box_world()
    panel = Panel(cfg, world.bounds)
    panel.tier1, panel.tier3 = list(tier1), list(tier3)
    # the arbiter weighs the comments of the voters the config names (the stand-ins are not registered)
    cfg.advisors.tier3 = [AdvisorEntry(a.name, f"{__name__}:Vote", w, None) for a, w in tier3]
    nav = Navigator(cfg, panel.advise, seed=seed)
    view = Simulator(world, cfg).reset("t", Pose(5.0, 1.5, 0.0))
    nav.begin(TARGET, view)
    return nav, view


def decide(wired: tuple[Navigator, View]) -> Decision:
    nav, view = wired
    nav.decide(view)
    return nav.last_decision


def actions() -> list[Action]:
    return navigator()[0].actions


def test_the_first_surviving_mandate_decides_and_later_rules_are_not_consulted():
    cfg = Config()
    fwd, left = Action("forward", 2), Action("left", 1)
    vetoer, forward, turn = Mandate(cfg, None, vetoes=[fwd], name="a"), Mandate(cfg, fwd, name="b"), \
        Mandate(cfg, left, name="c")
    after = Mandate(cfg, Action("right", 0), name="d")
    d = decide(navigator([vetoer, forward, turn, after]))
    assert d.tier == 1 and d.action == left and d.advisor == "c"  # forward was vetoed first, so the next mandate wins
    assert after.consulted == 0  # the panel stops at the mandate that decides


def test_a_binding_turn_stands_against_an_earlier_veto():
    cfg = Config()
    turn = Action("right", 3)
    vetoer = Mandate(cfg, None, vetoes=[turn], name="a")
    d = decide(navigator([vetoer, Mandate(cfg, turn, name="b"), Mandate(cfg, Action("left", 0), name="c")]))
    assert d.advisor == "c"  # an ordinary mandate the vetoes name is passed over ...
    d = decide(navigator([vetoer, Mandate(cfg, turn, name="b", binding=True), Mandate(cfg, Action("left", 0), name="c")]))
    assert d.tier == 1 and d.advisor == "b" and d.action == turn  # ... a binding one decides


def test_votes_are_normalised_per_advisor_and_weighted():
    assert np.allclose(normalise(np.array([2.0, 4.0, 3.0])), [0.0, 10.0, 5.0])
    assert np.allclose(normalise(np.array([7.0, 7.0])), [0.0, 0.0])
    cfg = Config()
    a, b = Action("forward", 0), Action("forward", 1)
    big = Vote(cfg, {a: 1000.0, b: 0.0}, name="big")  # scale does not matter after normalising ...
    small = Vote(cfg, {a: 0.0, b: 0.001}, name="small")
    d = decide(navigator(tier3=[(big, 1.0), (small, 3.0)]))  # ... weights do
    assert d.tier == 3 and d.action == b


def test_all_advisors_normalised_at_once_give_the_floats_of_one_advisor_at_a_time():
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(12, 9)) * rng.uniform(0.001, 1000.0, size=(12, 1))
    rows[2] = 7.0  # no opinion
    rows[5, 3] = np.inf  # a comment that is not a number: that advisor is left out
    rows[8, 0] = np.nan
    rows[10] = rows[10, 0] + np.arange(9) * 1e-14  # flat within rounding
    assert normalised(rows).tolist() == [normalise(r).tolist() for r in rows]


def test_ties_break_the_same_way_for_the_same_seed():
    cfg = Config()
    flat = Vote(cfg, {})
    picks = [decide(navigator(tier3=[(flat, 1.0)], seed=5)).action for _ in range(3)]
    assert picks[0] == picks[1] == picks[2]
    others = {decide(navigator(tier3=[(flat, 1.0)], seed=k)).action for k in range(12)}
    assert len(others) > 1  # the seed really does choose


def test_no_surviving_action_pauses_then_escapes():
    cfg = Config()
    everything = Mandate(cfg, None, vetoes=actions())
    nav = navigator([everything])
    first, second = decide(nav), decide(nav)
    assert first.tier == 0 and first.action == Action("pause", 0)
    assert second.tier == 0 and second.action.kind == "left"


def test_a_robot_left_only_the_pause_escapes_instead_of_pausing_forever():
    cfg = Config()
    all_moves = Mandate(cfg, None, vetoes=[a for a in actions() if a.kind != "pause"])
    nav = navigator([all_moves])
    decisions = [decide(nav) for _ in range(3)]
    assert decisions[0].action == Action("pause", 0)
    assert all(d.tier == 0 and d.action.kind == "left" for d in decisions[1:])


# -- the authors' alternation (advisors.tier3_mode: alternate) ----------------------------------

HEADING, MOVE = frozenset({"left", "right", "pause"}), frozenset({"forward", "pause"})


def _staged(scores: dict, stages, vetoes=()):
    from services.arbiter.core import Arbiter

    acts = actions()
    comments = [(1.0, np.array([scores.get(a, 0.0) for a in acts]))]
    rulings = [("veto", Ruling(None, frozenset(vetoes)))] if vetoes else []
    return Arbiter(0).resolve(acts, rulings, comments, 3, stages)


def test_after_a_move_the_vote_chooses_a_heading_though_a_forward_move_scores_highest():
    d = _staged({Action("forward", 5): 9.0, Action("left", 2): 5.0, Action("pause", 0): 1.0}, (HEADING, MOVE))
    assert d.tier == 3 and d.action == Action("left", 2)
    assert set(d.among) == {a for a in actions() if a.kind in HEADING} and len(d.totals) == len(d.among)


def test_no_turn_passes_the_choice_to_a_move_and_the_robot_does_not_wait():
    d = _staged({Action("pause", 0): 9.0, Action("forward", 3): 5.0, Action("left", 0): 1.0}, (HEADING, MOVE))
    assert d.action == Action("forward", 3) and Action("pause", 0) not in d.among


def test_after_a_turn_the_vote_chooses_among_the_moves_only_and_does_not_wait():
    d = _staged({Action("left", 3): 9.0, Action("forward", 1): 5.0}, (MOVE,))
    assert d.action == Action("forward", 1)
    # waiting that every voter prefers to the short moves left would loop: turn, wait, turn back
    d = _staged({Action("pause", 0): 9.0, Action("forward", 0): 2.0}, (MOVE,))
    assert d.action == Action("forward", 0)


def test_with_every_forward_move_vetoed_the_heading_vote_must_turn():
    forward = [a for a in actions() if a.kind == "forward"]
    d = _staged({Action("pause", 0): 9.0, Action("right", 1): 2.0}, (HEADING, MOVE), vetoes=forward)
    assert d.action == Action("right", 1)


def test_the_navigator_alternates_only_when_the_config_asks():
    scores = {Action("forward", 5): 9.0, Action("left", 2): 5.0}
    nav, view = navigator(tier3=[(Vote(Config(), scores), 1.0)])
    assert decide((nav, view)).action == Action("forward", 5)  # ours: every survivor at once
    nav, view = navigator(tier3=[(Vote(Config(), scores), 1.0)])
    nav.cfg.advisors.tier3_mode = "alternate"  # the stand-ins are not registered: set, not validated
    assert decide((nav, view)).action == Action("left", 2)  # the first view follows no turn: a heading first
