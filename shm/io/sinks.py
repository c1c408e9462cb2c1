"""Output sinks found by name through the ``shm.sinks`` entry-point group.

A sink receives encoded messages (``put(topic, data, log_time_ns=..., encoding=...)``) and is
closed at the end. ``shm simulate --publish`` loads the ``zenoh`` sink that ``pipelines`` registers,
so the simulator never imports ``pipelines`` and ``shm`` never imports zenoh.
"""

from __future__ import annotations

from typing import Any, Protocol

__all__ = ["Sink", "load_sink"]

GROUP = "shm.sinks"


class Sink(Protocol):
    """What a sink does. A sink may also offer ``prepare(topics)``, called before the first message
    of new topics (e.g. to declare publishers and wait for subscribers)."""

    def put(self, topic: str, data: bytes, *, log_time_ns: int, encoding: str) -> None: ...

    def close(self) -> None: ...


def load_sink(name: str, **options: Any) -> Sink:
    """Create the sink registered as ``name`` with ``options``.

    Raises
    ------
    LookupError
        No such sink (the message lists the installed ones).
    """
    from shm.plugins import load_plugin

    sink: Sink = load_plugin(GROUP, name, what="output sink")(**options)
    return sink
