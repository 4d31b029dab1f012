"""Which CPUs each service of a run may use (Linux CPU affinity), so the lock-step chain keeps
its caches warm.

A Zenoh run is a chain of hand-overs: the simulator answers an act, the arbiter (or, while
exploring, the explorer) decides on the view and asks for the next. Only one link of that chain
works at a time, and each wakes on data the previous one just wrote. The advisors are the one
service that works beside the chain: they fold every view into their sensed map while the act
reply travels to the arbiter. On two cores, letting the scheduler place them all moves the chain
from core to core and puts the advisors' work on the chain's core; placing the chain on one CPU
and the advisors on another took `semaforr bench decide` over Zenoh on GCWorld list 3 from
18.0-18.3 s to 16.9 s for the same trajectory (docs/eval/zenoh-profile.md). Placement changes
only where a process runs, never what it decides.

`placement` is the launcher's rule (`auto`), `apply` the child's side: a service process reads
`SEMAFORR_CPUS` ("0", "1,3", "2-3") as it starts, before any thread exists, so every thread
Zenoh or numpy starts later inherits it. A platform without CPU affinity ignores it.
"""

from __future__ import annotations

import logging
import os
from typing import Iterable, Mapping

log = logging.getLogger("semaforr.cpus")

ENV = "SEMAFORR_CPUS"  # the CPUs of this one process (set by the launcher, or by hand)
MODE_ENV = "SEMAFORR_PLACEMENT"  # the launcher's rule, when no --placement says
MODES = ("auto", "off")
CHAIN = ("simulator", "explorer", "arbiter")  # the lock-step links (a ROS 2 robot runs in the simulator's slot)
BESIDE = ("advisors",)  # works beside the chain (every view into the sensed map): another CPU


class PlacementError(ValueError):
    pass


def parse(text: str) -> list[int]:
    """CPU numbers from a list like "0", "1,3" or "0-2,5", in order, without repeats."""
    cpus: list[int] = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        lo, sep, hi = part.partition("-")
        try:
            first, last = int(lo), int(hi) if sep else int(lo)
        except ValueError:
            raise PlacementError(f"{ENV}={text!r}: {part!r} is not a CPU number or a range like 2-3") from None
        if first < 0 or last < first:
            raise PlacementError(f"{ENV}={text!r}: {part!r} is not a CPU range (numbers >= 0, low to high)")
        cpus += [c for c in range(first, last + 1) if c not in cpus]
    if not cpus:
        raise PlacementError(f"{ENV}={text!r}: no CPU named")
    return cpus


def default_mode() -> str:
    """The launcher's placement when none is given: `SEMAFORR_PLACEMENT`, else `auto`."""
    return os.environ.get(MODE_ENV, "auto")


def available() -> list[int]:
    """The CPUs this process may run on (empty where the platform cannot say)."""
    try:
        return sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return []


def placement(names: Iterable[str], cpus: list[int], mode: str = "auto") -> dict[str, str]:
    """The `SEMAFORR_CPUS` of each service that gets one: with `auto` and at least two CPUs, the
    chain on the first and the advisors on the second; every other service (the planner, the
    recorder) may run anywhere. `off`, or one CPU: nobody is placed."""
    if mode not in MODES:
        raise PlacementError(f"placement {mode!r}: expected one of {', '.join(MODES)}")
    if mode == "off" or len(cpus) < 2:
        return {}
    out = {}
    for name in names:
        if name in CHAIN:
            out[name] = str(cpus[0])
        elif name in BESIDE:
            out[name] = str(cpus[1])
    return out


def apply(environ: Mapping[str, str] | None = None) -> list[int] | None:
    """Keep this process on the CPUs `SEMAFORR_CPUS` names; the CPUs, or None when it names none
    (or the platform has no affinity). CPUs this machine lacks are left out; none left: a warning,
    and the process runs anywhere."""
    text = (os.environ if environ is None else environ).get(ENV, "").strip()
    if not text:
        return None
    wanted = parse(text)
    have = available()
    if not have:
        log.warning("%s=%s: this platform cannot keep a process on given CPUs; ignored", ENV, text)
        return None
    cpus = [c for c in wanted if c in have]
    if not cpus:
        log.warning("%s=%s: none of these CPUs is available here (%s); running anywhere", ENV, text,
                    ",".join(map(str, have)))
        return None
    os.sched_setaffinity(0, cpus)
    return cpus
