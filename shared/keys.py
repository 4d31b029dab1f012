"""The one table of key expressions: every key a service publishes, serves or holds.

Every key lives under `semaforr/<run_id>/`. Each row says what the key is (its path), what kind
of endpoint it is (a publisher, a queryable or a liveliness token), the message it carries (a
queryable: the request it takes and the reply it gives; a publisher: the message it puts), who
owns it (publishes it, serves it, holds its token) and who follows it (subscribes and counts
what it cannot decode). The bus (`Keys`), the router's access control (`shared.security`),
`semaforr bench fuzz`'s targets and the README's key table all come from this table
(`tests/shared/test_readme.py` checks the README against `markdown()`).

Like a ROS `msg/` folder beside its topics: this module knows names and types, nothing of Zenoh.
"""

from __future__ import annotations

from dataclasses import dataclass

from .messages import (ActRequest, AdviseReply, AdviseRequest, DecisionRecord, History, HistoryRequest, LegsReply,
                       LegsRequest, ModelReply,
                       NodeStats, PlanRecord, PlanReply, PlanRequest, ResetRequest, Seen, SimReply, SkeletonRequest,
                       SkeletonUpdate, SpatialModelUpdate, View, WorldInfo)

PREFIX = "semaforr"

PUBLISHER, QUERYABLE, LIVELINESS = "publisher", "queryable", "liveliness"


@dataclass(frozen=True)
class Key:
    """One key: `path` under `semaforr/<run_id>/`, its `kind`, the message types, its owner."""

    name: str  # how code names it: Keys(run).sim_view
    path: str
    kind: str
    owner: str
    request: type | None = None  # a queryable's request (None: any payload, e.g. stats); a publisher's message
    reply: type | None = None  # a queryable's reply
    note: str = ""  # what the README says beside the types
    followers: tuple[str, ...] = ()  # services that subscribe to a publisher and count what they drop

    def message(self) -> str:
        """The README's message column: `Request -> Reply (note)`, `Message (note)` or the note."""
        if self.kind == QUERYABLE:
            text = f"{self.request.__name__ + ' ' if self.request else ''}-> {self.reply.__name__}"
        elif self.kind == PUBLISHER and self.request is not None:
            text = self.request.__name__
        else:
            return self.note
        return f"{text} ({self.note})" if self.note else text


def _k(name: str, kind: str, owner: str, request=None, reply=None, note: str = "", followers=()) -> Key:
    return Key(name, name.replace("_", "/", 1), kind, owner, request, reply, note, tuple(followers))


TABLE: tuple[Key, ...] = (
    _k("sim_reset", QUERYABLE, "simulator", ResetRequest, SimReply),
    _k("sim_act", QUERYABLE, "simulator", ActRequest, SimReply),
    _k("sim_view", PUBLISHER, "simulator", View, note="every view, after reset and after each act",
       followers=("advisors", "arbiter")),
    _k("sim_stats", QUERYABLE, "simulator", reply=NodeStats),
    _k("sim_info", QUERYABLE, "simulator", reply=WorldInfo, note="name and footprint"),
    _k("sim_alive", LIVELINESS, "simulator", note="token while the simulator serves"),
    _k("sim_world", PUBLISHER, "simulator", WorldInfo, note="at every reset, so a recording knows the footprint"),
    _k("sim_history", QUERYABLE, "simulator", HistoryRequest, History,
       note="a page of the episode's views; a restarted service rebuilds its state from them"),
    _k("sim_seen", QUERYABLE, "simulator", reply=Seen,
       note="the services whose tokens it sees, so their subscriptions: the explorer asks before view 0"),
    _k("explorer_skeleton", PUBLISHER, "explorer", SkeletonUpdate, note="each new version; the last is final",
       followers=("planner", "arbiter")),
    _k("explorer_snapshot", QUERYABLE, "explorer", SkeletonRequest, SkeletonUpdate, note="newest"),
    _k("explorer_stats", QUERYABLE, "explorer", reply=NodeStats),
    _k("explorer_alive", LIVELINESS, "explorer", note="token while the explorer runs"),
    _k("planner_plan", QUERYABLE, "planner", PlanRequest, PlanReply, note="on the newest skeleton"),
    _k("planner_stats", QUERYABLE, "planner", reply=NodeStats),
    _k("planner_alive", LIVELINESS, "planner", note="token while the planner serves"),
    _k("planner_plans", PUBLISHER, "planner", PlanRecord, note="every plan served: request and reply"),
    _k("planner_snapshot", QUERYABLE, "planner", SkeletonRequest, SkeletonUpdate,
       note="the skeleton it plans on: explored and learned"),
    _k("planner_learned", QUERYABLE, "planner", SkeletonUpdate, PlanReply,
       note="learned in travel -> ok, the version now held"),
    _k("advisors_advise", QUERYABLE, "advisors", AdviseRequest, AdviseReply,
       note="for the view of that step; with `enclosure_m`, first whether the seen walls enclose the target"),
    _k("advisors_legs", QUERYABLE, "advisors", LegsRequest, LegsReply,
       note="a plan's legs through the sensed map at the view of that step (`navigation.plan_ends: sensed`)"),
    _k("advisors_stats", QUERYABLE, "advisors", reply=NodeStats),
    _k("advisors_alive", LIVELINESS, "advisors", note="token while the advisors serve"),
    _k("advisors_advice", PUBLISHER, "advisors", AdviseReply, note="every answer given, so a recording holds them"),
    _k("advisors_learned", QUERYABLE, "advisors", SpatialModelUpdate, ModelReply,
       note="the spatial model learned in travel, before the next advice -> ok, the version now held"),
    _k("arbiter_decision", PUBLISHER, "arbiter", DecisionRecord, note="every decision: tier, advisor, why"),
    _k("arbiter_model", PUBLISHER, "arbiter", SpatialModelUpdate,
       note="every version of the spatial model learned in travel (exits, doors, trails, conveyors)"),
    _k("arbiter_result", PUBLISHER, "arbiter", note="the run's JSON result (UTF-8), once at the end"),
    _k("arbiter_alive", LIVELINESS, "arbiter", note="token while the arbiter runs a task"),
    _k("arbiter_stats", QUERYABLE, "arbiter", reply=NodeStats),
    _k("recorder_alive", LIVELINESS, "recorder", note="token while a recorder writes the run's samples"),
    _k("recorder_stats", QUERYABLE, "recorder", reply=NodeStats, note="step: the newest view recorded"),
)

