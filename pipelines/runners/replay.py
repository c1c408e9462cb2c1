"""Replay runner: publish a recording over Zenoh at its original pace (× ``rate``), in process.

The command-line equivalent is ``shm replay`` (a separate process); this function is what the
demo and the benchmarks use to drive a monitor on loopback from the same recording that the batch
runner reads, so that live and batch results can be compared.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

__all__ = ["replay_recording"]


def replay_recording(path: str | Path, node: Any, *, rate: float = 1.0, stop: threading.Event | None = None) -> int:
    """Publish every message of ``path`` on ``node`` with its original relative log times divided by ``rate``.

    Parameters
    ----------
    path
        MCAP recording.
    node
        An open :class:`pipelines.transport.session.Node`.
    rate
        Real-time factor (> 0); ``float("inf")`` publishes as fast as possible.
    stop
        Set to stop early.

    Returns
    -------
    int
        Messages published.
    """
    from pipelines.transport.publisher import Publisher
    from shm.io.mcap_read import McapReader

    if not rate > 0:
        raise ValueError(f"rate={rate} must be > 0")
    pub = Publisher(node)
    t_wall0 = time.monotonic()
    t_log0 = None
    n = 0
    for raw in McapReader(path).messages():
        if stop is not None and stop.is_set():
            break
        if t_log0 is None:
            t_log0 = raw.log_time_ns
        delay = t_wall0 + (raw.log_time_ns - t_log0) / 1e9 / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        pub.put(raw.topic, bytes(raw.data))
        n += 1
    if n:
        pub.flush(10.0)
    return n
