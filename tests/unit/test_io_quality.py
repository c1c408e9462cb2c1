"""Stream-quality statistics: lost, duplicated, out-of-order blocks and pauses.

Oracle: hand-counted sequences (the definitions in :mod:`shm.io.quality`), and a recording written
block by block with known defects.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shm.io import McapWriter, QualityTracker, SampleBlock, encode, summarize
from shm.io.topics import bridge_sensor_topic

MS = 1_000_000


def _track(seqs: list[int], starts: list[int] | None = None) -> QualityTracker:
    tr = QualityTracker()
    for i, s in enumerate(seqs):
        t0 = (starts[i] if starts else s * 100) * MS
        tr.update(s, t0_ns=t0, end_ns=t0 + 100 * MS, samples=100, tolerance_ns=MS)
    return tr


def test_clean_stream() -> None:
    q = _track(list(range(10))).get()
    assert q.ok and q.blocks == 10 and q.samples == 1000 and q.missing == q.gaps == 0


def test_gaps_duplicates_and_out_of_order() -> None:
    # arrivals: 0 1 2 [3, 4 lost] 5 5(dup) 7 6(late) [8 lost] 9
    q = _track([0, 1, 2, 5, 5, 7, 6, 9]).get()
    assert (q.missing, q.gaps, q.duplicates, q.out_of_order) == (3, 2, 1, 1)
    assert q.blocks == 8 and q.samples == 700 and not q.ok


def test_late_block_older_than_the_first_and_bounded_memory() -> None:
    q = _track([5, 6, 4]).get()
    assert (q.out_of_order, q.missing, q.duplicates) == (1, 0, 0)
    tr = _track([0, 900_000])  # a large loss: counted, not remembered one by one
    q = tr.get()
    assert q.missing == 900_000 - 1 and q.gaps == 1 and len(tr._missing) <= 100_000


def test_one_far_sequence_number_is_an_outlier_not_a_high_water_mark() -> None:
    # a forged or corrupt seq = 2**63 between 0..3 and 4..9: the stream is judged as if it were absent
    q = _track([0, 1, 2, 3, 2**63, 4, 5, 6, 7, 8, 9]).get()
    assert (q.outliers, q.missing, q.out_of_order, q.duplicates, q.resets) == (1, 0, 0, 0, 0)
    assert not q.ok


def test_a_far_jump_confirmed_by_its_successor_is_a_reset() -> None:
    # a publisher restarted far away: two consecutive numbers agree, counting goes on from them
    q = _track([10**9, 10**9 + 1, 10**9 + 2, 0, 1, 2, 3]).get()
    assert (q.resets, q.outliers, q.missing, q.out_of_order, q.duplicates) == (1, 0, 0, 0, 0)
    assert q.blocks == 7


def test_pause_with_consecutive_sequence_numbers_is_a_time_gap_not_a_loss() -> None:
    q = _track([0, 1, 2, 3], starts=[0, 100, 5000, 5100]).get()
    assert q.missing == 0 and q.time_gaps == 1 and q.overlaps == 0 and q.ok
    q = _track([0, 1], starts=[0, 50]).get()
    assert q.overlaps == 1 and not q.ok


def test_summary_of_a_recording_with_defects(tmp_path: Path) -> None:
    topic = bridge_sensor_topic("demo", "B1", "acc0")
    path = tmp_path / "defects.mcap"
    with McapWriter(path) as w:
        for seq in [0, 1, 3, 3, 2, 6]:  # 4, 5 lost; 3 duplicated; 2 late
            block = SampleBlock("acc0", seq, seq * 100 * MS, 1000.0, "m/s^2", "acceleration", np.zeros(100))
            schema, data = encode(block)
            w.add(topic, schema, data, log_time_ns=seq * 100 * MS)
        w.add(topic, schema, b"\x00garbage", log_time_ns=700 * MS)
    q = summarize(path).quality[topic]
    assert (q.missing, q.gaps, q.duplicates, q.out_of_order, q.malformed) == (2, 1, 1, 1, 1)
