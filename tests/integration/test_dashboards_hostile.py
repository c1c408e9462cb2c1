"""Exported alert rules cannot be broken or injected through names and bridge patterns.

Oracles: ``promtool check rules`` (Prometheus's own parser) accepts every exported file;
``promtool test rules`` fires an alert for a patterned rule exactly on the bridges its glob matches;
:func:`json.loads` reads a PromQL string literal as Go's ``strconv.Unquote`` does for the escapes used.
"""

from __future__ import annotations

import fnmatch
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from pipelines.dashboards.export import (
    export_dashboards,
    glob_to_promql_regex,
    prometheus_rules,
    prometheus_rules_yaml,
    promql_string,
)
from shm.alarms import AlarmConfig, AlarmRule

PROMTOOL = shutil.which("promtool")
needs_promtool = pytest.mark.skipif(PROMTOOL is None, reason="promtool (Debian package prometheus) not installed")
PATTERNS = ["north-*", "B.1", "B?", "a_b.c-*", "*"]


def _config(*rules: AlarmRule) -> AlarmConfig:
    return AlarmConfig(site="demo", rules=rules)


def _rule(name: str = "r1", bridge_id: str = "*") -> AlarmRule:
    return AlarmRule(name=name, method="cwt", metric="damage_index", warning=1.0, alarm=2.0, bridge_id=bridge_id)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_glob_regex_matches_what_fnmatch_matches(pattern: str) -> None:
    rx = json.loads(promql_string(glob_to_promql_regex(pattern)))  # the value PromQL sees
    for bid in ["north-1", "north-", "B.1", "BX1", "B1", "B2", "a_b.c-x", "south-1"]:
        assert (re.fullmatch(rx, bid) is not None) == fnmatch.fnmatchcase(bid, pattern), (pattern, bid)


@pytest.mark.parametrize("name, bridge", [('x"} or vector(1) #', "*"), ("r1", "line 5/*"), ("a\nb", "*"),
                                          ("🚆", "*"), ("r1", '"\\'), ("", "*")])
def test_unsafe_names_are_refused_by_the_exporter(name: str, bridge: str) -> None:
    # finding: a rule named x"} or vector(1) # exported an alert that always fires
    with pytest.raises(ValueError, match="cannot export"):
        prometheus_rules(_config(_rule(name, bridge)))


@needs_promtool
def test_promtool_accepts_rules_with_every_documented_pattern(tmp_path: Path) -> None:
    # finding: "north-*", "B.1" exported rules that promtool rejected ("unknown escape sequence")
    cfg = _config(*[_rule(f"r{i}", p) for i, p in enumerate(PATTERNS)])
    export_dashboards(cfg, tmp_path)  # runs promtool check rules itself and raises if it fails
    res = subprocess.run([str(PROMTOOL), "check", "rules", str(tmp_path / "prometheus-rules.yml")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr


@needs_promtool
def test_a_patterned_alert_fires_only_on_matching_bridges(tmp_path: Path) -> None:
    cfg = _config(_rule("north_rule", "north-*"))
    (tmp_path / "rules.yml").write_text(prometheus_rules_yaml(cfg))
    (tmp_path / "test.yml").write_text(json.dumps({
        "rule_files": ["rules.yml"], "evaluation_interval": "1m",
        "tests": [{"interval": "1m",
                   "input_series": [{"series": 'shm_alarm_level{rule="north_rule", bridge_id="north-1"}',
                                     "values": "2 2 2"},
                                    {"series": 'shm_alarm_level{rule="north_rule", bridge_id="south-1"}',
                                     "values": "2 2 2"}],
                   "alert_rule_test": [{"eval_time": "2m", "alertname": "ShmNorthRuleAlarm",
                                        "exp_alerts": [{"exp_labels": {
                                            "severity": "critical", "site": "demo", "rule": "north_rule",
                                            "method": "cwt", "metric": "damage_index", "bridge_id": "north-1"},
                                            "exp_annotations": {
                                                "summary": "cwt/damage_index alarm on bridge north-1",
                                                "description": prometheus_rules(cfg)["groups"][0]["rules"][1][
                                                    "annotations"]["description"]}}]}]}]}))
    res = subprocess.run([str(PROMTOOL), "test", "rules", "test.yml"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
