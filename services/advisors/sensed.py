"""What the robot's own laser has shown it: a fine occupancy grid, and routes through it.

Not an advisor, and not the true map: every cell comes from a view the robot received. Each cell
keeps its evidence, as occupancy grids are built under noise: `hits` counts the beams that ended
in it, `passes` the beams that crossed it (samples every half cell along every `beam_stride`-th
beam, up to `free_range_m`, weighted so that one crossing counts about one). A cell is believed
occupied (`hit`) once some beam ended in it and its hits are at least `occupied_ratio` of its
evidence: a wall is hit by most beams that reach it, while the free cell just in front of it,
which range noise makes a few beams end in, is crossed by many more; a spurious short reading is
crossed by the views after it. With exact ranges a wall cell is hit and only grazing beams cross
it, so the map is the one of single hits. A cell is *seen* once a beam crossed it. A route is the
cheapest 8-connected path over the cells the body's centre may occupy (farther than
`clearance_m` from every cell believed occupied), with unknown cells allowed at a higher cost, so
a route may run through what the robot has not looked at yet; it never runs through a known
wall. A beam with no return (range_max, a dropout) crosses nothing: the map cannot tell open
space from a wall that did not answer, so it leaves both unknown.

`observe` is a small vectorised kernel; `observe_reference` is the slow per-beam walk it is
checked against. Routes are Dijkstra on a window around the two ends (scipy's csgraph), so a
route costs milliseconds and the advisors ask for one only every few decisions.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from shared.messages import View

_NEIGHBOURS = [(0, 1), (1, 0), (1, 1), (1, -1), (0, -1), (-1, 0), (-1, -1), (-1, 1)]


def grid_graph(passable: np.ndarray, cost: np.ndarray, cell_m: float) -> csr_matrix:
    """The 8-connected graph of a grid's passable cells: an edge costs its length times the mean
    of its two cells' costs. Built straight in CSR form (eight slots a cell, in column order;
    missing edges as explicit zeros, removed), which skips the sort a COO matrix would need: the
    weights neighbour by neighbour into contiguous planes, the columns as each cell's index plus
    the neighbour's offset (clipped at the edges, where the weight is 0), 32-bit indices when they
    fit (scipy would otherwise scan and convert them)."""
    return _graph_of(passable, cost, cell_m, sorted(_NEIGHBOURS))


_FORWARD = [(0, 1), (1, -1), (1, 0), (1, 1)]  # each undirected grid edge once, from its earlier cell


def grid_graph_half(passable: np.ndarray, cost: np.ndarray, cell_m: float) -> csr_matrix:
    """`grid_graph`'s edges each once, from the earlier of its two cells (row-major): the upper
    triangle of that symmetric matrix, for Dijkstra with `directed=False`. An edge's weight is
    the same float both ways (the sum of the two costs commutes), so the distances are
    `grid_graph`'s to the last bit, from half the matrix (four planes instead of eight)."""
    return _graph_of(passable, cost, cell_m, _FORWARD)


def _graph_of(passable: np.ndarray, cost: np.ndarray, cell_m: float, offsets: list) -> csr_matrix:
    """The CSR graph of the passable cells' edges to these neighbour offsets (see `grid_graph`)."""
    h, w = passable.shape
    n, k_all = h * w, len(offsets)
    data = np.zeros((k_all, h, w))
    for k, (dr, dc) in enumerate(offsets):
        a = (slice(max(0, -dr), h - max(0, dr)), slice(max(0, -dc), w - max(0, dc)))
        b = (slice(max(0, dr), h - max(0, -dr)), slice(max(0, dc), w - max(0, -dc)))
        data[(k,) + a] = (0.5 * math.hypot(dr, dc) * cell_m) * (cost[a] + cost[b]) * (passable[a] & passable[b])
    itype = np.int32 if k_all * n < 2 ** 31 - 1 else np.int64
    step = np.array([dr * w + dc for dr, dc in offsets], dtype=itype)
    cols = (np.arange(n, dtype=itype)[:, None] + step[None, :]).ravel()
    np.clip(cols, 0, n - 1, out=cols)
    graph = csr_matrix((data.transpose(1, 2, 0).ravel(), cols, np.arange(0, k_all * n + 1, k_all, dtype=itype)),
                       shape=(n, n))
    graph.eliminate_zeros()
    return graph


