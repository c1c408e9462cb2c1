"""Replay then record reproduces every message's bytes and its relative timing.

Oracle: the original file's payloads and log times (scaled by the replay rate).
"""

from __future__ import annotations

import json
import signal
from pathlib import Path

import numpy as np
import pytest

from pipelines.transport.testing import Proc, free_port, shm_command, tcp
from shm.io import McapReader, read_bundle, write_bundles
from shm.io.synthetic import sine_passes

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]

#: Timing tolerance of the loopback path (replay scheduler + Zenoh + recorder thread) on a shared
#: 2-core machine: median and 95th percentile of |recorded - original| relative times.
MEDIAN_TOL_S = 0.003
P95_TOL_S = 0.050


def _messages(path: Path) -> list[tuple[str, int, bytes]]:
    return [(m.topic, m.log_time_ns, bytes(m.data)) for m in McapReader(path).messages()]


def _record_replay(tmp_path: Path, src: Path, *replay_args: str) -> tuple[Path, dict]:  # type: ignore[type-arg]
    port = tcp(free_port())
    out = tmp_path / "rec.mcap"
    stats = tmp_path / "replay.json"
    with Proc([*shm_command(), "record", "--out", str(out), "--listen", port], tmp_path, "record") as rec:
        rec.wait_for("ready")
        with Proc([*shm_command(), "replay", str(src), "--connect", port, "--wait-subscribers-s", "10",
                   "--stats-json", str(stats), *replay_args], tmp_path, "replay") as rep:
            assert rep.wait(60) == 0, rep.stderr
        rec.signal(signal.SIGINT)
        assert rec.wait(20) == 0, rec.stderr
    return out, json.loads(stats.read_text())


@pytest.mark.serial  # millisecond timing tolerances: not beside other tests
def test_replay_then_record_reproduces_bytes_and_timing(tmp_path: Path) -> None:
    src = tmp_path / "in.mcap"
    write_bundles(src, sine_passes(2, gap_s=1.0, duration_s=1.5), site="demo", block_s=0.05)
    rate = 2.0
    out, stats = _record_replay(tmp_path, src, "--rate", str(rate))
    a, b = _messages(src), _messages(out)
    by_topic_a: dict[str, list[bytes]] = {}
    by_topic_b: dict[str, list[bytes]] = {}
    for t, _, d in a:
        by_topic_a.setdefault(t, []).append(d)
    for t, _, d in b:
        by_topic_b.setdefault(t, []).append(d)
    assert by_topic_b == by_topic_a  # every message, byte for byte, in per-topic order
    # timing: match messages one to one by (topic, bytes) and compare times relative to the first
    t_src = {(t, d): lt for t, lt, d in a}
    pairs = np.array([(t_src[(t, d)], lt) for t, lt, d in b], dtype=np.float64)
    rel_src = (pairs[:, 0] - pairs[0, 0]) / rate / 1e9
    rel_rec = (pairs[:, 1] - pairs[0, 1]) / 1e9
    err = np.abs((rel_rec - rel_src) - np.median(rel_rec - rel_src))
    assert np.median(err) < MEDIAN_TOL_S, (np.median(err), np.percentile(err, 95))
    assert np.percentile(err, 95) < P95_TOL_S, np.percentile(err, 95)
    assert stats["messages"] == len(a)


def test_replay_topic_filter_and_max_rate(tmp_path: Path) -> None:
    src = tmp_path / "in.mcap"
    write_bundles(src, sine_passes(1, duration_s=1.0), site="demo", block_s=0.1)
    out, stats = _record_replay(tmp_path, src, "--rate", "max", "--topics", "acc0", "shm/*/events/**")
    topics = {t for t, _, _ in _messages(out)}
    assert topics == {"shm/demo/bridge/B1/acc0", "shm/demo/events/B1", "shm/demo/info/bridge/B1",
                      "shm/demo/info/train/T1"}
    b = read_bundle(out)
    ref = read_bundle(src)
    np.testing.assert_array_equal(b.records["acc0"].samples, ref.records["acc0"].samples)


def test_replay_of_a_truncated_file_sends_the_prefix_and_a_corrupt_one_is_refused(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    src = tmp_path / "in.mcap"
    write_bundles(src, sine_passes(2, duration_s=1.0), site="demo", block_s=0.1, chunk_size=8000)
    data = src.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    stats = tmp_path / "s.json"
    p = Proc([*shm_command(), "replay", str(cut), "--rate", "max", "--listen", tcp(free_port()),
           "--stats-json", str(stats)], tmp_path, "cut")
    assert p.wait(30) == 1, p.stderr  # nobody subscribed: the prefix was read, but no one received it
    assert "no subscriber received" in p.stderr
    sent = json.loads(stats.read_text())["messages"]
    assert 0 < sent == sum(1 for _ in McapReader(cut).messages())
    with open(src, "rb") as f:
        chunk = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)[1]
    bad = bytearray(data)
    bad[chunk.chunk_start_offset + chunk.chunk_length - 5] ^= 0xFF
    (tmp_path / "bad.mcap").write_bytes(bytes(bad))
    p = Proc([*shm_command(), "replay", str(tmp_path / "bad.mcap"), "--rate", "max", "--listen", tcp(free_port())],
          tmp_path, "bad")
    assert p.wait(30) == 2
    assert f"offset {chunk.chunk_start_offset}" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    p = Proc([*shm_command(), "replay", str(tmp_path / "bad.mcap"), "--rate", "max", "--skip-corrupt",
           "--listen", tcp(free_port())], tmp_path, "skip")
    assert p.wait(30) == 1 and "no subscriber received" in p.stderr, p.stderr


_SLOW_SUBSCRIBER = """
import sys, time
from pipelines.transport.config import ZenohConfig
from pipelines.transport.session import open_session
from pipelines.transport.subscriber import Subscriber
got = []
def slow(inc):
    got.append(inc.data)
    time.sleep(float(sys.argv[2]))  # a consumer far slower than the replay at --rate max
with open_session(ZenohConfig(listen=(sys.argv[1],))) as node:
    Subscriber(node, "shm/*/**", on_message=slow)
    print("ready", flush=True)
    sys.stdin.readline()
    print("received", len(got), flush=True)
"""


def test_replay_at_max_rate_waits_until_a_slow_subscriber_has_every_message(tmp_path: Path) -> None:
    """Oracle: the file's message count. The replay ends (and closes its session) long before a consumer
    that takes 5 ms per message has read the stream; without the delivery barrier the tail still in
    flight was lost."""
    import subprocess
    import sys

    src = tmp_path / "in.mcap"
    write_bundles(src, sine_passes(2, duration_s=1.0), site="demo", block_s=0.02)
    n = len(_messages(src))
    port = tcp(free_port())
    sub = subprocess.Popen([sys.executable, "-c", _SLOW_SUBSCRIBER, port, "0.005"], cwd=Path(__file__).parents[2],
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert sub.stdout is not None and sub.stdout.readline().strip() == "ready", sub.stderr
        with Proc([*shm_command(), "replay", str(src), "--connect", port, "--wait-subscribers-s", "10",
                   "--rate", "max"], tmp_path, "replay") as rep:
            assert rep.wait(60) == 0, rep.stderr
        out, err = sub.communicate("\n", timeout=30)
    finally:
        sub.kill()
    assert f"received {n}" in out, (n, out, err)
    assert n > 300  # enough messages that the consumer falls seconds behind
