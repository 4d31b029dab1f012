"""The native world format: one YAML file, walls in metres.

```yaml
semaforr_world: 1                 # format version (required)
name: tiny-corridor               # optional; defaults to the file's stem
bounds: [0, 0, 30, 10]            # optional [xmin, ymin, xmax, ymax]; else the walls' extent
start: {x: 2.0, y: 5.0, theta: 0.0}
walls:
  segments: [[x0, y0, x1, y1], ...]      # optional
  polylines: [[[x, y], [x, y], ...], ...]  # optional; open chains
  polygons: [[[x, y], [x, y], ...], ...]   # optional; closed rings (posts, blocks)
targets:                          # optional named lists of [x, y]
  task-1: [[10, 5], [25, 5]]
areas:                            # optional ground truth
  - {kind: hallway, rect: [x0, y0, x1, y1], name: main}
```
Every error names the file, the field (as a path such as `walls.segments[3][1]`) and the problem.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .model import AREA_KINDS, Area, StartPose, World, WorldError, bounds_of, check_extent, clean_segments, shown

FORMAT_VERSION = 1
# Collections inside collections a YAML file read here may hold (a native world needs 5: the
# document, walls, polygons, a ring, a point). Checked before loading, because past it the loaders
# disagree: libyaml 0.2.5 and later refuses more than 1000 flow levels, older libyaml loads any
# depth, and the pure-Python loader runs out of Python stack after a few hundred.
MAX_NESTING = 64

try:  # the C loader is ~10x faster on worlds of thousands of segments
    _Loader = yaml.CSafeLoader
    _Dumper = yaml.CSafeDumper
except AttributeError:  # pragma: no cover - PyYAML built without libyaml
    _Loader = yaml.SafeLoader
    _Dumper = yaml.SafeDumper


def _number(path: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WorldError(path, where, f"expected a number, got {shown(value)}")
    try:
        number = float(value)
    except OverflowError:  # an int past the float range
        number = math.inf
    if not math.isfinite(number):
        raise WorldError(path, where, f"expected a finite number, got {shown(value)}")
    return number


def _point(path: str, where: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise WorldError(path, where, f"expected [x, y], got {shown(value)}")
    return _number(path, f"{where}[0]", value[0]), _number(path, f"{where}[1]", value[1])


def _list(path: str, where: str, value: Any) -> list:
    if not isinstance(value, list):
        raise WorldError(path, where, f"expected a list, got {type(value).__name__}")
    return value


def _chain(path: str, where: str, value: Any, closed: bool) -> list[list[float]]:
    pts = [_point(path, f"{where}[{k}]", p) for k, p in enumerate(_list(path, where, value))]
    if len(pts) < 2:
        raise WorldError(path, where, f"needs at least 2 points, got {len(pts)}")
    if closed and pts[0] != pts[-1]:
        pts.append(pts[0])
    return [[*pts[k], *pts[k + 1]] for k in range(len(pts) - 1)]


def parse_areas(items: Any, path: str, where: str = "areas") -> tuple[Area, ...]:
    """Ground-truth areas: [{kind: hallway|room|doorway, rect: [x0, y0, x1, y1], name: ...}, ...]."""
    areas = []
    for k, a in enumerate(_list(path, where, items)):
        at = f"{where}[{k}]"
        if not isinstance(a, dict):
            raise WorldError(path, at, "expected a mapping {kind, rect, name}")
        kind = a.get("kind")
        if kind not in AREA_KINDS:
            raise WorldError(path, f"{at}.kind", f"expected one of {', '.join(AREA_KINDS)}, got {shown(kind)}")
        r = _list(path, f"{at}.rect", a.get("rect"))
        if len(r) != 4:
            raise WorldError(path, f"{at}.rect", f"expected [x0, y0, x1, y1], got {shown(r)}")
        rect = tuple(_number(path, f"{at}.rect[{i}]", v) for i, v in enumerate(r))
        rect = (min(rect[0], rect[2]), min(rect[1], rect[3]), max(rect[0], rect[2]), max(rect[1], rect[3]))
        name = a.get("name", "")
        if isinstance(name, (list, dict)):
            raise WorldError(path, f"{at}.name", f"expected a string, got {shown(name)}")
        areas.append(Area(kind, rect, str(name)))
    return tuple(areas)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """PyYAML's complaint on one line, with where it is (its own text spans four)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None)
    if mark is not None and problem:
        context = getattr(exc, "context", None)
        return (f"not valid YAML at line {mark.line + 1}, column {mark.column + 1}: {problem}"
                + (f" ({context})" if context else ""))
    if isinstance(exc, yaml.reader.ReaderError):  # a character YAML does not allow
        char = f"#x{exc.character:04x}" if isinstance(exc.character, int) else repr(exc.character)
        return f"not valid YAML at character {exc.position + 1}: {char} is not allowed ({exc.reason})"
    return "not valid YAML: " + " ".join(str(exc).split())


