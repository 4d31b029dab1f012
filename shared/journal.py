"""Append-only journals: msgpack maps, one per record, flushed as written.

A service that can be killed at any moment writes what it must not forget here; a killed
writer leaves every record but perhaps a partial last one, which `records` ignores. The
records' meaning belongs to each service (the arbiter's task position, the advisors'
requests answered); this module only writes and reads them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import msgpack


class Journal:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "ab")

    def write(self, kind: str, **fields) -> None:
        self._f.write(msgpack.packb({"t": kind, **fields}, use_bin_type=True))
        self._f.flush()

    def close(self) -> None:
        self._f.close()


def records(path: str | Path) -> Iterator[object]:
    """Every complete record in order (nothing when the file is missing or empty)."""
    path = Path(path)
    if not path.is_file():
        return
    unpacker = msgpack.Unpacker(raw=False, strict_map_key=False)
    unpacker.feed(path.read_bytes())
    try:
        yield from unpacker
    except (msgpack.UnpackException, ValueError):
        return  # a partial last record: the writer died writing it
