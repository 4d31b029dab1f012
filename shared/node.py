"""What every service's node shares: the thin Zenoh adapter around a core.

A node opens its session, declares what it publishes, follows and serves (each remembered, and
undeclared by `close()`), answers its `stats` key with its `Counters`, holds its liveliness
token, and serves until `stop()`. Serving a query is written once, in `answer`: decode the
request, call the core, count it (received, served, dropped when it does not decode, refused
when it is not acceptable) and reply, with a refusal the caller's message type can carry when
anything goes wrong. A malformed input never takes a node down.

The simulator, the explorer, the planner, the advisors, the arbiter, the recorder and the
replayer are all `Node`s (`services/<name>/node.py`).
"""

from __future__ import annotations

import contextlib
import logging
import threading
from dataclasses import dataclass
from typing import Callable

import zenoh

from . import bus, keys
from .heap import keep_freed_memory
from .config import Config
from .messages import MessageError, NodeStats, Seen, decode

log = logging.getLogger("semaforr.node")


@dataclass
class Counters:
    """What a node counts of its inputs: received, served, dropped (did not decode), refused
    (decoded but not acceptable), and the last error; served on its `stats` key."""

    received: int = 0
    served: int = 0
    dropped: int = 0
    refused: int = 0
    last_error: str = ""
    step: int = -1  # the newest step taken in (a replay with --lockstep waits on it)

    def count(self, kind: str, error: str = "") -> None:
        setattr(self, kind, getattr(self, kind) + 1)
        if error:
            self.last_error = error

    def stats(self, node: str) -> NodeStats:
        return NodeStats(node=node, received=self.received, served=self.served, dropped=self.dropped,
                         refused=self.refused, last_error=self.last_error, step=self.step)


class Refused(Exception):
    """A request that decoded but cannot be done (another run's, nothing to give yet): counted as
    refused and answered with its message, or with `reply` when the refusal says more."""

    def __init__(self, why: str, reply=None):
        super().__init__(why)
        self.reply = reply


