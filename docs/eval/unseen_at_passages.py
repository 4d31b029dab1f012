"""Is a candidate new? At each passage HLC begins: how much round its stretch's end no beam has crossed.

    python docs/eval/unseen_at_passages.py WORLD [--seed S] [--truth AREAS.yaml]

Explores WORLD as `semaforr explore` does (default profile, 20 simulated minutes) and, at the start
of each passage, prints the time, whether the candidate came from the front of the list, its
stretch's length, the share of the 0.5 m cells within 2 m and 4 m of the stretch's end that no beam
of any view so far crossed ("unseen"), and the hallway coverage of the skeleton so far (with ground
truth: the world's own, or `--truth`); after each line, the passage cells that passage labelled and
how it ended. Then a summary: the fewest unseen (4 m) among passages that labelled 40 or more cells,
and the passages with unseen under 0.2. Evaluation only (docs/RESULTS.md, "When is exploration
done?"): it reads the explorer's own views, and the truth only to score coverage.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from services.explorer import core as hlc
from services.explorer.evaluate import score
from services.explorer.run import result_json, run_exploration
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import load_config
from worlds import load_world
from worlds.native import load_areas

CELL_M = 0.5


class Seen:
    """The 0.5 m cells some beam of some view crossed (every fourth beam, samples 0.4 m apart)."""

    def __init__(self, bounds):
        self.x0, self.y0 = bounds[0], bounds[1]
        self.nx = int((bounds[2] - bounds[0]) / CELL_M) + 1
        self.ny = int((bounds[3] - bounds[1]) / CELL_M) + 1
        self.cells = np.zeros((self.nx, self.ny), bool)
        self.done = 0

    def add(self, points, angle_min: float, angle_increment: float) -> None:
        for p in points[self.done:]:
            r = np.asarray(p.ranges, float)
            idx = np.arange(0, len(r), 4)
            ang = p.theta + angle_min + idx * angle_increment
            for s in np.arange(0.25, 25.0, 0.4):
                ok = r[idx] > s
                if not ok.any():
                    break
                i = ((p.x + s * np.cos(ang[ok]) - self.x0) / CELL_M).astype(int)
                j = ((p.y + s * np.sin(ang[ok]) - self.y0) / CELL_M).astype(int)
                inside = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
                self.cells[i[inside], j[inside]] = True
        self.done = len(points)

    def unseen_near(self, x: float, y: float, radius_m: float) -> float:
        i0, j0, k = int((x - self.x0) / CELL_M), int((y - self.y0) / CELL_M), int(radius_m / CELL_M)
        ii, jj = np.meshgrid(np.arange(i0 - k, i0 + k + 1), np.arange(j0 - k, j0 + k + 1), indexing="ij")
        m = ((ii - i0) ** 2 + (jj - j0) ** 2 <= k * k) & (ii >= 0) & (ii < self.nx) & (jj >= 0) & (jj < self.ny)
        return float(1.0 - self.cells[ii[m], jj[m]].mean()) if m.any() else math.nan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("world")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--truth", default=None)
    args = ap.parse_args()
    cfg = load_config()
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    areas = load_areas(args.truth) if args.truth else None
    seen = Seen(world.bounds)
    starts = []
    pursue = hlc.HLCExplorer._pursue

    def watched(self, cand):
        v = self._view
        seen.add(self.points, v.angle_min, v.angle_increment)
        cover = score(world, self.grid, self.skeleton, np.asarray(self.path), self.x.stretch_min_m,
                      areas).get("hallway_coverage")
        st = cand.stretch
        starts.append((v.sim_time_s, cand.front, st.length, seen.unseen_near(*st.end, 2.0),
                       seen.unseen_near(*st.end, 4.0), cover))
        return pursue(self, cand)

    hlc.HLCExplorer._pursue = watched
    core, last, wall = run_exploration(LocalSim(Simulator(world, cfg), "probe"), cfg, "probe", seed=args.seed)
    out = result_json(world, core, last, wall, areas)
    print("start_s front length_m unseen_2m unseen_4m hallway_coverage | cells ended_by")
    rows = []
    for (t, front, length, u2, u4, cover), p in zip(starts, out["passage_log"]):
        rows.append((t, u4, p["cells"]))
        c = "-" if cover is None else f"{cover:.3f}"
        print(f"{t:7.0f} {str(front):5} {length:6.1f} {u2:5.2f} {u4:5.2f} {c:>6} | {p['cells']:4d} {p['ended_by']}")
    big = [u4 for _, u4, cells in rows if cells >= 40]
    print(f"passages {len(rows)}; fewest unseen (4 m) among passages labelling 40+ cells: "
          f"{min(big) if big else float('nan'):.2f}; unseen (4 m) < 0.2: "
          f"{[(round(t), cells) for t, u4, cells in rows if u4 < 0.2]}")
    print(f"final hallway coverage {out['hallway_coverage']}, ended by {out['ended_by']}")


if __name__ == "__main__":
    main()
