"""III-A, made the paper's way: the room classifier from k-means clusters and a decision tree.

"Offline, a large set of unlabelled views was drawn from earlier experiments, and described by
the features in Table 1. We clustered this data with k-means into two sets, which had natural
labels as rooms and passages in the world. We labeled each data point by its cluster, learned a
decision tree on this labeled data, and made its top two rules a classifier."

    python -m services.explorer.train_rooms [--floors N] [--seed S] [--views-per-floor K]
                                            [--eval-floors M] [--out services/explorer/room_rules.yaml]

1. Views: seeded office floors (`generate_office`, varied sizes and options); on each, poses
   the body can occupy (cells its centre reaches from the start, exact clearance >= radius),
   headings uniform; the simulator is placed there and its view gives the Table 1 features
   (default `Config().explorer` sectors), rounded to mm as the CSV keeps them.
2. k-means (k = 2, n_init = 10) on the standardised features. The clusters carry no names;
   the "room" cluster is the one whose views stand in rooms more often, by the generator's
   truth at each pose (doorway poses take no part in that vote). That vote is the only use of
   truth in training: it names the clusters, it never labels a view.
3. Each view is labelled by its cluster; a decision tree (depth 3) learns those labels from
   the raw features, in metres, so its thresholds read as distances.
4. "Its top two rules": the tree's root-to-leaf paths that end in a "room" leaf, ranked by how
   many training views reach that leaf; the two largest are kept. (The paper does not say how
   it ranked them; coverage is what makes a rule "top" for a classifier built from few rules.)
   Conditions repeated on one feature along a path are merged to the tightest one.
   With `--stretch-views`, only views that see at least d = 7 m ahead (front_max >= stretch_min_m,
   a necessary condition for a stretch) are clustered and scored: the views the classifier is
   asked about, since III-A applies it to candidates.
5. Evaluation on floors not used for training (other seeds): agreement of the two rules, and of
   the authors' hand-set rules, with the generator's room/hallway truth (doorways excluded).

Writes the rules file (with provenance) and the views they came from (`room_views.csv.gz`).
The same arguments give the same files, byte for byte.
"""

from __future__ import annotations

import argparse
import gzip
import io
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from sklearn.cluster import KMeans
from sklearn.preprocessing import StandardScaler
from sklearn.tree import DecisionTreeClassifier

from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Pose
from worlds.generator import (TRUTH_DOORWAY, TRUTH_HALLWAY, TRUTH_NONE, TRUTH_ROOM, clearance_many,
                              generate_office, truth_grid)
from worlds.reach import body_space

from .features import FEATURE_NAMES, view_features
from .rooms import Condition, RoomClassifier, RoomRule, rules_document

TRUTH_NAMES = {TRUTH_NONE: "none", TRUTH_HALLWAY: "hallway", TRUTH_ROOM: "room", TRUTH_DOORWAY: "doorway"}
DEFAULT_OUT = "services/explorer/room_rules.yaml"
EVAL_SEED_OFFSET = 500  # held-out floors are seeds seed*1000 + 500 + k: never a training floor
TREE_DEPTH = 3
LARGE_ROOM_M = 10.0  # III-A's concern is large rooms: a room whose shorter side is at least this long

# Training floors cycle through these (width m, height m, generate_office options) so the views
# come from hallway networks of several scales, plain and irregular walls, wide and narrow
# hallways, small offices and large open rooms.
FLOOR_VARIANTS: tuple[tuple[float, float, dict], ...] = (
    (110.0, 70.0, {}),
    (80.0, 50.0, {"irregular": False}),
    (60.0, 40.0, {"large_rooms": 2}),
    (90.0, 60.0, {"hall_width_m": (2.4, 3.6)}),
    (50.0, 36.0, {"room_side_m": (5.0, 10.0)}),
    (70.0, 45.0, {"hall_posts": 0, "room_door_p": 0.3}),
)


