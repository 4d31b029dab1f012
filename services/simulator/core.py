"""The simulator's pure core: one robot in one world, lock-step, no I/O.

`reset` places the robot and returns view 0; each `act` executes one action from the
configured action set and returns the next view, numbered one higher. Motion uses pymunk: a
forward move sweeps the robot's disc along its heading against the static walls and stops
just short of the first contact (the view then says `collided`). Rotations are in place and a
disc cannot collide while turning. Localization is exact, as in the paper; optional seeded noise
perturbs motion and ranges. The same world, seed and actions give the same views, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from shared.config import Config
from shared.geometry import wrap_angle
from shared.messages import Action, Pose, View
from worlds.model import World

from .laser import Laser


class ActionRefused(ValueError):
    """An action the simulator will not execute (outside the action set, wrong step, no reset)."""


@dataclass(frozen=True)
class Outcome:
    """What one action did: how far the robot moved and turned, whether it hit a wall, how long it took."""

    moved_m: float
    turned_rad: float
    collided: bool
    duration_s: float


def laser_faults(r: np.ndarray, las, range_min: float, range_max: float, rng: np.random.Generator) -> np.ndarray:
    """What a real laser makes of exact ranges `r` (`las`: the config's laser section). Only
    beams that returned are perturbed: a beam with no return reports range_max, exactly, as a
    LaserScan does (noise on it would read as a wall at range_max). A return gets Gaussian noise
    of std sqrt(range_noise_m^2 + (range_noise_per_m * r)^2), clipped to [range_min, range_max]
    (pushed past range_max it is out of range: no return); with `dropout_prob` it reports no
    return; with `spurious_prob` a reading uniform between range_min and its true range. Each
    fault draws from `rng` only when it is on, so a config without it repeats the old runs."""
    r = np.array(r, dtype=np.float64)
    returned = r < range_max
    if las.range_noise_m > 0 or las.range_noise_per_m > 0:
        sigma = np.hypot(las.range_noise_m, las.range_noise_per_m * r)
        noisy = np.clip(r + sigma * rng.standard_normal(r.size), range_min, range_max)
        r = np.where(returned, noisy, range_max)
    if las.spurious_prob > 0:
        short = rng.random(r.size) < las.spurious_prob
        r = np.where(short, range_min + (np.minimum(r, range_max) - range_min) * rng.random(r.size), r)
    if las.dropout_prob > 0:
        r = np.where(returned & (rng.random(r.size) < las.dropout_prob), range_max, r)
    return r


def first_contact_with_points(points: np.ndarray, x: float, y: float, c: float, s: float, radius: float,
                              length: float) -> float:
    """How far a disc of `radius` at (x, y) moves along the unit direction (c, s) before one of
    `points` (N, 2) touches it; inf when none does within `length`. A point already inside the
    disc stops it at once if the move goes toward it, and never if the move leaves it."""
    if len(points) == 0:
        return math.inf
    wx, wy = points[:, 0] - x, points[:, 1] - y
    along = wx * c + wy * s
    near = (along > 0.0) & (along < length + radius)
    if not near.any():
        return math.inf
    wx, wy, along = wx[near], wy[near], along[near]
    across2 = wx * wx + wy * wy - along * along
    inside = across2 < radius * radius
    t = along[inside] - np.sqrt(radius * radius - across2[inside])
    t = t[t <= length]
    return float(max(0.0, t.min())) if len(t) else math.inf


def first_contact_reference(segments: np.ndarray, x: float, y: float, theta: float, radius: float,
                            length: float, step: float = 1e-4) -> float:
    """Slow reference for a forward move: march the disc in `step`s and stop before the first
    position where some wall (a segment, faces and end points) lies closer than `radius` and the
    move is bringing it closer; inf when none does within `length`."""
    a, b = np.asarray(segments, dtype=np.float64)[:, :2], np.asarray(segments, dtype=np.float64)[:, 2:]
    ab = b - a
    den = np.maximum((ab * ab).sum(axis=1), 1e-18)

    def distance(px, py):
        t = np.clip(((px - a[:, 0]) * ab[:, 0] + (py - a[:, 1]) * ab[:, 1]) / den, 0.0, 1.0)
        return np.hypot(a[:, 0] + t * ab[:, 0] - px, a[:, 1] + t * ab[:, 1] - py)

    c, s = math.cos(theta), math.sin(theta)
    before = distance(x, y)
    k = 1
    while k * step <= length:
        now = distance(x + k * step * c, y + k * step * s)
        if ((now < radius) & (now < before)).any():
            return (k - 1) * step
        before = now
        k += 1
    return math.inf


def start_heading(seed: int) -> float:
    """The turn from the world's start heading that a run with this seed starts with: 0 for
    seed 0, else drawn uniformly (seeded)."""
    return 0.0 if seed == 0 else float(np.random.default_rng(seed).uniform(-np.pi, np.pi))


class Simulator:
    def __init__(self, world: World, config: Config):
        self.world = world
        self.config = config
        self.radius = config.robot.radius_m
        las = config.laser
        self.laser = Laser(world.segments, las.angle_min_rad, las.angle_increment_rad, las.beams,
                           las.range_max_m, las.range_min_m)
        self.space = pymunk.Space()
        self.space.add(*[pymunk.Segment(self.space.static_body, (a, b), (c, d), 0.0)
                         for a, b, c, d in world.segments])
        self._filter = pymunk.ShapeFilter()
        self._ends = np.unique(np.asarray(world.segments, dtype=np.float64).reshape(-1, 2), axis=0)
        self.run_id = ""
        self.pose: Pose | None = None
        self.step = -1
        self.sim_time_s = 0.0
        self.rng = np.random.default_rng(0)
        self.last_outcome: Outcome | None = None

    # -- lock-step interface ------------------------------------------------------------------

    def reset(self, run_id: str, start: Pose | None = None, seed: int = 0) -> View:
        """Start a run at `start`, or at the world's start facing `start_heading(seed)` from its
        heading: the paper gives a start position but no heading, so repetitions of an
        experiment differ by seed (seed 0 keeps the world's heading)."""
        w = self.world.start
        s = start or Pose(w.x, w.y, w.theta + start_heading(seed))
        room = self.clearance(s.x, s.y)
        if room < self.radius:
            raise ActionRefused(f"no free space at ({s.x:g}, {s.y:g}): nearest wall {room:.3f} m, "
                                f"the body needs {self.radius:g} m")
        self.run_id = run_id
        self.pose = Pose(float(s.x), float(s.y), wrap_angle(float(s.theta)))
        self.step = 0
        self.sim_time_s = 0.0
        self.rng = np.random.default_rng(seed)
        self.last_outcome = None
        return self._view(None, False)

    def state(self) -> tuple:
        """Everything a run has changed in the simulator (the world itself never changes): with
        `set_state` a run can go on from here in another simulator of the same world."""
        return (self.run_id, self.pose, self.step, self.sim_time_s, self.rng.bit_generator.state, self.last_outcome)

    def set_state(self, state: tuple) -> None:
        self.run_id, self.pose, self.step, self.sim_time_s, rng, self.last_outcome = state
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = rng

    def act(self, step: int, action: Action) -> View:
        if self.pose is None:
            raise ActionRefused("no run: reset first")
        if step != self.step:
            raise ActionRefused(f"step {step} does not answer the current view {self.step} (lock-step)")
        self.check_action(action)
        outcome = self._execute(action)
        self.last_outcome = outcome
        self.step += 1
        self.sim_time_s += outcome.duration_s
        return self._view(action, outcome.collided)

    def check_action(self, action: Action) -> None:
        sizes = {"forward": self.config.actions.forward_m, "left": self.config.actions.rotate_rad,
                 "right": self.config.actions.rotate_rad, "pause": [0.0]}[action.kind]
        if not 0 <= action.size < len(sizes):
            raise ActionRefused(f"action {action.kind} size {action.size} is outside the action set "
                                f"({action.kind} has sizes 0..{len(sizes) - 1})")

    # -- physics ------------------------------------------------------------------------------

    def _execute(self, action: Action) -> Outcome:
        assert self.pose is not None
        sim = self.config.sim
        period = 1.0 / self.config.laser.views_per_s
        x, y, th = self.pose.x, self.pose.y, self.pose.theta
        if action.kind == "forward":
            length = self.config.actions.forward_m[action.size]
            if sim.motion_noise > 0:
                length = max(0.0, length * (1.0 + sim.motion_noise * float(self.rng.standard_normal())))
            moved, collided = self.sweep(x, y, th, length)
            x, y = x + moved * math.cos(th), y + moved * math.sin(th)
            turned = 0.0
            duration = max(period, moved / sim.linear_speed_m_s)
        elif action.kind in ("left", "right"):
            turned = self.config.actions.rotate_rad[action.size] * (1.0 if action.kind == "left" else -1.0)
            moved, collided = 0.0, False
            duration = max(period, abs(turned) / sim.angular_speed_rad_s)
        else:
            moved, turned, collided, duration = 0.0, 0.0, False, period
        if sim.turn_noise_rad > 0:
            turned += sim.turn_noise_rad * float(self.rng.standard_normal())
        self.pose = Pose(x, y, wrap_angle(th + turned))
        return Outcome(moved, turned, collided, duration)

    def sweep(self, x: float, y: float, theta: float, length: float) -> tuple[float, bool]:
        """How far the disc can move along `theta` (up to `length`) before touching a wall.

        pymunk's thick segment query is right for a wall's face but wrong in two cases that a
        body threading a doorway meets (both seen on GCWorld under range noise): it reports a
        wall the disc already touches even when the move leaves it (a body stopped against a
        wall could then never move again), and it can miss a wall's end point that the disc runs
        into at an angle (the body then passes through a door jamb's corner). So a hit whose
        normal faces along the move is dropped, and the disc is also swept against the walls' end
        points exactly (`first_contact_with_points`)."""
        if length <= 0:
            return 0.0, False
        c, s = math.cos(theta), math.sin(theta)
        end = (x + length * c, y + length * s)
        hits = self.space.segment_query((x, y), end, self.radius, self._filter)
        alphas = [h.alpha for h in hits if h.normal.x * c + h.normal.y * s <= 0.0]
        t = min(alphas) * length if alphas else math.inf
        corner = first_contact_with_points(self._ends, x, y, c, s, self.radius, length)
        if corner < t - 1e-7:  # a corner pymunk missed (where it found one, its figure stands)
            t = corner
        if t > length:
            return length, False
        return max(0.0, t - self.config.sim.contact_gap_m), True

    def clearance(self, x: float, y: float) -> float:
        """Distance from the point to the nearest wall (pymunk's nearest-point query)."""
        q = self.space.point_query_nearest((x, y), self.config.laser.range_max_m + 1.0, self._filter)
        return float("inf") if q is None else float(q.distance)

    # -- perception ---------------------------------------------------------------------------

    def scan(self) -> np.ndarray:
        """The view's ranges with the configured laser faults (`laser_faults`), seeded."""
        assert self.pose is not None
        las = self.config.laser
        jitter = None
        if las.angle_jitter_rad > 0:
            cap = 0.45 * self.laser.angle_increment
            jitter = np.clip(las.angle_jitter_rad * self.rng.standard_normal(self.laser.beams), -cap, cap)
        r = self.laser.scan(self.pose.x, self.pose.y, self.pose.theta, jitter)
        return laser_faults(r, las, self.laser.range_min, self.laser.range_max, self.rng)

    def _view(self, action: Action | None, collided: bool) -> View:
        assert self.pose is not None
        ranges = self.scan().astype("<f4")
        return View(run_id=self.run_id, step=self.step, sim_time_s=self.sim_time_s, pose=self.pose,
                    angle_min=self.laser.angle_min, angle_max=self.laser.angle_max,
                    angle_increment=self.laser.angle_increment, range_min=self.laser.range_min,
                    range_max=self.laser.range_max, ranges=ranges.tobytes(), collided=collided,
                    action=action)
