"""Errors of the recording library.

Every bad-input error is a ``ValueError`` subclass whose message names the file, type or
parameter and the problem, so the ``bogie`` command line can print it as one line.
"""
from __future__ import annotations

__all__ = ["MessageDefinitionError", "RecordingError", "TruncatedBagError"]


class RecordingError(ValueError):
    """A recording that cannot be written or read as asked (bad setting, file or type)."""


class TruncatedBagError(RecordingError):
    """An MCAP file that ends before its footer (the recorder was killed, the disk filled).

    Read it tolerantly (``read_messages(..., strict=False)``) or rewrite its readable part
    with :func:`bogie_recording.recover.recover`.
    """


class MessageDefinitionError(RecordingError):
    """A message type whose ``.msg`` definition (or a dependency's) cannot be found or parsed."""
