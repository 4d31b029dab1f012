"""Seeded office floors in the spirit of GCWorld (paper, sections I and V).

GCWorld is the 110 m x 70 m fifth floor of an office building: a network of hallways (a ring
and cross hallways) that run beyond the robot's 25 m laser range, with "minor jogs and slight
irregularities" (III-A), interior posts, narrow doorways for Freight's 0.8 m body, rooms off
the hallways and rooms that open into other rooms. `generate_office(seed)` draws such a floor.

How a floor is made:

1. A plan of axis-aligned rectangles: hallway bands (ring, cross hallways, dead-end stubs,
   alcoves; a jog shifts the rest of a band sideways) painted over rooms (perimeter strips and
   blocks cut by binary space partition, some blocks holding one large open room). The plan is
   painted onto a grid compressed to the plan's own coordinates, so every edge stays exact.
2. Doors (0.85-1.2 m) are cut into room/hallway and room/room boundaries until every room is
   connected to the hallways.
3. Every remaining boundary becomes a thin double wall (a solid strip); the outline of the
   solid becomes the wall segments, split into short CAD-like pieces (0.3-1.5 m) with
   millimetre jitter and occasional centimetre steps, as real CAD walls come.
4. Posts go into some hallways and the large rooms: squares, or 24-48-sided round pillars.
5. The floor is checked for the body: from the start, with the body's radius, every room and
   every target must be reachable (`worlds.reach.body_space`, the same test `semaforr world
   reach` makes) and the building must not leak. Failing rooms get another door; a floor that
   still fails is redrawn from the same random stream.

Everything random comes from one `numpy.random.default_rng(seed)`, so a seed is a floor.
Ground truth (hallway, room and doorway rectangles) is returned in `World.areas`;
`truth_grid` turns it into labelled cells for scoring hallway coverage (V: 1 m x 1 m grid).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from shared.geometry import cell_centre

from .model import Area, StartPose, World, clean_segments
from .raster import leaks, wall_samples
from .reach import BodySpace, body_space

HALL0 = 1_000_000  # labels >= HALL0 are hallways, 1.. are rooms, 0 is solid (closet, core)
OUT = -1           # outside the building
Rect = tuple[float, float, float, float]

TRUTH_NONE, TRUTH_HALLWAY, TRUTH_ROOM, TRUTH_DOORWAY = 0, 1, 2, 3


@dataclass(frozen=True)
class OfficeOptions:
    """Knobs of `generate_office`; pass any of them as keyword options. Lengths in metres.

    `None` means "scaled to the floor's size".
    """

    hall_width_m: tuple[float, float] = (1.8, 3.0)      # clear width between wall faces
    stub_width_m: tuple[float, float] = (1.8, 2.4)
    door_width_m: tuple[float, float] = (0.85, 1.2)     # V: "narrow doorways" for a 0.8 m body
    perimeter_depth_m: tuple[float, float] | None = None  # rooms between outer wall and ring
    room_side_m: tuple[float, float] = (3.6, 8.0)       # block rooms, centreline to centreline
    strip_room_m: tuple[float, float] = (3.2, 6.5)      # perimeter rooms, along the strip
    large_room_m: tuple[float, float] = (12.0, 16.0)
    wall_m: float = 0.12                                # interior double-wall thickness
    outer_wall_m: float = 0.3
    cross_halls: tuple[int, int] | None = None          # (vertical, horizontal) cross hallways
    jogs: int | None = None
    jog_m: tuple[float, float] = (0.3, 1.0)             # sideways step of a jog
    stubs: int | None = None                            # dead-end hallway stubs
    large_rooms: int | None = None
    hall_posts: int | None = None
    alcoves: int | None = None
    hall_door_p: float = 0.85      # a room with hallway frontage gets a hallway door
    room_door_p: float = 0.12      # extra door between two neighbouring rooms
    irregular: bool = True         # short jittered wall pieces; False keeps faces whole
    piece_m: tuple[float, float] = (0.3, 1.5)
    jitter_m: float = 0.002
    step_p: float = 0.3            # chance a wall face longer than 3 m has a small step
    step_m: tuple[float, float] = (0.008, 0.025)
    round_sides: tuple[int, int] = (24, 48)
    target_lists: int | None = None
    targets_per_list: int | None = None
    room_target_share: float = 0.8
    target_clearance_m: float = 0.5
    body_radius_m: float = 0.4     # Freight's 0.8 m body
    check_resolution_m: float = 0.1  # the grid the floor is checked on for leaks


def _r(v: float) -> float:
    """Plan coordinates are rounded to a micrometre so equal edges compare equal."""
    return round(float(v), 6)


# --------------------------------------------------------------------------------------------
# The plan


@dataclass
class _HallLine:
    """A straight hallway band: centreline `c` (y for "h", x for "v"), width `band`
    centreline-to-centreline of its walls, along-extent [lo, hi] and jogs (s, new offset)."""

    orient: str
    c: float
    band: float
    name: str
    lo: float = 0.0
    hi: float = 0.0
    jogs: list[tuple[float, float]] = field(default_factory=list)
    crossings: list[tuple[float, float]] = field(default_factory=list)  # (coord, half width)
    reserved: list[tuple[float, float]] = field(default_factory=list)
    clear: float = 0.0

    def offset_at(self, s: float) -> float:
        o = 0.0
        for js, jo in self.jogs:
            if s >= js:
                o = jo
        return o

    def free(self, a: float, b: float) -> bool:
        return all(b <= r0 or a >= r1 for r0, r1 in self.reserved)

    def rect(self, a0: float, a1: float, c0: float, c1: float) -> Rect:
        if self.orient == "h":
            return (_r(a0), _r(c0), _r(a1), _r(c1))
        return (_r(c0), _r(a0), _r(c1), _r(a1))

    def pieces(self) -> list[Rect]:
        cuts = [self.lo] + [s for s, _ in self.jogs] + [self.hi]
        offs = [0.0] + [o for _, o in self.jogs]
        return [self.rect(cuts[k], cuts[k + 1], self.c + offs[k] - self.band / 2,
                          self.c + offs[k] + self.band / 2) for k in range(len(offs))]


@dataclass
class _Plan:
    width: float
    height: float
    lines: list[_HallLine]
    extra_halls: list[tuple[Rect, str]]  # stubs and alcoves
    rooms: list[Rect]
    large: list[int]                     # indices into rooms
    start_line: int = -1                 # index of the line the start is on (-1: longest)
    start_at: float | None = None        # fraction along it


def _bsp(rng, rect: Rect, lo: float, hi_x: float, hi_y: float, out: list[Rect]) -> None:
    """Cut a rectangle into rooms no larger than hi_x by hi_y and no side below lo."""
    x0, y0, x1, y1 = rect
    w, h = x1 - x0, y1 - y0
    split_x = w > hi_x and w >= 2 * lo
    split_y = h > hi_y and h >= 2 * lo
    if split_x and split_y:
        split_x = w / hi_x >= h / hi_y
        split_y = not split_x
    if split_x:
        cut = _r(x0 + np.clip(w * rng.uniform(0.3, 0.7), lo, w - lo))
        _bsp(rng, (x0, y0, cut, y1), lo, hi_x, hi_y, out)
        _bsp(rng, (cut, y0, x1, y1), lo, hi_x, hi_y, out)
    elif split_y:
        cut = _r(y0 + np.clip(h * rng.uniform(0.3, 0.7), lo, h - lo))
        _bsp(rng, (x0, y0, x1, cut), lo, hi_x, hi_y, out)
        _bsp(rng, (x0, cut, x1, y1), lo, hi_x, hi_y, out)
    else:
        out.append(tuple(_r(v) for v in rect))  # type: ignore[arg-type]


def _plan_office(rng, width: float, height: float, opt: OfficeOptions) -> _Plan:
    t, m = opt.wall_m, opt.outer_wall_m / 2
    small = min(width, height)
    pd = opt.perimeter_depth_m or (min(5.0, 0.2 * small), min(8.0, 0.25 * small))

    def band() -> tuple[float, float]:
        clear = rng.uniform(*opt.hall_width_m)
        return clear + t, clear

    dB, dT, dL, dR = rng.uniform(*pd, size=4)
    (bB, cB), (bT, cT), (bL, cL), (bR, cR) = band(), band(), band(), band()
    yB, yT = _r(m + dB + bB / 2), _r(height - m - dT - bT / 2)
    xL, xR = _r(m + dL + bL / 2), _r(width - m - dR - bR / 2)
    if xR - xL < 8 or yT - yB < 6:
        raise ValueError(f"a {width:g} m x {height:g} m floor is too small for a ring hallway")
    ring_b = _HallLine("h", yB, bB, "", clear=cB)
    ring_t = _HallLine("h", yT, bT, "", clear=cT)
    ring_l = _HallLine("v", xL, bL, "", clear=cL)
    ring_r = _HallLine("v", xR, bR, "", clear=cR)

    if opt.cross_halls is not None:
        nv, nh = opt.cross_halls
    else:
        nv = max(0, round((xR - xL) / 32) - 1)
        nh = max(0, round((yT - yB) / 30) - 1)
    cols = [xL] + [_r(xL + (k + 1) * (xR - xL) / (nv + 1) + rng.uniform(-3, 3)) for k in range(nv)] + [xR]
    vcross = []
    for k in range(nv):
        b, clear = band()
        vcross.append(_HallLine("v", cols[k + 1], b, "", clear=clear))
    vlines = [ring_l] + vcross + [ring_r]
    hcross, spans = [], []
    for k in range(nh):
        b, clear = band()
        y = _r(yB + (k + 1) * (yT - yB) / (nh + 1) + rng.uniform(-3, 3))
        a, e = 0, nv + 1
        if nv >= 1 and rng.random() < 0.5:  # some cross hallways stop at a cross hallway: a T
            if rng.random() < 0.5:
                a = 1
            else:
                e = nv
        hcross.append(_HallLine("h", y, b, "", clear=clear))
        spans.append((a, e))
    lines = [ring_b, ring_t, ring_l, ring_r] + vcross + hcross
    for k, line in enumerate(lines):
        line.name = f"hall-{k + 1}"

    # Where lines cross or meet: a jog, stub, alcove or post stays clear of those.
    for v in vlines:
        ring_b.crossings.append((v.c, v.band / 2))
        ring_t.crossings.append((v.c, v.band / 2))
        v.crossings += [(yB, bB / 2), (yT, bT / 2)]
    for h, (a, e) in zip(hcross, spans):
        for k in range(a, e + 1):
            h.crossings.append((vlines[k].c, vlines[k].band / 2))
            vlines[k].crossings.append((h.c, h.band / 2))
    for line in lines:
        cs = sorted(line.crossings)
        line.reserved = [(c - hw - 2.5, c + hw + 2.5) for c, hw in cs]
        line.lo, line.hi = cs[0][0], cs[-1][0]  # centre extent until jogs are known

    # Jogs: the rest of the band steps sideways by 0.3-1 m (III-A: "minor jogs").
    total_len = sum(line.hi - line.lo for line in lines)
    n_jogs = opt.jogs if opt.jogs is not None else max(1, round(total_len / 90))
    weights = np.array([line.hi - line.lo for line in lines])
    for _ in range(n_jogs):
        for _try in range(40):
            line = lines[rng.choice(len(lines), p=weights / weights.sum())]
            if len(line.jogs) >= 2:
                continue
            s = _r(rng.uniform(line.lo, line.hi))
            if not line.free(s - 3.0, s + 3.0):
                continue
            prev = line.offset_at(s)
            later = [jo for js, jo in line.jogs if js > s]
            lim = line.band / 2 - 0.3
            o = prev + rng.choice([-1, 1]) * rng.uniform(*opt.jog_m)
            if abs(o) > lim:
                o = prev - math.copysign(abs(o - prev), o - prev)
            if abs(o) > lim or (later and not opt.jog_m[0] <= abs(later[0] - o) <= opt.jog_m[1]):
                continue
            line.jogs = sorted(line.jogs + [(s, _r(o))])
            line.reserved.append((s - 3.0, s + 3.0))
            break

    # Along-extents: a band reaches into the band it meets (its shifted centre or outer edge).
    ring_b.lo, ring_b.hi = xL + ring_l.offset_at(yB) - bL / 2, xR + ring_r.offset_at(yB) + bR / 2
    ring_t.lo, ring_t.hi = xL + ring_l.offset_at(yT) - bL / 2, xR + ring_r.offset_at(yT) + bR / 2
    ring_l.lo, ring_l.hi = yB + ring_b.offset_at(xL) - bB / 2, yT + ring_t.offset_at(xL) + bT / 2
    ring_r.lo, ring_r.hi = yB + ring_b.offset_at(xR) - bB / 2, yT + ring_t.offset_at(xR) + bT / 2
    for v in vcross:
        v.lo, v.hi = yB + ring_b.offset_at(v.c), yT + ring_t.offset_at(v.c)
    for h, (a, e) in zip(hcross, spans):
        h.lo, h.hi = cols[a] + vlines[a].offset_at(h.c), cols[e] + vlines[e].offset_at(h.c)
    for line in lines:
        line.lo, line.hi = _r(line.lo), _r(line.hi)

    # Rooms: perimeter strips between the outer wall and the ring, then the blocks.
    rooms: list[Rect] = []
    sx = opt.strip_room_m
    _bsp(rng, (m, m, width - m, yB), sx[0], sx[1], 1e9, rooms)
    _bsp(rng, (m, yT, width - m, height - m), sx[0], sx[1], 1e9, rooms)
    _bsp(rng, (m, yB, xL, yT), sx[0], 1e9, sx[1], rooms)
    _bsp(rng, (xR, yB, width - m, yT), sx[0], 1e9, sx[1], rooms)
    blocks = []  # (rect, {side: line})
    for k in range(nv + 1):
        rows = [(yB, ring_b)] + [(h.c, h) for h, (a, e) in zip(hcross, spans) if a <= k < e] + [(yT, ring_t)]
        rows.sort(key=lambda r: r[0])
        for q in range(len(rows) - 1):
            blocks.append(((cols[k], rows[q][0], cols[k + 1], rows[q + 1][0]),
                           {"left": vlines[k], "right": vlines[k + 1],
                            "bottom": rows[q][1], "top": rows[q + 1][1]}))
    order = rng.permutation(len(blocks))
    lo_l, hi_l = opt.large_room_m
    fits_large = [i for i in order if min(blocks[i][0][2] - blocks[i][0][0],
                                          blocks[i][0][3] - blocks[i][0][1]) >= hi_l]
    n_large = opt.large_rooms if opt.large_rooms is not None else min(3, len(fits_large) // 2 + 1)
    large_blocks = set(fits_large[:n_large])
    large: list[int] = []
    lo_s, hi_s = opt.room_side_m
    for i, (rect, _) in enumerate(blocks):
        x0, y0, x1, y1 = rect
        if i in large_blocks:
            a = rng.uniform(lo_l, hi_l)
            b = rng.uniform(lo_l, hi_l)
            a = x1 - x0 if x1 - x0 - a < 2 * lo_s else a
            b = y1 - y0 if y1 - y0 - b < 2 * lo_s else b
            left, low = rng.random() < 0.5, rng.random() < 0.5
            lx0, lx1 = (x0, x0 + a) if left else (x1 - a, x1)
            ly0, ly1 = (y0, y0 + b) if low else (y1 - b, y1)
            large.append(len(rooms))
            rooms.append((_r(lx0), _r(ly0), _r(lx1), _r(ly1)))
            rest = [(lx1, y0, x1, y1) if left else (x0, y0, lx0, y1),
                    (lx0, ly1, lx1, y1) if low else (lx0, y0, lx1, ly0)]
            for rr in rest:
                if rr[2] - rr[0] > 1e-6 and rr[3] - rr[1] > 1e-6:
                    _bsp(rng, tuple(_r(v) for v in rr), lo_s, hi_s, hi_s, rooms)
        else:
            _bsp(rng, rect, lo_s, hi_s, hi_s, rooms)

    # Dead-end stubs: a short hallway from a block's side into the block, rooms along it.
    extra: list[tuple[Rect, str]] = []
    stub_blocks = [i for i in order if i not in large_blocks]
    n_stubs = opt.stubs if opt.stubs is not None else min(3, len(blocks) // 2)
    made = 0
    for i in stub_blocks:
        if made >= n_stubs:
            break
        rect, sides = blocks[i]
        x0, y0, x1, y1 = rect
        for _try in range(20):
            side = str(rng.choice(["left", "right", "bottom", "top"]))
            line = sides[side]
            along = (x0, x1) if side in ("bottom", "top") else (y0, y1)
            depth = (y1 - y0) if side in ("bottom", "top") else (x1 - x0)
            sb = rng.uniform(*opt.stub_width_m) + t
            top = min(12.0, depth - 9.0)
            if top < 5.0 or along[1] - along[0] < 12:
                break
            p = rng.uniform(along[0] + 5, along[1] - 5)
            if not line.free(p - sb / 2 - 2, p + sb / 2 + 2) or abs(line.offset_at(p - 3) - line.offset_at(p + 3)) > 0:
                continue
            length = rng.uniform(5.0, top)
            c0 = line.c + line.offset_at(p)
            sign = 1 if side in ("bottom", "left") else -1
            c1 = c0 + sign * (line.band / 2 + length)
            a0, a1 = p - sb / 2, p + sb / 2
            lo_c, hi_c = min(c0, c1), max(c0, c1)
            r = (a0, lo_c, a1, hi_c) if line.orient == "h" else (lo_c, a0, hi_c, a1)
            extra.append((tuple(_r(v) for v in r), f"hall-{len(lines) + made + 1}"))  # type: ignore[arg-type]
            line.reserved.append((p - sb / 2 - 2, p + sb / 2 + 2))
            made += 1
            break

    # Alcoves: shallow recesses in hallway walls (III-A: "slight irregularities").
    n_alc = opt.alcoves if opt.alcoves is not None else round(total_len / 45)
    made = 0
    for _try in range(n_alc * 30):
        if made >= n_alc:
            break
        line = lines[rng.choice(len(lines), p=weights / weights.sum())]
        w = rng.uniform(1.0, 2.5)
        s = rng.uniform(line.lo + 2, line.hi - 2)
        a0, a1 = s - w / 2, s + w / 2
        if not line.free(a0 - 1, a1 + 1) or line.offset_at(a0 - 1) != line.offset_at(a1 + 1):
            continue
        d = rng.uniform(0.5, 1.0)
        side = rng.choice([-1, 1])
        edge = line.c + line.offset_at(s) + side * line.band / 2
        c0, c1 = sorted((edge, edge + side * d))
        r = line.rect(a0, a1, c0, c1)
        # The recess must cut into one room, well inside it.
        ax = (0, 2) if line.orient == "h" else (1, 3)
        px = (1, 3) if line.orient == "h" else (0, 2)
        host = [q for q in rooms if q[0] <= r[0] and r[2] <= q[2] and q[1] <= r[1] and r[3] <= q[3]
                and r[ax[0]] - q[ax[0]] >= 1.2 and q[ax[1]] - r[ax[1]] >= 1.2
                and q[px[1]] - q[px[0]] >= d + 3.5]
        if not host:
            continue
        extra.append((r, line.name))
        line.reserved.append((a0 - 1, a1 + 1))
        made += 1

    return _Plan(width, height, lines, extra, rooms, large)


# --------------------------------------------------------------------------------------------
# Painting the plan on the compressed grid


@dataclass
class _Grid:
    xs: np.ndarray
    ys: np.ndarray
    lab: np.ndarray  # (ny, nx) int64

    def index(self, rect: Rect) -> tuple[int, int, int, int]:
        x0, y0, x1, y1 = rect
        return (int(np.searchsorted(self.xs, _r(x0))), int(np.searchsorted(self.ys, _r(y0))),
                int(np.searchsorted(self.xs, _r(x1))), int(np.searchsorted(self.ys, _r(y1))))

    def cell_areas(self) -> np.ndarray:
        return np.outer(np.diff(self.ys), np.diff(self.xs))


def _clip(rect: Rect, W: float, H: float, m: float) -> Rect:
    return (_r(max(rect[0], m)), _r(max(rect[1], m)), _r(min(rect[2], W - m)), _r(min(rect[3], H - m)))


def _paint(plan: _Plan, m: float) -> tuple[_Grid, list[tuple[Rect, str]]]:
    W, H = plan.width, plan.height
    halls = [(_clip(r, W, H, m), line.name) for line in plan.lines for r in line.pieces()]
    halls += [(_clip(r, W, H, m), n) for r, n in plan.extra_halls]
    rooms = [_clip(r, W, H, m) for r in plan.rooms]
    xs = {_r(m), _r(W - m)}
    ys = {_r(m), _r(H - m)}
    for r in rooms + [h for h, _ in halls]:
        xs.update((r[0], r[2]))
        ys.update((r[1], r[3]))
    g = _Grid(np.array(sorted(xs)), np.array(sorted(ys)), None)  # type: ignore[arg-type]
    g.lab = np.zeros((len(g.ys) - 1, len(g.xs) - 1), dtype=np.int64)
    for k, r in enumerate(rooms):
        i0, j0, i1, j1 = g.index(r)
        g.lab[j0:j1, i0:i1] = k + 1
    names = sorted({n for _, n in halls}, key=lambda n: int(n.split("-")[1]))
    hid = {n: HALL0 + k for k, n in enumerate(names)}
    for r, n in halls:
        i0, j0, i1, j1 = g.index(r)
        g.lab[j0:j1, i0:i1] = hid[n]
    return g, halls


def _decompose(mask: np.ndarray, g: _Grid) -> list[Rect]:
    """Cover a cell mask with few rectangles: grow right, then up, from each free corner."""
    out = []
    todo = mask.copy()
    rows, cols = np.nonzero(todo)
    for j, i in zip(rows, cols):
        if not todo[j, i]:
            continue
        i1 = i
        while i1 < todo.shape[1] and todo[j, i1]:
            i1 += 1
        j1 = j + 1
        while j1 < todo.shape[0] and todo[j1, i:i1].all():
            j1 += 1
        todo[j:j1, i:i1] = False
        out.append((float(g.xs[i]), float(g.ys[j]), float(g.xs[i1]), float(g.ys[j1])))
    return out


def _run_lengths(lab: np.ndarray, widths: np.ndarray, axis: int) -> np.ndarray:
    """For each cell, the length in metres of the run of equal labels through it along `axis`."""
    a = lab if axis == 1 else lab.T
    out = np.empty(a.shape)
    for j in range(a.shape[0]):
        row = a[j]
        starts = np.r_[0, np.flatnonzero(np.diff(row)) + 1]
        ends = np.r_[starts[1:], row.size]
        cum = np.r_[0.0, np.cumsum(widths)]
        lengths = cum[ends] - cum[starts]
        out[j] = np.repeat(lengths, ends - starts)
    return out if axis == 1 else out.T


def _tidy_rooms(g: _Grid, large_ids: set[int]) -> set[int]:
    """Split rooms cut apart by hallways; fold slivers into a neighbour (or make them solid).

    Returns the labels of the large rooms after tidying.
    """
    lab = g.lab
    # A jog or stub can leave a room with a strip narrower than a metre along a hallway: a
    # door onto it would lead nowhere, so the strip becomes solid (a chase in the wall).
    is_room = (lab > 0) & (lab < HALL0)
    thin = is_room & ((_run_lengths(lab, np.diff(g.xs), axis=1) < 1.0) |
                      (_run_lengths(lab, np.diff(g.ys), axis=0) < 1.0))
    lab[thin] = 0
    nxt = int(lab[(lab > 0) & (lab < HALL0)].max(initial=0)) + 1
    large = set()
    for rid in np.unique(lab[(lab > 0) & (lab < HALL0)]):
        comps, n = ndimage.label(lab == rid)
        for k in range(1, n + 1):
            new = int(rid) if k == 1 else nxt
            if k > 1:
                nxt += 1
                lab[comps == k] = new
            if int(rid) in large_ids:
                large.add(new)
    area = g.cell_areas()
    for rid in np.unique(lab[(lab > 0) & (lab < HALL0)]):
        mask = lab == rid
        rects = _decompose(mask, g)
        best = max(rects, key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
        if min(best[2] - best[0], best[3] - best[1]) >= 2.0 and area[mask].sum() >= 5.0:
            continue
        # A sliver: join the room it shares the longest boundary with.
        grown = ndimage.binary_dilation(mask) & ~mask
        nb = lab[grown]
        nb = nb[(nb > 0) & (nb < HALL0)]
        if nb.size:
            vals, counts = np.unique(nb, return_counts=True)
            lab[mask] = vals[np.argmax(counts)]
        else:
            lab[mask] = 0
        large.discard(int(rid))
    return {r for r in large if (lab == r).any()}


# --------------------------------------------------------------------------------------------
# Boundaries, doors and walls


@dataclass
class _Edges:
    vwall: np.ndarray   # (ny, nx+1): wall on vertical line i across row j
    vpair: np.ndarray   # (ny, nx+1, 2): labels left, right
    hwall: np.ndarray   # (ny+1, nx)
    hpair: np.ndarray   # (ny+1, nx, 2): labels below, above


def _edges(g: _Grid) -> _Edges:
    lp = np.pad(g.lab, ((0, 0), (1, 1)), constant_values=OUT)
    left, right = lp[:, :-1], lp[:, 1:]
    vwall = (left != right) & ~((left >= HALL0) & (right >= HALL0))
    lp = np.pad(g.lab, ((1, 1), (0, 0)), constant_values=OUT)
    below, above = lp[:-1, :], lp[1:, :]
    hwall = (below != above) & ~((below >= HALL0) & (above >= HALL0))
    return _Edges(vwall, np.stack([left, right], -1), hwall, np.stack([below, above], -1))


@dataclass(frozen=True)
class _Run:
    """A stretch of one wall line between the same two spaces: where a door may go."""

    orient: str   # "v": the line is x = c; "h": y = c
    line: int
    c: float
    lo: float
    hi: float
    a: int
    b: int


@dataclass(frozen=True)
class _Door:
    orient: str
    line: int
    c: float
    g0: float
    g1: float
    a: int
    b: int

    @property
    def centre(self) -> tuple[float, float]:
        mid = (self.g0 + self.g1) / 2
        return (self.c, mid) if self.orient == "v" else (mid, self.c)

    def rect(self, depth: float) -> Rect:
        if self.orient == "v":
            return (self.c - depth / 2, self.g0, self.c + depth / 2, self.g1)
        return (self.g0, self.c - depth / 2, self.g1, self.c + depth / 2)


def _runs(g: _Grid, e: _Edges) -> list[_Run]:
    runs = []
    for orient, wall, pair, coords, along in (("v", e.vwall, e.vpair, g.xs, g.ys),
                                              ("h", e.hwall.T, e.hpair.transpose(1, 0, 2), g.ys, g.xs)):
        for i in range(wall.shape[1]):
            col = wall[:, i]
            if not col.any():
                continue
            p = pair[:, i]
            ok = col & (p[:, 0] > 0) & (p[:, 1] > 0)
            j = 0
            n = len(col)
            while j < n:
                if not ok[j]:
                    j += 1
                    continue
                j1 = j
                while j1 + 1 < n and ok[j1 + 1] and (p[j1 + 1] == p[j]).all():
                    j1 += 1
                runs.append(_Run(orient, i, float(coords[i]), float(along[j]), float(along[j1 + 1]),
                                 int(p[j, 0]), int(p[j, 1])))
                j = j1 + 1
    return runs


def _jamb_margin(opt: OfficeOptions) -> float:
    """Door jambs stay this far from a corner: half the thickest wall plus a hand's width."""
    return opt.outer_wall_m / 2 + 0.2


