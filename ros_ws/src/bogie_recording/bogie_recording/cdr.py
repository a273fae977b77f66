"""Decode ROS 2 CDR messages from their ``ros2msg`` definition, arrays straight into numpy.

The recorder stores each message as the CDR bytes the middleware delivered and each
type's complete definition as the MCAP schema (the type's ``.msg`` followed by its
dependencies, sections separated by a line of ``=`` and ``MSG: pkg/Name``; see
``bogie_recording.message_definitions``).  :func:`decoder_for` turns such a
definition into a decoder whose field offsets follow from the definition itself, so a
field added to a message (a run identity, say) changes nothing here.

CDR layout (OMG CDR as ROS 2 uses it, XCDR1 "plain": DDS-XTypes 1.3 section 7.4.3): a
4-byte encapsulation header (byte 1: 0x00 big endian, 0x01 little endian), then the
fields in order, each primitive aligned to its size (at most 8) counted from the end of
the header; a string is a uint32 length (including the terminating NUL) and the bytes;
a sequence ``T[]`` (or ``T[<=N]``) a uint32 element count and the elements, a fixed
array ``T[N]`` the elements alone; a nested message is its fields in order.  A
sequence of a primitive type is returned as a read-only numpy array over the message's
buffer (``numpy.frombuffer`` at the sequence's offset: no copy, no per-value work);
strings as ``str``, nested messages as :class:`Message` objects.
"""
from __future__ import annotations

import functools
import keyword
import struct
from typing import Callable

import numpy as np

ENCAPSULATION = 4
# name: (struct format, numpy dtype code, size)
_PRIMITIVES = {
    "bool": ("?", "?", 1), "byte": ("B", "u1", 1), "char": ("B", "u1", 1), "uint8": ("B", "u1", 1),
    "int8": ("b", "i1", 1), "int16": ("h", "i2", 2), "uint16": ("H", "u2", 2), "int32": ("i", "i4", 4),
    "uint32": ("I", "u4", 4), "int64": ("q", "i8", 8), "uint64": ("Q", "u8", 8), "float32": ("f", "f4", 4),
    "float64": ("d", "f8", 8),
}
#: Encapsulation byte 1 (the byte order) -> struct / numpy byte order.
BYTE_ORDERS = {0: ">", 1: "<"}
SEPARATOR = "=" * 80


class CdrError(ValueError):
    """A definition that cannot be parsed, or a payload that does not fit its definition."""


class Message:
    """A decoded message: its fields as attributes (``repr`` lists them, ``==`` compares them).

    Built by :func:`message_maker`'s functions, each making instances of its own subclass
    (one per set of field names): an instance and one attribute set per field, with the
    keys shared by every instance of the subclass, takes about a third of the time of a
    ``SimpleNamespace(**fields)``, which counts at thousands of messages per second."""

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __repr__(self) -> str:
        return f"Message({', '.join(f'{k}={v!r}' for k, v in self.__dict__.items())})"

    def __eq__(self, other) -> bool:
        return isinstance(other, Message) and vars(self) == vars(other)

    __hash__ = None

    def __reduce__(self):
        return _remade, (tuple(vars(self)), tuple(vars(self).values()))


@functools.lru_cache(maxsize=256)
def message_class(field_names: tuple[str, ...]) -> type:
    """The :class:`Message` subclass of the messages with these fields (one per field set, so
    that its instances share their attribute keys)."""
    return type("Message", (Message,), {})


def attribute_setter(target: str, name: str, value: str) -> str:
    """A line of Python source setting field ``name`` of ``target`` to ``value`` (a field
    named by a Python keyword, which cannot be an attribute in source, through ``__dict__``)."""
    return f"{target}.__dict__[{name!r}] = {value}" if keyword.iskeyword(name) else f"{target}.{name} = {value}"


@functools.lru_cache(maxsize=256)
def message_maker(field_names: tuple[str, ...]) -> Callable[..., Message]:
    """A function ``make(v0, v1, ...)`` returning a :class:`Message` with these fields (in
    this order) set to its arguments."""
    values = [f"v{i}" for i in range(len(field_names))]
    sets = ["    " + attribute_setter("m", name, value) for name, value in zip(field_names, values)]
    text = "\n".join([f"def make({', '.join(values)}):", "    m = new(Kind)", *sets, "    return m"])
    names = {"new": object.__new__, "Kind": message_class(field_names)}
    exec(compile(text, "<message maker>", "exec"), names)   # noqa: S102 (source built above)
    return names["make"]


def _remade(field_names: tuple[str, ...], values: tuple) -> Message:
    """A pickled :class:`Message` made again."""
    return message_maker(field_names)(*values)