@dataclass(frozen=True)
class Floor:
    seed: int
    width_m: float
    height_m: float
    options: dict

    def describe(self) -> dict:
        return {"seed": self.seed, "width_m": self.width_m, "height_m": self.height_m,
                "options": {k: list(v) if isinstance(v, tuple) else v for k, v in self.options.items()}}


@dataclass
class Views:
    """One row per view: the floor's seed, pose, generator truth at the pose and the 12 features."""

    floor: np.ndarray     # (n,) int
    pose: np.ndarray      # (n, 3) x, y, theta
    truth: np.ndarray     # (n,) TRUTH_* codes
    features: np.ndarray  # (n, 12) metres, rounded to mm
    room_side_m: np.ndarray  # (n,) shorter side of the room's bounding box; nan outside rooms

    @staticmethod
    def concat(parts: list["Views"]) -> "Views":
        names = ("floor", "pose", "truth", "features", "room_side_m")
        return Views(*(np.concatenate([getattr(p, f) for p in parts]) for f in names))

    def where(self, mask: np.ndarray) -> "Views":
        return Views(self.floor[mask], self.pose[mask], self.truth[mask], self.features[mask], self.room_side_m[mask])

    def labelled(self) -> np.ndarray:
        """Views standing in a room or a hallway (doorways and unlabelled cells excluded)."""
        return (self.truth == TRUTH_ROOM) | (self.truth == TRUTH_HALLWAY)


def floors_for(seeds: list[int], variants=FLOOR_VARIANTS) -> list[Floor]:
    return [Floor(s, *variants[k % len(variants)]) for k, s in enumerate(seeds)]


def floor_views(floor: Floor, n: int, seed: int, cfg: Config) -> Views:
    """`n` views from poses the body can occupy on one floor, headings uniform, seeded."""
    world = generate_office(floor.seed, floor.width_m, floor.height_m, **floor.options)
    radius = cfg.robot.radius_m
    reach = body_space(world, radius)
    if not reach.mask.any():
        raise RuntimeError(f"floor {floor.seed}: no space the body reaches")
    jj, ii = np.nonzero(reach.mask)
    labels, (tx, ty) = truth_grid(world, 0.1)
    sim = Simulator(world, cfg)
    rng = np.random.default_rng([seed, floor.seed])
    poses = np.empty((0, 3))
    while len(poses) < n:
        k = rng.integers(len(jj), size=2 * n)
        x = reach.origin[0] + (ii[k] + rng.random(k.size)) * reach.resolution
        y = reach.origin[1] + (jj[k] + rng.random(k.size)) * reach.resolution
        th = rng.uniform(-np.pi, np.pi, k.size)
        # The body space holds cells whose centre clears the radius, not every point in them: check exactly.
        ok = clearance_many(world.segments, np.column_stack([x, y])) >= radius + 1e-6
        poses = np.vstack([poses, np.column_stack([x, y, th])[ok]])
    poses = poses[:n]
    feats = np.empty((n, len(FEATURE_NAMES)))
    truth = np.empty(n, dtype=np.int8)
    for k, (x, y, th) in enumerate(poses):
        view = sim.reset(f"rooms-{floor.seed}-{k}", Pose(float(x), float(y), float(th)))
        feats[k] = view_features(view, cfg.explorer)
        j = min(max(int((y - ty) / 0.1), 0), labels.shape[0] - 1)
        i = min(max(int((x - tx) / 0.1), 0), labels.shape[1] - 1)
        truth[k] = labels[j, i]
    return Views(np.full(n, floor.seed), poses, truth, np.round(feats, 3), room_sides(world, poses, truth))