def _first_too_deep(text: str, loader: type) -> str | None:
    depth = 0
    for event in yaml.parse(text, Loader=loader):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_NESTING:
                mark = event.start_mark
                return (f"not usable YAML at line {mark.line + 1}, column {mark.column + 1}: "
                        f"collections nested more than {MAX_NESTING} deep")
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1
    return None


def _nested_too_deep(text: str) -> str | None:
    """Where collections first nest deeper than MAX_NESTING, as an error's problem; None if they
    do not. The same answer whichever PyYAML build is installed: the event stream is read
    without recursion, and only up to there. libyaml's scanner reads a line of brackets ahead
    of its events, so past its own limit it refuses before an event says where ours was
    crossed; the pure-Python parser, which has no limit, then says where."""
    try:
        return _first_too_deep(text, _Loader)
    except yaml.MarkedYAMLError as exc:
        if exc.problem != "exceeded maximum nesting depth":  # libyaml's words (0.2.5 and later)
            raise
        return _first_too_deep(text, yaml.SafeLoader)


def read_yaml(path: str) -> Any:
    """A YAML file's document; a missing, unreadable or malformed file is a WorldError naming it."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        too_deep = _nested_too_deep(text)
        doc = None if too_deep else yaml.load(text, Loader=_Loader)
    except FileNotFoundError:
        raise WorldError(path, "<file>", "no such file") from None
    except OSError as exc:
        raise WorldError(path, "<file>", f"cannot read it: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        bad = shown(exc.object[exc.start:exc.start + 4])
        raise WorldError(path, "<file>", f"not UTF-8 text (byte {exc.start}: {bad})") from None
    except yaml.YAMLError as exc:
        raise WorldError(path, "<yaml>", _yaml_problem(exc)) from None
    except ValueError as exc:  # PyYAML's int() past Python's digit limit, a date such as 2024-13-45
        raise WorldError(path, "<yaml>", f"not valid YAML: {str(exc).split('; use sys.')[0]}") from None
    except RecursionError:
        raise WorldError(path, "<yaml>", "not usable YAML: collections nested too deeply") from None
    if too_deep:
        raise WorldError(path, "<yaml>", too_deep)
    return doc


def load_areas(path: str | Path) -> tuple[Area, ...]:
    """A truth file beside a real floor: a YAML mapping with an `areas` list (as in a native world)."""
    path = str(path)
    doc = read_yaml(path)
    if not isinstance(doc, dict) or "areas" not in doc:
        raise WorldError(path, "areas", "missing: a truth file is a mapping with an `areas` list")
    return parse_areas(doc["areas"], path)


def parse_native(doc: Any, path: str) -> World:
    if not isinstance(doc, dict):
        raise WorldError(path, "<root>", "expected a mapping at the top level")
    known = {"semaforr_world", "name", "bounds", "start", "walls", "targets", "areas"}
    for key in doc:
        if key not in known:
            raise WorldError(path, str(key), f"unknown field (known: {', '.join(sorted(known))})")
    if "semaforr_world" not in doc:
        raise WorldError(path, "semaforr_world", "missing (the format version, e.g. 1)")
    if doc["semaforr_world"] != FORMAT_VERSION:
        raise WorldError(path, "semaforr_world",
                         f"unsupported version {shown(doc['semaforr_world'])} (this reader knows {FORMAT_VERSION})")
    name = doc.get("name", Path(path).stem)
    if not isinstance(name, str) or not name:
        raise WorldError(path, "name", f"expected a non-empty string, got {shown(name)}")

    walls = doc.get("walls")
    if not isinstance(walls, dict):
        raise WorldError(path, "walls", "missing or not a mapping of segments/polylines/polygons")
    for key in walls:
        if key not in ("segments", "polylines", "polygons"):
            raise WorldError(path, f"walls.{key}", "unknown field (known: segments, polylines, polygons)")
    rows: list[list[float]] = []
    for k, seg in enumerate(_list(path, "walls.segments", walls.get("segments", []))):
        where = f"walls.segments[{k}]"
        if not isinstance(seg, (list, tuple)) or len(seg) != 4:
            raise WorldError(path, where, f"expected [x0, y0, x1, y1], got {shown(seg)}")
        rows.append([_number(path, f"{where}[{i}]", v) for i, v in enumerate(seg)])
    for k, chain in enumerate(_list(path, "walls.polylines", walls.get("polylines", []))):
        rows.extend(_chain(path, f"walls.polylines[{k}]", chain, closed=False))
    for k, ring in enumerate(_list(path, "walls.polygons", walls.get("polygons", []))):
        rows.extend(_chain(path, f"walls.polygons[{k}]", ring, closed=True))
    segments = clean_segments(np.array(rows, dtype=np.float64).reshape(-1, 4))
    if len(segments) == 0:
        raise WorldError(path, "walls", "no wall segments")
    check_extent(path, "walls", bounds_of(segments))

    if "start" not in doc:
        raise WorldError(path, "start", "missing (the robot's start pose {x, y, theta})")
    start_doc = doc["start"]
    if not isinstance(start_doc, dict):
        raise WorldError(path, "start", f"expected a mapping {{x, y, theta}}, got {shown(start_doc)}")
    for key in ("x", "y"):
        if key not in start_doc:
            raise WorldError(path, f"start.{key}", "missing")
    start = StartPose(_number(path, "start.x", start_doc["x"]), _number(path, "start.y", start_doc["y"]),
                      _number(path, "start.theta", start_doc.get("theta", 0.0)))

    if "bounds" in doc:
        b = _list(path, "bounds", doc["bounds"])
        if len(b) != 4:
            raise WorldError(path, "bounds", f"expected [xmin, ymin, xmax, ymax], got {shown(b)}")
        bounds = tuple(_number(path, f"bounds[{i}]", v) for i, v in enumerate(b))
        if bounds[2] <= bounds[0] or bounds[3] <= bounds[1]:
            raise WorldError(path, "bounds", f"empty box {list(bounds)}")
        check_extent(path, "bounds", bounds)  # type: ignore[arg-type]
    else:
        bounds = bounds_of(segments)

    targets: dict[str, list[tuple[float, float]]] = {}
    tdoc = doc.get("targets", {}) or {}
    if not isinstance(tdoc, dict):
        raise WorldError(path, "targets", "expected a mapping of list name -> [[x, y], ...]")
    for tname, pts in tdoc.items():
        targets[str(tname)] = [_point(path, f"targets.{tname}[{k}]", p)
                               for k, p in enumerate(_list(path, f"targets.{tname}", pts))]

    areas = parse_areas(doc.get("areas", []) or [], path)

    return World(name=name, segments=segments, start=start, bounds=bounds,  # type: ignore[arg-type]
                 targets=targets, areas=areas, source=str(path))


def load_native(path: str | Path) -> World:
    return parse_native(read_yaml(str(path)), str(path))


def to_native(world: World) -> dict:
    """The YAML document for a world (segments written with millimetre precision)."""
    doc: dict[str, Any] = {
        "semaforr_world": FORMAT_VERSION,
        "name": world.name,
        "bounds": [round(float(v), 3) for v in world.bounds],
        "start": {"x": round(world.start.x, 3), "y": round(world.start.y, 3),
                  "theta": round(world.start.theta, 6)},
        "walls": {"segments": [[round(float(v), 3) for v in row] for row in world.segments]},
    }
    if world.targets:
        doc["targets"] = {k: [[round(x, 3), round(y, 3)] for x, y in v] for k, v in world.targets.items()}
    if world.areas:
        doc["areas"] = [{"kind": a.kind, "rect": [round(v, 3) for v in a.rect], "name": a.name}
                        for a in world.areas]
    return doc


def save_native(world: World, path: str | Path) -> None:
    class _FlowRows(_Dumper):  # rows of numbers on one line each keeps big worlds diffable
        pass

    def _repr_list(dumper, data):
        flow = all(isinstance(v, (int, float)) for v in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)

    _FlowRows.add_representer(list, _repr_list)
    with open(path, "w", encoding="utf-8") as fh:
        yaml.dump(to_native(world), fh, Dumper=_FlowRows, sort_keys=False, width=200)
