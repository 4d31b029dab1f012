"""Maps out: the sensed map as map_server loads it, the skeleton as Nav2's Route Server loads it."""

import json

import networkx as nx
import numpy as np
import pytest

from services.explorer.export import from_result, route_graph
from services.explorer.run import run_exploration
from services.recorder.to_map import map_of_recording
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import Config
from tests.helpers.recordings import explored_recording
from worlds import load_world


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    rec = explored_recording("corridor", minutes=1.0)
    prefix = tmp_path_factory.mktemp("maps") / "corridor"
    written = map_of_recording(rec.samples, prefix)
    return rec, prefix, written


def nav2_route_errors(doc: dict) -> list[str]:
    """What nav2_route's GeoJsonGraphFileLoader requires (loadGraphFromFile, addNodesToGraph,
    addEdgesToGraph): features; Point nodes with an unsigned `id` and [x, y]; (Multi)LineString
    edges with unsigned `id`, `startid`, `endid` naming nodes; ids unique across both; at least
    one node and one edge; metadata of numbers, booleans, strings, arrays and objects."""
    errors = []
    nodes, edges = [], []
    for f in doc.get("features", []):
        kind = f.get("geometry", {}).get("type")
        (nodes if kind == "Point" else edges if kind in ("MultiLineString", "LineString") else []).append(f)
    if not nodes or not edges:
        errors.append("no nodes or no edges")

    def unsigned(v):
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0

    def plain(v):
        return (isinstance(v, (int, float, bool, str)) or (isinstance(v, list) and all(map(plain, v)))
                or (isinstance(v, dict) and all(map(plain, v.values()))))

    ids = []
    for n in nodes:
        p = n["properties"]
        c = n["geometry"]["coordinates"]
        if not unsigned(p.get("id")):
            errors.append(f"node without an unsigned id: {p}")
        if len(c) < 2 or not all(isinstance(v, (int, float)) for v in c[:2]):
            errors.append(f"node {p.get('id')}: coordinates {c}")
        ids.append(p.get("id"))
    node_ids = set(ids)
    for e in edges:
        p = e["properties"]
        for key in ("id", "startid", "endid"):
            if not unsigned(p.get(key)):
                errors.append(f"edge without an unsigned {key}: {p}")
        if p.get("startid") not in node_ids or p.get("endid") not in node_ids:
            errors.append(f"edge {p.get('id')} names a node that is not there")
        if "cost" in p and not isinstance(p["cost"], (int, float)):
            errors.append(f"edge {p.get('id')}: cost {p['cost']!r}")
        ids.append(p.get("id"))
    for f in nodes + edges:
        if not plain(f["properties"].get("metadata", {})):
            errors.append(f"metadata Nav2 cannot convert: {f['properties']}")
    if len(ids) != len(set(ids)):
        errors.append("ids are not unique across nodes and edges")
    return errors


def test_a_saved_map_loads_back_through_our_map_server_importer_and_hlc_explores_it(saved):
    rec, prefix, written = saved
    assert {p.rsplit("/", 1)[-1] for p in written} == {"corridor.yaml", "corridor.pgm", "corridor-route.geojson",
                                                      "corridor-skeleton.graphml"}
    cfg = Config()
    cfg.explorer.minutes = 1.0
    world = load_world(f"{prefix}.yaml", cfg.robot.radius_m)
    first = rec.views[0].pose
    assert (world.start.x, world.start.y) == pytest.approx((first.x, first.y), abs=1e-3)
    assert world.bounds[:2] == pytest.approx(rec.world.bounds[:2])
    assert len(world.segments) > 4  # the walls the laser saw, and the unknown's edge
    core, last, _ = run_exploration(LocalSim(Simulator(world, cfg), "again"), cfg, "again")
    assert last.sim_time_s >= 59.0 and core.distance_m > 10.0
    assert len(core.passages) >= 1 and len(core.skeleton.regions) >= 4


def test_the_route_graph_holds_every_field_nav2_route_server_requires(saved):
    rec, prefix, _ = saved
    doc = json.loads((prefix.parent / "corridor-route.geojson").read_text())
    assert nav2_route_errors(doc) == []
    sk = rec.explorer.skeleton
    points = [f for f in doc["features"] if f["geometry"]["type"] == "Point"]
    lines = [f for f in doc["features"] if f["geometry"]["type"] == "MultiLineString"]
    assert len(points) == len(sk.regions) and len(lines) == 2 * len(sk.edges)  # one feature each way
    e = next(iter(sk.edges.values()))
    there = next(f for f in lines if (f["properties"]["startid"], f["properties"]["endid"]) == (e.a, e.b))
    back = next(f for f in lines if (f["properties"]["startid"], f["properties"]["endid"]) == (e.b, e.a))
    assert there["geometry"]["coordinates"][0][1] == pytest.approx(list(e.endpoint_a), abs=1e-3)
    assert back["geometry"]["coordinates"][0] == there["geometry"]["coordinates"][0][::-1]
    assert points[e.a]["geometry"]["coordinates"] == pytest.approx([sk.regions[e.a].x, sk.regions[e.a].y], abs=1e-3)


def test_a_checker_of_nav2_fields_refuses_a_graph_that_nav2_would_refuse():
    nodes, edges = from_result({"regions": [[0, 0, 1], [3, 0, 1]], "edges": [[0, 1, 3.0]]})
    good = route_graph(nodes, edges)
    assert nav2_route_errors(good) == []
    dangling = json.loads(json.dumps(good))
    dangling["features"][-1]["properties"]["endid"] = 7
    assert nav2_route_errors(dangling) == ["edge 3 names a node that is not there"]
    shared_id = json.loads(json.dumps(good))
    shared_id["features"][-1]["properties"]["id"] = 1  # a node's id
    assert nav2_route_errors(shared_id) == ["ids are not unique across nodes and edges"]


def test_graphml_reads_back_into_networkx_with_positions_and_lengths(saved):
    rec, prefix, _ = saved
    g = nx.read_graphml(prefix.parent / "corridor-skeleton.graphml", node_type=int)
    sk = rec.explorer.skeleton
    assert g.number_of_nodes() == len(sk.regions) and g.number_of_edges() == len(sk.edges)
    e = next(iter(sk.edges.values()))
    assert g.edges[e.a, e.b]["distance_m"] == pytest.approx(e.distance)
    assert (g.nodes[e.a]["x"], g.nodes[e.a]["y"]) == pytest.approx((sk.regions[e.a].x, sk.regions[e.a].y))


def test_a_run_result_gives_the_route_graph_through_the_edge_endpoints():
    result = {"model_final": {"regions": [[0.0, 0.0, 1.0], [4.0, 0.0, 1.0]],
                              "edges": [[0, 1, 1.0, 0.0, 3.0, 0.0]]}}
    nodes, edges = from_result(result)
    assert edges[0].distance_m == pytest.approx(4.0)
    line = route_graph(nodes, edges)["features"][2]["geometry"]["coordinates"][0]
    assert np.allclose(line, [[0, 0], [1, 0], [3, 0], [4, 0]])
    with pytest.raises(ValueError):
        from_result({"targets_reached": 3})
