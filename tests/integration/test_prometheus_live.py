"""The exported dashboards against the real servers: Prometheus scrapes `shm monitor --metrics-port`
during a replay, loads the rules `shm dashboards export` wrote, and fires and resolves the alert.

Oracles: Prometheus itself (Debian's ``prometheus`` package, which ``make tools`` installs; its HTTP
API ``/api/v1/rules``, ``/api/v1/alerts`` and ``/api/v1/query``) evaluating the generated rules on the
scraped series; the recording's construction: healthy passes, two damaged ones (the rule raises
after two consecutive passes above its level), then two healthy ones after a repair (it clears
after two passes back below), so the alert must fire and then resolve. The Grafana dashboard's
queries are checked against the metric families the monitor's ``/metrics`` declares (parsed by
prometheus-client's text-format parser).
"""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import subprocess
import time
import urllib.parse
import urllib.request
from pathlib import Path
from typing import Any

import pytest
from prometheus_client.parser import text_string_to_metric_families

from pipelines.baseline import fit_baseline, save_baseline
from pipelines.config import load_pipeline_config
from pipelines.demo import default_scenario_path
from pipelines.runners.batch import file_features
from pipelines.transport.testing import Proc, free_port, shm_command, tcp

pytestmark = pytest.mark.integration

PROMETHEUS = shutil.which("prometheus")
ROOT = Path(__file__).resolve().parents[2]
ALERT = "ShmIfDamageAlarm"
SCRAPE = "500ms"  # scrape and rule evaluation interval: several samples while the alarm is up (~4 s)
RULES = """
[[rules]]
name = "if_damage"
method = "if"
metric = "score"
warning = 0.8
alarm = 1.0
deadband = 0.1
on_delay_passes = 2
off_delay_passes = 2
description = "leaving-peak frequency drop of the deck acceleration against the healthy baseline"
"""
# the demo's IF method alone: the alert path is what is tested here, not the methods
PIPELINE = """
site = ""
alarms = "alarms.toml"

[[methods]]
name = "if"
"""


def _day(folder: Path) -> tuple[Path, Path]:
    """Healthy passes (the baseline), and a day: 1 healthy, 2 damaged, 2 after a repair."""
    from shm.io.mcap_write import write_bundles
    from simulator.run import simulate_passes_with_truth
    from simulator.scenario import DamageZone, load_scenario

    scen = load_scenario(default_scenario_path())
    healthy = folder / "healthy.mcap"
    write_bundles(healthy, simulate_passes_with_truth(scen, count=5), site="yard")
    zone = DamageZone(x_start_m=9.0, x_end_m=12.0, severity=0.3)
    damaged = dataclasses.replace(scen, bridge=dataclasses.replace(scen.bridge, damage=(zone,)))

    def seeded(s: Any, seed: int) -> Any:
        return dataclasses.replace(s, passes=dataclasses.replace(s.passes, seed=seed))

    day = list(simulate_passes_with_truth(seeded(scen, 501), count=1))
    for part, n in ((seeded(damaged, 1001), 2), (seeded(scen, 1501), 2)):
        t0 = max(r.end_ns for r in day[-1].bundle.records.values()) + 2_000_000_000
        day += list(simulate_passes_with_truth(part, count=n, t_start_ns=t0))
    write_bundles(folder / "day.mcap", day, site="yard")
    return healthy, folder / "day.mcap"


def _api(port: int, path: str, **params: str) -> Any:
    url = f"http://127.0.0.1:{port}/api/v1/{path}" + (f"?{urllib.parse.urlencode(params)}" if params else "")
    with urllib.request.urlopen(url, timeout=5) as r:
        body = json.loads(r.read())
    assert body["status"] == "success", body
    return body["data"]


def _until(what: str, check: Any, timeout_s: float, *procs: Proc) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        gone = [p for p in procs if p.popen.poll() is not None and p.name != "replay"]
        if gone:
            raise AssertionError(f"{what}: {gone[0].name} exited {gone[0].popen.returncode}:\n{gone[0].stderr[-3000:]}")
        try:
            got = check()
        except OSError:  # the server is not up yet
            got = None
        if got:
            return got
        time.sleep(0.2)
    logs = "\n".join(f"--- {p.name}:\n{p.stderr[-2000:]}" for p in procs)
    raise AssertionError(f"{what}: not within {timeout_s} s\n{logs}")


def _alerts(port: int) -> list[dict[str, Any]]:
    return [a for a in _api(port, "alerts")["alerts"] if a["labels"]["alertname"] == ALERT]