def room_sides(world, poses: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """For views in a room: the shorter side of that room's bounding box (rooms are unions of rects)."""
    rects: dict[str, list] = {}
    for a in world.areas:
        if a.kind == "room":
            rects.setdefault(a.name, []).append(a.rect)
    side = {}
    for name, rs in rects.items():
        r = np.array(rs)
        side[name] = min(r[:, 2].max() - r[:, 0].min(), r[:, 3].max() - r[:, 1].min())
    out = np.full(len(poses), np.nan)
    rooms = [a for a in world.areas if a.kind == "room"]
    for k in np.nonzero(truth == TRUTH_ROOM)[0]:
        x, y = poses[k, 0], poses[k, 1]
        for a in rooms:
            if a.contains(x, y):
                out[k] = side[a.name]
                break
    return out


def collect(floors: list[Floor], per_floor: int, seed: int, cfg: Config, log=None) -> Views:
    parts = []
    for f in floors:
        t0 = time.perf_counter()
        parts.append(floor_views(f, per_floor, seed, cfg))
        if log:
            log(f"  floor {f.seed} ({f.width_m:g} x {f.height_m:g} m {f.options or ''}): "
                f"{per_floor} views in {time.perf_counter() - t0:.1f} s")
    return Views.concat(parts)


# -- the tree's rules -----------------------------------------------------------------------------


def room_paths(tree: DecisionTreeClassifier, room_class: int = 1) -> list[tuple[int, list[Condition]]]:
    """Every root-to-leaf path ending in a leaf that predicts `room_class`, with the number of
    training samples reaching the leaf. Thresholds are the tree's, unrounded."""
    t = tree.tree_
    out: list[tuple[int, list[Condition]]] = []

    def walk(node: int, conds: list[Condition]) -> None:
        left, right = t.children_left[node], t.children_right[node]
        if left == -1:
            if tree.classes_[int(np.argmax(t.value[node][0]))] == room_class:
                out.append((int(t.n_node_samples[node]), conds))
            return
        name, thr = FEATURE_NAMES[t.feature[node]], float(t.threshold[node])
        walk(left, conds + [Condition(name, "<=", thr)])  # sklearn sends x <= threshold left
        walk(right, conds + [Condition(name, ">", thr)])

    walk(0, [])
    return out


def simplify(conds: list[Condition], mm: bool = True) -> tuple[Condition, ...]:
    """Merge conditions on one feature and op to the tightest; thresholds rounded to mm."""
    best: dict[tuple[str, str], float] = {}
    for c in conds:
        key = (c.feature, c.op)
        if key not in best:
            best[key] = c.threshold
        else:
            best[key] = min(best[key], c.threshold) if c.op == "<=" else max(best[key], c.threshold)
    return tuple(Condition(f, op, round(v, 3) if mm else v) for (f, op), v in best.items())


def top_rules(tree: DecisionTreeClassifier, n: int = 2) -> list[tuple[int, RoomRule]]:
    paths = sorted(room_paths(tree), key=lambda p: -p[0])  # stable: ties keep the tree's order
    if not paths:
        raise RuntimeError("the decision tree has no leaf that predicts the room cluster")
    return [(count, RoomRule(simplify(conds), f"room-{k + 1}")) for k, (count, conds) in enumerate(paths[:n])]


@dataclass
class Fit:
    scaler: StandardScaler
    kmeans: KMeans
    cluster: np.ndarray       # (n,) k-means cluster of each view
    room_cluster: int
    room_share: list[float]   # per cluster: share of its room/hallway views that stand in rooms
    tree: DecisionTreeClassifier
    rules: list[tuple[int, RoomRule]]  # (training views reaching the leaf, rule)

    @property
    def is_room_cluster(self) -> np.ndarray:
        return self.cluster == self.room_cluster


def fit(views: Views, seed: int) -> Fit:
    scaler = StandardScaler().fit(views.features)
    km = KMeans(n_clusters=2, n_init=10, random_state=seed).fit(scaler.transform(views.features))
    cluster = km.labels_.astype(int)
    lab = views.labelled()
    shares = []
    for c in (0, 1):
        members = lab & (cluster == c)
        shares.append(float((views.truth[members] == TRUTH_ROOM).mean()) if members.any() else 0.0)
    room_cluster = int(np.argmax(shares))
    y = (cluster == room_cluster).astype(int)
    tree = DecisionTreeClassifier(max_depth=TREE_DEPTH, random_state=seed).fit(views.features, y)
    return Fit(scaler, km, cluster, room_cluster, shares, tree, top_rules(tree))


def agreement(pred_room: np.ndarray, truth: np.ndarray, room_side_m: np.ndarray | None = None) -> dict:
    """Agreement with room/hallway truth; doorway and unlabelled views are left out.

    Balanced accuracy is the mean of the two recalls: rooms outnumber hallways in floor area, so
    plain accuracy rewards calling everything a room. With `room_side_m`, also the recall in
    large rooms (shorter side >= LARGE_ROOM_M), the rooms III-A worries about.
    """
    room, hall = truth == TRUTH_ROOM, truth == TRUTH_HALLWAY
    both = room | hall

    def share(mask):
        return round(float(mask.mean()), 4) if mask.size else None

    out = {"accuracy": share(pred_room[both] == room[both]), "room_recall": share(pred_room[room]),
           "hallway_recall": share(~pred_room[hall])}
    out["balanced_accuracy"] = (round((out["room_recall"] + out["hallway_recall"]) / 2, 4)
                                if room.any() and hall.any() else None)
    out.update(room_views=int(room.sum()), hallway_views=int(hall.sum()))
    if room_side_m is not None:
        large = room & (np.nan_to_num(room_side_m) >= LARGE_ROOM_M)
        out.update(large_room_recall=share(pred_room[large]), large_room_views=int(large.sum()))
    return out


# -- files ------------------------------------------------------------------------------------------


def views_csv(views: Views, cluster: np.ndarray) -> bytes:
    """gzip'd CSV, one row per view; gzip's timestamp and name are fixed so the bytes are reproducible."""
    text = io.StringIO()
    text.write(",".join(["floor_seed", "x", "y", "theta", "truth", "cluster", *FEATURE_NAMES]) + "\n")
    for k in range(len(cluster)):
        x, y, th = views.pose[k]
        row = [str(int(views.floor[k])), f"{x:.3f}", f"{y:.3f}", f"{th:.4f}", TRUTH_NAMES[int(views.truth[k])],
               str(int(cluster[k]))] + [f"{v:.3f}" for v in views.features[k]]
        text.write(",".join(row) + "\n")
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, mtime=0, compresslevel=9) as gz:
        gz.write(text.getvalue().encode("ascii"))
    return buf.getvalue()


