"""Archives of recordings analysed together: their topics, sites, duplicates and time order.

``shm analyze a.mcap b.mcap`` runs one alarm sequence over the passes of every file in time order,
which is right for consecutive recordings of one bridge (a day split into files) and wrong for
files whose passes interleave in time (simulated runs that all start at t = 0, or the same day
recorded twice): their passes do not form one sequence. So before the alarms run:

- a file given twice, or a byte-identical copy of an earlier file, is dropped (and reported);
- files whose passes over the same bridge overlap in time are reported, naming both files, and
  their alarms are evaluated per file.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

__all__ = ["Overlap", "dedupe_files", "find_overlaps", "recording_sites", "recording_topics"]

_DIGEST_CHUNK = 1 << 20


def recording_topics(path: str | Path, *, skip_corrupt: bool = True) -> set[str]:
    """Topics of a recording: from its summary, or by reading it when the summary is missing."""
    try:
        from mcap.reader import make_reader

        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        if summary is not None and summary.channels:
            return {c.topic for c in summary.channels.values()}
    except Exception:  # noqa: BLE001 - truncated or damaged summary: read the data section instead
        pass
    from shm.io.mcap_read import McapReader

    reader = McapReader(path, skip_corrupt=skip_corrupt)
    for _ in reader.messages():
        pass
    return {c.topic for c in reader.channels.values()}


def recording_sites(path: str | Path) -> set[str]:
    """Sites of a recording's sensor and asset-info topics (``shm/<site>/...``)."""
    from shm.io.topics import parse_topic

    out = set()
    for t in recording_topics(path):
        info = parse_topic(t)
        if info is not None and info.kind not in ("results", "alarms", "truth"):
            out.add(info.site)
    return out


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(_DIGEST_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def dedupe_files(files: Sequence[str]) -> tuple[list[str], list[str]]:
    """``files`` without repeats and byte-identical copies (the first one is kept), and one note per file dropped."""
    kept: list[str] = []
    notes: list[str] = []
    by_path: dict[Path, str] = {}
    by_size: dict[int, list[str]] = {}
    digests: dict[str, str] = {}
    for f in files:
        p = Path(f).resolve()
        if p in by_path:
            notes.append(f"{f}: given more than once (as {by_path[p]}): analysed once")
            continue
        by_path[p] = f
        size = p.stat().st_size
        twin = None
        for other in by_size.get(size, []):
            d_other = digests.setdefault(other, _digest(Path(other)))
            if digests.setdefault(f, _digest(p)) == d_other:
                twin = other
                break
        if twin is not None:
            notes.append(f"{f}: same content as {twin}: dropped (its passes would count twice)")
            continue
        by_size.setdefault(size, []).append(f)
        kept.append(f)
    return kept, notes


@dataclass(frozen=True)
class Overlap:
    """Two files with passes over the same bridge in overlapping time ranges."""

    first: str
    second: str
    bridge_id: str
    start_ns: int
    end_ns: int

    def describe(self) -> str:
        def iso(t: int) -> str:
            return datetime.fromtimestamp(t / 1e9, tz=UTC).isoformat(timespec="seconds").replace("+00:00", "Z")

        return (f"{self.first} and {self.second} overlap in time on bridge {self.bridge_id} "
                f"({iso(self.start_ns)} to {iso(self.end_ns)}): their passes are not one sequence, so their "
                "alarms are evaluated per file (give recordings distinct times, e.g. `shm simulate --start`)")


def find_overlaps(spans: dict[str, dict[str, tuple[int, int]]]) -> list[Overlap]:
    """Pairs of files whose pass time ranges ``(first start, last end)`` per bridge intersect.

    Parameters
    ----------
    spans
        file → bridge → (start_ns, end_ns) of its passes.
    """
    out = []
    names = list(spans)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for bridge, (s0, e0) in spans[a].items():
                if bridge in spans[b]:
                    s1, e1 = spans[b][bridge]
                    if s0 <= e1 and s1 <= e0:
                        out.append(Overlap(a, b, bridge, max(s0, s1), min(e0, e1)))
    return out


def pass_spans(results: Sequence[Any]) -> dict[str, tuple[int, int]]:
    """bridge → (first start, last end) of the passes of one file's results, ns."""
    out: dict[str, tuple[int, int]] = {}
    for r in results:
        s = int(r.details.get("start_ns", r.t_ns))
        e = int(r.details.get("end_ns", r.t_ns))
        lo, hi = out.get(r.bridge_id, (s, e))
        out[r.bridge_id] = (min(lo, s), max(hi, e))
    return out
