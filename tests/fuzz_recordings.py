"""Seeded corrupt variants of an MCAP recording, and the oracle for a command run on one.

Shared by ``tests/integration/test_recordings_fuzz.py`` (a bounded run) and
``benchmarks/bench_fuzz.py`` (the long run). The variants are built from the layout of the
pristine file (its top-level records), so each damage lands where it is meant to: in the header,
a chunk's compressed bytes, a record header, the summary or the footer.

Kinds (:data:`KINDS`):

- ``truncate``: cut at a random offset; ``truncate_head``: inside the magic, header, metadata or the
  first chunk's header; ``truncate_summary``: inside the data-end record, summary, footer or final magic
- ``flip_chunk``: bytes flipped in a chunk's compressed data (the chunk CRC or zstd catches them)
- ``flip_record_header``: a byte flipped in a record's opcode or length (any record, summary included)
- ``zero_range``: a random range overwritten with zeros
- ``duplicate_chunk``: a chunk and its message indexes stored twice; ``reorder_chunks``: two swapped
- ``bad_crc``: a chunk's CRC or the data-section CRC replaced by a wrong one
- ``inner_flip``: a chunk decompressed, bytes flipped in its records (message payloads, record headers)
  or a record length changed, then recompressed with correct sizes and CRC: the damage passes every
  check of the file format and reaches the record parser and the message decoders
- ``inner_field``: the same, but the time stamp or the sampling rate of one sample block set to a
  hostile value (far future or past, zero, a rate slightly off or out of range) in valid protobuf
- ``empty``: a zero-length file; ``random_magic``: the MCAP magic followed by random bytes (sometimes
  ending in the magic too, so the reader looks for a footer)
- ``huge_length``: a record length, a chunk's uncompressed or compressed size, or a length inside a
  chunk set to a huge value (2**63 - 1, 2**64 - 1, 2**40, or one past the end)

Oracle of a run (:func:`problem`): exit code 0, 1 or 2; no Python traceback on stderr; no internal
error turned into ``failed: SomeError: ...`` by the CLI's last-resort handler; finished within the
timeout; and, when a file cut inside its data section is read (exit code 0, or 1: nothing analysed,
or a replay nobody received), the output reports the truncation and the recovered messages.
"""

from __future__ import annotations

import contextlib
import io
import logging
import re
import struct
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import zstandard

__all__ = ["KINDS", "Layout", "Run", "Variant", "corrupt", "layout", "problem", "run_in_process", "variants"]

