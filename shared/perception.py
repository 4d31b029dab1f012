"""What a single view says about the space around the robot (robot frame, REP-103).

Small vectorised kernels every service shares: the scan's hit points, and how far the robot's
disc could travel in a direction before touching anything the view saw. Beams that returned
nothing (range_max) are free out to range_max, not obstacles.

A real laser's ranges are noisy, and a few beams are wrong outright (a spurious short reading,
a dropout). So the points are read through `robust_ranges`: the median of each beam and its
`MEDIAN_HALF` neighbours each side, which no single wrong beam (nor two) moves, chosen by a
robust estimate of this view's range noise from how far the beams lie from that median. An
exact scan (noise 0) keeps its own ranges, but for a beam more than `OUTLIER_M` shorter than
its neighbours' median (a lone spurious reading) or one with no return where they returned (a
lone dropout); a noisy one is read as its medians. And a point behind the body's centre never
stops a forward move: moving forward takes the body away from it. (With exact ranges no such
point lies inside the body; with noise, a wall the body touches does, and counting it would
freeze every move away from that wall.)
"""

from __future__ import annotations

import numpy as np

from .messages import View


_LAST: dict[bool, tuple] = {}  # hits_only -> (ranges, angle_min, angle_increment, points): the view asked last
_ROBUST: list = [None]  # (ranges, robust ranges, noise estimate): the view asked last
MEDIAN_HALF = 2  # beams each side of the running median (5 beams: up to two wrong ones are outvoted)
OUTLIER_M = 0.05  # an exact scan's beam this much shorter than its neighbours' median is a spurious reading


def running_median(r: np.ndarray, half: int = MEDIAN_HALF) -> np.ndarray:
    """The median of each value and its `half` neighbours each side (the ends repeated). For five
    values (half 2) a selection network of minima and maxima over shifted copies, which picks
    the same element a sort would (no arithmetic: the same floats); else a partition."""
    r = np.asarray(r, dtype=np.float64)
    if len(r) == 0:
        return r.copy()
    padded = np.concatenate((np.full(half, r[0]), r, np.full(half, r[-1])))  # np.pad's "edge", without its overhead
    if half == 2 and not np.isnan(padded).any():
        n = len(padded) - 4
        a, b, c, d, e = (padded[k:k + n] for k in range(5))
        # the median of five is the median of e and the middle two of {a, b, c, d} after dropping
        # the smallest of the pair minima and the largest of the pair maxima
        lo = np.maximum(np.minimum(a, b), np.minimum(c, d))
        hi = np.minimum(np.maximum(a, b), np.maximum(c, d))
        return np.maximum(np.minimum(lo, hi), np.minimum(np.maximum(lo, hi), e))
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
    return np.partition(windows, half, axis=1)[:, half]


def running_median_reference(r, half: int = MEDIAN_HALF) -> np.ndarray:
    """`running_median` one beam at a time."""
    r = [float(v) for v in r]
    n = len(r)
    return np.array([float(np.median([r[min(n - 1, max(0, i + k))] for k in range(-half, half + 1)]))
                     for i in range(n)])


# For independent normal noise of std sigma, the residuals of a beam from the median of five
# holding it that are not 0 (a fifth are: the beam is its window's median) have a median of
# 0.687 sigma (measured on 200 000 draws).
_MAD_TO_SIGMA = 1.0 / 0.687
EXACT_BELOW_M = 0.002  # a view whose noise estimate is under this is exact (its corners' rounding)
NOISY_SHARE = 0.4  # a noisy view leaves most beams off their median (four in five); an exact one, few
MEDIAN5_STD = 0.536  # the std of the median of five independent normal draws, in units of theirs
GRAZE_SIGMAS = 2.0  # see `graze_m`


def median_of(values: np.ndarray) -> float:
    """`np.median` of a non-empty 1-D array, to the bit (the middle element, or the mean of the
    middle two: their sum halved, as `np.mean` computes it), by one partition and without
    `np.median`'s overhead, which is most of its cost on a scan's few hundred values."""
    n = len(values)
    k = n // 2
    if n % 2:
        return float(np.partition(values, k)[k])
    part = np.partition(values, (k - 1, k))
    return float((part[k - 1] + part[k]) / 2.0)


