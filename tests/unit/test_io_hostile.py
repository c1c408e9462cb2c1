"""Hostile input at the codec boundary: every finding of the fuzzing issue as a regression test, and a
seeded mutation fuzzer over every schema.

Oracle: the contract of :func:`shm.io.codec.decode`: it returns a message whose fields lie inside
:mod:`shm.io.limits`, or raises :class:`~shm.io.errors.DecodeError` (with a bounded ``reason``) and
nothing else, for any bytes.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from shm.io import DecodeError, SampleBlock, decode, encode
from shm.io.errors import InvalidMessage
from shm.io.limits import MAX_T_NS
from shm.io.messages import Alarm, OdometryBlock, Result
from shm.meta import AxleEvent, BridgeInfo, Odometry, SensorInfo, TrainInfo, Truth, VehicleInfo

REASONS = {"malformed", "non_finite", "out_of_range", "empty", "too_large", "too_deep", "wrong_type"}
FUZZ_CASES = 6_000  # mutated messages per run: about 2 s on one core
FUZZ_SEED = 20240601


def _valid_messages() -> list[object]:
    sensors = (SensorInfo("acc0", "bridge", "acceleration", "m/s^2", 500.0, x_m=5.0),)
    return [
        SampleBlock("acc0", 7, 1_000_000_000, 500.0, "m/s^2", "acceleration", np.linspace(-1, 1, 50)),
        OdometryBlock(3, Odometry("T1", np.arange(4, dtype=np.int64) * 10**7, np.arange(4.0), np.full(4, 20.0))),
        AxleEvent("B1", 1_000_000_000, 0, 0, "enter", "T1"),
        Result("B1", "cwt", "B1/T1/1", 1_000_000_000, {"damage_index": 0.5}, 3.0, "T1", {"valid": True}),
        Alarm("B1", "r1", "cwt/damage_index", 2.0, 1.5, "alarm", "raised", "B1/T1/1", 1_000_000_000),
        Truth("run", 1, {"bridge": {"spans_m": [10.0]}}, ({"x_m": 1.0},), 0, {"temperature_c": 10.0}),
        BridgeInfo("B1", (10.0, 12.0), False, 0.0, sensors, {"E_pa": 2.1e11}),
        TrainInfo("T1", (VehicleInfo(0, "two_axle", (0.0, 2.5), {"mass_kg": 1e4}),), (), "test train"),
    ]


def _json_of(msg: object) -> tuple[str, dict]:
    schema, data = encode(msg)  # type: ignore[arg-type]
    return schema.name, json.loads(data)


def _bad(schema: str, d: dict) -> DecodeError:
    with pytest.raises(DecodeError) as info:
        decode(schema, json.dumps(d).encode())
    return info.value


def test_valid_messages_round_trip() -> None:
    for m in _valid_messages():
        schema, data = encode(m)  # type: ignore[arg-type]
        assert repr(decode(schema.name, data)) == repr(m)


def test_train_info_without_vehicles_is_rejected_not_a_crash() -> None:
    # finding: "vehicles": [] killed the monitor (need at least one array to concatenate)
    schema, d = _json_of(_valid_messages()[7])
    assert _bad(schema, {**d, "vehicles": []}).reason == "empty"
    d["vehicles"][0]["axle_offsets_m"] = []
    assert _bad(schema, d).reason == "empty"


@pytest.mark.parametrize("text, reason", [('1e999', "non_finite"), ('-1e999', "non_finite"), ('NaN', "non_finite"),
                                          ('Infinity', "non_finite"), ('"1"', "wrong_type"), ('true', "wrong_type"),
                                          ('1.5', "wrong_type"), (str(2**62 + 1), "out_of_range"),
                                          ('1' * 5000, "malformed"), ('1' * 4000, "out_of_range")])
def test_axle_event_time_stamps_are_range_checked(text: str, reason: str) -> None:
    # finding: t_ns = 1e999 (OverflowError) and integers of 5000 digits (ValueError) escaped
    schema, d = _json_of(_valid_messages()[2])
    raw = json.dumps(d).replace('"t_ns":1000000000', f'"t_ns":{text}').replace('"t_ns": 1000000000',
                                                                                f'"t_ns": {text}')
    with pytest.raises(DecodeError) as info:
        decode(schema, raw.encode())
    assert info.value.reason == reason


def test_deep_json_is_rejected() -> None:
    # finding: deeply nested JSON raised RecursionError in the Zenoh callback and in the file reader
    for depth in (40, 100_000):
        data = b'{"run_id":"r","seed":1,"scenario":' + b'{"a":' * depth + b"1" + b"}" * depth + b"}"
        with pytest.raises(InvalidMessage) as info:
            decode("shm.Truth", data)
        assert info.value.reason == "too_deep"


@pytest.mark.parametrize("fs_hz", [5e-324, 1e-300, 1e300, math.inf, math.nan, -1.0, 0.0])
def test_sample_block_rates_are_range_checked(fs_hz: float) -> None:
    # finding: fs_hz = 5e-324 passed the decoder and overflowed in the segmentation (end time = inf)
    good = _valid_messages()[0]
    b = SampleBlock(good.stream, good.seq, good.t0_ns, 500.0, good.unit, good.quantity, good.samples)
    data = bytearray(encode(b)[1])
    i = data.index(np.float64(500.0).tobytes())
    data[i:i + 8] = np.float64(fs_hz).tobytes()
    with pytest.raises(DecodeError):
        decode("shm.SampleBlock", bytes(data))


def test_sample_block_end_time_stays_in_range() -> None:
    b = SampleBlock("acc0", 1, MAX_T_NS - 10, 1.0, "m", "displacement", np.zeros(10))
    with pytest.raises(InvalidMessage):
        decode(*[encode(b)[0].name, encode(b)[1]])


def test_bridge_info_spans_and_sensor_rates_are_range_checked() -> None:
    schema, d = _json_of(_valid_messages()[6])
    assert _bad(schema, {**d, "spans_m": []}).reason == "empty"
    assert _bad(schema, {**d, "spans_m": [-1.0]}).reason == "out_of_range"
    assert _bad(schema, {**d, "spans_m": [None]}).reason == "wrong_type"
    bad_sensor = dict(d["sensors"][0], fs_hz=5e-324)
    assert _bad(schema, {**d, "sensors": [bad_sensor]}).reason == "out_of_range"
    assert _bad(schema, {**d, "bridge_id": ""}).reason == "empty"
    assert _bad(schema, {**d, "bridge_id": "x" * 1000}).reason == "too_large"


def _mutate(rng: np.random.Generator, data: bytes, is_json: bool) -> bytes:
    b = bytearray(data)
    how = rng.integers(6)
    if how == 0 and b:  # flip bytes
        for _ in range(int(rng.integers(1, 4))):
            b[int(rng.integers(len(b)))] = int(rng.integers(256))
    elif how == 1:  # truncate
        b = b[: int(rng.integers(len(b) + 1))]
    elif how == 2:  # splice a hostile token into the text or the bytes
        tokens = [b"1e999", b"-1e999", b"5e-324", b"NaN", b"[]", b"{}", b"null", b'"\\u0000"', b"[" * 50,
                  b"9" * 5000, b"18446744073709551616", b"-0", b'"../x"', b'"\xff"']
        t = tokens[int(rng.integers(len(tokens)))]
        i = int(rng.integers(len(b) + 1))
        j = min(len(b), i + int(rng.integers(0, 12)))
        b[i:j] = t
    elif how == 3 and is_json:  # replace one value of the JSON object
        try:
            d = json.loads(data)
            key = list(d)[int(rng.integers(len(d)))]
            vals = [None, [], {}, "", -1, 2**70, 1e308, -1e308, 5e-324, "x" * 300, [[[[]]]], True, float("nan")]
            d[key] = vals[int(rng.integers(len(vals)))]
            b = bytearray(json.dumps(d).encode())
        except ValueError:
            pass
    elif how == 4:  # random bytes
        b = bytearray(rng.integers(0, 256, int(rng.integers(0, 64)), dtype=np.uint8).tobytes())
    else:  # repeat a slice
        i = int(rng.integers(len(b) + 1))
        b = b[:i] + b[i:] * int(rng.integers(1, 4))
    return bytes(b)


def _within_limits(msg: object) -> None:
    """The decoded message's numbers are finite where the limits say so and its times are in range."""
    for name in ("t_ns", "t0_ns"):
        if hasattr(msg, name):
            assert abs(getattr(msg, name)) <= MAX_T_NS
    if isinstance(msg, SampleBlock):
        assert math.isfinite(msg.fs_hz) and msg.fs_hz > 0 and abs(msg.end_ns) <= MAX_T_NS
    if isinstance(msg, TrainInfo):
        assert msg.vehicles and len(msg.axle_offsets_m()) > 0
    if isinstance(msg, BridgeInfo):
        assert msg.spans_m and all(math.isfinite(s) and s > 0 for s in msg.spans_m)


def test_seeded_mutation_fuzz_raises_only_decode_errors() -> None:
    rng = np.random.default_rng(FUZZ_SEED)
    seeds = [(encode(m)[0], encode(m)[1]) for m in _valid_messages()]  # type: ignore[arg-type]
    t0 = time.perf_counter()
    reasons: dict[str, int] = {}
    accepted = 0
    for _ in range(FUZZ_CASES):
        schema, data = seeds[int(rng.integers(len(seeds)))]
        bad = _mutate(rng, data, schema.message_encoding == "json")
        try:
            msg = decode(schema.name, bad)
        except DecodeError as exc:
            assert exc.reason in REASONS, exc.reason
            reasons[exc.reason] = reasons.get(exc.reason, 0) + 1
            continue
        accepted += 1
        _within_limits(msg)
    assert sum(reasons.values()) + accepted == FUZZ_CASES
    assert len(reasons) >= 5  # the fuzzer reaches most checks
    assert time.perf_counter() - t0 < 30
