"""Garbage for the bus: seeded mutations of valid messages, the ones a receiver must refuse.

`mutants(msg, rng)` yields (mutation, payload) from one valid message: truncated msgpack,
random and flipped bytes, a field of the wrong type, NaN and infinite numbers and ranges,
huge arrays, unknown schema versions, negative step numbers, unknown and missing fields,
another kind, not a map, nesting deeper than any decoder should follow. `garbage` keeps only
the payloads that `shared.messages.decode` refuses (a mutation can leave a message valid;
that is not bad input, and sending it would be a different test).
"""

from __future__ import annotations

import random
from typing import Iterator

import msgpack
import numpy as np

from .messages import MessageError, decode, encode

MUTATIONS = ("truncate", "random_bytes", "flip_bytes", "wrong_type", "nan", "infinite", "nan_ranges", "huge_array",
             "unknown_version", "negative_step", "unknown_field", "missing_field", "wrong_kind", "empty",
             "not_a_map", "deep_nesting", "huge_string")
WRONG = [None, True, -1, 2**64 - 1, 3.5, "x", b"\x00\x01", [1, 2], {"a": 1}]


def _body(msg) -> dict:
    return msgpack.unpackb(encode(msg), raw=False)


def _pack(body) -> bytes:
    return msgpack.packb(body, use_bin_type=True)


def _paths(body, prefix=()) -> list[tuple]:
    """Every (nested) field path of a message body, lists entered at their first item."""
    out = []
    if isinstance(body, dict):
        for k, v in body.items():
            if prefix == () and k in ("kind", "v"):
                continue
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(body, list) and body:
        out += _paths(body[0], prefix + (0,))
    return out


def _set(body, path, value):
    node = body
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _get(body, path):
    node = body
    for p in path:
        node = node[p]
    return node


def mutants(msg, rng: random.Random) -> Iterator[tuple[str, bytes]]:
    """An endless stream of mutations of `msg` (each kind in turn, details drawn from `rng`)."""
    valid = encode(msg)
    body = _body(msg)
    paths = _paths(body)
    floats = [p for p in paths if isinstance(_get(body, p), float)]
    ints = [p for p in paths if isinstance(_get(body, p), int) and not isinstance(_get(body, p), bool)]
    steps = [p for p in paths if p[-1] in ("step", "first_step", "last_step", "version", "size", "index")]
    blobs = [p for p in paths if isinstance(_get(body, p), bytes)]
    lists = [p for p in paths if isinstance(_get(body, p), list)]
    while True:
        for kind in MUTATIONS:
            b = _body(msg)
            if kind == "truncate":
                yield kind, valid[:rng.randrange(0, max(1, len(valid)))]
            elif kind == "random_bytes":
                yield kind, bytes(rng.getrandbits(8) for _ in range(rng.randrange(1, 200)))
            elif kind == "flip_bytes":
                data = bytearray(valid)
                for _ in range(rng.randrange(1, 9)):
                    data[rng.randrange(len(data))] = rng.getrandbits(8)
                yield kind, bytes(data)
            elif kind == "wrong_type" and paths:
                p = rng.choice(paths)
                value = rng.choice([w for w in WRONG if type(w) is not type(_get(b, p))])
                _set(b, p, value)
                yield kind, _pack(b)
            elif kind in ("nan", "infinite") and floats:
                _set(b, rng.choice(floats), float("nan") if kind == "nan" else rng.choice([float("inf"), -float("inf")]))
                yield kind, _pack(b)
            elif kind == "nan_ranges" and blobs:
                p = rng.choice(blobs)
                raw = np.frombuffer(_get(b, p), dtype="<f4").copy() if len(_get(b, p)) % 4 == 0 else np.zeros(4, "<f4")
                if raw.size == 0:
                    raw = np.zeros(4, "<f4")
                raw[rng.randrange(raw.size)] = rng.choice([np.nan, np.inf, -np.inf])
                _set(b, p, raw.tobytes())
                yield kind, _pack(b)
            elif kind == "huge_array":
                if lists and rng.random() < 0.5:
                    _set(b, rng.choice(lists), [0] * 1_100_000)
                elif blobs:
                    _set(b, rng.choice(blobs), b"\x00" * (4 * 100_001 + rng.choice([0, 1, 2, 3])))
                else:
                    b["extra"] = [0] * 1_100_000
                yield kind, _pack(b)
            elif kind == "unknown_version":
                b["v"] = rng.choice([0, 2, 7, 99, -1, "1", None])
                yield kind, _pack(b)
            elif kind == "negative_step" and (steps or ints):
                _set(b, rng.choice(steps or ints), -rng.randrange(1, 10**6))
                yield kind, _pack(b)
            elif kind == "unknown_field":
                b[rng.choice(["zz", "step2", "__class__", ""])] = 1
                yield kind, _pack(b)
            elif kind == "missing_field" and paths:
                p = rng.choice([q for q in paths if len(q) == 1] or paths)
                node = _get(b, p[:-1]) if len(p) > 1 else b
                if isinstance(node, dict):
                    del node[p[-1]]
                yield kind, _pack(b)
            elif kind == "wrong_kind":
                b["kind"] = rng.choice(["view", "act", "", None, 5, "plan_request", "x" * 300])
                yield kind, _pack(b)
            elif kind == "empty":
                yield kind, b""
            elif kind == "not_a_map":
                yield kind, _pack(rng.choice([[1, 2, 3], 7, "view", None, b"\x00"]))
            elif kind == "deep_nesting":
                nested: object = 0
                for _ in range(rng.choice([600, 5000])):
                    nested = [nested]
                try:
                    yield kind, _pack({**b, "pose": nested})
                except (ValueError, msgpack.PackValueError):  # the packer's own depth limit
                    yield kind, b"\x91" * 100_000 + b"\x00"  # the same thing, hand-packed
            elif kind == "huge_string" and paths:
                strs = [p for p in paths if isinstance(_get(b, p), str)] or paths
                _set(b, rng.choice(strs), "x" * rng.choice([10_000, 2_000_000]))
                yield kind, _pack(b)


def garbage(msg, n: int, seed: int = 0) -> list[tuple[str, bytes]]:
    """`n` payloads that must be refused by `decode(payload, type(msg))`, from `mutants`."""
    rng = random.Random(seed)
    cls = type(msg)
    out: list[tuple[str, bytes]] = []
    for tries, (kind, payload) in enumerate(mutants(msg, rng)):
        if len(out) >= n or tries > 50 * n:
            break
        try:
            decode(payload, cls)
        except MessageError:
            out.append((kind, payload))
    return out
