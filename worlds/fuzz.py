"""A seeded mutation fuzzer for the three world importers.

Every input starts as a valid world file (the small built-in worlds, the same worlds written as
Menge XML and as ROS maps, and a few small files written here), is changed by one to three
mutations (byte flips, truncation, lines deleted or repeated, values swapped for wrong types,
NaN, inf, negative or huge numbers, required keys removed, image headers garbled, image sizes
falsified, ...) and is handed to `worlds.load_world`. Each outcome is one of:

- `loaded`: the mutant is still a usable world (finite walls, bounds and start);
- `clear_error`: a `WorldError` naming a file of the input, a field and a problem;
- `other`: anything else, a traceback a user would see, or a loaded world that is unusable.

The run is pure and deterministic for a seed: the files go under `workdir`, nothing else is
read but the built-in worlds.

    python -m worlds.fuzz --inputs 300 --seed 0     # exits 1 if any outcome is `other`
"""

from __future__ import annotations

import argparse
import io
import math
import random
import re
import shutil
import struct
import sys
import tempfile
import time
import traceback
import warnings
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import BUILTIN_DIR, load_world
from .model import MAX_COORDINATE_M, MAX_EXTENT_M, World, WorldError
from .native import _Dumper, _Loader

FORMATS = ("native", "menge", "rosmap-yaml", "rosmap-image")
FAILURE_EXAMPLES = 5
_SEED_BUILTINS = ("t-junction", "corridor", "small-office")  # the large default floor is too slow to mutate
_SEED_WALLS = 120  # a built-in world seeds the fuzzer with its first walls, areas and targets only

# An input: file name -> content, and the name load_world is given ("" for the folder itself).
Files = dict[str, bytes]

WEIRD_NUMBERS = ("nan", "-nan", "inf", "-inf", ".nan", ".inf", "-.inf", "1e400", "-1e400", "1e308", "-1e308",
                 "1e-320", "0", "-0", "-1", "-2.5", "99999999999999999999999999999999999999", "1e9",
                 "0x1F", "1_000", "abc", "", "''", "null", "true", "[]", "{}", "~", "1,5", "\u0663",
                 "9" * 5000)
WEIRD_VALUES: tuple[Any, ...] = (None, True, False, "", "text", [], {}, [1], [1, 2, 3, 4, 5], {"x": 1},
                                 float("nan"), float("inf"), float("-inf"), -1, -2.5, 0, 0.0, 1e-300, 1e300,
                                 10 ** 400, -(10 ** 30), 2 ** 63, "1.5", "nan", [[[[]]]], [None, None],
                                 "x" * 300, "/", ".", "\x00", list(range(2000)))
_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


# -- seeds ----------------------------------------------------------------------------------------

def _seed_worlds() -> list[World]:
    return [load_world(name) for name in _SEED_BUILTINS if (BUILTIN_DIR / f"{name}.yaml").exists()]


TINY_NATIVE = b"""semaforr_world: 1
name: tiny
start: {x: 2.0, y: 2.0, theta: 0.5}
walls:
  segments: [[0, 0, 8, 0]]
  polylines: [[[8, 0], [8, 6], [0, 6]]]
  polygons: [[[0, 6], [0, 0]], [[5, 3], [6, 3], [6, 4], [5, 4]]]
targets:
  first: [[1, 1], [7, 5]]
areas:
  - {kind: room, rect: [0, 0, 8, 6], name: all}
"""

TINY_MENGE = b"""<?xml version="1.0"?>
<Experiment version="2.0">
    <AgentProfile name="group1">
        <Common r="0.1" start_angle="-1.91986" end_angle="1.9194" increment="0.005817" range_max="25"/>
    </AgentProfile>
    <AgentProfile name="group2" inherits="group1"><Common class="2"/></AgentProfile>
    <!-- <AgentGroup><Generator><Agent p_x="99" p_y="99"/></Generator></AgentGroup> -->
    <AgentGroup>
        <ProfileSelector type="const" name="group2"/>
        <Generator type="explicit"><Agent p_x="2" p_y="4"/><Agent p_x="8" p_y="4"/></Generator>
    </AgentGroup>
    <ObstacleSet type="explicit" class="1">
        <Obstacle closed="1">
            <Vertex p_x="0" p_y="0"/><Vertex p_x="10" p_y="0"/><Vertex p_x="10" p_y="8"/><Vertex p_x="0" p_y="8"/>
        </Obstacle>
        <Obstacle closed="1"><Vertex p_x="5" p_y="0"/><Vertex p_x="5" p_y="3"/></Obstacle>
        <Obstacle><Vertex p_x="7" p_y="8"/><Vertex p_x="7" p_y="6"/><Vertex p_x="9" p_y="6"/></Obstacle>
    </ObstacleSet>
</Experiment>
"""


def _trimmed_native(name: str) -> bytes:
    """A built-in world's file cut to its first _SEED_WALLS walls (and as many areas): still
    valid (its bounds are given, its start has more room, not less), and quick to mutate."""
    doc = yaml.load((BUILTIN_DIR / f"{name}.yaml").read_bytes(), Loader=_Loader)
    doc["walls"]["segments"] = doc["walls"]["segments"][:_SEED_WALLS]
    doc["areas"] = doc.get("areas", [])[:_SEED_WALLS // 10]
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False).encode()


def _menge_xml(world: World) -> bytes:
    walls = "\n".join(f'    <Obstacle closed="1"><Vertex p_x="{a:g}" p_y="{b:g}"/><Vertex p_x="{c:g}" p_y="{d:g}"/>'
                      "</Obstacle>" for a, b, c, d in world.segments)
    return (f'<?xml version="1.0"?>\n<Experiment version="2.0">\n  <AgentGroup><Generator type="explicit">'
            f'<Agent p_x="{world.start.x:g}" p_y="{world.start.y:g}"/></Generator></AgentGroup>\n'
            f'  <ObstacleSet type="explicit" class="1">\n{walls}\n  </ObstacleSet>\n</Experiment>\n').encode()


def _conf_files(world: World) -> Files:
    files = {"dimensions.conf": f"# length width granularity\n{world.width_m:g} {world.height_m:g} 1\n".encode()}
    for name, points in world.targets.items():
        files[f"target-{name}.conf"] = "".join(f"{x:g} {y:g}\n" for x, y in points).encode()
    return files


def _image_bytes(pixels: np.ndarray, fmt: str) -> bytes:
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format=fmt)
    return out.getvalue()


def _map_yaml(image: str, resolution: float, origin: list[float], **extra: Any) -> bytes:
    doc = {"image": image, "resolution": resolution, "origin": origin, "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196, **extra}
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False).encode()


def _rosmap_of(world: World, resolution: float, fmt: str, given_start: bool) -> Files:
    from .raster import reachable_free, wall_cells

    walls, origin = wall_cells(world, resolution)
    free, _ = reachable_free(world, resolution)
    pixels = np.where(free, 254, np.where(walls, 0, 205)).astype(np.uint8)[::-1]
    image = f"{world.name}.{fmt.lower()}"
    extra = {"start": [world.start.x, world.start.y, world.start.theta]} if given_start else {}
    return {"map.yaml": _map_yaml(image, resolution, [float(origin[0]), float(origin[1]), 0.0], **extra),
            image: _image_bytes(np.ascontiguousarray(pixels), fmt)}


def _tiny_rosmap(bits16: bool) -> Files:
    px = np.full((10, 12), 0, dtype=np.uint8)
    px[1:9, 1:11] = 254
    px[4:6, 5:7] = 205
    if bits16:
        return {"map.yaml": _map_yaml("tiny16.pgm", 0.5, [-1.0, 2.0, 0.3], mode="scale"),
                "tiny16.pgm": _image_bytes(px.astype(np.uint16) * 257, "PPM")}
    return {"map.yaml": _map_yaml("tiny.png", 0.5, [0.0, 0.0, 0.0], name="tiny"), "tiny.png": _image_bytes(px, "PNG")}


def seed_inputs(fmt: str) -> list[tuple[str, Files, str]]:
    """(seed name, files, name to load) of the valid inputs a format's mutants start from."""
    worlds = _seed_worlds()
    if fmt == "native":
        return [("tiny", {"world.yaml": TINY_NATIVE}, "world.yaml")] + [
            (w.name, {"world.yaml": _trimmed_native(w.name)}, "world.yaml") for w in worlds]
    if fmt == "menge":
        tiny = {"tinyS.xml": TINY_MENGE, "dimensions.conf": b"12 9 0.5\n", "target-a.conf": b"6.5 2\n8 7.25\n",
                "target-b.conf": b"# x y\n1 1\n3\t4\n"}
        return [("tiny", tiny, "tinyS.xml")] + [
            (w.name, {f"{w.name}S.xml": _menge_xml(w), **_conf_files(w)}, f"{w.name}S.xml") for w in worlds[:2]]
    small = [w for w in worlds if w.name in ("t-junction", "corridor")]
    return [("tiny-png", _tiny_rosmap(False), "map.yaml"), ("tiny-16bit-pgm", _tiny_rosmap(True), "map.yaml")] + [
        (f"{w.name}-{fmt_}", _rosmap_of(w, 0.2, fmt_, given_start=k == 0), "map.yaml")
        for k, (w, fmt_) in enumerate(zip(small, ("PPM", "PNG")))]


# -- generic byte and line mutations ----------------------------------------------------------------

def _flip_bytes(rng: random.Random, data: bytes, head: int | None = None) -> bytes:
    if not data:
        return bytes([rng.randrange(256)])
    buf = bytearray(data)
    span = min(len(buf), head) if head else len(buf)
    for _ in range(rng.randint(1, 4)):
        k = rng.randrange(span)
        buf[k] = buf[k] ^ (1 << rng.randrange(8)) if rng.random() < 0.7 else rng.randrange(256)
    return bytes(buf)


def _lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True) or [b""]


def text_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """One byte- or line-level change to any file."""
    lines = _lines(data)
    k = rng.randrange(len(lines))
    kind = rng.choice(("flip", "truncate", "delete-line", "duplicate-line", "swap-lines", "garbage",
                       "weird-number", "weird-number", "weird-number", "empty"))
    if kind == "flip":
        return kind, _flip_bytes(rng, data)
    if kind == "truncate":
        return kind, data[:rng.randrange(len(data) + 1)]
    if kind == "delete-line":
        return kind, b"".join(lines[:k] + lines[k + 1:])
    if kind == "duplicate-line":
        return kind, b"".join(lines[:k + 1] + lines[k:])
    if kind == "swap-lines":
        j = rng.randrange(len(lines))
        lines[k], lines[j] = lines[j], lines[k]
        return kind, b"".join(lines)
    if kind == "garbage":
        at = rng.randrange(len(data) + 1)
        return kind, data[:at] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 12))) + data[at:]
    if kind == "weird-number":
        found = list(_NUMBER.finditer(data))
        if found:
            m = rng.choice(found)
            token = rng.choice(WEIRD_NUMBERS)
            return f"number->{token!r}", data[:m.start()] + token.encode() + data[m.end():]
        return kind, data
    return kind, b""


# -- YAML mutations (native worlds, the map_server side of ROS maps) ------------------------------

def _yaml_slots(doc: Any, limit: int = 4000) -> list[tuple[Any, Any, str]]:
    """(container, key, dotted path) for every value in the document, breadth first."""
    out: list[tuple[Any, Any, str]] = []
    queue = [(doc, "")]
    while queue and len(out) < limit:
        node, where = queue.pop(0)
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, value in items:
            path = f"{where}.{key}" if isinstance(node, dict) else f"{where}[{key}]"
            out.append((node, key, path.lstrip(".")))
            queue.append((value, path))
    return out


def yaml_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """One change to the parsed document: a value deleted, retyped, scaled, repeated or nested."""
    doc = yaml.load(data, Loader=_Loader)
    slots = _yaml_slots(doc)
    if not slots:
        return text_mutation(rng, data)
    top = [s for s in slots if s[0] is doc]
    kind = rng.choice(("delete", "delete-top", "wrong-value", "wrong-value", "wrong-value", "scale",
                       "duplicate", "wrap", "deep-nesting"))
    node, key, where = rng.choice(top if kind == "delete-top" else slots)
    value = node[key]
    if kind in ("delete", "delete-top"):
        del node[key]
        kind = "delete"
    elif kind == "wrong-value":
        node[key] = rng.choice(WEIRD_VALUES)
        kind = f"value->{node[key]!r}"[:40]
    elif kind == "scale":
        factor = rng.choice((1e6, 1e12, -1.0, 1e-9, 1e300, 0.0))
        node[key] = value * factor if isinstance(value, (int, float)) and not isinstance(value, bool) else factor
        kind = f"scale*{factor:g}"
    elif kind == "duplicate" and isinstance(node, list):
        node.insert(key, value)
    elif kind == "wrap":
        node[key] = [value] if rng.random() < 0.5 else {"value": value}
    else:  # a value nested thousands of lists deep, written as text (dumping it would recurse)
        node[key] = "__DEEP__"
        text = yaml.dump(doc, Dumper=_Dumper, sort_keys=False).encode()
        return f"deep-nesting@{where}", text.replace(b"__DEEP__", b"[" * 3000 + b"]" * 3000, 1)
    return f"{kind}@{where}", yaml.dump(doc, Dumper=_Dumper, sort_keys=False).encode()


# -- XML mutations (Menge scenes) -----------------------------------------------------------------

def xml_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """One change to the element tree: an element removed or repeated, an attribute dropped or
    given a wrong value, a tag renamed."""
    root = ET.fromstring(data)
    parents = [(p, c) for p in root.iter() for c in p]
    if not parents:
        return text_mutation(rng, data)
    parent, child = rng.choice(parents)
    kind = rng.choice(("remove-element", "duplicate-element", "drop-attribute", "bad-attribute",
                       "bad-attribute", "bad-attribute", "rename-tag", "empty-element", "encoding"))
    if kind == "drop-attribute" and child.attrib:
        del child.attrib[rng.choice(sorted(child.attrib))]
    elif kind == "bad-attribute" and child.attrib:
        key = rng.choice(sorted(child.attrib))
        child.set(key, rng.choice(WEIRD_NUMBERS))
        kind = f"{child.tag}@{key}->{child.get(key)!r}"
    elif kind == "duplicate-element":
        parent.insert(list(parent).index(child), child)
    elif kind == "rename-tag":
        child.tag = rng.choice(("Obstacle", "Vertex", "Agent", "AgentGroup", "ObstacleSet", "Junk"))
    elif kind == "empty-element":
        child.clear()
    elif kind == "encoding":
        name = rng.choice(("UTF-9", "utf-16", "latin-1", "ascii", "ebcdic", ""))
        return f"encoding-{name}", f'<?xml version="1.0" encoding="{name}"?>\n'.encode() + ET.tostring(root)
    else:
        parent.remove(child)
        kind = f"remove-{child.tag}"
    return kind, b'<?xml version="1.0"?>\n' + ET.tostring(root)


# -- image mutations (ROS maps) -------------------------------------------------------------------

def _pgm_header(data: bytes) -> re.Match | None:
    return re.match(rb"(P\d)(\s+)(\d+)(\s+)(\d+)(\s+)(\d+)(\s)", data)