def noise_estimate(ranges: np.ndarray, median: np.ndarray, range_max: float) -> float:
    """A robust estimate of the range noise's standard deviation: the median of the residuals
    from the running median that are not 0, over beams whose window returned. Residuals that are
    0 say nothing: where the ranges climb steeply (a wall seen edge-on) a beam is its window's
    median however noisy it is, and exact ranges along a wall are monotone, so nearly all of
    theirs are 0 (only corners leave a residual: with fewer than `NOISY_SHARE` of the beams off
    their median, or an estimate under `EXACT_BELOW_M`, the view counts as exact)."""
    ok = (median < range_max) & (ranges < range_max)
    residual = np.abs(ranges[ok] - median[ok])
    residual = residual[residual > 0]
    if len(residual) < NOISY_SHARE * max(1, int(ok.sum())):
        return 0.0
    sigma = _MAD_TO_SIGMA * median_of(residual)
    return sigma if sigma >= EXACT_BELOW_M else 0.0


def robust_ranges(view: View) -> np.ndarray:
    """The ranges (float64, metres) to read the view by: see the module's docstring. Kept for
    the last view asked, like `scan_points`."""
    return _robust(view)[0]


def range_noise(view: View) -> float:
    """The view's range noise (std, metres) as `noise_estimate` reads it: 0 for an exact scan."""
    return _robust(view)[1]


def graze_m(view: View) -> float:
    """How far inside the body's edge a hit point may lie and still not stop a move: 0 for an
    exact scan; under noise `GRAZE_SIGMAS` standard deviations of a median-of-five range. A gap
    a few centimetres wider than the body (GCWorld's office doors: 0.836 m for a 0.8 m body) is
    narrowed by the noise of the nearest of its many jamb points, by about twice that std: read
    through the raw disc it shuts, and a robot that has got into such a room never gets out. A
    move so let through may end against the jamb (the simulator and a bumper stop it there)."""
    return GRAZE_SIGMAS * MEDIAN5_STD * range_noise(view)


def _robust(view: View) -> tuple[np.ndarray, float]:
    last = _ROBUST[0]
    if last is not None and last[0] is view.ranges:
        return last[1], last[2]
    r = view.ranges_array().astype(np.float64)
    med = running_median(r)
    sigma = noise_estimate(r, med, view.range_max)
    if sigma > 0.0:
        out = med
    else:  # a lone spurious short beam, or a lone beam with no return amid returns, is outvoted
        lone = (r < med - OUTLIER_M) | ((r >= view.range_max) & (med < view.range_max))
        out = np.where(lone, med, r)
    out.flags.writeable = False
    _ROBUST[0] = (view.ranges, out, sigma)
    return out, sigma


def scan_points(view: View, hits_only: bool = True) -> np.ndarray:
    """(N, 2) end points of the beams in the robot frame (x forward, y left), metres (read-only).

    Every advisor asks for the points of the same view, so the last view's are kept (a view's
    ranges are immutable bytes: the same object means the same scan)."""
    last = _LAST.get(hits_only)
    if last is not None and last[0] is view.ranges and last[1] == view.angle_min and last[2] == view.angle_increment:
        return last[3]
    pts = _scan_points(view, hits_only)
    pts.flags.writeable = False
    _LAST[hits_only] = (view.ranges, view.angle_min, view.angle_increment, pts)
    return pts


_BEAM_TRIG: dict = {}  # (angle_min, angle_increment, beams) -> (cos, sin) of the beam angles


def _scan_points(view: View, hits_only: bool) -> np.ndarray:
    r = robust_ranges(view)
    key = (view.angle_min, view.angle_increment, view.beams)
    if key not in _BEAM_TRIG:  # a laser keeps its beams: the same angles every view
        a = view.angles()
        _BEAM_TRIG.clear()
        _BEAM_TRIG[key] = (np.cos(a), np.sin(a))
    cos, sin = _BEAM_TRIG[key]
    if hits_only:
        keep = r < view.range_max
        r, cos, sin = r[keep], cos[keep], sin[keep]
    return np.stack([r * cos, r * sin], axis=1)


