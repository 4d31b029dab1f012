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
from the simulator (`sim/history`), the skeleton from the planner's snapshot.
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
    tiers: dict[int, int] = field(default_factory=dict)  # decisions by tier so far
    last_step: int = -1  # the newest decision's step
    ended: bool = False


def _need(path: Path, k: int, rec: dict, name: str, types) -> object:
    if name not in rec:
        raise JournalError(str(path), f"record {k}.{name}", "missing")
    if not isinstance(rec[name], types) or isinstance(rec[name], bool) and bool not in (
            types if isinstance(types, tuple) else (types,)):
        raise JournalError(str(path), f"record {k}.{name}", f"expected {types}, got {type(rec[name]).__name__}")
    return rec[name]


def read_journal(path: str | Path, run_id: str, episode: str) -> Resume | None:
    """The task's position, or None when there is no journal of this run and this simulator
    episode (a fresh id at every reset) with travel begun."""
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
            resume = Resume(begin=rec)
            continue
        if resume is None:
            continue  # records of another run
        if kind == "initial":
            resume.begin.update(coverage_initial=_need(path, k, rec, "coverage_initial", (int, float)),
                                model_initial=_need(path, k, rec, "model_initial", dict))
        elif kind == "target":
            resume.current = (_need(path, k, rec, "index", int), _need(path, k, rec, "step", int))
        elif kind == "decision":
            tier = _need(path, k, rec, "tier", int)
            resume.tiers[tier] = resume.tiers.get(tier, 0) + 1
            resume.last_step = _need(path, k, rec, "step", int)
        elif kind == "done":
            resume.done.append(_need(path, k, rec, "record", dict))
            resume.current = None
        elif kind == "end":
            resume.ended = True
    return resume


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
