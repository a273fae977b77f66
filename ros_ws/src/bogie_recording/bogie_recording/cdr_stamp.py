"""The ``header.stamp`` of a serialized (CDR) message, read without deserializing it.

A message whose first field is ``std_msgs/Header`` starts, after the 4-byte CDR
encapsulation header, with ``builtin_interfaces/Time stamp``: ``int32 sec`` then
``uint32 nanosec`` (OMG CDR as used by ROS 2: XCDR1 plain, alignment relative to the
end of the encapsulation header, so both fields sit at offsets 4 and 8 unpadded).
The encapsulation's second byte selects the byte order (0x00 big endian, 0x01 little
endian; DDS-XTypes 1.3, section 7.6.3.1.2).
"""
from __future__ import annotations

import struct

_ENCAPSULATION_SIZE = 4
_STAMP = {0: struct.Struct(">iI"), 1: struct.Struct("<iI")}


def header_stamp_ns(cdr: bytes) -> int | None:
    """``header.stamp`` in ns since the epoch, or ``None`` if it cannot be a valid time.

    Only meaningful for a type whose first field is a header
    (:func:`~bogie_recording.message_definitions.starts_with_header`). ``None`` for
    a buffer too short, an unknown encapsulation, a negative time or ``nanosec >= 1e9``
    (MCAP times are unsigned).
    """
    if len(cdr) < _ENCAPSULATION_SIZE + 8:
        return None
    layout = _STAMP.get(cdr[1]) if cdr[0] == 0 else None
    if layout is None:
        return None
    sec, nanosec = layout.unpack_from(cdr, _ENCAPSULATION_SIZE)
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec
