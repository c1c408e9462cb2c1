"""Opening and closing Zenoh sessions cleanly, and liveliness tokens.

:func:`open_session` is a context manager: on exit it undeclares everything declared through the
returned :class:`Node` (subscribers, queryables, tokens) and closes the session, so no Zenoh callback
thread keeps the interpreter alive at exit. Publishers are left to the session's close: undeclaring
one drops its messages still in the send queue (a replay at ``--rate max`` into a slow subscriber lost
up to 4 of 690 that way). Without explicit endpoints, the first process listens on
:data:`~pipelines.transport.config.DEFAULT_ENDPOINT` and later ones connect to it.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

from pipelines.transport.config import DEFAULT_ENDPOINT, ZenohConfig
from shm.io.topics import liveliness_key

__all__ = ["Node", "open_session"]

log = logging.getLogger(__name__)


class Node:
    """An open Zenoh session plus the entities declared on it (undeclared in reverse order on close)."""

    def __init__(self, session: Any, config: ZenohConfig) -> None:
        self.session = session
        self.config = config
        self._entities: list[Any] = []
        self._closed = False

    def own(self, entity: Any) -> Any:
        """Register an entity to undeclare on close; returns it."""
        self._entities.append(entity)
        return entity

    def declare_token(self, site: str, component: str) -> Any:
        """Declare the liveliness token ``shm/<site>/live/<component>/<zid>``."""
        key = liveliness_key(site, component, f"{self.session.zid()}-{os.getpid()}")
        return self.own(self.session.liveliness().declare_token(key))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        import zenoh

        for e in reversed(self._entities):
            if isinstance(e, zenoh.Publisher):
                continue  # closed with the session, after its queued messages are sent
            try:
                e.undeclare()
            except Exception:  # already undeclared, or session gone
                log.debug("undeclare failed", exc_info=True)
        self._entities.clear()
        self.session.close()


def _open(cfg: ZenohConfig) -> Any:
    import zenoh

    return zenoh.open(cfg.to_zenoh())


@contextmanager
def open_session(config: ZenohConfig | None = None) -> Iterator[Node]:
    """Open a session (see the module docstring for the default endpoints); closes it on exit."""
    import zenoh

    cfg = config or ZenohConfig()
    if not cfg.listen and not cfg.connect and cfg.mode != "client":
        try:
            session = _open(replace(cfg, listen=(DEFAULT_ENDPOINT,)))
        except zenoh.ZError:
            log.info("%s is taken: connecting to it", DEFAULT_ENDPOINT)
            session = _open(replace(cfg, connect=(DEFAULT_ENDPOINT,)))
            cfg = replace(cfg, connect=(DEFAULT_ENDPOINT,))
        else:
            cfg = replace(cfg, listen=(DEFAULT_ENDPOINT,))
    elif cfg.mode == "client" and not cfg.connect:
        session = _open(replace(cfg, connect=(DEFAULT_ENDPOINT,)))
    else:
        session = _open(cfg)
    node = Node(session, cfg)
    try:
        yield node
    finally:
        node.close()
