"""A bundle holds measurements only, and they stay as built; the truth travels in a separate object.

Oracles: Python's own refusals (``TypeError`` on item assignment and deletion of a read-only mapping,
``FrozenInstanceError`` on attribute assignment, ``TypeError`` on an unknown constructor argument); the
declared field types of the bundle and of everything they hold (no :class:`~shm.meta.Truth`, no ``Any``
through which one could travel); the pipeline's own outputs for the same stream without truth messages.
"""

from __future__ import annotations

import copy
import dataclasses
import pickle
import types
import typing
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shm.bundle import Bundle, BundleWithTruth
from shm.io import read_bundle, read_bundles, read_bundles_with_truth, write_bundles
from shm.io.framing import BundleEncoder
from shm.io.synthetic import sine_bundle, sine_pass, sine_passes
from shm.meta import Truth

TRUTH = Truth("run1", 7, {"name": "synthetic"}, ({"x_start_m": 1.0, "x_end_m": 2.0, "severity": 0.5},), 0,
              {"speed_mps": 20.0})


def test_records_cannot_be_assigned_replaced_or_deleted() -> None:
    b = sine_bundle()
    acc0 = b.records["acc0"]
    with pytest.raises(TypeError):
        b.records["acc0"] = b.records["acc1"]  # type: ignore[index]
    with pytest.raises(TypeError):
        b.records["new"] = acc0  # type: ignore[index]
    with pytest.raises(TypeError):
        del b.records["acc0"]  # type: ignore[attr-defined]
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.records = {}  # type: ignore[misc]
    for mutator in ("pop", "popitem", "clear", "update", "setdefault"):
        assert not hasattr(b.records, mutator), mutator
    assert set(b.records) == {"acc0", "acc1", "body0"} and b.records["acc0"] is acc0


def test_the_mapping_given_is_copied() -> None:
    b = sine_bundle()
    given = dict(b.records)
    c = Bundle(given, b.odometry, b.axle_events, b.bridge, b.train)
    given.pop("acc0")
    given["other"] = b.records["acc1"]
    assert set(c.records) == {"acc0", "acc1", "body0"}


def test_replace_copy_and_pickle_keep_the_records_read_only() -> None:
    b = sine_bundle()
    for c in (dataclasses.replace(b, axle_events=()), pickle.loads(pickle.dumps(b)), copy.deepcopy(b)):
        assert set(c.records) == set(b.records)
        np.testing.assert_array_equal(c.records["acc1"].samples, b.records["acc1"].samples)
        with pytest.raises(TypeError):
            c.records["acc0"] = b.records["acc1"]  # type: ignore[index]


def test_a_bundle_pickled_with_a_truth_field_and_a_dict_loads_as_measurements_only() -> None:
    # a pickle of the former Bundle (records a dict, a ``truth`` field) is the class and its __dict__
    b = sine_bundle()
    former = object.__new__(Bundle)
    former.__dict__.update(records=dict(b.records), odometry=b.odometry, axle_events=b.axle_events,
                           bridge=b.bridge, train=b.train, truth=TRUTH)
    data = pickle.dumps(former)
    assert b"truth" in data and b"run1" in data  # the bytes do carry the old field
    old = pickle.loads(data)
    assert type(old) is Bundle and not hasattr(old, "truth")
    with pytest.raises(TypeError):
        old.records["acc0"] = b.records["acc1"]


def test_a_bundle_has_no_truth_and_takes_none() -> None:
    b = sine_bundle()
    assert not hasattr(b, "truth")
    assert [f.name for f in dataclasses.fields(Bundle)] == ["records", "odometry", "axle_events", "bridge", "train"]
    with pytest.raises(TypeError, match="truth"):
        Bundle(b.records, b.odometry, b.axle_events, b.bridge, b.train, truth=TRUTH)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        Bundle(b.records, b.odometry, b.axle_events, b.bridge, b.train, TRUTH)  # type: ignore[call-arg]