def _metres(v) -> float:
    return round(float(v), 3)


def _counts(truth: np.ndarray) -> dict:
    return {name: int((truth == code).sum()) for code, name in TRUTH_NAMES.items()}


def command_line(args: argparse.Namespace) -> str:
    parts = ["python -m services.explorer.train_rooms", f"--floors {args.floors}", f"--seed {args.seed}",
             f"--views-per-floor {args.views_per_floor}", f"--eval-floors {args.eval_floors}"]
    if args.sizes:
        parts.append(f"--sizes {args.sizes}")
    if args.stretch_views:
        parts.append("--stretch-views")
    parts.append(f"--out {args.out}")
    if args.views_out:
        parts.append(f"--views-out {args.views_out}")
    return " ".join(parts)


def provenance(args, train_floors, views: Views, f: Fit, evaluation: dict) -> dict:
    centres = f.scaler.inverse_transform(f.kmeans.cluster_centers_)
    lab = views.labelled()
    learned = RoomClassifier([r for _, r in f.rules])
    return {
        "made_by": command_line(args),
        "method": "III-A: k-means (k=2) on standardised Table 1 features of unlabelled views; the cluster whose "
                  "views stand in rooms more often (generator truth, doorways excluded) is 'room'; a decision "
                  f"tree (depth {TREE_DEPTH}) on the raw features learns the cluster labels; its top two rules "
                  "are kept.",
        "top_two": "the tree's root-to-leaf paths predicting 'room', ranked by training views reaching the leaf; "
                   "repeated conditions on one feature merged to the tightest; thresholds rounded to mm",
        "training": {
            "floors": [fl.describe() for fl in train_floors],
            "views": int(len(views.truth)),
            "views_per_floor": args.views_per_floor,
            "poses": "body-reachable free poses (clearance >= robot radius), headings uniform, seeded",
            "only_stretch_views": bool(args.stretch_views),
            "truth_counts": _counts(views.truth),
            "kmeans": {
                "n_clusters": 2, "n_init": 10, "random_state": args.seed, "standardised": True,
                "centres_m": {f"cluster-{c}": {n: _metres(v) for n, v in zip(FEATURE_NAMES, centres[c])}
                              for c in (0, 1)},
                "sizes": [int((f.cluster == c).sum()) for c in (0, 1)],
                "room_share": [round(s, 4) for s in f.room_share],
            },
            "room_cluster": f.room_cluster,
            "clusters_vs_truth": agreement(f.is_room_cluster, views.truth, views.room_side_m) if lab.any() else None,
            "tree": {"max_depth": TREE_DEPTH, "random_state": args.seed, "leaves": int(f.tree.get_n_leaves()),
                     "agreement_with_clusters": round(float(f.tree.score(views.features, f.is_room_cluster)), 4)},
            "rule_leaf_views": [count for count, _ in f.rules],
            "rules_agreement_with_clusters": round(float((learned.rooms(views.features) == f.is_room_cluster).mean()),
                                                   4),
        },
        "evaluation": evaluation,
    }