@pytest.mark.skipif(PROMETHEUS is None, reason="prometheus (Debian package prometheus; `make tools`) not installed")
def test_prometheus_fires_and_resolves_the_exported_alert_on_the_monitor(tmp_path: Path) -> None:
    (tmp_path / "alarms.toml").write_text(RULES)
    (tmp_path / "pipeline.toml").write_text(PIPELINE)
    healthy, day = _day(tmp_path)
    cfg = load_pipeline_config(tmp_path / "pipeline.toml")
    feats, tally = file_features(str(healthy), cfg)
    baseline, skipped = fit_baseline(cfg.methods, feats, false_alarm_rate=0.01, min_passes=5, sensors=tally.sensors)
    assert not skipped, skipped
    save_baseline(tmp_path / "baseline.npz", baseline)
    res = subprocess.run([*shm_command(), "dashboards", "export", "--alarms", str(tmp_path / "alarms.toml"),
                          "--out", str(tmp_path / "dash")], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr

    zport, mport, pport = free_port(), free_port(), free_port()
    (tmp_path / "prometheus.yml").write_text(f"""
global: {{scrape_interval: {SCRAPE}, evaluation_interval: {SCRAPE}}}
rule_files: ["{tmp_path / 'dash' / 'prometheus-rules.yml'}"]
scrape_configs:
  - job_name: shm-monitor
    static_configs: [{{targets: ["127.0.0.1:{mport}"]}}]
""")
    with Proc([str(PROMETHEUS), f"--config.file={tmp_path / 'prometheus.yml'}",
               f"--storage.tsdb.path={tmp_path / 'tsdb'}", f"--web.listen-address=127.0.0.1:{pport}"],
              tmp_path, "prometheus") as prom, \
            Proc([*shm_command(), "monitor", "--config", str(tmp_path / "pipeline.toml"), "--baseline",
                  str(tmp_path / "baseline.npz"), "--listen", tcp(zport), "--metrics-port", str(mport),
                  "--idle-s", "0.3"], tmp_path, "monitor") as mon:
        mon.wait_for("monitor: ready", timeout_s=60)
        rules = _until("rules loaded", lambda: _api(pport, "rules")["groups"], 30, prom)
        assert ALERT in {r["name"] for g in rules for r in g["rules"]}
        _until("monitor scraped", lambda: _api(pport, "query", query='up{job="shm-monitor"} == 1')["result"],
               30, prom, mon)
        # about 9 s between passes in data time: 2.5 s each here, several scrapes per alarm state
        rep = Proc([*shm_command(), "replay", str(day), "--rate", "3.5", "--connect", tcp(zport),
                    "--wait-subscribers-s", "30"], tmp_path, "replay")
        firing = _until("alert firing", lambda: [a for a in _alerts(pport) if a["state"] == "firing"], 60,
                        prom, mon, rep)
        assert firing[0]["labels"]["bridge_id"] == "B1" and firing[0]["labels"]["severity"] == "critical"
        level = _api(pport, "query", query='shm_alarm_level{rule="if_damage"}')["result"]
        assert level and float(level[0]["value"][1]) == 2.0, level
        assert rep.wait(60) == 0, rep.stderr
        _until("alert resolved", lambda: not _alerts(pport) and _api(
            pport, "query", query='shm_alarm_level{rule="if_damage"} == 0')["result"], 30, prom, mon)
        assert "ALARM cleared ok bridge B1 rule if_damage" in mon.stderr, mon.stderr
        with urllib.request.urlopen(f"http://127.0.0.1:{mport}/metrics", timeout=5) as r:
            scrape = r.read().decode()
        mon.signal()
        assert mon.wait(30) == 0, mon.stderr
        prom.signal()
        prom.wait(30)
    _dashboard_queries_are_served(scrape, tmp_path)


def _dashboard_queries_are_served(scrape: str, tmp_path: Path) -> None:
    """Every metric the dashboard of the default alarm file queries is a family the monitor declares."""
    res = subprocess.run([*shm_command(), "dashboards", "export", "--alarms", str(ROOT / "configs/alarms/default.toml"),
                          "--out", str(tmp_path / "default")], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    board = json.loads((tmp_path / "default" / "grafana-dashboard.json").read_text())
    exprs = [t["expr"] for p in board["panels"] for t in p.get("targets", [])]
    queried = {n for e in exprs for n in re.findall(r"\bshm_[a-z0-9_]+", e)}
    suffixes = {"counter": ("_total",), "histogram": ("_bucket", "_count", "_sum"), "gauge": ("",)}
    served = {f.name + s for f in text_string_to_metric_families(scrape) for s in suffixes.get(f.type, ("",))}
    assert len(queried) >= 5 and queried <= served, sorted(queried - served)