def _door_on(rng, run: _Run, opt: OfficeOptions) -> _Door | None:
    wd = rng.uniform(*opt.door_width_m)
    jm = _jamb_margin(opt)
    if run.hi - run.lo < wd + 2 * jm:
        return None
    g0 = rng.uniform(run.lo + jm, run.hi - jm - wd)
    return _Door(run.orient, run.line, run.c, _r(g0), _r(g0 + wd), run.a, run.b)


def _choose_doors(rng, g: _Grid, runs: list[_Run], large: set[int], opt: OfficeOptions) -> list[_Door]:
    rooms = [int(r) for r in np.unique(g.lab[(g.lab > 0) & (g.lab < HALL0)])]
    by_room: dict[int, list[_Run]] = {r: [] for r in rooms}
    for run in runs:
        for s in (run.a, run.b):
            if 0 < s < HALL0:
                by_room[s].append(run)
    doors: list[_Door] = []
    used: set[_Run] = set()

    def add(run: _Run) -> bool:
        if run in used:
            return False
        d = _door_on(rng, run, opt)
        if d is None:
            return False
        doors.append(d)
        used.add(run)
        return True

    def pick(cands: list[_Run]) -> _Run | None:
        cands = [c for c in cands if c not in used and c.hi - c.lo >= opt.door_width_m[1] + 2 * _jamb_margin(opt)]
        if not cands:
            return None
        w = np.array([c.hi - c.lo for c in cands])
        return cands[rng.choice(len(cands), p=w / w.sum())]

    for r in rooms:
        hall_runs = [run for run in by_room[r] if max(run.a, run.b) >= HALL0]
        n = 2 if r in large else 1
        for _ in range(n):
            if hall_runs and rng.random() < opt.hall_door_p:
                run = pick(hall_runs)
                if run is not None:
                    add(run)
    for run in runs:
        if 0 < run.a < HALL0 and 0 < run.b < HALL0 and rng.random() < opt.room_door_p:
            if run.hi - run.lo >= opt.door_width_m[1] + 2 * _jamb_margin(opt):
                add(run)

    # Connect every room: grow the connected set from the hallways through doors.
    def connected() -> set[int]:
        adj: dict[int, set[int]] = {}
        for d in doors:
            a = HALL0 if d.a >= HALL0 else d.a
            b = HALL0 if d.b >= HALL0 else d.b
            adj.setdefault(a, set()).add(b)
            adj.setdefault(b, set()).add(a)
        seen, todo = {HALL0}, [HALL0]
        while todo:
            for nb in adj.get(todo.pop(), ()):
                if nb not in seen:
                    seen.add(nb)
                    todo.append(nb)
        return seen

    seen = connected()
    while True:
        progress = False
        for r in rooms:
            if r in seen:
                continue
            cands = [run for run in by_room[r]
                     if (max(run.a, run.b) >= HALL0) or (run.a in seen) or (run.b in seen)]
            run = pick(cands)
            if run is not None and add(run):
                seen = connected()
                progress = True
        if not progress:
            break
    for r in rooms:  # a room no door can reach becomes solid: a closet or service core
        if r not in seen:
            g.lab[g.lab == r] = 0
    return [d for d in doors if all(s >= HALL0 or s in seen for s in (d.a, d.b))]