def evaluate(eval_views: Views, eval_floors: list[Floor], learned: RoomClassifier) -> dict:
    return {
        "floors": [fl.describe() for fl in eval_floors],
        "views": int(len(eval_views.truth)),
        "truth_counts": _counts(eval_views.truth),
        "learned_rules": agreement(learned.rooms(eval_views.features), eval_views.truth, eval_views.room_side_m),
        "authors_rules": agreement(RoomClassifier.authors().rooms(eval_views.features), eval_views.truth,
                                   eval_views.room_side_m),
        "every_view_a_room": agreement(np.ones(len(eval_views.truth), dtype=bool), eval_views.truth,
                                       eval_views.room_side_m),
    }


def table(evaluation: dict) -> str:
    lines = [f"held-out floors {', '.join(str(fl['seed']) for fl in evaluation['floors'])}: "
             f"{evaluation['views']} views ({evaluation['truth_counts']['room']} room, "
             f"{evaluation['truth_counts']['hallway']} hallway; doorway and unlabelled views excluded)",
             f"{'classifier':<20}{'accuracy':>10}{'balanced':>10}{'room recall':>13}{'hallway recall':>16}"
             f"{'large-room recall':>19}"]
    for key, label in (("learned_rules", "learned (top two)"), ("authors_rules", "authors' two"),
                       ("every_view_a_room", "(all 'room')")):
        a = evaluation[key]
        fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
        lines.append(f"{label:<20}{fmt(a['accuracy']):>10}{fmt(a['balanced_accuracy']):>10}"
                     f"{fmt(a['room_recall']):>13}{fmt(a['hallway_recall']):>16}{fmt(a['large_room_recall']):>19}")
    lines.append(f"(large rooms: shorter side >= {LARGE_ROOM_M:g} m, "
                 f"{evaluation['learned_rules']['large_room_views']} views)")
    return "\n".join(lines)


def parse_sizes(text: str) -> tuple[tuple[float, float, dict], ...]:
    out = []
    for item in text.split(","):
        try:
            w, h = (float(v) for v in item.lower().split("x"))
        except ValueError:
            raise SystemExit(f"--sizes {text!r}: expected WxH[,WxH...] in metres, e.g. 60x40,80x50") from None
        out.append((w, h, {}))
    return tuple(out)


