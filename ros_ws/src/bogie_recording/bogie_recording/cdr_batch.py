"""Decode many CDR payloads of one type and one size at once, as numpy strided views.

The messages of one channel in one chunk usually have one size (force blocks of one rate
and block length, stress blocks of one table), and then, nearly always, one layout: CDR
puts every field at an offset fixed by the lengths of the strings and sequences before it
(:mod:`bogie_recording.cdr`). :func:`batch_decoder_for` walks the first payload of such a
group to find those offsets, checks with one numpy comparison that every payload of the
group has the same encapsulation, the same lengths and the same strings (the run's
identity, channel names: constant within a run), and then reads each scalar field of the
whole group as one strided column and each array field as one ``(n_messages, n)`` strided
view of the chunk, whose rows become the messages' arrays. A group that does not pass the
check is not decoded here (``None``): the reader decodes it message by message with
:func:`bogie_recording.cdr.decoder_for`, so the result is the same either way, only
slower. Types holding sequences or arrays of nested messages (diagnostics) have a layout
that varies per message and are always decoded message by message.
"""
from __future__ import annotations

import functools
from typing import Any, Callable, NamedTuple

import numpy as np

from .cdr import BYTE_ORDERS, ENCAPSULATION, CdrError, attribute_setter, definition_plan, message_class


class _Node:
    """One message type of a batched plan: its fields, nested types as nodes of their own."""

    def __init__(self, plan: list):
        self.fields = [(name, kind, _Node(spec) if kind == "msg" else spec, length)
                       for name, kind, spec, length in plan]


class Wrap(NamedTuple):
    """How each message of a group is handed out, when not alone: as
    ``kind((*before, <the lead fields of its record>, message, *after))``, ``kind`` a tuple
    subclass (the reader's RecordedMessage: topic, log and publish time from the message
    record's head, the message, its type), made in the builder's loop."""

    kind: type
    before: tuple
    lead: tuple        # ((offset from the payload's start, negative), numpy dtype) per field
    after: tuple


def _batchable(plan: list) -> bool:
    """Whether every message of the type has one layout given its lengths: no sequence or
    array of nested messages."""
    return all(kind != "msg" or (length is None and _batchable(spec)) for _, kind, spec, length in plan)


class _Layout:
    """Where the fields of one payload are: the byte ranges every payload of the group must
    share (encapsulation, lengths, strings) and, per field, its offset."""

    def __init__(self, data: memoryview, order: str):
        self.data, self.order, self.end = data, order, len(data)
        self.shared: list[tuple[int, int]] = [(0, 2)]
        self.u32 = np.dtype(order + "u4")

    def count(self, pos: int) -> tuple[int, int]:
        """(uint32 at ``pos`` aligned to 4, position after it); the 4 bytes must be shared."""
        pos += (4 - pos) % 4
        if pos + 4 > self.end:
            raise CdrError("cut short")
        self.shared.append((pos, pos + 4))
        return int(np.frombuffer(self.data, self.u32, 1, pos)[0]), pos + 4

    def string(self, pos: int) -> tuple[str, int]:
        n, pos = self.count(pos)
        if n > self.end - pos:
            raise CdrError("cut short")
        self.shared.append((pos, pos + n))
        return (str(self.data[pos:pos + n - 1], "utf-8") if n else ""), pos + n

    def walk(self, node: _Node, pos: int) -> tuple[list, int]:
        """([(kind, where), ...] per field of ``node`` at ``pos``, position after it)."""
        fields = []
        for _, kind, spec, length in node.fields:
            if kind == "prim":
                _, dtype, size = spec
                if length is None:
                    pos += (4 - pos) % size
                    if pos + size > self.end:
                        raise CdrError("cut short")
                    fields.append(("scalar", (pos, dtype)))
                    pos += size
                    continue
                n, pos = self.count(pos) if length < 0 else (length, pos)
                if n and size > 1:
                    pos += (4 - pos) % size
                if n * size > self.end - pos:
                    raise CdrError("cut short")
                fields.append(("array", (pos, dtype, n)))
                pos += n * size
            elif kind == "string" and length is None:
                value, pos = self.string(pos)
                fields.append(("constant", value))
            elif kind == "string":
                n, pos = self.count(pos) if length < 0 else (length, pos)
                values = []
                for _ in range(n):
                    value, pos = self.string(pos)
                    values.append(value)
                fields.append(("constant", tuple(values)))
            else:
                sub, pos = self.walk(spec, pos)
                fields.append(("msg", (spec, sub)))
        return fields, pos


def _structure(fields: list) -> tuple:
    """What the generated code of a layout depends on: ``fields`` without their constants
    (the strings of a run: passed to the builder, so one builder serves every run)."""
    return tuple((kind, None) if kind == "constant" else
                 (kind, (id(where[0]), _structure(where[1]))) if kind == "msg" else (kind, where)
                 for kind, where in fields)