def _png_chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def _reencode(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """The same picture in another mode or file format (content, not the name, tells PIL which)."""
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        im.load()
        grey = im.convert("L")
    mode, fmt = rng.choice((("1", "PNG"), ("LA", "PNG"), ("P", "PNG"), ("RGB", "PNG"), ("RGBA", "PNG"),
                            ("I;16", "PNG"), ("I", "TIFF"), ("F", "TIFF"), ("L", "BMP"), ("P", "GIF"),
                            ("CMYK", "TIFF"), ("L", "JPEG"), ("RGB", "PPM"), ("L", "TIFF")))
    if mode == "F" and rng.random() < 0.5:  # a float image with NaN and inf in it
        arr = np.asarray(grey, dtype=np.float32).copy()
        arr.flat[rng.randrange(arr.size)] = rng.choice((np.nan, np.inf, -np.inf, 1e30))
        out_im = Image.fromarray(arr, mode="F")
    elif mode in ("I;16", "I"):
        out_im = Image.fromarray(np.asarray(grey, dtype=np.int32 if mode == "I" else np.uint16) * 257)
    else:
        out_im = grey.convert(mode)
    out = io.BytesIO()
    out_im.save(out, format=fmt)
    return f"reencode-{mode}-{fmt}", out.getvalue()


def image_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    """One change to an image file: its header, its size fields, its bytes, its encoding."""
    kind = rng.choice(("flip-header", "flip", "truncate", "garbage-header", "size", "size", "size",
                       "maxval", "magic", "reencode", "reencode", "empty", "text"))
    header = _pgm_header(data)
    if kind == "flip-header":
        return kind, _flip_bytes(rng, data, head=32)
    if kind == "flip":
        return kind, _flip_bytes(rng, data)
    if kind == "truncate":
        return kind, data[:rng.randrange(len(data) + 1)]
    if kind == "garbage-header":
        n = rng.randint(1, 16)
        return kind, bytes(rng.randrange(256) for _ in range(n)) + data[n:]
    if kind == "reencode":
        try:
            return _reencode(rng, data)
        except Exception:  # noqa: BLE001 - an earlier mutation already broke the image
            return "flip", _flip_bytes(rng, data)
    if kind == "empty":
        return kind, b""
    if kind == "text":
        return kind, b"image: not.pgm\nresolution: 0.05\n"
    if data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR" and len(data) >= 33:
        w, h = struct.unpack(">II", data[16:24])
        w2, h2 = rng.choice(((0, h), (w, 0), (w * 2, h), (w, h + 1), (1, 1), (100000, 100000),
                             (2 ** 31 - 1, 2 ** 31 - 1), (h, w)))
        depth_etc = data[24:29] if kind != "maxval" else bytes([16, 0, 0, 0, 0])  # 16-bit grey
        ihdr = struct.pack(">II", min(w2, 2 ** 32 - 1), min(h2, 2 ** 32 - 1)) + depth_etc
        return f"png-{kind}-{w2}x{h2}", data[:8] + _png_chunk(b"IHDR", ihdr) + data[33:]
    if header is None:
        return "flip", _flip_bytes(rng, data)
    magic, w, h, maxval = header.group(1), int(header.group(3)), int(header.group(5)), int(header.group(7))
    if kind == "size":
        w, h = rng.choice(((0, h), (w, 0), (w * 2, h), (w, h + 1), (w - 1, h), (99999, 99999),
                           (10 ** 9, 10 ** 9), (h, w), (1, 1)))
        kind = f"pgm-size-{w}x{h}"
    elif kind == "maxval":
        maxval = rng.choice((0, 1, 15, 256, 65535, 65536, 10 ** 6))
        kind = f"pgm-maxval-{maxval}"
    else:
        magic = rng.choice((b"P1", b"P2", b"P3", b"P4", b"P6", b"P7", b"PF", b"Pf", b"P9"))
        kind = f"pgm-magic-{magic.decode()}"
    return kind, b"%s\n%d %d\n%d\n" % (magic, w, h, maxval) + data[header.end():]


# -- one input ------------------------------------------------------------------------------------

def _mutate(fmt: str, rng: random.Random, files: Files, main: str) -> str:
    """Apply one mutation to one file of the input, in place; returns what was done."""
    side = [n for n in files if n.endswith(".conf")]
    if fmt == "rosmap-image":
        name = next(n for n in files if not n.endswith(".yaml"))
        mutator = image_mutation
    elif fmt == "menge" and side and rng.random() < 0.2:
        name = rng.choice(side)
        if rng.random() < 0.2:
            del files[name]
            return f"{name}:deleted"
        mutator = text_mutation
    else:
        name = main
        structured = yaml_mutation if fmt in ("native", "rosmap-yaml") else xml_mutation
        mutator = structured if rng.random() < 0.6 else text_mutation
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            kind, files[name] = mutator(rng, files[name])
    except Exception:  # noqa: BLE001 - an earlier mutation left a file this mutator cannot parse
        kind, files[name] = "flip", _flip_bytes(rng, files[name])
    return f"{name}:{kind}"


def _unusable(world: World) -> str:
    """Why a world that loaded could not be used, or ''."""
    seg = np.asarray(world.segments)
    if seg.ndim != 2 or seg.shape[1] != 4 or len(seg) == 0 or not np.isfinite(seg).all():
        return f"segments are not a finite (N, 4) array: shape {seg.shape}"
    xmin, ymin, xmax, ymax = world.bounds
    if not all(math.isfinite(v) for v in world.bounds) or not (xmin < xmax and ymin < ymax):
        return f"bounds {world.bounds} are not a finite box"
    if max(xmax - xmin, ymax - ymin) > MAX_EXTENT_M or max(map(abs, world.bounds)) > MAX_COORDINATE_M:
        return f"bounds {world.bounds} exceed {MAX_EXTENT_M:g} m or lie beyond {MAX_COORDINATE_M:g} m"
    if not all(math.isfinite(v) for v in (world.start.x, world.start.y, world.start.theta)):
        return f"start {world.start} is not finite"
    return ""


def _where(exc: BaseException) -> str:
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if "/worlds/" in f.filename]
    f = frames[-1] if frames else traceback.extract_tb(exc.__traceback__)[-1]
    return f"{Path(f.filename).name}:{f.lineno}"


