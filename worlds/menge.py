"""Importer for SemaFORR/Menge scene XML (`<name>S.xml`), the format of the paper's GCWorld.

What is read:
- walls: every `<ObstacleSet>/<Obstacle>` with `<Vertex p_x p_y>` children, metres.
  Consecutive vertices form segments; `closed="1"` also joins the last vertex to the first
  (a closed obstacle of two vertices is still one segment). As in Menge, an obstacle without
  `closed` is open.
- robot start: the first `<AgentGroup>`'s first `<Agent p_x p_y>`, heading 0 (Menge has no
  heading; SemaFORR starts the robot facing +x).
- laser limits: `start_angle`, `end_angle`, `increment`, `range_max` on the `<Common>` of the
  AgentProfile the first AgentGroup's `<ProfileSelector name>` picks (following `inherits`),
  else of the first profile that carries them.
- beside the XML, optionally: `dimensions.conf` ("length width granularity", # comments), read
  and checked but not used for the bounds (the walls' extent from the origin is); every `target*.conf` ("x y" per line) gives a target list
  named after the file's stem, in name order.

Comments in the XML (commented-out agent groups, obstacles) are skipped by the parser.
Every error names the file, the field (e.g. `ObstacleSet[0]/Obstacle[12]/Vertex[1]@p_x`) and
the problem.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .model import LaserSpec, StartPose, World, WorldError, bounds_of, check_extent, clean_segments, shown

_LASER_KEYS = ("start_angle", "end_angle", "increment", "range_max")
MAX_BEAMS = 100_000  # a laser profile giving more beams than this is a typo (GCWorld's gives 660)


def _float_attr(path: str, where: str, elem: ET.Element, key: str) -> float:
    raw = elem.get(key)
    if raw is None:
        raise WorldError(path, f"{where}@{key}", "missing attribute")
    try:
        value = float(raw)
    except ValueError:
        raise WorldError(path, f"{where}@{key}", f"expected a number, got {shown(raw)}") from None
    if not math.isfinite(value):
        raise WorldError(path, f"{where}@{key}", f"expected a finite number, got {shown(raw)}")
    return value


def _parse_xml(path: str) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise WorldError(path, "<file>", "no such file") from None
    except OSError as exc:
        raise WorldError(path, "<file>", f"cannot read it: {exc.strerror or exc}") from None
    except ET.ParseError as exc:
        line, col = exc.position
        raise WorldError(path, "<xml>", f"not valid XML at line {line}, column {col}: {exc}") from None
    except LookupError as exc:  # the XML declaration names an encoding Python does not know
        raise WorldError(path, "<xml>", f"not valid XML: {exc}") from None
    if root.tag != "Experiment":
        raise WorldError(path, "<root>", f"expected an <Experiment> root element, got <{root.tag}>")
    return root


def _walls(path: str, root: ET.Element) -> np.ndarray:
    """All obstacle edges as an (N, 4) array, built from one flat vertex array."""
    xs: list[str | None] = []
    ys: list[str | None] = []
    where: list[str] = []          # per vertex, for error messages only
    counts: list[int] = []         # vertices per obstacle
    closed: list[bool] = []
    n_obstacles = 0
    for s, oset in enumerate(root.iter("ObstacleSet")):
        for o, obst in enumerate(oset.iter("Obstacle")):
            n_obstacles += 1
            verts = obst.findall("Vertex")
            owhere = f"ObstacleSet[{s}]/Obstacle[{o}]"
            if len(verts) < 2:
                raise WorldError(path, owhere, f"needs at least 2 <Vertex> children, got {len(verts)}")
            flag = obst.get("closed", "0").strip().lower()
            if flag not in ("0", "1", "true", "false"):
                raise WorldError(path, f"{owhere}@closed", f"expected 0 or 1, got {shown(flag)}")
            closed.append(flag in ("1", "true"))
            counts.append(len(verts))
            for v, vert in enumerate(verts):
                xs.append(vert.get("p_x"))
                ys.append(vert.get("p_y"))
                where.append(f"{owhere}/Vertex[{v}]")
    if n_obstacles == 0:
        raise WorldError(path, "ObstacleSet", "no <Obstacle> elements: the scene has no walls")

    try:  # the fast path: one conversion for the whole floor
        px = np.array(xs, dtype=np.float64)
        py = np.array(ys, dtype=np.float64)
        if not (np.isfinite(px).all() and np.isfinite(py).all()):
            raise ValueError
    except (TypeError, ValueError):  # find and name the first bad vertex
        for k, w in enumerate(where):
            for key, raw in (("p_x", xs[k]), ("p_y", ys[k])):
                if raw is None:
                    raise WorldError(path, f"{w}@{key}", "missing attribute") from None
                try:
                    value = float(raw)
                except ValueError:
                    raise WorldError(path, f"{w}@{key}", f"expected a number, got {shown(raw)}") from None
                if not math.isfinite(value):
                    raise WorldError(path, f"{w}@{key}", f"expected a finite number, got {shown(raw)}") from None
        raise  # pragma: no cover - every failure above is named

    n = np.asarray(counts, dtype=np.int64)
    first = np.concatenate([[0], np.cumsum(n)[:-1]])
    last = first + n - 1
    # Open edges: every vertex except each obstacle's last joins the next one.
    is_last = np.zeros(len(px), dtype=bool)
    is_last[last] = True
    a = np.flatnonzero(~is_last)
    b = a + 1
    # Closing edges: only rings of 3+ vertices (a closed 2-vertex wall is one segment, not two).
    ring = np.asarray(closed) & (n >= 3)
    a = np.concatenate([a, last[ring]])
    b = np.concatenate([b, first[ring]])
    seg = np.column_stack([px[a], py[a], px[b], py[b]])
    return clean_segments(seg)


def _start(path: str, root: ET.Element) -> tuple[StartPose, ET.Element]:
    group = root.find("AgentGroup")
    if group is None:
        group = next(root.iter("AgentGroup"), None)
    if group is None:
        raise WorldError(path, "AgentGroup", "no <AgentGroup>: the first group's first agent is the robot's start")
    agent = next(group.iter("Agent"), None)
    if agent is None:
        raise WorldError(path, "AgentGroup[0]/Generator/Agent",
                         "no <Agent p_x p_y> in the first AgentGroup (only explicit generators give a start)")
    where = "AgentGroup[0]/Generator/Agent[0]"
    return StartPose(_float_attr(path, where, agent, "p_x"), _float_attr(path, where, agent, "p_y"), 0.0), group


def _laser(path: str, root: ET.Element, group: ET.Element) -> LaserSpec | None:
    profiles = root.findall("AgentProfile")
    by_name = {p.get("name"): (k, p) for k, p in enumerate(profiles)}

    def carrier(k: int, prof: ET.Element) -> tuple[str, ET.Element] | None:
        seen = set()
        while prof is not None and id(prof) not in seen:
            seen.add(id(prof))
            common = prof.find("Common")
            if common is not None and any(key in common.attrib for key in _LASER_KEYS):
                return f"AgentProfile[{k}]/Common", common
            parent = by_name.get(prof.get("inherits"))
            k, prof = parent if parent else (k, None)
        return None

    found = None
    selector = group.find("ProfileSelector")
    if selector is not None and selector.get("name") in by_name:
        found = carrier(*by_name[selector.get("name")])
    if found is None:
        for k, prof in enumerate(profiles):
            found = carrier(k, prof)
            if found is not None:
                break
    if found is None:
        return None
    where, common = found
    start, end, inc, rmax = (_float_attr(path, where, common, key) for key in _LASER_KEYS)
    if inc <= 0:
        raise WorldError(path, f"{where}@increment", f"must be positive, got {inc:g}")
    if end <= start:
        raise WorldError(path, f"{where}@end_angle", f"must exceed start_angle {start:g}, got {end:g}")
    if rmax <= 0:
        raise WorldError(path, f"{where}@range_max", f"must be positive, got {rmax:g}")
    # The epsilon keeps a sweep that is a whole number of increments from losing its last beam
    # to rounding; GCWorld's profile gives 660 beams.
    steps = (end - start) / inc + 1e-6
    if not steps <= MAX_BEAMS:  # also an inf sweep (angles near the float limits)
        raise WorldError(path, f"{where}@increment", f"{inc:g} rad over {start:g}..{end:g} gives {steps:.4g} beams; "
                         f"at most {MAX_BEAMS:,} are accepted")
    beams = int(math.floor(steps))
    return LaserSpec(angle_min=start, angle_increment=inc, beams=beams, range_max=rmax)


def _data_lines(path: Path):
    for k, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        text = line.split("#", 1)[0].strip()
        if text:
            yield k, text


def read_dimensions(path: Path) -> tuple[float, float] | None:
    """`dimensions.conf`: the first data line's length and width, metres (later numbers, such
    as the granularity, are not needed here)."""
    for k, text in _data_lines(path):
        parts = text.split()
        try:
            length, width = float(parts[0]), float(parts[1])
        except (IndexError, ValueError):
            raise WorldError(f"{path}:{k}", "length width granularity",
                             f"expected two numbers in metres, got {shown(text)}") from None
        if not (length > 0 and width > 0 and math.isfinite(length) and math.isfinite(width)):
            raise WorldError(f"{path}:{k}", "length width granularity",
                             f"length and width must be positive, got {shown(text)}")
        return length, width
    return None


def read_targets(path: Path) -> list[tuple[float, float]]:
    """A `target*.conf`: one "x y" pair per line, metres."""
    points = []
    for k, text in _data_lines(path):
        parts = text.split()
        try:
            if len(parts) != 2:
                raise ValueError
            x, y = float(parts[0]), float(parts[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError
        except ValueError:
            raise WorldError(f"{path}:{k}", f"targets.{path.stem}[{len(points)}]",
                             f"expected 'x y' in metres, got {shown(text)}") from None
        points.append((x, y))
    return points


def load_menge(path: str | Path) -> World:
    path = Path(path)
    p = str(path)
    root = _parse_xml(p)
    segments = _walls(p, root)
    if len(segments) == 0:
        raise WorldError(p, "ObstacleSet", "no wall segments (every obstacle has zero length)")
    start, group = _start(p, root)
    laser = _laser(p, root, group)

    # The footprint is the walls' extent from the origin. SemaFORR's dimensions.conf sizes its
    # grids and may be far larger (GCWorld's says 136 x 96 m for a 110 x 70 m floor), so it is
    # read and checked but does not set the bounds.
    wall_box = bounds_of(segments)
    bounds = (min(0.0, wall_box[0]), min(0.0, wall_box[1]), wall_box[2], wall_box[3])
    check_extent(p, "ObstacleSet", bounds)
    dims_file = path.parent / "dimensions.conf"
    if dims_file.is_file():
        read_dimensions(dims_file)

    targets = {f.stem: read_targets(f) for f in sorted(path.parent.glob("target*.conf"))}
    name = path.stem[:-1] if path.stem.endswith("S") and len(path.stem) > 1 else path.stem
    return World(name=name, segments=segments, start=start, bounds=bounds, targets=targets,
                 laser=laser, source=p)
