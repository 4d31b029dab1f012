"""A whole run in one process: explore (unless ablated), then a task of targets. The JSON of a run.

This wires the same cores the services run (simulator, explorer, planner, advisors, arbiter)
in one process, through the same messages the five-process wiring sends over Zenoh
(`services.arbiter.node`): a run gives the same result either way for the same seed.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np

from services.advisors.panel import Panel, sensed_map
from services.explorer.core import HLCExplorer, skeleton_message
from services.explorer.evaluate import free_cells, model_cells
from services.explorer.grid import PassageGrid
from services.planner.core import SkeletonPlanner
from services.planner.explain import directions
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import Config
from worlds.model import World

from .following import Followed
from .tasks import Navigator


_FREE: dict[tuple, tuple] = {}  # the free 1 m cells of each world (by its walls), computed once


def _free(world: World, cell_m: float):
    key = (world.name, world.bounds, world.segments.shape, float(world.segments.sum()), cell_m)
    if key not in _FREE:
        grid = PassageGrid(world.bounds, cell_m)
        _FREE[key] = (grid, free_cells(world, grid))
    return _FREE[key]


def covered_cells(world: World, skeleton, cell_m: float = 1.0) -> np.ndarray:
    """The free cells (1 m) any part of which a skeleton region covers, as a boolean grid."""
    grid, free = _free(world, cell_m)
    return model_cells(skeleton, grid) & free


def coverage_of(world: World, skeleton, cell_m: float = 1.0) -> float:
    _, free = _free(world, cell_m)
    return float(covered_cells(world, skeleton, cell_m).sum() / max(1, free.sum()))


def model_json(world: World, skeleton) -> dict:
    """A skeleton for the report's figures: regions (x, y, radius), edges (a, b, endpoints) and
    the covered free cells (flat indices of the 1 m grid, rows along y)."""
    cells = covered_cells(world, skeleton)
    return {"regions": [[round(r.x, 3), round(r.y, 3), round(r.radius, 3)] for r in skeleton.regions],
            "edges": [[e.a, e.b, *(round(v, 3) for v in (*e.endpoint_a, *e.endpoint_b))]
                      for e in skeleton.edges.values()],
            "cells_shape": list(cells.shape), "covered_cells": np.flatnonzero(cells).tolist()}


def timing_ms(seconds: list[float]) -> dict:
    """Median, p95 and max of wall times, in milliseconds (measured, machine-dependent)."""
    if not seconds:
        return {"median": 0.0, "p95": 0.0, "max": 0.0, "n": 0}
    ms = np.asarray(seconds) * 1e3
    return {"median": round(float(np.median(ms)), 3), "p95": round(float(np.percentile(ms, 95)), 3),
            "max": round(float(ms.max()), 3), "n": len(ms)}


def trajectory_digest(path: list[tuple[float, float]]) -> str:
    """A fingerprint of every position of the run (exact floats): equal runs, equal digests."""
    import hashlib

    return hashlib.sha256(np.asarray(path, dtype="<f8").tobytes()).hexdigest()


def travel_log(rec, nav: Navigator, cfg: Config, robot: bool = True, world: World | None = None):
    """A per-decision callback that shows travel in Rerun: each target's plan, the skeleton when
    it grew, every decision (tier, advisor, reason), its wall time and the tier-3 votes by action;
    with `world`, the skeleton's coverage at each target; with `robot`, the robot and (every
    fifth view) its scan too. It only logs: nothing here feeds back into a decision."""
    from shared.logging import COVERAGE, DECISION_MS, action_name

    shown = {"version": -1}
    a = cfg.actions
    names = [action_name(x.kind, x.size, a.forward_m, a.rotate_rad) for x in nav.actions]

    def on_decision(index: int, view, d) -> None:
        if not rec.enabled:
            return
        rec.set_time(view.step, view.sim_time_s)
        if robot:
            p = view.pose
            rec.robot(p.x, p.y, p.theta, cfg.robot.radius_m)
            if view.step % 5 == 0:
                rec.scan(p.x, p.y, p.theta, view.ranges_array(), view.angles(), view.range_max)
        if nav._record is not None and nav._record.actions == 1:
            rec.plan(nav._record.target, nav.plan.waypoints if nav.plan else [])
            if nav.skeleton.version != shown["version"]:
                shown["version"] = nav.skeleton.version
                sk = nav.skeleton
                rec.skeleton(sk.centres(), [[e.endpoint_a, e.endpoint_b] for e in sk.edges.values()])
            if world is not None:
                rec.metric(COVERAGE, coverage_of(world, nav.skeleton))
        votes = ()
        if d.totals:  # the totals are those of the actions voted among, in the action set's order
            survived = iter(d.totals)
            counted = set(d.among) if d.among else set(nav.actions) - set(d.vetoed)
            votes = [(name, next(survived) if x in counted else 0.0) for name, x in zip(names, nav.actions)]
        rec.decision(d.tier, d.advisor, str(d.action), d.reason, d.totals, votes)
        if nav.decision_s:
            rec.metric(DECISION_MS, 1000.0 * nav.decision_s[-1])

    return on_decision


def learned_to(*takers):
    """One `on_model` callback for the Navigator that hands each version of the spatial model to
    every taker in turn (the advisors, the Rerun recording, the bus), skipping None."""
    takers = [t for t in takers if t is not None]

    def on_model(model) -> None:
        for take in takers:
            take(model)

    return on_model


@dataclass
class Explored:
    """Where exploration left a run: the simulator's state, the last view, every position so
    far, the robot's sensed map and the explorer's final skeleton. Exploration depends only on
    the world, the config and the seed, so runs that share them may start from one `Explored`
    (`run_task(..., explored=...)`) and get exactly the run they would have had."""

    sim_state: tuple
    view: object
    path: list
    sensed: object
    final: object
    explore: tuple[float, float]
    coverage: list = None  # [sim time (s), coverage] every COVERAGE_EVERY_S of exploration


COVERAGE_EVERY_S = 60.0


def explore(world: World, cfg: Config, seed: int = 0, ablation: bool = False, run_id: str = "run") -> Explored:
    """Reset the simulator (seeded start heading) and explore, unless ablated (SemaFORR-A)."""
    sim = LocalSim(Simulator(world, cfg), run_id)
    view = sim.reset(seed=seed)
    followed = Followed(sensed_map(cfg, world.bounds))  # what the arbiter node takes from `sim/view`
    followed.observe(view)
    final = None
    samples: list[list[float]] = []
    if not ablation:
        core = HLCExplorer(world.bounds, cfg)
        every = COVERAGE_EVERY_S
        while (action := core.decide(view)) is not None:
            view = sim.act(view.step, action)
            followed.observe(view)
            if view.sim_time_s >= every:
                samples.append([round(view.sim_time_s, 3), round(coverage_of(world, core.skeleton), 4)])
                every += COVERAGE_EVERY_S
        final = skeleton_message(run_id, core.skeleton, view.step, view.sim_time_s, True, core, view)
    done = followed.explored() if not ablation else (0.0, 0.0)
    return Explored(sim.core.state(), view, followed.path, followed.sensed, final, done, samples)


def wire_travel(world: World, cfg: Config, explored: Explored, seed: int = 0, run_id: str = "run",
                show_model=None) -> tuple[LocalSim, Panel, Navigator]:
    """The simulator where `explored` left it (used as it is: copy it first to keep it), the
    advisors' panel holding its sensed map, and the navigator over both, in one process."""
    core = Simulator(world, cfg)
    core.set_state(explored.sim_state)
    sim = LocalSim(core, run_id)
    panel = Panel(cfg, world.bounds, sensed=explored.sensed)
    nav = Navigator(cfg, panel.advise, SkeletonPlanner(cfg.planner), seed=seed, skeleton=explored.final,
                    path=explored.path, sensed=panel.sensed, run_id=run_id, bounds=world.bounds,
                    on_model=learned_to(panel.learned, show_model))
    return sim, panel, nav


