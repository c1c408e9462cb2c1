"""MCAP writing: zstd-compressed chunks, one channel per topic, schemas standard tools decode.

:class:`McapWriter` is the streaming writer (used by ``shm record`` and ``shm simulate --out``);
:func:`write_bundles` writes simulated passes in one call. Every channel carries its schema
(protobuf ``FileDescriptorSet`` or JSON Schema), so a recording opens in Foxglove and decodes with
``mcap-protobuf-support`` without this package. Chunk and data-section CRCs are written, and a
``shm`` metadata record names the site and the writer.

References
----------
MCAP specification, https://mcap.dev/spec
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Literal

from mcap.writer import CompressionType, Writer

from shm import __version__
from shm.bundle import Bundle, BundleWithTruth
from shm.io.framing import BundleEncoder, WireMessage
from shm.io.schemas import MessageSchema

__all__ = ["McapWriter", "WriteReport", "write_bundles"]

LIBRARY = f"shm.io {__version__}"
DEFAULT_CHUNK_SIZE = 1 << 20


@dataclass(frozen=True)
class WriteReport:
    """What a writer wrote.

    Parameters
    ----------
    path
        The file.
    messages
        Messages written.
    bytes
        File size, bytes.
    topics
        Messages per topic.
    start_ns, end_ns
        First and last log time, ns (0 when empty).
    """

    path: str
    messages: int
    bytes: int
    topics: dict[str, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0


class McapWriter:
    """Streaming MCAP writer.

    Parameters
    ----------
    path
        Output file (created or truncated).
    chunk_size
        Uncompressed chunk size that triggers compression, bytes. Smaller chunks lose less data
        when a writer is killed; larger ones compress better.
    compression
        ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
    metadata
        Written as an MCAP metadata record named ``shm``.
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 compression: Literal["zstd", "lz4", "none"] = "zstd",
                 metadata: dict[str, str] | None = None) -> None:
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in comp:
            raise ValueError(f"compression={compression!r} must be one of {sorted(comp)}")
        self.path = str(path)
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp[compression],
                              enable_data_crcs=True)
        self._writer.start(profile="", library=LIBRARY)
        self._writer.add_metadata("shm", {"writer": LIBRARY, **(metadata or {})})
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._counts: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._closed = False
        self.report: WriteReport | None = None

    def _channel(self, topic: str, schema: MessageSchema) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            sid = self._schemas.get(schema.name)
            if sid is None:
                sid = self._writer.register_schema(schema.name, schema.schema_encoding, schema.data)
                self._schemas[schema.name] = sid
            cid = self._writer.register_channel(topic, schema.message_encoding, sid)
            self._channels[topic] = cid
        return cid

    def add(self, topic: str, schema: MessageSchema, data: bytes, *, log_time_ns: int,
            publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """Append one message (``data`` is written as is)."""
        if self._closed:
            raise ValueError(f"{self.path}: writer is closed")
        if log_time_ns < 0 or (publish_time_ns is not None and publish_time_ns < 0):
            raise ValueError(f"{self.path}: {topic}: MCAP times are unsigned; log_time_ns={log_time_ns} "
                             "must be >= 0 (start the time axis at 0 or at the Unix epoch)")
        cid = self._channel(topic, schema)
        pub = log_time_ns if publish_time_ns is None else publish_time_ns
        self._writer.add_message(cid, int(log_time_ns), data, int(pub), sequence & 0xFFFFFFFF)
        self._counts[topic] = self._counts.get(topic, 0) + 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = int(log_time_ns)
        self._end_ns = max(self._end_ns, int(log_time_ns))

    def write(self, msg: WireMessage) -> None:
        """Append a :class:`~shm.io.framing.WireMessage`."""
        self.add(msg.topic, msg.schema, msg.data, log_time_ns=msg.log_time_ns, sequence=msg.seq)

    def flush(self) -> None:
        """Close the chunk in progress and flush it to disk (the file stays readable if killed)."""
        self._writer.flush()

    @property
    def bytes_written(self) -> int:
        """Bytes in the file so far (excluding the open chunk)."""
        return self._file.tell()

    @property
    def messages(self) -> int:
        """Messages added so far."""
        return sum(self._counts.values())

    def close(self) -> WriteReport:
        """Write the summary and footer and close the file (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                self._writer.finish()
            finally:
                self._file.close()
            self.report = WriteReport(self.path, self.messages, Path(self.path).stat().st_size,
                                      dict(self._counts), self._start_ns or 0, self._end_ns)
        assert self.report is not None
        return self.report

    def __enter__(self) -> McapWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def write_bundles(path: str | os.PathLike[str], bundles: Iterable[Bundle | BundleWithTruth], *, site: str,
                  block_s: float = 0.5, dtype: Literal["float64", "float32"] = "float64",
                  chunk_size: int = DEFAULT_CHUNK_SIZE,
                  compression: Literal["zstd", "lz4", "none"] = "zstd") -> WriteReport:
    """Write bundles (e.g. simulated passes) to an MCAP file, one topic per sensor.

    Parameters
    ----------
    path
        Output file.
    bundles
        Passes in time order; consumed lazily. The truth of a :class:`~shm.bundle.BundleWithTruth` is
        written to the run's truth channel.
    site
        Site name used in topics.
    block_s
        Sample block duration, s.
    dtype
        Sample type on disk: ``"float64"`` or the compact ``"float32"``.
    chunk_size
        Uncompressed chunk size, bytes.
    compression
        Chunk compression: ``"zstd"`` (default, smallest), ``"lz4"`` (faster to read) or ``"none"``.
    """
    enc = BundleEncoder(site=site, block_s=block_s, dtype=dtype)
    with McapWriter(path, chunk_size=chunk_size, compression=compression, metadata={"site": site}) as w:
        for b in bundles:
            for m in enc.messages(b):
                w.write(m)
    assert w.report is not None
    return w.report
