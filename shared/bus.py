"""The one way to open a Zenoh session, and what sessions do with it: requests, liveliness.

Embedded default: peers on loopback with explicit endpoints and multicast scouting off, so a
run never meets strangers on the LAN. Compose: clients of a router (`eclipse/zenoh`).

Every key lives under `semaforr/<run_id>/`; the table of keys is `shared.keys`.
"""

from __future__ import annotations

import atexit
import json
import logging
import os
import threading
import time

import zenoh

from .config import BusConfig
from .keys import PREFIX, Keys  # noqa: F401  (Keys: the bus's names for one run's keys)

log = logging.getLogger("semaforr.bus")

MSGPACK = zenoh.Encoding("application/msgpack")
DEFAULT_PORT = 7447
DEFAULT_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"


def zenoh_config(bus: BusConfig) -> zenoh.Config:
    """Build the session config: explicit endpoints, multicast scouting off unless asked."""
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps(bus.mode))
    listen = list(bus.listen)
    if bus.mode == "peer" and not listen:
        # Peers do not relay for each other (Zenoh >= 1.9): every peer listens on a loopback port
        # of its own, and gossip over the links it has tells the others where, so the peers of a
        # run form a full mesh without multicast.
        listen = ["tcp/127.0.0.1:0"]
    cfg.insert_json5("listen/endpoints", json.dumps(listen))
    cfg.insert_json5("connect/endpoints", json.dumps(list(bus.connect)))
    # a peer whose endpoint is not listening yet (services started together) tries again soon:
    # Zenoh's default waits 1 s, then 2, then 4
    cfg.insert_json5("connect/retry", json.dumps({"period_init_ms": 50, "period_max_ms": 500,
                                                  "period_increase_factor": 1.5}))
    cfg.insert_json5("scouting/multicast/enabled", "true" if bus.multicast_scouting else "false")
    if bus.security:  # this service's user, password and TLS files (docs/SECURITY.md)
        from .security import apply_client, load_security
        apply_client(cfg, load_security(bus.security), bus.service)
    return cfg


def open_session(bus: BusConfig) -> zenoh.Session:
    """Open a session. A client whose router is not up yet retries until `connect_timeout_s`
    (compose starts services in any order; a peer retries by itself in the background)."""
    deadline = time.monotonic() + bus.connect_timeout_s
    while True:
        try:
            return zenoh.open(zenoh_config(bus))
        except zenoh.ZError as exc:
            if bus.mode != "client" or time.monotonic() >= deadline:
                raise ConnectionError(f"cannot open a Zenoh {bus.mode} session to {bus.connect}: {exc}") from None
            time.sleep(0.2)


def wait_for_liveliness(session: zenoh.Session, key: str, timeout_s: float) -> bool:
    """Block until a liveliness token matching `key` is seen (or time out).

    A connected peer does not mean its queryables are known yet: waiting on the server's token
    before the first request avoids a first get that silently finds nobody.
    """
    seen = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            seen.set()

    sub = session.liveliness().declare_subscriber(key, on_sample, history=True)
    try:
        return seen.wait(timeout_s)
    finally:
        sub.undeclare()


def reply(query: zenoh.Query, msg) -> None:
    """Answer a query with one message (msgpack), or with the bytes of one already encoded."""
    from .messages import encode

    query.reply(query.key_expr, msg if isinstance(msg, bytes) else encode(msg), encoding=MSGPACK)


def undeclare_all(*entities) -> None:
    """Undeclare tokens, queryables, subscribers and publishers (lists are flattened)."""
    for e in entities:
        for item in (e if isinstance(e, (list, tuple)) else [e]):
            item.undeclare()


class RequestTimeout(TimeoutError):
    pass


def flush(session: zenoh.Session, queryable_key: str, timeout_s: float = 2.0) -> bool:
    """Make sure what this session put has left it before it closes: a round trip to a
    queryable behind the same link comes back only after the puts queued before it went out
    (a put right before `close()` can otherwise be lost). False if nobody answered."""
    try:
        request(session, queryable_key, b"", timeout_s)
        return True
    except (RequestTimeout, RuntimeError):
        return False


class ServiceGone(RuntimeError):
    """A service this one cannot go on without lost its liveliness and did not come back in time."""


