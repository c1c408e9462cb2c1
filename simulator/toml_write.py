"""A small TOML writer for scenario files: tables, arrays of tables, scalars and arrays of scalars.

The standard library reads TOML (``tomllib``) but does not write it, and the scenario dictionaries need only a
small part of the language, so :func:`dumps` writes that part (``tomllib.loads(dumps(d)) == d``).
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

__all__ = ["dumps"]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    if not isinstance(k, str):
        raise TypeError(f"TOML keys are strings, got {k!r}")
    return k if _BARE_KEY.fullmatch(k) else json.dumps(k, ensure_ascii=False)


def _value(v: Any, where: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{where}: {v} is not a finite number")
        return repr(v)
    if isinstance(v, str):
        # a JSON string with \uXXXX escapes is a valid TOML basic string
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x, f'{where}.{k}')}" for k, x in v.items()) + "}"
    raise TypeError(f"{where}: cannot write {type(v).__name__} {v!r} as TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list | tuple) and bool(v) and all(isinstance(x, dict) for x in v)


def _table(d: dict[str, Any], path: list[str], lines: list[str]) -> None:
    plain = {k: v for k, v in d.items() if not isinstance(v, dict) and not _is_table_array(v)}
    for k, v in plain.items():
        lines.append(f"{_key(k)} = {_value(v, '.'.join([*path, k]))}")
    for k, v in d.items():
        if isinstance(v, dict):
            if not v or any(not isinstance(x, dict) and not _is_table_array(x) for x in v.values()):
                lines.extend(["", "[" + ".".join(_key(p) for p in [*path, k]) + "]"])  # else implied by its tables
            _table(v, [*path, k], lines)
    for k, v in d.items():
        if _is_table_array(v):
            for item in v:
                lines.extend(["", "[[" + ".".join(_key(p) for p in [*path, k]) + "]]"])
                _table(item, [*path, k], lines)


def dumps(data: dict[str, Any], *, header: str = "") -> str:
    """``data`` as TOML text; ``header`` lines are written first as ``#`` comments.

    Raises
    ------
    TypeError, ValueError
        For values TOML cannot hold (``None``, non-finite numbers, other objects), naming the key.
    """
    lines = [f"# {h}".rstrip() for h in header.splitlines()]
    body: list[str] = []
    _table(data, [], body)
    while body and body[0] == "":
        body.pop(0)
    if lines and body:
        lines.append("")
    return "\n".join(lines + body) + "\n"
