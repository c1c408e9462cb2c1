"""Truncated and corrupt recordings.

Oracle: the chunk index written by the independent ``mcap`` writer (offsets and lengths of the
chunks), and the known number of messages per chunk.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader

from shm.io import CorruptFileError, McapReader, read_bundle, read_bundles, summarize, write_bundles
from shm.io.synthetic import sine_passes


@pytest.fixture
def multi_chunk(tmp_path: Path) -> tuple[Path, list, int]:  # type: ignore[type-arg]
    path = tmp_path / "chunks.mcap"
    report = write_bundles(path, sine_passes(2, duration_s=2.0, n_bridge=3), site="demo", block_s=0.1,
                           chunk_size=16_000)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 5
    return path, chunks, report.messages


def _messages(path: Path, **kw: object) -> tuple[int, McapReader]:
    r = McapReader(path, **kw)  # type: ignore[arg-type]
    return sum(1 for _ in r.messages()), r


def test_complete_file_reads_fully(multi_chunk) -> None:  # type: ignore[no-untyped-def]
    path, _, total = multi_chunk
    n, r = _messages(path)
    assert n == total and r.report.complete and r.report.truncated_at is None


def test_truncated_mid_chunk_recovers_the_complete_chunks(multi_chunk, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path, chunks, total = multi_chunk
    third = chunks[2]
    cut = third.chunk_start_offset + third.chunk_length // 2  # the writer died inside the third chunk
    short = tmp_path / "short.mcap"
    short.write_bytes(path.read_bytes()[:cut])
    n, r = _messages(short)
    assert r.report.truncated_at == third.chunk_start_offset
    assert 0 < n < total
    # the first two chunks' messages (their message indexes follow each chunk) are all there
    assert r.report.chunks == 2
    s = summarize(short)
    assert s.messages == n and any(i.kind == "truncated" for i in s.issues)
    b = read_bundle(short)
    assert len(b.records["acc0"]) > 0


def test_a_flipped_byte_names_the_file_and_the_chunk_offset(multi_chunk, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path, chunks, total = multi_chunk
    bad_chunk = chunks[1]
    data = bytearray(path.read_bytes())
    pos = bad_chunk.chunk_start_offset + bad_chunk.chunk_length // 2
    data[pos] ^= 0x5A
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(CorruptFileError) as exc:
        _messages(bad)
    assert exc.value.offset == bad_chunk.chunk_start_offset
    assert str(bad) in str(exc.value) and f"offset {bad_chunk.chunk_start_offset}" in str(exc.value)
    n, r = _messages(bad, skip_corrupt=True)
    assert 0 < n < total
    assert [i.offset for i in r.report.corrupt] == [bad_chunk.chunk_start_offset]


def test_a_damaged_length_field_resynchronises_on_the_next_chunk(multi_chunk, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path, chunks, total = multi_chunk
    data = bytearray(path.read_bytes())
    off = chunks[1].chunk_start_offset
    data[off + 8] = 0x7F  # the length's most significant byte: the record now claims to run past the end
    bad = tmp_path / "len.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(CorruptFileError) as exc:
        _messages(bad)
    assert exc.value.offset == off
    n, r = _messages(bad, skip_corrupt=True)
    assert 0 < n < total and r.report.chunks == len(chunks) - 1


def test_not_an_mcap_file(tmp_path: Path) -> None:
    p = tmp_path / "x.mcap"
    p.write_bytes(b"hello world, this is not mcap")
    with pytest.raises(CorruptFileError, match="bad magic"):
        _messages(p)


def test_a_block_time_stamp_far_off_is_refused_before_allocating_the_fill(tmp_path: Path) -> None:
    # finding (tests/fuzz_recordings.py, kind inner_field): one block's t0 moved 1e18 ns (~32 years)
    # made read_bundle allocate the NaN fill (terabytes: MemoryError) before its fill-factor check
    from shm.io.synthetic import sine_pass

    path = tmp_path / "far.mcap"
    write_bundles(path, [sine_pass(duration_s=1.0), sine_pass(duration_s=1.0, t0_ns=10**18, pass_index=1)],
                  site="demo")
    with pytest.raises(ValueError, match="pauses would need"):
        read_bundle(path)
    assert len(read_bundles(path)) == 2  # pass by pass, as the message says