BY_NAME: dict[str, Key] = {k.name: k for k in TABLE}
BY_PATH: dict[str, Key] = {k.path: k for k in TABLE}

# the first part of every liveliness key's path (`sim`, `explorer`, ...): who holds a token
TOKEN_HOLDERS: tuple[str, ...] = tuple(k.path.split("/")[0] for k in TABLE if k.kind == LIVELINESS)

# every service that owns a key, in the table's order
OWNERS: tuple[str, ...] = tuple(dict.fromkeys(k.owner for k in TABLE))


def _owned(service: str, kind: str, reply=None) -> Key:
    """The one key of `kind` a service owns; `service` is its name or its keys' first part
    (`simulator` or `sim`)."""
    (key,) = [k for k in TABLE if k.kind == kind and (reply is None or k.reply is reply)
              and service in (k.owner, k.path.split("/")[0])]
    return key


def token_of(service: str) -> Key:
    """The liveliness key a service holds (the simulator's is `sim/alive`)."""
    return _owned(service, LIVELINESS)


def stats_of(service: str) -> Key:
    """The queryable a service answers with its `NodeStats`."""
    return _owned(service, QUERYABLE, NodeStats)


@dataclass(frozen=True)
class Keys:
    """The concrete key expressions of one run: `Keys(run).sim_view == "semaforr/<run>/sim/view"`."""

    run_id: str

    def __post_init__(self):
        if not self.run_id or any(c in self.run_id for c in "/*$?#"):
            raise ValueError(f"run_id {self.run_id!r} must be non-empty and free of / * $ ? #")

    def key(self, name: str) -> str:
        return self.of(BY_NAME[name].path)

    def of(self, path: str) -> str:
        """Any path under this run (a table path, or a pattern such as `sim/*`)."""
        return f"{PREFIX}/{self.run_id}/{path}"

    def __getattr__(self, name: str) -> str:
        if name in BY_NAME:
            return self.key(name)
        raise AttributeError(name)

    def alive(self, service: str) -> str:
        return self.of(token_of(service).path)

    def stats(self, service: str) -> str:
        return self.of(stats_of(service).path)

    @property
    def everything(self) -> str:
        return f"{PREFIX}/{self.run_id}/**"


def markdown() -> str:
    """The README's key table."""
    rows = ["| key (under `semaforr/<run_id>/`) | kind | message | served by |", "|---|---|---|---|"]
    for k in TABLE:
        rows.append(f"| `{k.path}` | {k.kind} | {k.message()} | {k.owner} |")
    return "\n".join(rows)
