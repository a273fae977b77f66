"""Which topics of the graph a recording takes (rosbag2 ``--all``, a list, ``--regex``)."""
from __future__ import annotations

import re
from dataclasses import dataclass

from .errors import RecordingError


@dataclass(frozen=True)
class TopicSelection:
    """Topic names to record: ``topics`` (exact names) and/or names matching ``pattern``.

    With neither, every topic is taken (rosbag2 ``--all``). ``exclude`` (a regular
    expression) removes topics from any of these (rosbag2 ``--exclude-regex``). Patterns
    are Python regular expressions matched against the whole name (``re.fullmatch``).
    Hidden topics (a name component starting with ``_``) are taken only when listed in
    ``topics`` or with ``include_hidden`` (rosbag2 ``--include-hidden-topics``).
    """

    topics: tuple = ()
    pattern: str = ""
    exclude: str = ""
    include_hidden: bool = False

    def __post_init__(self):
        for name in ("pattern", "exclude"):
            try:
                re.compile(getattr(self, name))
            except re.error as exc:
                raise RecordingError(f"{name}: {getattr(self, name)!r} is not a regular "
                                     f"expression: {exc}") from None
        for topic in self.topics:
            if not isinstance(topic, str) or not topic.startswith("/"):
                raise RecordingError(f"topics: {topic!r} is not an absolute topic name")

    def takes(self, topic: str) -> bool:
        """Whether ``topic`` is to be recorded."""
        if self.exclude and re.fullmatch(self.exclude, topic):
            return False
        if topic in self.topics:
            return True
        if not self.include_hidden and any(part.startswith("_") for part in topic.split("/")):
            return False
        if not self.topics and not self.pattern:
            return True
        return bool(self.pattern and re.fullmatch(self.pattern, topic))