def grid_graph_reference(passable: np.ndarray, cost: np.ndarray, cell_m: float) -> dict:
    """`grid_graph`'s definition, one edge at a time: {(from, to): weight}."""
    h, w = passable.shape
    out = {}
    for r in range(h):
        for c in range(w):
            for dr, dc in _NEIGHBOURS:
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w and passable[r, c] and passable[rr, cc]:
                    out[(r * w + c, rr * w + cc)] = 0.5 * math.hypot(dr, dc) * cell_m * (cost[r, c] + cost[rr, cc])
    return out


def dilate_disk(mask: np.ndarray, disk: np.ndarray) -> np.ndarray:
    """`ndimage.binary_dilation(mask, structure=disk)` (outside the grid counts as empty) for a
    structure symmetric about its centre whose every row is one centred run, as a disk's rows
    are: each row's run is a horizontal running maximum, and the rows are those maxima shifted
    up and down. A few passes over the grid instead of one per structure cell (5 x 5: 18 ms to
    3.3 ms on GCWorld's 694 x 1095 cells)."""
    k = disk.shape[0] // 2
    out = np.zeros(mask.shape, dtype=bool)
    h = mask.shape[0]
    runs: dict[int, np.ndarray] = {}
    for dr in range(-k, k + 1):
        row = disk[dr + k]
        if not row.any() or abs(dr) >= h:
            continue
        w = int(row.sum()) // 2
        if w not in runs:
            runs[w] = ndimage.maximum_filter1d(mask, 2 * w + 1, axis=1, mode="constant", cval=0) if w else mask
        run = runs[w]
        # structure row dr marks the cell dr rows below as reached from this one
        if dr >= 0:
            out[dr:] |= run[:h - dr]
        else:
            out[:h + dr] |= run[-dr:]
    return out


def _is_row_runs(disk: np.ndarray) -> bool:
    """Whether `dilate_disk` holds for this structure: odd, square, symmetric, each row one centred run."""
    n = disk.shape[0]
    if disk.ndim != 2 or disk.shape[1] != n or n % 2 == 0 or not (disk == disk[::-1, ::-1]).all():
        return False
    for row in disk:
        w = int(row.sum()) // 2
        c = n // 2
        if row.sum() and (row.sum() % 2 == 0 or not row[c - w:c + w + 1].all()):
            return False
    return True


