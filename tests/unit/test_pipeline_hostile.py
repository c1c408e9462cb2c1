"""One bad message, or a duplicated chunk, must not change what the pipeline finds.

Oracle: the outputs (results, alarms, pass windows and data) of the same synthetic stream without
the bad message; streams read from MCAP files by the batch runner give the results of the clean file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipelines.config import load_pipeline_config
from pipelines.graph import Graph, build_graph
from pipelines.items import Inbound, Outbound, PassData
from pipelines.runners.batch import results_of_file
from pipelines.testing import messages, synthetic_passes, wire_messages
from shm.alarms import load_alarm_config
from shm.io import McapWriter, decode
from shm.io.messages import SampleBlock
from shm.io.schemas import SAMPLE_BLOCK, SCHEMAS
from shm.meta import TrainInfo

AMPS = [1.0, 1.0, 4.0, 4.0, 1.0]


@pytest.fixture(scope="module")
def graph(request: pytest.FixtureRequest) -> Graph:
    root = Path(request.config.rootpath)
    cfg = load_pipeline_config(root / "configs/pipelines/synthetic.toml")
    return build_graph(cfg, alarms=load_alarm_config(cfg.resolve(cfg.alarms)))


@pytest.fixture(scope="module")
def stream() -> list[Inbound]:
    return messages(synthetic_passes(AMPS))


def outputs(out: list) -> list:
    rows = []
    for o in out:
        if isinstance(o, Outbound):
            rows.append((o.topic, repr(o.payload)))
        elif isinstance(o, PassData):
            rows.append(("pass", o.info, {k: (r.t0_ns, r.samples.tobytes()) for k, r in o.bundle.records.items()}))
    return rows


def _first_block(stream: list[Inbound], after: int) -> int:
    return next(i for i, m in enumerate(stream) if i > after and isinstance(m.payload, SampleBlock))


@pytest.mark.parametrize("seq", [2**63, 2**64 - 1, 10**6, 0])
def test_one_far_sequence_number_does_not_disable_the_stream(graph: Graph, stream: list[Inbound], seq: int) -> None:
    # finding: seq = 2**63 on a bridge sensor made every later block a "duplicate_or_out_of_order"
    i = _first_block(stream, len(stream) // 3)
    b = stream[i].payload
    forged = Inbound(stream[i].topic, SampleBlock(b.stream, seq, b.end_ns, b.fs_hz, b.unit, b.quantity, b.samples))
    state, out = graph.run(stream[:i + 1] + [forged] + stream[i + 1:])
    _, ref = graph.run(stream)
    assert outputs(out) == outputs(ref)
    assert state["segmentation"].dropped.get("sequence_outlier") == 1


def test_a_restarted_sequence_confirmed_by_two_blocks_is_followed(graph: Graph, stream: list[Inbound]) -> None:
    # the publisher of one stream restarts at seq 0 between passes: its later passes are still analysed
    n = len(stream)
    topic = stream[_first_block(stream, 0)].topic
    cut = _first_block(stream, n // 2)
    shifted = []
    for k, m in enumerate(stream):
        if k >= cut and m.topic == topic and isinstance(m.payload, SampleBlock):
            b = m.payload
            m = Inbound(m.topic, SampleBlock(b.stream, b.seq - 10**7 if b.seq >= 10**7 else b.seq + 10**7, b.t0_ns,
                                             b.fs_hz, b.unit, b.quantity, b.samples))
        shifted.append(m)
    state, out = graph.run(shifted)
    assert state["segmentation"].dropped.get("sequence_reset") == 1
    n_passes = sum(1 for o in out if isinstance(o, PassData))
    assert n_passes == len(AMPS)


def test_train_info_without_vehicles_keeps_the_last_valid_one(graph: Graph, stream: list[Inbound]) -> None:
    # finding: a TrainInfo with "vehicles": [] after the valid one killed the monitor
    i = next(k for k, m in enumerate(stream) if isinstance(m.payload, TrainInfo))
    t = stream[i].payload
    empty = Inbound(stream[i].topic, TrainInfo(t.train_id, (), t.sensors, t.name))
    state, out = graph.run(stream[:i + 1] + [empty] + stream[i + 1:])
    _, ref = graph.run(stream)
    assert outputs(out) == outputs(ref)
    assert state["segmentation"].dropped.get("empty") == 1


def _write(path: Path, wire: list, extra: dict[int, tuple[str, str, bytes]] | None = None,
           repeat: tuple[int, int] | None = None) -> Path:
    """Write ``wire`` to an MCAP file, inserting ``extra[i]`` = (topic, schema, bytes) before message i
    and repeating messages ``repeat[0]:repeat[1]`` right after themselves (a duplicated chunk)."""
    extra = extra or {}
    with McapWriter(path, chunk_size=4096) as w:
        for i, m in enumerate(wire):
            if i in extra:
                topic, schema, data = extra[i]
                w.add(topic, SCHEMAS[schema], data, log_time_ns=m.log_time_ns)
            w.add(m.topic, m.schema, m.data, log_time_ns=m.log_time_ns)
            if repeat is not None and i == repeat[1] - 1:
                for d in wire[repeat[0]:repeat[1]]:
                    w.add(d.topic, d.schema, d.data, log_time_ns=d.log_time_ns)
    return path


def _results(path: Path, request: pytest.FixtureRequest) -> tuple[list[str], dict[str, int]]:
    cfg = load_pipeline_config(Path(request.config.rootpath) / "configs/pipelines/synthetic.toml")
    fr = results_of_file(str(path), cfg, None)
    return [repr(r) for r in fr.results], fr.dropped


def _hostile_payloads(wire: list) -> dict[str, tuple[str, str, bytes]]:
    ev = next(m for m in wire if m.schema.name == "shm.AxleEvent")
    tr = next(m for m in wire if m.schema.name == "shm.TrainInfo")
    blk = next(m for m in wire if m.schema is SAMPLE_BLOCK)
    d_tr = json.loads(tr.data)
    return {
        "t_ns_1e999": (ev.topic, "shm.AxleEvent", ev.data.replace(b'"t_ns":', b'"t_ns":1e999,"x":', 1)),
        "vehicles_empty": (tr.topic, "shm.TrainInfo", json.dumps({**d_tr, "vehicles": []}).encode()),
        "deep_json": (tr.topic, "shm.TrainInfo", b'{"train_id":"T","vehicles":' + b"[" * 100_000 + b"]" * 100_000
                      + b"}"),
        "fs_hz_5e-324": (blk.topic, "shm.SampleBlock", _with_rate(bytes(blk.data), 5e-324)),
        "garbage": (blk.topic, "shm.SampleBlock", b"\xff" * 40),
    }


def _with_rate(data: bytes, fs_hz: float) -> bytes:
    """``data`` (a sample block) with its rate field replaced by ``fs_hz``."""
    rate = np.float64(decode("shm.SampleBlock", data).fs_hz).tobytes()
    i = data.index(rate)
    return data[:i] + np.float64(fs_hz).tobytes() + data[i + 8:]


@pytest.mark.parametrize("kind", ["t_ns_1e999", "vehicles_empty", "deep_json", "fs_hz_5e-324", "garbage"])
def test_one_bad_message_in_a_file_is_skipped_and_counted(tmp_path: Path, request: pytest.FixtureRequest,
                                                          kind: str) -> None:
    # finding: one semantically bad message aborted `shm analyze` for the whole file
    wire = wire_messages(synthetic_passes(AMPS))
    clean, _ = _results(_write(tmp_path / "clean.mcap", wire), request)
    bad = _hostile_payloads(wire)[kind]
    at = len(wire) // 2 if kind != "vehicles_empty" else next(
        i for i, m in enumerate(wire) if m.schema.name == "shm.TrainInfo") + 1
    got, dropped = _results(_write(tmp_path / "bad.mcap", wire, {at: bad}), request)
    assert got == clean
    assert sum(v for k, v in dropped.items() if k not in ("foreign_topic",)) >= 1


def test_a_duplicated_chunk_does_not_count_passes_twice(tmp_path: Path, request: pytest.FixtureRequest) -> None:
    # finding: duplicated chunks (valid CRCs) counted passes twice and moved an alarm one pass early
    wire = wire_messages(synthetic_passes(AMPS))
    clean, _ = _results(_write(tmp_path / "clean.mcap", wire), request)
    n = len(wire)
    for lo, hi in ((n // 5, n // 5 + 40), (n // 3, n // 2), (0, n)):
        got, _ = _results(_write(tmp_path / f"dup{lo}.mcap", wire, repeat=(lo, hi)), request)
        assert got == clean, (lo, hi)