def _solid_strips(g: _Grid, e: _Edges, doors: list[_Door], opt: OfficeOptions) -> list[Rect]:
    """Each wall as a thin solid rectangle; ends that meet another wall reach into it."""
    t_in, t_out = opt.wall_m, opt.outer_wall_m
    by_line: dict[tuple[str, int], list[tuple[float, float]]] = {}
    for d in doors:
        by_line.setdefault((d.orient, d.line), []).append((d.g0, d.g1))
    strips = []
    for orient in ("v", "h"):
        wall = e.vwall if orient == "v" else e.hwall.T       # (along cells, lines)
        perp = e.hwall if orient == "v" else e.vwall.T       # (along lines, perp cells)
        coords, along = (g.xs, g.ys) if orient == "v" else (g.ys, g.xs)
        nlines = wall.shape[1]
        for i in range(nlines):
            col = wall[:, i]
            if not col.any():
                continue
            t = t_out if i in (0, nlines - 1) else t_in
            c = float(coords[i])
            idx = np.flatnonzero(col)
            breaks = np.flatnonzero(np.diff(idx) > 1)
            starts = np.r_[idx[0], idx[breaks + 1]]
            ends = np.r_[idx[breaks], idx[-1]] + 1
            for j0, j1 in zip(starts, ends):
                def ext(j: int) -> float:
                    touch = (i - 1 >= 0 and perp[j, i - 1]) or (i < perp.shape[1] and perp[j, i])
                    if not touch:
                        return 0.0
                    return (t_out if j in (0, len(along) - 1) else t_in) / 2
                pieces = [(float(along[j0]), ext(j0))]
                for g0, g1 in sorted(by_line.get((orient, i), [])):
                    if along[j0] < g0 and g1 < along[j1]:
                        pieces += [(g0, 0.0), (g1, 0.0)]
                pieces.append((float(along[j1]), ext(j1)))
                for (a, ea), (b, eb) in zip(pieces[0::2], pieces[1::2]):
                    a0, a1 = a - ea, b + eb
                    strips.append((c - t / 2, a0, c + t / 2, a1) if orient == "v" else (a0, c - t / 2, a1, c + t / 2))
    return strips


