"""`shm monitor` live over Zenoh, in real processes.

Oracles: batch == live (the monitor's recorded Results and Alarms equal `run_batch` on the same
recording, message for message); crash recovery: a monitor killed with SIGKILL mid-stream and
restarted publishes exactly the alarm transitions of one uninterrupted batch run (none lost, none
repeated); the Prometheus endpoint is scraped over HTTP and parsed by prometheus-client's parser.
"""

from __future__ import annotations

import signal
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest
from prometheus_client.parser import text_string_to_metric_families

from pipelines.config import load_pipeline_config
from pipelines.demo import DemoRecordings, default_pipeline_path
from pipelines.runners.batch import run_batch
from pipelines.transport.config import ZenohConfig
from pipelines.transport.publisher import Publisher
from pipelines.transport.session import open_session
from pipelines.transport.subscriber import Subscriber
from pipelines.transport.testing import Proc, free_port, shm_command, tcp
from shm.alarms import load_alarm_config
from shm.io import load_recording
from shm.io.codec import decode
from shm.io.mcap_read import McapReader
from shm.io.messages import Alarm, Result

N_METHODS = len(load_pipeline_config(default_pipeline_path()).methods)  # results per pass

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def setup(demo_day: tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]]) -> tuple[DemoRecordings, Path]:
    """8 healthy baseline passes, a day of 2 healthy then 5 damaged ones, and their baseline (shared with
    test_analyze_batch; read-only here)."""
    recs, baseline, res = demo_day
    assert res.returncode == 0, res.stderr
    return recs, baseline


def batch_outputs(recs: DemoRecordings, baseline: Path) -> tuple[list[Result], list[Alarm]]:
    from pipelines.baseline import load_baseline

    cfg = load_pipeline_config(default_pipeline_path())
    frs, alarms, _ = run_batch([str(recs.day)], cfg, baseline=load_baseline(baseline),
                               alarms=load_alarm_config(cfg.resolve(cfg.alarms)))
    return [r for fr in frs for r in fr.results], alarms


def monitor_args(port: int, baseline: Path, *extra: str, role: str = "--listen") -> list[str]:
    return [*shm_command(), "monitor", "--config", str(default_pipeline_path()), "--baseline", str(baseline),
            role, tcp(port), "--idle-s", "0.5", *extra]


def outputs_of_recording(path: Path) -> tuple[list[Result], list[Alarm]]:
    rec = load_recording(path, skip_corrupt=True, keep_samples=False)
    return rec.results, rec.alarms


def test_live_monitor_over_zenoh_equals_batch(setup: tuple[DemoRecordings, Path], tmp_path: Path) -> None:
    recs, baseline = setup
    port, mport = free_port(), free_port()
    live = tmp_path / "live.mcap"
    with Proc(monitor_args(port, baseline, "--record", str(live), "--metrics-port", str(mport),
                           "--exit-after-idle-s", "5"), tmp_path, "monitor") as mon:
        mon.wait_for("monitor: ready", timeout_s=60)
        with Proc([*shm_command(), "replay", str(recs.day), "--rate", "max", "--connect", tcp(port),
                   "--wait-subscribers-s", "10"], tmp_path, "replay") as rep:
            assert rep.wait(60) == 0, rep.stderr
        deadline = time.monotonic() + 20
        while True:  # scrape until the monitor has caught up with the burst
            text = urllib.request.urlopen(f"http://127.0.0.1:{mport}/metrics", timeout=10).read().decode()
            if f"shm_result_latency_seconds_count {float(recs.n_day_passes)}" in text or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert mon.wait(60) == 0, mon.stderr
    live_res, live_al = outputs_of_recording(live)
    ref_res, ref_al = batch_outputs(recs, baseline)
    assert len(ref_res) == N_METHODS * recs.n_day_passes
    assert [repr(r) for r in live_res] == [repr(r) for r in ref_res]
    assert [repr(a) for a in live_al] == [repr(a) for a in ref_al] and ref_al
    samples = {(s.name, tuple(sorted(s.labels.items()))): s.value
               for fam in text_string_to_metric_families(text) for s in fam.samples}
    assert samples[("shm_passes_processed_total", (("bridge_id", "B1"), ("valid", "true")))] == recs.n_day_passes
    assert samples[("shm_result_latency_seconds_count", ())] >= recs.n_day_passes
    raised = {a.rule for a in ref_al if a.state == "raised"}
    for rule in raised:
        assert samples[("shm_alarm_level", (("bridge_id", "B1"), ("rule", rule)))] == 2


def _passes(path: Path) -> list[list[tuple[str, str, bytes]]]:
    """The recording's messages (topic, schema, bytes) grouped by pass (a log-time gap of more than 2.5 s)."""
    groups: list[list[tuple[str, str, bytes]]] = []
    last = None
    for raw in McapReader(path).messages():
        if last is None or raw.log_time_ns - last > 2_500_000_000:
            groups.append([])
        groups[-1].append((raw.topic, raw.channel.schema_name, bytes(raw.data)))
        last = raw.log_time_ns
    return groups


