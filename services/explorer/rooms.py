"""III-A: is this view a room? The fourth candidate condition: a candidate may not be a room.

"Large rooms can be mistaken for a stretch when they are actually dead ends." The paper's
classifier is the top two rules of a decision tree learned on k-means clusters of Table 1
features (`train_rooms.py` rebuilds it). A rule is a conjunction of conditions
`feature <= threshold` or `feature > threshold` over `FEATURE_NAMES`; a view is a room when
any rule matches. The rules live in a YAML file, `room_rules.yaml` shipped beside this module,
validated on load:

    format: semaforr-room-rules
    version: 1
    features: [front_mean, ...]          # the Table 1 names the rules may use
    rules:
      - name: room-1
        conditions:
          - {feature: view_mean, op: ">", threshold: 4.75}
    provenance: {...}                    # how the rules were made (free-form, not read)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from shared.config import ExplorerConfig
from shared.errors import FileFieldError

from .features import FEATURE_NAMES

FORMAT = "semaforr-room-rules"
VERSION = 1
OPS = ("<=", ">")
SHIPPED = Path(__file__).with_name("room_rules.yaml")


class RoomRulesError(FileFieldError):
    """A rules file that cannot be used: names the file, the field and the problem."""


@dataclass(frozen=True)
class Condition:
    """`feature <= threshold` or `feature > threshold` (metres), as a decision tree splits."""

    feature: str
    op: str
    threshold: float

    def __post_init__(self):
        if self.feature not in FEATURE_NAMES:
            raise ValueError(f"unknown feature {self.feature!r} (known: {', '.join(FEATURE_NAMES)})")
        if self.op not in OPS:
            raise ValueError(f"op must be one of {', '.join(OPS)}, got {self.op!r}")
        if not math.isfinite(self.threshold):
            raise ValueError(f"threshold must be a finite number, got {self.threshold!r}")

    @property
    def index(self) -> int:
        return FEATURE_NAMES.index(self.feature)

    def holds(self, features: np.ndarray) -> np.ndarray:
        """Element-wise over the last axis of one feature vector or a (n, 12) table."""
        x = np.asarray(features, dtype=np.float64)[..., self.index]
        return x <= self.threshold if self.op == "<=" else x > self.threshold

    def __str__(self) -> str:
        return f"{self.feature} {self.op} {self.threshold:g}"


@dataclass(frozen=True)
class RoomRule:
    """A conjunction of conditions: one root-to-leaf path of the tree that ends in "room"."""

    conditions: tuple[Condition, ...]
    name: str = ""

    def __post_init__(self):
        if not self.conditions:
            raise ValueError("a rule needs at least one condition")

    def matches(self, features: np.ndarray) -> np.ndarray:
        out = np.ones(np.shape(features)[:-1], dtype=bool)
        for c in self.conditions:
            out &= c.holds(features)
        return out

    def __str__(self) -> str:
        return " and ".join(str(c) for c in self.conditions)


def _check_width(features: np.ndarray) -> np.ndarray:
    x = np.asarray(features, dtype=np.float64)
    if x.shape[-1:] != (len(FEATURE_NAMES),):
        raise ValueError(f"expected {len(FEATURE_NAMES)} Table 1 features ({', '.join(FEATURE_NAMES)}), "
                         f"got shape {x.shape}")
    return x


class RoomClassifier:
    """III-A: a view is a room when any rule matches its Table 1 features."""

    def __init__(self, rules: list[RoomRule] | tuple[RoomRule, ...], source: str = ""):
        if not rules:
            raise ValueError("a room classifier needs at least one rule")
        self.rules = tuple(rules)
        self.source = source

    def is_room(self, features: np.ndarray) -> bool:
        """`features`: one view's 12 features in FEATURE_NAMES order (`view_features`)."""
        x = _check_width(features)
        if x.ndim != 1:
            raise ValueError(f"is_room takes one view's features, got shape {x.shape} (use rooms())")
        return bool(any(rule.matches(x) for rule in self.rules))

    def rooms(self, table: np.ndarray) -> np.ndarray:
        """Vectorised `is_room` over a (n, 12) table of views."""
        x = np.atleast_2d(_check_width(table))
        out = np.zeros(len(x), dtype=bool)
        for rule in self.rules:
            out |= rule.matches(x)
        return out

    def __repr__(self) -> str:
        body = "; ".join(f"{r.name or k}: {r}" for k, r in enumerate(self.rules))
        return f"RoomClassifier({body})"

    # -- where rules come from ----------------------------------------------------------------

    @classmethod
    def from_file(cls, path: str | Path) -> "RoomClassifier":
        try:
            with open(path, encoding="utf-8") as fh:
                data = yaml.safe_load(fh)
        except FileNotFoundError:
            raise RoomRulesError(str(path), "file", "no such rules file") from None
        except yaml.YAMLError as exc:
            raise RoomRulesError(str(path), "file", f"not valid YAML: {exc}") from None
        return cls(parse_rules(data, str(path)), source=str(path))

    @classmethod
    def default(cls) -> "RoomClassifier":
        """The rules shipped with the package (made by `python -m services.explorer.train_rooms`)."""
        return cls.from_file(SHIPPED)

    @classmethod
    def from_config(cls, cfg: ExplorerConfig) -> "RoomClassifier":
        """`explorer.room_rules`: a rules file, or '' for the shipped one."""
        return cls.from_file(cfg.room_rules) if cfg.room_rules else cls.default()

    @classmethod
    def authors(cls) -> "RoomClassifier":
        """The two rules the authors' team hand-set in their code (statistics over the whole scan).

        For comparison only: the paper says they came from k-means and a decision tree, but no
        training code or data was published.
        """
        c = Condition
        return cls([
            RoomRule((c("view_mean", ">", 4.75), c("view_max", "<=", 16.5), c("view_median", ">", 3.9),
                      c("view_std", "<=", 4.25)), "authors-1"),
            RoomRule((c("view_mean", ">", 4.3), c("view_max", "<=", 16.5), c("view_median", "<=", 3.9),
                      c("view_min", ">", 1.6)), "authors-2"),
        ], source="authors")


