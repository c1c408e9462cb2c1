"""Plausibility limits of every wire field, and the checks that apply them.

The codec (:func:`shm.io.codec.decode`) is the single boundary between bytes from the network or a
file and the rest of the system: a message that parses but carries an implausible value (an
infinite time stamp, a sampling rate of ``5e-324`` Hz, an empty train, JSON nested a thousand deep)
raises :class:`~shm.io.errors.InvalidMessage` there, with a bounded ``reason`` label, so that every
consumer counts it and skips it instead of failing later in arithmetic far from the input.

The limits are deliberately generous (orders of magnitude beyond any real bridge, train or sensor):
they exist to keep arithmetic finite and memory bounded, not to judge the data.
"""

from __future__ import annotations

import math
from typing import Any

from shm.io.errors import InvalidMessage

__all__ = [
    "MAX_AXLES_PER_VEHICLE",
    "MAX_BLOCK_SAMPLES",
    "MAX_FS_HZ",
    "MAX_ITEMS",
    "MAX_JSON_BYTES",
    "MAX_JSON_DEPTH",
    "MAX_LENGTH_M",
    "MAX_STRING",
    "MAX_T_NS",
    "MIN_FS_HZ",
    "check_block",
    "check_depth",
    "check_fs_hz",
    "check_int",
    "check_length_m",
    "check_number",
    "check_str",
    "check_t_ns",
]

#: Largest absolute time stamp, ns (2**62 ns is about 146 years from the epoch; sums of two stay in int64).
MAX_T_NS = 2**62
#: Sampling-rate range, Hz (one sample a day to 1 GHz).
MIN_FS_HZ = 1e-5
MAX_FS_HZ = 1e9
#: Samples in one block (2**24 float64 are 128 MiB).
MAX_BLOCK_SAMPLES = 2**24
#: Characters in a name, unit or identifier.
MAX_STRING = 256
#: Items in one list or map of a JSON message (sensors, vehicles, spans, indices ...).
MAX_ITEMS = 10_000
#: Axles of one vehicle.
MAX_AXLES_PER_VEHICLE = 64
#: Largest length or offset (span, chainage, axle offset, position), m.
MAX_LENGTH_M = 1e7
#: Bytes of one JSON message, and nesting depth of its objects and arrays.
MAX_JSON_BYTES = 16 * 2**20
MAX_JSON_DEPTH = 32


def check_t_ns(v: int, name: str) -> int:
    """``v`` if it is a plausible integer-nanosecond time stamp (``|v| <= MAX_T_NS``)."""
    if not -MAX_T_NS <= v <= MAX_T_NS:
        raise InvalidMessage(f"{name}={_short(v)} ns is not a plausible time stamp (|t| <= 2**62)")
    return v


def check_fs_hz(v: float, name: str = "fs_hz") -> float:
    """``v`` if it is a finite sampling rate in ``[MIN_FS_HZ, MAX_FS_HZ]``."""
    if not math.isfinite(v):
        raise InvalidMessage(f"{name}={v} must be finite", "non_finite")
    if not MIN_FS_HZ <= v <= MAX_FS_HZ:
        raise InvalidMessage(f"{name}={v} Hz lies outside [{MIN_FS_HZ:g}, {MAX_FS_HZ:g}]")
    return v


def check_block(t0_ns: int, fs_hz: float, n_samples: int, name: str) -> None:
    """Check a sample block's header: time stamp, rate, size, and an end time that stays in range."""
    check_t_ns(t0_ns, f"{name}: t0_ns")
    check_fs_hz(fs_hz, f"{name}: fs_hz")
    if n_samples > MAX_BLOCK_SAMPLES:
        raise InvalidMessage(f"{name}: {n_samples} samples exceed {MAX_BLOCK_SAMPLES}", "too_large")
    if abs(t0_ns + n_samples * 1e9 / fs_hz) > MAX_T_NS:
        raise InvalidMessage(f"{name}: block end {t0_ns} + {n_samples} / {fs_hz} Hz is not a plausible time")


def check_number(v: Any, name: str, *, null: bool = False, lo: float = -math.inf, hi: float = math.inf) -> float:
    """``v`` as a float: a finite JSON number in ``[lo, hi]`` (``null`` as NaN when ``null=True``)."""
    if v is None and null:
        return math.nan
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InvalidMessage(f"{name}: expected a number, got {_short(v)}", "wrong_type")
    try:
        f = float(v)
    except OverflowError:
        raise InvalidMessage(f"{name}: {_short(v)} is out of range", "non_finite") from None
    if not math.isfinite(f):
        raise InvalidMessage(f"{name}={f} must be finite", "non_finite")
    if not lo <= f <= hi:
        raise InvalidMessage(f"{name}={f} lies outside [{lo:g}, {hi:g}]")
    return f


def check_length_m(v: Any, name: str, *, lo: float = -MAX_LENGTH_M) -> float:
    """A finite length or position within ``[lo, MAX_LENGTH_M]``, m."""
    return check_number(v, name, lo=lo, hi=MAX_LENGTH_M)


def check_int(v: Any, name: str, *, lo: int, hi: int) -> int:
    """``v`` as an int in ``[lo, hi]``; an integral float (``3.0``) is accepted, a bool or string is not."""
    if isinstance(v, bool):
        raise InvalidMessage(f"{name}: expected an integer, got {v!r}", "wrong_type")
    if isinstance(v, float):
        if not math.isfinite(v):
            raise InvalidMessage(f"{name}={v} must be finite", "non_finite")
        if v != int(v):
            raise InvalidMessage(f"{name}={v} is not an integer", "wrong_type")
        v = int(v)
    if not isinstance(v, int):
        raise InvalidMessage(f"{name}: expected an integer, got {_short(v)}", "wrong_type")
    if not lo <= v <= hi:
        raise InvalidMessage(f"{name}={_short(v)} lies outside [{lo}, {hi}]")
    return v


def check_str(v: Any, name: str, *, empty: bool = True) -> str:
    """``v`` if it is a string of at most ``MAX_STRING`` characters (non-empty unless ``empty``)."""
    if not isinstance(v, str):
        raise InvalidMessage(f"{name}: expected a string, got {_short(v)}", "wrong_type")
    if len(v) > MAX_STRING:
        raise InvalidMessage(f"{name}: {len(v)} characters exceed {MAX_STRING}", "too_large")
    if not v and not empty:
        raise InvalidMessage(f"{name} must not be empty", "empty")
    return v


def check_depth(obj: Any, name: str) -> None:
    """Raise if ``obj`` (parsed JSON) nests objects and arrays deeper than ``MAX_JSON_DEPTH``."""
    stack: list[tuple[Any, int]] = [(obj, 1)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, dict | list):
            if d > MAX_JSON_DEPTH:
                raise InvalidMessage(f"{name}: nested deeper than {MAX_JSON_DEPTH}", "too_deep")
            stack.extend((x, d + 1) for x in (o.values() if isinstance(o, dict) else o))


def _short(v: Any) -> str:
    """``repr(v)`` cut to 40 characters (a 5000-digit integer must not flood the log)."""
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 128:
        return f"<integer of {v.bit_length()} bits>"
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."