def _constants(fields: list) -> list:
    """The constant values of ``fields`` in the order :func:`_builder` numbers them."""
    found = []
    for kind, where in fields:
        if kind == "constant":
            found.append(where)
        elif kind == "msg":
            found.extend(_constants(where[1]))
    return found


def _builder(node: _Node, fields: list, wrap: Wrap | None = None) -> Callable[..., list]:
    """A function ``build(base, first, step, n, constants, wrap) -> [message, ...]`` of the
    ``n`` messages whose payloads start at ``first``, ``first + step``, ... in the uint8 array
    ``base`` (:func:`_rows`), with the layout ``fields`` of ``node`` (``constants``:
    :func:`_constants` of them), each handed out as ``wrap`` says (None: the message alone;
    the code depends on its lead fields and the lengths of the rest), generated as Python source like
    :func:`bogie_recording.cdr.decoder_for`'s decoders, for the group:

    * every scalar field, nested ones included, is a field of one structured dtype over the
      payloads (its offset the field's), read as one column each (``tolist``);
    * every array field is one ``(n, count)`` strided array over the payloads, its rows the
      messages' arrays (each array made by ``numpy.ndarray`` over ``base``: ``.view`` of a
      structured dtype runs numpy's Python check, ~20 us a call);
    * one loop builds the messages, each nested message made and its attributes set in line
      (strings shared, a string array a new list per message).

    Against a column of messages per nested type, each made by a call per message (what
    this replaced), the loop takes about half the Python work per message, which is most
    of what a chunk of 5 kB force blocks costs above its decompression."""
    scalars: list[tuple[int, np.dtype]] = []
    names: dict[str, Any] = {"new": object.__new__, "list_": list, "ndarray": np.ndarray}
    before: list[str] = []
    body: list[str] = []
    columns: list[str] = []
    counter = iter(range(1 << 30))

    def const(value) -> str:
        name = f"k{next(counter)}"
        names[name] = value
        return name

    def emit(node: _Node, fields: list) -> str:
        target = f"m{next(counter)}"
        sets = []
        for (name, *_), (kind, where) in zip(node.fields, fields):
            if kind == "scalar":
                value = f"s{len(scalars)}"
                scalars.append(where)
                columns.append(value)
            elif kind == "array":
                pos, dtype, count = where
                value = f"a{next(counter)}"
                before.append(f"{value}_ = list_(ndarray((n, {count}), {const(dtype)}, base, first + {pos}, "
                              f"(step, {dtype.itemsize})))")
                columns.append(value)
            elif kind == "constant":
                value = f"c{len(before)}"
                before.append(f"{value} = next(constant)")
                if isinstance(where, tuple):
                    value = f"list_({value})"
            else:
                value = emit(where[0], where[1])
            sets.append(attribute_setter(target, name, value))
        body.extend([f"{target} = new({const(message_class(tuple(n for n, *_ in node.fields)))})", *sets])
        return target

    root = emit(node, fields)
    handed = root
    back = 0
    if wrap is not None:
        back = -min((pos for pos, _ in wrap.lead), default=0)
        lead = [f"s{len(scalars) + i}" for i in range(len(wrap.lead))]
        scalars.extend(wrap.lead)
        columns.extend(lead)
        before.append("kind = wrap.kind")
        ahead = [f"w{i}" for i in range(len(wrap.before))]
        behind = [f"z{i}" for i in range(len(wrap.after))]
        before.extend(f"{name} = wrap.before[{i}]" for i, name in enumerate(ahead))
        before.extend(f"{name} = wrap.after[{i}]" for i, name in enumerate(behind))
        handed = f"tnew(kind, ({', '.join(ahead + lead + [root] + behind)},))"
        names["tnew"] = tuple.__new__
    if scalars:
        span = max(back + pos + dtype.itemsize for pos, dtype in scalars)
        record = np.dtype({"names": [f"f{i}" for i in range(len(scalars))], "formats": [d for _, d in scalars],
                           "offsets": [back + pos for pos, _ in scalars], "itemsize": span})
        before.insert(0, f"record = ndarray((n,), {const(record)}, base, first - {back}, (step,))")
        before.extend(f"s{i}_ = record['f{i}'].tolist()" for i in range(len(scalars)))
    loop = (f"for {', '.join(columns)}, in zip({', '.join(c + '_' for c in columns)}):" if columns
            else "for _ in range(n):")
    text = "\n".join(["def build(base, first, step, n, constants, wrap):", "    constant = iter(constants)",
                      *("    " + line for line in before), "    out = []", "    append = out.append",
                      "    " + loop, *("        " + line for line in body), f"        append({handed})",
                      "    return out"])
    exec(compile(text, "<batch builder>", "exec"), names)   # noqa: S102 (source built above)
    return names["build"]


