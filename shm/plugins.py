"""Plugins found by name through entry-point groups (``shm.sinks``, ``shm.twins``, …), so that ``shm`` and
the pipelines' runtime load what another package provides without importing it."""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any

__all__ = ["load_plugin"]


def load_plugin(group: str, name: str, *, what: str) -> Any:
    """The object registered as ``name`` in the entry-point ``group``.

    Raises
    ------
    LookupError
        No such entry point (the message names ``what`` and lists the installed ones).
    """
    eps = {ep.name: ep for ep in entry_points(group=group)}
    if name not in eps:
        raise LookupError(f"no {what} {name!r} in entry-point group {group!r}; installed: "
                          f"{', '.join(sorted(eps)) or 'none'}")
    return eps[name].load()
