"""Integer-nanosecond time stamps and conversions.

All time stamps in messages and recordings are integer nanoseconds (``t0_ns``); seconds appear only
as floats relative to a stated origin.
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import numpy as np
from numpy.typing import NDArray

__all__ = ["NS_PER_S", "iso8601_to_ns", "ns_to_iso8601", "s_to_ns", "sample_times_ns"]

NS_PER_S = 1_000_000_000


def s_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds, rounded to the nearest nanosecond."""
    return int(round(t_s * NS_PER_S))


def sample_times_ns(t0_ns: int, n: int, fs_hz: float) -> NDArray[np.int64]:
    """Time stamps of ``n`` samples at ``fs_hz`` starting at ``t0_ns`` (rounded, no drift)."""
    if fs_hz <= 0:
        raise ValueError(f"fs_hz={fs_hz} must be > 0")
    k = np.arange(n, dtype=np.float64)
    return t0_ns + np.round(k * (NS_PER_S / fs_hz)).astype(np.int64)


_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)


def iso8601_to_ns(text: str) -> int:
    """An ISO 8601 date-time with a UTC offset (``2026-12-18T06:00:00Z``) as integer ns since the Unix epoch.

    Raises
    ------
    ValueError
        Not an ISO 8601 date-time, no UTC offset (a local time is ambiguous), or before the epoch
        (MCAP times are unsigned).
    """
    try:
        dt = datetime.fromisoformat(text)
    except (TypeError, ValueError):
        raise ValueError(f"{text!r} is not an ISO 8601 date-time such as 2026-12-18T06:00:00Z") from None
    if dt.tzinfo is None or dt.utcoffset() is None:
        raise ValueError(f"{text!r} has no UTC offset: add Z or +HH:MM")
    d = dt - _EPOCH  # exact integer arithmetic (no float seconds)
    ns = (d.days * 86_400 + d.seconds) * NS_PER_S + d.microseconds * 1_000
    if ns < 0:
        raise ValueError(f"{text!r} is before 1970-01-01T00:00:00Z (time stamps are unsigned)")
    return ns


def ns_to_iso8601(t_ns: int) -> str:
    """Integer ns since the Unix epoch as an ISO 8601 UTC date-time (microsecond resolution)."""
    return (_EPOCH + timedelta(microseconds=t_ns // 1_000)).isoformat().replace("+00:00", "Z")