def _faces(g: _Grid, strips: list[Rect], W: float, H: float) -> list[tuple[str, float, float, float]]:
    """Outline of the solid (wall strips and closets) as axis-aligned faces (orient, c, a, b)."""
    xs, ys = {0.0, _r(W)}, {0.0, _r(H)}
    strips = [tuple(_r(v) for v in (max(s[0], 0), max(s[1], 0), min(s[2], W), min(s[3], H))) for s in strips]
    for s in strips:
        xs.update((s[0], s[2]))
        ys.update((s[1], s[3]))
    xs.update(float(v) for v in g.xs)
    ys.update(float(v) for v in g.ys)
    X, Y = np.array(sorted(xs)), np.array(sorted(ys))
    solid = np.zeros((len(Y) - 1, len(X) - 1), dtype=bool)
    for s in strips:
        i0, i1 = np.searchsorted(X, [s[0], s[2]])
        j0, j1 = np.searchsorted(Y, [s[1], s[3]])
        solid[j0:j1, i0:i1] = True
    ix, iy = np.searchsorted(X, g.xs), np.searchsorted(Y, g.ys)
    for j, i in zip(*np.nonzero(g.lab == 0)):
        solid[iy[j]:iy[j + 1], ix[i]:ix[i + 1]] = True
    faces = []
    sp = np.pad(solid, 1).astype(np.int8)
    dv = sp[1:-1, 1:] - sp[1:-1, :-1]     # (ny, nx+1): vertical lines
    dh = (sp[1:, 1:-1] - sp[:-1, 1:-1]).T  # (nx, ny+1) -> per horizontal line as columns
    for orient, d, coords, along in (("v", dv, X, Y), ("h", dh, Y, X)):
        for i in range(d.shape[1]):
            col = d[:, i]
            nz = np.flatnonzero(col)
            if nz.size == 0:
                continue
            j = 0
            while j < nz.size:
                k = j
                while k + 1 < nz.size and nz[k + 1] == nz[k] + 1 and col[nz[k + 1]] == col[nz[j]]:
                    k += 1
                faces.append((orient, float(coords[i]), float(along[nz[j]]), float(along[nz[k] + 1])))
                j = k + 1
    return faces


