"""III-A room classifier: the shipped (learned) rules, the authors' rules, the file format, training."""

import io
import math

import numpy as np
import pytest
import yaml
from sklearn.tree import DecisionTreeClassifier

from services.explorer import train_rooms
from services.explorer.features import FEATURE_NAMES, view_features
from services.explorer.rooms import SHIPPED, Condition, RoomClassifier, RoomRule, RoomRulesError
from services.simulator.core import Simulator
from shared.config import Config, ExplorerConfig
from shared.messages import Pose
from worlds.model import StartPose, World


def box(w: float, h: float) -> World:
    segs = [[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0]]
    return World("box", np.array(segs, dtype=float), StartPose(w / 2, h / 2, 0.0), (0, 0, w, h))


def features_at(world: World, x: float, y: float, theta: float) -> np.ndarray:
    cfg = Config()
    return view_features(Simulator(world, cfg).reset("rooms", Pose(x, y, theta)), cfg.explorer)


@pytest.fixture(scope="module")
def learned() -> RoomClassifier:
    return RoomClassifier.default()


def test_a_small_office_offers_no_stretch_so_the_classifier_never_judges_it():
    # the shipped rules are trained on views with a stretch (--stretch-views): III-A applies the
    # classifier to candidates only, and a 4 x 5 m office has no 7 m stretch to offer
    from services.explorer.stretches import find_stretches

    cfg = Config()
    view = Simulator(box(4.0, 5.0), cfg).reset("rooms", Pose(2.0, 2.5, 0.0))
    assert find_stretches(view, cfg.robot.radius_m, cfg.explorer) == []


def test_a_large_room_view_is_classified_as_a_room(learned):
    assert learned.is_room(features_at(box(12.0, 12.0), 6.0, 6.0, 0.7))


def test_a_large_room_view_is_a_room_by_the_authors_rules():
    assert RoomClassifier.authors().is_room(features_at(box(12.0, 12.0), 6.0, 6.0, 0.7))


@pytest.mark.parametrize("x", [5.0, 20.0])
def test_a_long_hallway_view_is_not_a_room(learned, x):
    hallway = box(40.0, 2.4)
    for heading in (0.0, math.pi):
        f = features_at(hallway, x if heading == 0.0 else 40.0 - x, 1.2, heading)
        assert not learned.is_room(f)
        assert not RoomClassifier.authors().is_room(f)


def test_shipped_rules_load_and_name_real_features(learned):
    assert len(learned.rules) == 2  # "its top two rules"
    for rule in learned.rules:
        assert rule.conditions and all(c.feature in FEATURE_NAMES and c.op in ("<=", ">") for c in rule.conditions)
    doc = yaml.safe_load(SHIPPED.read_text())
    prov = doc["provenance"]
    assert prov["made_by"].startswith("python -m services.explorer.train_rooms")
    assert prov["training"]["room_cluster"] in (0, 1) and set(prov["training"]["kmeans"]["centres_m"]) == {
        "cluster-0", "cluster-1"}
    assert RoomClassifier.from_config(ExplorerConfig()).rules == learned.rules


def rules_file(tmp_path, **change):
    doc = {"format": "semaforr-room-rules", "version": 1, "features": list(FEATURE_NAMES),
           "rules": [{"name": "room-1", "conditions": [{"feature": "view_mean", "op": ">", "threshold": 4.0}]}]}
    doc.update(change)
    path = tmp_path / "rules.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_a_rules_file_with_an_unknown_feature_names_it(tmp_path):
    path = rules_file(tmp_path, rules=[{"conditions": [{"feature": "door_width", "op": ">", "threshold": 1.0}]}])
    with pytest.raises(ValueError, match=r"rules\.yaml: rules\[0\]\.conditions\[0\]\.feature: .*'door_width'"):
        RoomClassifier.from_file(path)


@pytest.mark.parametrize("change, field", [
    ({"version": 2}, "version"),
    ({"features": ["view_mean", "wall_count"]}, r"features\[1\]"),
    ({"rules": [{"conditions": [{"feature": "view_mean", "op": ">=", "threshold": 4.0}]}]},
     r"rules\[0\]\.conditions\[0\]\.op"),
    ({"rules": [{"conditions": [{"feature": "view_mean", "op": ">", "threshold": "far"}]}]},
     r"rules\[0\]\.conditions\[0\]\.threshold"),
    ({"rules": []}, "rules"),
])
def test_a_malformed_rules_file_is_refused_naming_the_field(tmp_path, change, field):
    with pytest.raises(RoomRulesError, match=rf"rules\.yaml: {field}: "):
        RoomClassifier.from_file(rules_file(tmp_path, **change))


def test_a_missing_rules_file_names_it(tmp_path):
    with pytest.raises(ValueError, match="nowhere.yaml: file: no such rules file"):
        RoomClassifier.from_file(tmp_path / "nowhere.yaml")


def test_any_matching_rule_makes_a_room():
    f = np.zeros(len(FEATURE_NAMES))
    f[FEATURE_NAMES.index("view_mean")], f[FEATURE_NAMES.index("view_max")] = 5.0, 30.0
    bounded = RoomRule((Condition("view_mean", ">", 4.0), Condition("view_max", "<=", 16.5)))
    open_ = RoomRule((Condition("view_mean", ">", 4.5),))
    assert not RoomClassifier([bounded]).is_room(f)
    assert RoomClassifier([bounded, open_]).is_room(f)
    with pytest.raises(ValueError, match="12 Table 1 features"):
        RoomClassifier([open_]).is_room(f[:5])


def test_a_tree_split_becomes_a_rule():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 10, size=(200, len(FEATURE_NAMES)))
    y = (x[:, FEATURE_NAMES.index("view_mean")] > 5.0).astype(int)
    tree = DecisionTreeClassifier(max_depth=3, random_state=0).fit(x, y)
    (count, rule), = train_rooms.top_rules(tree, n=1)
    assert count == y.sum()
    assert [(c.feature, c.op) for c in rule.conditions] == [("view_mean", ">")]
    assert abs(rule.conditions[0].threshold - 5.0) < 0.2


def test_training_is_deterministic_for_a_seed(tmp_path):
    outs = []
    for run in ("a", "b"):
        out = tmp_path / run / "rules.yaml"
        train_rooms.main(["--floors", "2", "--views-per-floor", "40", "--eval-floors", "1", "--sizes",
                          "30x24,36x26", "--seed", "3", "--out", str(out)], out=io.StringIO())
        outs.append(out)
    a, b = (yaml.safe_load(p.read_text()) for p in outs)
    assert a["rules"] == b["rules"] and a["provenance"]["training"] == b["provenance"]["training"]
    assert a["provenance"]["evaluation"] == b["provenance"]["evaluation"]
    assert (outs[0].parent / "room_views.csv.gz").read_bytes() == (outs[1].parent / "room_views.csv.gz").read_bytes()
    loaded = RoomClassifier.from_file(outs[0])
    assert 1 <= len(loaded.rules) <= 2
    assert a["provenance"]["training"]["views"] == 80
