"""The skeleton planner (IV): A* on the skeleton between the robot and the target. Pure.

Each end of a plan is a region chosen as the paper says: the region containing the point; else
a region with visibility (a view recorded in it detects the point: the point lies within that
view's measured free space), the nearest such; else the region with the highest
s = -w x distance + degree. The plan's waypoints interleave the regions' centres with their
connecting edges' endpoints and the midpoint of the path between regions: the point halfway
along the path the robot took (`planner.edge_midpoint: path`, as IV says and the authors'
exits keep it), or halfway along the straight line between the endpoints (`straight`, ours). The planner always
plans on the newest skeleton version it was given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from services.explorer.skeleton import from_message
from services.explorer.visibility import SPAN
from shared.config import PlannerConfig
from shared.geometry import wrap_angle
from shared.messages import SkeletonUpdate


@dataclass(frozen=True)
class Plan:
    waypoints: list[tuple[float, float]]
    regions: list[int]
    start_rule: str  # "contains" | "visible" | "score"
    target_rule: str
    cost_m: float  # along the waypoints
    version: int  # the skeleton version planned on


@dataclass
class SkeletonModel:
    """The skeleton as the planner sees it: circles, their views, and a weighted graph."""

    version: int
    centres: np.ndarray  # (N, 3) x, y, radius
    thetas: np.ndarray  # (N,) heading of each region's view
    ranges: list[np.ndarray | None]  # each region's view (float32), None when it has none
    angle_min: float
    angle_increment: float
    edges: dict[tuple[int, int], tuple[float, tuple[float, float], tuple[float, float], tuple[float, float] | None]]
    graph: nx.Graph = field(default_factory=nx.Graph)

    @classmethod
    def from_update(cls, msg: SkeletonUpdate) -> "SkeletonModel":
        skeleton, views = from_message(msg)
        centres = skeleton.centres()
        edges = {}
        g = nx.Graph()
        g.add_nodes_from(range(len(centres)))
        for (a, b), e in skeleton.edges.items():
            edges[(a, b)] = (e.distance, e.endpoint_a, e.endpoint_b, e.midpoint)
            # through the regions: centre -> endpoint -> transition -> endpoint -> centre
            cost = centres[a, 2] + e.distance + centres[b, 2]
            g.add_edge(a, b, cost=cost)
        thetas = np.array([v[0] if v is not None else 0.0 for v in views])  # a region without a view is never seen
        return cls(msg.version, centres, thetas, [v[1] if v is not None else None for v in views],
                   msg.angle_min, msg.angle_increment, edges, g)

    def containing(self, p: tuple[float, float]) -> int | None:
        if not len(self.centres):
            return None
        d = np.hypot(self.centres[:, 0] - p[0], self.centres[:, 1] - p[1])
        inside = np.flatnonzero(d <= self.centres[:, 2])
        return int(inside[np.argmin(d[inside])]) if inside.size else None

    def seeing(self, p: tuple[float, float], within_m: float = 0.0, rule: str = "centre") -> list[int]:
        """Regions whose recorded view detects p, within `within_m` of the region's centre when
        that is > 0. `rule` 'centre': p lies inside the view's measured free space (the beam
        toward p, and its two neighbours, all reach past it); 'views': each region's view is its
        visibility profile (services.explorer.visibility, 360 bins around the centre) and any of
        the five bins around p's bearing reaches p (the authors' `visibleFromRegion`)."""
        views = self.view_table
        if views is None or self.angle_increment <= 0:
            return []
        dx, dy = p[0] - self.centres[:, 0], p[1] - self.centres[:, 1]
        dist = np.hypot(dx, dy)
        rel = wrap_angle(np.arctan2(dy, dx) - self.thetas)
        beam = np.rint((rel - self.angle_min) / self.angle_increment).astype(np.int64)
        n = views.shape[1]
        if rule == "views":
            beam %= n  # the bins go all the way round
        ok = self.has_view & (beam >= 0) & (beam < n)
        if within_m > 0:
            ok &= dist <= within_m
        rows = np.flatnonzero(ok)
        if rows.size == 0:
            return []
        b = beam[rows]
        if rule == "views":
            reach = np.maximum.reduce([views[rows, (b + d) % n] for d in range(-SPAN, SPAN + 1)])
            return [int(k) for k in rows[dist[rows] <= reach]]
        reach = np.minimum.reduce([views[rows, np.clip(b + d, 0, n - 1)] for d in (-1, 0, 1)])
        return [int(k) for k in rows[dist[rows] < reach]]

    @property
    def view_table(self) -> np.ndarray | None:
        """All regions' views as one (N, beams) array (regions without one read zero)."""
        if not hasattr(self, "_views"):
            n = max((len(r) for r in self.ranges if r is not None), default=0)
            table = np.zeros((len(self.ranges), n), dtype=np.float32)
            for k, r in enumerate(self.ranges):
                if r is not None and len(r) == n:
                    table[k] = r
            self._views = table if n else None
            self.has_view = np.array([r is not None and len(r) == n and n > 0 for r in self.ranges], dtype=bool)
        return self._views

    def degree(self) -> np.ndarray:
        return np.array([self.graph.degree(k) for k in range(len(self.centres))], dtype=np.float64)


