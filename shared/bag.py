"""Recordings of the bus: every sample of a run in an MCAP file (the format of ROS 2 bags and
Foxglove), written so a crash loses at most the last chunk and read back even without a footer.

Layout (profile `semaforr`):
- one channel per key expression; the topic is the full key (`semaforr/<run_id>/sim/view`);
  `message_encoding` is `msgpack` for the message contract (`shared.messages`), `json` for the
  run's result, or the Zenoh encoding as a string; channel metadata `zenoh_encoding` and `kind`
  (`put`, or `liveliness` for a token appearing or going, whose payload is `put` or `delete`);
- no schemas (schema id 0): a payload decodes with `shared.messages.decode` by its `kind` field;
- `log_time` is when the recorder took the sample (ns since the epoch), `publish_time` the
  Zenoh timestamp when the sample has one, `sequence` the sample's number in the file;
- one metadata record `semaforr` with the run id and the recorder's start time.

Any MCAP tool reads it (`mcap info`, Foxglove Studio, `mcap.reader.make_reader`); `read_bag`
also reads a file whose writer died (no summary, a partial last record).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Iterable, Iterator

PROFILE = "semaforr"
CHUNK_BYTES = 64 * 1024  # a crash loses at most one unfinished chunk


@dataclass(frozen=True)
class BagSample:
    key: str
    payload: bytes
    encoding: str  # the MCAP message encoding: msgpack, json, or Zenoh's own string
    log_time_ns: int
    publish_time_ns: int
    kind: str = "put"  # put | liveliness
    sequence: int = 0

    def name(self, run_id: str) -> str:
        """The key below `semaforr/<run_id>/` (e.g. `sim/view`)."""
        prefix = f"semaforr/{run_id}/"
        return self.key[len(prefix):] if self.key.startswith(prefix) else self.key


def puts(samples: Iterable[BagSample]) -> Iterator[tuple[str, BagSample]]:
    """(name below `semaforr/<run>/`, sample) of every put sample (not liveliness changes)."""
    for s in samples:
        if s.kind == "put":
            yield "/".join(s.key.split("/")[2:]), s


def mcap_encoding(zenoh_encoding: str) -> str:
    z = zenoh_encoding.split(";")[0]
    return {"application/msgpack": "msgpack", "application/json": "json", "text/json": "json"}.get(z, z or "zenoh/bytes")


class BagWriter:
    """Append samples to an MCAP file; `close()` writes the summary and footer."""

    def __init__(self, path: str | Path, run_id: str, started_ns: int):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=CHUNK_BYTES, compression=CompressionType.NONE)
        self._writer.start(profile=PROFILE, library="semaforr")
        self._writer.add_metadata("semaforr", {"run_id": run_id, "started_ns": str(started_ns)})
        self._channels: dict[tuple[str, str, str], int] = {}
        self.count = 0
        self.closed = False

    def write(self, key: str, payload: bytes, zenoh_encoding: str, log_time_ns: int, publish_time_ns: int = 0,
              kind: str = "put") -> None:
        enc = "liveliness" if kind == "liveliness" else mcap_encoding(zenoh_encoding)
        ch = self._channels.get((key, enc, kind))
        if ch is None:
            ch = self._writer.register_channel(key, enc, 0, {"zenoh_encoding": zenoh_encoding, "kind": kind})
            self._channels[(key, enc, kind)] = ch
        self._writer.add_message(ch, log_time_ns, bytes(payload), publish_time_ns or log_time_ns, self.count)
        self.count += 1

    def flush(self) -> None:
        """Push finished chunks to the disk (the open chunk stays in memory until it fills)."""
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._writer.finish()
            self._file.close()


def read_bag(path: str | Path, keys: Iterable[str] | None = None) -> Iterator[BagSample]:
    """Every sample in file order (the order the recorder took them). Reads a finished file and
    a crashed writer's file alike: it streams records and stops at a partial last one."""
    from mcap.exceptions import EndOfFile, McapError
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    wanted = None if keys is None else set(keys)
    channels: dict[int, Channel] = {}
    with open(path, "rb") as f:
        reader = StreamReader(f, skip_magic=False, emit_chunks=False)
        try:
            for record in reader.records:
                if isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    ch = channels.get(record.channel_id)
                    if ch is None or (wanted is not None and ch.topic not in wanted):
                        continue
                    yield BagSample(ch.topic, bytes(record.data), ch.message_encoding, record.log_time,
                                    record.publish_time, ch.metadata.get("kind", "put"), record.sequence)
        except (EndOfFile, McapError, ValueError, OSError):
            return  # a writer that died mid-record: everything before it has been read


def bag_info(path: str | Path) -> dict:
    """Samples per key, the time span and the run id: what `semaforr replay --info` prints."""
    from mcap.exceptions import EndOfFile, McapError
    from mcap.records import Metadata
    from mcap.stream_reader import StreamReader

    per_key: dict[str, int] = {}
    first = last = None
    for s in read_bag(path):
        per_key[s.key] = per_key.get(s.key, 0) + 1
        first = s.log_time_ns if first is None else first
        last = s.log_time_ns
    meta: dict[str, str] = {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Metadata) and record.name == "semaforr":
                    meta = dict(record.metadata)
                    break
        except (EndOfFile, McapError, ValueError, OSError):
            pass
    return {"run_id": meta.get("run_id", ""), "samples": sum(per_key.values()), "per_key": dict(sorted(per_key.items())),
            "duration_s": round(((last or 0) - (first or 0)) / 1e9, 3)}
