"""Zenoh transport: session configuration, publisher, validating subscriber, metadata queryable, sink.

``shm`` never imports zenoh; everything Zenoh-specific lives here. The names below are imported on
first use (PEP 562): every ``shm`` command builds its argument parser from
:mod:`pipelines.transport.cli`, and importing zenoh and the codec for that alone cost about a second
per command.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pipelines.transport.config import DEFAULT_ENDPOINT, AuthConfig, TlsConfig, ZenohConfig, load_zenoh_config
    from pipelines.transport.publisher import Publisher
    from pipelines.transport.queryable import InfoServer, query_info
    from pipelines.transport.session import Node, open_session
    from pipelines.transport.subscriber import Incoming, Subscriber, SubscriberStats

_WHERE = {
    "DEFAULT_ENDPOINT": "config", "AuthConfig": "config", "TlsConfig": "config", "ZenohConfig": "config",
    "load_zenoh_config": "config", "Publisher": "publisher", "InfoServer": "queryable", "query_info": "queryable",
    "Node": "session", "open_session": "session", "Incoming": "subscriber", "Subscriber": "subscriber",
    "SubscriberStats": "subscriber",
}

__all__ = [
    "DEFAULT_ENDPOINT",
    "AuthConfig",
    "Incoming",
    "InfoServer",
    "Node",
    "Publisher",
    "Subscriber",
    "SubscriberStats",
    "TlsConfig",
    "ZenohConfig",
    "load_zenoh_config",
    "open_session",
    "query_info",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"pipelines.transport.{_WHERE[name]}"), name)
