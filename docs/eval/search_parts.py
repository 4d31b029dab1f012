"""Where FindAWay's searches of the sensed map spend their time, in one real run.

    python docs/eval/search_parts.py run WORLD --targets LIST [--ablation] [any `semaforr run` option]

Runs `semaforr run` in this process with timers around what `SensedMap.cost_to_go` calls (the
clearance transform, the component labelling, the graph, Dijkstra, the field) and around each
call by kind (window, wider window, whole map), then prints the totals. Evaluation only: the
run is the run `semaforr run` makes (the timers change no result).
"""

from __future__ import annotations

import sys
import time
from collections import defaultdict

from services.advisors import sensed

SPENT: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)
EMPTY: dict[str, int] = defaultdict(int)


def timed(name: str, fn):
    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            SPENT[name] += time.perf_counter() - t
            CALLS[name] += 1
    return wrapper


class _TimedNdimage:
    """`scipy.ndimage` as `sensed` sees it, with its two costly calls timed."""

    def __init__(self, module):
        self._module = module
        self.distance_transform_edt = timed("clearance (EDT)", module.distance_transform_edt)
        self.label = timed("start's component (label)", module.label)

    def __getattr__(self, name):
        return getattr(self._module, name)


def install() -> None:
    sensed.ndimage = _TimedNdimage(sensed.ndimage)
    sensed.grid_graph = timed("graph", sensed.grid_graph)
    sensed.dijkstra = timed("Dijkstra", sensed.dijkstra)
    sensed.CostField = timed("field (3 x 3 minimum)", sensed.CostField)
    search = sensed.SensedMap.cost_to_go

    def cost_to_go(self, start, goal, within_m=0.5, whole=False, margin_m=None, clearance_m=None):
        kind = "whole map" if whole else "wider window" if margin_m is not None else "window"
        t = time.perf_counter()
        field = search(self, start, goal, within_m, whole, margin_m, clearance_m)
        SPENT[f"search: {kind}"] += time.perf_counter() - t
        CALLS[f"search: {kind}"] += 1
        EMPTY[f"search: {kind}"] += field is None
        return field

    sensed.SensedMap.cost_to_go = cost_to_go


def report() -> None:
    for name in sorted(SPENT, key=lambda k: (not k.startswith("search"), -SPENT[k])):
        extra = f", {EMPTY[name]} found no way" if name in EMPTY else ""
        print(f"{name:28s} {SPENT[name]:8.2f} s  {CALLS[name]:6d} calls  "
              f"{1e3 * SPENT[name] / max(1, CALLS[name]):8.2f} ms each{extra}")


def main(argv: list[str]) -> None:
    from services.cli import main as semaforr

    install()
    try:
        semaforr(argv)
    finally:
        report()


if __name__ == "__main__":
    main(sys.argv[1:])
