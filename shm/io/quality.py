"""Stream-quality statistics: lost, duplicated and out-of-order blocks, and time discontinuities.

Each block stream carries a per-stream sequence number that grows by one per block. From the
sequence numbers in arrival order a :class:`QualityTracker` (``update`` / ``get``) counts

- ``missing``: sequence numbers never seen between the first and the last (lost blocks), in
  ``gaps`` runs;
- ``duplicates``: a sequence number seen again;
- ``out_of_order``: a block that arrives after a block with a higher sequence number;

and, from the block times of consecutive sequence numbers,

- ``time_gaps``: a block that starts later than the previous one ended (e.g. the pause between
  two passes of a triggered recording; not a loss);
- ``overlaps``: a block that starts before the previous one ended

(time gaps and overlaps are judged between in-order blocks with consecutive sequence numbers), and

- ``outliers``: a block whose sequence number lies more than :data:`MAX_SEQ_JUMP` from the stream's
  range and is not followed by its successor (a corrupt or forged number: it does not move the
  high-water mark);
- ``resets``: such a jump confirmed by the next block (the publisher restarted its sequence);
  counting starts afresh from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["QualityTracker", "StreamQuality"]


@dataclass(frozen=True)
class StreamQuality:
    """Quality statistics of one stream (see the module docstring for the definitions)."""

    blocks: int = 0
    samples: int = 0
    missing: int = 0
    gaps: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    time_gaps: int = 0
    overlaps: int = 0
    malformed: int = 0
    outliers: int = 0
    resets: int = 0

    @property
    def ok(self) -> bool:
        """No loss, duplicate, reordering, overlap or malformed message."""
        return not (self.missing or self.duplicates or self.out_of_order or self.overlaps or self.malformed
                    or self.outliers)


#: Lost sequence numbers remembered individually (to recognise late arrivals); beyond this a loss is only counted.
MAX_REMEMBERED_MISSING = 100_000
#: A sequence number farther than this from the stream's range is held until its successor confirms it.
MAX_SEQ_JUMP = 1_000_000


@dataclass
class QualityTracker:
    """Incremental :class:`StreamQuality` of one stream, in bounded memory.

    Only the highest sequence number, the end time of its block and the set of still-missing
    sequence numbers are kept, so a recorder can track a stream for days. Time gaps and overlaps are
    judged between blocks that arrive in order with consecutive sequence numbers.
    """

    _max_seq: int | None = None
    _min_seq: int = 0
    _last_end_ns: int = 0
    _missing: set[int] = field(default_factory=set)
    _missing_forgotten: int = 0
    _blocks: int = 0
    _samples: int = 0
    _duplicates: int = 0
    _out_of_order: int = 0
    _time_gaps: int = 0
    _overlaps: int = 0
    _malformed: int = 0
    _outliers: int = 0
    _resets: int = 0
    _held: tuple[int, int, int, int, int] | None = None  # an unconfirmed far jump: seq, t0, end, samples, tol

    def _lose(self, first: int, stop: int) -> None:
        room = MAX_REMEMBERED_MISSING - len(self._missing)
        n = stop - first
        if n > room:
            self._missing_forgotten += n - max(room, 0)
            stop = first + max(room, 0)
        self._missing.update(range(first, stop))

    def update(self, seq: int, *, t0_ns: int = 0, end_ns: int = 0, samples: int = 0, tolerance_ns: int = 0) -> None:
        """Account for one block arriving (in arrival order).

        Parameters
        ----------
        seq
            Its sequence number.
        t0_ns, end_ns
            Its first sample time and end time (one interval after the last sample), ns.
        samples
            Number of samples.
        tolerance_ns
            Largest start/end mismatch that still counts as contiguous (e.g. half a sample interval).
        """
        if self._max_seq is not None and not self._min_seq - MAX_SEQ_JUMP <= seq <= self._max_seq + MAX_SEQ_JUMP:
            held, self._held = self._held, (seq, t0_ns, end_ns, samples, tolerance_ns)
            if held is None or seq != held[0] + 1:
                self._blocks += 1
                if held is not None:
                    self._outliers += 1
                return
            self._resets += 1  # the jump is confirmed: count afresh from the held block
            self._held = None
            self._max_seq = None
            self._blocks -= 1  # the held block was counted when it arrived
            self.update(held[0], t0_ns=held[1], end_ns=held[2], samples=held[3], tolerance_ns=held[4])
        elif self._held is not None:
            self._held = None
            self._outliers += 1
        self._blocks += 1
        if self._max_seq is None:
            self._max_seq = self._min_seq = seq
            self._last_end_ns = end_ns
            self._samples += samples
            return
        if seq > self._max_seq:
            if seq > self._max_seq + 1:
                self._lose(self._max_seq + 1, seq)
            elif t0_ns > self._last_end_ns + tolerance_ns:
                self._time_gaps += 1
            elif t0_ns < self._last_end_ns - tolerance_ns:
                self._overlaps += 1
            self._max_seq = seq
            self._last_end_ns = end_ns
        elif seq in self._missing:
            self._missing.discard(seq)
            self._out_of_order += 1
        elif seq < self._min_seq:
            self._out_of_order += 1
            self._lose(seq + 1, self._min_seq)
            self._min_seq = seq
        else:
            self._duplicates += 1
            return
        self._samples += samples

    def malformed(self) -> None:
        """Account for one message that could not be decoded."""
        self._malformed += 1

    def get(self) -> StreamQuality:
        """The statistics so far."""
        missing = sorted(self._missing)
        gaps = sum(1 for i, m in enumerate(missing) if i == 0 or m != missing[i - 1] + 1)
        if self._missing_forgotten and not gaps:
            gaps = 1
        return StreamQuality(self._blocks, self._samples, len(missing) + self._missing_forgotten, gaps,
                             self._duplicates, self._out_of_order, self._time_gaps, self._overlaps, self._malformed,
                             self._outliers + (self._held is not None), self._resets)
