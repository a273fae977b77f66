"""Read-only node attributes that show an attribute of the library object the node wraps.

A thin node shows its library's counters and addresses (a stage's ``blocks_accepted``, a
server's ``url``) to the graph runner and the tests. ``forwarded("stage.blocks_accepted")``
says that in one line, where a property would take four each time.
"""
from __future__ import annotations

from operator import attrgetter


def forwarded(path: str, doc: str | None = None) -> property:
    """A read-only property returning ``self.<path>``; ``path`` may be dotted (``"stage.tracker.gaps"``)."""
    return property(attrgetter(path), doc=doc or f"``self.{path}`` (read-only).")