class BatchDecoder:
    """Decodes a group of payloads of one type and size (see the module's docstring)."""

    def __init__(self, definition: str, type_name: str):
        plans = {byte: definition_plan(definition, type_name, order) for byte, order in BYTE_ORDERS.items()}
        self.batchable = _batchable(plans[1])
        self.roots = {byte: (_Node(plan), BYTE_ORDERS[byte]) for byte, plan in plans.items()} if self.batchable else {}
        # (byte order, payload size) -> (windows of shared bytes, fields, constants, structure):
        # the last layout seen
        self._layouts: dict[tuple[str, int], tuple] = {}
        # the builder of each structure of layout (_structure) and wrap: a few per type
        self._builders: dict[tuple, Callable] = {}

    def __call__(self, chunk: memoryview, starts, size: int, wrap: Wrap | None = None) -> list | None:
        """The messages of the payloads of ``size`` bytes at ``starts`` (a list, or a
        ``range`` for evenly spaced ones) in ``chunk``, each alone or as ``wrap`` says, or
        None when they do not share one layout (decode them one by one).

        The layout last found for this size is tried first (the next chunk of a run has
        the same one): then a group costs one comparison of its shared bytes; when it
        differs the first payload is walked for its own layout, which every payload must
        then share."""
        first = starts[0]
        if not self.batchable or size < ENCAPSULATION or chunk[first] != 0 or chunk[first + 1] not in self.roots:
            return None
        node, order = self.roots[chunk[first + 1]]
        back = 0 if wrap is None else -min((pos for pos, _ in wrap.lead), default=0)
        base, at, step = _rows(chunk, starts, size, back)
        rows = np.ndarray((len(starts), size), np.uint8, base, at, (step, 1))
        known = self._layouts.get((order, size))
        if known is None or not _same(rows, known[0]):
            layout = _Layout(chunk[first:first + size], order)
            try:
                fields, _ = layout.walk(node, ENCAPSULATION)
            except (CdrError, UnicodeDecodeError):
                return None
            known = self._layouts[(order, size)] = (_windows(layout.shared, rows[0]), fields, _constants(fields),
                                                    _structure(fields))
            if not _same(rows, known[0]):
                return None
        _, fields, constants, structure = known
        shape = (structure, None if wrap is None else (wrap.lead, len(wrap.before), len(wrap.after)))
        build = self._builders.get(shape)
        if build is None:
            build = self._builders[shape] = _builder(node, fields, wrap)
        return build(base, at, step, len(starts), constants, wrap)


def _windows(shared: list[tuple[int, int]], first: np.ndarray, gap: int = 32) -> list[tuple]:
    """The shared byte ranges of a layout merged into windows across gaps of up to ``gap``
    bytes (scalars, padding): ``(start, stop, the first payload's bytes, True where a byte
    need not be shared)``; comparing a window's slice of every row costs a few numpy calls
    where gathering the bytes one by one cost several times that."""
    merged: list[list[int]] = []
    for a, b in sorted(shared):
        if merged and a - merged[-1][1] <= gap:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    windows = []
    for a, b in merged:
        free = np.ones(b - a, bool)
        for lo, hi in shared:
            if a <= lo and hi <= b:
                free[lo - a:hi - a] = False
        windows.append((a, b, first[a:b].copy(), free))
    return windows


def _same(rows: np.ndarray, windows: list[tuple]) -> bool:
    """Whether every row has the shared bytes of ``windows``."""
    for a, b, expected, free in windows:
        equal = rows[:, a:b] == expected
        equal |= free
        if not equal.all():
            return False
    return True


def _rows(chunk: memoryview, starts, size: int, back: int = 0) -> tuple[np.ndarray, int, int]:
    """Where the payloads are: ``(base, first, step)``, payload k's bytes at ``first + k *
    step`` in the uint8 array ``base``, with the ``back`` bytes before each: the chunk itself
    when they are evenly spaced (``starts`` a ``range``: consecutive records of one channel),
    else a copy of them."""
    if isinstance(starts, range) and starts.step >= size + back:
        # over a numpy array, not the memoryview: numpy's views of an array whose base is a
        # read-only foreign buffer cost ~10x more (its writeability is asked of the buffer)
        return np.frombuffer(chunk, np.uint8), starts.start, starts.step
    copy = b"".join([chunk[at - back:at + size] for at in starts])
    return np.frombuffer(copy, np.uint8), back, size + back


@functools.lru_cache(maxsize=64)
def batch_decoder_for(definition: str, type_name: str) -> Callable[[memoryview, Any, int], list | None]:
    """The :class:`BatchDecoder` of a type (made once per definition and type in a process)."""
    return BatchDecoder(definition, type_name)
