"""MCAP writing and reading.

Oracles: the independent ``mcap`` / ``mcap-protobuf-support`` readers (what Foxglove and the mcap
CLI rely on) and the closed-form sine signals of :mod:`shm.io.synthetic`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from shm.io import read_bundle, read_bundles, read_bundles_with_truth, read_frames, write_bundles
from shm.io.synthetic import sine, sine_passes
from shm.timebase import NS_PER_S


@pytest.fixture
def three_passes(tmp_path: Path) -> Path:
    path = tmp_path / "three.mcap"
    write_bundles(path, sine_passes(3, gap_s=2.0, duration_s=1.0), site="demo", block_s=0.1)
    return path


def test_standard_tools_decode_every_channel_without_our_code(three_passes: Path) -> None:
    with open(three_passes, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        encodings = {s.name: (s.encoding, ch.message_encoding) for ch in summary.channels.values()
                     for s in [summary.schemas[ch.schema_id]]}
        assert encodings["shm.SampleBlock"] == ("protobuf", "protobuf")
        assert encodings["shm.BridgeInfo"] == ("jsonschema", "json")
        n_blocks = 0
        for schema, _, message in reader.iter_messages():
            if schema.encoding == "jsonschema":
                doc = json.loads(message.data)
                assert set(json.loads(schema.data)["required"]) <= set(doc)
        for _, _, _, decoded in reader.iter_decoded_messages(topics=["shm/demo/bridge/B1/acc1"]):
            n_blocks += 1
            t0 = decoded.t0_ns
            t = t0 / NS_PER_S % 3.0 + np.arange(len(decoded.samples)) / decoded.fs_hz  # pass start every 3 s
            np.testing.assert_allclose(decoded.samples, sine(t, freq_hz=2.0, amplitude=2e-3), atol=1e-12)
        assert n_blocks == 30  # 3 passes x 1 s / 0.1 s blocks


def test_read_bundles_gives_one_bundle_per_pass_matching_the_formula(three_passes: Path) -> None:
    passes = read_bundles_with_truth(three_passes)
    assert [p.truth.pass_index for p in passes if p.truth] == [0, 1, 2]
    bundles = read_bundles(three_passes)
    for p, b in zip(passes, bundles, strict=True):  # the same measurements, the truth beside them
        assert set(p.bundle.records) == set(b.records) and p.bundle.axle_events == b.axle_events
        for name, r in b.records.items():
            np.testing.assert_array_equal(p.bundle.records[name].samples, r.samples)
    for k, b in enumerate(bundles):
        r = b.records["acc0"]
        assert r.t0_ns == k * 3 * NS_PER_S and len(r) == 1000
        np.testing.assert_allclose(r.samples, sine(r.times_s(), freq_hz=1.0, amplitude=1e-3), atol=1e-12)
        assert len(b.odometry.t_ns) == 100 and len(b.axle_events) == 2
        assert b.bridge.sensors[0].name == "acc0" and b.train.train_id == "T1"


def test_read_bundle_fills_pauses_with_nan_and_respects_a_time_window(three_passes: Path) -> None:
    b = read_bundle(three_passes)
    r = b.records["acc0"]
    assert len(r) == 7000 and np.isnan(r.samples).sum() == 4000  # 3 x 1 s of data, 2 x 2 s of pause
    w = read_bundle(three_passes, topics=["acc0"], start_ns=3 * NS_PER_S + NS_PER_S // 4, end_ns=4 * NS_PER_S)
    assert set(w.records) == {"acc0"}
    assert w.records["acc0"].t0_ns == 3 * NS_PER_S + NS_PER_S // 4 and len(w.records["acc0"]) == 750
    assert not hasattr(w, "truth")  # a bundle holds measurements only
    assert all(3 * NS_PER_S <= e.t_ns < 4 * NS_PER_S for e in w.axle_events)


def test_read_frames_per_sensor_and_topic_filters(three_passes: Path) -> None:
    frames = read_frames(three_passes, topics=["shm/*/train/**"])
    assert set(frames) == {"body0", "odometry"}
    df = frames["body0"]
    assert df.index.name == "t_ns" and len(df) == 3000 and df.attrs["unit"] == "m/s^2"
    t = (df.index.to_numpy() % (3 * NS_PER_S)) / NS_PER_S
    np.testing.assert_allclose(df["value"].to_numpy(), sine(t, freq_hz=3.0, amplitude=3e-3), atol=1e-12)
    assert list(frames["odometry"].columns) == ["train_id", "position_m", "speed_mps"]
    ev = read_frames(three_passes, topics=["shm/demo/events/B1"])["axle_events"]
    assert list(ev["kind"]) == ["enter", "leave"] * 3


def test_float32_files_are_half_the_size_and_read_back_as_float64(tmp_path: Path) -> None:
    bundles = sine_passes(1, duration_s=5.0, n_bridge=4)
    a = write_bundles(tmp_path / "f64.mcap", bundles, site="demo")
    b = write_bundles(tmp_path / "f32.mcap", bundles, site="demo", dtype="float32")
    assert b.bytes < 0.75 * a.bytes
    r = read_bundle(tmp_path / "f32.mcap").records["acc3"]
    assert r.samples.dtype == np.float64
    np.testing.assert_allclose(r.samples, bundles[0].bundle.records["acc3"].samples, rtol=1e-6, atol=1e-9)