def main(argv: list[str] | None = None, out=sys.stdout) -> dict:
    ap = argparse.ArgumentParser(prog="python -m services.explorer.train_rooms", description=__doc__.split("\n")[0])
    ap.add_argument("--floors", type=int, default=16, help="training floors (seeds seed*1000 + 0..N-1)")
    ap.add_argument("--seed", type=int, default=0, help="seeds floors, poses, k-means and the tree")
    ap.add_argument("--views-per-floor", type=int, default=250)
    ap.add_argument("--eval-floors", type=int, default=8,
                    help=f"held-out floors (seeds seed*1000 + {EVAL_SEED_OFFSET} + 0..M-1)")
    ap.add_argument("--sizes", default="", help="WxH[,WxH...]: plain floors of these sizes instead of the "
                                                "built-in variants (cycled)")
    ap.add_argument("--stretch-views", action="store_true",
                    help="keep only views with front_max >= d (7 m), as candidates' views are")
    ap.add_argument("--out", default=DEFAULT_OUT, help="the rules file to write")
    ap.add_argument("--views-out", default="", help="the views CSV (default: room_views.csv.gz beside --out)")
    args = ap.parse_args(argv)
    if not 1 <= args.floors <= EVAL_SEED_OFFSET or not 0 <= args.eval_floors <= EVAL_SEED_OFFSET:
        ap.error(f"--floors must be 1..{EVAL_SEED_OFFSET} and --eval-floors 0..{EVAL_SEED_OFFSET}")
    variants = parse_sizes(args.sizes) if args.sizes else FLOOR_VARIANTS
    log = lambda s: print(s, file=out, flush=True)  # noqa: E731
    cfg = Config()
    base = args.seed * 1000
    train_floors = floors_for([base + k for k in range(args.floors)], variants)
    eval_floors = floors_for([base + EVAL_SEED_OFFSET + k for k in range(args.eval_floors)], variants)

    t0 = time.perf_counter()
    log(f"training views: {args.floors} floors x {args.views_per_floor}")
    views = collect(train_floors, args.views_per_floor, args.seed, cfg, log)
    front_max = FEATURE_NAMES.index("front_max")
    stretchy = lambda v: v.where(v.features[:, front_max] >= cfg.explorer.stretch_min_m)  # noqa: E731
    if args.stretch_views:
        views = stretchy(views)
    f = fit(views, args.seed)
    learned = RoomClassifier([r for _, r in f.rules])
    evaluation = None
    if eval_floors:
        log(f"held-out views: {args.eval_floors} floors x {args.views_per_floor}")
        held_out = collect(eval_floors, args.views_per_floor, args.seed, cfg, log)
        evaluation = evaluate(stretchy(held_out) if args.stretch_views else held_out, eval_floors, learned)
    prov = provenance(args, train_floors, views, f, evaluation)

    rules_path = Path(args.out)
    csv_path = Path(args.views_out) if args.views_out else rules_path.with_name("room_views.csv.gz")
    rules_path.parent.mkdir(parents=True, exist_ok=True)
    header = ("# III-A room classifier: the top two rules of a decision tree learned on k-means clusters of\n"
              "# Table 1 view features. A view is a room when any rule matches. Generated, do not edit:\n"
              f"#   {prov['made_by']}\n# The views it came from: {csv_path.name}\n")
    body = yaml.safe_dump(rules_document(learned.rules, prov), sort_keys=False, default_flow_style=None, width=110)
    rules_path.write_text(header + body, encoding="utf-8")
    csv_path.write_bytes(views_csv(views, f.cluster))

    log(f"k-means clusters {prov['training']['kmeans']['sizes']}, room cluster {f.room_cluster} "
        f"(room share {f.room_share[0]:.2f} / {f.room_share[1]:.2f})")
    log(f"tree agreement with clusters {prov['training']['tree']['agreement_with_clusters']:.3f}, "
        f"two rules {prov['training']['rules_agreement_with_clusters']:.3f}")
    for count, rule in f.rules:
        log(f"  {rule.name} ({count} training views): {rule}")
    if evaluation:
        log(table(evaluation))
    log(f"wrote {rules_path} ({rules_path.stat().st_size} B) and {csv_path} ({csv_path.stat().st_size} B) "
        f"in {time.perf_counter() - t0:.0f} s")
    return prov


if __name__ == "__main__":
    main()
