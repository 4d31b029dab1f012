"""What a replay does, decided from the recording alone (no I/O): which samples it publishes
in which order, and how it answers for the services it stands in for.

A replay runs the recorded run again around the services under test. Samples of the keys
chosen (`only`) are published in recorded order. With `serve` it also stands in for the
simulator (`sim`: reset, act, info, history), the planner (`planner`: plan, learned) and the
advisors (`advisors`: advise, from the recorded `advisors/advice`; a plan's legs, from the recorded
plan requests; each spatial model handed on
`advisors/learned` is acknowledged), and answers from the recording: an act at step N gets the recorded view N+1 (and publishes it on
`sim/view`, as the simulator does), a plan request gets the next recorded plan. A view that
answered a recorded arbiter decision is held back until the live arbiter asks for it, so the
live services take every view in the order the recorded ones did. A request that differs
from the recording (another action, another plan) is a divergence: refused, counted, named.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shared.bag import BagSample
from shared.messages import (AdviseReply, AdviseRequest, DecisionRecord, History, LegsReply, LegsRequest, MessageError,
                             PlanRecord, PlanReply, PlanRequest, View, WorldInfo, decode)

SERVABLE = ("sim", "planner", "advisors")


class Diverged(RuntimeError):
    """The live service asked for something the recorded run did not."""


@dataclass(frozen=True)
class Item:
    """One step of the replay: publish a sample, or wait until a held view has been served."""

    sample: BagSample | None
    step: int = -1  # the view's step, for views (-1 otherwise)
    held: bool = False


@dataclass
class ReplayScript:
    samples: list[BagSample]
    run_id: str
    only: set[str] | None = None  # short key names (`sim/view`); None: every recorded put
    serve: set[str] = field(default_factory=set)

    def __post_init__(self):
        unknown = set(self.serve) - set(SERVABLE)
        if unknown:
            raise ValueError(f"cannot stand in for {', '.join(sorted(unknown))} (only {', '.join(SERVABLE)})")
        puts = [s for s in self.samples if s.kind == "put"]
        self.views: dict[int, View] = {}
        self.view_samples: dict[int, BagSample] = {}
        self.world: WorldInfo | None = None
        self.plans: list[PlanRecord] = []
        self.advice: dict[int, AdviseReply] = {}
        decided: set[int] = set()
        explored = False
        for s in puts:
            name = s.name(self.run_id)
            try:
                if name == "sim/view":
                    v = decode(s.payload, View)
                    self.views.setdefault(v.step, v)
                    self.view_samples.setdefault(v.step, s)
                elif name == "sim/world" and self.world is None:
                    self.world = decode(s.payload, WorldInfo)
                elif name == "planner/plans":
                    self.plans.append(decode(s.payload, PlanRecord))
                elif name == "advisors/advice":
                    reply = decode(s.payload, AdviseReply)
                    self.advice[reply.step] = reply
                elif name == "arbiter/decision":
                    decided.add(decode(s.payload, DecisionRecord).step)
                elif name == "explorer/skeleton":
                    explored = True
            except MessageError as exc:
                raise ValueError(f"the recording holds a malformed {name} sample (#{s.sequence}): {exc}") from None
        self.held: set[int] = set()
        if "sim" in self.serve:
            self.held = {s + 1 for s in decided}
            if decided and not explored:
                self.held.add(0)  # SemaFORR-A: the arbiter reset the simulator itself
        self.items: list[Item] = []
        for s in puts:
            name = s.name(self.run_id)
            step = -1
            if name == "sim/view":
                step = decode(s.payload, View).step
                if step in self.held:
                    self.items.append(Item(None, step, held=True))
                    continue
            if self.only is None or name in self.only:
                if ("planner" in self.serve and name == "planner/plans") or \
                        ("advisors" in self.serve and name == "advisors/advice"):
                    continue  # served on request, not published
                self.items.append(Item(s, step))
        self.newest = -1  # the newest view published or served
        self.plan_index = 0
        self.divergences: list[str] = []

    # -- standing in for the simulator ----------------------------------------------------------

    def info(self) -> WorldInfo:
        if self.world is None:
            raise Diverged("the recording has no sim/world sample (recorded before the simulator's reset?)")
        return self.world

    def reset(self) -> View:
        return self._serve_view(0, "reset")

    def act(self, step: int, action) -> View:
        nxt = self.views.get(step + 1)
        if nxt is not None and nxt.action != action:
            return self._diverged(f"step {step}: asked for {action}, the recording did {nxt.action}")
        return self._serve_view(step + 1, f"act at step {step}")

    def _serve_view(self, step: int, what: str) -> View:
        view = self.views.get(step)
        if view is None:
            return self._diverged(f"{what}: the recording has no view {step}")
        self.newest = max(self.newest, step)
        return view

    def history(self, first: int, last: int) -> History:
        top = self.newest if last < 0 else min(last, self.newest)
        return History(self.run_id, self.newest, [self.views[s] for s in range(first, top + 1) if s in self.views],
                       episode=f"recorded-{self.run_id}")

    def published(self, step: int) -> None:
        self.newest = max(self.newest, step)

    # -- standing in for the planner ---------------------------------------------------------------

    def plan(self, req: PlanRequest) -> PlanReply:
        if self.plan_index >= len(self.plans):
            return self._diverged(f"plan request {self.plan_index + 1}: the recording has {len(self.plans)} plans")
        rec = self.plans[self.plan_index]
        if not _same_ends(req, rec.request):
            return self._diverged(f"plan request {self.plan_index + 1}: from ({req.start.x:.3f}, {req.start.y:.3f}) "
                                  f"to ({req.target.x:.3f}, {req.target.y:.3f}); the recording planned from "
                                  f"({rec.request.start.x:.3f}, {rec.request.start.y:.3f}) to "
                                  f"({rec.request.target.x:.3f}, {rec.request.target.y:.3f})")
        self.plan_index += 1
        return rec.reply

    # -- standing in for the advisors -------------------------------------------------------------

    def legs(self, req: LegsRequest) -> LegsReply:
        """A plan's legs: those the next recorded plan request carried (the arbiter asks for them
        just before it asks for that plan)."""
        if self.plan_index >= len(self.plans):
            return self._diverged(f"legs before plan {self.plan_index + 1}: the recording has {len(self.plans)} plans")
        rec = self.plans[self.plan_index].request
        if not _same_ends(req, rec):
            return self._diverged(f"legs before plan {self.plan_index + 1}: asked from ({req.start.x:.3f}, "
                                  f"{req.start.y:.3f}) to ({req.target.x:.3f}, {req.target.y:.3f}); the recording "
                                  f"planned from ({rec.start.x:.3f}, {rec.start.y:.3f})")
        return LegsReply(ok=True, step=req.step, start_legs=rec.start_legs, end_legs=rec.end_legs)

    def advise(self, req: AdviseRequest) -> AdviseReply:
        reply = self.advice.get(req.step)
        if reply is None:
            return self._diverged(f"advice for step {req.step}: the recording has none (did the recorded "
                                  f"advisors publish advisors/advice?)")
        return reply

    def _diverged(self, what: str):
        self.divergences.append(what)
        raise Diverged(f"replay diverged: {what}")


def _same_ends(asked, recorded: PlanRequest) -> bool:
    """Whether a request (a plan's or its legs') is from and to where the recorded plan request was."""
    return all(abs(a - b) <= 1e-9 for a, b in ((asked.start.x, recorded.start.x), (asked.start.y, recorded.start.y),
                                                (asked.target.x, recorded.target.x),
                                                (asked.target.y, recorded.target.y)))