def _face_segments(rng, faces, opt: OfficeOptions) -> np.ndarray:
    """Split faces into short pieces; interior joints get millimetre jitter, some faces a
    centimetre step. Face ends (corners) stay exact so the outline stays closed."""
    pmin, pmax = opt.piece_m
    rows = []
    for orient, c, a, b in faces:
        if not opt.irregular or b - a <= pmax:
            verts = [(a, 0.0), (b, 0.0)]
        else:
            cuts = [a]
            while b - cuts[-1] > pmax:
                # Short pieces are commoner than long ones, as in the CAD drawings floors come from.
                piece = rng.triangular(pmin, pmin + 0.1 * (pmax - pmin), pmax)
                cuts.append(cuts[-1] + min(piece, b - cuts[-1] - pmin))
            cuts.append(b)
            n = len(cuts) - 1
            base = np.zeros(n)
            if n >= 3 and b - a > 3.0 and rng.random() < opt.step_p:
                k1 = int(rng.integers(1, n - 1))
                k2 = int(rng.integers(k1 + 1, n))
                base[k1:k2] = rng.choice([-1, 1]) * rng.uniform(*opt.step_m)
            jit = np.clip(rng.normal(0, opt.jitter_m, size=2 * n), -2.5 * opt.jitter_m, 2.5 * opt.jitter_m)
            verts = [(a, 0.0)]
            for k in range(1, n):
                verts.append((cuts[k], base[k - 1] + jit[2 * k]))
                if base[k] != base[k - 1]:
                    verts.append((cuts[k], base[k] + jit[2 * k + 1]))
            verts.append((b, 0.0))
        for (s0, o0), (s1, o1) in zip(verts[:-1], verts[1:]):
            rows.append((c + o0, s0, c + o1, s1) if orient == "v" else (s0, c + o0, s1, c + o1))
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


# --------------------------------------------------------------------------------------------
# Posts, start, checks, targets


