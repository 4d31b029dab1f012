"""Where advisors are found: by registered name, by import path, or through an entry point.

- The built-ins register themselves with `@register("Name")` in their own module; every module
  of this package is imported once, when a name is first looked up, so adding an advisor is
  one file (and one line of config), with no list of imports to keep.
- Another package's advisor is named in the config by its import path,
  `class: my_pkg.wall:WallFollower`, or registers a name through the `semaforr.advisors` entry
  point group (`[project.entry-points."semaforr.advisors"] Wall = "my_pkg.wall:WallFollower"`).

A name registered twice is refused, and so is a class that is neither a concrete tier-1 `Rule`
(it implements `rule`) nor a concrete tier-3 `Voter` (it implements `comment`): a misspelt
method fails here, naming the class, not at run time. Errors are one-line `ConfigError`s.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import inspect
import pkgutil
from typing import Callable

from shared.params import ConfigError

from .base import Advisor, Rule, Voter

ENTRY_POINTS = "semaforr.advisors"
# modules of this package that hold no advisor: the contract, the shared helpers, the panel and
# its node (which imports Zenoh)
NOT_ADVISORS = {"base", "registry", "panel", "node", "sensed"}

REGISTRY: dict[str, type[Advisor]] = {}
_scanned = False


def _where(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def check_advisor(cls, what: str) -> type[Advisor]:
    """`cls` itself if it is a concrete Rule or Voter, else a ConfigError naming it."""
    if not (inspect.isclass(cls) and issubclass(cls, (Rule, Voter))):
        raise ConfigError(f"{what}: {cls!r} is not an advisor (subclass services.advisors.base.Rule for "
                          "tier 1 or Voter for tier 3)")
    if issubclass(cls, Rule) and issubclass(cls, Voter):
        raise ConfigError(f"{what}: {_where(cls)} is both a Rule and a Voter; an advisor has one tier")
    if inspect.isabstract(cls):
        method = "rule(situation)" if issubclass(cls, Rule) else "comment(situation, actions)"
        raise ConfigError(f"{what}: {_where(cls)} does not implement {method} "
                          f"(a tier-{cls.tier} advisor must)")
    return cls


def register(name: str) -> Callable[[type[Advisor]], type[Advisor]]:
    """Class decorator: the advisor answers to `name` in the config."""
    def wrap(cls: type[Advisor]) -> type[Advisor]:
        check_advisor(cls, f"advisor {name!r}")
        if name in REGISTRY and REGISTRY[name] is not cls:
            raise ConfigError(f"advisor {name!r} is registered twice: {_where(REGISTRY[name])} and {_where(cls)}")
        cls.name = name
        REGISTRY[name] = cls
        return cls
    return wrap


def _scan() -> None:
    """Import every module of this package (each built-in advisor registers itself)."""
    global _scanned
    if _scanned:
        return
    _scanned = True
    package = importlib.import_module(__package__)
    for module in pkgutil.iter_modules(package.__path__):
        if not module.name.startswith("_") and module.name not in NOT_ADVISORS:
            importlib.import_module(f"{__package__}.{module.name}")


@functools.lru_cache(maxsize=1)
def _installed_entry_points() -> tuple:
    return tuple(importlib.metadata.entry_points(group=ENTRY_POINTS))


def _entry_points():
    """The installed `semaforr.advisors` entry points, read once per process (reading package
    metadata costs milliseconds, and advisor classes are looked up at every decision's request)."""
    return _installed_entry_points()


def _entry_point(name: str):
    found = [ep for ep in _entry_points() if ep.name == name]
    if len(found) > 1:
        raise ConfigError(f"advisor {name!r} is registered twice through the {ENTRY_POINTS} entry points: "
                          f"{', '.join(ep.value for ep in found)}")
    return found[0] if found else None


def builtin_names() -> list[str]:
    _scan()
    return sorted(REGISTRY)


def advisor_class(spec: str, where: str = "advisor") -> type[Advisor]:
    """The advisor class `spec` names: a registered name, an entry point's name, or an import
    path `module:Class`. ConfigError (one line, starting with `where`) when there is none."""
    if ":" in spec:
        module_name, _, qualname = spec.partition(":")
        try:
            obj = importlib.import_module(module_name)
        except ImportError as exc:
            raise ConfigError(f"{where}: cannot import {module_name!r} for {spec!r} ({exc})") from None
        for part in qualname.split("."):
            obj = getattr(obj, part, None)
            if obj is None:
                raise ConfigError(f"{where}: module {module_name!r} has no {qualname!r}") from None
        return check_advisor(obj, where)
    _scan()
    ep = _entry_point(spec)
    if spec in REGISTRY:
        if ep is not None and ep.value.replace(" ", "") != _where(REGISTRY[spec]):
            raise ConfigError(f"{where}: advisor {spec!r} is registered twice: {_where(REGISTRY[spec])} and "
                              f"the entry point {ep.value}")
        return REGISTRY[spec]
    if ep is not None:
        try:
            cls = ep.load()
        except Exception as exc:  # a broken plugin is named, not raised as a traceback
            raise ConfigError(f"{where}: cannot load entry point {spec} = {ep.value} ({exc})") from None
        return register(spec)(check_advisor(cls, where))
    known = ", ".join(builtin_names())
    raise ConfigError(f"{where}: unknown advisor {spec!r} (known: {known}; or give class: module:Class)")
