"""Grafana dashboard and Prometheus alert rules generated from one alarm configuration.

The monitor applies the rules of ``configs/alarms/*.toml`` (levels, deadband, delays) and exports
the resulting state as ``shm_alarm_level``; the alert rules generated here fire on that state, and
the dashboard draws the same levels as thresholds. A threshold is thus written once, in the alarm
file, and every consumer is generated from it.

References
----------
Prometheus alerting rules: https://prometheus.io/docs/prometheus/latest/configuration/alerting_rules/
Grafana dashboard JSON model: https://grafana.com/docs/grafana/latest/dashboards/build-dashboards/view-dashboard-json-model/
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from shm.alarms import AlarmConfig, AlarmRule
from shm.config.binding import check_id

__all__ = ["check_rules_file", "export_dashboards", "glob_to_promql_regex", "grafana_dashboard",
           "prometheus_rules", "prometheus_rules_yaml", "promql_string"]

_SEVERITY = {"warning": "warning", "alarm": "critical"}


_RE2_META = set("\\.+*?()|[]{}^$")


def glob_to_promql_regex(pattern: str) -> str:
    """A shell-style bridge pattern (``*``, ``?``) as an RE2 regex for a PromQL ``=~`` matcher.

    Only RE2's metacharacters are escaped (Python's :func:`re.escape` also escapes ``-``, which
    is no escape sequence in a PromQL string). Quote the result with :func:`promql_string`.
    """
    out = []
    for ch in pattern:
        if ch == "*":
            out.append(".*")
        elif ch == "?":
            out.append(".")
        else:
            out.append("\\" + ch if ch in _RE2_META else ch)
    return "".join(out)


def promql_string(value: str) -> str:
    """``value`` as a double-quoted PromQL string literal (backslashes, quotes, control and
    non-ASCII characters escaped as Go's ``strconv`` reads them)."""
    return json.dumps(value, ensure_ascii=True)


def _check_names(config: AlarmConfig) -> None:
    """Raise ``ValueError`` unless every name that reaches PromQL or YAML is a safe identifier (a config
    bound from TOML already is; one built in code may not be)."""
    problems = [check_id(config.site)] if config.site else []
    for rule in config.all_rules():
        problems += [check_id(rule.name), check_id(rule.method), check_id(rule.metric),
                     check_id(rule.bridge_id, pattern=True)]
    bad = [p for p in problems if p is not None]
    if bad:
        raise ValueError(f"cannot export alarm rules: {bad[0]}")


def _camel(name: str) -> str:
    return "".join(p[:1].upper() + p[1:] for p in re.split(r"[^0-9A-Za-z]+", name) if p)


def _selector(rule: AlarmRule) -> str:
    parts = [f"rule={promql_string(rule.name)}"]
    if rule.bridge_id != "*":
        parts.append(f"bridge_id=~{promql_string(glob_to_promql_regex(rule.bridge_id))}")
    return "shm_alarm_level{" + ", ".join(parts) + "}"


def _watched(rule: AlarmRule) -> str:
    if rule.detector == "cusum":
        return f"CUSUM of {rule.metric} (target {rule.cusum_target:g}, slack {rule.cusum_slack:g})"
    return rule.metric


def prometheus_rules(config: AlarmConfig) -> dict[str, Any]:
    """Prometheus rule groups: one warning and one critical alert per alarm rule, plus monitor health.

    Raises
    ------
    ValueError
        A site, rule, method or metric name that is not a safe identifier, or a bridge pattern
        that is not a glob of them.
    """
    _check_names(config)
    alarm_rules: list[dict[str, Any]] = []
    for rule in config.all_rules():
        sel = _selector(rule)
        sign = ">" if rule.direction == "above" else "<"
        unit = f" {rule.unit}" if rule.unit else ""
        for level, expr in (("warning", f"{sel} == 1"), ("alarm", f"{sel} >= 2")):
            thr = rule.warning if level == "warning" else rule.alarm
            alarm_rules.append({
                "alert": f"Shm{_camel(rule.name)}{level.capitalize()}",
                "expr": expr,
                "labels": {"severity": _SEVERITY[level], "site": config.site, "rule": rule.name,
                           "method": rule.method, "metric": rule.metric},
                "annotations": {
                    "summary": f"{rule.method}/{rule.metric} {level} on bridge {{{{ $labels.bridge_id }}}}",
                    "description": (f"{rule.description or rule.name}: {_watched(rule)} {sign} {thr}{unit} for "
                                    f"{rule.on_delay_passes} consecutive pass(es); clears after "
                                    f"{rule.off_delay_passes} pass(es) past the level by {rule.deadband}{unit}."),
                },
            })
    health = [
        {"alert": "ShmResultLatencyHigh",
         "expr": "histogram_quantile(0.95, sum by (le) (rate(shm_result_latency_seconds_bucket[10m]))) > 1",
         "for": "10m", "labels": {"severity": "warning", "site": config.site},
         "annotations": {"summary": "95th percentile result latency above 1 s",
                         "description": "Results arrive later than 1 s after a pass's leaving window ends."}},
        {"alert": "ShmMessagesDropped",
         "expr": "sum by (reason) (rate(shm_messages_dropped_total[5m])) > 0",
         "for": "15m", "labels": {"severity": "warning", "site": config.site},
         "annotations": {"summary": "messages dropped ({{ $labels.reason }})",
                         "description": "The monitor keeps skipping malformed, late or out-of-order messages."}},
        {"alert": "ShmInvalidPasses",
         "expr": 'sum by (bridge_id) (rate(shm_passes_processed_total{valid="false"}[1h])) > 0',
         "for": "1h", "labels": {"severity": "warning", "site": config.site},
         "annotations": {"summary": "invalid passes on bridge {{ $labels.bridge_id }}",
                         "description": "Sensor dropout, NaN bursts or clock jumps keep invalidating passes."}},
    ]
    return {"groups": [{"name": f"shm-{config.site}-alarms", "rules": alarm_rules},
                       {"name": f"shm-{config.site}-monitor", "rules": health}]}


def _yaml(value: Any, indent: int = 0) -> list[str]:
    """A small YAML emitter for dicts, lists and scalars (strings JSON-quoted, valid YAML)."""
    pad = " " * indent
    lines: list[str] = []
    if isinstance(value, dict):
        for k, v in value.items():
            if isinstance(v, dict | list) and v:
                lines.append(f"{pad}{k}:")
                lines.extend(_yaml(v, indent + 2))
            else:
                lines.append(f"{pad}{k}: {_scalar(v)}")
    elif isinstance(value, list):
        for item in value:
            sub = _yaml(item, indent + 2)
            lines.append(f"{pad}- {sub[0].lstrip()}")
            lines.extend(sub[1:])
    else:
        lines.append(f"{pad}{_scalar(value)}")
    return lines


def _scalar(v: Any) -> str:
    if isinstance(v, dict | list):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    return json.dumps(str(v))


def prometheus_rules_yaml(config: AlarmConfig) -> str:
    """:func:`prometheus_rules` as the YAML text ``promtool check rules`` reads."""
    return "# Generated by `shm dashboards export` from the alarm configuration; do not edit.\n" + \
        "\n".join(_yaml(prometheus_rules(config))) + "\n"


def _thresholds(rule: AlarmRule) -> dict[str, Any]:
    if rule.direction == "above":
        steps = [{"color": "green", "value": None}, {"color": "orange", "value": rule.warning},
                 {"color": "red", "value": rule.alarm}]
    else:
        steps = [{"color": "red", "value": None}, {"color": "orange", "value": rule.alarm},
                 {"color": "green", "value": rule.warning}]
    return {"mode": "absolute", "steps": steps}


def grafana_dashboard(config: AlarmConfig, *, title: str | None = None) -> dict[str, Any]:
    """A Grafana dashboard: alarm states, one index panel per rule with its levels, monitor health."""
    ds = {"type": "prometheus", "uid": "${datasource}"}
    panels: list[dict[str, Any]] = []
    pid = 0

    def panel(kind: str, ptitle: str, targets: list[dict[str, Any]], x: int, y: int, w: int, h: int,
              **extra: Any) -> None:
        nonlocal pid
        pid += 1
        panels.append({"id": pid, "type": kind, "title": ptitle, "datasource": ds,
                       "gridPos": {"x": x, "y": y, "w": w, "h": h}, "targets": targets, **extra})

    def target(expr: str, legend: str, ref: str = "A") -> dict[str, Any]:
        return {"datasource": ds, "expr": expr, "legendFormat": legend, "refId": ref}

    panel("stat", "Alarm states", [target("shm_alarm_level", "{{bridge_id}} {{rule}}")], 0, 0, 24, 4,
          fieldConfig={"defaults": {"mappings": [{"type": "value", "options": {
              "0": {"text": "ok", "color": "green"}, "1": {"text": "warning", "color": "orange"},
              "2": {"text": "alarm", "color": "red"}}}],
              "thresholds": {"mode": "absolute", "steps": [{"color": "green", "value": None},
                                                           {"color": "orange", "value": 1},
                                                           {"color": "red", "value": 2}]}}, "overrides": []},
          options={"colorMode": "background", "reduceOptions": {"calcs": ["lastNotNull"]}})
    y = 4
    for i, rule in enumerate(config.all_rules()):
        sel = f"method={promql_string(rule.method)}, metric={promql_string(rule.metric)}"
        if rule.bridge_id != "*":
            sel += f", bridge_id=~{promql_string(glob_to_promql_regex(rule.bridge_id))}"
        panel("timeseries", f"{rule.method} / {rule.metric} ({rule.name})",
              [target(f"shm_index_value{{{sel}}}", "{{bridge_id}}")], (i % 2) * 12, y + (i // 2) * 8, 12, 8,
              description=rule.description,
              # a CUSUM rule's levels apply to the accumulated statistic, not to the index drawn here
              fieldConfig={"defaults": {"unit": rule.unit or "none", "thresholds": _thresholds(rule),
                                        "custom": {"thresholdsStyle": {
                                            "mode": "off" if rule.detector == "cusum" else "line+area"}}},
                           "overrides": []})
    y += ((len(config.all_rules()) + 1) // 2) * 8
    panel("timeseries", "Passes processed per hour",
          [target("sum by (bridge_id, valid) (increase(shm_passes_processed_total[1h]))",
                  "{{bridge_id}} valid={{valid}}")], 0, y, 8, 8)
    panel("timeseries", "Stream quality", [target("shm_stream_quality", "{{bridge_id}}")], 8, y, 8, 8,
          fieldConfig={"defaults": {"unit": "percentunit", "min": 0, "max": 1}, "overrides": []})
    panel("timeseries", "Result latency", [
        target("histogram_quantile(0.5, sum by (le) (rate(shm_result_latency_seconds_bucket[5m])))", "p50"),
        target("histogram_quantile(0.95, sum by (le) (rate(shm_result_latency_seconds_bucket[5m])))", "p95", "B"),
    ], 16, y, 8, 8, fieldConfig={"defaults": {"unit": "s"}, "overrides": []})
    panel("timeseries", "Dropped messages", [target("sum by (reason) (rate(shm_messages_dropped_total[5m]))",
                                                    "{{reason}}")], 0, y + 8, 24, 6)
    return {
        "title": title or f"SHM {config.site}: bridge monitoring",
        "uid": f"shm-{config.site}"[:40],
        "tags": ["shm", config.site],
        "schemaVersion": 39,
        "version": 1,
        "editable": True,
        "time": {"from": "now-24h", "to": "now"},
        "refresh": "30s",
        "templating": {"list": [{"name": "datasource", "type": "datasource", "query": "prometheus",
                                 "label": "Prometheus"}]},
        "annotations": {"list": []},
        "panels": panels,
    }


def export_dashboards(config: AlarmConfig, out_dir: Path, *, bridge: Any = None, train: Any = None) -> list[Path]:
    """Write ``grafana-dashboard.json``, ``prometheus-rules.yml`` and ``foxglove-layout.json`` to ``out_dir``.

    ``bridge`` / ``train`` (a :class:`shm.meta.BridgeInfo` / :class:`shm.meta.TrainInfo`, e.g. from a
    recording) give the Foxglove layout its topics: every bridge sensor and every vehicle sensor;
    without them it shows the demo scenario's.
    """
    from pipelines.dashboards.foxglove import foxglove_layout

    kw: dict[str, Any] = {}
    if bridge is not None:
        kw.update(bridge_id=bridge.bridge_id, sensors=[s.name for s in bridge.sensors])
    if train is not None:
        kw.update(train_id=train.train_id, vehicle_sensors=[s.name for s in train.sensors])
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {
        "grafana-dashboard.json": json.dumps(grafana_dashboard(config), indent=2) + "\n",
        "prometheus-rules.yml": prometheus_rules_yaml(config),
        "foxglove-layout.json": json.dumps(foxglove_layout(site=config.site, **kw), indent=2) + "\n",
    }
    paths = []
    for name, text in files.items():
        p = out_dir / name
        p.write_text(text, encoding="utf-8")
        paths.append(p)
    check_rules_file(out_dir / "prometheus-rules.yml")
    return paths


def check_rules_file(path: Path) -> bool:
    """Run ``promtool check rules`` on ``path`` when promtool is installed (``False`` when it is not).

    Raises
    ------
    ValueError
        promtool rejects the file (the exporter produced something Prometheus would not load).
    """
    import shutil
    import subprocess

    exe = shutil.which("promtool")
    if exe is None:
        return False
    proc = subprocess.run([exe, "check", "rules", str(path)], capture_output=True, text=True, timeout=60)
    if proc.returncode != 0:
        raise ValueError(f"{path}: promtool check rules failed: {(proc.stderr or proc.stdout).strip()[:500]}")
    return True