MAGIC = b"\x89MCAP0\r\n"
_REC = struct.Struct("<BQ")
_CHUNK_HEAD = struct.Struct("<QQQI")  # message start/end time, uncompressed size, uncompressed CRC
_OP_CHUNK, _OP_MESSAGE_INDEX, _OP_DATA_END = 0x06, 0x07, 0x0F
HUGE = (2**63 - 1, 2**64 - 1, 2**40)
_T0_DELTAS_NS = (-10**12, 10**9 // 3, 10**15, 10**18, 2**62)  # added to a block's t0 (2**62: the limit)
_FS_VALUES = (500.0 * (1 + 1e-9), 1e-300, 5e-324, 1e-5, 1e9, float("nan"), -500.0, 0.0)

KINDS = ("truncate", "truncate_head", "truncate_summary", "flip_chunk", "flip_record_header", "zero_range",
         "duplicate_chunk", "reorder_chunks", "bad_crc", "inner_flip", "inner_field", "empty", "random_magic",
         "huge_length")
TRUNCATIONS = ("truncate", "truncate_head", "truncate_summary")


@dataclass(frozen=True)
class Layout:
    """Top-level records of a well-formed MCAP file: ``(offset, opcode, length)`` each."""

    records: tuple[tuple[int, int, int], ...]
    size: int

    @property
    def chunks(self) -> list[tuple[int, int, int]]:
        return [r for r in self.records if r[1] == _OP_CHUNK]

    @property
    def data_end(self) -> int:
        """Offset of the data-end record (where the summary section begins)."""
        return next(off for off, op, _ in self.records if op == _OP_DATA_END)

    def chunk_group(self, k: int) -> tuple[int, int]:
        """Byte range of chunk ``k`` with the message-index records that follow it."""
        recs = self.records
        i = next(j for j, r in enumerate(recs) if r[1] == _OP_CHUNK and r[0] == self.chunks[k][0])
        end = recs[i][0] + 9 + recs[i][2]
        for off, op, ln in recs[i + 1:]:
            if op != _OP_MESSAGE_INDEX:
                break
            end = off + 9 + ln
        return recs[i][0], end


def layout(data: bytes) -> Layout:
    """The top-level records of ``data`` (a well-formed file: the fuzzer's seed)."""
    if data[:8] != MAGIC or data[-8:] != MAGIC:
        raise ValueError("the seed must be a complete MCAP file")
    out, off = [], len(MAGIC)
    while off < len(data) - len(MAGIC):
        op, ln = _REC.unpack_from(data, off)
        out.append((off, op, ln))
        off += 9 + ln
    return Layout(tuple(out), len(data))


@dataclass(frozen=True)
class Variant:
    """A corrupt file: its bytes, the kind of damage and where it is (``detail``).

    ``cut_in_data`` is true for a truncation inside the data section (messages are lost: the
    commands must say so when they succeed).
    """

    kind: str
    detail: str
    data: bytes
    cut_in_data: bool = False

    @property
    def name(self) -> str:
        return f"{self.kind}-{self.detail}"


def _int(rng: np.random.Generator, lo: int, hi: int) -> int:
    """A random integer in ``[lo, hi)`` (``lo`` when the range is empty)."""
    return int(rng.integers(lo, hi)) if hi > lo else lo


def _flip(b: bytearray, rng: np.random.Generator, lo: int, hi: int, n: int) -> list[int]:
    where = []
    for _ in range(n):
        i = _int(rng, lo, hi)
        b[i] ^= _int(rng, 1, 256)  # never 0: the byte changes
        where.append(i)
    return where


def _chunk_parts(data: bytes, off: int, ln: int) -> tuple[tuple[int, int, int, int], bytes, bytes]:
    """A chunk record's header, compression name and compressed records."""
    body = off + 9
    head = _CHUNK_HEAD.unpack_from(data, body)
    n = struct.unpack_from("<I", data, body + 28)[0]
    comp = data[body + 32:body + 32 + n]
    p = body + 32 + n
    clen = struct.unpack_from("<Q", data, p)[0]
    return head, comp, data[p + 8:p + 8 + clen]


def _chunk_record(head: tuple[int, int, int, int], comp: bytes, records: bytes) -> bytes:
    body = _CHUNK_HEAD.pack(*head) + struct.pack("<I", len(comp)) + comp + struct.pack("<Q", len(records)) + records
    return _REC.pack(_OP_CHUNK, len(body)) + body


def _recompress(comp: bytes, raw: bytes) -> bytes:
    if comp == b"zstd":
        return zstandard.ZstdCompressor().compress(raw)
    if comp == b"":
        return raw
    raise ValueError(f"the seed's chunks must be zstd or uncompressed, not {comp!r}")


def _inner_records(raw: bytes) -> list[tuple[int, int, int]]:
    out, p = [], 0
    while p + 9 <= len(raw):
        op, ln = _REC.unpack_from(raw, p)
        out.append((p, op, ln))
        p += 9 + ln
    return out


def _sample_block_fields(raw: bytes, p: int, ln: int) -> tuple[int, int] | None:
    """Offsets of ``t0_ns`` and ``fs_hz`` in the canonical sample block of the message record at ``p``."""
    body = p + 9 + 22  # opcode, length; channel id, sequence, log and publish times
    end = p + 9 + ln
    if body + 2 > end or raw[body] != 0x0A:
        return None
    i = body + 2 + raw[body + 1]
    if i < end and raw[i] == 0x10:
        i += 1
        while i < end and raw[i] & 0x80:
            i += 1
        i += 1
    if i + 18 > end or raw[i] != 0x19 or raw[i + 9] != 0x21:
        return None
    return i + 1, i + 10


def _rewrite_chunk(data: bytes, lay: Layout, rng: np.random.Generator,
                   mutate: Callable[[bytearray], str]) -> tuple[bytes, str]:
    """``data`` with one chunk's decompressed records mutated and the chunk rebuilt (valid CRC)."""
    import zlib

    k = _int(rng, 0, len(lay.chunks))
    off, _, ln = lay.chunks[k]
    (t0, t1, _, _), comp, packed = _chunk_parts(data, off, ln)
    raw = bytearray(zstandard.ZstdDecompressor().decompress(packed) if comp == b"zstd" else packed)
    what = mutate(raw)
    rec = _chunk_record((t0, t1, len(raw), zlib.crc32(raw)), comp, _recompress(comp, bytes(raw)))
    return data[:off] + rec + data[off + 9 + ln:], f"chunk{k}-{what}"


def corrupt(data: bytes, kind: str, rng: np.random.Generator, lay: Layout | None = None) -> Variant:
    """One corrupt variant of the well-formed recording ``data``.

    Parameters
    ----------
    data
        The pristine file (e.g. ``recordings/sample.mcap``).
    kind
        One of :data:`KINDS`.
    rng
        The source of every random choice (seeded by the caller: a run is reproducible).
    lay
        ``layout(data)``, when the caller has it already.
    """
    lay = lay or layout(data)
    size = len(data)
    chunks = lay.chunks
    if kind == "truncate":
        cut = _int(rng, 0, size)
        return Variant(kind, f"at{cut}", data[:cut], cut_in_data=cut < lay.data_end)
    if kind == "truncate_head":
        cut = _int(rng, 0, chunks[0][0] + 64)
        return Variant(kind, f"at{cut}", data[:cut], cut_in_data=True)
    if kind == "truncate_summary":
        cut = _int(rng, lay.data_end, size)
        return Variant(kind, f"at{cut}", data[:cut])
    if kind == "flip_chunk":
        off, _, ln = chunks[_int(rng, 0, len(chunks))]
        b = bytearray(data)
        where = _flip(b, rng, off + 9 + 48, off + 9 + ln, _int(rng, 1, 9))  # past the chunk's own header
        return Variant(kind, f"at{where[0]}", bytes(b))
    if kind == "flip_record_header":
        off, _, _ = lay.records[_int(rng, 0, len(lay.records))]
        b = bytearray(data)
        where = _flip(b, rng, off, off + 9, 1)
        return Variant(kind, f"at{where[0]}", bytes(b))
    if kind == "zero_range":
        start = _int(rng, 0, size)
        n = min(size - start, _int(rng, 1, 1 << _int(rng, 1, 17)))
        return Variant(kind, f"at{start}-len{n}", data[:start] + bytes(n) + data[start + n:])
    if kind == "duplicate_chunk":
        k = _int(rng, 0, len(chunks))
        a, e = lay.chunk_group(k)
        return Variant(kind, f"chunk{k}", data[:e] + data[a:e] + data[e:])
    if kind == "reorder_chunks":
        if len(chunks) < 2:
            raise ValueError("reorder_chunks needs a seed of at least two chunks")
        i, j = sorted(int(x) for x in rng.choice(len(chunks), 2, replace=False))
        (a1, e1), (a2, e2) = lay.chunk_group(i), lay.chunk_group(j)
        return Variant(kind, f"chunks{i}-{j}", data[:a1] + data[a2:e2] + data[e1:a2] + data[a1:e1] + data[e2:])
    if kind == "bad_crc":
        b = bytearray(data)
        if rng.random() < 0.25:  # the data-section CRC of the data-end record
            p, what = lay.data_end + 9, "data-end"
        else:
            k = _int(rng, 0, len(chunks))
            p, what = chunks[k][0] + 9 + 24, f"chunk{k}"
        old = struct.unpack_from("<I", b, p)[0]
        struct.pack_into("<I", b, p, (old + _int(rng, 1, 1 << 32)) & 0xFFFFFFFF)
        return Variant(kind, what, bytes(b))
    if kind == "inner_flip":
        def flip_inner(raw: bytearray) -> str:
            if rng.random() < 0.3:  # a record's length inside the chunk
                p, _, _ = _inner_records(bytes(raw))[_int(rng, 0, len(_inner_records(bytes(raw))))]
                new = [_int(rng, 0, 64), _int(rng, 0, len(raw)), HUGE[_int(rng, 0, len(HUGE))]][_int(rng, 0, 3)]
                struct.pack_into("<Q", raw, p + 1, new)
                return f"len{new}@{p}"
            where = _flip(raw, rng, 0, len(raw), _int(rng, 1, 9))
            return f"at{where[0]}"

        out, detail = _rewrite_chunk(data, lay, rng, flip_inner)
        return Variant(kind, detail, out)
    if kind == "inner_field":
        def set_field(raw: bytearray) -> str:
            blocks = [f for p, op, ln in _inner_records(bytes(raw)) if op == 0x05
                      and (f := _sample_block_fields(raw, p, ln)) is not None]
            if not blocks:
                return "no-block"
            t_at, fs_at = blocks[_int(rng, 0, len(blocks))]
            if rng.random() < 0.5:
                t0 = struct.unpack_from("<Q", raw, t_at)[0]
                new = (t0 + _T0_DELTAS_NS[_int(rng, 0, len(_T0_DELTAS_NS))]) % 2**64
                struct.pack_into("<Q", raw, t_at, new)
                return f"t0={new}@{t_at}"
            fs = _FS_VALUES[_int(rng, 0, len(_FS_VALUES))]
            struct.pack_into("<d", raw, fs_at, fs)
            return f"fs={fs}@{fs_at}"

        out, detail = _rewrite_chunk(data, lay, rng, set_field)
        return Variant(kind, detail, out)
    if kind == "empty":
        return Variant(kind, "0", b"")
    if kind == "random_magic":
        n = _int(rng, 0, 1 << _int(rng, 1, 17))
        body = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        tail = MAGIC if rng.random() < 0.5 else b""
        return Variant(kind, f"len{n}{'-magic' if tail else ''}", MAGIC + body + tail)
    if kind == "huge_length":
        value = HUGE[_int(rng, 0, len(HUGE))]
        where = _int(rng, 0, 4)
        b = bytearray(data)
        if where == 0:  # a top-level record's length
            off, _, _ = lay.records[_int(rng, 0, len(lay.records))]
            struct.pack_into("<Q", b, off + 1, value)
            return Variant(kind, f"record@{off}={value}", bytes(b))
        k = _int(rng, 0, len(chunks))
        off, _, _ = chunks[k]
        if where == 1:  # the chunk's uncompressed size
            struct.pack_into("<Q", b, off + 9 + 16, value)
            return Variant(kind, f"chunk{k}-usize={value}", bytes(b))
        if where == 2:  # the chunk's compressed length
            n = struct.unpack_from("<I", b, off + 9 + 28)[0]
            struct.pack_into("<Q", b, off + 9 + 32 + n, value)
            return Variant(kind, f"chunk{k}-clen={value}", bytes(b))

        def huge_inner(raw: bytearray) -> str:
            recs = _inner_records(bytes(raw))
            p = recs[_int(rng, 0, len(recs))][0]
            struct.pack_into("<Q", raw, p + 1, value)
            return f"len{value}@{p}"

        out, detail = _rewrite_chunk(data, lay, rng, huge_inner)
        return Variant(kind, detail, out)
    raise ValueError(f"kind={kind!r} must be one of {', '.join(KINDS)}")


def variants(data: bytes, rng: np.random.Generator, n: int, kinds: Sequence[str] = KINDS) -> Iterator[Variant]:
    """``n`` corrupt variants of ``data``, cycling through ``kinds`` (every kind appears ``n // len(kinds)``
    times or more)."""
    lay = layout(data)
    for i in range(n):
        yield corrupt(data, kinds[i % len(kinds)], rng, lay)


@dataclass(frozen=True)
class Run:
    """The outcome of one command: exit code (``None``: did not finish in time), output and wall time."""

    argv: tuple[str, ...]
    exit_code: int | None
    stdout: str
    stderr: str
    seconds: float
    escaped: str = ""  # an exception that escaped ``main`` (in-process runs), as "Type: message"


# The CLI's last-resort handler prints "shm CMD: failed: TypeName: message" for an unexpected exception;
# OSErrors print "failed: path: strerror" and Zenoh's "failed: Zenoh: ..." (real runtime failures).
_INTERNAL = re.compile(r"^shm \w+: failed: (?!Zenoh:)([A-Z][A-Za-z]*(?:Error|Exception)):", re.MULTILINE)
_RECOVERED = {"info": re.compile(r"^TRUNCATED: at byte offset \d+.*\nrecovered: \d+ messages", re.MULTILINE),
              "analyze": re.compile(r"truncated at byte offset \d+: recovered \d+ message"),
              "replay": re.compile(r"truncated at byte offset \d+")}


def problem(run: Run, variant: Variant | None = None) -> str | None:
    """What is wrong with ``run`` (``None``: the command handled the file correctly)."""
    if run.exit_code is None:
        return "hang"
    if run.escaped:
        return f"crash: {run.escaped}"
    if "Traceback (most recent call last)" in run.stderr:
        return "crash: traceback on stderr"
    if (m := _INTERNAL.search(run.stderr)) is not None:
        return f"crash: internal error {m.group(1)}"
    if run.exit_code not in (0, 1, 2):
        return f"crash: exit code {run.exit_code}"
    cmd = run.argv[0]
    if variant is not None and variant.cut_in_data and run.exit_code in (0, 1) and cmd in _RECOVERED:
        if not _RECOVERED[cmd].search(run.stdout + run.stderr):
            return "truncation not reported"
    return None


def run_in_process(argv: Sequence[str], *, timeout_s: float) -> Run:
    """``shm.cli.main.main(argv)`` in a watchdog thread, its output captured.

    A run still going after ``timeout_s`` is reported as a hang (``exit_code=None``); its thread is left
    behind (daemon) since Python cannot stop it. Not for commands that install signal handlers
    (``replay``, ``monitor``): those need the main thread (run them as subprocesses).
    """
    from shm.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    result: dict[str, object] = {}

    def target() -> None:
        try:
            result["rc"] = main(list(argv))
        except SystemExit as exc:  # argparse
            result["rc"] = exc.code if isinstance(exc.code, int) else 2
        except BaseException as exc:  # noqa: BLE001 - the point is to see anything that escapes
            result["escaped"] = f"{type(exc).__name__}: {exc}"[:500]
            result["rc"] = -1

    handler = logging.StreamHandler(err)
    root = logging.getLogger()
    root.addHandler(handler)
    t = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            th = threading.Thread(target=target, name=f"shm-{argv[0]}", daemon=True)
            th.start()
            th.join(timeout_s)
    finally:
        root.removeHandler(handler)
    dt = time.perf_counter() - t
    rc = result.get("rc") if not th.is_alive() else None
    return Run(tuple(argv), rc if isinstance(rc, int) else None, out.getvalue(), err.getvalue(), dt,
               str(result.get("escaped", "")))
