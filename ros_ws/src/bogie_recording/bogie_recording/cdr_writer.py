"""Encode ROS 2 messages as CDR bytes from their ``ros2msg`` definition, arrays straight from numpy.

The writing side of :mod:`bogie_recording.cdr` (the same layout, the same decoding plan,
:func:`~bogie_recording.cdr.definition_plan`): little-endian plain CDR (XCDR1, encapsulation
``00 01 00 00``), each primitive aligned to its size (at most 8) counted from the end of the
4-byte header, a string as a uint32 length including its NUL and the bytes, a sequence as a
uint32 count and the elements. A node publishes the bytes as a serialized message
(``rclpy.publisher.Publisher.publish`` takes ``bytes``: no rosidl message built in Python, no
conversion to C, no second serialization), and a sequence of a primitive type is taken as it is
given, a numpy array (or any buffer) of the field's type, and copied once, into the message.

:func:`encoder_for` gives ``encode(message) -> bytes`` for a type; the message's fields are read
by name from attributes or, for a ``dict``, keys (a rosidl message, a decoded
:class:`~bogie_recording.cdr.Message` or a plain dict of the values all work). The bytes are
those of ``rclpy.serialization.serialize_message`` of the same message (tested byte for byte).
"""
from __future__ import annotations

import functools
import struct
from typing import Any, Callable

import numpy as np

from .cdr import CdrError, definition_plan

#: Encapsulation of little-endian plain CDR: what rmw_fastrtps writes on x86-64 and ARM.
HEADER = b"\x00\x01\x00\x00"
_ORDER = "<"
_U32 = struct.Struct("<I")
_PADS = tuple(bytes(k) for k in range(8))


def _field(message, name: str):
    return message[name] if isinstance(message, dict) else getattr(message, name)


class _Writer:
    """The parts of one message's bytes and the position after them (counted from the header's end)."""

    __slots__ = ("parts", "pos")

    def __init__(self):
        self.parts, self.pos = [HEADER], 0

    def align(self, size: int) -> None:
        pad = -self.pos % size
        if pad:
            self.parts.append(_PADS[pad])
            self.pos += pad

    def put(self, data, size: int, alignment: int) -> None:
        self.align(alignment)
        self.parts.append(data)
        self.pos += size

    def count(self, n: int) -> None:
        self.put(_U32.pack(n), 4, 4)

    def string(self, text) -> None:
        data = text.encode("utf-8") + b"\x00"
        self.count(len(data))
        self.parts.append(data)
        self.pos += len(data)


def _write(plan: list, message, out: _Writer) -> None:
    for name, kind, spec, length in plan:
        value = _field(message, name)
        if kind == "prim":
            packer, dtype, size = spec
            if length is None:
                out.put(packer.pack(value), size, size)
                continue
            array = np.ascontiguousarray(value if not isinstance(value, (bytes, bytearray)) else
                                         np.frombuffer(value, np.uint8), dtype=dtype)
            if array.ndim != 1:
                array = array.reshape(-1)
            if length < 0:
                out.count(array.size)
            elif array.size != length:
                raise CdrError(f"field {name}: {array.size} values for an array of {length}")
            if array.size:
                out.put(memoryview(array).cast("B"), array.nbytes, size)
        elif kind == "string":
            if length is None:
                out.string(value)
                continue
            for item in _items(name, value, length, "strings", out):
                out.string(item)
        elif length is None:
            _write(spec, value, out)
        else:
            for item in _items(name, value, length, "messages", out):
                _write(spec, item, out)


def _items(name: str, value, length: int, what: str, out: _Writer) -> list:
    """The items of a sequence (its count written) or of a fixed array (``length`` of them) of
    strings or messages."""
    items = list(value)
    if length < 0:
        out.count(len(items))
    elif len(items) != length:
        raise CdrError(f"field {name}: {len(items)} {what} for an array of {length}")
    return items


@functools.lru_cache(maxsize=64)
def encoder_for(definition: str, type_name: str) -> Callable[[Any], bytes]:
    """A function encoding a message of ``type_name`` (whose complete ``ros2msg``
    ``definition`` is given, as :func:`bogie_recording.cdr.decoder_for` takes it) as
    little-endian CDR bytes; a value that does not fit its field raises :class:`CdrError`
    (or ``struct.error`` / ``TypeError`` / ``ValueError`` from the conversion)."""
    plan = definition_plan(definition, type_name, _ORDER)

    def encode(message) -> bytes:
        out = _Writer()
        _write(plan, message, out)
        return b"".join(out.parts)

    return encode