def parse_definition(text: str, type_name: str) -> dict[str, list[tuple[str, str]]]:
    """``{type: [(field type, field name), ...]}`` of a complete ``ros2msg`` definition; the
    first section is ``type_name`` (``pkg/msg/Name`` or ``pkg/Name``).  Constants and
    comments are left out."""
    sections, current, name = {}, [], _short(type_name)
    for line in text.splitlines():
        if line.strip() == SEPARATOR:
            sections[name], current = current, []
            continue
        if line.startswith("MSG:"):
            name = _short(line[4:].strip())
            continue
        code = line.split("#", 1)[0].strip()
        if not code:
            continue
        parts = code.split(None, 2)
        if len(parts) < 2:
            raise CdrError(f"{name}: cannot parse the line {line!r}")
        field_type, field_name = parts
        if "=" in field_name or (len(parts) == 3 and parts[2].startswith("=")):
            continue   # a constant
        current.append((field_type, field_name.split("=", 1)[0]))
    sections[name] = current
    return sections


def _short(type_name: str) -> str:
    parts = type_name.strip().split("/")
    return f"{parts[0]}/{parts[-1]}" if len(parts) > 1 else parts[0]


def _resolve(field_type: str, package: str, sections: dict) -> str:
    if field_type == "Header":
        return "std_msgs/Header"
    name = _short(field_type) if "/" in field_type else f"{package}/{field_type}"
    if name not in sections:
        raise CdrError(f"type {field_type!r} is used but not defined in the message definition")
    return name


def _compile(type_name: str, sections: dict, order: str, seen=()) -> list:
    """The decoding plan of a type: one step per field."""
    if type_name in seen:
        raise CdrError(f"{type_name}: recursive definition")
    package = type_name.split("/")[0]
    plan = []
    for field_type, field_name in sections[type_name]:
        base, bracket, rest = field_type.partition("[")
        length = None                     # None: a scalar; -1: a sequence; n: a fixed array
        if bracket:
            bound = rest.rstrip("]")
            length = -1 if bound == "" or bound.startswith("<=") else int(bound)
        base = base.split("<=")[0]        # bounded strings are strings
        if base in _PRIMITIVES:
            fmt, dtype, size = _PRIMITIVES[base]
            plan.append((field_name, "prim", (struct.Struct(order + fmt), np.dtype(order + dtype), size), length))
        elif base in ("string", "wstring"):
            plan.append((field_name, "string", None, length))
        else:
            sub = _resolve(base, package, sections)
            plan.append((field_name, "msg", _compile(sub, sections, order, seen + (type_name,)), length))
    return plan


def definition_plan(definition: str, type_name: str, order: str) -> list:
    """The decoding plan of ``type_name`` from its complete definition, for byte order
    ``order``: per field ``(name, kind, spec, length)``, kind ``prim`` (spec: struct,
    numpy dtype, size), ``string`` or ``msg`` (spec: the nested type's plan); length None
    for a scalar, -1 for a sequence, n for a fixed array."""
    return _compile(_short(type_name), parse_definition(definition, type_name), order)


class _Source:
    """Python source of a decoding function, built field by field from a plan.

    Each field becomes a few straight lines over the local ``pos``; the constants (bound
    ``unpack_from`` of each ``struct``, numpy dtypes) are in ``names``. Alignment is
    counted from the end of the 4-byte encapsulation header. Where the alignment of
    ``pos`` is known when the code is generated (``modulus``, ``remainder``: ``pos - 4``
    modulo ``modulus``; after a string nothing is known) the padding is a constant, and
    consecutive scalars are read by one ``struct`` (with ``x`` pad bytes) at once;
    elsewhere ``pos += (4 - pos) % size`` aligns at run time."""

    def __init__(self, order: str):
        self.order = order
        self.lines: list[str] = []
        self.names: dict = {"Message": Message, "CdrError": CdrError, "frombuffer": np.frombuffer,
                            "u32": struct.Struct(order + "I").unpack_from}
        self.count = 0
        self.modulus, self.remainder = 8, 0
        self.pending: list[tuple[str, str]] = []      # (struct format with its pad bytes, variable)

    def var(self, stem: str) -> str:
        self.count += 1
        return f"{stem}{self.count}"

    def const(self, value) -> str:
        name = self.var("k")
        self.names[name] = value
        return name

    def emit(self, indent: int, *lines: str) -> None:
        self.lines.extend("    " * indent + line for line in lines)

    def unknown(self) -> None:
        self.modulus, self.remainder = 1, 0

    def advance(self, size: int) -> None:
        self.remainder = (self.remainder + size) % self.modulus

    def flush(self, indent: int) -> None:
        """Read the scalars gathered so far with one struct."""
        if not self.pending:
            return
        layout = struct.Struct(self.order + "".join(f for f, _ in self.pending))
        targets = "".join(f"{v}, " for _, v in self.pending)
        self.emit(indent, f"{targets}= {self.const(layout.unpack_from)}(data, pos)", f"pos += {layout.size}")
        self.pending = []

    def align(self, indent: int, size: int) -> None:
        """Align ``pos`` to ``size`` (a power of two): a constant pad, or at run time."""
        if size <= self.modulus:
            pad = -self.remainder % size
            if pad:
                self.flush(indent)
                self.emit(indent, f"pos += {pad}")
                self.advance(pad)
            return
        self.flush(indent)
        self.emit(indent, f"pos += (4 - pos) % {size}")
        self.modulus, self.remainder = size, 0

    def scalar(self, indent: int, target: str, code: str, size: int) -> None:
        if size > self.modulus:
            self.align(indent, size)
        pad = -self.remainder % size
        self.pending.append(("x" * pad + code, target))
        self.advance(pad + size)

    def length(self, indent: int, target: str, element_size: int | None) -> None:
        """``target`` = a uint32 count; with ``element_size`` the elements must fit."""
        self.align(indent, 4)
        self.flush(indent)
        self.emit(indent, f"{target}, = u32(data, pos)", "pos += 4")
        self.advance(4)
        if element_size is not None:
            self.emit(indent, f"if {target} * {element_size} > end - pos:",
                      f"    raise CdrError(f'{{{target}}} elements of {element_size} bytes do not fit')")

    def string(self, indent: int, target: str) -> None:
        n = self.var("n")
        self.length(indent, n, 1)
        self.emit(indent, f"{target} = str(data[pos:pos + {n} - 1], 'utf-8') if {n} else ''", f"pos += {n}")
        self.unknown()

    def message(self, plan: list, indent: int) -> str:
        """Lines decoding a message of ``plan`` at ``pos``; returns the expression of the result
        (its scalars may still be pending: :meth:`flush` before using it)."""
        fields = []
        for name, kind, spec, length in plan:
            value = self.var("v")
            if kind == "prim":
                unpack, dtype, size = spec
                if length is None:
                    self.scalar(indent, value, unpack.format[1:], size)
                else:
                    n = self.var("n")
                    if length < 0:
                        self.length(indent, n, None)
                    else:
                        self.flush(indent)
                        self.emit(indent, f"{n} = {length}")
                    if size > 1 and (size > self.modulus or -self.remainder % size):
                        self.emit(indent, f"if {n}:")
                        self.emit(indent + 1, f"pos += (4 - pos) % {size}")
                    self.emit(indent, f"{value} = frombuffer(data, {self.const(dtype)}, {n}, pos)",
                              f"pos += {n} * {size}")
                    self.modulus, self.remainder = min(4, size), 0   # aligned to size, or no element
            elif length is None and kind == "string":
                self.string(indent, value)
            elif length is None:
                value = self.message(spec, indent)
            else:
                n = self.var("n")
                if length < 0:
                    self.length(indent, n, 4 if kind == "string" else 1)
                else:
                    self.flush(indent)
                    self.emit(indent, f"{n} = {length}")
                item = self.var("w")
                self.emit(indent, f"{value} = []", f"for _ in range({n}):")
                self.unknown()                  # the second element starts anywhere
                if kind == "string":
                    self.string(indent + 1, item)
                else:
                    expression = self.message(spec, indent + 1)
                    self.flush(indent + 1)
                    self.emit(indent + 1, f"{item} = {expression}")
                self.emit(indent + 1, f"{value}.append({item})")
                self.unknown()
            fields.append((name, value))
        make = self.const(message_maker(tuple(name for name, _ in fields)))
        return f"{make}({', '.join(value for _, value in fields)})"

    def function(self, plan: list):
        """The function ``decode(data) -> Message`` of a root message's plan."""
        result = self.message(plan, 1)
        self.flush(1)
        text = "\n".join(["def decode(data):", "    end = len(data)", "    pos = 4", *self.lines,
                          f"    return {result}"])
        exec(compile(text, "<cdr decoder>", "exec"), self.names)   # noqa: S102 (source built above)
        return self.names["decode"]


@functools.lru_cache(maxsize=64)
def decoder_for(definition: str, type_name: str) -> Callable[[bytes], Message]:
    """A function decoding a CDR payload of ``type_name`` (whose complete ``ros2msg``
    ``definition`` is given) into a :class:`Message`; raises :class:`CdrError` for a
    payload that is cut short, of another encapsulation, or inconsistent.

    The decoding itself is a Python function generated for the type (one straight line
    per field, as rosbags does for its deserializers): a force block decodes in a few
    microseconds, where walking the plan field by field took several times that. Made
    once per (definition, type) in a process (the files of a bag, the bags of a fleet
    share it)."""
    decoders = {byte: _Source(order).function(definition_plan(definition, type_name, order))
                for byte, order in BYTE_ORDERS.items()}

    def decode(data) -> Message:
        if len(data) < ENCAPSULATION or data[0] != 0 or data[1] not in decoders:
            raise CdrError(f"{type_name}: not a plain CDR payload (encapsulation {bytes(data[:2]).hex() or 'none'})")
        try:
            return decoders[data[1]](data)
        except (struct.error, ValueError) as exc:
            raise CdrError(f"{type_name}: payload of {len(data)} bytes cut short or corrupt ({exc})") from None

    return decode
