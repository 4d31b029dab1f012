"""The advisor contract: abstract tiers, a registry that refuses duplicates, parameters of each
advisor's own, and advisors from a package of the user's own (tests/fixtures/my_advisors.py,
outside services/) that run without editing ours."""

import importlib.metadata

import numpy as np
import pytest

from services.advisors import registry
from services.advisors.base import Rule, Voter
from services.advisors.panel import Panel, load_advisors
from services.arbiter.run import run_task
from services.simulator.core import Simulator
from shared.config import Config, ConfigError, apply_overrides
from shared.messages import AdviseRequest, Point, Pose
from tests.fixtures.my_advisors import WallFollower
from worlds import load_world

from tests.helpers.simulation import box_world

WALL = "tests.fixtures.my_advisors:WallFollower"


@pytest.fixture
def own_registry(monkeypatch):
    """A registry of the built-ins only, restored after the test (entry points stubbed)."""
    registry.builtin_names()
    monkeypatch.setattr(registry, "REGISTRY", dict(registry.REGISTRY))
    return monkeypatch


def advise(cfg: Config):
    """The panel's reply in a hallway, with only AvoidObstacles in tier 1 (so that it comes to a vote)."""
    cfg = apply_overrides(cfg, ["advisors.tier1=[AvoidObstacles]"])
    world = box_world(30.0, 3.0)
    view = Simulator(world, cfg).reset("t", Pose(2.0, 1.5, 0.0))
    panel = Panel(cfg, world.bounds)
    return panel, panel.advise(AdviseRequest("t", view.step, Point(25.0, 1.5)), view)


def test_an_advisor_from_the_users_package_votes_in_the_panel_by_its_import_path():
    cfg = apply_overrides(Config(), [f"advisors.tier3.Wall.class={WALL}", "advisors.tier3.Wall.weight=2",
                                     "advisors.tier3.Wall.params.distance_m=0.8"])
    panel, reply = advise(cfg)
    wall = panel.tier3[-1]
    assert (wall[0].name, wall[1], wall[0].params.distance_m) == ("Wall", 2.0, 0.8)
    assert [c.advisor for c in reply.comments][-1] == "Wall"
    assert len(np.frombuffer(reply.comments[-1].values, dtype="<f8")) == len(panel.actions)


def test_a_run_with_the_users_advisor_listed_reaches_its_target():
    world = load_world("corridor")
    cfg = apply_overrides(Config(), ["explorer.minutes=1", "navigation.actions_per_target=300",
                                     f"advisors.tier3=[Greedy, ElbowRoom, BigStep, {{name: Wall, class: '{WALL}'}}]"])
    before = WallFollower.comments
    result = run_task(world, cfg, [world.targets[next(iter(world.targets))][0]], seed=0)
    assert result["targets_reached"] == 1
    assert WallFollower.comments > before  # it was consulted


def test_an_advisor_registered_through_an_entry_point_is_found_by_its_name(own_registry):
    ep = importlib.metadata.EntryPoint(name="Wall", value=WALL, group=registry.ENTRY_POINTS)
    own_registry.setattr(registry, "_entry_points", lambda: [ep])
    tier1, tier3 = load_advisors(apply_overrides(Config(), ["advisors.tier3.Wall.weight=0.5"]))
    assert isinstance(tier3[-1][0], WallFollower) and tier3[-1][1] == 0.5


def test_an_entry_point_may_not_take_a_builtin_name(own_registry):
    ep = importlib.metadata.EntryPoint(name="Greedy", value=WALL, group=registry.ENTRY_POINTS)
    own_registry.setattr(registry, "_entry_points", lambda: [ep])
    with pytest.raises(ConfigError, match="advisors.tier3.Greedy: advisor 'Greedy' is registered twice"):
        Config()


def test_an_advisor_missing_its_method_fails_at_load_naming_it(own_registry):
    with pytest.raises(ConfigError, match=r"advisors\.tier3\.W: tests\.fixtures\.my_advisors:Misspelt does not "
                                          r"implement comment\(situation, actions\)"):
        apply_overrides(Config(), ["advisors.tier3.W.class=tests.fixtures.my_advisors:Misspelt"])

    class Forgetful(Rule):
        def rul(self, s):
            return None

    with pytest.raises(ConfigError, match=r"advisor 'Forgetful': .*Forgetful does not implement rule\(situation\)"):
        registry.register("Forgetful")(Forgetful)
    assert "Forgetful" not in registry.REGISTRY


def test_the_registry_refuses_a_name_twice(own_registry):
    class Other(Voter):
        def comment(self, s, actions):
            return np.zeros(len(actions))

    with pytest.raises(ConfigError, match="advisor 'Greedy' is registered twice: services.advisors.greedy:Greedy"):
        registry.register("Greedy")(Other)


def test_every_builtin_is_found_without_a_list_of_imports():
    assert registry.builtin_names() == sorted(["Unwedge", "Victory", "AvoidObstacles", "NotOpposite", "Enforcer",
                                               "FindAWay", "GetOut", "Greedy", "ElbowRoom", "BigStep", "Explorer",
                                               "GoAround", "RegionLeaver", "Enter", "BehindYou", "Doorway",
                                               "UnlikelyField", "UnlikelyFieldRotation", "ConveyLinear",
                                               "ConveyRotation", "TrailerLinear", "TrailerRotation", "LeastAngle",
                                               "LeastAngleRotation"])


def test_one_class_runs_twice_under_two_names_with_parameters_of_its_own():
    cfg = apply_overrides(Config(), ["advisors.tier3=[Greedy, {name: Eager, class: Greedy, weight: 0.5, "
                                     "params: {facing_weight: 2}}]"])
    _, tier3 = load_advisors(cfg)
    (greedy, w1), (eager, w2) = tier3
    assert type(greedy) is type(eager) and (greedy.name, eager.name) == ("Greedy", "Eager")
    assert (greedy.params.facing_weight, eager.params.facing_weight, w1, w2) == (0.5, 2.0, 1.0, 0.5)
    _, reply = advise(cfg)
    assert [c.advisor for c in reply.comments] == ["Greedy", "Eager"]


def test_a_moved_advisor_setting_is_its_advisors_parameter():
    cfg = apply_overrides(Config(), ["advisors.tier1.GetOut.params.confined_decisions=40"])
    from services.advisors.panel import recent_needed

    assert recent_needed(Config()) == 30 and recent_needed(cfg) == 40  # the requests carry what GetOut needs