class SensedMap:
    def __init__(self, bounds: tuple[float, float, float, float], cell_m: float = 0.1, free_range_m: float = 10.0,
                 clearance_m: float = 0.3, wall_margin_m: float = 0.7, wall_cost: float = 3.0,
                 unknown_cost: float = 2.0, window_margin_m: float = 6.0, beam_stride: int = 2,
                 occupied_ratio: float = 0.3, keep_marks_after: int = 2, same_spot_m: float = 0.5,
                 unmark_passed: bool = True):
        x0, y0, x1, y1 = (float(v) for v in bounds)
        self.origin = (x0, y0)
        self.cell = float(cell_m)
        self.shape = (max(1, int(math.ceil((y1 - y0) / cell_m))), max(1, int(math.ceil((x1 - x0) / cell_m))))
        self.hits = np.zeros(self.shape, dtype=np.float32)  # beams that ended in each cell
        self.passes = np.zeros(self.shape, dtype=np.float32)  # beams that crossed it (weighted samples)
        self.hit = np.zeros(self.shape, dtype=bool)  # believed occupied (from hits and passes)
        self.seen = np.zeros(self.shape, dtype=bool)
        self.occupied_ratio = float(occupied_ratio)
        self.blocked = np.zeros(self.shape, dtype=bool)  # where the body found a route too tight
        self.blocks = 0  # how many spots were marked (a changed count means ways may have changed)
        # every spot marked too tight: [x, y, radius, times failed, marked now, ever wedged]; a mark within
        # same_spot_m of an earlier one is that spot again (1 m, which gathers more of one
        # doorway's marks, led SemaFORR-A on Willow into a corner where Unwedge held it for 26
        # targets: `329a8cc`, not kept), and counts as a new failure only when
        # the spot's mark had been forgotten since (a wedging marks its spot more than once). A
        # spot failed keep_marks_after times (0: never) is kept when the marks are forgotten
        self.spots: list[list] = []
        self.keep_marks_after, self.same_spot_m = int(keep_marks_after), float(same_spot_m)
        # a spot the body's centre has since crossed (a move from outside it, through it, to
        # outside it again) is open: its mark goes and its failures are cleared
        self.unmark_passed = bool(unmark_passed)
        self.last_pose: tuple[float, float] | None = None  # where the last view observed was taken
        self.free_range = float(free_range_m)
        self.clearance, self.wall_margin, self.wall_cost = float(clearance_m), float(wall_margin_m), float(wall_cost)
        self.unknown_cost, self.margin = float(unknown_cost), float(window_margin_m)
        self.stride = max(1, int(beam_stride))  # every stride-th beam marks the cells it crossed
        k = int(math.ceil(self.clearance / self.cell))
        dr, dc = [v.ravel() for v in np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")]
        near = np.hypot(dr, dc) * self.cell <= self.clearance
        self._disk = (dr[near], dc[near])  # the (row, col) offsets of the cells within the clearance of a cell
        self.views = 0
        self.last_step = -1

    # -- cells ---------------------------------------------------------------------------------------

    def cell_of(self, x, y):
        """(row, col) arrays for world points (may lie outside the grid)."""
        col = np.floor((np.asarray(x, dtype=np.float64) - self.origin[0]) / self.cell).astype(np.int64)
        row = np.floor((np.asarray(y, dtype=np.float64) - self.origin[1]) / self.cell).astype(np.int64)
        return row, col

    def centre(self, row: int, col: int) -> tuple[float, float]:
        return self.origin[0] + (col + 0.5) * self.cell, self.origin[1] + (row + 0.5) * self.cell

    def inside(self, row, col):
        return (row >= 0) & (row < self.shape[0]) & (col >= 0) & (col < self.shape[1])

    # -- observing -----------------------------------------------------------------------------------

    def _beams(self, view: View):
        p = view.pose
        r = view.ranges_array().astype(np.float64)
        ang = p.theta + view.angles()
        hits = np.isfinite(r) & (r >= view.range_min) & (r < view.range_max * 0.999)
        return p, r, ang, hits

    def _weight(self) -> float:
        """What one pass sample counts: a beam crosses a cell in about two half-cell samples, and
        one beam in `stride` is walked, so a crossing counts about as much as a hit."""
        return 0.5 * self.stride

    def _believe(self, r0: int, r1: int, c0: int, c1: int) -> None:
        """Recompute what is believed occupied and seen in the box [r0, r1) x [c0, c1)."""
        h, n = self.hits[r0:r1, c0:c1], self.passes[r0:r1, c0:c1]
        self.hit[r0:r1, c0:c1] = (h > 0) & (h >= self.occupied_ratio * (h + n))
        self.seen[r0:r1, c0:c1] |= n > 0

    def observe(self, view: View) -> None:
        """Add this view's evidence: a hit in the cell each returned beam ended in, passes in the
        cells it crossed (up to `free_range_m`, stopping short of its end cell). A view already
        observed (the same step as the last one) changes nothing.

        Only the samples a beam takes are computed (each beam's count by `searchsorted` on the
        sample distances, then one flat array of them), with the same floating-point operations
        as the per-beam reference, so the cells are exactly its cells; hits and passes are
        counted apart (a pass weighs `_weight()`, a multiple of 0.5: its sums are exact)."""
        if view.step == self.last_step:
            return
        self.last_step = view.step
        self._passed(view)
        p, r, ang, hits = self._beams(view)
        hr, hc = self.cell_of(p.x + r[hits] * np.cos(ang[hits]), p.y + r[hits] * np.sin(ang[hits]))
        keep = self.inside(hr, hc)
        hr, hc = hr[keep], hc[keep]
        reach = np.minimum(np.where(hits, r, 0.0), self.free_range)[::self.stride]
        ang = ang[::self.stride]
        step = self.cell * 0.5
        n = int(math.ceil(float(reach.max(initial=0.0)) / step))
        fr = fc = hr[:0]
        if n:
            t = (np.arange(n) + 0.5) * step
            counts = np.searchsorted(t, reach - step, side="left")  # samples with t < reach - step
            total = int(counts.sum())
            if total:
                starts = np.cumsum(counts) - counts
                tk = t[np.arange(total) - np.repeat(starts, counts)]
                fr, fc = self.cell_of(p.x + tk * np.repeat(np.cos(ang), counts),
                                      p.y + tk * np.repeat(np.sin(ang), counts))
                keep = self.inside(fr, fc)
                fr, fc = fr[keep], fc[keep]
        rows, cols = np.concatenate([hr, fr]), np.concatenate([hc, fc])
        if len(rows):
            r0, r1, c0, c1 = int(rows.min()), int(rows.max()) + 1, int(cols.min()), int(cols.max()) + 1
            h, w = r1 - r0, c1 - c0
            local = (rows - r0) * w + (cols - c0)
            self.hits[r0:r1, c0:c1] += np.bincount(local[:len(hr)], minlength=h * w).reshape(h, w)
            self.passes[r0:r1, c0:c1] += self._weight() * np.bincount(local[len(hr):], minlength=h * w).reshape(h, w)
            self._believe(r0, r1, c0, c1)
        self.views += 1

    def observe_reference(self, view: View) -> None:
        """The slow definition `observe` must equal: one beam and one sample at a time."""
        if view.step == self.last_step:
            return
        self.last_step = view.step
        self._passed(view)
        p, r, ang, hits = self._beams(view)
        step = self.cell * 0.5
        for k in range(len(r)):
            if hits[k]:
                row, col = self.cell_of(p.x + r[k] * math.cos(ang[k]), p.y + r[k] * math.sin(ang[k]))
                if self.inside(row, col):
                    self.hits[row, col] += 1
            if not hits[k] or k % self.stride:
                continue
            reach = min(float(r[k]), self.free_range)
            i = 0
            while (i + 0.5) * step < reach - step:
                t = (i + 0.5) * step
                row, col = self.cell_of(p.x + t * math.cos(ang[k]), p.y + t * math.sin(ang[k]))
                if self.inside(row, col):
                    self.passes[row, col] += self._weight()
                i += 1
        self._believe(0, self.shape[0], 0, self.shape[1])
        self.views += 1

    def _passed(self, view: View) -> None:
        """The body has since passed a spot marked too tight: the move that led to this view's pose
        went from outside the spot, within its radius of its centre, to outside it again (GCWorld
        list 5, seed 0: the 0.83 m door FindAWay marked on target 0 the body went through four
        decisions later, and the mark sent later targets round the floor). Its mark goes, and its
        failures count from nothing again: a doorway the body keeps failing is one it never passes."""
        last, p = self.last_pose, view.pose
        self.last_pose = (p.x, p.y)
        if last is None or not self.unmark_passed or not self.spots:
            return
        (ax, ay), dx, dy = last, p.x - last[0], p.y - last[1]
        length2 = dx * dx + dy * dy
        if length2 < 1e-8:
            return
        unmarked = False
        for spot in self.spots:
            x, y, radius = spot[0], spot[1], spot[2]
            t = min(1.0, max(0.0, ((x - ax) * dx + (y - ay) * dy) / length2))
            if math.hypot(ax - x, ay - y) > radius and math.hypot(p.x - x, p.y - y) > radius \
                    and math.hypot(ax + t * dx - x, ay + t * dy - y) <= radius:
                unmarked = unmarked or spot[4]
                spot[3], spot[4] = 0, False
        if unmarked:
            self._mark_spots()
            self.blocks += 1  # the ways may have changed: every field made before is stale

    def block(self, x: float, y: float, radius_m: float, wedged: bool = False) -> None:
        """Learn that the body cannot pass around (x, y): routes avoid it from now on. `wedged`:
        the body got stuck there (Unwedge), rather than finding no move that gained (FindAWay)."""
        self.blocks += 1
        for spot in self.spots:
            if math.hypot(spot[0] - x, spot[1] - y) <= self.same_spot_m:
                if not spot[4]:
                    spot[3], spot[4] = spot[3] + 1, True
                spot[5] = spot[5] or bool(wedged)
                break
        else:
            self.spots.append([float(x), float(y), float(radius_m), 1, True, bool(wedged)])
        self._mark(x, y, radius_m)

    def _mark(self, x: float, y: float, radius_m: float) -> None:
        rr, cc = self.cell_of(x, y)
        k = int(math.ceil(radius_m / self.cell))
        for dr in range(-k, k + 1):
            for dc in range(-k, k + 1):
                if math.hypot(dr, dc) * self.cell <= radius_m + 1e-9 and self.inside(rr + dr, cc + dc):
                    self.blocked[rr + dr, cc + dc] = True

    def forget_blocks(self, keep_wedged: bool = False) -> None:
        """Forget the spots marked too tight (one may have been a doorway met at a bad angle),
        except those failed `keep_marks_after` times, each after the last mark was forgotten: a
        doorway the body keeps failing stays closed (Willow's doorways 4-6 cm narrower than the
        0.8 m body, which the map's 0.1 m cells cannot tell from a door the body passes; on
        GCWorld, list 1, seed 2, a door met at a bad angle failed twice in one target before the
        body passed it: with two, such doors closed, until a spot the body passes had its
        failures cleared, `_passed`).
        Kept marks stay even when they close every way (forgetting them then too, `28fa9ae`,
        took Willow from 975 to 951 of 1,000 reachable targets: not kept). `keep_wedged`: the
        marked spots where the body got wedged stay marked too (a new target's forgetting)."""
        for spot in self.spots:
            times, marked, wedged = spot[3:]
            spot[4] = 0 < self.keep_marks_after <= times or (keep_wedged and marked and wedged)
        self._mark_spots()

    def _mark_spots(self) -> None:
        """The blocked cells again from the spots marked now."""
        self.blocked[:] = False
        for x, y, radius, _, marked, _ in self.spots:
            if marked:
                self._mark(x, y, radius)

    def kept_spots(self) -> list[tuple[float, float]]:
        """Where the spots that forgetting keeps lie."""
        return [(x, y) for x, y, _, times, _, _ in self.spots if 0 < self.keep_marks_after <= times]

    def clear_along(self, points: list[tuple[float, float]]) -> bool:
        """Whether every point still keeps the route's clearance from what is known now."""
        if not points:
            return True
        dr, dc = self._disk
        pts = np.asarray(points, dtype=np.float64)
        rr, cc = self.cell_of(pts[:, 0], pts[:, 1])
        rr, cc = (rr[:, None] + dr[None, :]).ravel(), (cc[:, None] + dc[None, :]).ravel()
        keep = self.inside(rr, cc)
        rr, cc = rr[keep], cc[keep]
        return not bool((self.hit[rr, cc] | self.blocked[rr, cc]).any())

    def enclosed(self, start: tuple[float, float], goal: tuple[float, float], within_m: float,
                 clearance_m: float | None = None) -> bool:
        """Whether the walls the robot has seen (not the tight spots it marked), grown by
        `clearance_m` (default: the routes' clearance), close every way from `start` to within
        `within_m` of `goal`, unseen cells counting as open; a goal off the map is enclosed.
        Connected components of the cells the body's centre may occupy."""
        (sr, sc) = (int(v) for v in self.cell_of(*start))
        if not self.inside(sr, sc):
            return False
        grow = self.clearance if clearance_m is None else float(clearance_m)
        k = int(math.ceil(grow / self.cell))
        d = np.arange(-k, k + 1)
        disk = np.hypot(*np.meshgrid(d, d, indexing="ij")) * self.cell <= grow
        passable = ~(dilate_disk(self.hit, disk) if _is_row_runs(disk)
                     else ndimage.binary_dilation(self.hit, structure=disk))
        passable[max(0, sr - 1):sr + 2, max(0, sc - 1):sc + 2] = True
        labels, _ = ndimage.label(passable, structure=np.ones((3, 3), dtype=bool))
        m = int(math.ceil(within_m / self.cell))
        gr, gc = (int(v) for v in self.cell_of(*goal))
        r0, r1, c0, c1 = max(0, gr - m), min(self.shape[0], gr + m + 1), max(0, gc - m), min(self.shape[1], gc + m + 1)
        if r0 >= r1 or c0 >= c1:
            return True
        gy, gx = np.mgrid[r0:r1, c0:c1]
        cx, cy = self.origin[0] + (gx + 0.5) * self.cell, self.origin[1] + (gy + 0.5) * self.cell
        near = np.hypot(cx - goal[0], cy - goal[1]) <= within_m
        return not bool((labels[r0:r1, c0:c1][near] == labels[sr, sc]).any())

    # -- routes --------------------------------------------------------------------------------------

    def _window(self, a: tuple[int, int], b: tuple[int, int], margin_m: float):
        pad = int(math.ceil(margin_m / self.cell))
        r0, r1 = max(0, min(a[0], b[0]) - pad), min(self.shape[0], max(a[0], b[0]) + pad + 1)
        c0, c1 = max(0, min(a[1], b[1]) - pad), min(self.shape[1], max(a[1], b[1]) + pad + 1)
        return r0, r1, c0, c1

    def cost_to_go(self, start: tuple[float, float], goal: tuple[float, float], within_m: float = 0.5,
                   whole: bool = False, margin_m: float | None = None, clearance_m: float | None = None,
                   marked: bool = True):
        """The cheapest cost from every cell of a window around `start` and `goal` (`margin_m`
        beyond both, default `window_margin_m`; the whole map with `whole`) to within `within_m` of `goal` (a `CostField`), or None when known
        walls close every way. `marked`: the spots marked too tight close ways too (they are the
        advisors' own: a copy of the map kept elsewhere from the same views has none)."""
        (sr, sc), (gr, gc) = [tuple(int(v) for v in self.cell_of(*pt)) for pt in (start, goal)]
        if not self.inside(sr, sc):
            return None
        r0, r1, c0, c1 = ((0, self.shape[0], 0, self.shape[1]) if whole
                          else self._window((sr, sc), (gr, gc), (self.margin if margin_m is None else margin_m)
                                            + within_m))
        hit = self.hit[r0:r1, c0:c1] | self.blocked[r0:r1, c0:c1] if marked else self.hit[r0:r1, c0:c1]
        h, w = hit.shape
        clear = ndimage.distance_transform_edt(~hit) * self.cell if hit.any() else np.full(hit.shape, np.inf)
        passable = clear > (self.clearance if clearance_m is None else clearance_m)
        lr, lc = sr - r0, sc - c0
        passable[max(0, lr - 1):lr + 2, max(0, lc - 1):lc + 2] = True  # the robot stands where it stands
        # unseen cells cost more; so do cells near walls, more the nearer (routes keep to the middle)
        cost = np.where(self.seen[r0:r1, c0:c1], 1.0, self.unknown_cost)
        cost = cost + self.wall_cost * np.clip((self.wall_margin - clear) / self.wall_margin, 0.0, 1.0)
        # the goal cells: passable cells within `within_m` of the goal (looked for in a box around it)
        m = int(math.ceil(within_m / self.cell)) + 1
        b0, b1 = max(r0, gr - m), min(r1, gr + m + 1)
        d0, d1 = max(c0, gc - m), min(c1, gc + m + 1)
        if b0 >= b1 or d0 >= d1:
            return None
        gy, gx = np.mgrid[b0:b1, d0:d1]
        cx, cy = self.origin[0] + (gx + 0.5) * self.cell, self.origin[1] + (gy + 0.5) * self.cell
        near = (np.hypot(cx - goal[0], cy - goal[1]) <= within_m) & passable[b0 - r0:b1 - r0, d0 - c0:d1 - c0]
        goals = ((gy - r0) * w + (gx - c0))[near]
        if len(goals) == 0:
            return None
        # a way exists only within the start's 8-connected component of passable cells: a goal
        # outside it is answered without a search, and the search skips the other components
        # (their cost to go is infinite either way, so the field is the same)
        labels, _ = ndimage.label(passable, structure=np.ones((3, 3), dtype=bool))
        mine = labels.ravel()[lr * w + lc]
        goals = goals[labels.ravel()[goals] == mine]
        if len(goals) == 0:
            return None
        graph = grid_graph_half(labels == mine, cost, self.cell)
        dist = dijkstra(graph, directed=False, indices=goals, min_only=True).reshape(h, w)
        if not np.isfinite(dist[lr, lc]):
            return None
        return CostField(self, (r0, c0), dist, int(hit.sum()))

    def route(self, start: tuple[float, float], goal: tuple[float, float],
              within_m: float = 0.5, clearance_m: float | None = None) -> list[tuple[float, float]] | None:
        """The cheapest way from `start` to within `within_m` of `goal` (cell centres, start
        first), following the cost field downhill; None when known walls close every way.
        `clearance_m`: keep the body's centre this far from walls instead of `clearance_m`."""
        field = self.cost_to_go(start, goal, within_m, clearance_m=clearance_m)
        return None if field is None else field.downhill(start)


class CostField:
    """Cost to go (metres, weighted) from each cell of a window of a `SensedMap` to a goal."""

    def __init__(self, sensed: SensedMap, corner: tuple[int, int], dist: np.ndarray, hits: int):
        self.sensed, self.corner, self.dist, self.hits = sensed, corner, dist, hits
        padded = np.pad(dist, 1, constant_values=np.inf)
        h, w = dist.shape
        # the best of each cell's 3x3 neighbourhood: a point 0.4 m from a wall may sit in a cell
        # the routes' clearance rules out, and still be one step from a routable cell
        self.near = dist.copy()
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr or dc:
                    np.minimum(self.near, padded[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
                               + 0.5 * math.hypot(dr, dc) * sensed.cell, out=self.near)

    def at(self, x, y) -> np.ndarray:
        """Cost to go at world points (inf off the window or where no way leads)."""
        r, c = self.sensed.cell_of(x, y)
        r, c = np.atleast_1d(r) - self.corner[0], np.atleast_1d(c) - self.corner[1]
        h, w = self.dist.shape
        ok = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        out = np.full(r.shape, np.inf)
        out[ok] = self.near[r[ok], c[ok]]
        return out

    def covers(self, x: float, y: float, margin_m: float) -> bool:
        r, c = self.sensed.cell_of(x, y)
        m = int(margin_m / self.sensed.cell)
        h, w = self.dist.shape
        return bool(m <= r - self.corner[0] < h - m and m <= c - self.corner[1] < w - m)

    def downhill(self, start: tuple[float, float], limit: int = 100000) -> list[tuple[float, float]]:
        """Cell centres from `start` down the field to the goal (first = the start's cell; none
        when the start lies off the window). At most `limit` cells: the walk stays within
        `limit` cells of the start, so it reads only that part of the field (as Python floats,
        the same values: stepping cell by cell through a numpy array costs a lookup each)."""
        r, c = (int(v) - o for v, o in zip(self.sensed.cell_of(*start), self.corner))
        h, w = self.dist.shape
        out = []
        if not (0 <= r < h and 0 <= c < w):
            return out  # the start lies off this field's window (a kept field, from elsewhere)
        r0, c0 = max(0, r - limit), max(0, c - limit)
        dist = self.dist[r0:min(h, r + limit + 1), c0:min(w, c + limit + 1)].tolist()
        r, c, h, w = r - r0, c - c0, len(dist), len(dist[0])
        orow, ocol = self.corner[0] + r0, self.corner[1] + c0
        for _ in range(limit):
            out.append(self.sensed.centre(r + orow, c + ocol))
            here = dist[r][c]
            if here <= 0.0:
                break
            best, nxt = here, None
            for dr, dc in _NEIGHBOURS:
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w and dist[rr][cc] < best:
                    best, nxt = dist[rr][cc], (rr, cc)
            if nxt is None:
                break
            r, c = nxt
        return out


def legs_of(field, centres: np.ndarray) -> dict[int, float]:
    """Region -> the cost field's value at its centre, for the regions a way reaches (none
    without a field): a plan's legs between a point and the regions near it."""
    if field is None or not len(centres):
        return {}
    cost = field.at(centres[:, 0], centres[:, 1])
    return {int(k): float(cost[k]) for k in np.flatnonzero(np.isfinite(cost))}


def plan_legs(sensed: SensedMap, start: tuple[float, float], target: tuple[float, float], centres: np.ndarray,
              start_within_m: float, target_within_m: float, margin_m: float) -> tuple[dict[int, float],
                                                                                       dict[int, float]]:
    """A plan's legs through the sensed map (`navigation.plan_ends: sensed`): region -> the cost
    of the way from `start` to its centre, and from its centre to within `target_within_m` of
    `target`, each searched `margin_m` around its end. The spots the advisors marked too tight
    are left out (`marked=False`): the legs depend on the views alone, whichever map of them
    answers."""
    here = sensed.cost_to_go(start, start, start_within_m, margin_m=margin_m, marked=False)
    there = sensed.cost_to_go(target, target, target_within_m, margin_m=margin_m, marked=False)
    return legs_of(here, centres), legs_of(there, centres)
