"""Worlds: the native YAML format, importers for SemaFORR/Menge XML and ROS map_server maps,
the office-floor generator, and the built-in named worlds.

`load_world(spec)` takes a built-in name (see `builtin_names()`) or a path in any format.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .model import Area, LaserSpec, StartPose, World, WorldError
from .raster import clearance

BUILTIN_DIR = Path(__file__).parent / "builtin"
DEFAULT_WORLD = "office-default"


def builtin_names() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.yaml"))


def _resolve_dir(path: Path) -> Path:
    """A folder stands for the world file inside it (SemaFORR keeps one scene per folder)."""
    scenes = sorted(path.glob("*S.xml")) or sorted(path.glob("*.xml"))
    if scenes:
        return scenes[0]
    for name in ("map.yaml", "world.yaml"):
        if (path / name).exists():
            return path / name
    yamls = sorted(path.glob("*.yaml"))
    if yamls:
        return yamls[0]
    raise WorldError(str(path), "<folder>", "no world file inside (looked for *S.xml, *.xml, map.yaml, *.yaml)")


def load_world(spec: str | Path, body_radius: float = 0.4, start: list[float] | None = None) -> World:
    """Load a built-in world by name, or a world file (native YAML, Menge XML, ROS map YAML).

    `start` ([x, y] or [x, y, theta], the config's `sim.start`) replaces the world's start pose;
    without theta the world's own heading is kept. The start pose is checked to have room for the
    body (`body_radius`, metres).
    """
    spec_s = str(spec)
    path = Path(spec_s)
    if not path.exists() and (BUILTIN_DIR / f"{spec_s}.yaml").exists():
        path = BUILTIN_DIR / f"{spec_s}.yaml"
    elif not path.exists():
        names = ", ".join(builtin_names()) or "none"
        raise WorldError(spec_s, "<file>", f"no such file, and not a built-in world (built-in: {names})")
    if path.is_dir():
        path = _resolve_dir(path)
    world = _load_file(path)
    if start:
        theta = float(start[2]) if len(start) > 2 else world.start.theta
        world = dataclasses.replace(world, start=StartPose(float(start[0]), float(start[1]), theta))
    check_start(world, body_radius)
    return world


def _load_file(path: Path) -> World:
    suffix = path.suffix.lower()
    if suffix == ".xml":
        from .menge import load_menge
        return load_menge(path)
    if suffix in (".yaml", ".yml"):
        from .native import read_yaml
        doc = read_yaml(str(path))
        if isinstance(doc, dict) and "image" in doc and "semaforr_world" not in doc:
            from .rosmap import parse_rosmap
            return parse_rosmap(doc, path)
        from .native import parse_native
        return parse_native(doc, str(path))
    raise WorldError(str(path), "<file>", f"unknown world format {suffix!r} (expected .yaml, .yml or .xml)")


def check_start(world: World, body_radius: float) -> None:
    """Refuse a world whose start pose leaves no room for the body."""
    xmin, ymin, xmax, ymax = world.bounds
    s = world.start
    if not (xmin <= s.x <= xmax and ymin <= s.y <= ymax):
        raise WorldError(world.source, "start", f"({s.x:g}, {s.y:g}) lies outside the world's bounds "
                         f"[{xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}]")
    room = clearance(world, s.x, s.y)
    if room < body_radius:
        raise WorldError(world.source, "start", f"no free space at ({s.x:g}, {s.y:g}): the nearest wall is "
                         f"{room:.3f} m away, the body needs {body_radius:g} m")


__all__ = ["Area", "LaserSpec", "StartPose", "World", "WorldError", "load_world", "builtin_names",
           "check_start", "read_targets", "task_targets", "AUTHORS_PLACEHOLDER", "DEFAULT_WORLD"]


AUTHORS_PLACEHOLDER = (1.0, 1.0)  # every authors' target40test-N.conf begins with it: the task their code explores under


def task_targets(world: World, spec: str, navigation) -> list[tuple[float, float]]:
    """The targets of a run's task: `read_targets` under a config's `navigation` section."""
    return read_targets(world, spec, navigation.placeholder_first, navigation.authors_placeholder)


def read_targets(world: World, spec: str, placeholder_first: bool = False,
                 authors_placeholder: bool = False) -> list[tuple[float, float]]:
    """A world's named target list, or a SemaFORR target file (one `x y` per line).
    `placeholder_first` (`navigation.placeholder_first`): the list's first entry is the authors'
    exploration placeholder, not a target, and is left out. `authors_placeholder`
    (`navigation.authors_placeholder`): the same, only for a list from a SemaFORR target file
    (`.conf`, by path or as a Menge world's list) whose first entry is exactly `1 1`, the
    authors' convention; any other list is kept whole."""
    from .menge import read_targets as read_conf

    if spec in world.targets:
        targets = list(world.targets[spec])
        from_conf = Path(world.source).suffix.lower() == ".xml"  # a Menge world's lists are its target*.conf
    elif not Path(spec).exists():
        names = ", ".join(world.targets) or "none"
        raise WorldError(spec, "<targets>", f"no such file, and not a target list of {world.name} ({names})")
    else:
        targets = read_conf(Path(spec))
        from_conf = Path(spec).suffix.lower() == ".conf"
    if placeholder_first:
        if len(targets) < 2:
            raise WorldError(spec, "<targets>", f"navigation.placeholder_first leaves out the first entry, and the "
                             f"list has {len(targets)}: no target would remain")
        targets = targets[1:]
    elif authors_placeholder and from_conf and len(targets) >= 2 and targets[0] == AUTHORS_PLACEHOLDER:
        targets = targets[1:]
    return targets