def run_task(world: World, cfg: Config, targets: list[tuple[float, float]], seed: int = 0,
             ablation: bool = False, run_id: str = "run", progress=None, recording=None,
             explored: Explored | None = None, decision_s: list | None = None, png="") -> dict:
    """`progress(targets_done, reached_so_far)` is called after each target (a progress bar);
    `recording` (a `shared.logging.Recording`) shows the travel in Rerun; `explored` (from
    `explore` with the same world, config, seed and ablation) skips exploring again: it is
    copied, never changed. `decision_s`, a list, is given each decision's wall time (seconds,
    in order), which the run's JSON sums up as `decision_ms`. `png`: draw the run there, a path or
    a binary file (`services.arbiter.figure`)."""
    t_wall = time.perf_counter()
    if explored is None:
        explored = explore(world, cfg, seed, ablation, run_id)
        mine = explored
    else:
        mine = copy.deepcopy(explored)
    sim, panel, nav = wire_travel(world, cfg, mine, seed, run_id,
                                  recording.spatial_model if recording is not None else None)
    show = travel_log(recording, nav, cfg, world=world) if recording is not None else None
    result = travel(world, cfg, nav, mine.view, targets, lambda v, a: sim.act(v.step, a), mine.explore, t_wall,
                    seed, ablation, progress, show, coverage=mine.coverage)
    result["run_id"], result["transport"] = run_id, "local"
    if decision_s is not None:
        decision_s.extend(nav.decision_s)
    if png:
        from .figure import run_png

        run_png(world, nav, len(mine.path), result, png)
    return result