def _post(rng, x: float, y: float, size: float, round_: bool, opt: OfficeOptions) -> np.ndarray:
    """A pillar as a closed polygon: a square of side `size` or a round one of that diameter."""
    if round_:
        n = int(rng.integers(opt.round_sides[0], opt.round_sides[1] + 1))
        ang = rng.uniform(0, 2 * math.pi) + np.arange(n + 1) * 2 * math.pi / n
        px, py = x + size / 2 * np.cos(ang), y + size / 2 * np.sin(ang)
    else:
        h = size / 2
        px = np.array([x - h, x + h, x + h, x - h, x - h])
        py = np.array([y - h, y - h, y + h, y + h, y - h])
    return np.column_stack([px[:-1], py[:-1], px[1:], py[1:]])


def clearance_many(segments: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Exact distance from each point to the nearest wall segment, metres."""
    pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    seg = segments
    ax, ay = seg[:, 0], seg[:, 1]
    dx, dy = seg[:, 2] - ax, seg[:, 3] - ay
    l2 = np.where(dx * dx + dy * dy > 0, dx * dx + dy * dy, 1.0)
    out = np.empty(len(pts))
    for k in range(0, len(pts), 64):
        p = pts[k:k + 64]
        t = np.clip(((p[:, :1] - ax) * dx + (p[:, 1:] - ay) * dy) / l2, 0, 1)
        out[k:k + 64] = np.hypot(ax + t * dx - p[:, :1], ay + t * dy - p[:, 1:]).min(axis=1)
    return out


def _start_pose(rng, plan: _Plan) -> StartPose:
    """On the centreline of a long hallway, clear of crossings and jogs, facing along it."""
    if plan.start_line >= 0:
        line = plan.lines[plan.start_line]
    else:
        line = max(plan.lines, key=lambda ln: ln.hi - ln.lo)
    frac = plan.start_at
    for _ in range(200):
        f = frac if frac is not None else rng.uniform(0.15, 0.4)
        s = line.lo + f * (line.hi - line.lo)
        if frac is not None or line.free(s - 1.5, s + 1.5):
            break
    across = line.c + line.offset_at(s)
    toward_hi = s < (line.lo + line.hi) / 2
    s, across = round(s, 3), round(across, 3)  # as the native file keeps it
    if line.orient == "h":
        return StartPose(s, across, 0.0 if toward_hi else math.pi)
    return StartPose(across, s, math.pi / 2 if toward_hi else -math.pi / 2)


def _posts(rng, plan: _Plan, g: _Grid, walls: np.ndarray, doors: list[_Door], start: StartPose,
           large: set[int], n_hall: int, opt: OfficeOptions) -> list[np.ndarray]:
    tree = cKDTree(wall_samples(walls, 0.05))
    door_xy = np.array([d.centre for d in doors]).reshape(-1, 2)
    placed: list[tuple[float, float]] = []
    posts = []

    def far_from_things(x: float, y: float, door_gap: float) -> bool:
        if door_xy.size and np.hypot(door_xy[:, 0] - x, door_xy[:, 1] - y).min() < door_gap:
            return False
        if math.hypot(start.x - x, start.y - y) < 3.0:
            return False
        return all(math.hypot(px - x, py - y) >= 4.0 for px, py in placed)

    lines = [ln for ln in plan.lines if ln.clear >= 1.8]
    weights = np.array([ln.hi - ln.lo for ln in lines], dtype=float)
    made = 0
    for _try in range(n_hall * 40):
        if made >= n_hall or not lines:
            break
        line = lines[rng.choice(len(lines), p=weights / weights.sum())]
        s = rng.uniform(line.lo + 3, line.hi - 3)
        if not line.free(s - 1.8, s + 1.8) or line.offset_at(s - 2) != line.offset_at(s + 2):
            continue
        round_ = rng.random() < 0.6
        size = rng.uniform(0.3, 0.5)
        clear = line.clear
        if clear >= size + 2.0:  # both sides stay passable for the 0.8 m body
            across = rng.uniform(-0.1, 0.1)
        else:  # against one wall: the other side keeps at least 1.1 m
            gap = rng.uniform(0.15, 0.3)
            across = rng.choice([-1, 1]) * (clear / 2 - gap - size / 2)
            if clear - size - gap < 1.1:
                continue
        cc = line.c + line.offset_at(s) + across
        x, y = (s, cc) if line.orient == "h" else (cc, s)
        # A straight, regular stretch: the centreline keeps half the clear width to the walls.
        ss = np.linspace(s - 1.5, s + 1.5, 13)
        cl = np.full(13, line.c + line.offset_at(s))
        probe = np.column_stack([ss, cl] if line.orient == "h" else [cl, ss])
        d, _ = tree.query(probe)
        if d.min() < clear / 2 - 0.06 or d.max() > clear / 2 + 0.1:
            continue
        if not far_from_things(x, y, 1.8):
            continue
        posts.append(_post(rng, x, y, size, round_, opt))
        placed.append((x, y))
        line.reserved.append((s - 1.8, s + 1.8))
        made += 1

    # Columns in the large open rooms.
    for rid in sorted(large):
        rect = max(_decompose(g.lab == rid, g), key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
        sx, sy = rng.uniform(4.5, 6.0, size=2)
        w, h = rect[2] - rect[0], rect[3] - rect[1]
        nx, ny = int((w - 4.0) // sx) + 1, int((h - 4.0) // sy) + 1
        if nx < 1 or ny < 1:
            continue
        round_ = rng.random() < 0.5
        size = rng.uniform(0.4, 0.6)
        x0 = rect[0] + (w - (nx - 1) * sx) / 2
        y0 = rect[1] + (h - (ny - 1) * sy) / 2
        for a in range(nx):
            for b in range(ny):
                x, y = x0 + a * sx, y0 + b * sy
                if tree.query([x, y])[0] < 1.8 + size or not far_from_things(x, y, 2.5):
                    continue
                posts.append(_post(rng, x, y, size, round_, opt))
                placed.append((x, y))
    return posts


def _targets(rng, world: World, reach: BodySpace, room_rects: list[list[Rect]], hall_rects: list[Rect],
             n_lists: int, n_per: int, opt: OfficeOptions) -> dict[str, list[tuple[float, float]]]:
    out = {}
    cm = opt.target_clearance_m
    for k in range(n_lists):
        pts: list[tuple[float, float]] = []
        for _try in range(n_per * 200):
            if len(pts) >= n_per:
                break
            if room_rects and (not hall_rects or rng.random() < opt.room_target_share):
                rects = room_rects[rng.integers(len(room_rects))]
            else:
                rects = hall_rects
            areas = np.array([(r[2] - r[0]) * (r[3] - r[1]) for r in rects])
            r = rects[rng.choice(len(rects), p=areas / areas.sum())]
            if r[2] - r[0] < 2 * cm + 0.1 or r[3] - r[1] < 2 * cm + 0.1:
                continue
            x = rng.uniform(r[0] + cm, r[2] - cm)
            y = rng.uniform(r[1] + cm, r[3] - cm)
            if math.hypot(x - world.start.x, y - world.start.y) < 2.0 or not reach.at(x, y):
                continue
            if any(math.hypot(x - px, y - py) < 1.0 for px, py in pts):
                continue
            if clearance_many(world.segments, [(x, y)])[0] < cm + 0.005:  # the mm rounding on save
                continue
            pts.append((_r(round(x, 3)), _r(round(y, 3))))
        out[f"task-{k + 1}"] = pts
    return out


def _realise(rng, plan: _Plan, opt: OfficeOptions, name: str, source: str,
             n_hall_posts: int, n_lists: int, n_per: int) -> World | None:
    """Plan -> walls, doors, posts, start, targets and truth; None if the floor cannot be fixed."""
    m = opt.outer_wall_m / 2
    W, H = plan.width, plan.height
    g, halls = _paint(plan, m)
    large_ids = {k + 1 for k in plan.large}
    large = _tidy_rooms(g, large_ids)
    runs = _runs(g, _edges(g))
    doors = _choose_doors(rng, g, runs, large, opt)
    start = _start_pose(rng, plan)
    for _fix in range(4):
        e = _edges(g)
        faces = _faces(g, _solid_strips(g, e, doors, opt), W, H)
        walls = _face_segments(rng, faces, opt)
        posts = _posts(rng, plan, g, walls, doors, start, large, n_hall_posts, opt)
        # Millimetres, as the native file keeps them, so the checked floor is the saved one.
        segs = clean_segments(np.round(np.vstack([walls] + posts), 3))
        world = World(name, segs, start, (0.0, 0.0, float(W), float(H)), source=source)
        if leaks(world, opt.check_resolution_m):
            return None
        reach = body_space(world, opt.body_radius_m)
        if not reach.mask.any():
            return None
        rooms = [int(r) for r in np.unique(g.lab[(g.lab > 0) & (g.lab < HALL0)])]
        rects = {r: _decompose(g.lab == r, g) for r in rooms}
        bad = []
        for r in rooms:
            best = max(rects[r], key=lambda q: (q[2] - q[0]) * (q[3] - q[1]))
            if not reach.near((best[0] + best[2]) / 2, (best[1] + best[3]) / 2, 1.0):
                bad.append(r)
        if not bad:
            break
        used = {(d.orient, d.line, d.a, d.b) for d in doors}
        added = False
        for r in bad:  # another door to a space the body does reach
            cands = [run for run in runs if r in (run.a, run.b) and (run.orient, run.line, run.a, run.b) not in used
                     and ((other := run.b if run.a == r else run.a) >= HALL0 or (other in rects and other not in bad))]
            cands.sort(key=lambda q: q.lo - q.hi)
            for run in cands:
                d = _door_on(rng, run, opt)
                if d is not None:
                    doors.append(d)
                    added = True
                    break
        if not added:
            return None
    else:
        return None

    room_ids = sorted(rects)
    room_names = {r: f"room-{k + 1}" for k, r in enumerate(room_ids)}
    hall_rects = [r for r, _ in halls]
    targets = _targets(rng, world, reach, [rects[r] for r in room_ids], hall_rects, n_lists, n_per, opt)
    areas = [Area("hallway", r, n) for r, n in halls]
    areas += [Area("room", q, room_names[r]) for r in room_ids for q in rects[r]]
    depth = max(0.3, opt.wall_m)
    areas += [Area("doorway", tuple(_r(v) for v in d.rect(depth)), f"door-{k + 1}")  # type: ignore[arg-type]
              for k, d in enumerate(sorted(doors, key=lambda d: (d.centre[1], d.centre[0])))]
    return World(name, segs, start, world.bounds, targets, tuple(areas), source=source)


def _options(options: dict) -> OfficeOptions:
    known = {f.name for f in dataclasses.fields(OfficeOptions)}
    unknown = sorted(set(options) - known)
    if unknown:
        raise TypeError(f"unknown office option(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})")
    opt = OfficeOptions(**options)
    if opt.piece_m[1] < 2 * opt.piece_m[0]:
        raise ValueError(f"piece_m {opt.piece_m}: the longest piece must be at least twice the shortest")
    return opt


def _describe(kind: str, seed: int, **kw) -> str:
    args = ", ".join([str(seed)] + [f"{k}={v!r}" for k, v in kw.items()])
    return f"worlds.generator.{kind}({args})"


def generate_office(seed: int, width_m: float = 110.0, height_m: float = 70.0, name: str | None = None,
                    **options) -> World:
    """A seeded office floor (see the module docstring); options are `OfficeOptions` fields."""
    opt = _options(options)
    rng = np.random.default_rng(seed)
    area = width_m * height_m
    n_lists = opt.target_lists if opt.target_lists is not None else (5 if area >= 3000 else 3)
    n_per = opt.targets_per_list if opt.targets_per_list is not None else int(np.clip(round(40 * area / 7700), 6, 40))
    source = _describe("generate_office", seed, width_m=width_m, height_m=height_m, **options)
    for _attempt in range(8):
        plan = _plan_office(rng, width_m, height_m, opt)
        total = sum(ln.hi - ln.lo for ln in plan.lines)
        n_posts = opt.hall_posts if opt.hall_posts is not None else max(1, round(total / 40))
        world = _realise(rng, plan, opt, name or f"office-{seed}", source, n_posts, n_lists, n_per)
        if world is not None:
            return world
    raise RuntimeError(f"could not draw a connected floor for seed {seed} in 8 attempts")


def _box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """A closed rectangle of wall segments."""
    xs, ys = [x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0]
    return np.array([[xs[k], ys[k], xs[k + 1], ys[k + 1]] for k in range(4)], dtype=np.float64)


def _meets(r: Rect, others: list[Rect], gap: float) -> bool:
    return any(r[0] < o[2] + gap and o[0] < r[2] + gap and r[1] < o[3] + gap and o[1] < r[3] + gap for o in others)


def generate_open_plan(seed: int, width_m: float = 60.0, height_m: float = 40.0, name: str | None = None,
                       hall_m: tuple[float, float] = (3.0, 4.0), pillar_spacing_m: tuple[float, float] = (6.0, 8.0),
                       partitions: int = 6, desks: int = 10) -> World:
    """A seeded open-plan floor: few walls, wide halls around rows of pillars, an atrium, open
    office areas.

    The atrium is a walled-off void (a balustrade the body cannot pass) near the middle. The
    main circulation is a ring hall around it and two wide halls from the ring to the outer
    walls; its rectangles are the floor's `hallway` truth, scored like a hallway floor's. A
    grid of square pillars stands everywhere else; the open office areas between them hold a
    few short partitions and desk blocks, at least 1.2 m from each other and from the halls.
    """
    rng = np.random.default_rng(seed)
    source = _describe("generate_open_plan", seed, width_m=width_m, height_m=height_m, hall_m=hall_m,
                       pillar_spacing_m=pillar_spacing_m, partitions=partitions, desks=desks)
    W, H = float(width_m), float(height_m)
    for _attempt in range(8):
        hall = _r(rng.uniform(*hall_m))
        aw, ah = _r(rng.uniform(0.2, 0.3) * W), _r(rng.uniform(0.2, 0.3) * H)
        ax0 = _r(rng.uniform(0.35, 0.45) * W - aw / 2 + 0.1 * W)
        ay0 = _r(rng.uniform(0.4, 0.5) * H - ah / 2 + 0.05 * H)
        atrium = (ax0, ay0, _r(ax0 + aw), _r(ay0 + ah))
        cy = _r((atrium[1] + atrium[3]) / 2)
        ring = [("ring-south", (atrium[0] - hall, atrium[1] - hall, atrium[2] + hall, atrium[1])),
                ("ring-north", (atrium[0] - hall, atrium[3], atrium[2] + hall, atrium[3] + hall)),
                ("ring-west", (atrium[0] - hall, atrium[1], atrium[0], atrium[3])),
                ("ring-east", (atrium[2], atrium[1], atrium[2] + hall, atrium[3])),
                ("hall-west", (0.0, cy - hall / 2, atrium[0] - hall, cy + hall / 2)),
                ("hall-east", (atrium[2] + hall, cy - hall / 2, W, cy + hall / 2))]
        halls = [(n, tuple(_r(v) for v in r)) for n, r in ring]
        keep_out = [r for _, r in halls] + [atrium]
        pieces = [_box(0.0, 0.0, W, H), _box(*atrium)]
        placed: list[Rect] = []
        spacing = rng.uniform(*pillar_spacing_m)
        for x in np.arange(spacing / 2 + rng.uniform(0, spacing / 2), W - 1.0, spacing):
            for y in np.arange(spacing / 2 + rng.uniform(0, spacing / 2), H - 1.0, spacing):
                p = (x - 0.3, y - 0.3, x + 0.3, y + 0.3)
                if min(x, y, W - x, H - y) < 1.5 or _meets(p, keep_out, 0.6):
                    continue
                pieces.append(_box(*(_r(v) for v in p)))
                placed.append(p)
        for k in range(partitions + desks):
            for _try in range(50):
                if k < partitions:  # a partition: a thin wall 2-4 m long
                    length = rng.uniform(2.0, 4.0)
                    w, h = (length, 0.1) if rng.random() < 0.5 else (0.1, length)
                else:  # a block of desks
                    w, h = rng.uniform(1.2, 3.2), rng.uniform(1.2, 2.4)
                x, y = rng.uniform(1.5, W - 1.5 - w), rng.uniform(1.5, H - 1.5 - h)
                r = (x, y, x + w, y + h)
                if _meets(r, keep_out, 1.0) or _meets(r, placed, 1.2):
                    continue
                pieces.append(_box(*(_r(v) for v in r)))
                placed.append(r)
                break
        segs = clean_segments(np.round(np.vstack(pieces), 3))
        start = StartPose(_r(round((atrium[0] + atrium[2]) / 2, 3)), _r(round(atrium[1] - hall / 2, 3)), 0.0)
        world = World(name or f"open-plan-{seed}", segs, start, (0.0, 0.0, W, H), source=source)
        if leaks(world, 0.1):
            continue
        reach = body_space(world, 0.4)
        opt = _options({})
        offices = [r for r in [(0.0, 0.0, W, cy - hall / 2), (0.0, cy + hall / 2, W, H)]]
        targets = _targets(rng, world, reach, [], [r for _, r in halls] + offices, 3, 20, opt)
        areas = tuple(Area("hallway", r, n) for n, r in halls)
        return World(world.name, segs, start, world.bounds, targets, areas, source=source)
    raise RuntimeError(f"could not draw an open-plan floor for seed {seed} in 8 attempts")


def generate_corridor(seed: int = 0, length_m: float = 30.0, width_m: float = 2.4, rooms: int = 4,
                      name: str = "corridor") -> World:
    """One straight hallway along the bottom wall with a row of rooms off it, whole walls."""
    opt = _options({"irregular": False, "room_door_p": 0.0, "hall_door_p": 1.0})
    rng = np.random.default_rng(seed)
    m, t = opt.outer_wall_m / 2, opt.wall_m
    band = width_m + (opt.outer_wall_m + t) / 2
    H = _r(band + 2 * m + 5.0)
    line = _HallLine("h", _r(m + band / 2), band, "hall-1", lo=m, hi=_r(length_m - m), clear=width_m)
    edges = np.linspace(m, length_m - m, rooms + 1)
    room_rects = [(_r(edges[k]), line.c, _r(edges[k + 1]), _r(H - m)) for k in range(rooms)]
    plan = _Plan(length_m, H, [line], [], room_rects, [], start_line=0, start_at=0.1)
    world = _realise(rng, plan, opt, name, _describe("generate_corridor", seed), 0, 1, 6)
    assert world is not None
    return world


def generate_t_junction(seed: int = 0, bar_m: float = 30.0, stem_m: float = 15.0, width_m: float = 2.4,
                        name: str = "t-junction") -> World:
    """A T of two hallways: a bar along the top wall and a dead-end stem from its middle."""
    opt = _options({"irregular": False})
    rng = np.random.default_rng(seed)
    m, t = opt.outer_wall_m / 2, opt.wall_m
    band_bar = width_m + (opt.outer_wall_m + t) / 2
    H = _r(stem_m + band_bar + 2 * m)
    bar = _HallLine("h", _r(H - m - band_bar / 2), band_bar, "hall-1", lo=m, hi=_r(bar_m - m), clear=width_m)
    stem = _HallLine("v", _r(bar_m / 2), width_m + t, "hall-2", lo=m, hi=bar.c, clear=width_m)
    plan = _Plan(bar_m, H, [bar, stem], [], [], [], start_line=1, start_at=0.15)
    world = _realise(rng, plan, opt, name, _describe("generate_t_junction", seed), 0, 1, 4)
    assert world is not None
    return world


def truth_grid(world: World, cell_m: float = 1.0) -> tuple[np.ndarray, tuple[float, float]]:
    """Ground-truth labels on cells (rows = y, cols = x): 0 none, 1 hallway, 2 room, 3 doorway.

    A cell takes the kind of the area covering its centre; doorway beats hallway beats room.
    Returns the labels and the origin (x, y) of cell (0, 0)'s corner.
    """
    xmin, ymin, xmax, ymax = world.bounds
    nx = max(1, int(math.ceil((xmax - xmin) / cell_m - 1e-9)))
    ny = max(1, int(math.ceil((ymax - ymin) / cell_m - 1e-9)))
    cx = cell_centre(xmin, np.arange(nx), cell_m)
    cy = cell_centre(ymin, np.arange(ny), cell_m)
    labels = np.zeros((ny, nx), dtype=np.int8)
    for kind, value in (("room", TRUTH_ROOM), ("hallway", TRUTH_HALLWAY), ("doorway", TRUTH_DOORWAY)):
        for a in world.areas:
            if a.kind != kind:
                continue
            x0, y0, x1, y1 = a.rect
            i0, i1 = np.searchsorted(cx, x0, "left"), np.searchsorted(cx, x1, "right")
            j0, j1 = np.searchsorted(cy, y0, "left"), np.searchsorted(cy, y1, "right")
            labels[j0:j1, i0:i1] = value
    return labels, (xmin, ymin)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m worlds.generator",
                                 description="Write a seeded floor (office, open-plan, corridor or T-junction) as a native world YAML file.")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--width", type=float, default=None, help="metres (office: 110, open-plan: 60)")
    ap.add_argument("--height", type=float, default=None, help="metres (office: 70, open-plan: 40)")
    ap.add_argument("--name", default=None)
    ap.add_argument("--kind", choices=("office", "open-plan", "corridor", "t-junction"), default="office")
    ap.add_argument("--out", required=True, help="the .yaml file to write")
    args = ap.parse_args(argv)
    from .native import save_native
    if args.kind == "office":
        world = generate_office(args.seed, args.width or 110.0, args.height or 70.0, name=args.name)
    elif args.kind == "open-plan":
        world = generate_open_plan(args.seed, args.width or 60.0, args.height or 40.0, name=args.name)
    elif args.kind == "corridor":
        world = generate_corridor(args.seed, name=args.name or "corridor")
    else:
        world = generate_t_junction(args.seed, name=args.name or "t-junction")
    save_native(world, args.out)
    kinds = {k: sum(a.kind == k for a in world.areas) for k in ("hallway", "room", "doorway")}
    print(f"{args.out}: {world.name}, {world.width_m:g} m x {world.height_m:g} m, {len(world.segments)} segments, "
          f"{kinds['hallway']} hallway / {kinds['room']} room / {kinds['doorway']} doorway areas, "
          f"targets {', '.join(f'{k}: {len(v)}' for k, v in world.targets.items())}")


if __name__ == "__main__":
    main()