def free_distances(view: View, radius: float, directions: np.ndarray, offset: float = 0.0) -> np.ndarray:
    """For each direction (radians, robot frame), how far the disc can move before touching a hit point.

    A hit point at (x, y) in the direction's frame stops the disc at x - sqrt(R^2 - y^2) when
    |y| < R and it lies ahead. Directions with nothing in the way give range_max. With `offset`,
    the disc starts that far to the left of the robot across each direction (right if negative).
    A point behind the centre (along the direction) never stops it.

    Several advisors ask about the same directions of the same view (straight ahead and each
    turn's heading, in the outcomes, AvoidObstacles, GetOut and the rotation forms), so the last
    view's answers are kept per direction: a question computes only the directions not asked
    before (each direction's answer is its own row of `_free_distances`, whatever else is asked
    with it, so the answer is the same either way).
    """
    directions = np.atleast_1d(np.asarray(directions, dtype=np.float64))
    if _FREE[0] is not view.ranges or _FREE[1] != (view.angle_min, view.angle_increment, view.range_max):
        _FREE[:] = [view.ranges, (view.angle_min, view.angle_increment, view.range_max), {}]
    known = _FREE[2].setdefault((float(radius), float(offset)), {})
    wanted = directions.ravel().tolist()
    new = [d for d in dict.fromkeys(wanted) if d not in known]
    if new:
        known.update(zip(new, _free_distances(view, radius, np.array(new), offset).tolist()))
    return np.array([known[d] for d in wanted], dtype=np.float64).reshape(directions.shape)


_FREE: list = [None, None, {}]  # the view asked last (ranges, angles), {(radius, offset): {direction: distance}}


def _free_distances(view: View, radius: float, directions: np.ndarray, offset: float = 0.0) -> np.ndarray:
    """`free_distances` computed: every direction against every hit point."""
    px, py, neg_px = _columns(view)
    radius = max(0.0, radius - graze_m(view))
    directions = np.atleast_1d(np.asarray(directions, dtype=np.float64))
    if len(px) == 0:
        return np.full(directions.shape, float(view.range_max))
    c, s = np.cos(directions)[:, None], np.sin(directions)[:, None]
    along = px * c + py * s
    across = neg_px * s + py * c
    if offset:
        across -= offset
    half_chord = np.sqrt(np.maximum(radius * radius - across * across, 0.0))
    # a point is met while the centre travels (along - half_chord, along + half_chord); one whose
    # whole chord lies behind the centre is never touched by moving forward, and neither is one
    # behind the centre: moving forward takes the body away from it (inside the body, it is noise).
    # (along > 0 with half_chord >= 0 already has the chord's far end ahead: along + half_chord > 0)
    blocking = (np.abs(across) < radius) & (along > 0)
    stop = np.where(blocking, along - half_chord, np.inf)
    return np.minimum(np.maximum(stop.min(axis=1), 0.0), float(view.range_max))


_COLUMNS: list = [None, None]  # the points asked last, and their (x, y, -x) columns (contiguous)


