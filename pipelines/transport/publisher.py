"""Publishing encoded messages: one Zenoh publisher per topic, reliable and blocking by default.

Back-pressure: sensor data is sent ``Reliability.RELIABLE`` with ``CongestionControl.BLOCK``, so a
publisher slows down rather than dropping blocks when the network or a subscriber cannot keep up
(``congestion = "drop"`` trades completeness for latency). Messages are sent ``express`` (not
batched) to keep latency low at block rates; the payload bytes are passed through untouched.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

from pipelines.transport.session import Node

__all__ = ["Publisher"]


class Publisher:
    """Put encoded messages on their topics.

    Parameters
    ----------
    node
        Open session.
    congestion
        ``"block"`` (default) or ``"drop"``.
    express
        Send each message at once instead of batching.
    """

    def __init__(self, node: Node, *, congestion: str | None = None, express: bool = True) -> None:
        import zenoh

        self._zenoh = zenoh
        self.node = node
        mode = congestion or node.config.congestion
        if mode not in ("block", "drop"):
            raise ValueError(f"congestion={mode!r} must be 'block' or 'drop'")
        self._cc = zenoh.CongestionControl.BLOCK if mode == "block" else zenoh.CongestionControl.DROP
        self._express = express
        self._pubs: dict[str, Any] = {}
        self._encodings: dict[str, Any] = {}
        self.messages = 0
        self.bytes = 0
        self._flushes = 0

    def declare(self, topic: str) -> Any:
        """The publisher of ``topic`` (declared on first use)."""
        pub = self._pubs.get(topic)
        if pub is None:
            z = self._zenoh
            pub = self.node.own(self.node.session.declare_publisher(
                topic, congestion_control=self._cc, reliability=z.Reliability.RELIABLE, express=self._express))
            self._pubs[topic] = pub
        return pub

    def put(self, topic: str, data: bytes, *, encoding: str | None = None) -> None:
        """Publish ``data`` on ``topic`` (``encoding``: e.g. ``application/protobuf;shm.SampleBlock``)."""
        pub = self._pubs.get(topic) or self.declare(topic)
        if encoding is None:
            pub.put(data)
        else:
            enc = self._encodings.get(encoding)
            if enc is None:
                enc = self._encodings[encoding] = self._zenoh.Encoding(encoding)
            pub.put(data, encoding=enc)
        self.messages += 1
        self.bytes += len(data)

    def flush(self, timeout_s: float = 30.0) -> int:
        """Wait until every :class:`~pipelines.transport.subscriber.Subscriber` reached so far has handled
        what was published: an empty marker goes out on ``shm/<site>/sync/<token>`` of every site
        published to, behind the messages, then a query on
        :data:`~pipelines.transport.subscriber.SYNC_KEY` that each subscriber answers once the marker
        has come through its callback. Returns the number of answers; other programs' subscribers are
        not waited for, and ``timeout_s`` bounds the wait for a slow one."""
        self._flushes += 1
        token = f"{self.node.session.zid()}-{self._flushes}"
        sites = sorted({t.split("/")[1] for t in self._pubs if t.startswith("shm/") and t.count("/") >= 2})
        z = self._zenoh
        for site in sites:  # on a publisher like the data's, so it queues behind them
            self.declare(f"shm/{site}/sync/{token}").put(b"")
        n = 0
        for reply in self.node.session.get(f"shm/*/sync/{token}?{','.join(sites)}", target=z.QueryTarget.ALL,
                                           consolidation=z.ConsolidationMode.NONE, timeout=timeout_s,
                                           congestion_control=self._cc, express=self._express):
            if reply.ok is not None:
                n += 1
        return n

    def wait_for_peers(self, count: int, timeout_s: float, *, settle_s: float = 0.3) -> bool:
        """Wait until the session is linked to ``count`` peers or routers, then ``settle_s`` for their
        declarations to arrive (used when several subscribers must all be reached)."""
        info = self.node.session.info
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if len(info.peers_zid()) + len(info.routers_zid()) >= count:
                time.sleep(settle_s)
                return True
            time.sleep(0.01)
        return False

    def wait_for_subscribers(self, topics: Iterable[str], timeout_s: float) -> bool:
        """Declare ``topics`` and wait until each has a matching subscriber (or ``timeout_s`` passes)."""
        pubs = [self.declare(t) for t in topics]
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(p.matching_status.matching for p in pubs):
                return True
            time.sleep(0.01)
        return all(p.matching_status.matching for p in pubs)