def _reachable(tp: Any, seen: set[Any]) -> None:
    """Every type named in ``tp``'s declaration, and in the fields of the dataclasses among them."""
    if tp in seen or getattr(tp, "__module__", "").startswith("numpy"):
        return  # numpy arrays hold numbers
    seen.add(tp)
    for arg in typing.get_args(tp):
        _reachable(arg, seen)
    origin = typing.get_origin(tp)
    if origin is not None:
        _reachable(origin, seen)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        for hint in typing.get_type_hints(tp).values():
            _reachable(hint, seen)


def test_nothing_a_bundle_holds_can_lead_to_the_truth() -> None:
    """The declared types of every field, recursively: no Truth, no Any or object that could hide one."""
    seen: set[Any] = set()
    _reachable(Bundle, seen)
    assert Truth not in seen and BundleWithTruth not in seen
    assert Any not in seen and object not in seen
    assert {"Record", "BridgeInfo", "TrainInfo", "Odometry", "AxleEvent", "SensorInfo", "VehicleInfo"} <= {
        t.__name__ for t in seen if isinstance(t, type)}  # the walk reached what a bundle holds


def test_the_encoder_writes_the_truth_only_when_given_beside_the_bundle() -> None:
    p = sine_pass(pass_index=3)
    alone = BundleEncoder(site="s").messages(p.bundle)
    both = BundleEncoder(site="s").messages(p)
    truth_msgs = [m for m in both if "/truth/" in m.topic]
    assert len(truth_msgs) == 1 and truth_msgs[0].topic == "shm/s/truth/run1"
    assert [(m.topic, m.log_time_ns, m.data, m.seq) for m in both if m not in truth_msgs] == \
        [(m.topic, m.log_time_ns, m.data, m.seq) for m in alone]
    assert not [m for m in alone if "/truth/" in m.topic]


def test_truth_is_read_beside_the_bundles_never_into_them(tmp_path: Path) -> None:
    path = tmp_path / "p.mcap"
    write_bundles(path, sine_passes(2, gap_s=2.0, duration_s=1.0), site="demo", block_s=0.1)
    with_truth = read_bundles_with_truth(path)
    assert [type(p) for p in with_truth] == [BundleWithTruth] * 2
    assert [p.truth.pass_index for p in with_truth if p.truth is not None] == [0, 1]
    for b in (*read_bundles(path), read_bundle(path), *(p.bundle for p in with_truth)):
        assert type(b) is Bundle and not hasattr(b, "truth")
        assert isinstance(b.records, typing.Mapping) and not isinstance(b.records, dict | types.MappingProxyType)
    plain = tmp_path / "plain.mcap"  # measured data: no truth channel, truth None
    write_bundles(plain, [p.bundle for p in sine_passes(1)], site="demo")
    assert [p.truth for p in read_bundles_with_truth(plain)] == [None]


def test_the_pipeline_passes_measurements_only_and_ignores_truth_on_the_stream(repo_root: Path) -> None:
    from pipelines.config import load_pipeline_config
    from pipelines.graph import build_graph
    from pipelines.items import Outbound, PassData
    from pipelines.testing import messages, synthetic_passes
    from shm.alarms import load_alarm_config

    cfg = load_pipeline_config(repo_root / "configs/pipelines/synthetic.toml")
    graph = build_graph(cfg, alarms=load_alarm_config(cfg.resolve(cfg.alarms)))
    passes = synthetic_passes([1.0, 1.0, 4.0])
    labelled = [BundleWithTruth(b, dataclasses.replace(TRUTH, pass_index=k)) for k, b in enumerate(passes)]
    stream = messages(labelled)
    assert sum(1 for m in stream if isinstance(m.payload, Truth)) == 3  # the truth is on the stream
    _, out = graph.run(stream)
    _, ref = graph.run(messages(passes))
    got = [o for o in out if isinstance(o, PassData)]
    assert len(got) == 3
    for o in got:
        assert type(o.bundle) is Bundle and not hasattr(o.bundle, "truth")
        with pytest.raises(TypeError):
            o.bundle.records["x"] = o.bundle.records["deck_acc"]  # type: ignore[index]
    assert [repr(o.payload) for o in out if isinstance(o, Outbound)] == \
        [repr(o.payload) for o in ref if isinstance(o, Outbound)]
