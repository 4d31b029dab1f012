"""The arbiter's journal: what a restarted arbiter needs to take a task up where it was.

An append-only msgpack stream, one map per record, flushed as it is written, so a killed
arbiter leaves every record but perhaps a partial last one (which is ignored):

- `begin`: the run (run id, seed, ablation, the targets), the exploration's time and distance;
- `initial`: the model and coverage travel started from;
- `target`: target `index` began at `step`;
- `decision`: the arbiter's decision record at `step` (tier, advisor, action), the task position;
- `done`: target `index` ended, with its record (reached, actions, time, distance, plan, ...);
- `end`: the run's result was written.

Everything else a resumed task needs comes from the other services: the views of the episode
from the simulator (`sim/history`), the skeleton from the planner's snapshot. The spatial model
learned in travel is learned again from those views, each finished target's from the step it
began at (`target`) to that plus its actions (`done`), over the planner's skeleton.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from shared.errors import FileFieldError
from shared.journal import records

KINDS = ("begin", "initial", "target", "decision", "done", "end")


class JournalError(FileFieldError):
    """A journal that cannot be resumed from: names the file, the record and the problem."""


@dataclass
class Resume:
    """Where a journal left a task."""

    begin: dict
    done: list[dict] = field(default_factory=list)  # finished targets' records, in order
    current: tuple[int, int] | None = None  # (target index, step it began at) when it was not finished
    began: dict[int, int] = field(default_factory=dict)  # the step each target began at, by index
    tiers: dict[int, int] = field(default_factory=dict)  # decisions by tier so far
    last_step: int = -1  # the newest decision's step
    ended: bool = False
    plan: dict | None = None  # the current target's plan, as made when it began
    planned: bool = False  # the target record kept its plan (None: there was no plan)
    current_tiers: dict[int, int] = field(default_factory=dict)  # the current target's decisions by tier
    current_credits: dict[str, int] = field(default_factory=dict)  # ... and the advisors they credit
    # the last two decisions: (step, tier, rng after, credits)
    decisions: list[tuple[int, int, str, tuple[str, ...]]] = field(default_factory=list)

    def settle(self, newest_step: int) -> str:
        """The arbiter's random state to go on with, given the episode's newest view. A decision
        journaled at that very view was never acted on: it is made again, so it is taken back
        (its tier uncounted, the state before it restored)."""
        if self.decisions and self.decisions[-1][0] == newest_step:
            _, tier, _, credits = self.decisions.pop()
            for counts in (self.tiers, self.current_tiers):
                counts[tier] -= 1
            for c in credits:
                self.current_credits[c] -= 1
        return self.decisions[-1][2] if self.decisions else ""


def _need(path: Path, k: int, rec: dict, name: str, types) -> object:
    if name not in rec:
        raise JournalError(str(path), f"record {k}.{name}", "missing")
    if not isinstance(rec[name], types) or isinstance(rec[name], bool) and bool not in (
            types if isinstance(types, tuple) else (types,)):
        raise JournalError(str(path), f"record {k}.{name}", f"expected {types}, got {type(rec[name]).__name__}")
    return rec[name]


def read_journal(path: str | Path, run_id: str, episode: str, config: str = "") -> Resume | None:
    """The task's position, or None when there is no journal of this run and this simulator
    episode (a fresh id at every reset) with travel begun. A journal of this episode written
    under another config (`shared.config.decision_digest`) is refused: resuming it would not be
    the run it was."""
    path = Path(path)
    resume: Resume | None = None
    for k, rec in enumerate(records(path)):
        if not isinstance(rec, dict) or rec.get("t") not in KINDS:
            raise JournalError(str(path), f"record {k}", "not a journal record")
        kind = rec["t"]
        if kind == "begin":
            if _need(path, k, rec, "run_id", str) != run_id or rec.get("episode") != episode:
                resume = None  # another run's, or another episode's: start afresh
                continue
            _need(path, k, rec, "targets", list)
            if config and rec.get("config", config) != config:
                raise JournalError(str(path), f"record {k}.config", f"written under config {rec['config']}, this "
                                   f"arbiter runs {config}: start it with the same --config and --set")
            resume = Resume(begin=rec)
            continue
        if resume is None:
            continue  # records of another run
        if kind == "initial":
            resume.begin.update(coverage_initial=_need(path, k, rec, "coverage_initial", (int, float)),
                                model_initial=_need(path, k, rec, "model_initial", dict))
        elif kind == "target":
            resume.current = (_need(path, k, rec, "index", int), _need(path, k, rec, "step", int))
            resume.began[resume.current[0]] = resume.current[1]
            resume.plan = rec.get("plan") if isinstance(rec.get("plan"), dict) else None
            resume.planned = "plan" in rec
            resume.current_tiers = {}
            resume.current_credits = {}
        elif kind == "decision":
            tier = _need(path, k, rec, "tier", int)
            resume.tiers[tier] = resume.tiers.get(tier, 0) + 1
            resume.current_tiers[tier] = resume.current_tiers.get(tier, 0) + 1
            resume.last_step = _need(path, k, rec, "step", int)
            credits = tuple(str(c) for c in rec.get("credits", []))
            for c in credits:
                resume.current_credits[c] = resume.current_credits.get(c, 0) + 1
            resume.decisions = [*resume.decisions[-1:], (resume.last_step, tier, str(rec.get("rng", "")), credits)]
        elif kind == "done":
            resume.done.append(_need(path, k, rec, "record", dict))
            resume.current = None
            resume.plan = None
        elif kind == "end":
            resume.ended = True
    return resume


def plan_dict(plan) -> dict | None:
    if plan is None:
        return None
    return {"waypoints": [list(w) for w in plan.waypoints], "regions": list(plan.regions),
            "start_rule": plan.start_rule, "target_rule": plan.target_rule, "cost_m": plan.cost_m,
            "version": plan.version}


def plan_from(d: dict | None):
    from services.planner.core import Plan

    if d is None:
        return None
    return Plan([tuple(w) for w in d["waypoints"]], list(d["regions"]), d["start_rule"], d["target_rule"],
                float(d["cost_m"]), int(d["version"]))


def record_dict(rec) -> dict:
    d = dataclasses.asdict(rec)
    d["tiers"] = {int(t): n for t, n in rec.tiers.items()}
    return d


def record_from(d: dict, cls):
    names = {f.name for f in dataclasses.fields(cls)}
    kw = {k: v for k, v in d.items() if k in names}
    for key in ("target", "start", "plan_rules"):
        if key in kw:
            kw[key] = tuple(kw[key])
    if "waypoints" in kw:
        kw["waypoints"] = [tuple(w) for w in kw["waypoints"]]
    if "tiers" in kw:
        kw["tiers"] = {int(t): n for t, n in kw["tiers"].items()}
    return cls(**kw)


def take_up(nav, where: Resume, history: list, targets: list) -> tuple[int, bool, tuple, dict]:
    """Put a fresh `Navigator` (built on the episode's views and the planner's skeleton) where
    the journal left the task: the arbiter's random state, the targets done, the decisions by
    tier, and the current target with its plan. (the target to go on from, whether it is
    already begun, the initial (coverage, model), what the result says of the resumption)."""
    import json

    from .tasks import TargetRecord

    last = history[-1]
    rng = where.settle(last.step)
    if rng:
        nav.arbiter.rng.bit_generator.state = json.loads(rng)
    nav.records = [record_from(d, TargetRecord) for d in where.done]
    first = history[0].step
    nav.restore_model([(r.target, history[where.began[k] - first:where.began[k] + r.actions - first + 1])
                       for k, r in enumerate(nav.records)])
    nav.decisions_by_tier = {t: n for t, n in where.tiers.items() if n}
    nav.missing_advice = where.tiers.get(0, 0)
    start_index, begun = len(where.done), False
    if where.current is not None:
        start_index, began_at = where.current
        nav.resume(targets[start_index], history[began_at - first], history[began_at - first + 1:],
                   plan=plan_from(where.plan), planned=where.planned,
                   tiers={t: n for t, n in where.current_tiers.items() if n},
                   credits={c: n for c, n in where.current_credits.items() if n})
        begun = True
    initial = (where.begin["coverage_initial"], where.begin["model_initial"])
    resumed = {"at_step": last.step, "target_index": start_index, "targets_done_before": len(where.done),
               "views_rebuilt": len(history), "skeleton_version": nav.skeleton.version}
    return start_index, begun, initial, resumed
