"""Errors of the codec and the MCAP reader."""

from __future__ import annotations

__all__ = ["CorruptFileError", "DecodeError", "InvalidMessage"]


class DecodeError(ValueError):
    """Bytes that are not a valid message of the expected schema.

    Attributes
    ----------
    reason
        Short, bounded label for counters and metrics (``"malformed"`` for bytes that do not parse,
        see :class:`InvalidMessage` for the others).
    """

    reason: str = "malformed"


class InvalidMessage(DecodeError):
    """A message that parses but fails a range check of :mod:`shm.io.limits`.

    Parameters
    ----------
    message
        What is wrong, naming the field and the value.
    reason
        One of ``"non_finite"``, ``"out_of_range"``, ``"empty"``, ``"too_large"``, ``"too_deep"``,
        ``"wrong_type"``.
    """

    def __init__(self, message: str, reason: str = "out_of_range") -> None:
        super().__init__(message)
        self.reason = reason


class CorruptFileError(ValueError):
    """A recording whose bytes fail a check (CRC, record structure), naming the file and the offset.

    Parameters
    ----------
    path
        The file.
    offset
        Byte offset of the failing record from the start of the file.
    reason
        What failed.
    """

    def __init__(self, path: str, offset: int, reason: str) -> None:
        self.path = path
        self.offset = offset
        self.reason = reason
        super().__init__(f"{path}: corrupt data at byte offset {offset}: {reason} "
                         "(use --skip-corrupt / skip_corrupt=True to skip it)")
