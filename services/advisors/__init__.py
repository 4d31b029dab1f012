"""FORR's advisors (IV), one module each; importing this package registers them all.

`load_advisors(config)` builds the advisors the config names: the tier-1 rules in their
configured order and the tier-3 voters with their weights.
"""

from __future__ import annotations

from shared.config import Config

from . import (avoid_obstacles, big_step, elbow_room, enforcer, enter, explorer, find_a_way,  # noqa: F401
               get_out, go_around, greedy, not_opposite, region_leaver, unwedge, victory)
from .base import REGISTRY, Advisor


def _build(name: str, tier: int, listed: str, config: Config) -> Advisor:
    cls = REGISTRY.get(name)
    if cls is None:
        raise ValueError(f"{listed}: unknown advisor {name!r} (known: {', '.join(sorted(REGISTRY))})")
    if cls.tier != tier:
        raise ValueError(f"{listed}: advisor {name!r} is a tier-{cls.tier} advisor, not tier {tier}")
    return cls(config)


def load_advisors(config: Config) -> tuple[list[Advisor], list[tuple[Advisor, float]]]:
    """(tier-1 advisors in config order, [(tier-3 advisor, weight)]); ValueError names any unknown advisor."""
    cfg = config.advisors
    if len(cfg.weights) != len(cfg.tier3):
        raise ValueError(f"advisors.weights: {len(cfg.weights)} weights for {len(cfg.tier3)} tier3 advisors")
    tier1 = [_build(n, 1, "advisors.tier1", config) for n in cfg.tier1]
    tier3 = [(_build(n, 3, "advisors.tier3", config), float(w)) for n, w in zip(cfg.tier3, cfg.weights)]
    return tier1, tier3


__all__ = ["REGISTRY", "Advisor", "load_advisors"]
