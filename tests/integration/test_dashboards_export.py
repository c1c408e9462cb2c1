"""`shm dashboards export`: files generated from the alarm config, checked by independent programs.

Oracles: ``promtool check rules`` validates the rule file; ``promtool test rules`` evaluates the
alerts on synthetic series (Prometheus' own rule engine); the Grafana thresholds equal the levels
of the alarm file; the metrics endpoint is scraped over HTTP and parsed by prometheus-client's
text-format parser.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import urllib.request
from pathlib import Path

import pytest
from prometheus_client.parser import text_string_to_metric_families

from pipelines.dashboards import MonitorMetrics, start_metrics_server
from shm.alarms import AlarmEvent, load_alarm_config

PROMTOOL = shutil.which("promtool")
needs_promtool = pytest.mark.skipif(PROMTOOL is None, reason="promtool (Debian package prometheus) not installed")


@pytest.fixture
def exported(shm_exe: list[str], repo_root: Path, tmp_path: Path) -> Path:
    out = tmp_path / "dash"
    res = subprocess.run([*shm_exe, "dashboards", "export", "--alarms", str(repo_root / "configs/alarms/default.toml"),
                          "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    return out


@needs_promtool
def test_promtool_accepts_the_rules(exported: Path) -> None:
    res = subprocess.run([str(PROMTOOL), "check", "rules", str(exported / "prometheus-rules.yml")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "SUCCESS" in res.stdout


@needs_promtool
def test_promtool_fires_the_generated_alert_on_the_alarm_state(exported: Path, tmp_path: Path) -> None:
    desc = ("Drop of the deck's free-vibration frequency (spectral peak of the leaving window) against "
            "the healthy baseline: score > {} for 2 consecutive "
            "pass(es); clears after 2 pass(es) past the level by 0.1.")
    test = tmp_path / "alerts_test.yml"
    test.write_text(f"""
rule_files:
  - {exported / "prometheus-rules.yml"}
evaluation_interval: 1m
tests:
  - interval: 1m
    input_series:
      - series: 'shm_alarm_level{{bridge_id="B1", rule="if_damage"}}'
        values: '0 0 1 2 2'
    alert_rule_test:
      - eval_time: 1m
        alertname: ShmIfDamageAlarm
        exp_alerts: []
      - eval_time: 2m
        alertname: ShmIfDamageWarning
        exp_alerts:
          - exp_labels: {{severity: warning, site: demo, rule: if_damage, method: if, metric: score, bridge_id: B1}}
            exp_annotations:
              summary: "if/score warning on bridge B1"
              description: "{desc.format(0.8)}"
      - eval_time: 4m
        alertname: ShmIfDamageAlarm
        exp_alerts:
          - exp_labels: {{severity: critical, site: demo, rule: if_damage, method: if, metric: score, bridge_id: B1}}
            exp_annotations:
              summary: "if/score alarm on bridge B1"
              description: "{desc.format(1.0)}"
""")
    res = subprocess.run([str(PROMTOOL), "test", "rules", str(test)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr


def test_grafana_thresholds_are_the_alarm_levels(exported: Path, repo_root: Path) -> None:
    cfg = load_alarm_config(repo_root / "configs/alarms/default.toml")
    dash = json.loads((exported / "grafana-dashboard.json").read_text())
    by_title = {p["title"]: p for p in dash["panels"]}
    for rule in cfg.all_rules():
        p = by_title[f"{rule.method} / {rule.metric} ({rule.name})"]
        steps = p["fieldConfig"]["defaults"]["thresholds"]["steps"]
        assert [s["value"] for s in steps[1:]] == [rule.warning, rule.alarm]
        assert f'method="{rule.method}"' in p["targets"][0]["expr"]
    layout = json.loads((exported / "foxglove-layout.json").read_text())
    assert "shm/demo/alarms/B1" in json.dumps(layout)


def test_bad_alarm_file_exits_2_naming_the_key(shm_exe: list[str], tmp_path: Path) -> None:
    bad = tmp_path / "a.toml"
    bad.write_text('[[rules]]\nname="x"\nmethod="cwt"\nmetric="score"\nwarning=2\nalarm=1\n')
    res = subprocess.run([*shm_exe, "dashboards", "export", "--alarms", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert "rules[0].warning" in res.stderr and str(bad) in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_metrics_endpoint_serves_the_monitor_state_over_http(repo_root: Path) -> None:
    cfg = load_alarm_config(repo_root / "configs/alarms/default.toml")
    m = MonitorMetrics(cfg)
    server = start_metrics_server(m, port=0)
    try:
        m.observe_index("B1", "cwt", "score", 1.25)
        m.observe_pass("B1", valid=True, quality=0.99)
        m.observe_pass("B1", valid=False, quality=0.4)
        m.observe_drop("malformed", 3)
        m.observe_latency(0.12)
        m.observe_event(AlarmEvent("B1", "cwt_damage", "cwt", "score", "raised", "alarm", "ok", 1.25, 1.0, "p1",
                                   0, 1))
        text = urllib.request.urlopen(f"http://127.0.0.1:{server.port}/metrics", timeout=10).read().decode()
    finally:
        server.close()
    samples = {(s.name, tuple(sorted(s.labels.items()))): s.value
               for fam in text_string_to_metric_families(text) for s in fam.samples}
    assert samples[("shm_index_value", (("bridge_id", "B1"), ("method", "cwt"), ("metric", "score")))] == 1.25
    assert samples[("shm_alarm_level", (("bridge_id", "B1"), ("rule", "cwt_damage")))] == 2
    assert samples[("shm_passes_processed_total", (("bridge_id", "B1"), ("valid", "false")))] == 1
    assert samples[("shm_stream_quality", (("bridge_id", "B1"),))] == 0.4
    assert samples[("shm_messages_dropped_total", (("reason", "malformed"),))] == 3
    assert samples[("shm_result_latency_seconds_count", ())] == 1
    assert samples[("shm_result_latency_seconds_bucket", (("le", "0.25"),))] == 1
    assert samples[("shm_alarm_threshold", (("level", "alarm"), ("rule", "en1990_deck_acceleration_ballasted")))] \
        == 3.5