class Node:
    """A service's node. `service` is its owner name in the key table (`shared.keys`)."""

    service = "node"

    def __init__(self, config: Config, run_id: str):
        self.cfg = config
        self.keys = keys.Keys(run_id)
        self.lock = threading.RLock()  # re-entrant: a handler may count what it follows
        self.counters = Counters()
        self.stopped = threading.Event()
        self.session: zenoh.Session | None = None
        self.exit_code = 0
        self._entities: list = []
        self._owns_session = True
        self._sim: bus.Presence | None = None
        self._seen: bus.Presence | None = None
        self._rejoin_s = 30.0

    # -- declaring ------------------------------------------------------------------------------

    def open(self, session: zenoh.Session | None = None) -> zenoh.Session:
        """Open the session (or take one this process already has) and serve `stats`. A node
        decides in Zenoh's threads: their freed memory is kept for the next decision (`shared.heap`)."""
        keep_freed_memory()
        self.session = session if session is not None else bus.open_session(self.cfg.bus)
        self._owns_session = session is None
        if self.service in keys.OWNERS:
            self.queryable(self.keys.stats(self.service), self.on_stats)
        return self.session

    def keep(self, entity):
        self._entities.append(entity)
        return entity

    def publisher(self, key: str, express: bool = False) -> zenoh.Publisher:
        """A publisher that loses nothing (congestion control: block)."""
        return self.keep(self.session.declare_publisher(key, encoding=bus.MSGPACK, express=express,
                                                        congestion_control=zenoh.CongestionControl.BLOCK))

    def subscriber(self, key: str, callback) -> zenoh.Subscriber:
        return self.keep(self.session.declare_subscriber(key, callback))

    def queryable(self, key: str, callback) -> zenoh.Queryable:
        return self.keep(self.session.declare_queryable(key, callback))

    def hold_token(self, key: str | None = None):
        """The liveliness token others watch (`bus.Presence`): this service's, unless `key`."""
        return self.keep(self.session.liveliness().declare_token(key or self.keys.alive(self.service)))

    def serves(self, key: str, request: type | None, handler: Callable, refusal: Callable[[str], object] | None,
               refused: tuple[type[Exception], ...] = ()) -> zenoh.Queryable:
        """Answer `key`'s queries with `handler(request message)` (or `handler(payload)` when
        `request` is None), see `answer`."""
        return self.queryable(key, lambda q: self.answer(q, request, handler, refusal, refused))

    def serves_seen(self) -> None:
        """Serve `sim/seen` (a simulator, or a robot standing in for one): the services whose
        tokens this node sees. A service declares what it follows before its token, and both
        come over the same link, so a follower seen here is sent every view put from then on."""
        others = [s for s in keys.TOKEN_HOLDERS if s != "sim"]
        self._seen = bus.Presence(self.session, self.keys.run_id, others, warn=False)
        self.serves(self.keys.sim_seen, None,
                    lambda _: Seen(self.keys.run_id, [s for s in others if self._seen.is_alive(s)]), None)

    # -- serving ----------------------------------------------------------------------------------

    def answer(self, query: zenoh.Query, request: type | None, handler: Callable,
               refusal: Callable[[str], object] | None, refused: tuple[type[Exception], ...] = (),
               locked: bool = True) -> None:
        """Decode, call, count and reply (under the node's lock, unless not `locked`: a handler
        that waits for input). A request that does not decode is dropped and a `Refused` (or one
        of `refused`) refused, each answered with `refusal(why)` (None: a Zenoh error reply); any
        other exception is a bug, logged, counted as refused and answered the same way, and the
        node goes on serving."""
        t_in = bus.stamp()
        with query, (self.lock if locked else contextlib.nullcontext()):
            t_lock = bus.stamp()
            self.count("received")
            try:
                payload = query.payload.to_bytes() if query.payload is not None else b""
                reply = handler(decode(payload, request) if request is not None else payload)
                self.count("served")
            except MessageError as exc:
                self.count("dropped", str(exc))
                log.warning("%s: dropped a malformed request on %s: %s", self.service, query.key_expr, exc)
                reply = self._refusal(refusal, f"malformed request: {exc}" if refusal is not None else str(exc))
            except (Refused, *refused) as exc:
                self.count("refused", str(exc))
                log.warning("%s: refused a request on %s: %s", self.service, query.key_expr, exc)
                self.on_refused(exc)
                reply = getattr(exc, "reply", None) or self._refusal(refusal, str(exc))
            except Exception as exc:  # a bug must not take the node down mid-run; it is counted
                self.count("refused", f"internal error: {exc!r}")
                log.exception("%s: internal error serving %s", self.service, query.key_expr)
                reply = self._refusal(refusal, self.counters.last_error)
            self.answered()
            if isinstance(reply, _ErrorReply):
                query.reply_err(reply.text.encode())
            else:
                t_done = bus.stamp()
                bus.reply(query, reply)
                if t_in:  # tracing: arrived, lock taken, answered, reply sent
                    bus.trace("answer", str(query.key_expr).rsplit("/", 1)[-1], t_in, t_lock, t_done, bus.now_ns())

    def count(self, kind: str, error: str = "") -> None:
        with self.lock:
            self.counters.count(kind, error)

    @staticmethod
    def _refusal(refusal, why: str):
        return refusal(why) if refusal is not None else _ErrorReply(why)

    def take(self, payload: bytes, cls: type, what: str):
        """A followed sample decoded, or None (counted as dropped and logged) when it does not."""
        try:
            return decode(payload, cls)
        except MessageError as exc:
            self.count("dropped", str(exc))
            log.warning("%s: dropped a malformed %s: %s", self.service, what, exc)
            return None

    def on_refused(self, exc: Exception) -> None:
        """Called under the lock for each refused request (the simulator shows them in Rerun)."""

    def answered(self) -> None:
        """Called under the lock after each answer (the replay wakes its publisher)."""

    def on_stats(self, query: zenoh.Query) -> None:
        with self.lock:
            msg = self.counters.stats(self.service)
        bus.reply(query, msg)

    # -- running ------------------------------------------------------------------------------

    def watch_simulator(self) -> None:
        """Serve only while the simulator lives: once it has been gone `bus.rejoin_timeout_s`,
        stop with exit code 3."""
        self._sim = bus.Presence(self.session, self.keys.run_id, ["sim"])
        self._rejoin_s = self.cfg.bus.rejoin_timeout_s

    def start(self) -> "Node":
        self.open()
        return self

    def run(self) -> None:
        """Serve until `stop()` (a signal handler calls it), or until the simulator watched is gone."""
        while not self.stopped.wait(0.2):
            if self._sim is not None and self._sim.lost_for("sim") > self._rejoin_s:
                log.error("%s: the simulator is gone and did not come back within %g s: exiting",
                          self.service, self._rejoin_s)
                self.exit_code = 3
                return

    def stop(self) -> None:
        self.stopped.set()

    def close(self) -> None:
        self.stopped.set()
        if self.session is not None:
            for presence in (self._sim, self._seen):
                if presence is not None:
                    presence.undeclare()
            bus.undeclare_all(*reversed(self._entities))
            self._entities = []
            if self._owns_session:
                self.session.close()
            self.session = None


@dataclass(frozen=True)
class _ErrorReply:
    text: str