def parse_rules(data: object, path: str) -> list[RoomRule]:
    """Validate a loaded rules document; every refusal names the file and the field."""
    if not isinstance(data, dict):
        raise RoomRulesError(path, "(top level)", f"expected a mapping, got {type(data).__name__}")
    if data.get("format") != FORMAT:
        raise RoomRulesError(path, "format", f"expected {FORMAT!r}, got {data.get('format')!r}")
    if data.get("version") != VERSION:
        raise RoomRulesError(path, "version", f"expected {VERSION}, got {data.get('version')!r}")
    names = data.get("features")
    if not isinstance(names, list) or not names:
        raise RoomRulesError(path, "features", "expected a non-empty list of Table 1 feature names")
    for k, name in enumerate(names):
        if name not in FEATURE_NAMES:
            raise RoomRulesError(path, f"features[{k}]",
                                 f"unknown feature {name!r} (known: {', '.join(FEATURE_NAMES)})")
    raw = data.get("rules")
    if not isinstance(raw, list) or not raw:
        raise RoomRulesError(path, "rules", "expected a non-empty list of rules")
    rules = []
    for k, rule in enumerate(raw):
        where = f"rules[{k}]"
        if not isinstance(rule, dict) or not isinstance(rule.get("conditions"), list) or not rule["conditions"]:
            raise RoomRulesError(path, f"{where}.conditions", "expected a non-empty list of conditions")
        conds = []
        for j, c in enumerate(rule["conditions"]):
            at = f"{where}.conditions[{j}]"
            if not isinstance(c, dict) or set(c) != {"feature", "op", "threshold"}:
                raise RoomRulesError(path, at, f"expected {{feature, op, threshold}}, got {c!r}")
            if c["feature"] not in names:
                known = "not one of this file's features" if c["feature"] in FEATURE_NAMES else "unknown feature"
                raise RoomRulesError(path, f"{at}.feature",
                                     f"{known} {c['feature']!r} (known: {', '.join(names)})")
            if c["op"] not in OPS:
                raise RoomRulesError(path, f"{at}.op", f"expected one of {', '.join(OPS)}, got {c['op']!r}")
            t = c["threshold"]
            if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
                raise RoomRulesError(path, f"{at}.threshold", f"expected a finite number of metres, got {t!r}")
            conds.append(Condition(c["feature"], c["op"], float(t)))
        rules.append(RoomRule(tuple(conds), str(rule.get("name", f"room-{k + 1}"))))
    return rules


def rules_document(rules: list[RoomRule] | tuple[RoomRule, ...], provenance: dict | None = None) -> dict:
    """The YAML document `parse_rules` reads back (thresholds as written: round them first)."""
    doc: dict = {"format": FORMAT, "version": VERSION, "features": list(FEATURE_NAMES), "rules": [
        {"name": r.name or f"room-{k + 1}",
         "conditions": [{"feature": c.feature, "op": c.op, "threshold": float(c.threshold)} for c in r.conditions]}
        for k, r in enumerate(rules)]}
    if provenance is not None:
        doc["provenance"] = provenance
    return doc
