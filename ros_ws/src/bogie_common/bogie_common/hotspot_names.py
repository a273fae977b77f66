r"""The hotspot names of a StressBlock or FatigueState: one newline-joined string per field.

Each block and each state names its columns (docs/conventions.md, "Hotspot identity"):
``element_ids[]`` (uint32), and the stress point and label of each column. Since issue 17
the names travel as one string each, ``points_joined`` and ``labels_joined``, the names
joined by ``"\n"`` in ``element_ids`` order, instead of the ``string[] points`` /
``string[] labels`` of earlier recordings: for 1,000 hotspots the 2,000 separate strings
(one CDR string and one Python object each) more than doubled the CPU of a stress block's
serialisation and deserialisation (bench/bench_graph.py ``--work-only``: 1.02 -> 0.46
and 1.11 -> 0.50 ms per block of 100 x 1,000), one joined string is one copy, and a
receiver tells "the same set as the last block" by one string comparison. Every block stays
self-describing (a bag or a late joiner needs no other topic).

:func:`hotspot_names` reads either layout (each bag is decoded with its own schema), so
recordings made before the change read as before. A name may not contain a newline
(:func:`join_names` refuses it); an empty set is ``""`` with no element ids, which is why
:func:`split_names` takes the number of hotspots.
"""
from __future__ import annotations

from typing import Iterable

SEPARATOR = "\n"


def join_names(names: Iterable[str], what: str = "names") -> str:
    """``names`` joined by :data:`SEPARATOR`; a name containing it raises ValueError."""
    names = [str(name) for name in names]
    bad = next((name for name in names if SEPARATOR in name), None)
    if bad is not None:
        raise ValueError(f"{what}: {bad!r} contains a newline, which separates the names in a message")
    return SEPARATOR.join(names)


def split_names(text: str, count: int) -> list[str]:
    r"""The names of a joined string for ``count`` hotspots: ``[]`` when ``count`` is 0,
    else ``text.split("\n")`` (whose length the caller checks against ``count``)."""
    return text.split(SEPARATOR) if count else []


def hotspot_names(msg) -> tuple[list[str], list[str]]:
    """(points, labels) of a StressBlock or FatigueState, or of a decoded recording of
    either in the ``string[] points`` / ``string[] labels`` layout of older bags."""
    if hasattr(msg, "points_joined"):
        count = len(msg.element_ids)
        return split_names(msg.points_joined, count), split_names(msg.labels_joined, count)
    return [str(p) for p in msg.points], [str(label) for label in msg.labels]
