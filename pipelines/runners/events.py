"""Operator events of the live monitor: one per pass, one per alarm transition, and session notices.

An event is a plain dict (``"event"`` names its kind) so that the same event is printed as a line of
text for a person (:func:`format_event`) or as one JSON object per line for a log collector
(``shm monitor --log-format json``).
"""

from __future__ import annotations

import math
from datetime import UTC, datetime
from typing import Any

from pipelines.items import PassData
from shm.io.messages import Alarm, Result

__all__ = ["alarm_event", "format_event", "pass_event"]

_REASON_CHARS = 60  # a pass line stays readable; the full reason is in the Result


def _iso(t_ns: int) -> str:
    return datetime.fromtimestamp(t_ns / 1e9, tz=UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def pass_event(pd: PassData, results: list[Result]) -> dict[str, Any]:
    """The ``pass`` event: bridge, train, speed, validity and each method's score (or why none)."""
    info = pd.info
    methods: dict[str, dict[str, Any]] = {}
    for r in results:
        score = r.indices.get("score")
        entry: dict[str, Any] = {"score": None if score is None or not math.isfinite(score) else float(score)}
        if score is None:
            reason = str(r.details.get("reason", ""))
            if r.indices and not reason:
                reason = "no score: " + ", ".join(f"{k} = {v:.3g}" for k, v in list(r.indices.items())[:2])
            entry["reason"] = reason or "no index computed"
        methods[r.method] = entry
    return {"event": "pass", "pass_id": info.pass_id, "bridge_id": info.bridge_id, "train_id": info.train_id,
            "t_ns": info.end_ns, "time": _iso(info.end_ns), "speed_mps": float(info.speed_mps),
            "valid": bool(info.valid), "reasons": list(info.reasons), "methods": methods}


def alarm_event(a: Alarm) -> dict[str, Any]:
    """The ``alarm`` event of one alarm transition."""
    return {"event": "alarm", "bridge_id": a.bridge_id, "rule": a.rule, "state": a.state, "level": a.level,
            "index": a.index, "value": float(a.value), "threshold": float(a.threshold), "pass_id": a.pass_id,
            "t_ns": a.t_ns, "time": _iso(a.t_ns)}


def _short(text: str) -> str:
    return text if len(text) <= _REASON_CHARS else text[:_REASON_CHARS - 1].rstrip() + "…"


def format_event(ev: dict[str, Any]) -> str:
    """One line of text for a person."""
    kind = ev.get("event")
    if kind == "pass":
        head = (f"pass {ev['time']} bridge {ev['bridge_id']} train {ev['train_id']} "
                f"{ev['speed_mps']:.1f} m/s")
        if not ev["valid"]:
            return f"{head}: INVALID ({_short('; '.join(ev['reasons']) or 'no reason given')})"
        parts = []
        for m, e in ev["methods"].items():
            parts.append(f"{m} {e['score']:.2f}" if e["score"] is not None else f"{m} - ({_short(e['reason'])})")
        return f"{head}: valid; score " + ", ".join(parts)
    if kind == "alarm" and ev["state"] == "acknowledged":  # an operator's act: no pass, value or level
        return f"ALARM acknowledged {ev['level']} bridge {ev['bridge_id']} rule {ev['rule']}: by an operator"
    if kind == "alarm":
        return (f"ALARM {ev['state']} {ev['level']} bridge {ev['bridge_id']} rule {ev['rule']}: "
                f"{ev['index']} = {ev['value']:.3g} (level {ev['threshold']:.3g}), pass {ev['pass_id']}")
    if kind == "resume":
        last = f", last pass {ev['last_pass_id']}" if ev["last_pass_id"] else ""
        return f"resuming state from {ev['state']}: {ev['passes']} pass(es){last}"
    if kind == "already_done":
        return (f"{ev['count']} pass(es) skipped: already processed in the resumed state {ev['state']} "
                f"(last pass {ev['last_pass_id']}); run with --fresh to start over")
    if kind == "site":
        return f"site {ev['site']} (from the data)"
    return str(ev)