def travel(world: World, cfg: Config, nav: Navigator, view, targets, act, explore: tuple[float, float],
           t_wall: float, seed: int, ablation: bool, progress=None, on_decision=None, coverage=None,
           journal=None, start_index: int = 0, resume_current: bool = False, initial=None) -> dict:
    """Reach the targets in order from `view` (`act(view, action) -> next view`); the run's JSON.
    `coverage`: [sim time, coverage] samples of the exploration, if any. `journal(kind, **fields)`
    is told where the task is (`services.arbiter.journal`). A resumed task starts at
    `start_index` (with that target already begun, when `resume_current`) from the `initial`
    (coverage, model) the journal kept."""
    from .journal import plan_dict, record_dict

    if initial is None:
        coverage_initial, model_initial = coverage_of(world, nav.skeleton), model_json(world, nav.skeleton)
        if journal is not None:
            journal("initial", coverage_initial=coverage_initial, model_initial=model_initial)
    else:
        coverage_initial, model_initial = initial
    over_time = [list(c) for c in (coverage or [])] + [[round(view.sim_time_s, 3), round(coverage_initial, 4)]]
    for index, target in enumerate(targets):
        if index < start_index:
            continue
        if not (resume_current and index == start_index):
            nav.begin(target, view)
            if journal is not None:
                journal("target", index=index, step=view.step, plan=plan_dict(nav.plan))
        while (action := nav.decide(view)) is not None:
            if on_decision is not None:
                on_decision(index, view, nav.last_decision)
            view = act(view, action)
        if journal is not None:
            journal("done", index=index, record=record_dict(nav.records[-1]))
        over_time.append([round(view.sim_time_s, 3), round(coverage_of(world, nav.skeleton), 4)])
        if progress is not None:
            progress(len(nav.records), sum(r.reached for r in nav.records))
    result = result_of(world, nav, explore, coverage_initial, t_wall, seed, ablation)
    result["coverage_over_time"] = over_time
    result["model_initial"], result["model_final"] = model_initial, model_json(world, nav.skeleton)
    return result


def credits_by_kind(records) -> dict:
    """`mandates_won` (tier-1 advisor: mandates that decided) and `votes_won` (tier-3 advisor:
    votes whose winner was its favourite) over every target."""
    out = {"mandates_won": {}, "votes_won": {}}
    for r in records:
        for credit, n in r.credits.items():
            kind, name = credit.split(":", 1)
            table = out["mandates_won" if kind == "mandate" else "votes_won"]
            table[name] = table.get(name, 0) + n
    return {k: dict(sorted(v.items())) for k, v in out.items()}


def result_of(world: World, nav: Navigator, explore, coverage_initial, t_wall, seed, ablation) -> dict:
    records = nav.records
    reached = sum(r.reached for r in records)
    decisions = sum(nav.decisions_by_tier.values())
    return {
        "world": world.name, "seed": seed, "ablation": ablation,
        "targets_total": len(records), "targets_reached": reached,
        "success_rate": round(reached / max(1, len(records)), 4),
        "travel_time_s": round(sum(r.time_s for r in records), 3),
        "distance_m": round(sum(r.distance_m for r in records), 3),
        # over the targets reached only (comparable with a navigator that gives up sooner or later)
        "travel_time_reached_s": round(sum(r.time_s for r in records if r.reached), 3),
        "distance_reached_m": round(sum(r.distance_m for r in records if r.reached), 3),
        "given_up_early": sum(not r.reached and r.actions < nav.cfg.navigation.actions_per_target for r in records),
        "exploration_time_s": round(explore[0], 3), "exploration_distance_m": round(explore[1], 3),
        "coverage_initial": round(coverage_initial, 4), "coverage_final": round(coverage_of(world, nav.skeleton), 4),
        "heuristic_fraction": round(nav.decisions_by_tier.get(3, 0) / max(1, decisions), 4),
        "decisions_by_tier": {str(k): v for k, v in sorted(nav.decisions_by_tier.items())},
        **credits_by_kind(records),
        "decisions_without_advice": nav.missing_advice,
        "planning_time_s": round(sum(nav.plan_s) / max(1, len(nav.plan_s)), 6),
        "plan_ms": timing_ms(nav.plan_s), "skeleton_update_ms": timing_ms(nav.update_s),
        "decision_ms": timing_ms(nav.decision_s),
        "skeleton": {"vertices": len(nav.skeleton.regions), "edges": len(nav.skeleton.edges)},
        "spatial_model": nav.model.summary(), "learn_ms": timing_ms(nav.learn_s),
        "collisions": sum(r.collisions for r in records), "retraces": sum(r.retraces for r in records),
        "wall_time_s": round(time.perf_counter() - t_wall, 3),
        "trajectory_sha256": trajectory_digest(nav.path), "final_pose": list(nav.final_pose),
        "per_target": [{"target": list(r.target), "start": [round(v, 6) for v in r.start], "reached": r.reached, "actions": r.actions,
                        "time_s": round(r.time_s, 3), "distance_m": round(r.distance_m, 3),
                        **({"reason": r.reason} if not r.reached else {}), "retraces": r.retraces,
                        "plan_regions": r.plan_regions, "plan_rules": list(r.plan_rules),
                        "waypoints": [[round(x, 3), round(y, 3)] for x, y in r.waypoints],
                        "directions": directions(r.waypoints, r.heading) if r.waypoints else []}
                       for r in records],
    }