def run_one(folder: Path, files: Files, main: str) -> tuple[str, str]:
    """Write the input into `folder` (emptied first), load it; (outcome, detail)."""
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    for name, data in files.items():
        (folder / name).write_bytes(data)
    target = folder / main if main else folder
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            world = load_world(target)
    except WorldError as exc:
        # Clear: it names a file of this input, a field and the problem, on one line.
        named = str(exc.path).startswith(str(folder)) and exc.field and exc.problem
        return ("clear_error", str(exc)) if named and "\n" not in str(exc) else ("other", f"unclear {exc!r}")
    except Exception as exc:  # noqa: BLE001 - any other exception is what the fuzzer looks for
        return "other", f"{exc!r}"[:300] + f" at {_where(exc)}"
    why = _unusable(world)
    return ("other", f"loaded an unusable world: {why}") if why else ("loaded", "")


def fuzz_format(fmt: str, inputs: int, seed: int, workdir: Path) -> dict:
    """`inputs` mutants of one format's seeds, loaded one by one; the counts of fuzz_importers."""
    rng = random.Random(f"{seed}:{fmt}")
    seeds = seed_inputs(fmt)
    counts = {"tried": 0, "loaded": 0, "clear_error": 0, "other": 0, "failures": []}
    t0 = time.perf_counter()
    for k in range(inputs):
        seed_name, seed_files, main = rng.choice(seeds)
        files = dict(seed_files)
        steps = [_mutate(fmt, rng, files, main) for _ in range(rng.choice((1, 1, 1, 2, 3)))]
        if fmt == "menge" and rng.random() < 0.1:
            main = ""  # load the scene's folder
        outcome, detail = run_one(workdir / fmt / f"{k:05d}", files, main)
        counts["tried"] += 1
        counts[outcome] += 1
        if outcome == "other" and len(counts["failures"]) < FAILURE_EXAMPLES:
            counts["failures"].append({"format": fmt, "input": k, "seed": seed_name,
                                       "mutation": " + ".join(steps), "exception": detail})
    counts["seconds"] = round(time.perf_counter() - t0, 3)
    return counts


def fuzz_importers(inputs_per_format: int = 300, seed: int = 0, workdir: Path | None = None) -> dict:
    """Fuzz every importer with `inputs_per_format` mutants each; {format: counts}.

    Counts: tried, loaded, clear_error, other, seconds, and up to FAILURE_EXAMPLES failures
    ({format, input, seed, mutation, exception}). Files are written under `workdir` (a
    temporary folder, removed afterwards, when None).
    """
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="worlds-fuzz-") as tmp:
            return fuzz_importers(inputs_per_format, seed, Path(tmp))
    return {fmt: fuzz_format(fmt, inputs_per_format, seed, Path(workdir)) for fmt in FORMATS}


def format_table(results: dict) -> str:
    rows = [f"{'format':<14}{'tried':>7}{'loaded':>8}{'clear_error':>13}{'other':>7}{'seconds':>9}"]
    total = {key: 0 for key in ("tried", "loaded", "clear_error", "other")}
    for fmt, c in results.items():
        rows.append(f"{fmt:<14}{c['tried']:>7}{c['loaded']:>8}{c['clear_error']:>13}{c['other']:>7}"
                    f"{c['seconds']:>9.2f}")
        for key in total:
            total[key] += c[key]
    rows.append(f"{'total':<14}{total['tried']:>7}{total['loaded']:>8}{total['clear_error']:>13}"
                f"{total['other']:>7}{sum(c['seconds'] for c in results.values()):>9.2f}")
    for c in results.values():
        for f in c["failures"]:
            rows.append(f"FAIL {f['format']} #{f['input']} (seed {f['seed']}): {f['mutation']}\n     {f['exception']}")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m worlds.fuzz", description=__doc__.split("\n\n")[0])
    ap.add_argument("--inputs", type=int, default=300, help="mutated inputs per format (default 300)")
    ap.add_argument("--seed", type=int, default=0, help="the fuzzer's seed (default 0)")
    ap.add_argument("--workdir", type=Path, default=None, help="keep the inputs here (default: a temporary folder)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = fuzz_importers(args.inputs, args.seed, args.workdir)
    print(format_table(results))
    print(f"took {time.perf_counter() - t0:.1f} s")
    return 1 if any(c["other"] for c in results.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