class Presence:
    """Who is up, from liveliness tokens: each watched service's token appearing and going, and
    the faults seen (when a service was lost, at which step, and how long until it was back).

    `generation(name)` counts the token's appearances, so a client knows a service restarted
    (and lost what it was sent) even when it missed the gap."""

    def __init__(self, session: zenoh.Session, run_id: str, services, step=lambda: -1, warn: bool = True):
        """`warn`: a service lost or back is a warning (a launcher, which sees its processes
        exit, logs it at debug level: every run's explorer and arbiter leave when done)."""
        self.step = step
        self._say = log.warning if warn else log.debug
        self.cond = threading.Condition()
        self.alive: dict[str, bool] = {s: False for s in services}
        self.generations: dict[str, int] = {s: 0 for s in services}
        self.lost_at: dict[str, tuple[float, int]] = {}
        self.faults: list[dict] = []
        self.retired: set[str] = set()
        self._subs = [session.liveliness().declare_subscriber(f"{PREFIX}/{run_id}/{s}/alive", self._watch(s),
                                                              history=True) for s in services]

    def _watch(self, service: str):
        def on_sample(sample: zenoh.Sample) -> None:
            up = sample.kind == zenoh.SampleKind.PUT
            with self.cond:
                if up == self.alive[service]:
                    return
                self.alive[service] = up
                now = time.monotonic()
                if up:
                    self.generations[service] += 1
                    if service in self.lost_at:
                        t, step = self.lost_at.pop(service)
                        self.faults.append({"service": service, "lost_at_step": step,
                                            "back_after_s": round(now - t, 3), "back_at_step": self.step()})
                        self._say("%s is back after %.2f s", service, now - t)
                elif self.generations[service] and service not in self.retired:
                    self.lost_at[service] = (now, self.step())
                    self._say("%s is gone (liveliness lost) at step %d", service, self.step())
                self.cond.notify_all()
        return on_sample

    def retire(self, service: str) -> None:
        """The service's work is done (the explorer's final skeleton is in): its going is no fault."""
        with self.cond:
            self.retired.add(service)
            self.lost_at.pop(service, None)

    def is_alive(self, service: str) -> bool:
        with self.cond:
            return self.alive[service]

    def generation(self, service: str) -> int:
        with self.cond:
            return self.generations[service]

    def lost_for(self, service: str) -> float:
        """Seconds since the service was lost (0 while it is up or was never seen)."""
        with self.cond:
            t = self.lost_at.get(service)
            return 0.0 if t is None else time.monotonic() - t[0]

    def wait(self, service: str, timeout_s: float) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: self.alive[service], timeout_s)

    def wait_lost(self, service: str, timeout_s: float) -> bool:
        """True once the service is seen gone (a request that found nobody may beat the news)."""
        with self.cond:
            return self.cond.wait_for(lambda: not self.alive[service], timeout_s)

    def report(self) -> list[dict]:
        """Every fault: back ones with their gap, and the ones still open (`back_after_s` None)."""
        with self.cond:
            now = time.monotonic()
            still = [{"service": s, "lost_at_step": step, "back_after_s": None, "lost_for_s": round(now - t, 3)}
                     for s, (t, step) in self.lost_at.items()]
            return [dict(f) for f in self.faults] + still

    def undeclare(self) -> None:
        undeclare_all(self._subs)


TRACE_ENV = "SEMAFORR_TRACE"
_TRACE: list | None = [] if os.environ.get(TRACE_ENV) else None  # timestamps, when asked for


def trace(kind: str, name, *times_ns: int) -> None:
    """With `SEMAFORR_TRACE=PREFIX` in the environment, keep (kind, name, times...) and write
    them all to PREFIX.<pid>.json at exit: how docs/eval/zenoh-profile.md times each hop of a
    decision across processes (CLOCK_MONOTONIC, which every process on a machine shares;
    `docs/eval/zenoh_profile.py hops PREFIX` reads them). Off, it costs one test per call."""
    if _TRACE is not None:
        _TRACE.append((kind, name, *times_ns))


def now_ns() -> int:
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def stamp() -> int:
    """`now_ns()` while tracing, else 0 (no clock read on an untraced hot path)."""
    return now_ns() if _TRACE is not None else 0


def _write_trace() -> None:
    if _TRACE:
        with open(f"{os.environ[TRACE_ENV]}.{os.getpid()}.json", "w", encoding="utf-8") as f:
            json.dump(_TRACE, f)


if _TRACE is not None:
    atexit.register(_write_trace)


def request(session: zenoh.Session, key: str, payload: bytes, timeout_s: float) -> bytes:
    """One get with one expected reply; raises RequestTimeout or RuntimeError on an error reply."""
    deadline = time.monotonic() + timeout_s
    t0 = stamp()
    replies = session.get(key, payload=payload, encoding=MSGPACK, timeout=timeout_s)
    for reply in replies:
        if reply.ok is not None:
            if _TRACE is not None:
                trace("request", key.rsplit("/", 2)[-2] + "/" + key.rsplit("/", 1)[-1], t0, now_ns())
            return bytes(reply.ok.payload.to_bytes())
        raise RuntimeError(f"{key}: error reply: {reply.err.payload.to_bytes()!r}")
    waited = timeout_s - max(0.0, deadline - time.monotonic())
    raise RequestTimeout(f"{key}: no reply within {waited:.1f} s (is the service running on this run id?)")