class SkeletonPlanner:
    def __init__(self, config: PlannerConfig):
        self.cfg = config
        self.model: SkeletonModel | None = None

    def update(self, msg: SkeletonUpdate) -> bool:
        """Take a skeleton version; older or equal versions than the one held are ignored."""
        if self.model is not None and msg.version <= self.model.version:
            return False
        self.model = SkeletonModel.from_update(msg)
        return True

    def endpoint(self, p: tuple[float, float]) -> tuple[int, str] | None:
        m = self.model
        if m is None or not len(m.centres):
            return None
        k = m.containing(p)
        if k is not None:
            return k, "contains"
        seen = m.seeing(p, self.cfg.visible_within_m, self.cfg.region_visibility)
        if seen:
            d = np.hypot(m.centres[seen, 0] - p[0], m.centres[seen, 1] - p[1])
            return int(seen[int(np.argmin(d))]), "visible"
        dist = np.hypot(m.centres[:, 0] - p[0], m.centres[:, 1] - p[1])
        if self.cfg.score_from_edge:
            dist = dist - m.centres[:, 2]
        score = -self.cfg.score_distance_weight * dist + m.degree()
        return int(np.argmax(score)), "score"  # argmax: ties go to the lowest index, the same every time

    def plan(self, start: tuple[float, float], target: tuple[float, float],
             start_legs: dict[int, float] | None = None, end_legs: dict[int, float] | None = None) -> Plan | None:
        """The plan from `start` to `target`. Each end is the region its rule chooses (above), or,
        given legs (ours: region -> cost of the way between the point and that region's centre,
        from the robot's sensed map), whichever region makes that leg plus the way on the
        skeleton cheapest: one search from all start regions to all end regions at once."""
        m = self.model
        a, b = self.endpoint(start), self.endpoint(target)
        if m is None or a is None or b is None:
            return None
        (sa, rule_a), (sb, rule_b) = a, b
        c = m.centres
        n = len(c)
        sources = {k: v for k, v in (start_legs or {}).items() if 0 <= k < n and math.isfinite(v)}
        sinks = {k: v for k, v in (end_legs or {}).items() if 0 <= k < n and math.isfinite(v)}
        if sources or sinks:
            path = self._cheapest(sources or {sa: 0.0}, sinks or {sb: 0.0})
            if path is None:
                return None
            rule_a, rule_b = ("sensed" if sources else rule_a), ("sensed" if sinks else rule_b)
        else:
            def h(u: int, v: int) -> float:  # straight line between centres: never more than the cost
                return float(math.hypot(c[u, 0] - c[v, 0], c[u, 1] - c[v, 1]))

            try:
                path = nx.astar_path(m.graph, sa, sb, heuristic=h, weight="cost")
            except nx.NetworkXNoPath:
                return None
        waypoints = [(float(c[path[0], 0]), float(c[path[0], 1]))]
        for u, v in zip(path[:-1], path[1:]):
            _, ea, eb, on_path = m.edges[(u, v)] if (u, v) in m.edges else m.edges[(v, u)]
            eu, ev = (ea, eb) if (u, v) in m.edges else (eb, ea)
            if self.cfg.edge_midpoint == "path" and on_path is not None:
                mid = (float(on_path[0]), float(on_path[1]))
            else:
                mid = ((eu[0] + ev[0]) / 2, (eu[1] + ev[1]) / 2)
            waypoints += [eu, mid, ev, (float(c[v, 0]), float(c[v, 1]))]
        cost = float(sum(math.dist(p, q) for p, q in zip(waypoints[:-1], waypoints[1:])))
        return Plan(waypoints, [int(k) for k in path], rule_a, rule_b, cost, m.version)

    def _cheapest(self, sources: dict[int, float], sinks: dict[int, float]) -> list[int] | None:
        """The regions of the cheapest way from any source (at its leg's cost) over the skeleton
        to any sink (plus its leg's cost): Dijkstra from a point joined to every source to a point
        joined to every sink. Ties go the same way every time (insertion order)."""
        g = self.model.graph.copy()
        first, last = -1, -2
        for k in sorted(sources):
            g.add_edge(first, k, cost=sources[k])
        for k in sorted(sinks):
            g.add_edge(k, last, cost=sinks[k])
        try:
            return [int(k) for k in nx.dijkstra_path(g, first, last, weight="cost")[1:-1]]
        except nx.NetworkXNoPath:
            return None
