"""HLC (III): deliberate exploration for high-level connectivity. Pure: views in, actions out.

`HLCExplorer.decide(view)` is called once per decision point, in lock-step, and returns the
next action, or None when exploration is over (no candidate remains, or the time limit).

The plan reads like section III because it is written as a coroutine that yields actions:
spin in place until a first candidate appears; then repeatedly take the best candidate from
the list, travel to its start through the passage network (breadth-first search), orient along
its stretch and pursue it as a passage until one of the three stopping conditions; when the
list is empty, travel to the labelled cell farthest away and look again. Every decision point
also records its pose, view and Table 1 features, glimpses stretches for the candidate list,
and maps occupancy into the passage grid. After each passage, the skeleton is rebuilt.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field
from typing import Generator

import numpy as np

from shared.config import Config
from shared.geometry import cell_index, wrap_angle
from shared.messages import Action, Pose, SkeletonUpdate, View
from shared.perception import free_distance, free_distances, robust_ranges, scan_points

from .features import sector_masks, view_features
from .grid import OBSTRUCTED, PassageGrid, PassageNetwork, occupancy_counts, unobstructed
from .rooms import RoomClassifier
from .skeleton import Region, RegionView, Skeleton, build_skeleton, grow_regions, to_message
from .visibility import ProfileLayout, RegionProfiles
from .stretches import Candidate, Stretch, find_stretches, similar

Plan = Generator[Action, View, None]


@dataclass
class DecisionPoint:
    step: int
    x: float
    y: float
    theta: float
    sim_time_s: float
    features: np.ndarray
    clearance: float  # nearest obstruction in the view (its minimum range), metres
    passage: int  # the passage being explored at this decision point, 0 when not pursuing
    ranges: np.ndarray  # the view itself (float32), kept for visibility queries later


@dataclass
class PassageRecord:
    number: int
    candidate: Candidate
    steps: list[int] = field(default_factory=list)
    length_m: float = 0.0
    ended_by: str = ""


BACK_OFF_AWAY = math.radians(20.0)  # a back-off heading leaves the contact at least this far off square


def circular_mean(angles) -> float:
    a = np.asarray(angles, dtype=np.float64)
    return float(math.atan2(np.sin(a).sum(), np.cos(a).sum()))


def skeleton_message(run_id: str, sk: Skeleton, step: int, sim_time_s: float, final: bool = False,
                     explorer: HLCExplorer | None = None, laser=None) -> SkeletonUpdate:
    """A skeleton version as a message; with the explorer, each region carries the view at its centre
    (`planner.region_visibility: views`: its visibility profile, laid out as `ProfileLayout`)."""
    if explorer is not None and explorer.profiles is not None and laser is not None:
        laser = ProfileLayout(float(laser.range_max))
    return to_message(sk, run_id, explorer.region_view if explorer is not None else None, step=step,
                      sim_time_s=sim_time_s, final=final, laser=laser)


FRONTIER_CELL_M = 0.25  # the cells of the frontier trips' beam masks (ours): a 1 m gap is four of them
FRONTIER_TRIES, FRONTIER_GOALS, FRONTIER_VIEWS = 40, 25, 12  # frontier cells, goals near each, views to check
FRONTIER_VIEW_M = 8.0  # a goal is checked from decision points this near it


def _beside(mask: np.ndarray) -> np.ndarray:
    """Cells with a 4-neighbour in `mask`."""
    out = np.zeros_like(mask)
    out[1:, :] |= mask[:-1, :]
    out[:-1, :] |= mask[1:, :]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    return out


class HLCExplorer:
    def __init__(self, bounds: tuple[float, float, float, float], config: Config,
                 rooms: RoomClassifier | None = None):
        self.cfg = config
        self.x = config.explorer
        self.radius = config.robot.radius_m
        self.grid = PassageGrid(bounds, self.x.cell_m)
        # the frontier trips (ours, `explorer.frontier_attempts`): cells some beam of a decision point's view
        # crossed, and cells some beam ended in; filled from the decision points when a trip is planned
        self.beams = PassageGrid(bounds, FRONTIER_CELL_M)  # its own finer cells; labels unused
        self.beam_crossed = np.zeros(self.beams.labels.shape, dtype=bool)
        self.beam_ended = np.zeros(self.beams.labels.shape, dtype=bool)
        self._beams_upto = 0
        self.network = PassageNetwork()
        self.rooms = rooms or (RoomClassifier.from_file(self.x.room_rules) if self.x.room_rules
                               else RoomClassifier.default())
        self.candidates: list[Candidate] = []
        self.considered: list[Stretch] = []  # every stretch ever listed (III-A, second condition)
        self.explored: list[Stretch] = []
        self.passages: dict[int, PassageRecord] = {}
        self.points: list[DecisionPoint] = []
        self.path: list[tuple[float, float]] = []
        self.regions: list[Region] = []
        # planner.region_visibility: views: each region's visibility profile, from every decision point in it
        self.profiles = RegionProfiles() if config.planner.region_visibility == "views" else None
        self.skeleton = Skeleton()
        self.skeleton_updates: list[Skeleton] = []  # versions produced since the last drain
        self.distance_m = 0.0
        self.done = False
        self.room_views = 0  # decision points whose view III-A's classifier calls a room
        self.set_aside_in_rooms: list[Candidate] = []  # qualified stretches seen from those views
        # III-C's last attempts: where each went, when it began, and how many candidates its look found
        self.last_attempts: list[dict] = []
        self.blocked_starts: list[tuple[float, float]] = []  # where a passage was blocked at once (ours)
        self.ended_by = ""
        self.current_passage = 0
        self._passage_heading = 0.0
        self.events: list[str] = []  # what happened, for logs (drained by the node)
        self.phase = "look"
        self.time_by_phase: dict[str, float] = {}
        self.decisions_by_phase: dict[str, int] = {}
        self._view: View | None = None
        self._stretches: list[Stretch] = []
        self._plan: Plan | None = None
        rot = np.asarray(config.actions.rotate_rad)
        self._big_turn = int(np.argmin(np.abs(rot - math.radians(45))))

    # -- the lock-step interface --------------------------------------------------------------

    def decide(self, view: View) -> Action | None:
        if self.done:
            return None
        if self._view is not None:  # charge the last action's time to the phase that chose it
            spent = view.sim_time_s - self._view.sim_time_s
            self.time_by_phase[self.phase] = self.time_by_phase.get(self.phase, 0.0) + spent
            self.decisions_by_phase[self.phase] = self.decisions_by_phase.get(self.phase, 0) + 1
        self._record(view)
        if view.sim_time_s >= self.x.minutes * 60.0:
            self._finish("time limit")
            return None
        try:
            if self._plan is None:
                self._plan = self._explore()
                action = next(self._plan)
            else:
                action = self._plan.send(view)
        except StopIteration:
            self._finish(self.ended_by or "no candidates remain")
            return None
        return action

    def view_of(self, step: int) -> DecisionPoint | None:
        """The decision point recorded at view `step` (the view a region was built around)."""
        k = step - self.points[0].step if self.points else -1
        return self.points[k] if 0 <= k < len(self.points) and self.points[k].step == step else None

    def region_view(self, step: int) -> RegionView | None:
        """The view (heading, ranges) of the decision point at view `step`, for `to_message`; with
        `planner.region_visibility: views`, the profile of the region built around it."""
        if self.profiles is not None:
            return self.profiles.view(step)
        d = self.view_of(step)
        return None if d is None else (d.theta, d.ranges)

    def drain_skeleton_updates(self) -> list[Skeleton]:
        out, self.skeleton_updates = self.skeleton_updates, []
        return out

    def drain_events(self) -> list[str]:
        out, self.events = self.events, []
        return out

    def end(self, why: str) -> None:
        """End exploration from outside (a follower told where the recorded exploration ended)."""
        if not self.done:
            self._finish(why)

    def _finish(self, why: str) -> None:
        if self.current_passage:
            self._close_passage(why)
        self.done = True
        self.ended_by = why
        self.events.append(f"exploration ends: {why}")

    # -- every decision point -----------------------------------------------------------------

    def _record(self, view: View) -> None:
        p = view.pose
        previous = self.path[-1] if self.path else None
        if previous is not None:
            step = math.hypot(p.x - previous[0], p.y - previous[1])
            self.distance_m += step
            if self.current_passage:
                self.passages[self.current_passage].length_m += step
        self.path.append((p.x, p.y))
        ranges = robust_ranges(view).astype("<f4")  # a lone wrong beam outvoted; exact scans as they are
        self.points.append(DecisionPoint(view.step, p.x, p.y, p.theta, view.sim_time_s,
                                         view_features(view, self.x), float(ranges.min()),
                                         self.current_passage, ranges))
        self._view = view
        self._map_occupancy(view)
        if previous is not None:  # after mapping: the cell just entered may only now be labelled
            self._connect_travel(previous, (p.x, p.y))
        self._stretches = find_stretches(view, self.radius, self.x)
        room = self.rooms.is_room(self.points[-1].features)
        self.room_views += room
        for s in self._stretches:
            if self.current_passage and abs(wrap_angle(s.direction - self._passage_heading)) < self.x.continuation_rad:
                continue  # the passage being explored, seen further on: _extend follows it
            c = Candidate(s, p, view.step, tuple(self.points[-1].features))
            if not room:
                self._offer(c)
            elif not self._qualifies(s):
                self.set_aside_in_rooms.append(c)  # III-A's fourth condition; an open floor may want it back

    def _open_floor(self) -> bool:
        """Most views so far were rooms by III-A's classifier: the floor is open (an open-plan
        office, an atrium, halls around pillars), not rooms off hallways."""
        return self.room_views > self.x.open_floor_room_share * max(1, len(self.points))

    def _readmit_room_stretches(self) -> int:
        """On an open floor, the stretches the room rule set aside go on the list (ours): there the
        rule would leave nothing to explore. Passages pursued from them do not end by widening
        (III-B): open space is wide from the start. Returns how many were listed."""
        pool, self.set_aside_in_rooms = self.set_aside_in_rooms, []
        listed = len(self.candidates)
        for c in pool:
            self._offer(dataclasses.replace(c, open_space=True))
        return len(self.candidates) - listed

    def _map_occupancy(self, view: View) -> None:
        """III-B: label adjacent unobstructed cells with the current passage, obstructed ones within 4 m."""
        p = view.pose
        counts = occupancy_counts(p.x, p.y, p.theta, robust_ranges(view), view.angles(), view.range_max,
                                  self.grid, self.x.obstructed_within_m)
        here = self.grid.cell_of(p.x, p.y)
        if self.current_passage and self.grid.inside(here):
            self.grid.labels[here] = self.current_passage
            self.network.add_cell(here)
        for cell, hp in counts.items():
            if not self.grid.inside(cell) or cell == here:
                continue
            cx, cy = self.grid.centre(cell)
            dist = math.hypot(cx - p.x, cy - p.y)
            if not unobstructed(hp, self.x.unobstructed_ratio):
                if dist <= self.x.obstructed_within_m and self.grid.labels[cell] == 0:
                    self.grid.labels[cell] = OBSTRUCTED
                continue
            if self.current_passage and dist <= self.x.adjacent_m and self._beside(here, cell, p.theta):
                if self.grid.labels[cell] <= 0:
                    self.grid.labels[cell] = self.current_passage
                self.network.add_cell(cell)
                self._link_sideways(here, cell)

    def _beside(self, here: tuple[int, int], cell: tuple[int, int], theta: float) -> bool:
        """Immediately left or right of the robot: across its heading, not ahead or behind."""
        dx, dy = cell[0] - here[0], cell[1] - here[1]
        along = dx * math.cos(theta) + dy * math.sin(theta)
        return abs(along) <= 0.75

    def _link_sideways(self, here: tuple[int, int], cell: tuple[int, int]) -> None:
        """A view labelled an adjacent cell: link it to the robot's cell through its neighbours."""
        di, dj = cell[0] - here[0], cell[1] - here[1]
        steps = max(abs(di), abs(dj))
        prev = here
        for k in range(1, steps + 1):
            nxt = (here[0] + round(di * k / steps), here[1] + round(dj * k / steps))
            if nxt in self.network.graph and prev in self.network.graph:
                self.network.connect(prev, nxt)
            prev = nxt

    def _connect_travel(self, a: tuple[float, float], b: tuple[float, float]) -> None:
        ca, cb = self.grid.cell_of(*a), self.grid.cell_of(*b)
        if ca != cb and ca in self.network.graph and cb in self.network.graph:
            self.network.connect(ca, cb)

    # -- the candidate list (III-A) -----------------------------------------------------------

    def _qualifies(self, s: Stretch) -> str:
        """'' when the stretch qualifies as a candidate, else the condition it fails."""
        if not s.length > s.width:
            return "not longer than wide"
        if any(self._redundant(s, t) for t in self.considered):
            return "similar to a listed or considered candidate"
        return self._blocked_here(s) or self._uncovered(s)

    def _blocked_here(self, s: Stretch) -> str:
        if any(math.dist(s.start, b) <= self.x.blocked_within_m for b in self.blocked_starts):
            return "starts where a passage was blocked at once"
        return ""

    def _uncovered(self, s: Stretch) -> str:
        labels = [self.grid.label_at(*pt) for pt in s.points()]
        if any(lab == OBSTRUCTED for lab in labels):
            return "start, midpoint or end obstructed"
        if sum(lab > 0 for lab in labels) > 1:
            # ours: a stretch whose ends lie on passages but whose middle does not joins them
            # through unexplored space (it closes a loop), which is new and useful information
            if not (self.x.link_stretches and labels[1] == 0 and labels[0] != labels[2]):
                return "already covered by a passage"
        return ""

    def _offer(self, c: Candidate) -> None:
        if self._qualifies(c.stretch):
            return
        self.considered.append(c.stretch)
        if c.stretch.average_length > self.x.front_factor * self.x.stretch_min_m:
            self.candidates.insert(0, dataclasses.replace(c, front=True))
        else:
            self.candidates.append(c)

    def _still_worth_it(self, c: Candidate) -> bool:
        """III-C: uncovered in the passage grid and dissimilar from every explored candidate; on
        an open floor (ours) also mostly new: see `novelty`."""
        if self._uncovered(c.stretch) or self._blocked_here(c.stretch) or \
                any(self._redundant(c.stretch, t) for t in self.explored):
            return False
        if self.x.open_floor_novelty > 0 and (c.open_space or self._judged_open()):
            return self.novelty(c.stretch) >= self.x.open_floor_novelty
        return True

    def _judged_open(self) -> bool:
        return len(self.points) >= self.x.open_floor_after and self._open_floor()

    def novelty(self, s: Stretch) -> float:
        """The share of the cells along the stretch, one a metre from its start to its end, that
        no passage has labelled yet (a passage labels the cells up to 2 m beside its way)."""
        n = max(1, int(s.length // self.grid.cell))
        c, sn = math.cos(s.direction), math.sin(s.direction)
        fresh = sum(self.grid.label_at(s.start[0] + k * s.length / n * c, s.start[1] + k * s.length / n * sn) == 0
                    for k in range(n + 1))
        return fresh / (n + 1)

    def _redundant(self, s: Stretch, t: Stretch) -> bool:
        """III-A's similarity, except (ours, `explorer.longer_not_similar`) that a stretch reaching
        more than d beyond a similar one is a longer view of that hallway, not a copy of it."""
        if not similar(s, t, self.x.similar_within_m, self.x.similar_overlap):
            return False
        return not (self.x.longer_not_similar and s.length > t.length + self.x.stretch_min_m)

    def _next_candidate(self) -> Candidate | None:
        """III-C: from the top of the list, the first candidate still worth exploring.

        With `nearest_front` (ours), among the candidates at the front (average length > 2d) the
        one nearest through the passage network is taken first: the paper's order, less travel.
        With `nearest_first` (ours, off by default), the nearest of all, front or back: travel
        between candidates is most of an exploration's time, and the paper's order crosses the
        floor again and again; but on floors with many rooms it enters rooms before hallways.
        """
        self.candidates = [c for c in self.candidates if self._still_worth_it(c)]
        if not self.candidates:
            return None
        front = [k for k, c in enumerate(self.candidates) if c.front]
        if self.x.nearest_first:
            front = list(range(len(self.candidates)))
        k = 0
        if (self.x.nearest_front or self.x.nearest_first) and len(front) > 1 and len(self.network.graph):
            p = self._view.pose
            here = self._nearest_vertex(self.grid.cell_of(p.x, p.y))
            hops = self.network.hops_from(here)
            far = len(self.network.graph) + 1

            def cost(i: int) -> tuple[float, int]:
                c = self.candidates[i]
                v = self._nearest_vertex(self.grid.cell_of(*c.stretch.start))
                return (hops.get(v, far), i)

            k = min(front, key=cost)
        return self.candidates.pop(k)

    # -- the plan -------------------------------------------------------------------------------

    def _explore(self) -> Plan:
        yield from self._look_around(until_candidate=True)
        attempts = frontier_tries = 0
        while True:
            cand = self._next_candidate()
            if cand is None and self._open_floor() and self._readmit_room_stretches():
                self.events.append("open floor: stretches seen from room-like views are candidates again")
                cand = self._next_candidate()
            if cand is None:
                goal, kind, via = None, "farthest", None
                if attempts < self.x.last_attempts:
                    target = self._farthest_labelled_cell()
                    goal = self.grid.centre(target) if target is not None else None
                if goal is None and frontier_tries < self.x.frontier_attempts:
                    goal, via = self._frontier() or (None, None)
                    kind = "frontier"
                    frontier_tries += goal is not None
                if goal is None:
                    self.ended_by = "no candidates remain"
                    return
                attempts += kind == "farthest"
                where = f"({goal[0]:.1f}, {goal[1]:.1f})"
                self.events.append("candidate list empty: travelling to " +
                                   (f"the farthest labelled cell {where}" if kind == "farthest"
                                    else f"the edge of what the laser has seen {where}"))
                attempt = {"sim_time_s": round(self._view.sim_time_s, 3), "to": [round(v, 2) for v in goal],
                           "kind": kind}
                self.last_attempts.append(attempt)
                if via is not None:  # the place that saw the goal with a clear way for the body, then straight on
                    if (yield from self._travel_through_network(via)):
                        yield from self._goto([goal], within=self.x.start_within_m)
                else:
                    yield from self._travel_through_network(goal)
                yield from self._look_around(until_candidate=False)
                attempt["candidates_found"] = len(self.candidates)
                continue
            attempts = frontier_tries = 0
            setbacks = self.network.setbacks
            arrived = yield from self._travel_through_network(cand.stretch.start)
            if not arrived:
                # pursued from elsewhere it would label some other place with this passage
                where = f"({cand.stretch.start[0]:.1f}, {cand.stretch.start[1]:.1f})"
                if self.network.setbacks > setbacks and cand.retries < self.x.travel_retries:
                    # the trip gave up where the network has now been charged: once the rest of the
                    # list is done, the way there may go round
                    self.candidates.append(dataclasses.replace(cand, front=False, retries=cand.retries + 1))
                    self.events.append(f"candidate put back at the end of the list: its start {where} "
                                       "was not reached, the way there is charged")
                else:
                    self.events.append(f"candidate set aside: its start {where} was not reached")
                continue
            ex, ey = cand.stretch.end
            p = self._view.pose
            yield from self._orient(math.atan2(ey - p.y, ex - p.x))
            yield from self._pursue(cand)

    def _look_around(self, until_candidate: bool) -> Plan:
        """Rotate in place through a full turn (or until a candidate appears)."""
        self.phase = "look"
        turned = 0.0
        size = self.cfg.actions.rotate_rad[self._big_turn]
        while turned < 2 * math.pi - 1e-6:
            if until_candidate and self.candidates:
                return
            yield Action("left", self._big_turn)
            turned += size

    def _orient(self, direction: float) -> Plan:
        self.phase = "orient"
        for _ in range(16):
            err = wrap_angle(direction - self._view.pose.theta)
            if abs(err) <= self.x.aim_tolerance_rad:
                return
            yield self._turn(err)

    def _turn(self, err: float) -> Action:
        rot = np.asarray(self.cfg.actions.rotate_rad)
        size = int(np.argmin(np.abs(rot - abs(err))))
        return Action("left" if err > 0 else "right", size)

    def _face(self, goal: float) -> Generator[Action, View, None]:
        """Turn (at most four turns) until the heading is within half the aim tolerance of `goal`."""
        for _ in range(4):
            err = wrap_angle(goal - self._view.pose.theta)
            if abs(err) <= self.x.aim_tolerance_rad / 2:
                break
            yield self._turn(err)

    def _forward(self, want_m: float, direction: float = 0.0) -> Action | None:
        room = free_distance(self._view, self.radius, direction) - self.cfg.robot.move_margin_m
        limit = min(want_m, room)
        sizes = self.cfg.actions.forward_m
        fits = [k for k, d in enumerate(sizes) if d <= limit + 1e-9]
        return Action("forward", fits[-1]) if fits else None

    def _ahead_m(self) -> float:
        """III-B: how much room is directly in front of the body (beams within 5 degrees)."""
        v = self._view
        front = np.abs(v.angles()) <= math.radians(5.0)
        return float(robust_ranges(v)[front].min()) - self.radius

    def _side_clearances(self) -> tuple[float, float]:
        v = self._view
        _, left, right = sector_masks(v.angles(), self.x)
        r = robust_ranges(v)
        # distance from the body's edge to the nearest obstruction on each side
        return float(r[left].min()) - self.radius, float(r[right].min()) - self.radius

    # -- pursuing a candidate (III-B) -----------------------------------------------------------

    def _pursue(self, cand: Candidate) -> Plan:
        self.phase = "pursue"
        number = len(self.passages) + 1
        record = PassageRecord(number, cand)
        self.passages[number] = record
        self.current_passage = number
        self._passage_heading = cand.stretch.direction
        self.explored.append(cand.stretch)
        self.events.append(f"passage {number}: pursuing a {cand.stretch.length:.1f} m stretch from "
                           f"({cand.stretch.start[0]:.1f}, {cand.stretch.start[1]:.1f})")
        orientations: deque[float] = deque(maxlen=self.x.orientation_window)
        max_widths: list[float] = []
        end = cand.stretch.end
        decisions = 0
        sidestep = avoiding = False
        orientations.append(cand.stretch.direction)
        while True:
            v = self._view
            p = v.pose
            record.steps.append(v.step)
            decisions += 1
            if decisions > self.x.decisions_per_candidate:
                self._close_passage("decision limit")
                return
            bearing = math.atan2(end[1] - p.y, end[0] - p.x)
            if avoiding and abs(wrap_angle(bearing - p.theta)) <= self.x.aim_tolerance_rad:
                avoiding = False  # back on course after going around something
            if not avoiding:  # a detour around a post is not a turn into another passage
                orientations.append(p.theta)
            mean_heading = circular_mean(orientations)
            self._passage_heading = mean_heading
            end = self._extend(end, mean_heading)
            ahead = self._ahead_m()
            if math.hypot(end[0] - p.x, end[1] - p.y) <= self.x.end_within_m or ahead <= self.x.end_ahead_m:
                self._close_passage("end")
                return
            if (not avoiding and len(orientations) > 1
                    and abs(wrap_angle(p.theta - mean_heading)) > self.x.hard_turn_rad):
                self._close_passage("hard turn")
                return
            feats = self.points[-1].features
            max_widths.append(feats[4] + feats[6])  # left max + right max (Table 1)
            front_max = feats[1]
            # "average maximum width": the median, so the views at a junction or an open door
            # (which see far to the side) do not end a hallway that begins there
            # across open space (a stretch the room rule set aside, or anywhere on a floor judged
            # open over enough views) it is wide from the start: no widening marks a room there
            open_space = cand.open_space or self._judged_open()
            if (len(max_widths) > self.x.widening_after and not open_space
                    and record.length_m + front_max < self.x.widening_factor * float(np.median(max_widths))):
                self._close_passage("widening")
                return
            bearing = math.atan2(end[1] - p.y, end[0] - p.x)
            err = wrap_angle(bearing - p.theta)
            left, right = self._side_clearances()
            action = None
            if not sidestep and min(left, right) < self.x.obstruction_margin_m:
                # too close on one side: turn slightly away, then step (III-B)
                action = Action("right" if left < right else "left", 0)
                sidestep = True
            elif not sidestep and abs(err) > self.x.aim_tolerance_rad:
                action = self._turn(err)
            else:
                sidestep = False
                dist = math.hypot(end[0] - p.x, end[1] - p.y)
                action = self._forward(min(self.x.move_m, dist))
                if action is None or self.cfg.actions.forward_m[action.size] < 0.5 * min(self.x.move_m, dist):
                    # something stands in the way (a post): go around it
                    moved = yield from self._step_to(end, self.x.move_m)
                    if not moved:
                        self._close_passage("blocked")
                        return
                    avoiding = moved == "detour"
                    continue
            yield action

    def _step_to(self, target: tuple[float, float], max_step: float) -> Generator[Action, View, str]:
        """One step toward the target: straight on when the way is clear; otherwise the heading
        in view (every 5 degrees) whose clear step ends nearest the target, away from where the
        robot has just been, so going round a post does not turn into pacing beside it.
        Returns "straight", "detour", or "" when no step was possible."""
        p = self._view.pose
        dist = math.hypot(target[0] - p.x, target[1] - p.y)
        want = min(max_step, dist)
        bearing = wrap_angle(math.atan2(target[1] - p.y, target[0] - p.x) - p.theta)
        smallest = self.cfg.actions.forward_m[0]
        margin = self.cfg.robot.move_margin_m
        if abs(bearing) <= abs(self._view.angle_min) and \
                free_distance(self._view, self.radius, bearing) - margin >= min(want, 0.8 * self.x.move_m):
            heading, step_len, kind = bearing, want, "straight"
        else:
            lim = abs(self._view.angle_min)
            headings = np.arange(-lim, lim + 1e-9, math.radians(5.0))
            free = free_distances(self._view, self.radius, headings) - margin
            step = np.minimum(want, free)
            ok = step >= smallest - 1e-9
            if not ok.any():
                return ""
            qx = p.x + step * np.cos(p.theta + headings)
            qy = p.y + step * np.sin(p.theta + headings)
            score = np.hypot(target[0] - qx, target[1] - qy) + 0.2 * np.abs(headings)
            recent = np.asarray(self.path[-30:])
            near = (np.hypot(qx[:, None] - recent[None, :, 0], qy[:, None] - recent[None, :, 1]) < 0.4).sum(axis=1)
            score = np.where(ok, score + 0.5 * near, np.inf)
            k = int(np.argmin(score))
            heading, step_len, kind = float(headings[k]), float(step[k]), "detour"
        goal = wrap_angle(p.theta + heading)
        yield from self._face(goal)
        action = self._forward(step_len) or self._forward(smallest)
        if action is None:
            # turns come in fixed sizes: the robot may face a degree or two off `goal`, into what
            # blocks it (a body grazing a jog's corner); the smallest turn toward `goal` clears it
            err = wrap_angle(goal - self._view.pose.theta)
            yield Action("left" if err >= 0 else "right", 0)
            action = self._forward(step_len) or self._forward(smallest)
            if action is None:
                return ""
        yield action
        return kind

    def _extend(self, end: tuple[float, float], heading: float) -> tuple[float, float]:
        """A passage may run past its first stretch: follow the stretch in this view that continues
        it farthest (within continuation_rad of the passage's orientation)."""
        ux, uy = math.cos(heading), math.sin(heading)
        best = end
        best_along = (end[0] - self._view.pose.x) * ux + (end[1] - self._view.pose.y) * uy
        for s in self._stretches:
            if abs(wrap_angle(s.direction - heading)) > self.x.continuation_rad:
                continue
            ex, ey = s.end
            along = (ex - self._view.pose.x) * ux + (ey - self._view.pose.y) * uy
            if along > best_along + 0.5:
                best, best_along = (ex, ey), along
        return best

    def _close_passage(self, why: str) -> None:
        record = self.passages[self.current_passage]
        record.ended_by = why
        self.events.append(f"passage {record.number} ends ({why}) after {record.length_m:.1f} m, "
                           f"{len(record.steps)} decisions")
        if why == "blocked" and record.length_m < self.x.blocked_start_m:
            # not explored: the way in was too narrow from here. Forget the stretch, so the hallway
            # can be listed from its other end, but list nothing again that starts here
            st = record.candidate.stretch
            self.explored = [t for t in self.explored if t is not st]
            self.considered = [t for t in self.considered if t is not st]
            self.blocked_starts.append(st.start)
            self.events.append(f"passage {record.number} was blocked at its start: its stretch is forgotten, "
                               f"nothing starting within {self.x.blocked_within_m:g} m of "
                               f"({st.start[0]:.1f}, {st.start[1]:.1f}) is listed again")
        mine = [d for d in self.points if d.passage == record.number]
        pts = np.array([[d.x, d.y, d.clearance] for d in mine])
        self.current_passage = 0
        self.regions = grow_regions(self.regions, pts, record.number, self.x.region_min_radius_m,
                                    self.x.region_max_radius_m, steps=[d.step for d in mine])
        if self.profiles is not None and self._view is not None:  # every decision point so far, in every region
            self.profiles = RegionProfiles()
            self.profiles.fold_views(self.regions, np.array([[d.x, d.y, d.theta] for d in self.points]),
                                     np.stack([d.ranges for d in self.points]), self._view)
        self._rebuild_skeleton()

    def _rebuild_skeleton(self) -> None:
        new = build_skeleton(self.skeleton, list(self.regions), np.asarray(self.path))
        if new.version != self.skeleton.version:
            self.skeleton = new
            self.skeleton_updates.append(new)

    # -- travel (III-C) ---------------------------------------------------------------------------

    def _farthest_labelled_cell(self) -> tuple[int, int] | None:
        """III-C: the labelled cell farthest from the robot that the network can reach."""
        if not len(self.network.graph):
            return None
        p = self._view.pose
        start = self._nearest_vertex(self.grid.cell_of(p.x, p.y))
        reachable = self.network.component(start)
        return max(reachable, key=lambda c: (math.dist(self.grid.centre(c), (p.x, p.y)), c))

    def _mark_beams(self) -> None:
        """Fold the decision points not yet folded into `beam_crossed` and `beam_ended` (ours), on
        cells of FRONTIER_CELL_M: every beam at its whole length, a sample each 0.2 m (a no-return
        beam crossed everything to range_max). Done only when a frontier trip is planned, so
        exploring costs nothing more until the list runs dry."""
        view = self._view
        angles, rmax, g = view.angles(), view.range_max, self.beams
        t = np.arange(0.0, rmax, 0.8 * g.cell)
        for d in self.points[self._beams_upto:]:
            r = d.ranges.astype(np.float64)
            a = d.theta + angles
            c, s = np.cos(a), np.sin(a)
            returned = r < rmax
            along = t[None, :] < np.where(returned, r - 0.05, rmax)[:, None]
            xs, ys = (d.x + t[None, :] * c[:, None])[along], (d.y + t[None, :] * s[:, None])[along]
            for mask, px, py in ((self.beam_crossed, xs, ys),
                                 (self.beam_ended, d.x + r[returned] * c[returned], d.y + r[returned] * s[returned])):
                i, j = cell_index(g.x0, px, g.cell), cell_index(g.y0, py, g.cell)
                inside = (i >= 0) & (i < g.nx) & (j >= 0) & (j < g.ny)
                mask[i[inside], j[inside]] = True
        self._beams_upto = len(self.points)

    def _frontier(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """Ours (`explorer.frontier_attempts`): where a frontier trip goes, and the decision point
        it goes by; None when there is nowhere.

        A frontier cell (FRONTIER_CELL_M) is one the beams of the robot's views crossed, with no
        beam end in it or beside it, beside a cell no beam entered: the edge of what the laser has
        seen, such as a hallway glimpsed through a gap in its wall, off to the side of every
        stretch the robot could see. (A beam end beside it: the cell lies along a wall seen at a
        grazing angle, whose hits are sparse.) Frontier cells count where no decision point lies
        within `frontier_from_m` (the robot has not looked round there), outside the passage
        grid's obstructed cells, and not within 2 m of an earlier trip's goal; the nearest first (or
        the farthest, `explorer.frontier_order`).
        The trip's goal is a crossed cell within 1.5 m of the frontier cell that some decision
        point's own view shows a clear way to for the body (the frontier cell itself lies at the
        edge of the beams that passed a door jamb): the robot travels to that decision point
        through the passage network, then straight to the goal."""
        self._mark_beams()
        unseen = ~(self.beam_crossed | self.beam_ended)
        near_end = _beside(self.beam_ended) | self.beam_ended
        open_ = self.beam_crossed & ~near_end
        i, j = np.nonzero(open_ & _beside(unseen))
        if not len(i):
            return None
        g = self.beams
        centres = g.centres(np.stack([i, j], axis=1))
        gi, gj = cell_index(self.grid.x0, centres[:, 0], self.grid.cell), cell_index(self.grid.y0, centres[:, 1],
                                                                                     self.grid.cell)
        inside = (gi >= 0) & (gi < self.grid.nx) & (gj >= 0) & (gj < self.grid.ny)
        ok = inside.copy()  # outside the grid counts as obstructed, as `PassageGrid.label` has it
        ok[inside] = self.grid.labels[gi[inside], gj[inside]] != OBSTRUCTED
        stood = np.array([[d.x, d.y] for d in self.points])
        for k0 in range(0, len(stood), 256):  # the nearest decision point, in blocks (cells x points)
            block = stood[k0:k0 + 256]
            ok &= np.hypot(centres[:, None, 0] - block[None, :, 0],
                           centres[:, None, 1] - block[None, :, 1]).min(axis=1) >= self.x.frontier_from_m
        for att in self.last_attempts:
            ok &= np.hypot(centres[:, 0] - att["to"][0], centres[:, 1] - att["to"][1]) >= 2.0
        p = self._view.pose
        away = np.hypot(centres[:, 0] - p.x, centres[:, 1] - p.y)
        order = [int(k) for k in np.argsort(-away if self.x.frontier_order == "farthest" else away, kind="stable")
                 if ok[k]]
        reach = int(round(1.5 / g.cell))
        body = self.radius + self.x.frontier_clear_m
        views: dict[int, View] = {}
        for k in order[:FRONTIER_TRIES]:
            ci, cj = int(i[k]), int(j[k])
            gi, gj = np.nonzero(open_[max(0, ci - reach):ci + reach + 1, max(0, cj - reach):cj + reach + 1])
            goals = g.centres(np.stack([gi + max(0, ci - reach), gj + max(0, cj - reach)], axis=1))
            goals = goals[np.argsort(np.hypot(goals[:, 0] - centres[k, 0], goals[:, 1] - centres[k, 1]),
                                     kind="stable")]
            for gx, gy in goals[:FRONTIER_GOALS]:
                dist = np.hypot(stood[:, 0] - gx, stood[:, 1] - gy)
                for m in np.argsort(dist, kind="stable")[:FRONTIER_VIEWS]:
                    if dist[m] > FRONTIER_VIEW_M:
                        break
                    d = self.points[int(m)]
                    if int(m) not in views:
                        views[int(m)] = dataclasses.replace(self._view, pose=Pose(d.x, d.y, d.theta),
                                                            ranges=d.ranges.astype("<f4").tobytes())
                    bearing = wrap_angle(math.atan2(gy - d.y, gx - d.x) - d.theta)
                    if free_distances(views[int(m)], body, np.array([bearing]))[0] >= dist[m]:
                        return (round(float(gx), 3), round(float(gy), 3)), (d.x, d.y)
        return None

    def _nearest_vertex(self, cell: tuple[int, int]) -> tuple[int, int]:
        if cell in self.network.graph:
            return cell
        return min(self.network.graph.nodes, key=lambda c: ((c[0] - cell[0]) ** 2 + (c[1] - cell[1]) ** 2, c))

    def _travel_through_network(self, goal: tuple[float, float]) -> Generator[Action, View, bool]:
        """To a candidate's start: BFS in the passage network, each cell replaced by two decision points.
        Returns whether the robot got there."""
        p = self._view.pose
        if math.hypot(goal[0] - p.x, goal[1] - p.y) > self.x.near_start_m and len(self.network.graph):
            back = self._way_back() if self.x.travel_retrace else []
            a = self._nearest_vertex(self.grid.cell_of(*back[-1]) if back else self.grid.cell_of(p.x, p.y))
            b = self._nearest_vertex(self.grid.cell_of(*goal))
            cells = self.network.path(a, b) or []
            how = yield from self._goto(back + self._waypoints(cells))
            if how == "no progress":
                self._set_back(cells)
                if self.x.travel_retrace:
                    return False
        yield from self._goto([goal], within=self.x.start_within_m)
        p = self._view.pose
        return math.hypot(goal[0] - p.x, goal[1] - p.y) <= self.x.near_start_m

    def _way_back(self) -> list[tuple[float, float]]:
        """Off the passage network (a detour took the robot through a door): the robot's own path
        back to the last place it stood on a network cell, newest first, a point every 0.5 m or
        so. Empty when the robot stands on the network, or never did."""
        graph = self.network.graph
        if self.grid.cell_of(*self.path[-1]) in graph:
            return []
        out: list[tuple[float, float]] = []
        for q in reversed(self.path[:-1]):
            if not out or math.dist(out[-1], q) >= 0.5:
                out.append(q)
            if self.grid.cell_of(*q) in graph:
                if out[-1] != q:
                    out.append(q)
                return out
        return []

    def _set_back(self, cells: list[tuple[int, int]]) -> None:
        """A trip along `cells` gave up: charge the path's edges next to where the robot stopped,
        and the network's edges beside them running the same way (a gap spans cells side by side)."""
        if self.x.travel_setback_cells <= 0 or len(cells) < 2:
            return
        p = self._view.pose
        centres = np.array([self.grid.centre(c) for c in cells])
        k = int(np.argmin(np.hypot(centres[:, 0] - p.x, centres[:, 1] - p.y)))
        on_path = [(cells[m], cells[m + 1]) for m in range(max(k - 1, 0), min(k + 2, len(cells) - 1))]
        charged = set()
        for u, v in on_path:
            step = (v[0] - u[0], v[1] - u[1])
            mid = ((u[0] + v[0]) / 2, (u[1] + v[1]) / 2)
            for a in ((u[0] + di, u[1] + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)):
                for b in ((a[0] + step[0], a[1] + step[1]), (a[0] - step[0], a[1] - step[1])):
                    near = math.hypot((a[0] + b[0]) / 2 - mid[0], (a[1] + b[1]) / 2 - mid[1]) <= 1.0
                    if near and self.network.graph.has_edge(a, b):
                        charged.add((min(a, b), max(a, b)))
        self.network.charge(sorted(charged), self.x.travel_setback_cells)
        self.events.append(f"travel set back: {len(charged)} network edges near ({p.x:.1f}, {p.y:.1f}) "
                           f"cost {self.x.travel_setback_cells:g} cells more")

    def _waypoints(self, cells: list[tuple[int, int]]) -> list[tuple[float, float]]:
        if not cells:
            return []
        pts = np.array([[d.x, d.y] for d in self.points])
        out: list[tuple[float, float]] = []
        for k, cell in enumerate(cells):
            nxt = cells[k + 1] if k + 1 < len(cells) else cell
            for target in (self.grid.centre(cell), self.grid.centre(nxt)):
                d = np.hypot(pts[:, 0] - target[0], pts[:, 1] - target[1])
                q = tuple(pts[int(np.argmin(d))])
                if not out or out[-1] != q:
                    out.append(q)
        return out

    def _goto(self, waypoints: list[tuple[float, float]], within: float | None = None) -> Plan:
        """Follow waypoints, heading each time for the farthest one the view shows a clear way to.
        Returns how it ended: "arrived", "no progress" or "budget"."""
        self.phase = "travel"
        within = self.x.waypoint_within_m if within is None else within
        last_within = within if len(waypoints) == 1 else self.x.start_within_m
        budget = self.x.travel_decisions
        i, j, stuck, n = 0, 0, 0, len(waypoints)  # i: first unreached, j: the one headed for
        best, since = math.inf, 0
        while budget > 0:
            p = self._view.pose

            def reached(k: int) -> bool:
                w = waypoints[k]
                return math.hypot(w[0] - p.x, w[1] - p.y) <= (last_within if k == n - 1 else within)

            while i < n and reached(i):
                i += 1
            if i >= n:
                return "arrived"
            while j > i and reached(j):
                i = j  # passed a later waypoint: skip everything before it
            j = max(j, i, self._lookahead(waypoints, i))  # only ever moves on: no dithering
            target = waypoints[j]
            err = wrap_angle(math.atan2(target[1] - p.y, target[0] - p.x) - p.theta)
            budget -= 1
            # give up on a trip that has stopped getting anywhere: counted in decisions, turns
            # included, so a cycle of turns and blocked steps in one place ends too
            left = math.hypot(waypoints[-1][0] - p.x, waypoints[-1][1] - p.y) + (n - 1 - i)
            if left < best - 0.5:
                best, since = left, 0
            else:
                since += 1
                if since > self.x.travel_patience:
                    self.events.append("travel gave up: no progress")
                    return "no progress"
            if abs(err) > self.x.aim_tolerance_rad:
                yield self._turn(err)
                continue
            moved = yield from self._step_to(target, self.x.travel_move_m)
            q = self._view.pose
            if moved and self.x.travel_retrace and math.hypot(q.x - p.x, q.y - p.y) < 0.02:
                moved = ""  # the step was taken but the body did not move: pressed against a corner
            if not moved:
                stuck += 1
                if stuck > 2:
                    i, j, stuck = i + 1, i + 1, 0  # no way to this waypoint from here: try the next
                    if self.x.travel_retrace and i < n:
                        # skipping a waypoint is not getting anywhere: the patience counts on
                        best = min(best, math.hypot(waypoints[-1][0] - p.x, waypoints[-1][1] - p.y) + (n - 1 - i))
                    continue
                if self.x.travel_back_off and (yield from self._back_off(target)):
                    continue
                yield self._turn(math.pi / 2 if stuck % 2 else -math.pi / 2)  # look the other way
                continue
            stuck = 0
            if moved == "detour":
                j = i  # something stood in the shortcut: follow the recorded path closely again
        self.events.append("travel budget spent")
        return "budget"

    def _back_off(self, target: tuple[float, float]) -> Generator[Action, View, bool]:
        """A body pressed against a wall's corner (under noise it can touch one: the views read the
        walls a few centimetres off) cannot move toward it at all, nor along the wall it touches.
        Turn to the heading nearest the target's bearing that leads away from the contact (at
        least `BACK_OFF_AWAY` off it) and step: the next step toward the target then clears it.
        False when the view shows nothing touching the body."""
        pts = scan_points(self._view)
        if not len(pts):
            return False
        d = np.hypot(pts[:, 0], pts[:, 1])
        k = int(np.argmin(d))
        if d[k] > self.radius + self.x.touch_m:
            return False
        contact = math.atan2(pts[k, 1], pts[k, 0])  # robot frame
        p = self._view.pose
        bearing = wrap_angle(math.atan2(target[1] - p.y, target[0] - p.x) - p.theta)
        headings = np.arange(-math.pi, math.pi, math.radians(5.0))
        away = np.cos(headings - contact) <= -math.sin(BACK_OFF_AWAY)
        off = np.where(away, np.abs(wrap_angle(headings - bearing)), np.inf)
        goal = wrap_angle(p.theta + float(headings[int(np.argmin(off))]))
        yield from self._face(goal)
        yield self._forward(self.x.back_off_m) or Action("forward", 0)
        return True

    def _lookahead(self, waypoints: list[tuple[float, float]], i: int, horizon: int = 40) -> int:
        """Index of the farthest of the next waypoints (in order) with a clear straight way for the body."""
        p = self._view.pose
        pts = np.asarray(waypoints[i:i + horizon], dtype=np.float64)
        rel = pts - [p.x, p.y]
        dist = np.hypot(rel[:, 0], rel[:, 1])
        bearings = np.arctan2(rel[:, 1], rel[:, 0]) - p.theta
        bearings = wrap_angle(bearings)
        in_view = np.abs(bearings) <= abs(self._view.angle_min)
        clear = in_view & (free_distances(self._view, self.radius, bearings) >= dist)
        if not clear[0]:
            return i
        return i + (len(pts) - 1 if clear.all() else int(np.argmin(clear)) - 1)
