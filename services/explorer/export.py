"""The skeleton out of the project: as a route graph Nav2's Route Server loads, and as GraphML.

Nav2's Route Server (nav2_route, `GeoJsonGraphFileLoader`) reads a GeoJSON FeatureCollection:
- a node is a `Point` feature; `properties.id` (an unsigned integer) is required, `frame`
  optional, `metadata` any object;
- an edge is a `MultiLineString` (or `LineString`) feature with `properties.id`, `startid` and
  `endid` required (unsigned integers naming nodes); edges are one-way, so each skeleton edge
  is two features, one each way; `cost`, `overridable`, `metadata`, `operations` optional;
- every id is unique across nodes and edges, and the file needs at least one of each.

A region becomes a node at its centre (metadata: radius and passage); an edge's geometry runs
from one centre through the edge's two endpoints (where it leaves one region and enters the
other) to the other centre. No `cost` is written, so Nav2's edge scorers measure the edge
themselves; the skeleton's own distance is kept in metadata (`distance_m`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class SkeletonNode:
    x: float
    y: float
    radius_m: float
    passage: int = 0


@dataclass(frozen=True)
class SkeletonEdge:
    a: int
    b: int
    distance_m: float
    endpoint_a: tuple[float, float] | None = None  # where the edge leaves region a
    endpoint_b: tuple[float, float] | None = None


def from_update(m) -> tuple[list[SkeletonNode], list[SkeletonEdge]]:
    """A `SkeletonUpdate` (the bus's message)."""
    return ([SkeletonNode(r.x, r.y, r.radius, r.passage) for r in m.regions],
            [SkeletonEdge(e.a, e.b, e.distance, (e.ax, e.ay), (e.bx, e.by)) for e in m.edges])


def from_result(result: dict) -> tuple[list[SkeletonNode], list[SkeletonEdge]]:
    """A run's JSON (`model_final`: edges with endpoints) or an exploration's (`regions`,
    `edges` as [a, b, distance])."""
    model = result.get("model_final") or result
    if "regions" not in model or "edges" not in model:
        raise ValueError("no skeleton in it: expected `model_final` (semaforr run) or `regions` and `edges` "
                         "(semaforr explore)")
    nodes = [SkeletonNode(float(r[0]), float(r[1]), float(r[2])) for r in model["regions"]]
    edges = []
    for e in model["edges"]:
        a, b = int(e[0]), int(e[1])
        if len(e) >= 6:  # a, b, endpoint a (x, y), endpoint b (x, y)
            ea, eb = (float(e[2]), float(e[3])), (float(e[4]), float(e[5]))
            d = _length([(nodes[a].x, nodes[a].y), ea, eb, (nodes[b].x, nodes[b].y)])
            edges.append(SkeletonEdge(a, b, d, ea, eb))
        else:
            edges.append(SkeletonEdge(a, b, float(e[2])))
    return nodes, edges


def _length(points) -> float:
    return sum(((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 for (x0, y0), (x1, y1) in zip(points, points[1:]))


def _line(nodes: list[SkeletonNode], e: SkeletonEdge, reverse: bool) -> list[list[float]]:
    pts = [(nodes[e.a].x, nodes[e.a].y)]
    if e.endpoint_a is not None and e.endpoint_b is not None:
        pts += [e.endpoint_a, e.endpoint_b]
    pts.append((nodes[e.b].x, nodes[e.b].y))
    if reverse:
        pts.reverse()
    return [[round(float(x), 4), round(float(y), 4)] for x, y in pts]


def route_graph(nodes: list[SkeletonNode], edges: list[SkeletonEdge], frame: str = "map") -> dict:
    """The GeoJSON document Nav2's Route Server loads (see the module's docstring)."""
    features = [{"type": "Feature",
                 "properties": {"id": i, "frame": frame,
                                "metadata": {"radius_m": round(n.radius_m, 4), "passage": int(n.passage)}},
                 "geometry": {"type": "Point", "coordinates": [round(n.x, 4), round(n.y, 4)]}}
                for i, n in enumerate(nodes)]
    ident = len(nodes)
    for k, e in enumerate(edges):
        for reverse in (False, True):
            start, end = (e.b, e.a) if reverse else (e.a, e.b)
            features.append({"type": "Feature",
                             "properties": {"id": ident, "startid": start, "endid": end,
                                            "metadata": {"distance_m": round(e.distance_m, 4), "skeleton_edge": k}},
                             "geometry": {"type": "MultiLineString", "coordinates": [_line(nodes, e, reverse)]}})
            ident += 1
    return {"type": "FeatureCollection", "name": "semaforr-skeleton",
            # Nav2's own graphs name this CRS for coordinates in metres in the map frame
            "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3857"}},
            "features": features}


def skeleton_graph(nodes: list[SkeletonNode], edges: list[SkeletonEdge]):
    """A networkx graph: nodes with x, y, radius_m, passage; edges with distance_m and the endpoints."""
    import networkx as nx

    g = nx.Graph(name="semaforr skeleton", frame="map")
    for i, n in enumerate(nodes):
        g.add_node(i, x=n.x, y=n.y, radius_m=n.radius_m, passage=int(n.passage))
    for e in edges:
        extra = {} if e.endpoint_a is None else {"ax": e.endpoint_a[0], "ay": e.endpoint_a[1],
                                                 "bx": e.endpoint_b[0], "by": e.endpoint_b[1]}
        g.add_edge(e.a, e.b, distance_m=e.distance_m, **extra)
    return g


def save_graphs(prefix: str | Path, nodes: list[SkeletonNode], edges: list[SkeletonEdge]) -> tuple[Path, Path]:
    """PREFIX-route.geojson (Nav2) and PREFIX-skeleton.graphml (networkx, Gephi, yEd)."""
    import networkx as nx

    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    geo = prefix.with_name(prefix.name + "-route.geojson")
    gml = prefix.with_name(prefix.name + "-skeleton.graphml")
    geo.write_text(json.dumps(route_graph(nodes, edges), indent=1))
    nx.write_graphml(skeleton_graph(nodes, edges), gml)
    return geo, gml
