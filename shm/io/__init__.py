"""Codec and I/O: one message format for Zenoh and MCAP, MCAP writer and reader, pandas frames.

Message schemas and topics are documented in ``docs/data.md``.

The names below are imported on first use (PEP 562): importing one submodule (``shm.io.framing``
for ``shm simulate``) runs this file first, and importing every submodule here would pull in pandas
(:mod:`shm.io.reader`) for commands that never build a frame.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from shm.io.codec import Message, decode, encode
    from shm.io.errors import CorruptFileError, DecodeError
    from shm.io.framing import BundleEncoder, WireMessage, block_length
    from shm.io.mcap_read import McapReader, RawMessage, ScanReport
    from shm.io.mcap_write import McapWriter, WriteReport, write_bundles
    from shm.io.messages import Alarm, OdometryBlock, Result, SampleBlock
    from shm.io.quality import QualityTracker, StreamQuality
    from shm.io.reader import load_recording, read_bundle, read_bundles, read_bundles_with_truth, read_frames
    from shm.io.schemas import SCHEMAS, MessageSchema
    from shm.io.summary import RecordingSummary, format_summary, summarize
    from shm.io.topics import key_matches, parse_topic

_WHERE = {
    "Message": "codec", "decode": "codec", "encode": "codec",
    "CorruptFileError": "errors", "DecodeError": "errors",
    "BundleEncoder": "framing", "WireMessage": "framing", "block_length": "framing",
    "McapReader": "mcap_read", "RawMessage": "mcap_read", "ScanReport": "mcap_read",
    "McapWriter": "mcap_write", "WriteReport": "mcap_write", "write_bundles": "mcap_write",
    "Alarm": "messages", "OdometryBlock": "messages", "Result": "messages", "SampleBlock": "messages",
    "QualityTracker": "quality", "StreamQuality": "quality",
    "load_recording": "reader", "read_bundle": "reader", "read_bundles": "reader",
    "read_bundles_with_truth": "reader", "read_frames": "reader",
    "SCHEMAS": "schemas", "MessageSchema": "schemas",
    "RecordingSummary": "summary", "format_summary": "summary", "summarize": "summary",
    "key_matches": "topics", "parse_topic": "topics",
}

__all__ = [
    "SCHEMAS",
    "Alarm",
    "BundleEncoder",
    "CorruptFileError",
    "DecodeError",
    "McapReader",
    "McapWriter",
    "Message",
    "MessageSchema",
    "OdometryBlock",
    "QualityTracker",
    "RawMessage",
    "RecordingSummary",
    "Result",
    "SampleBlock",
    "ScanReport",
    "StreamQuality",
    "WireMessage",
    "WriteReport",
    "block_length",
    "decode",
    "encode",
    "format_summary",
    "key_matches",
    "load_recording",
    "parse_topic",
    "read_bundle",
    "read_bundles",
    "read_bundles_with_truth",
    "read_frames",
    "summarize",
    "write_bundles",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"shm.io.{_WHERE[name]}"), name)