def _alarms_without(passes: list[list[tuple[str, str, bytes]]], lost: int, baseline: Path) -> list[Alarm]:
    """Alarms of one uninterrupted in-process run over every pass except the one lost at the kill."""
    from pipelines.baseline import load_baseline
    from pipelines.graph import build_graph
    from pipelines.items import Inbound, Outbound

    cfg = load_pipeline_config(default_pipeline_path())
    graph = build_graph(cfg, baseline=load_baseline(baseline), alarms=load_alarm_config(cfg.resolve(cfg.alarms)))
    items = [Inbound(t, decode(schema, data)) for k, p in enumerate(passes) if k != lost for t, schema, data in p]
    _, out = graph.run(items)
    return [o.payload for o in out if isinstance(o, Outbound) and isinstance(o.payload, Alarm)]


def passes_end_ns(p: list[tuple[str, str, bytes]]) -> int:
    """Latest data time of a pass's sample blocks, ns."""
    from shm.io.messages import SampleBlock

    return max(m.end_ns for m in (decode(schema, data) for _, schema, data in p) if isinstance(m, SampleBlock))


def test_sigkill_mid_stream_and_restart_loses_and_repeats_no_alarm(setup: tuple[DemoRecordings, Path],
                                                                    tmp_path: Path) -> None:
    recs, baseline = setup
    passes = _passes(recs.day)
    assert len(passes) == recs.n_day_passes == 7
    # pass 4 is in flight at the kill: its first half dies with the monitor, its second half reaches the
    # restarted one as an invalid fragment. Everything else must give exactly one uninterrupted run's alarms.
    ref_alarms = _alarms_without(passes, 4, baseline)
    assert any(a.state == "raised" and a.t_ns < passes_end_ns(passes[3]) for a in ref_alarms), ref_alarms
    port = free_port()
    state = tmp_path / "state.json"
    # this test process listens; each monitor connects to it (a restarted monitor simply connects again)
    args = monitor_args(port, baseline, "--state", str(state), "--record", str(tmp_path / "mon.mcap"),
                        role="--connect")
    got_alarms: list[Alarm] = []
    n_results = 0
    with open_session(ZenohConfig().with_endpoints(listen=(tcp(port),))) as node:
        sub = Subscriber(node, "shm/demo/**")
        pub = Publisher(node)

        def collect(timeout_s: float, until_results: int) -> None:
            nonlocal n_results
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline and n_results < until_results:
                for inc in sub.drain(0.1):
                    if "/alarms/" in inc.topic:
                        got_alarms.append(decode(inc.schema.name, inc.data))
                    elif "/results/" in inc.topic:
                        n_results += 1

        def send(msgs: list[tuple[str, str, bytes]]) -> None:
            for topic, _, data in msgs:
                pub.put(topic, data)

        with Proc(args, tmp_path, "monitor-1") as m1:
            m1.wait_for("monitor: ready", timeout_s=60)
            assert pub.wait_for_peers(1, 10)
            for p in passes[:4]:  # two healthy, two damaged: the first alarms are raised on pass 3
                send(p)
            collect(30, 4 * N_METHODS)
            assert n_results == 4 * N_METHODS and got_alarms, m1.stderr
            half = len(passes[4]) // 2
            send(passes[4][:half])
            time.sleep(0.3)
            m1.signal(signal.SIGKILL)
            m1.wait(10)
        with Proc(args, tmp_path, "monitor-2") as m2:
            m2.wait_for("monitor: ready", timeout_s=60)
            assert pub.wait_for_peers(1, 10, settle_s=0.5)
            send(passes[4][half:])
            for p in passes[5:]:
                send(p)
            collect(30, 6 * N_METHODS)
            assert n_results >= 6 * N_METHODS, m2.stderr
            time.sleep(1.0)
            collect(1, 10**9)
            # an operator acknowledges the first raised alarm
            rule = got_alarms[0].rule
            ack = Proc([*shm_command(), "monitor", "--config", str(default_pipeline_path()), "--acknowledge",
                        f"B1/{rule}", "--connect", tcp(port)], tmp_path, "ack")
            assert ack.wait(30) == 0, ack.stderr
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and not any(a.state == "acknowledged" for a in got_alarms):
                collect(0.2, 10**9)
            acks = [a for a in got_alarms if a.state == "acknowledged"]
            assert [(a.rule, a.level) for a in acks] == [(rule, "alarm")]
            got_alarms.remove(acks[0])
            m2.signal(signal.SIGINT)
            assert m2.wait(30) == 0, m2.stderr
    assert [repr(a) for a in got_alarms] == [repr(a) for a in ref_alarms]
    keys = [(a.rule, a.state, a.pass_id) for a in got_alarms]
    assert len(keys) == len(set(keys))
    # the killed monitor's recording stays readable up to its last flushed chunk
    res1, al1 = outputs_of_recording(tmp_path / "mon.mcap")
    assert len(res1) >= 5 and [repr(a) for a in al1] == [repr(a) for a in got_alarms[:len(al1)]]