def _columns(view: View) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hit points' x, y and -x (`scan_points`) as contiguous rows, kept for the last view's
    points: every direction asked about a view multiplies them."""
    pts = scan_points(view)
    if _COLUMNS[0] is not pts:
        px = np.ascontiguousarray(pts[:, 0])
        _COLUMNS[:] = [pts, (px, np.ascontiguousarray(pts[:, 1]), -px)]
    return _COLUMNS[1]


def free_distances_offsets(view: View, radius: float, directions: np.ndarray, offsets: list[float]) -> np.ndarray:
    """`free_distances` for several sideways offsets at once: (len(offsets), len(directions)).

    The projections of the hit points on each direction are shared by every offset, which is
    what makes probing from beside the robot cheap. Only the hits ahead of the robot within the
    widest offset's band (radius + |offset|) across a direction can stop a disc along it, so
    each offset is computed on those alone (about a tenth of a scan's points in a hallway): the
    same float32 operations on the same points as `free_distances_offsets_reference`, which
    computes every point, and so the same distances to the bit.
    """
    pts = scan_points(view)
    radius = max(0.0, radius - graze_m(view))
    directions = np.atleast_1d(np.asarray(directions, dtype=np.float64))
    out = np.full((len(offsets), len(directions)), float(view.range_max))
    if len(pts) == 0 or not len(offsets) or not len(directions):
        return out
    # a point that stops a disc offset by `off` has |across0 - off| < radius, so |across0| is
    # under radius + |off| (float32 rounding of a few micrometres, well inside the millimetre)
    band = radius + max(abs(float(o)) for o in offsets) + 1e-3
    rows, cols = _near_band(pts, directions, band)
    c, s = np.cos(directions), np.sin(directions)
    px, py = pts[:, 0][cols], pts[:, 1][cols]
    along = (px * c[rows] + py * s[rows]).astype(np.float32)  # the dense form's floats, element by element
    across0 = (-px * s[rows] + py * c[rows]).astype(np.float32)
    keep = (along > 0) & (np.abs(across0) < band)
    rows, ahead, side = rows[keep], along[keep], across0[keep]
    if not len(rows):
        return out
    # every offset at once, (offsets, pairs); then the nearest stop of each direction's pairs
    across = side[None, :] - np.asarray(offsets, dtype=np.float32)[:, None]
    half_chord = np.sqrt(np.maximum(np.float32(radius * radius) - across * across, 0.0))
    stop = np.where((np.abs(across) < radius) & (ahead + half_chord > 0), ahead - half_chord, np.inf)
    first = np.concatenate(([0], np.flatnonzero(np.diff(rows)) + 1))  # `rows` is sorted
    nearest = np.full(out.shape, np.inf, dtype=np.float32)
    nearest[:, rows[first]] = np.minimum.reduceat(stop, first, axis=1)
    return np.minimum(out, np.maximum(nearest, 0.0))


def _near_band(pts: np.ndarray, directions: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
    """(direction, point) index pairs, sorted by direction, that hold every pair whose point lies
    ahead of the robot along the direction and within `band` across it: a point at range r and
    bearing phi is within asin(band / r) of such a direction (any within 90 degrees when r <=
    band), widened by a milliradian. Directions are matched modulo 2 pi."""
    r = np.hypot(pts[:, 0], pts[:, 1])
    phi = np.arctan2(pts[:, 1], pts[:, 0])
    half = np.where(r > band, np.arcsin(np.minimum(band / np.maximum(r, 1e-12), 1.0)), 0.5 * np.pi) + 1e-3
    order = np.argsort(directions, kind="stable")
    sorted_dirs = directions[order]
    firsts, counts, owners = [], [], []
    for shift in (-2.0 * np.pi, 0.0, 2.0 * np.pi):
        lo = np.searchsorted(sorted_dirs, phi + shift - half, side="left")
        hi = np.searchsorted(sorted_dirs, phi + shift + half, side="right")
        n = hi - lo
        some = n > 0
        firsts.append(lo[some])
        counts.append(n[some])
        owners.append(np.flatnonzero(some))
    first, count, owner = (np.concatenate(a) for a in (firsts, counts, owners))
    total = int(count.sum())
    if total == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    starts = np.repeat(first, count)
    within = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    rows = order[starts + within]
    cols = np.repeat(owner, count)
    # stable, so the same order either way; on 16-bit keys numpy sorts by radix (~10x faster here)
    by_row = np.argsort(rows.astype(np.int16) if len(directions) < 2 ** 15 else rows, kind="stable")
    return rows[by_row], cols[by_row]


def free_distances_offsets_reference(view: View, radius: float, directions: np.ndarray,
                                     offsets: list[float]) -> np.ndarray:
    """`free_distances_offsets` over every hit point and direction (the dense form it is checked against)."""
    pts = scan_points(view)
    radius = max(0.0, radius - graze_m(view))
    directions = np.atleast_1d(np.asarray(directions, dtype=np.float64))
    out = np.full((len(offsets), len(directions)), float(view.range_max))
    if len(pts) == 0:
        return out
    c, s = np.cos(directions)[:, None], np.sin(directions)[:, None]
    along = (pts[:, 0][None, :] * c + pts[:, 1][None, :] * s).astype(np.float32)
    across0 = (-pts[:, 0][None, :] * s + pts[:, 1][None, :] * c).astype(np.float32)
    r2 = np.float32(radius * radius)
    for k, off in enumerate(offsets):
        across = across0 - np.float32(off)
        half_chord = np.sqrt(np.maximum(r2 - across * across, 0.0))
        stop = np.where((np.abs(across) < radius) & (along + half_chord > 0) & (along > 0),
                        along - half_chord, np.inf)
        out[k] = np.minimum(out[k], np.maximum(stop.min(axis=1), 0.0))
    return out


def free_distance(view: View, radius: float, direction: float = 0.0) -> float:
    return float(free_distances(view, radius, np.array([direction]))[0])


def free_distance_reference(view: View, radius: float, direction: float = 0.0, step: float = 0.001) -> float:
    """Slow reference: march the disc forward in `step`s until a hit point ahead of its start
    (along the direction) lies inside it."""
    pts = scan_points(view)
    radius = max(0.0, radius - graze_m(view))
    d = np.array([np.cos(direction), np.sin(direction)])
    if len(pts):
        pts = pts[pts @ d > 0]
    t = 0.0
    while t < view.range_max:
        if len(pts) and (np.hypot(*(pts - t * d).T) < radius).any():
            return max(0.0, t - step)
        t += step
    return float(view.range_max)
